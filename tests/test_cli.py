import json
import math
import os
import re
import signal
import subprocess
import sys
import time

import pinocchio as pin
import pytest

from pmwm_pin.cli import main


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_urdf_writes_a_loadable_file(tmp_path, capsys):
    target = tmp_path / "pmwm_II.urdf"
    code, out, _ = run(capsys, "urdf", "--case", "II", "-o", str(target))
    assert code == 0 and str(target) in out
    model = pin.buildModelFromXML(target.read_text())
    upper = model.upperPositionLimit
    assert upper[model.idx_qs[model.getJointId("leg1_slide")]] == pytest.approx(1.7)


def test_urdf_with_explicit_parameters(tmp_path, capsys):
    target = tmp_path / "custom.urdf"
    code, _, _ = run(capsys, "urdf", "--r-B", "0.45", "--stroke", "0.6",
                     "--universal-range", "-0.3", "0.3", "-o", str(target))
    assert code == 0
    model = pin.buildModelFromXML(target.read_text())
    jid = model.getJointId("leg1_sx")  # B_1 in {0} (the root ``ground`` carries the tilt)
    base = model.frames[model.getFrameId("base_link")].placement
    assert base.actInv(model.jointPlacements[jid]).translation == pytest.approx([0.45, 0, 0])
    upper = model.upperPositionLimit
    assert upper[model.idx_qs[model.getJointId("leg2_slide")]] == pytest.approx(1.5)
    assert upper[model.idx_qs[model.getJointId("leg3_uy")]] == 0.3


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["urdf", "--case", "IV"], "case='IV'"),
        (["urdf", "--r-B", "-0.5"], "r_B=-0.5"),
        (["urdf", "--l-min", "nan"], "l_min=nan"),
        (["urdf", "--spherical-range", "0.4", "-0.4"], "spherical_range"),
        (["urdf", "--r_B", "0.5"], "--r_B"),
        (["urdf", "--stroke", "abc"], "--stroke"),
    ],
)
def test_bad_input_exits_2_with_one_line_and_writes_nothing(tmp_path, capsys, argv, needle):
    target = tmp_path / "out.urdf"
    target.write_text("previous content")
    code, out, err = run(capsys, *argv, "-o", str(target))
    assert code == 2
    assert out == ""
    assert len(err.strip().splitlines()) == 1 and needle in err
    assert "Traceback" not in err
    assert target.read_text() == "previous content"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.urdf"]


def test_missing_output_folder_is_one_line(tmp_path, capsys):
    code, _, err = run(capsys, "urdf", "-o", str(tmp_path / "none" / "x.urdf"))
    assert code == 2 and "does not exist" in err and len(err.splitlines()) == 1


def test_console_script_runs_and_fails_cleanly(tmp_path):
    exe = [sys.executable, "-m", "pmwm_pin.cli"]
    ok = subprocess.run([*exe, "urdf", "--case", "I"], capture_output=True, text=True)
    assert ok.returncode == 0 and "<robot" in ok.stdout
    bad = subprocess.run([*exe, "urdf", "--case", "X"], capture_output=True, text=True)
    assert bad.returncode == 2 and bad.stderr.count("\n") == 1


def test_ik_and_fk_round_trip_through_json(capsys):
    code, out, _ = run(capsys, "fk", "--case", "II", "--actuated", "1.3", "1.25", "1.35", "0.1",
                       "0.8", "-0.2", "--json")
    assert code == 0
    fk = json.loads(out)
    rot = [x for row in fk["rotation"] for x in row]
    code, out, _ = run(capsys, "ik", "--case", "II", "--position", *map(str, fk["position"]),
                       "--rotation", *map(repr, rot), "--json")
    assert code == 0
    ik = json.loads(out)
    assert list(ik["a"].values()) == pytest.approx([1.3, 1.25, 1.35, 0.1, 0.8, -0.2], abs=1e-9)


def test_ik_table_and_unreachable(capsys):
    code, out, _ = run(capsys, "ik", "--position", "0.1", "0", "1.6")
    assert code == 0 and "leg1_slide" in out and "wrist_pitch" in out
    code, out, err = run(capsys, "ik", "--position", "0.1", "0", "2.6")
    assert code == 2 and "unreachable" in err and "leg1_slide" in err and "> 1.7000 m" in err
    code, _, err = run(capsys, "ik", "--position", "0", "0", "1.6", "--rotation",
                       *(["1"] * 9))
    assert code == 2 and "not a rotation matrix" in err
    code, _, err = run(capsys, "fk", "--actuated", "1", "1", "1", "0", "0")
    assert code == 2 and "--actuated" in err


