"""Optimal design: search r_B, r_P, l_min and stroke for designs that meet the desired workspace.

Every candidate is evaluated by the study's own code (:func:`evaluate_candidate`): the desired
fit (joint ranges, singularities, self-collision), the screw motion with the working load, and
the stiffness map. Three objectives are recorded for each: the smallest margin to any
constraint at the working depth (larger is better), the peak leg force on the screw motion and
the largest tool deflection over the cylinder (smaller is better). The search ranks by one of
them and reports the Pareto set of all three.

Search: a Latin hypercube of ``samples`` candidates over the bounds, then ``rounds`` of
Gaussian perturbations (10 % of each range) of the best candidates, all drawn from ``seed``
and the previous rounds' results only, so that a search is reproducible. Each record is
appended to ``results.jsonl`` as soon as it is known; a search started again with the same
settings skips the candidates already there (resume after an interruption). A candidate that
fails is a record with its reason, never a crash of the search.

Parallel: candidate evaluations run on Dask (``dask.distributed``): a local cluster by
default, or any scheduler address. A worker that dies loses no result: the scheduler runs its
candidates again elsewhere.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from .design import Design
from .exceptions import InvalidInput, PmwmError
from .files import add_to_manifest, read_settings, write_atomic
from .task import WORKING_FORCE
from .validation import MAX_LENGTH, integer, real

PARAMETERS = ("r_B", "r_P", "l_min", "stroke")
OBJECTIVES = {"margin": "max", "force": "min", "deflection": "min"}
DEFAULT_BOUNDS = {"r_B": (0.35, 0.65), "r_P": (0.15, 0.35), "l_min": (0.7, 1.4),
                  "stroke": (0.5, 1.0)}


@dataclass(frozen=True)
class EvaluationSettings:
    """How one candidate is evaluated (the study's defaults).

    Attributes:
        resolution, scan_step: the desired fit's depth resolution and scan [m].
        collision: check self-collision.
        force: the working push [N]; samples: screw-motion samples.
        stiffness_spacing: grid of the stiffness map [m].
    """

    resolution: float = 0.001
    scan_step: float = 0.01
    collision: bool = True
    force: float = WORKING_FORCE
    samples: int = 401
    stiffness_spacing: float = 0.05


@dataclass(frozen=True)
class SearchConfig:
    """A design search.

    Attributes:
        bounds: parameter -> (lower, upper) [m], for r_B, r_P, l_min, stroke.
        base: the design supplying every other parameter (default case II).
        objective: "margin", "force" or "deflection".
        samples: candidates of the Latin hypercube; rounds, per_round: refinement.
        seed: the random seed.
        settings: how a candidate is evaluated.
    """

    bounds: Mapping[str, tuple[float, float]] = field(
        default_factory=lambda: dict(DEFAULT_BOUNDS))
    base: Design = field(default_factory=lambda: Design.case("II"))
    objective: str = "force"
    samples: int = 16
    rounds: int = 1
    per_round: int = 8
    seed: int = 0
    settings: EvaluationSettings = field(default_factory=EvaluationSettings)

    def __post_init__(self) -> None:
        if self.objective not in OBJECTIVES:
            raise InvalidInput("objective", f"{self.objective!r}; valid: {', '.join(OBJECTIVES)}")
        if not isinstance(self.bounds, Mapping):
            raise InvalidInput("bounds", f"expected a table, got {type(self.bounds).__name__}")
        for key in self.bounds:
            if key not in PARAMETERS:
                raise InvalidInput(f"bounds.{key}", f"unknown; valid: {', '.join(PARAMETERS)}")
        for key in PARAMETERS:
            pair = self.bounds.get(key, DEFAULT_BOUNDS[key])
            if isinstance(pair, str | bytes) or not isinstance(pair, Sequence) or len(pair) != 2:
                raise InvalidInput(f"bounds.{key}", f"expected [lower, upper], got {pair!r}")
            lo, hi = (real(f"bounds.{key}", v, 0.0, MAX_LENGTH, lo_open=True) for v in pair)
            if not lo < hi:
                raise InvalidInput(f"bounds.{key}", f"need lower < upper, got ({lo}, {hi})")
        integer("samples", self.samples, 1, 100_000)
        integer("rounds", self.rounds, 0, 1000)
        integer("per_round", self.per_round, 0, 100_000)
        integer("seed", self.seed, 0, 2**32 - 1)

    def range_of(self, key: str) -> tuple[float, float]:
        """Bounds of a parameter [m]."""
        return tuple(self.bounds.get(key, DEFAULT_BOUNDS[key]))

    def fingerprint(self) -> str:
        """A text that identifies the search (a results file belongs to one search)."""
        data = {"bounds": {k: list(self.range_of(k)) for k in PARAMETERS},
                "base": {k: (list(v) if isinstance(v, tuple) else v)
                         for k, v in self.base.parameters().items()},
                "samples": self.samples, "rounds": self.rounds, "per_round": self.per_round,
                "seed": self.seed, "settings": asdict(self.settings)}
        return json.dumps(data, sort_keys=True)


# ---------------------------------------------------------------------------- evaluation
def evaluate_candidate(cid: str, params: Mapping[str, float], base: Design,
                       settings: EvaluationSettings) -> dict:
    """Evaluate one candidate; never raises: a failure is a record with its reason."""
    record = {"id": cid, "params": {k: float(v) for k, v in params.items()}}
    try:
        from .robot import load
        from .screw import screw_motion
        from .stiffness import stiffness_map
        from .task import working_wrench
        from .workspace import desired_fit

        design = base.replace(**params)
        robot = load(design, q0="reference")
        fit = desired_fit(robot, resolution=settings.resolution, scan_step=settings.scan_step,
                          collision=settings.collision, explain=False)
        if not fit.meets:
            best = fit.limits[0]
            return {**record, "status": "failed",
                    "reason": f"does not meet the desired workspace (least violated at centre "
                              f"depth {best.depth:.3f} m: {best.binding})"}
        motion = screw_motion(robot, fit.working_depth, force=settings.force,
                              samples=settings.samples)
        smap = stiffness_map(robot, fit.working_depth, spacing=settings.stiffness_spacing,
                             wrench=working_wrench(force=settings.force))
        margins = fit.margins()
        binding = min(margins, key=margins.get)
        return {**record, "status": "ok", "reason": "",
                "depth_band": list(fit.depth_band), "working_depth": fit.working_depth,
                "binding": binding,
                "objectives": {"margin": float(margins[binding]),
                               "force": motion.peak_leg_force,
                               "deflection": float(smap.displacement.max())}}
    except PmwmError as exc:
        return {**record, "status": "failed", "reason": str(exc)}
    except Exception as exc:  # a bug must not stop the search; it is recorded
        return {**record, "status": "failed", "reason": f"{type(exc).__name__}: {exc}"}


# ---------------------------------------------------------------------------- sampling
def initial_candidates(config: SearchConfig) -> list[tuple[str, dict]]:
    """The Latin-hypercube candidates of round 0: (id, parameters)."""
    from scipy.stats import qmc

    unit = qmc.LatinHypercube(d=len(PARAMETERS), seed=config.seed).random(config.samples)
    lo = np.array([config.range_of(k)[0] for k in PARAMETERS])
    hi = np.array([config.range_of(k)[1] for k in PARAMETERS])
    pts = lo + unit * (hi - lo)
    return [(f"r0-{i:03d}", dict(zip(PARAMETERS, np.round(p, 6).tolist(), strict=True)))
            for i, p in enumerate(pts)]


def refined_candidates(config: SearchConfig, round_: int,
                       records: Sequence[dict]) -> list[tuple[str, dict]]:
    """Round ``round_``'s candidates: perturbations of the best successful records so far."""
    ok = sorted((r for r in records if r["status"] == "ok"), key=lambda r: (score(config, r),
                                                                             r["id"]))
    if not ok:
        return []
    rng = np.random.default_rng([config.seed, round_])
    out = []
    for i in range(config.per_round):
        parent = ok[i % min(len(ok), 3)]
        p = {}
        for k in PARAMETERS:
            lo, hi = config.range_of(k)
            value = parent["params"][k] + rng.normal(0.0, 0.1 * (hi - lo))
            p[k] = round(float(np.clip(value, lo, hi)), 6)
        out.append((f"r{round_}-{i:03d}", p))
    return out


def score(config: SearchConfig, record: Mapping) -> float:
    """The ranking key of a successful record (smaller is better)."""
    value = record["objectives"][config.objective]
    return -value if OBJECTIVES[config.objective] == "max" else value


def pareto(records: Sequence[dict]) -> list[dict]:
    """The non-dominated successful records over (margin ↑, force ↓, deflection ↓)."""
    ok = [r for r in records if r["status"] == "ok"]

    def key(r):
        o = r["objectives"]
        return np.array([-o["margin"], o["force"], o["deflection"]])

    front = []
    for r in ok:
        kr = key(r)
        if not any(np.all(key(s) <= kr) and np.any(key(s) < kr) for s in ok if s is not r):
            front.append(r)
    return sorted(front, key=lambda r: r["id"])


# ---------------------------------------------------------------------------- running
def _is_record(rec: object) -> bool:
    """A candidate record as :func:`evaluate_candidate` writes it."""
    return (isinstance(rec, dict) and isinstance(rec.get("id"), str)
            and re.fullmatch(r"r\d+-\d+", rec["id"]) is not None
            and rec.get("status") in ("ok", "failed") and isinstance(rec.get("params"), dict)
            and (rec["status"] != "ok" or isinstance(rec.get("objectives"), dict)))


def read_bounds(path: str | os.PathLike) -> dict[str, tuple[float, float]]:
    """Search bounds [m] from a TOML or YAML file.

    A ``bounds`` table (or the top level) of ``parameter = [lower, upper]``; validated again
    by :class:`SearchConfig`.
    """
    data = read_settings(path, "--bounds")
    table = data.get("bounds", data)
    if not isinstance(table, Mapping):
        raise InvalidInput("--bounds", f"{path}: 'bounds' must be a table of parameter = "
                           f"[lower, upper], got {type(table).__name__}")
    out = {}
    for key, pair in table.items():
        if key not in PARAMETERS:
            raise InvalidInput(f"--bounds {key}", f"unknown; valid: {', '.join(PARAMETERS)}")
        if isinstance(pair, str | bytes) or not isinstance(pair, Sequence) or len(pair) != 2:
            raise InvalidInput(f"--bounds {key}", f"expected [lower, upper], got {pair!r}")
        out[key] = tuple(real(f"--bounds {key}", v, 0.0, MAX_LENGTH, lo_open=True)
                         for v in pair)
    return out


class ResultsFile:
    """``results.jsonl``: one JSON record a line, appended and flushed as results arrive.

    The first line holds the search's fingerprint; a file of another search is refused, and
    so is a line that is not a record (named by its number). A last line cut by an
    interruption (no newline) is dropped from the file before anything is appended, and that
    candidate is evaluated again.
    """

    def __init__(self, path: Path, fingerprint: str):
        self.path = Path(path)
        self.records = self.check(self.path, fingerprint)
        if self.path.exists():
            self._drop_cut_line()
        else:
            self.path.parent.mkdir(exist_ok=True)
            self._append({"search": fingerprint})
            add_to_manifest(self.path.parent, "optimize", self.path.name)

    @staticmethod
    def check(path: Path, fingerprint: str) -> dict[str, dict]:
        """The records of an existing results file (empty when there is none), validated."""
        path = Path(path)
        if not path.exists():
            return {}
        try:
            text = path.read_text()
        except (OSError, UnicodeDecodeError) as exc:
            raise InvalidInput("results", f"cannot read {path}: {exc}") from None
        lines = text.split("\n")
        lines.pop()  # "" after a final newline; else a line cut by an interruption
        try:
            head = json.loads(lines[0]) if lines else None
        except json.JSONDecodeError:
            head = None
        if not isinstance(head, dict) or head.get("search") != fingerprint:
            raise InvalidInput("results", f"{path} belongs to another search; use another "
                               "output folder")
        records: dict[str, dict] = {}
        for number, line in enumerate(lines[1:], start=2):
            try:
                rec = json.loads(line)
            except json.JSONDecodeError:
                rec = None
            if not _is_record(rec):
                raise InvalidInput("results", f"{path} line {number} is not a candidate "
                                   f"record: {line[:60]!r}")
            records[rec["id"]] = rec
        return records

    def _drop_cut_line(self) -> None:
        data = self.path.read_bytes()
        if data and not data.endswith(b"\n"):
            with self.path.open("r+b") as fh:
                fh.truncate(data.rfind(b"\n") + 1)

    def _append(self, obj: dict) -> None:
        with self.path.open("a") as fh:
            fh.write(json.dumps(obj, allow_nan=False) + "\n")
            fh.flush()
            os.fsync(fh.fileno())

    def add(self, record: dict) -> None:
        """Store and append a record."""
        self.records[record["id"]] = record
        self._append(record)


Runner = Callable[[list[tuple[str, dict]], Callable[[dict], None]], None]


def serial_runner(config: SearchConfig) -> Runner:
    """Evaluate candidates one after the other in this process."""
    def run(candidates, done):
        for cid, params in candidates:
            done(evaluate_candidate(cid, params, config.base, config.settings))
    return run


def dask_runner(config: SearchConfig, client) -> Runner:
    """Evaluate candidates on a ``distributed.Client``; records arrive as they complete.

    Tasks are pure and keyed by candidate id, and allowed retries, so that the scheduler runs
    a dead worker's candidates again.
    """
    from distributed import as_completed

    def run(candidates, done):
        tag = hashlib.sha1(config.fingerprint().encode()).hexdigest()[:12]
        futures = [client.submit(evaluate_candidate, cid, params, config.base, config.settings,
                                 key=f"pmwm-candidate-{tag}-{cid}", pure=False, retries=3)
                   for cid, params in candidates]
        for fut in as_completed(futures):
            done(fut.result())
    return run


@dataclass
class SearchResult:
    """The outcome of a search."""

    records: list[dict]
    best: dict | None
    front: list[dict]

    @property
    def failures(self) -> list[dict]:
        """The failed candidates with their reasons."""
        return [r for r in self.records if r["status"] != "ok"]


def search(config: SearchConfig, results_path: Path, runner: Runner,
           progress: Callable[[dict], None] | None = None) -> SearchResult:
    """Run (or resume) the search, writing every record to ``results_path``.

    ``progress`` is called with each record: first those of an interrupted run, then each
    new one as it arrives.
    """
    store = ResultsFile(results_path, config.fingerprint())

    def done(rec):
        store.add(rec)
        if progress:
            progress(rec)

    for rec in store.records.values() if progress else ():
        progress(rec)

    for round_ in range(config.rounds + 1):
        previous = [r for r in store.records.values()
                    if int(r["id"].split("-")[0][1:]) < round_]
        cands = initial_candidates(config) if round_ == 0 else \
            refined_candidates(config, round_, sorted(previous, key=lambda r: r["id"]))
        pending = [(cid, p) for cid, p in cands if cid not in store.records]
        if pending:
            runner(pending, done)
    records = sorted(store.records.values(), key=lambda r: r["id"])
    ok = [r for r in records if r["status"] == "ok"]
    best = min(ok, key=lambda r: (score(config, r), r["id"])) if ok else None
    return SearchResult(records, best, pareto(records))


def local_client(workers: int = 2):
    """A ``distributed.Client`` on a local cluster of ``workers`` single-threaded processes."""
    from distributed import Client, LocalCluster

    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                           dashboard_address=None,
                           env={"PMWM_THREADS": "1", "OMP_NUM_THREADS": "1",
                                "OPENBLAS_NUM_THREADS": "1"})
    return Client(cluster)


def write_outputs(config: SearchConfig, result: SearchResult, folder: Path, *,
                  study: bool = True, progress: bool = False) -> Path:
    """``best.json`` (best, Pareto set, failures), the winner's URDF and its study."""
    from .description import write_urdf

    folder.mkdir(exist_ok=True)
    summary = {"objective": config.objective, "best": result.best, "pareto": result.front,
               "evaluated": len(result.records), "failed": len(result.failures),
               "failures": [{"id": r["id"], "params": r["params"], "reason": r["reason"]}
                            for r in result.failures]}
    add_to_manifest(folder, "optimize", "best.json", "winner.urdf", "study")
    path = write_atomic(folder / "best.json", json.dumps(summary, indent=2, allow_nan=False)
                        + "\n")
    if result.best is not None:
        winner = config.base.replace(**result.best["params"])
        write_urdf(winner, folder / "winner.urdf")
        if study:
            from .study import StudyConfig, run_study

            run_study(StudyConfig(designs={"winner": winner}, output=folder / "study"),
                      progress=progress)
    return path
