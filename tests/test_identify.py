"""``pmwm identify plan`` and ``fit``: the files, the command lines, the bad logs."""

import json
from pathlib import Path

import numpy as np
import pytest

from pmwm_pin.analysis import excitation as ex
from pmwm_pin.analysis import regressor as reg
from pmwm_pin.cli import main
from pmwm_pin.tasks.identify.fit import DATA_COLUMNS
from pmwm_pin.tasks.identify.plan import HEADER

FRICTION = {"fv": np.r_[200.0, 200.0, 200.0, 10.0, 10.0, 10.0],
            "fc": np.r_[30.0, 30.0, 30.0, 1.5, 1.5, 1.5]}


def write_log(robot, path: Path, seed: int, *, rate: float = 500.0, noise: float = 0.02):
    """A log of a planned excitation on the drawing with friction, efforts with noise."""
    rng = np.random.default_rng(seed)
    plan = ex.plan(robot, 10.0, candidates=4, refinements=0, samples=60, seed=seed)
    t = np.arange(0.0, 10.0, 1.0 / rate)
    a, v, acc = plan.excitation.at(t)
    truth = reg.nominal_parameters(robot, **FRICTION)
    tau = (reg.stacked(robot, ex.motions_from(robot, a, v, acc)) @ truth).reshape(-1, 6)
    tau = tau + rng.normal(size=tau.shape) * noise * tau.std(axis=0)
    rows = np.column_stack([t, a, tau])
    path.write_text(",".join(DATA_COLUMNS) + "\n" + "\n".join(
        ",".join(f"{x:.12g}" for x in row) for row in rows) + "\n")
    return path


@pytest.fixture(scope="module")
def logs(robots, tmp_path_factory):
    folder = tmp_path_factory.mktemp("logs")
    return (write_log(robots["II"], folder / "fit.csv", 0),
            write_log(robots["II"], folder / "held.csv", 1))


def test_plan_writes_the_trajectory_the_issue_names(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["identify", "plan", "--duration", "4", "--candidates", "3",
                 "--refinements", "0", "--output", "p", "--quiet"]) == 0
    assert "condition number" in capsys.readouterr().out
    rows = np.loadtxt("p/trajectory.csv", delimiter=",", skiprows=1)
    header = Path("p/trajectory.csv").read_text().splitlines()[0].split(",")
    assert header == HEADER and header[7] == "v_l1" and header[-1] == "a_theta6"
    assert rows.shape == (2000, 19) and np.allclose(np.diff(rows[:, 0]), 1 / 500)
    summary = json.loads(Path("p/summary.json").read_text())
    assert summary["condition_number"] >= 1 and summary["base_parameters"] > 50
    for k, name in enumerate(("l1", "l2", "l3", "theta4", "theta5", "theta6")):
        joint = list(summary["peak_rates"])[k]
        assert summary["peak_rates"][joint] <= summary["rate_limits"][joint]
        assert np.isclose(np.abs(rows[:, 7 + k]).max(), summary["peak_rates"][joint])
        assert header[1 + k] == name
    assert Path("p/figures/excitation.png").is_file()