def test_fk_table_reports_degrees(capsys):
    code, out, _ = run(capsys, "fk", "--actuated", "1.3", "1.3", "1.3", "0", str(math.pi / 4), "0")
    assert code == 0 and "45.0000°" in out


def test_workspace_json_and_plot(tmp_path, capsys):
    png = tmp_path / "ws.png"
    code, out, _ = run(capsys, "workspace", "--case", "III", "--spacing", "0.06",
                       "--no-collision", "--json", "--plot", str(png))
    assert code == 0
    rep = json.loads(out)
    assert rep["meets_desired_workspace"] is True
    lo, hi = rep["depth_band"]
    assert lo < rep["working_depth"] < hi
    assert rep["volume_sweep"] > 0.3 and len(rep["sections"]) == 3
    assert all(v > 0 for v in rep["margins"].values())
    assert png.stat().st_size > 20_000


def test_workspace_bad_spacing(capsys):
    code, _, err = run(capsys, "workspace", "--spacing", "-1")
    assert code == 2 and "--spacing" in err


def test_dynamics_json_and_errors(tmp_path, capsys):
    png = tmp_path / "dyn.png"
    code, out, _ = run(capsys, "dynamics", "--case", "III", "--samples", "21", "--payload", "3",
                       "--json", "--plot", str(png))
    assert code == 0
    rep = json.loads(out)
    assert set(rep["parts"]) == {"gravity", "inertial", "payload", "process"}
    assert rep["requirements"]["legs"]["leg1"]["peak_force"] > 1000
    assert png.stat().st_size > 20_000
    code, _, err = run(capsys, "dynamics", "--feed", "0")
    assert code == 2 and "--feed" in err
    code, _, err = run(capsys, "dynamics", "--case", "I", "--samples", "5")
    assert code == 2 and "does not meet" in err


def test_dynamics_counts_its_samples_unless_quiet(capsys):
    code, _, err = run(capsys, "dynamics", "--samples", "30")
    states = [(int(a), int(b)) for a, b in re.findall(r"screw dynamics:[^\r\n]*?(\d+)/(\d+)",
                                                      err)]
    assert code == 0 and states and all(total == 30 for _, total in states)
    code, _, err = run(capsys, "dynamics", "--samples", "30", "--quiet")
    assert code == 0 and err == ""


# ---------------------------------------------------------------------------- malformed input
BAD_NUMBERS = ["nan", "inf", "-inf", "1e400", "abc", "", "1+2j", "-1", "1e300", "0x", "--"]
DESIGN_FLAGS = ["--r-B", "--r-P", "--l-min", "--stroke", "--d4", "--d5", "--d6", "--mount-tilt",
                "--m-rod", "--m-platform", "--m-spindle"]
CONFIGS = {  # study configuration files that must be refused, one line each
    "designs_int.toml": "designs = 5\n",
    "designs_list.yaml": "designs: [{r_B: 0.5}]\n",
    "int_key.yaml": "1: 2\n",
    "null_key.yaml": "null: 2\n",
    "output_int.toml": "output = 5\n",
    "range_scalar.toml": "[designs.x]\nspherical_range = 0.4\nspherical_upper = 0.5\n",
    "cases_string.toml": 'cases = "II"\n',
    "force_bool.toml": "force = true\n",
    "collision_no.toml": 'collision = "no"\n',
    "samples_float.toml": "samples = 11.5\n",
    "unknown.toml": "forse = 3\n",
    "design_str.yaml": "designs: {x: {r_B: '0.5'}}\n",
    "spacing_tiny.toml": "sweep_spacing = 1e-4\n",
    "top_list.yaml": "- 1\n- 2\n",
    "broken.toml": "cases = [\n",
}
BOUNDS = {
    "bounds_list.toml": "bounds = [1, 2]\n",
    "bounds_int.toml": "bounds = 5\n",
    "bounds_scalar.toml": "[bounds]\nr_B = 0.5\n",
    "bounds_inverted.toml": "[bounds]\nr_B = [0.6, 0.4]\n",
    "bounds_unknown.toml": "[bounds]\nd7 = [0.1, 0.2]\n",
    "bounds_angle.toml": "[bounds]\nspherical_limit = [0.1, 2.0]\n",
    "bounds_text.yaml": "bounds: {r_B: [a, b]}\n",
}

PROGRAMS = {  # CAM points for `nc` (no interpreter needed)
    "cam.csv": "x,y,z\n0,0,0\n20,0,0\n",
    "bad.csv": "x,y,z\n0,abc,0\n",
    "far.csv": "x,y,z\n0,0,0\n2e4,0,0\n",
    "nofeed.csv": "x,y,z,feed\n0,0,0,0\n",
}


