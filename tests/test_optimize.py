"""Design search: the fast evaluation equals the reference one; NSGA-II and the Latin
hypercube are reproducible and resumable, failures are recorded with their reasons and
violations, the hypervolume is right, and a Dask cluster that loses a worker gives the
serial results."""

import json
import math
import os
import signal
from itertools import product

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pmwm_pin import InvalidInput
from pmwm_pin.cli import main
from pmwm_pin.design.parameters import Design
from pmwm_pin.task import Task
from pmwm_pin.tasks import optimize as opt

FAST = Task(resolution=0.005, scan_step=0.02, collision=False, samples=41,
                              stiffness_spacing=0.1)


def config(**kw):
    base = {"method": "nsga2", "evaluations": 20, "population": 8, "seed": 3,
            "task": FAST}
    return opt.SearchConfig(**{**base, **kw})


def same(a, b):
    """Records equal but for their evaluation times."""
    def strip(recs):
        return [{k: v for k, v in r.items() if k != "seconds"} for r in recs]
    return strip(a) == strip(b)


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    path = tmp_path_factory.mktemp("serial") / "results.jsonl"
    cfg = config()
    return cfg, opt.search(cfg, path, opt.serial_runner(cfg)), path


def test_the_fast_evaluation_equals_the_reference_one():
    """Template model vs xacro-rendered model, at the study's resolution, on fixed candidates
    of all eight parameters (some meet the workspace, some do not)."""
    cfg = opt.SearchConfig(method="lhs", parameters=opt.PARAMETERS, evaluations=6, seed=11)
    cands = opt.lhs_candidates(cfg) + [("r1-00000", {"r_B": 0.5, "r_P": 0.25, "l_min": 0.9,
                                                     "stroke": 0.8})]
    statuses = set()
    for cid, params in cands:
        fast = opt.evaluate_candidate(cid, params, cfg.base, cfg.task)
        ref = opt.evaluate_candidate(cid, params, cfg.base, cfg.task, reference=True)
        assert fast.keys() == ref.keys() and fast["status"] == ref["status"], (fast, ref)
        statuses.add(fast["status"])
        assert fast["reason"] == ref["reason"]
        if fast["status"] == "ok":
            assert fast["binding"] == ref["binding"]
            np.testing.assert_allclose(fast["depth_band"], ref["depth_band"], rtol=0, atol=1e-9)
            assert abs(fast["working_depth"] - ref["working_depth"]) <= 1e-9
            for key in opt.OBJECTIVES:
                a, b = fast["objectives"][key], ref["objectives"][key]
                assert abs(a - b) <= 1e-9 * max(1.0, abs(b)), (key, a, b)
        else:
            assert abs(fast["violation"] - ref["violation"]) <= 1e-9
    assert statuses == {"ok", "failed"}


def test_a_search_finds_designs_and_records_failures(serial):
    cfg, res, path = serial
    assert len(res.records) == 20
    assert [opt.order(r) for r in res.records] == sorted(opt.order(r) for r in res.records)
    assert res.best is not None and res.best in res.front
    ok = [r for r in res.records if r["status"] == "ok"]
    assert res.best == min(ok, key=lambda r: r["objectives"]["force"])
    assert res.failures, "the default bounds hold designs that miss the workspace"
    for r in res.failures:
        assert r["reason"] and r["violation"] > 0
    lines = path.read_text().splitlines()
    assert json.loads(lines[0])["search"] == cfg.fingerprint() and len(lines) == 21
    for r in ok:
        o = r["objectives"]
        assert o["margin"] > 0 and o["force"] > 0 and o["deflection"] > 0 and o["torque"] > 0
        lo, hi = r["depth_band"]
        assert lo <= r["working_depth"] <= hi
        for k, v in r["params"].items():
            lo, hi = cfg.range_of(k)
            assert lo <= v <= hi and v == round(v, 6)


