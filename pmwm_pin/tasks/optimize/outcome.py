"""What a search writes: ``summary.json``, the figures, the winner's URDF and study."""

from __future__ import annotations

from itertools import combinations
from pathlib import Path

import numpy as np

from pmwm_pin.support.files import write_atomic
from pmwm_pin.support.folders import add_to_manifest, check_output_folder, json_text
from pmwm_pin.tasks.optimize.evaluation import design_of
from pmwm_pin.tasks.optimize.front import history_marks, hypervolumes
from pmwm_pin.tasks.optimize.results import order
from pmwm_pin.tasks.optimize.run import SearchResult
from pmwm_pin.tasks.optimize.space import (
    OBJECTIVE_TABLE,
    OBJECTIVE_UNITS,
    OBJECTIVES,
    UNITS,
    SearchConfig,
)

#: How each objective is shown: (label with its unit, factor from SI).
_SHOWN = {k: (f"{o.label} [{o.shown_unit}]", o.factor) for k, o in OBJECTIVE_TABLE.items()}
FIGURES = ("pareto.png", "hypervolume.png", "parallel.png")
#: Every entry a search writes in its folder (none of them is overwritten unless it made it).
WRITES = ("results.jsonl", "summary.json", "winner.urdf", "study", *FIGURES)


def generation_ends(records: list[dict]) -> list[tuple[int, int]]:
    """(generation, evaluations so far) at the end of each generation (evaluation order)."""
    return [(order(rec)[0], n) for n, rec in enumerate(records, start=1)
            if n == len(records) or order(records[n])[0] != order(rec)[0]]


def summary(config: SearchConfig, result: SearchResult) -> dict:
    """The content of ``summary.json``."""
    recs = result.records
    every, ends = history_marks(len(recs)), generation_ends(recs)
    hv = hypervolumes(recs, every + [n for _, n in ends] + [len(recs)], config.ideal,
                      config.reference)
    return {"method": config.method, "parameters": list(config.parameters),
            "units": {k: UNITS[k] for k in config.parameters} | {
                f"objective {k}": u for k, u in OBJECTIVE_UNITS.items()},
            "bounds": {k: list(config.range_of(k)) for k in config.parameters},
            "seed": config.seed, "evaluations": len(recs), "failed": len(result.failures),
            "seconds_per_candidate": result.seconds_per_candidate,
            "objectives": dict(OBJECTIVES), "ideal_point": dict(config.ideal),
            "reference_point": dict(config.reference),
            "hypervolume": {"final": hv[len(recs)],
                            "per_100_evaluations": [{"evaluations": n, "hypervolume": hv[n]}
                                                    for n in every],
                            "per_generation": [{"generation": g, "evaluations": n,
                                                "hypervolume": hv[n]} for g, n in ends]},
            "objective": config.objective, "best": result.best, "pareto": result.front,
            "failures": [{"id": r["id"], "params": r["params"], "reason": r["reason"]}
                         for r in result.failures], "task": config.task.as_json()}


def write_outputs(config: SearchConfig, result: SearchResult, folder: Path, *,
                  study: bool = True, progress: bool = False) -> Path:
    """``summary.json``, the figures, the winner's URDF and its study; returns the summary."""
    from pmwm_pin.design.description import write_urdf

    check_output_folder(folder, "optimize", replace=False, writes=WRITES)
    folder.mkdir(exist_ok=True)
    content = summary(config, result)
    add_to_manifest(folder, "optimize", *WRITES[1:])
    hypervolume_figure(content["hypervolume"], folder / "hypervolume.png")
    if result.front:
        pareto_figure(result, folder / "pareto.png")
        parallel_figure(config, result, folder / "parallel.png")
    path = write_atomic(folder / "summary.json", json_text(content))
    if result.best is not None:
        winner = design_of(config.base, result.best["params"])
        write_urdf(winner, folder / "winner.urdf")
        if study:
            from pmwm_pin.tasks.study import StudyConfig, run_study

            run_study(StudyConfig(designs={"winner": winner}, task=config.task,
                                  output=folder / "study"),
                      progress=progress)
    return path


def _shown(records: list[dict], key: str) -> np.ndarray:
    label, factor = _SHOWN[key]
    return np.array([r["objectives"][key] * factor for r in records])