def _malformed():
    cases = []
    for flag in DESIGN_FLAGS:
        for bad in BAD_NUMBERS:
            cases.append(["urdf", "-o", "out.urdf", flag, bad])
    for bad in (["0.5", "-0.5"], ["nan", "0.1"], ["-2", "2"], ["a", "b"], ["0.1"]):
        cases.append(["urdf", "-o", "out.urdf", "--spherical-range", *bad])
    cases += [["urdf", "--case", c, "-o", "out.urdf"] for c in ("IV", "", "ii i", "0")]
    cases += [
        ["urdf", "-o", "/nonexistent/x.urdf"], ["urdf", "-o", "mine"], ["urdf", "-o", "/dev/full"],
        ["urdf", "-o", "/proc/nope.urdf"], ["study", "--quiet", "--output", "/proc/x"],
        ["urdf", "--r_B", "0.5"], ["urdf", "--bogus"], [], ["nonsense"],
        ["ik"], ["ik", "--position", "0", "0"], ["ik", "--position", "nan", "0", "1.5"],
        ["ik", "--position", "0", "0", "1e400"], ["ik", "--position", "0", "0", "9"],
        ["ik", "--position", "0", "0", "1.6", "--rotation", *["1"] * 9],
        ["ik", "--position", "0", "0", "1.6", "--rotation", *["nan"] * 9],
        ["ik", "--position", "0", "0", "1.6", "--rpy", "nan", "0", "0"],
        ["ik", "--position", "0", "0", "1.6", "--rpy", "0", "0"],
        ["ik", "--position", "0", "0", "1.6", "--r-B", "1e300"],
        ["fk"], ["fk", "--actuated", "1.3", "1.3", "1.3", "0", "0"],
        ["fk", "--actuated", "1.3", "1.3", "nan", "0", "0", "0"],
        ["fk", "--actuated", "1e3", "1.3", "1.3", "0", "0", "0"],
        ["fk", "--actuated", "0", "0", "0", "0", "0", "0"],
        ["fk", "--actuated", "1.3", "1.3", "1.3", "0", "9", "0"],
    ]
    for bad in ("10", "1e-9", "-1", "nan", "0", "inf", "x"):
        cases.append(["workspace", "--spacing", bad])
    cases += [["workspace", "--plot", "/nonexistent/f.png"], ["workspace", "--plot", "f.jpg"],
              ["workspace", "--plot", "mine"]]
    for flag, values in (("--feed", ("0", "-1", "nan", "inf", "1e308")),
                         ("--force", ("nan", "inf", "1e308", "-1e308")),
                         ("--payload", ("-1", "nan", "1e9")),
                         ("--samples", ("1", "0", "-5", "2.5"))):
        cases += [["dynamics", flag, v] for v in values]
    cases += [["dynamics", "--payload", "3", "--payload-com", "nan", "0", "0"],
              ["dynamics", "--payload", "3", "--payload-com", "1e300", "0", "0"],
              ["dynamics", "--plot", "x.gif"], ["dynamics", "--plot", "/nonexistent/d.png"],
              ["dynamics", "--case", "I", "--samples", "5"]]
    opt = ["optimize", "--serial", "--quiet", "--no-study", "--output", "opt"]
    for flag, values in (("--workers", ("0", "-1")), ("--seed", ("-1", "1.5")),
                         ("--evaluations", ("0", "-3", "2.5")), ("--population", ("3", "-1")),
                         ("--method", ("random",)), ("--parameters", ("", "r_B,r_B", "x")),
                         ("--reference", ("force", "force=nan", "torque=1e300")),
                         ("--objective", ("speed",))):
        cases += [[*opt, flag, v] for v in values]
    for pair in (("0.6", "0.5"), ("nan", "1"), ("-1", "1"), ("0.5", "1e300")):
        cases.append([*opt, "--bound-r-B", *pair])
    cases += [[*opt, "--bound-spherical-limit", "0.2", "1.6"], [*opt, "--bound-d6", "0", "1"]]
    cases += [[*opt, "--bounds", name] for name in BOUNDS]
    cases += [[*opt, "--bounds", "missing.toml"], [*opt, "--bounds", "bounds.json"],
              ["optimize", "--serial", "--quiet", "--output", "mine"],
              ["optimize", "--serial", "--quiet", "--output", "mine.txt"],
              ["optimize", "--serial", "--quiet", "--output", "/nonexistent/o"]]
    study = ["study", "--quiet"]
    for flag, values in (("--force", ("1e308", "nan", "0", "-1")), ("--turns", ("0", "inf")),
                         ("--samples", ("1", "x")), ("--resolution", ("0", "1")),
                         ("--sweep-spacing", ("1e-4", "10", "0")),
                         ("--figure-spacing", ("0", "1e-9")), ("--feed", ("0", "nan"))):
        cases += [[*study, flag, v] for v in values]
    cases += [[*study, "--cases", "IV"], [*study, "--cases"],
              [*study, "--output", "."], [*study, "--output", "mine"],
              [*study, "--output", "mine.txt"], [*study, "--output", "/nonexistent/s"]]
    cases += [[*study, "--config", name] for name in CONFIGS]
    cases += [[*study, "--config", "missing.toml"]]
    cases += [["view", "--samples", "1"], ["view", "--html", "/nonexistent/x.html"],
              ["view", "--html", "mine"], ["view", "--colour-by", "taste"]]
    nc = ["nc", "cam.csv", "--output", "o"]  # no --quiet: no progress bar before the error
    cases += [[*nc, "--r-B", "nan"], [*nc, "--r-B", "3"], [*nc, "--l-min", "0.2"],
              [*nc, "--tolerance", "0"], [*nc, "--rapid", "nan"], [*nc, "--rotate", "1e9"],
              [*nc, "--origin", "0", "0", "1e300"], [*nc, "--wrench", "nan", "0", "0", "0", "0",
                                                    "0"],
              ["nc", "cam.csv", "--output", "mine"], ["nc", "cam.csv", "--output", "mine.txt"],
              ["nc", "missing.csv"], ["nc", "bad.csv"], ["nc", "far.csv"], ["nc", "nofeed.csv"],
              ["nc", "mine.txt"]]
    cases += [["dynamics", "--r-B", "3"], ["dynamics", "--d6", "0.1"]]
    return cases