def test_the_motor_torque_is_the_drive_trains_of_the_peak_effort():
    """Independent route: efforts along the screw motion through the drive formula."""
    from pmwm_pin import load
    from pmwm_pin.analysis.screw import screw_motion

    rec = opt.evaluate_candidate("r0-00000", {}, Design.case("II"), FAST)
    design = Design.case("II")
    motion = screw_motion(load(design), rec["working_depth"], samples=FAST.samples)
    leg = np.abs(motion.efforts[:, :3]).max() * design.leg_screw_lead / (
        2 * math.pi * design.leg_gear_ratio * design.leg_efficiency)
    wrist = np.abs(motion.efforts[:, 3:]).max() / (design.wrist_gear_ratio
                                                   * design.wrist_efficiency)
    assert rec["objectives"]["torque"] == pytest.approx(max(leg, wrist), rel=1e-12)


def test_a_failing_design_is_recorded_with_its_reason(tmp_path):
    cfg = opt.SearchConfig(method="lhs", evaluations=3, seed=1, task=FAST,
                           bounds={"r_B": (0.3, 0.35), "r_P": (0.4, 0.5)})
    res = opt.search(cfg, tmp_path / "r.jsonl", opt.serial_runner(cfg))
    assert res.best is None and len(res.failures) == 3 and res.front == []
    assert all("r_P" in r["reason"] and "smaller than r_B" in r["reason"]
               and r["violation"] == 1.0 for r in res.failures)
    # a design whose bodies have no size, and one that misses the workspace by a distance
    bad = opt.evaluate_candidate("r0-00000", {"d6": 0.1}, Design(), FAST)
    assert bad["status"] == "failed" and "d6=0.1" in bad["reason"]
    far = opt.evaluate_candidate("r0-00001", {"stroke": 0.12}, Design(), FAST)
    assert far["status"] == "failed" and "desired workspace" in far["reason"]
    assert 0 < far["violation"] < 1


@pytest.mark.parametrize("method", ["nsga2", "lhs"])
def test_a_search_resumes_after_a_kill_with_the_same_records(serial, tmp_path, method):
    cfg = config(method=method)
    full = serial[1] if method == "nsga2" else opt.search(cfg, tmp_path / "full.jsonl",
                                                          opt.serial_runner(cfg))
    path = tmp_path / "results.jsonl"

    class Killed(Exception):
        pass

    count = {"n": 0}
    inner = opt.serial_runner(cfg)

    def killed_after_eleven(cands, done):
        def stop(rec):
            done(rec)
            count["n"] += 1
            if count["n"] == 11:  # in the middle of NSGA-II's second generation
                raise Killed

        inner(cands, stop)

    with pytest.raises(Killed):
        opt.search(cfg, path, killed_after_eleven)
    assert len(path.read_text().splitlines()) == 1 + 11
    with path.open("a") as fh:  # a kill in the middle of a line
        fh.write('{"id": "r1-0000')
    resumed = opt.search(cfg, path, inner)
    assert same(resumed.records, full.records)
    assert same(resumed.front, full.front)
    lines = [json.loads(line) for line in path.read_text().splitlines()]
    ids = [rec["id"] for rec in lines[1:]]
    assert len(ids) == len(set(ids)) == len(full.records)
    evaluated = []
    opt.search(cfg, path, lambda cands, done: evaluated.extend(cands))
    assert evaluated == []  # a third run evaluates nothing again
    with pytest.raises(InvalidInput, match="another search"):
        opt.search(config(method=method, seed=4), path, inner)


def test_an_nsga2_search_given_more_evaluations_continues(serial, tmp_path):
    cfg, full, _ = serial  # 20 evaluations, population 8
    path = tmp_path / "results.jsonl"
    first = opt.search(config(evaluations=12), path, opt.serial_runner(cfg))
    assert len(first.records) == 12 and same(first.records, full.records[:12])
    evaluated = []
    inner = opt.serial_runner(cfg)

    def counted(cands, done):
        evaluated.extend(cands)
        inner(cands, done)

    more = opt.search(cfg, path, counted)
    assert same(more.records, full.records) and len(evaluated) == 8
    fewer = opt.search(config(evaluations=6), path, counted)
    assert same(fewer.records, full.records[:6]) and len(evaluated) == 8


