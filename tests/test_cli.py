import json
import math
import subprocess
import sys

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
    jid = model.getJointId("leg1_sx")
    assert model.jointPlacements[jid].translation[0] == pytest.approx(0.45)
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