MALFORMED = _malformed()


def _tree(folder):
    return sorted((str(p.relative_to(folder)), p.is_dir() or p.read_bytes())
                  for p in folder.rglob("*"))


def test_the_malformed_table_is_large():
    assert len(MALFORMED) >= 150 and len({tuple(c) for c in MALFORMED}) == len(MALFORMED)


@pytest.mark.parametrize("argv", MALFORMED, ids=lambda a: " ".join(a)[:70] or "(none)")
def test_malformed_command_lines_exit_2_with_one_line_and_write_nothing(
        tmp_path, monkeypatch, capsys, argv):
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "thesis.tex").write_text("the user's")
    (tmp_path / "mine.txt").write_text("the user's")
    (tmp_path / "bounds.json").write_text("{}")
    for name, text in {**CONFIGS, **BOUNDS, **PROGRAMS}.items():
        (tmp_path / name).write_text(text)
    monkeypatch.chdir(tmp_path)
    before = _tree(tmp_path)
    code = main(argv)
    out, err = capsys.readouterr()
    assert code == 2, (out, err)
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("pmwm: error: "), err
    assert "Traceback" not in err and ".tmp" not in err
    assert not re.search(r"\.\w+\.pmwm-", err)  # no temporary folder's name
    assert _tree(tmp_path) == before


def test_every_flag_has_a_help_text_with_its_default():

    from pmwm_pin.cli import build_parser

    parser = build_parser()
    for name, p in parser.commands.items():
        for action in p.flags:
            if "--help" in action.option_strings:
                continue
            assert action.help, (name, action.option_strings)
            if not action.required:
                assert "default" in action.help, (name, action.option_strings)


def _started(proc, folder, pattern, timeout=120):
    deadline = time.time() + timeout
    while time.time() < deadline:
        if any(folder.glob(pattern)):
            return True
        assert proc.poll() is None, proc.communicate()
        time.sleep(0.1)
    return False


@pytest.mark.parametrize(("sig", "code", "word"), [(signal.SIGINT, 130, "interrupted"),
                                                   (signal.SIGTERM, 143, "terminated")])