def test_more_evaluations_continue_a_search_of_the_default_population(tmp_path):
    """The default population follows the budget (200 -> 20, 400 -> 40): given more, the
    search keeps the population it was started with, as the README promises."""
    path = tmp_path / "results.jsonl"
    started = config(evaluations=200, population=None)
    opt.ResultsFile(path, started.fingerprint())  # the file a first run leaves
    more = opt.continuing(config(evaluations=400, population=None), path)
    assert more.pop_size == started.pop_size == 20 and more.evaluations == 400
    assert opt.ResultsFile.check(path, more.fingerprint()) == {}  # the same search
    other = opt.continuing(config(evaluations=400, population=None, seed=9), path)
    assert other.population is None  # another search stays another
    with pytest.raises(InvalidInput, match="another search"):
        opt.ResultsFile.check(path, other.fingerprint())
    given = config(evaluations=400, population=30)
    assert opt.continuing(given, path) is given  # a population given is the user's
    assert opt.continuing(config(evaluations=400, population=None), tmp_path / "none") \
        .population is None


def test_a_record_with_other_parameters_is_refused(serial, tmp_path):
    cfg, _, source = serial
    lines = source.read_text().splitlines()
    rec = json.loads(lines[1])
    rec["params"]["r_B"] += 0.01
    path = tmp_path / "results.jsonl"
    path.write_text("\n".join([lines[0], json.dumps(rec)]) + "\n")
    with pytest.raises(InvalidInput, match="other parameters"):
        opt.search(cfg, path, opt.serial_runner(cfg))


@pytest.mark.parametrize("line", ["{}", "[1, 2]", "null", '{"id": 5}', '"text"',
                                  '{"id": "r0-00000", "status": "ok", "params": {}}',
                                  '{"id": "r0-00000", "status": "ok", "params": {}, '
                                  '"objectives": {"margin": 1, "force": 1, "deflection": 1}}',
                                  '{"id": "x", "status": "failed", "params": {}}'])
def test_a_results_line_that_is_not_a_record_is_named(tmp_path, line):
    cfg = config()
    path = tmp_path / "results.jsonl"
    path.write_text(json.dumps({"search": cfg.fingerprint()}) + "\n" + line + "\n")
    before = path.read_text()
    with pytest.raises(InvalidInput, match="line 2 is not a candidate record"):
        opt.search(cfg, path, opt.serial_runner(cfg))
    assert path.read_text() == before


def test_a_foreign_results_file_is_refused_before_any_work(tmp_path, capsys):
    out = tmp_path / "o"
    out.mkdir()
    (out / "results.jsonl").write_text("not json\n")
    from pmwm_pin.support.folders import write_manifest

    write_manifest(out, "optimize", ["results.jsonl"])
    code = main(["optimize", "--serial", "--quiet", "--output", str(out)])
    err = capsys.readouterr().err
    assert code == 2 and "another search" in err and len(err.splitlines()) == 1
    assert (out / "results.jsonl").read_text() == "not json\n"


def rec(i, margin, force, deflection, torque):
    return {"id": f"r0-{i:05d}", "status": "ok", "objectives": {
        "margin": margin, "force": force, "deflection": deflection, "torque": torque}}


def test_pareto_front():
    recs = [rec(0, 0.01, 10, 1, 5), rec(1, 0.02, 12, 1, 5), rec(2, 0.005, 11, 2, 6),
            rec(3, 0.01, 10, 0.5, 5), rec(4, 0.001, 9, 3, 7), {"id": "r0-00005",
                                                                "status": "failed"}]
    assert [r["id"] for r in opt.pareto(recs)] == ["r0-00001", "r0-00003", "r0-00004"]


@settings(max_examples=200, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(1, 60), st.integers(1, 4))
def test_nondominated_is_the_definition(seed, n, levels):
    """Against every pair compared, with many ties (a few levels a coordinate)."""
    from pmwm_pin.tasks.optimize.front import nondominated

    pts = np.random.default_rng(seed).integers(0, levels + 1, (n, 4)).astype(float)
    dominated = [any((q <= p).all() and (q < p).any() for q in pts) for p in pts]
    assert nondominated(pts).tolist() == [not d for d in dominated]


