"""The surfaces a user brings files to, at their edges (issue 27).

Every malformed case of ``tools/malformed.py`` (damaged bundles, NC programs, CAM CSVs,
results files, study configurations; at least 30 each) keeps the rule written there, and
signals at any moment of the long commands end them with one line, their children and
temporary files included.
"""

import importlib.util
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import pmwm_pin
from pmwm_pin.task import Task
from pmwm_pin.tasks import nc

ROOT = Path(__file__).resolve().parent.parent


def _tool(name):
    spec = importlib.util.spec_from_file_location(f"pmwm_{name}", ROOT / "tools" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


M = _tool("malformed")


def test_each_surface_has_at_least_30_malformed_cases():
    for cases in (M.BUNDLE_DAMAGES, M.NC_PROGRAMS, M.CSV_FILES, M.TOOL_TABLES, M.STUDY_CONFIGS,
                  M.REFERENCE_TABLES, M.LOGS, M.MEASUREMENTS, M.CALIBRATIONS,
                  M.results_damages('{"search": "s"}', OK_RECORD, FAILED_RECORD), SIGNAL_CASES):
        assert len(cases) >= 30
        assert len({c[:3] if c in SIGNAL_CASES else c[0] for c in cases}) == len(cases)


# ---------------------------------------------------------------------------- bundles
@pytest.fixture(scope="module")
def good_bundle(tmp_path_factory):
    folder = tmp_path_factory.mktemp("good") / "bundle"
    pmwm_pin.export(pmwm_pin.Design.case("II"), folder)
    return folder


def test_the_good_bundle_loads(good_bundle, tmp_path):
    copy = tmp_path / "b"
    shutil.copytree(good_bundle, copy)
    robot = pmwm_pin.load_bundle(copy, q0="reference")
    assert robot.closure_residual(robot.q0) < 1e-9


@pytest.mark.parametrize(("name", "damage"), M.BUNDLE_DAMAGES,
                         ids=[n for n, _ in M.BUNDLE_DAMAGES])
def test_a_damaged_bundle_is_refused_naming_the_bundle(good_bundle, tmp_path, name, damage):
    folder = tmp_path / "b"
    shutil.copytree(good_bundle, folder)
    damage(folder)
    with pytest.raises(pmwm_pin.DescriptionError, match=re.escape(str(folder))):
        pmwm_pin.load_bundle(folder, q0="reference")


def test_the_hash_names_the_damaged_file(good_bundle, tmp_path):
    for name in ("pmwm.srdf", "meshes/spindle.stl", "closures.yaml", "pmwm.xml", "pmwm.urdf"):
        folder = tmp_path / name.replace("/", "_")
        shutil.copytree(good_bundle, folder)
        with (folder / name).open("ab") as fh:
            fh.write(b" ")
        with pytest.raises(pmwm_pin.DescriptionError, match=re.escape(str(folder / name))
                           + " was changed after export"):
            pmwm_pin.load_bundle(folder)


def test_random_damage_never_escapes_as_another_exception(good_bundle, tmp_path):
    import random

    rng = random.Random(27)
    for k in range(30):
        folder = tmp_path / f"b{k}"
        shutil.copytree(good_bundle, folder)
        what = M.mutate_bundle(folder, rng)
        assert M.check_bundle(folder) is None, what


# ---------------------------------------------------------------------------- nc
@pytest.fixture
def in_tmp(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    return tmp_path


@pytest.mark.parametrize(("name", "content"), M.NC_PROGRAMS, ids=[n for n, _ in M.NC_PROGRAMS])
def test_an_nc_program_is_run_or_refused_in_one_line(rs274, in_tmp, name, content):
    program = M.write_input(in_tmp / "part.ngc", content)
    out = in_tmp / "nc"
    assert M.check_command(["nc", str(program), "--output", str(out), "--quiet"], in_tmp,
                           out, owner="nc") is None


@pytest.mark.parametrize(("name", "content"), M.CSV_FILES, ids=[n for n, _ in M.CSV_FILES])
def test_a_cam_file_is_run_or_refused_in_one_line(in_tmp, name, content):
    points = M.write_input(in_tmp / "points.csv", content)
    out = in_tmp / "nc"
    assert M.check_command(["nc", str(points), "--output", str(out), "--quiet"], in_tmp,
                           out, owner="nc") is None


@pytest.mark.parametrize(("name", "content"), M.TOOL_TABLES, ids=[n for n, _ in M.TOOL_TABLES])
def test_a_tool_table_is_used_or_refused_in_one_line(rs274, in_tmp, name, content):
    table = M.write_input(in_tmp / "tools.tbl", content)
    program = M.write_input(in_tmp / "p.ngc", M.TOOL_PROGRAM)
    out = in_tmp / "nc"
    assert M.check_command(["nc", str(program), "--tool-table", str(table), "--output",
                            str(out), "--quiet", "--no-collision"], in_tmp, out,
                           owner="nc") is None


@pytest.mark.parametrize(("name", "content"), M.REFERENCE_TABLES,
                         ids=[n for n, _ in M.REFERENCE_TABLES])
def test_a_reference_table_is_tracked_or_refused_in_one_line(in_tmp, name, content):
    table = M.write_input(in_tmp / "reference.csv", content)
    out = in_tmp / "sim"
    assert M.check_command(["simulate", "--reference", str(table), "--duration", "0.02",
                            "--output", str(out), "--quiet", "--no-figures"], in_tmp, out,
                           owner="simulate") is None


FITTED = [("identify", "log.csv", name, content) for name, content in M.LOGS] + \
    [("calibrate", "measured.csv", name, content) for name, content in M.MEASUREMENTS]


@pytest.mark.parametrize(("command", "file_name", "name", "content"), FITTED,
                         ids=[f"{c}-{n}" for c, _, n, _ in FITTED])
def test_a_log_or_measurements_are_fitted_or_refused_in_one_line(in_tmp, command, file_name,
                                                                 name, content):
    """``pmwm identify fit`` of a log, ``pmwm calibrate fit`` of measurements."""
    data = M.write_input(in_tmp / file_name, content)
    out = in_tmp / "fit"
    assert M.check_command([command, "fit", str(data), "--output", str(out), "--quiet",
                            "--no-figures"], in_tmp, out, owner=command) is None


@pytest.mark.parametrize(("name", "content"), M.CALIBRATIONS,
                         ids=[n for n, _ in M.CALIBRATIONS])
def test_a_calibration_file_is_taken_or_refused_in_one_line(in_tmp, name, content):
    calibration = M.write_input(in_tmp / "calibration.json", content)
    assert M.check_command(["ik", "--position", "0.3", "0.1", "1.6", "--calibration",
                            str(calibration)], in_tmp, None) is None
    out = in_tmp / "built.urdf"
    assert M.check_command(["urdf", "--calibration", str(calibration), "-o", str(out)],
                           in_tmp, out) is None


def _trajectory(folder: Path) -> np.ndarray:
    return np.loadtxt(folder / "trajectory.csv", delimiter=",", skiprows=1)


@pytest.mark.parametrize(("text", "points"), [("G21 F600\nG1 X1\nM2\n", 2),
                                              ("G21 F600\nG1 X0\nM2\n", 2),
                                              ("G21 F600\nG1 X3\nM2\n", 3)])
def test_short_programs_are_timed(rs274, in_tmp, text, points):
    """One or two points and a zero-length move: timed, finite, at most F (10 mm/s).

    trajectory.csv holds every point (and the time law's rows between them, if any).
    """
    M.write_input(in_tmp / "p.ngc", text)
    code, out, err = M.run_cli(["nc", "p.ngc", "--output", "nc", "--quiet"])
    assert code == 0, err
    t = _trajectory(in_tmp / "nc")
    assert t.shape[0] >= points and np.isfinite(t).all()
    assert np.all(np.diff(t[:, 0]) >= 0)
    length = float(np.abs(t[-1, 7:10] - t[0, 7:10]).max())
    assert t[-1, 0] >= length / 0.01 - 1e-9  # not faster than F


def test_a_tool_axis_is_used_as_given_even_opposite(in_tmp):
    """The CSV's tool axis (into the holder) is the tool's -z6 in {P}, opposite included."""
    robot = pmwm_pin.load("II")
    for ijk in ([0, 0, -1], [1e-13, 0, -1], [0.3, 0, 1], [0, 0.2, 1]):
        M.write_input(in_tmp / "p.csv", "x,y,z,i,j,k\n" + "".join(
            f"{x},0,0,{ijk[0]},{ijk[1]},{ijk[2]}\n" for x in (0, 1)))
        path = nc.from_csv(in_tmp / "p.csv")
        res = nc.analyse(robot, path, task=Task(collision=False))
        r0p = nc.analysis.workpiece_rotation(robot.design)
        want = -np.asarray(ijk, float) / np.linalg.norm(ijk)
        assert np.abs(res.rotations[:, :, 2] - want @ r0p.T).max() < 1e-12


@given(st.lists(st.floats(-1, 1), min_size=3, max_size=3).filter(
    lambda v: np.linalg.norm(v) > 1e-6), st.sampled_from([1.0, -1.0, 0.0]))
@settings(max_examples=200, deadline=None)
def test_onto_takes_the_axis_onto_any_direction(v, near):
    """_onto gives a rotation (orthonormal, det 1) that takes a onto b, b = -a included."""
    a = np.array([0.6, 0.0, 0.8])
    b = np.asarray(v) / np.linalg.norm(v)
    if near:  # within 1e-10 of a or -a: the ill-conditioned neighbourhood
        b = near * a + 1e-10 * b
        b /= np.linalg.norm(b)
    r = nc.analysis._onto(a, b[None])[0]
    assert np.abs(r @ r.T - np.eye(3)).max() < 1e-9 and abs(np.linalg.det(r) - 1) < 1e-9
    assert np.abs(r @ a - b).max() < 1e-9


@pytest.mark.parametrize(("row", "column"), [("1e308,0,1", "i"), ("0,nan,1", "j"),
                                             ("0,0,-inf", "k"), ("0,0,1001", "k")])
def test_a_tool_axis_beyond_range_is_refused_by_row_and_column(tmp_path, row, column):
    csv = M.write_input(tmp_path / "p.csv", f"x,y,z,i,j,k\n0,0,0,0,0,1\n1,0,0,{row}\n")
    with pytest.raises(pmwm_pin.InvalidInput, match=rf"row 3, column {column}"):
        nc.from_csv(csv)


def test_settings_and_results_that_are_not_regular_files_are_refused(in_tmp):
    os.mkfifo(in_tmp / "study.toml")
    assert M.check_command(["study", "--config", "study.toml"], in_tmp, None,
                           codes=(2,)) is None
    (in_tmp / "opt").mkdir()
    os.mkfifo(in_tmp / "opt" / "results.jsonl")
    from pmwm_pin.support.folders import write_manifest

    write_manifest(in_tmp / "opt", "optimize", ["results.jsonl"])
    code, _, err = M.run_cli(["optimize", "--serial", "--output", "opt", "--quiet"])
    assert code == 2 and "opt/results.jsonl is not a regular file" in err


def test_a_program_that_is_not_a_regular_file_is_refused(tmp_path):
    os.mkfifo(tmp_path / "p.ngc")
    (tmp_path / "d.ngc").mkdir()
    for name in ("p.ngc", "d.ngc"):
        with pytest.raises(pmwm_pin.InvalidInput, match="not a regular file"):
            nc.load_path(tmp_path / name)
    os.mkfifo(tmp_path / "p.csv")
    with pytest.raises(pmwm_pin.InvalidInput, match="not a regular file"):
        nc.load_path(tmp_path / "p.csv")


ENDLESS = "G21 F1000\no100 while [1]\nG1 X1\nG1 X0\no100 endwhile\nM2\n"
SILENT = "G21 F1000\no100 while [1]\no100 endwhile\nM2\n"


@pytest.mark.parametrize(("program", "bound", "value", "message"), [
    (ENDLESS, "MAX_MOTIONS", 20_000, "more than 20,000 motions"),
    (ENDLESS, "MAX_OUTPUT", 2**20, "more than 1 MB of canonical calls"),
    (SILENT, "TIMEOUT", 1.0, "ran past 1 s")])
def test_an_endless_program_ends_at_a_named_bound(rs274, tmp_path, monkeypatch, program, bound,
                                                  value, message):
    monkeypatch.setattr(nc.interpreter, bound, value)
    monkeypatch.setenv("TMPDIR", str(tmp_path / "tmp"))
    (tmp_path / "tmp").mkdir()
    import tempfile

    monkeypatch.setattr(tempfile, "tempdir", None)
    M.write_input(tmp_path / "p.ngc", program)
    start = time.monotonic()
    with pytest.raises(pmwm_pin.InvalidInput, match=message):
        nc.canonical(tmp_path / "p.ngc")
    assert time.monotonic() - start < 10
    assert list((tmp_path / "tmp").iterdir()) == []


def test_the_default_bounds_stop_an_endless_program(rs274, tmp_path):
    """The real bounds, end to end: a command that would run forever ends by itself."""
    M.write_input(tmp_path / "p.ngc", ENDLESS)
    proc = subprocess.run([sys.executable, "-m", "pmwm_pin.cli", "nc", "p.ngc", "--output",
                           "nc", "--quiet"], cwd=tmp_path, capture_output=True, text=True,
                          timeout=120, env={**os.environ, "TMPDIR": str(tmp_path)})
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [
        "pmwm: error: p.ngc: the program makes more than 1,000,000 motions, the most a path "
        "may have (an endless loop?)"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p.ngc"]


# ---------------------------------------------------------------------------- optimize resume
@pytest.fixture(scope="module")
def searched(tmp_path_factory):
    """A finished serial search of two candidates: its folder, header and records."""
    folder = tmp_path_factory.mktemp("search") / "opt"
    code, _, err = M.run_cli(["optimize", "--serial", "--evaluations", "2", "--no-study",
                              "--output", str(folder), "--quiet"])
    assert code == 0, err
    lines = (folder / "results.jsonl").read_text().splitlines()
    ok = next(json.loads(x) for x in lines[1:] if json.loads(x)["status"] == "ok")
    failed = {**ok, "status": "failed", "reason": "made up", "violation": 0.1}
    failed.pop("objectives")
    return folder, lines[0], ok, failed


OK_RECORD = {"id": "r0-00000", "params": {"r_B": 0.5}, "status": "ok", "reason": "",
             "objectives": {"margin": 0.01, "force": 2e4, "deflection": 1e-3, "torque": 15.0}}
FAILED_RECORD = {"id": "r0-00001", "params": {"r_B": 0.6}, "status": "failed", "reason": "x",
                 "violation": 0.1}


def _resume_cases():
    return [c[0] for c in M.results_damages("{}", OK_RECORD, FAILED_RECORD)]


@pytest.mark.parametrize("name", _resume_cases())
def test_a_damaged_results_file_is_refused_by_line_or_resumed(searched, tmp_path, name):
    folder, header, ok, failed = searched
    cases = {c[0]: c for c in M.results_damages(header, ok, failed)}
    _, data, refused = cases[name]
    out = tmp_path / "opt"
    out.mkdir()
    shutil.copy(folder / ".pmwm-manifest.json", out)
    (out / "results.jsonl").write_bytes(data)
    code, _, err = M.run_cli(["optimize", "--serial", "--evaluations", "2", "--no-study",
                              "--output", str(out), "--quiet"])
    lines = err.strip().splitlines()
    if refused:
        assert code == 2 and len(lines) == 1, err
        assert re.search(r"line \d+ is not a candidate record \(|belongs to another search",
                         lines[0]), lines[0]
        assert (out / "results.jsonl").read_bytes() == data  # untouched
    else:
        assert code == 0, err
        records = (out / "results.jsonl").read_text(encoding="utf-8-sig").splitlines()
        assert json.loads(records[0]) == json.loads(header) and len(records) == 3


# ---------------------------------------------------------------------------- study configs
@pytest.mark.parametrize(("name", "text"), M.STUDY_CONFIGS, ids=[n for n, _ in M.STUDY_CONFIGS])
def test_a_bad_study_config_is_refused_before_anything_is_written(in_tmp, name, text):
    (in_tmp / "thesis.urdf").write_text("the user's")
    (in_tmp / "thesis.png").write_text("the user's")
    config = M.config_path(in_tmp, name, text)
    assert M.check_command(["study", "--config", str(config), "--quiet"], in_tmp, None,
                           codes=(2,)) is None
    assert (in_tmp / "thesis.urdf").read_text() == "the user's"


@given(st.text(min_size=0, max_size=70))
@settings(max_examples=300, deadline=None)
def test_a_design_name_is_a_file_name_part_or_refused(name):
    """Any name: refused, or one that stays a single entry inside the folder."""
    from pmwm_pin.support.files import NAME_PATTERN, file_name_part

    try:
        kept = file_name_part(name, "design name")
    except pmwm_pin.InvalidInput as exc:
        assert "is not a usable name" in str(exc)
        return
    assert NAME_PATTERN.fullmatch(kept) and "/" not in kept and "\\" not in kept
    assert kept not in (".", "..") and not kept.startswith(".")
    assert Path(kept).name == kept and len(Path(f"pmwm_{kept}.urdf").parts) == 1


def test_files_stay_inside_the_output_folder(tmp_path):
    from pmwm_pin.exceptions import OutputError
    from pmwm_pin.support.files import inside

    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "link").symlink_to(tmp_path)
    assert inside(tmp_path / "out", "figures", "a.png") == tmp_path / "out" / "figures" / "a.png"
    for parts in (("..", "x"), ("/etc/passwd",), ("link", "x"), ("a", "..", "..", "x")):
        with pytest.raises(OutputError, match="leaves the output folder"):
            inside(tmp_path / "out", *parts)


def test_the_claims_describe_what_was_studied():
    """Table I's row only for the three cases as given; a user's design is its own."""
    from pmwm_pin.tasks.study.claims import claims

    def case(name, meets=True, case=None):
        return {"meets_desired_workspace": meets, "case": case,
                "screw_motion": {"peak_leg_force": 1.0 if name == "II" else 2.0,
                                 "peak_abs_angle": {"spherical": 0.1, "universal": 0.1,
                                                    "central": 0.1}}}
    three = {"I": case("I", False, "I"), "II": case("II", True, "II"),
             "III": case("III", True, "III")}
    rows = [r[0] for r in claims({"cases": three, "comparison": {}})]
    assert rows[0].startswith("Table I") and rows[-1].startswith("Table II")
    for cases in ({"II": three["II"]}, {"II": three["II"], "III": three["III"]},
                  {**three, "III": case("III", True, None)}, {"wide": case("wide")}):
        rows = [r[0] for r in claims({"cases": cases, "comparison": {}})]
        assert not any(r.startswith(("Table I:", "Table II")) for r in rows), rows


# ---------------------------------------------------------------------------- signals
def _session_processes(sid: int, folder: Path) -> list[int]:
    """Live processes of session ``sid``, or working in ``folder`` (rs274 has a session of
    its own and works in a temporary folder there)."""
    out = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            cwd = os.readlink(entry / "cwd")
        except OSError:
            continue
        ours = int(fields[3]) == sid or cwd.startswith(str(folder))
        if ours and fields[0] != "Z":  # zombies are gone, only not yet reaped
            out.append(int(entry.name))
    return out


def _scratch(folder: Path) -> list[str]:
    """The temporary folder's entries, Dask's own shared scratch folder aside."""
    return sorted(p.name for p in folder.iterdir() if p.name != "dask-scratch-space")


def _commands(tmp: Path) -> dict[str, list[str]]:
    M.write_input(tmp / "endless.ngc", ENDLESS)
    return {"urdf": ["urdf", "--case", "II", "-o", "x.urdf"],
            "study": ["study", "--cases", "II", "--output", "s", "--quiet"],
            "nc": ["nc", "endless.ngc", "--output", "n", "--quiet"],
            "optimize": ["optimize", "--evaluations", "40", "--no-study", "--output", "o",
                         "--quiet"],
            "simulate": ["simulate", "--reference", "screw", "--engine", "mujoco",
                         "--duration", "5", "--output", "m", "--quiet"],
            "identify": ["identify", "plan", "--output", "i", "--quiet"],
            "calibrate": ["calibrate", "plan", "--output", "c", "--quiet"]}


SIGNAL_CASES = [(cmd, sig, at) for cmd in ("urdf", "study", "nc", "optimize", "simulate",
                                           "identify", "calibrate")
                for sig in ("INT", "TERM") for at in (0.25, 0.6, 1.5, 3.0)]


@pytest.mark.parametrize(("command", "sig", "at"), SIGNAL_CASES)
def test_a_signal_at_any_moment_ends_with_one_line_and_no_process(rs274, tmp_path, command,
                                                                  sig, at):
    """Ctrl-C to the process group (as a terminal sends it) or SIGTERM to pmwm: 130 or 143.

    From 0.25 s on: before pmwm's first line runs (Python's own start, ~50 ms here, longer
    on a loaded machine) a signal ends Python as it ends any program, with no line.
    """
    argv = _commands(tmp_path)[command]
    env = {**os.environ, "TMPDIR": str(tmp_path / "tmp")}
    (tmp_path / "tmp").mkdir()
    proc = subprocess.Popen([sys.executable, "-m", "pmwm_pin.cli", *argv], cwd=tmp_path,
                            env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            text=True, start_new_session=True)
    time.sleep(at)
    if sig == "INT":
        os.killpg(proc.pid, signal.SIGINT)
    else:
        proc.send_signal(signal.SIGTERM)
    err = proc.communicate(timeout=60)[1]
    if proc.returncode == 0:  # it had finished
        return
    word = {"INT": ("interrupted", 130), "TERM": ("terminated", 143)}[sig]
    # the shell's $? is 128 + the signal either way: an exit code, or the signal itself
    # (Python re-raises a Ctrl-C at exit where one reached it during an import)
    assert proc.returncode in (word[1], 128 - word[1]), err
    assert err.strip().splitlines() == [f"pmwm: {word[0]}"]
    deadline = time.monotonic() + 10
    while _session_processes(proc.pid, tmp_path) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert _session_processes(proc.pid, tmp_path) == []
    assert _scratch(tmp_path / "tmp") == []


@pytest.mark.parametrize("command", ["study", "nc", "optimize"])
def test_a_killed_parent_leaves_no_worker(rs274, tmp_path, command):
    """SIGKILL of pmwm mid-work: its workers (pool, rs274, Dask) notice and end."""
    argv = _commands(tmp_path)[command]
    (tmp_path / "tmp").mkdir()
    proc = subprocess.Popen([sys.executable, "-m", "pmwm_pin.cli", *argv], cwd=tmp_path,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True,
                            env={**os.environ, "TMPDIR": str(tmp_path / "tmp")})
    deadline = time.monotonic() + 30
    while len(_session_processes(proc.pid, tmp_path)) < 2 and time.monotonic() < deadline:
        time.sleep(0.05)  # until a worker or rs274 has started
    assert len(_session_processes(proc.pid, tmp_path)) >= 2
    proc.kill()
    proc.wait()
    deadline = time.monotonic() + 10
    while _session_processes(proc.pid, tmp_path) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert _session_processes(proc.pid, tmp_path) == []


@pytest.mark.parametrize("surface", ["bundle", "nc", "csv", "tools", "results", "config",
                                     "reference", "log"])
def test_a_short_fuzz_of_each_surface_finds_nothing(rs274, surface, capsys):
    fuzz = _tool("fuzz")
    seed = 3 if os.environ.get("CI") else int(time.time()) % 1000
    assert fuzz.run(seconds=3, seed=seed, surface=surface) == 0, capsys.readouterr().out


def test_a_search_stopped_as_it_starts_leaves_a_folder_it_can_resume(tmp_path, monkeypatch):
    """The manifest is written before results.jsonl: a stop between them loses nothing."""
    from pmwm_pin.support.folders import check_output_folder
    from pmwm_pin.tasks.optimize.results import ResultsFile

    out = tmp_path / "opt"

    def stopped(self, obj):
        raise KeyboardInterrupt

    with monkeypatch.context() as m:
        m.setattr(ResultsFile, "_append", stopped)
        with pytest.raises(KeyboardInterrupt):
            ResultsFile(out / "results.jsonl", "fp")
    assert check_output_folder(out, "optimize", replace=False, writes=("results.jsonl",))
    store = ResultsFile(out / "results.jsonl", "fp")
    assert store.records == {} and (out / "results.jsonl").read_text() == '{"search": "fp"}\n'