def test_a_stopped_study_exits_with_one_line_and_leaves_nothing(tmp_path, sig, code, word):
    proc = subprocess.Popen([sys.executable, "-m", "pmwm_pin.cli", "study", "--cases", "II",
                             "--output", "s"], cwd=tmp_path, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    assert _started(proc, tmp_path, ".s.pmwm-*/urdf")
    time.sleep(0.5)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == code
    assert err.strip().splitlines()[-1] == f"pmwm: {word}" and "Traceback" not in err
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(("sig", "code", "word"), [(signal.SIGINT, 130, "interrupted"),
                                                   (signal.SIGTERM, 143, "terminated")])
def test_a_signal_inside_a_callback_still_ends_the_run_with_one_line(monkeypatch, capsys, sig,
                                                                     code, word):
    """A handler that runs inside a weakref callback (as in importlib's module locks): Python
    would print the exception as "ignored" and go on; pmwm delivers it again instead."""
    import weakref

    import pmwm_pin.cli as cli

    def work(argv, flags):
        class Held:
            pass

        def callback(ref):  # what the handler does, at this moment
            signal.getsignal(sig)(sig, None)

        held = Held()
        ref = weakref.ref(held, callback)
        del held
        time.sleep(5)  # the signal, delivered again, cuts this short
        return 0 if ref() is None else 1

    monkeypatch.setattr(cli, "_run", work)
    start = time.monotonic()
    assert main(["study"]) == code
    assert time.monotonic() - start < 2
    assert capsys.readouterr().err.splitlines() == [f"pmwm: {word}"]


def test_an_interrupted_search_keeps_its_records_and_resumes(tmp_path):
    argv = [sys.executable, "-m", "pmwm_pin.cli", "optimize", "--serial", "--quiet",
            "--no-study", "--method", "lhs", "--evaluations", "6", "--output", "o"]
    proc = subprocess.Popen(argv, cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    results = tmp_path / "o" / "results.jsonl"
    deadline = time.time() + 120
    while time.time() < deadline and not (results.exists()
                                          and len(results.read_text().splitlines()) >= 2):
        assert proc.poll() is None, proc.communicate()
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130 and err.strip().splitlines()[-1] == "pmwm: interrupted"
    kept = results.read_text().splitlines()
    assert 2 <= len(kept) <= 7
    assert sorted(p.name for p in (tmp_path / "o").iterdir()) == [".pmwm-manifest.json",
                                                                  "results.jsonl"]
    res = subprocess.run(argv, cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    lines = results.read_text().splitlines()
    assert lines[:len(kept)] == kept and len(lines) == 7  # the search line and 6 records


def test_a_closed_pipe_ends_the_output_quietly():
    proc = subprocess.Popen([sys.executable, "-m", "pmwm_pin.cli", "urdf"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    proc.stdout.close()  # the reader went away (``pmwm urdf | head -1``)
    err = proc.stderr.read()
    assert proc.wait(timeout=60) == 141 and err == b""


def test_singular_configurations_are_reported(capsys):
    code, out, err = run(capsys, "fk", "--actuated", "1.3", "1.3", "1.3", "0", "0", "0",
                         "--json")
    assert code == 0 and "serial singularity" in err
    note = json.loads(out)["singularity"]
    assert note["serial"] is True and note["parallel"] is False
    assert note["sigma_min_serial"] < note["threshold"]
    code, out, err = run(capsys, "fk", "--actuated", "1.3", "1.3", "1.3", "0", "0.7", "0",
                         "--json")
    assert code == 0 and err == "" and json.loads(out)["singularity"]["serial"] is False


def test_a_short_fuzz_of_the_command_line_finds_nothing(tmp_path, capsys):
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parent.parent / "tools" / "fuzz.py"
    spec = importlib.util.spec_from_file_location("pmwm_fuzz", path)
    fuzz = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(fuzz)
    assert fuzz.run(seconds=4, seed=int(time.time()) % 1000 if not os.environ.get("CI")
                    else 3) == 0, capsys.readouterr().out


def test_each_command_records_every_flag_it_takes():
    """``Parser.flags`` (pmwm's record, not argparse's internals) holds each flag once, and
    every flag the help shows."""
    import re

    from pmwm_pin.cli import build_parser

    parser = build_parser()
    assert set(parser.commands) == {"urdf", "ik", "fk", "workspace", "dynamics", "study",
                                    "optimize", "export", "nc", "view", "simulate",
                                    "identify", "calibrate"}
    for name, p in parser.commands.items():
        options = [o for action in p.flags for o in action.option_strings]
        assert len(options) == len(set(options)), name
        shown = set(re.findall(r"(?<![\w-])(--[A-Za-z][\w-]*)", p.format_help()))
        assert shown <= set(options), (name, shown - set(options))


def test_a_signal_silences_a_dask_cluster_closing_at_exit():
    """A search stopped while its local cluster starts: the cluster closes at exit, after
    pmwm's one line; Dask's notes of that closing are silenced (the fuzz found them)."""
    import logging

    import distributed  # noqa: F401 - the search's import

    import pmwm_pin.cli as cli

    logger = logging.getLogger("distributed")
    before = logger.level
    try:
        logger.setLevel(logging.INFO)
        assert cli._reported(cli._Terminated(), {}) == 143
        assert logger.level == logging.CRITICAL
    finally:
        logger.setLevel(before)