def pareto_figure(result: SearchResult, path: Path) -> Path:
    """Every pair of objectives: the designs that meet the workspace, the Pareto ones marked."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from pmwm_pin.outputs.figures import save_figure

    ok = [r for r in result.records if r["status"] == "ok"]
    pairs = list(combinations(OBJECTIVES, 2))
    fig, axes = plt.subplots(2, 3, figsize=(13, 7.5))
    for ax, (a, b) in zip(axes.ravel(), pairs, strict=True):
        ax.scatter(_shown(ok, a), _shown(ok, b), s=8, c="0.7", label="meets the workspace")
        ax.scatter(_shown(result.front, a), _shown(result.front, b), s=18, c="tab:red",
                   label="Pareto (all four objectives)")
        ax.set_xlabel(_SHOWN[a][0])
        ax.set_ylabel(_SHOWN[b][0])
        ax.set_title(f"{a} vs {b}")
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=8)
    fig.suptitle(f"{len(ok)} of {len(result.records)} designs meet the desired workspace; "
                 f"{len(result.front)} are Pareto-optimal")
    fig.tight_layout()
    return save_figure(fig, path)


def hypervolume_figure(hv: dict, path: Path) -> Path:
    """The hypervolume against the number of evaluations."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from pmwm_pin.outputs.figures import save_figure

    rows, gens = hv["per_100_evaluations"], hv["per_generation"]
    fig, ax = plt.subplots(figsize=(7, 4.5))
    if gens:  # NSGA-II's generations; a Latin hypercube has none
        ax.plot([r["evaluations"] for r in gens], [r["hypervolume"] for r in gens], "-",
                lw=1, label="after each generation")
    ax.plot([r["evaluations"] for r in rows], [r["hypervolume"] for r in rows], "o", ms=4,
            label="every 100 evaluations")
    ax.legend(fontsize=8)
    ax.set_xlabel("evaluations")
    ax.set_ylabel("hypervolume (scaled box, 0 … 1)")
    ax.set_title(f"hypervolume: {hv['final']:.4f} after {rows[-1]['evaluations']} evaluations")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return save_figure(fig, path)


def parallel_figure(config: SearchConfig, result: SearchResult, path: Path) -> Path:
    """Parallel coordinates of the Pareto designs: parameters (within bounds), objectives."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import LineCollection

    from pmwm_pin.outputs.figures import save_figure

    front = result.front
    columns, labels = [], []
    for k in config.parameters:
        lo, hi = config.range_of(k)
        columns.append((np.array([r["params"][k] for r in front]) - lo) / (hi - lo))
        labels.append(f"{k} [{UNITS[k]}]\n{lo:.3g} … {hi:.3g}")
    for k, sense in OBJECTIVES.items():
        v = _shown(front, k)
        span = v.max() - v.min()
        columns.append((v - v.min()) / span if span > 0 else np.full(len(v), 0.5))
        better = "higher" if sense == "max" else "lower"
        labels.append(f"{_SHOWN[k][0]}\n{v.min():.3g} … {v.max():.3g}\n({better} is better)")
    data = np.column_stack(columns)
    colour = _shown(front, config.objective)
    fig, ax = plt.subplots(figsize=(max(10, 1.9 * data.shape[1]), 5.5))
    cmap = plt.get_cmap("viridis")
    span = np.ptp(colour) or 1.0
    x = np.broadcast_to(np.arange(data.shape[1], dtype=float), data.shape)
    ax.add_collection(LineCollection(np.stack([x, data], axis=2),  # one polyline a design
                                     colors=cmap((colour - colour.min()) / span), alpha=0.7))
    ax.autoscale_view()
    ax.set_xticks(range(data.shape[1]), labels, fontsize=8)
    ax.set_ylabel("within bounds (parameters), within the front (objectives)")
    ax.set_title(f"{len(front)} Pareto designs, coloured by {_SHOWN[config.objective][0]}")
    ax.grid(alpha=0.3, axis="x")
    sm = plt.cm.ScalarMappable(cmap=cmap, norm=plt.Normalize(colour.min(), colour.max()))
    fig.colorbar(sm, ax=ax, label=_SHOWN[config.objective][0])
    fig.tight_layout()
    return save_figure(fig, path)
