"""``pmwm calibrate plan`` and ``fit``, ``load(calibration=)`` and ``--calibration``: the files,
the command lines, the compensation end to end."""

import json
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import pmwm_pin
from pmwm_pin import InvalidInput
from pmwm_pin.analysis import calibration as cal
from pmwm_pin.analysis import measurement as ms
from pmwm_pin.cli import main
from pmwm_pin.design.calibration import NAMES, UNITS
from pmwm_pin.model.joints import ACTUATED_NAMES
from pmwm_pin.tasks.calibrate.fit import MEASURED_COLUMNS
from pmwm_pin.tasks.calibrate.plan import POSE_COLUMNS

DESIGN = pmwm_pin.Design.case("II")


def truth_of(seed: int = 4) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.where(np.array(UNITS) == "m", rng.normal(0, 3e-4, len(NAMES)),
                    rng.normal(0, 1e-3, len(NAMES)))


def write_measured(path: Path, a: np.ndarray, truth: np.ndarray, seed: int) -> Path:
    """What a tracker measures on the machine ``truth`` at readings ``a``: 10 µm noise."""
    p = cal.tcp(DESIGN, truth, a).positions
    p = p + np.random.default_rng(seed).normal(0, 1e-5, p.shape)
    path.write_text(",".join(MEASURED_COLUMNS) + "\n" + "\n".join(
        ",".join(f"{x:.12g}" for x in row) for row in np.column_stack([a, p])) + "\n")
    return path


@pytest.fixture(scope="module")
def planned(tmp_path_factory):
    folder = tmp_path_factory.mktemp("calibrate")
    assert main(["calibrate", "plan", "--poses", "25", "--output", str(folder / "plan"),
                 "--quiet"]) == 0
    return folder


@pytest.fixture(scope="module")
def fitted(planned):
    robot = pmwm_pin.load("II", q0="reference")
    a = np.loadtxt(planned / "plan" / "poses.csv", delimiter=",", skiprows=1)
    held = ms.candidates(robot, 1500, np.random.default_rng(9))
    truth = truth_of()
    write_measured(planned / "measured.csv", a, truth, 1)
    write_measured(planned / "held.csv", held, truth, 2)
    assert main(["calibrate", "fit", str(planned / "measured.csv"), "--validate",
                 str(planned / "held.csv"), "--output", str(planned / "fit"), "--quiet"]) == 0
    return planned / "fit", truth, held


def test_plan_writes_the_poses_and_their_index(planned, capsys):
    rows = np.loadtxt(planned / "plan" / "poses.csv", delimiter=",", skiprows=1)
    header = (planned / "plan" / "poses.csv").read_text().splitlines()[0].split(",")
    assert header == list(POSE_COLUMNS) == ["l1", "l2", "l3", "theta4", "theta5", "theta6"]
    assert rows.shape == (25, 6)
    summary = json.loads((planned / "plan" / "summary.json").read_text())
    assert summary["poses"] == 25 and "Borm and Menq" in summary["index"]
    assert summary["observability_index"] > summary["random_observability_index"]
    assert summary["condition_number"] < summary["random_condition_number"]
    assert summary["unidentifiable"][0].startswith("leg3_platform_z: acts as")
    # the written poses are those the index was measured on (to the digits written)
    j = cal.jacobian(DESIGN, np.zeros(len(NAMES)), rows)
    assert len(cal.identifiability(j).identified) == len(summary["identified"]) == 24
    assert (planned / "plan" / "figures" / "poses.png").stat().st_size > 10_000


def test_fit_writes_the_calibration_the_issue_names(fitted):
    folder, truth, _ = fitted
    table = json.loads((folder / "calibration.json").read_text())
    rows = {r["name"]: r for r in table["parameters"]}
    assert list(rows) == list(NAMES)
    for row in rows.values():
        assert set(row) == {"name", "unit", "frame", "drawing", "value", "deviation", "std",
                            "identified"}
        assert row["value"] == pytest.approx(row["drawing"] + row["deviation"], abs=1e-15)
    assert rows["leg2_base_x"]["frame"] == "{0}" and rows["leg2_platform_x"]["frame"] == "{3}"
    assert not rows["tool_roll_zero"]["identified"] and rows["tool_roll_zero"]["std"] == 0
    summary = json.loads((folder / "summary.json").read_text())
    for key in ("rms_before_m", "rms_after_m", "validation_rms_before_m",
                "validation_rms_after_m", "condition_number", "unidentifiable"):
        assert key in summary
    assert summary["validation_rms_before_m"] > 8e-4
    assert summary["validation_rms_after_m"] < 3e-5  # measured positions: 10 µm noise each
    assert summary["rms_after_m"] < 3e-5
    assert {"d5: acts as 1·d4", "tool_roll_zero: moves no measured TCP position"} <= \
        set(summary["unidentifiable"])
    assert (folder / "figures" / "residuals.png").stat().st_size > 10_000
    report = (folder / "report.md").read_text()
    assert "held-out poses" in report and "leg1_length_offset" in report


def test_the_calibrated_urdf_is_the_machine_as_built(fitted):
    """Pinocchio on the written URDF: the TCP the calibrated closed form gives."""
    folder, _, held = fitted
    urdf = (folder / "pmwm_II_calibrated.urdf").read_text()
    robot = pmwm_pin.load("II", q0="reference", calibration=folder / "calibration.json")
    model = pin.buildModelFromXML(pmwm_pin.design.description.rooted_at_base(urdf))
    data = model.createData()
    fk = robot.forward_kinematics_batch(held[:20])
    for joints, p in zip(fk.joints, fk.positions, strict=True):
        pin.framesForwardKinematics(model, data, robot.q_from_joints(joints))
        assert np.abs(data.oMf[model.getFrameId("tool")].translation - p).max() < 1e-12


