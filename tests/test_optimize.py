"""Design search: reproducible, resumable, failures recorded, same results on a Dask cluster
that loses a worker."""

import json
import os
import signal

import pytest

from pmwm_pin import InvalidInput
from pmwm_pin import optimize as opt
from pmwm_pin.cli import main

FAST = opt.EvaluationSettings(resolution=0.005, scan_step=0.02, collision=False, samples=41,
                              stiffness_spacing=0.1)


def config(**kw):
    base = {"samples": 6, "rounds": 1, "per_round": 2, "seed": 3, "settings": FAST}
    return opt.SearchConfig(**{**base, **kw})


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    path = tmp_path_factory.mktemp("serial") / "results.jsonl"
    cfg = config()
    return cfg, opt.search(cfg, path, opt.serial_runner(cfg)), path


def test_a_search_finds_designs_and_records_failures(serial):
    cfg, res, path = serial
    assert len(res.records) == 8
    assert res.best is not None and res.best["status"] == "ok"
    assert res.best in res.front
    ok = [r for r in res.records if r["status"] == "ok"]
    assert res.best == min(ok, key=lambda r: r["objectives"]["force"])
    for r in res.failures:
        assert r["reason"]
    lines = path.read_text().splitlines()
    assert json.loads(lines[0])["search"] == cfg.fingerprint() and len(lines) == 9
    for r in ok:  # every successful candidate has the three objectives
        assert r["objectives"]["margin"] > 0 and r["objectives"]["deflection"] > 0
        lo, hi = r["depth_band"]
        assert lo <= r["working_depth"] <= hi


def test_impossible_candidates_are_failures_not_crashes(tmp_path):
    cfg = config(bounds={"r_B": (0.3, 0.35), "r_P": (0.4, 0.5), "l_min": (0.8, 0.9),
                         "stroke": (0.6, 0.7)}, samples=3, rounds=0)
    res = opt.search(cfg, tmp_path / "r.jsonl", opt.serial_runner(cfg))
    assert res.best is None and len(res.failures) == 3
    assert all("r_P" in r["reason"] and "smaller than r_B" in r["reason"] for r in res.failures)


def test_the_search_is_reproducible_and_resumes(serial, tmp_path):
    cfg, full, _ = serial
    path = tmp_path / "results.jsonl"

    class Interrupted(Exception):
        pass

    count = {"n": 0}
    inner = opt.serial_runner(cfg)

    def flaky(cands, done):
        def stop_after_three(rec):
            done(rec)
            count["n"] += 1
            if count["n"] == 3:
                raise Interrupted

        inner(cands, stop_after_three)

    with pytest.raises(Interrupted):
        opt.search(cfg, path, flaky)
    assert len(path.read_text().splitlines()) == 1 + 3
    with path.open("a") as fh:  # an interruption in the middle of a line
        fh.write('{"id": "r0-00')
    resumed = opt.search(cfg, path, inner)
    assert resumed.records == full.records
    assert resumed.best == full.best and resumed.front == full.front
    # the cut line was dropped, not appended onto: every line is a record, each id once
    lines = [json.loads(line) for line in path.read_text().splitlines()]
    ids = [rec["id"] for rec in lines[1:]]
    assert len(ids) == len(set(ids)) == len(full.records)
    evaluated = []
    opt.search(cfg, path, lambda cands, done: evaluated.extend(cands))
    assert evaluated == []  # a third run evaluates nothing again
    with pytest.raises(InvalidInput, match="another search"):
        opt.search(config(seed=4), path, inner)


@pytest.mark.parametrize("line", ["{}", "[1, 2]", "null", '{"id": 5}', '"text"',
                                  '{"id": "r0-000", "status": "ok", "params": {}}',
                                  '{"id": "x", "status": "failed", "params": {}}'])
def test_a_results_line_that_is_not_a_record_is_named(tmp_path, capsys, line):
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
    from pmwm_pin.files import write_manifest

    write_manifest(out, "optimize", ["results.jsonl"])
    code = main(["optimize", "--serial", "--quiet", "--output", str(out)])
    err = capsys.readouterr().err
    assert code == 2 and "another search" in err and len(err.splitlines()) == 1
    assert (out / "results.jsonl").read_text() == "not json\n"


def test_pareto_front():
    def rec(i, m, f, d):
        return {"id": f"r0-{i:03d}", "status": "ok",
                "objectives": {"margin": m, "force": f, "deflection": d}}

    recs = [rec(0, 0.01, 10, 1), rec(1, 0.02, 12, 1), rec(2, 0.005, 11, 2),
            rec(3, 0.01, 10, 0.5), {"id": "r0-004", "status": "failed"}]
    assert [r["id"] for r in opt.pareto(recs)] == ["r0-001", "r0-003"]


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
        assert client.run(os.getpid) != pids  # the nanny restarted the killed worker
    finally:
        cluster = client.cluster
        client.close()
        cluster.close()
    assert res.records == full.records
    assert res.best == full.best


def test_search_config_is_validated():
    with pytest.raises(InvalidInput, match="objective"):
        opt.SearchConfig(objective="beauty")
    with pytest.raises(InvalidInput, match="bounds.r_B"):
        opt.SearchConfig(bounds={"r_B": (0.5, 0.4)})
    with pytest.raises(InvalidInput, match="bounds.rB"):
        opt.SearchConfig(bounds={"rB": (0.4, 0.5)})


def test_cli_optimize_serial(tmp_path, capsys):
    code = main(["optimize", "--serial", "--samples", "3", "--rounds", "0", "--seed", "1",
                 "--output", str(tmp_path), "--no-study"])
    captured = capsys.readouterr()
    assert code == 0 and "3 candidates" in captured.out
    assert "candidates: 100%" in captured.err and "3/3" in captured.err  # the progress bar
    # resumed: nothing is evaluated again, the bar counts the records found
    assert main(["optimize", "--serial", "--samples", "3", "--rounds", "0", "--seed", "1",
                 "--output", str(tmp_path), "--no-study"]) == 0
    captured = capsys.readouterr()
    assert "3 candidates" in captured.out and "3/3" in captured.err
    best = json.loads((tmp_path / "best.json").read_text())
    assert best["evaluated"] == 3
    if best["best"] is not None:
        assert (tmp_path / "winner.urdf").read_text().startswith("<?xml")
    assert main(["optimize", "--serial", "--bound-r-B", "0.6", "0.5", "--output",
                 str(tmp_path / "x")]) == 2
    assert "bounds.r_B" in capsys.readouterr().err