def test_the_hypervolume_against_a_grid_count():
    """Independent route: the fraction of a fine grid of the scaled box that is dominated."""
    rng = np.random.default_rng(5)
    ideal = {"margin": 0.2, "force": 0.0, "deflection": 0.0, "torque": 0.0}
    reference = {"margin": 0.0, "force": 10.0, "deflection": 1.0, "torque": 4.0}
    recs = [rec(i, *row) for i, row in enumerate(rng.uniform([-0.05, 0, 0, 0],
                                                             [0.25, 12, 1.2, 5], (12, 4)))]
    hv = opt.hypervolume(recs, ideal, reference)
    pts = np.maximum(np.array([[(0.2 - r["objectives"]["margin"]) / 0.2,
                                r["objectives"]["force"] / 10, r["objectives"]["deflection"],
                                r["objectives"]["torque"] / 4] for r in recs]), 0)
    axis = (np.arange(24) + 0.5) / 24
    grid = np.array(list(product(axis, repeat=4)))
    dominated = np.zeros(len(grid), bool)
    for p in pts:
        dominated |= np.all(grid >= p, axis=1)
    assert hv == pytest.approx(dominated.mean(), abs=0.02)
    assert 0 < hv < 1
    assert opt.hypervolume(recs[:1], ideal, reference) <= hv
    assert opt.hypervolume([], ideal, reference) == 0.0


def test_nsga2_beats_the_latin_hypercube_at_an_equal_budget(tmp_path):
    budget = {"evaluations": 120, "population": 20, "seed": 0, "task": FAST,
              "parameters": opt.PARAMETERS}
    results = {}
    for method in ("nsga2", "lhs"):
        cfg = opt.SearchConfig(method=method, **budget)
        res = opt.search(cfg, tmp_path / f"{method}.jsonl", opt.serial_runner(cfg))
        results[method] = opt.hypervolume(res.records, cfg.ideal, cfg.reference)
    assert results["nsga2"] >= results["lhs"] > 0, results


def test_a_dask_cluster_that_loses_a_worker_gives_the_serial_results(serial, tmp_path):
    cfg, full, _ = serial
    client = opt.local_client(2)
    try:
        pids = client.run(os.getpid)
        killed = []

        def kill_one(rec):
            if not killed:
                victim = sorted(pids.items())[0]
                os.kill(victim[1], signal.SIGKILL)
                killed.append(victim)

        res = opt.search(cfg, tmp_path / "results.jsonl", opt.dask_runner(cfg, client),
                         progress=kill_one)
        assert killed
        client.wait_for_workers(2, timeout=120)  # the nanny restarts the killed worker
        assert client.run(os.getpid) != pids
        # every worker, the restarted one too, started with one thread and the malloc settings
        threads = client.run(lambda: {k: os.environ.get(k) for k in opt.run.WORKER_THREADS})
        assert list(threads.values()) == [opt.run.WORKER_THREADS] * 2
        assert opt.run.workers_without_malloc(client) == []
        # and without the dashboard's diagnostics (no profiler thread sampling the work)
        def diagnostics(dask_worker):
            import dask

            return ({k: dask.config.get(k) for k in opt.run.QUIET_DIAGNOSTICS},
                    "profile" in dask_worker.periodic_callbacks)
        assert list(client.run(diagnostics).values()) == [
            (opt.run.QUIET_DIAGNOSTICS, False)] * 2
    finally:
        cluster = client.cluster
        client.close()
        cluster.close()
    assert same(res.records, full.records)
    assert same([res.best], [full.best])


def _records(path):
    """The records of a results file (its first line is the search's fingerprint)."""
    return sorted((json.loads(line) for line in path.read_text().splitlines()[1:]),
                  key=opt.order)


def test_the_cli_runs_on_a_cluster_of_ones_own_and_leaves_it_running(tmp_path, capsys,
                                                                    monkeypatch):
    from distributed import Client, LocalCluster

    # a cluster started as Dask starts it: its workers lack the malloc settings (which a
    # local cluster's nannies leave in this process's environment: Dask's pre-spawn caveat)
    for name in opt.run.WORKER_MALLOC:
        monkeypatch.delenv(name, raising=False)
    cluster = LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                           dashboard_address=None)
    argv = ["optimize", "--method", "lhs", "--evaluations", "3", "--seed", "2", "--no-study"]
    try:
        assert main(argv + ["--scheduler", cluster.scheduler_address,
                            "--output", str(tmp_path / "dask")]) == 0
        err = capsys.readouterr().err
        assert "pmwm: note: 1 worker(s)" in err and "MALLOC_TRIM_THRESHOLD_=268435456" in err
        with Client(cluster) as client:  # the command closed its client, not the cluster
            assert len(client.run(os.getpid)) == 1
            assert opt.run.workers_without_malloc(client) == sorted(client.run(os.getpid))
    finally:
        cluster.close()
    assert main(argv + ["--serial", "--quiet", "--output", str(tmp_path / "serial")]) == 0
    assert same(_records(tmp_path / "dask" / "results.jsonl"),
                _records(tmp_path / "serial" / "results.jsonl"))
    assert len(_records(tmp_path / "serial" / "results.jsonl")) == 3