def test_load_with_the_calibration_compensates_the_machine(fitted):
    """The loaded robot's IK gives readings that put the real (simulated) tool on target."""
    folder, truth, held = fitted
    robot = pmwm_pin.load("II", q0="reference", calibration=str(folder / "calibration.json"))
    drawn = pmwm_pin.load("II", q0="reference")
    targets = drawn.forward_kinematics_batch(held)
    ik = robot.inverse_kinematics_batch(targets.positions, targets.rotations, previous=held)
    assert ik.reachable.all()
    reached = cal.tcp(DESIGN, truth, ik.a).positions
    assert cal.rms(reached - targets.positions) < 3e-5
    assert cal.rms(cal.tcp(DESIGN, truth, held).positions - targets.positions) > 8e-4
    assert robot.calibration is not None and drawn.calibration is None


def test_ik_and_fk_take_the_calibration(fitted, capsys):
    folder, truth, _ = fitted
    pose = ["--position", "0.3", "0.1", "1.6", "--rpy", "0", "0.785", "0"]
    assert main(["ik", *pose, "--json"]) == 0
    plain = json.loads(capsys.readouterr().out)["a"]
    assert main(["ik", *pose, "--json", "--calibration", str(folder / "calibration.json")]) == 0
    built = json.loads(capsys.readouterr().out)["a"]
    a = np.array([built[n] for n in ACTUATED_NAMES])
    reached = cal.tcp(DESIGN, truth, a[None]).positions[0]
    assert np.linalg.norm(reached - [0.3, 0.1, 1.6]) < 3e-5
    assert np.linalg.norm(np.array([plain[n] for n in ACTUATED_NAMES]) - a) > 1e-4
    # fk of the machine as built takes the readings back to the pose
    assert main(["fk", "--actuated", *map(repr, a.tolist()), "--json", "--calibration",
                 str(folder / "calibration.json")]) == 0
    assert np.abs(np.array(json.loads(capsys.readouterr().out)["position"])
                  - [0.3, 0.1, 1.6]).max() < 1e-9


def test_nc_takes_the_calibration_and_keeps_the_parts_zero(fitted, tmp_path, monkeypatch):
    folder, truth, _ = fitted
    monkeypatch.chdir(tmp_path)
    Path("square.csv").write_text("x,y,z\n0,0,0\n20,0,0\n20,20,0\n0,20,0\n")
    for out, extra in (("plain", []), ("built", ["--calibration",
                                                  str(folder / "calibration.json")])):
        assert main(["nc", "square.csv", "--output", out, "--quiet", "--no-collision",
                     *extra]) == 0
    plain = np.genfromtxt("plain/trajectory.csv", delimiter=",", names=True)
    built = np.genfromtxt("built/trajectory.csv", delimiter=",", names=True)
    a = np.column_stack([built[c] for c in POSE_COLUMNS])
    reached = cal.tcp(DESIGN, truth, a).positions
    wanted = cal.tcp(DESIGN, np.zeros(len(NAMES)),
                     np.column_stack([plain[c] for c in POSE_COLUMNS])).positions
    assert np.abs(reached - wanted).max() < 3e-5  # the same points of the part


def test_a_calibration_file_for_another_design_or_broken_is_refused(fitted, tmp_path):
    folder, _, _ = fitted
    with pytest.raises(InvalidInput, match="made for design 'II'"):
        pmwm_pin.load("III", calibration=folder / "calibration.json")
    broken = tmp_path / "c.json"
    table = json.loads((folder / "calibration.json").read_text())
    table["parameters"][3]["deviation"] = 0.3
    broken.write_text(json.dumps(table))
    with pytest.raises(InvalidInput, match="leg2_base_x"):
        pmwm_pin.load("II", calibration=broken)
    broken.write_text("{}")
    with pytest.raises(InvalidInput, match="not a calibration.json"):
        pmwm_pin.load("II", calibration=broken)


def test_plan_and_fit_take_their_inputs_in_turn(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["calibrate", "fit", "--output", "c"]) == 2
    assert main(["calibrate", "plan", "x.csv", "--output", "c"]) == 2
    assert main(["calibrate", "plan", "--poses", "8", "--output", "c"]) == 2
    err = capsys.readouterr().err
    assert "at least 9 needed" in err and not Path("c").exists()


def test_a_built_machine_works_where_its_drawing_does():
    """The working depth is the drawing's whichever robot asks first, so a calibrated robot's
    working placement puts O3 at the drawing's point (and an NC part's zero stays put)."""
    from pmwm_pin.analysis.workspace import desired
    from pmwm_pin.design.calibration import Calibration
    from pmwm_pin.robot import Robot

    design = pmwm_pin.Design.case("II", r_B=0.503)  # not cached by any other test
    built = Robot(design, calibration=Calibration.from_vector(20 * truth_of(5)))  # mm off
    first = built.q0_depth
    del desired._DEPTHS[design]
    drawn = pmwm_pin.load(design)
    assert drawn.q0_depth == pytest.approx(first, abs=1e-12)
    assert built.closure_residual(built.q0) < 1e-12
    # its own band would put it elsewhere: the drawing's is a choice, not a coincidence
    assert abs(desired.desired_fit(built, margins=False).working_depth - first) > 1e-6
