"""``pmwm optimize``: the design search."""

from __future__ import annotations

import argparse
import json
import sys

from pmwm_pin.cli.flags import bounded, design_from, task_from
from pmwm_pin.exceptions import InvalidInput
from pmwm_pin.validation import MAX_FORCE, integer


def _search_config(args: argparse.Namespace):
    """The search the ``optimize`` flags ask for (every value checked, named by its flag)."""
    from pmwm_pin.tasks import optimize as opt

    bounds = _bounds(args)
    names = _parameters(args.parameters)
    names += [k for k in opt.PARAMETERS if k in bounds and k not in names]
    population = None if args.population is None else integer(
        "--population", args.population, 4, 100_000)
    return opt.SearchConfig(
        method=args.method, parameters=tuple(names), bounds=bounds, base=design_from(args),
        task=task_from(args), objective=args.objective, reference=_reference(args.reference),
        seed=integer("--seed", args.seed, 0, 2**32 - 1),
        evaluations=integer("--evaluations", args.evaluations, 1, 10_000_000),
        population=population)


def _bounds(args: argparse.Namespace) -> dict[str, tuple[float, float]]:
    """The search bounds of ``--bounds`` with each ``--bound-<parameter>`` over them."""
    from pmwm_pin.tasks import optimize as opt
    from pmwm_pin.tasks.optimize.space import bound_pair

    bounds = opt.read_bounds(args.bounds) if args.bounds else {}
    given = {key: getattr(args, f"bound_{key}") for key in opt.PARAMETERS}
    bounds.update({key: bound_pair(f"--bound-{key.replace('_', '-')}", key, value)
                   for key, value in given.items() if value is not None})
    return bounds


def _parameters(text: str | None) -> list[str]:
    """The parameters of ``--parameters``: comma-separated names, 'all', or the default set."""
    from pmwm_pin.tasks import optimize as opt

    if text is None:
        return list(opt.DEFAULT_PARAMETERS)
    if text.strip() == "all":
        return list(opt.PARAMETERS)
    names = [n.strip() for n in text.split(",")]
    if set(names) - set(opt.PARAMETERS) or len(set(names)) != len(names):
        raise InvalidInput("--parameters", f"{text!r}: give names of "
                           f"{', '.join(opt.PARAMETERS)} once each, or 'all'")
    return names


def _reference(items) -> dict[str, float]:
    """The hypervolume's reference point: the default with each OBJECTIVE=VALUE given."""
    from pmwm_pin.tasks import optimize as opt

    reference = dict(opt.REFERENCE_POINT)
    for item in items or ():
        key, sep, value = item.partition("=")
        if not sep or key not in opt.OBJECTIVES:
            raise InvalidInput("--reference", f"{item!r}: expected OBJECTIVE=VALUE with an "
                               f"objective of {', '.join(opt.OBJECTIVES)}")
        try:
            number = float(value)
        except ValueError:
            raise InvalidInput("--reference", f"{item!r}: {value!r} is not a number") from None
        reference[key] = bounded(f"--reference {key}", number, -MAX_FORCE, MAX_FORCE)
    return reference


def _runner(args: argparse.Namespace, config, workers: int):
    """The runner of ``optimize`` and the Dask client it uses (None when serial)."""
    from pmwm_pin.tasks import optimize as opt

    if args.serial:
        return opt.serial_runner(config), None
    if args.scheduler:
        from distributed import Client

        from pmwm_pin.tasks.optimize.run import WORKER_MALLOC, workers_without_malloc

        try:
            client = Client(args.scheduler, timeout=10)
        except (OSError, TimeoutError, ValueError) as exc:
            raise InvalidInput("--scheduler", f"cannot reach {args.scheduler}: {exc}") from None
        slow = workers_without_malloc(client)
        if slow and not args.quiet:
            settings = " ".join(f"{k}={v}" for k, v in WORKER_MALLOC.items())
            print(f"pmwm: note: {len(slow)} worker(s) of {args.scheduler} started without "
                  f"{settings}; a candidate takes about a third longer there", file=sys.stderr)
    else:
        client = opt.local_client(workers)
    return opt.dask_runner(config, client), client


def optimize(args: argparse.Namespace) -> int:
    """``pmwm optimize``: the design search."""
    from pathlib import Path

    from tqdm import tqdm

    from pmwm_pin.support.folders import check_output_folder
    from pmwm_pin.tasks import optimize as opt

    config = _search_config(args)
    workers = integer("--workers", args.workers, 1, 256)  # checked before any work
    out = Path(args.output)
    check_output_folder(out, "optimize", replace=False, writes=opt.outcome.WRITES)
    config = opt.continuing(config, out / "results.jsonl")  # more --evaluations go on
    opt.ResultsFile.check(out / "results.jsonl", config.fingerprint())
    runner, client = _runner(args, config, workers)
    bar = tqdm(total=config.evaluations, desc=f"{config.method} candidates", unit="design",
               disable=args.quiet)
    stopped = True
    try:
        result = opt.search(config, out / "results.jsonl", runner,
                            progress=lambda rec: bar.update(1))
        stopped = False
    finally:
        bar.close()
        if client is not None:
            opt.close_client(client, stopped=stopped, own_cluster=not args.scheduler)
    path = opt.write_outputs(config, result, out, study=not args.no_study,
                             progress=not args.quiet)
    summary = json.loads(path.read_text())
    ok = len(result.records) - len(result.failures)
    print(f"{config.method}: {len(result.records)} candidates over "
          f"{', '.join(config.parameters)}; {ok} {'meets' if ok == 1 else 'meet'} the "
          f"desired workspace, {len(result.failures)} failed (reasons in {path}); "
          f"{result.seconds_per_candidate:.3f} s a candidate on one core")
    print(f"hypervolume {summary['hypervolume']['final']:.4f}; Pareto set: "
          f"{len(result.front)} design{'' if len(result.front) == 1 else 's'}")
    if result.best is None:
        print("no candidate meets the desired workspace")
        return 0
    if summary["hypervolume"]["final"] == 0.0:
        print(f"(no design beats the reference point on every objective: "
              f"{_objectives_text(config.reference)}; --reference moves it)")
    params = ", ".join(f"{k} {v:.4g} {opt.UNITS[k]}" for k, v in result.best["params"].items())
    print(f"best by {config.objective}: {params} -> "
          f"{_objectives_text(result.best['objectives'])}")
    return 0


def _objectives_text(o) -> str:
    """The four objectives of a design or point, in the units people read."""
    from pmwm_pin.tasks.optimize.space import OBJECTIVE_TABLE

    return ", ".join(obj.text(o[k]) for k, obj in OBJECTIVE_TABLE.items())