def test_an_unreachable_scheduler_is_one_line_and_exit_2(tmp_path, capsys):
    assert main(["optimize", "--scheduler", "tcp://127.0.0.1:9", "--quiet",
                 "--output", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("pmwm: error: --scheduler: cannot reach tcp://127.0.0.1:9")
    assert err.count("\n") == 1 and not (tmp_path / "o").exists()


def test_search_config_is_validated():
    with pytest.raises(InvalidInput, match="objective"):
        opt.SearchConfig(objective="beauty")
    with pytest.raises(InvalidInput, match="method"):
        opt.SearchConfig(method="random")
    with pytest.raises(InvalidInput, match="bounds.r_B"):
        opt.SearchConfig(bounds={"r_B": (0.5, 0.4)})
    with pytest.raises(InvalidInput, match="bounds.rB"):
        opt.SearchConfig(bounds={"rB": (0.4, 0.5)})
    with pytest.raises(InvalidInput, match="bounds.spherical_limit"):
        opt.SearchConfig(bounds={"spherical_limit": (0.2, 2.0)})
    with pytest.raises(InvalidInput, match="parameters"):
        opt.SearchConfig(parameters=("r_B", "r_B"))
    with pytest.raises(InvalidInput, match="parameters"):
        opt.SearchConfig(parameters=("height",))
    with pytest.raises(InvalidInput, match="reference.force"):
        opt.SearchConfig(reference={**opt.REFERENCE_POINT, "force": -1.0})
    with pytest.raises(InvalidInput, match="population"):
        opt.SearchConfig(population=2)


def test_cli_optimize_serial(tmp_path, capsys):
    argv = ["optimize", "--serial", "--evaluations", "8", "--population", "4", "--seed", "1",
            "--parameters", "all", "--output", str(tmp_path), "--no-study"]
    code = main(argv)
    captured = capsys.readouterr()
    assert code == 0 and "nsga2: 8 candidates over r_B, r_P, l_min, stroke, d4, d5, d6, " \
        "spherical_limit" in captured.out
    assert "candidates: 100%" in captured.err and "8/8" in captured.err  # the progress bar
    # resumed: nothing is evaluated again, the bar counts the records found
    assert main(argv) == 0
    captured = capsys.readouterr()
    assert "8 candidates" in captured.out and "8/8" in captured.err
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["method"] == "nsga2" and summary["evaluations"] == 8
    assert summary["parameters"] == list(opt.PARAMETERS)
    assert summary["reference_point"] == opt.REFERENCE_POINT
    assert [r["evaluations"] for r in summary["hypervolume"]["per_generation"]] == [4, 8]
    assert summary["hypervolume"]["final"] == summary["hypervolume"]["per_generation"][-1][
        "hypervolume"]
    assert summary["seconds_per_candidate"] > 0
    assert (tmp_path / "hypervolume.png").stat().st_size > 0
    if summary["pareto"]:
        assert (tmp_path / "pareto.png").exists() and (tmp_path / "parallel.png").exists()
        assert (tmp_path / "winner.urdf").read_text().startswith("<?xml")
    for bad, flag in ((["--bound-r-B", "0.6", "0.5"], "--bound-r-B"),
                      (["--parameters", "r_B,height"], "--parameters"),
                      (["--reference", "force=x"], "--reference"),
                      (["--reference", "speed=1"], "--reference"),
                      (["--bound-spherical-limit", "0.1", "3"], "--bound-spherical-limit")):
        assert main(["optimize", "--serial", *bad, "--output", str(tmp_path / "x")]) == 2
        err = capsys.readouterr().err
        assert flag in err and len(err.splitlines()) == 1
    assert not (tmp_path / "x").exists()


def test_a_bound_given_adds_its_parameter(tmp_path, capsys):
    code = main(["optimize", "--serial", "--quiet", "--no-study", "--method", "lhs",
                 "--evaluations", "2", "--bound-d6", "0.2", "0.3", "--output", str(tmp_path)])
    assert code == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["parameters"] == ["r_B", "r_P", "l_min", "stroke", "d6"]
    assert summary["bounds"]["d6"] == [0.2, 0.3]


def test_a_zero_hypervolume_says_which_reference_point_no_design_beats(tmp_path, capsys):
    base = ["optimize", "--serial", "--quiet", "--no-study", "--method", "lhs",
            "--evaluations", "3", "--seed", "1"]
    assert main([*base, "--output", str(tmp_path / "a")]) == 0
    out = capsys.readouterr().out
    summary = json.loads((tmp_path / "a" / "summary.json").read_text())
    assert summary["hypervolume"]["final"] > 0
    assert "no design beats the reference point" not in out
    front = len(summary["pareto"])
    assert f"Pareto set: {front} design{'' if front == 1 else 's'}\n" in out
    assert main([*base, "--reference", "force=1000", "--output", str(tmp_path / "b")]) == 0
    out = capsys.readouterr().out
    summary = json.loads((tmp_path / "b" / "summary.json").read_text())
    assert summary["hypervolume"]["final"] == 0.0
    assert ("(no design beats the reference point on every objective: margin 0.0 mm, peak "
            "leg force 1.00 kN, deflection 10.000 mm, peak static motor torque 50.00 N·m; "
            "--reference moves it)") in out


def test_a_local_cluster_is_quiet_when_dasks_default_port_is_taken(tmp_path):
    """Another cluster's dashboard on 8787: ``--quiet`` still prints nothing on stderr."""
    import socket
    import subprocess
    import sys

    held = socket.socket()
    try:
        held.bind(("127.0.0.1", 8787))
        held.listen()
    except OSError:  # already taken by something else: the case at hand all the same
        pass
    try:
        out = subprocess.run([sys.executable, "-m", "pmwm_pin.cli", "optimize", "--method", "lhs",
                              "--evaluations", "2", "--workers", "1", "--no-study", "--quiet",
                              "--output", str(tmp_path / "o")], capture_output=True, text=True,
                             timeout=600)
    finally:
        held.close()
    assert out.returncode == 0 and out.stderr == "", out.stderr


def test_the_hypervolume_legend_names_only_what_is_drawn(tmp_path, monkeypatch):
    """A Latin hypercube has no generations: no curve of them, none in the legend."""
    import pmwm_pin.outputs.figures as figs
    from pmwm_pin.tasks.optimize.outcome import hypervolume_figure

    drawn = {}

    def keep(fig, path):
        drawn["legend"] = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
        drawn["lines"] = len(fig.axes[0].lines)
        return path

    monkeypatch.setattr(figs, "save_figure", keep)
    rows = [{"evaluations": 100, "hypervolume": 0.2}, {"evaluations": 200, "hypervolume": 0.3}]
    hypervolume_figure({"per_100_evaluations": rows, "per_generation": [], "final": 0.3},
                       tmp_path / "hv.png")
    assert drawn == {"legend": ["every 100 evaluations"], "lines": 1}
    hypervolume_figure({"per_100_evaluations": rows, "per_generation": rows, "final": 0.3},
                       tmp_path / "hv.png")
    assert drawn["legend"] == ["after each generation", "every 100 evaluations"]


def test_candidates_go_to_the_workers_in_shrinking_batches():
    """Guided self-scheduling: every candidate once, in order, tasks never growing, the
    generation's tail single candidates, and far fewer tasks than candidates."""
    from pmwm_pin.tasks.optimize.run import batches

    for n, workers in ((1, 2), (7, 2), (40, 2), (100, 4), (1000, 2)):
        candidates = [(f"c{k}", {}) for k in range(n)]
        groups = batches(candidates, workers)
        assert [c for g in groups for c in g] == candidates
        sizes = [len(g) for g in groups]
        assert sizes == sorted(sizes, reverse=True) and sizes[-1] == 1
        assert len(groups) <= max(n, 2 * workers * (1 + np.log(max(n, 1))))
    assert len(batches([(f"c{k}", {}) for k in range(40)], 2)) == 14