def test_fit_writes_the_model_and_its_verdicts(logs, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    fit, held = logs
    assert main(["identify", "fit", str(fit), "--validate", str(held), "--output", "f",
                 "--quiet"]) == 0
    summary = json.loads(Path("f/summary.json").read_text())
    for key in ("rms_before", "rms_after", "validation_rms_before", "validation_rms_after",
                "condition_number", "unidentifiable"):
        assert key in summary
    assert summary["validation_rms_after"] < 0.02 < 0.5 < summary["validation_rms_before"]
    table = json.loads(Path("f/identified.json").read_text())
    for k, joint in enumerate(("leg1_slide", "tool_roll")):
        got = table["drives"][joint]
        assert got["viscous"] == pytest.approx(FRICTION["fv"][5 * k], rel=0.05)
        assert got["coulomb"] == pytest.approx(FRICTION["fc"][5 * k], rel=0.05)
    assert all({"name", "value", "std", "drawing"} <= set(p) for p in table["base_parameters"])
    assert Path("f/figures/efforts.png").is_file() and Path("f/report.md").is_file()


def _edited(path: Path, tmp: Path, edit) -> Path:
    lines = path.read_text().splitlines()
    out = tmp / "bad.csv"
    out.write_text("\n".join(edit(lines)) + "\n")
    return out


@pytest.mark.parametrize(("edit", "needle"), [
    (lambda ls: [ls[0].replace(",tau6", "")] + [r.rsplit(",", 1)[0] for r in ls[1:]],
     "lacks the columns tau6"),
    (lambda ls: ls[:5] + [ls[5].replace(ls[5].split(",")[3], "abc", 1)] + ls[6:],
     "line 6, column l3: 'abc' is not a number"),
    (lambda ls: ls[:10] + [ls[11], ls[10]] + ls[12:], "not evenly spaced"),
    (lambda ls: ls[:1] + ls[1::10], "too low for the 20 Hz filter"),
    (lambda ls: ls[:7] + [",".join(["0.012", "9.0"] + ls[7].split(",")[2:])] + ls[8:],
     r"line 8, column l1: 9 is outside the joint's range"),
    (lambda ls: ls[:20], "samples; at least"),
])
def test_a_bad_log_is_one_line_exit_2_and_nothing_written(logs, tmp_path, capsys,
                                                           monkeypatch, edit, needle):
    import re

    monkeypatch.chdir(tmp_path)
    bad = _edited(logs[0], tmp_path, edit)
    before = sorted(p.name for p in tmp_path.iterdir())
    assert main(["identify", "fit", str(bad), "--output", "f", "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and re.search(needle, err[0]), err
    assert sorted(p.name for p in tmp_path.iterdir()) == before


@pytest.mark.parametrize("argv", [["identify", "fit"], ["identify", "plan", "x.csv"],
                                  ["identify", "guess"]])
def test_the_action_and_the_log_go_together(tmp_path, capsys, monkeypatch, argv):
    monkeypatch.chdir(tmp_path)
    assert main([*argv, "--output", "o"]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1
    assert not Path("o").exists()


@pytest.fixture(scope="module")
def fitted(logs, tmp_path_factory):
    folder = tmp_path_factory.mktemp("fitted") / "f"
    assert main(["identify", "fit", str(logs[0]), "--output", str(folder), "--quiet",
                 "--no-figures"]) == 0
    return folder / "identified.json"


def test_a_loaded_identification_is_the_robots_dynamics(fitted):
    """load(identified=...): the robot's bodies are the identified ones, so its inverse
    dynamics plus the identified friction and rotors are identified_efforts, to 1e-9."""
    import pmwm_pin
    from pmwm_pin.analysis import dynamics as dyn

    robot = pmwm_pin.load("II", identified=str(fitted))
    drawing = pmwm_pin.load("II")
    pi = robot.identified
    for motion in reg.sample_motions(robot, 3, seed=5):
        a = robot.joints_from_q(motion.q)[[3, 9, 15, 21, 22, 23]]
        rates, accel = motion.v[robot.actuated_v], motion.a[robot.actuated_v]
        got = robot.identified_efforts(a, rates, accel)[0]
        expected = dyn.inverse_dynamics(robot, motion).efforts + pi[-18:-6:2] * rates + \
            pi[-17:-6:2] * np.sign(rates) + pi[-6:] * accel
        assert np.abs(got - expected).max() <= 1e-9 * np.abs(expected).max()
        assert np.abs(dyn.inverse_dynamics(drawing, motion).efforts
                      - dyn.inverse_dynamics(robot, motion).efforts).max() > 1.0


@pytest.mark.parametrize(("edit", "needle"), [
    (lambda t: {**t, "design": "III"}, "holds design 'III'"),
    (lambda t: {k: v for k, v in t.items() if k != "parameters"}, "not an identified.json"),
    (lambda t: {**t, "parameters": {**t["parameters"], "platform.m": -3.0}},
     "body platform is not physical"),
    (lambda t: {**t, "parameters": {**t["parameters"], "leg1_slide.fv": -1.0}}, "negative"),
])
def test_a_bad_identification_is_refused_naming_it(logs, tmp_path, monkeypatch, edit, needle):
    import pmwm_pin
    from pmwm_pin.exceptions import InvalidInput

    monkeypatch.chdir(tmp_path)
    robot = pmwm_pin.load("II")
    table = {"design": "II", "parameters": dict(zip(reg.parameter_names(robot),
                                                   reg.nominal_parameters(robot).tolist(),
                                                   strict=True))}
    Path("id.json").write_text(json.dumps(edit(table)))
    with pytest.raises(InvalidInput, match=needle):
        pmwm_pin.load("II", identified="id.json")
    with pytest.raises(InvalidInput, match="without identified"):
        robot.identified_efforts(np.zeros(6), np.zeros(6), np.zeros(6))


def test_the_identified_urdf_builds_the_identified_bodies(robots):
    """Pinocchio reads the identified URDF (merging the central rod into the platform) into
    the identified bodies, the payload on the spindle."""
    import pinocchio as pin

    from pmwm_pin.analysis import dynamics as dyn
    from pmwm_pin.analysis import identification as idn
    from pmwm_pin.design import description
    from pmwm_pin.tasks.identify.fit import identified_urdf

    robot = robots["II"]
    rng = np.random.default_rng(8)
    pi = reg.nominal_parameters(robot, fv=3.0, fc=1.0, payload=dyn.Payload(4.0, (0, 0, 0.03)))
    for k in range(len(reg.body_names(robot.model))):
        pi[10 * k:10 * k + 10] *= rng.uniform(0.8, 1.2)
    model = pin.buildModelFromXML(description.rooted_at_base(identified_urdf(robot, pi)))
    expected = robot.model.copy()
    idn.apply_identified(expected, pi)
    for j in range(1, model.njoints):
        assert np.allclose(model.inertias[j].toDynamicParameters(),
                           expected.inertias[j].toDynamicParameters(), rtol=1e-12, atol=1e-12)


def test_mujoco_under_the_controller_is_identified_as_drawn(tmp_path, capsys, monkeypatch):
    """The planned excitation tracked by pmwm simulate's PD loop in MuJoCo (the exported MJCF:
    the drawing with its rotors, soft welds, no friction), logged as drives log: the
    drawing's model predicts MuJoCo's held-out efforts to 0.5 %, the identified one to 3 %,
    with no friction and the rotors found."""
    monkeypatch.chdir(tmp_path)
    columns = list(DATA_COLUMNS)
    for seed in (0, 1):
        assert main(["identify", "plan", "--duration", "10", "--candidates", "6",
                     "--refinements", "2", "--seed", str(seed), "--output", f"plan{seed}",
                     "--quiet", "--no-figures"]) == 0
        assert main(["simulate", "--reference", f"plan{seed}/trajectory.csv", "--engine",
                     "mujoco", "--duration", "9.99", "--output", f"sim{seed}", "--quiet",
                     "--no-figures"]) == 0
        header = Path(f"sim{seed}/simulation.csv").read_text().splitlines()[0].split(",")
        table = np.loadtxt(f"sim{seed}/simulation.csv", delimiter=",", skiprows=1)
        rows = table[:, [header.index(c) for c in columns]]
        Path(f"log{seed}.csv").write_text(",".join(columns) + "\n" + "\n".join(
            ",".join(f"{x:.12g}" for x in row) for row in rows) + "\n")
    assert main(["identify", "fit", "log0.csv", "--validate", "log1.csv", "--output", "f",
                 "--quiet", "--no-figures"]) == 0
    summary = json.loads(Path("f/summary.json").read_text())
    assert summary["validation_rms_before"] < 0.005
    assert summary["validation_rms_after"] < 0.03
    drives = json.loads(Path("f/identified.json").read_text())["drives"]
    assert all(d["viscous"] < 0.05 and d["coulomb"] < 0.05 for d in drives.values())
    assert drives["leg1_slide"]["rotor"] == pytest.approx(236.87, rel=0.02)


def test_the_commands_that_run_dynamics_take_the_identified_bodies(fitted, tmp_path, capsys,
                                                                    monkeypatch):
    """pmwm dynamics and pmwm simulate --identified: other efforts than the drawing's;
    MuJoCo (the drawing's MJCF) refused for an identified robot."""
    monkeypatch.chdir(tmp_path)
    out = {}
    for name, extra in (("drawing", []), ("identified", ["--identified", str(fitted)])):
        assert main(["dynamics", "--samples", "11", "--json", "--quiet", *extra]) == 0
        out[name] = json.loads(capsys.readouterr().out)
    assert out["drawing"] != out["identified"]
    assert main(["simulate", "--duration", "0.05", "--output", "s", "--quiet", "--no-figures",
                 "--identified", str(fitted)]) == 0
    assert json.loads(Path("s/summary.json").read_text())["identified"] is True
    capsys.readouterr()
    assert main(["simulate", "--engine", "mujoco", "--duration", "0.05", "--output", "m",
                 "--quiet", "--identified", str(fitted)]) == 2
    assert "identified robot runs in the pinocchio engine" in capsys.readouterr().err
    assert not Path("m").exists()
