"""``pmwm simulate``: the closed loop in both engines, its targets, its files, its edges."""

import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pmwm_pin.analysis import dynamics
from pmwm_pin.analysis import references as refs
from pmwm_pin.analysis.workspace import working_depth
from pmwm_pin.cli import main
from pmwm_pin.exceptions import InvalidInput
from pmwm_pin.tasks.simulate import SimulationConfig, simulate, write_results
from pmwm_pin.tasks.simulate.engines import MujocoEngine, PinocchioEngine
from pmwm_pin.tasks.simulate.results import simulation_csv, summary
from pmwm_pin.tasks.simulate.run import path_distance


@pytest.fixture(scope="module")
def runs(robots):
    """The runs the targets are measured on (each engine, each controller)."""
    out = {}
    for engine in ("pinocchio", "mujoco"):
        out["hold", engine] = simulate(robots["II"], SimulationConfig(
            reference="hold", engine=engine, duration=10.0))
        for law in ("pd", "computed-torque"):
            out["screw", engine, law] = simulate(robots["II"], SimulationConfig(
                reference="screw", engine=engine, controller=law, duration=1.0))
    return out

@pytest.mark.parametrize("engine", ["pinocchio", "mujoco"])
def test_a_ten_second_hold_drifts_at_most_a_micrometre(runs, engine):
    res = runs["hold", engine]
    assert res.stable and res.t[-1] == pytest.approx(10.0) and len(res.t) == 10_001
    assert res.drift.max() <= 1e-6, res.drift.max()
    assert res.spectrum.max_real_part < 0

@pytest.mark.parametrize("law", ["pd", "computed-torque"])
def test_the_engines_agree_on_the_screw_motion_within_ten_micrometres(runs, law):
    """0.1 m/s with the 10 kN push, 1 s: the TCPs of Pinocchio and MuJoCo (soft welds, RK4)."""
    ours, theirs = runs["screw", "pinocchio", law], runs["screw", "mujoco", law]
    assert ours.stable and theirs.stable
    gap = np.linalg.norm(ours.tcp - theirs.tcp, axis=1)
    assert gap.max() <= 10e-6, gap.max()
    assert 0 < ours.contour_error.max() <= ours.tcp_error.max() < 5e-3  # tracked, reported
    assert ours.efforts[:, :3].max() > 5e3  # the push reached the legs

def test_the_tcp_in_mujoco_is_pinocchios_at_the_start(robots, tmp_path):
    """Both engines from one state: the same TCP, then the same first sample."""
    from pmwm_pin.outputs.bundle import export

    robot = robots["II"]
    ref = refs.Screw(robot, working_depth(robot), feed=0.1)
    q, v = ref.start()
    bundle = export(robot.design, tmp_path / "b")
    ours, theirs = PinocchioEngine(robot, q, v), MujocoEngine(robot, q, v,
                                                               path=bundle / "pmwm.xml")
    assert np.abs(ours.tcp() - theirs.tcp()).max() < 1e-12
    for engine in (ours, theirs):
        engine.advance(dynamics.actuated_gravity(robot, q), refs.NO_WRENCH, 1e-3)
    assert np.abs(ours.tcp() - theirs.tcp()).max() < 1e-7

def test_summary_and_table_hold_what_the_issue_names(runs, tmp_path):
    res = runs["screw", "pinocchio", "pd"]
    folder = write_results(res, tmp_path / "out")
    data = json.loads((folder / "summary.json").read_text())
    for key in ("stable", "max_closed_loop_real_part", "max_tcp_error_m",
                "max_contour_error_m", "peak_efforts", "effort_limits", "peak_motor_torques",
                "motor_torque_limits", "saturated_samples", "gains", "diverged_at_s"):
        assert key in data, key
    assert data == json.loads(json.dumps(summary(res)))
    assert data["stable"] is True and data["max_closed_loop_real_part"] < 0
    rows = (folder / "simulation.csv").read_text().splitlines()
    assert rows[0].startswith("t,l1,l2,l3,theta4,theta5,theta6,x,y,z,")
    assert "x_ref" in rows[0] and rows[0].endswith("f1,f2,f3,tau4,tau5,tau6")
    table = np.loadtxt(folder / "simulation.csv", delimiter=",", skiprows=1)
    assert table.shape == (len(res.t), 1 + 6 + 3 + 6 + 3 + 6)
    assert np.abs(table[:, 7:10] - res.tcp).max() < 1e-11
    assert {p.name for p in (folder / "figures").iterdir()} == {"tracking.png", "efforts.png"}
    assert simulation_csv(res) == (folder / "simulation.csv").read_text()

@settings(max_examples=40, deadline=None)
@given(st.floats(-1.0, 1.0), st.floats(1e-4, 1e-2), st.floats(0.0, 2 * np.pi))
def test_the_contour_error_is_the_distance_to_the_path(s, offset, angle):
    """Points off a straight path by ``offset`` (perpendicular, any side, ahead or behind):
    the contour error is the offset, the same-time error is not smaller."""
    path = np.column_stack([np.linspace(-2, 2, 401), np.zeros(401), np.zeros(401)])
    shift = np.array([s * 0.01, offset * np.cos(angle), offset * np.sin(angle)])
    points = path[100:300] + shift
    got = path_distance(points, path)
    assert np.abs(got - offset).max() < 1e-12
    assert (np.linalg.norm(points - path[100:300], axis=1) >= got - 1e-15).all()

def test_a_hold_is_a_point_path():
    assert path_distance(np.array([[0.0, 0, 1]]), np.array([[0.0, 0, 0]])).tolist() == [1.0]

# ---------------------------------------------------------------------------- the command
def test_the_command_writes_its_folder_and_says_it_held(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["simulate", "--duration", "0.05", "--output", "s", "--quiet"]) == 0
    out = capsys.readouterr().out
    assert "hold with pd in pinocchio" in out and "results in s" in out
    assert {p.name for p in Path("s").iterdir()} >= {"summary.json", "simulation.csv",
                                                    "figures"}
    assert main(["simulate", "--duration", "0.05", "--output", "s", "--quiet",
                 "--no-figures"]) == 0  # its own folder: replaced
    assert not Path("s/figures").exists()

def test_the_command_shows_its_progress_unless_quiet(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["simulate", "--duration", "0.05", "--output", "s", "--no-figures"]) == 0
    assert "simulate (pinocchio)" in capsys.readouterr().err  # tqdm's bar, on stderr
    assert main(["simulate", "--duration", "0.05", "--output", "s", "--no-figures",
                 "--quiet"]) == 0
    assert capsys.readouterr().err == ""


def _nc_like_table(robot, path: Path, *, shift: float = 0.0) -> Path:
    ref = refs.Screw(robot, working_depth(robot), feed=0.1)
    times = np.arange(0.0, 0.3 + 1e-9, 0.01)
    a = ref.sampled(times)[0]
    a[:, 0] += shift
    tcp = ref.tcp(times)
    rows = np.column_stack([times, a, tcp, np.arange(len(times))])
    path.write_text("t,l1,l2,l3,theta4,theta5,theta6,x,y,z,line\n" + "\n".join(
        ",".join(f"{v:.12g}" for v in r) for r in rows) + "\n")
    return path

def test_a_trajectory_table_is_tracked(robots, tmp_path, capsys, monkeypatch):
    """pmwm nc's columns, the TCP path of the screw: followed without a push."""
    monkeypatch.chdir(tmp_path)
    _nc_like_table(robots["II"], tmp_path / "traj.csv")
    assert main(["simulate", "--reference", "traj.csv", "--duration", "0.3", "--output", "t",
                 "--quiet", "--no-figures"]) == 0
    data = json.loads(Path("t/summary.json").read_text())
    assert data["reference"] == "traj.csv" and data["stable"]
    assert data["process_wrench"] == "none (the table has no feed column)"
    assert data["max_tcp_error_m"] < 1e-3

@pytest.mark.parametrize(("argv", "needle"), [
    (["--duration", "0"], "--duration: must be positive"),
    (["--duration", "-1"], "--duration: must be positive"),
    (["--duration", "nan"], "--duration"),
    (["--bandwidth", "5", "--reference", "screw"], "unstable: its largest eigenvalue"),
    (["--bandwidth", "0"], "--bandwidth"),
    (["--sample-rate", "-3"], "--sample-rate"),
    (["--reference", "missing.csv"], "missing.csv"),
    (["--reference", "bad.csv"], "unknown columns speed"),
    (["--reference", "outside.csv"], "column l1: .* outside the joint's range"),
    (["--reference", "traj.csv", "--duration", "5"], "longer than the reference"),
    (["--case", "I", "--reference", "screw"], "no screw motion"),
    (["--engine", "bullet"], "invalid choice"),
])
def test_bad_input_is_one_line_exit_2_and_nothing_written(robots, tmp_path, capsys,
                                                          monkeypatch, argv, needle):
    monkeypatch.chdir(tmp_path)
    Path("bad.csv").write_text("t,l1,l2,l3,theta4,theta5,theta6,speed\n0,1,1,1,0,0,0,1\n")
    _nc_like_table(robots["II"], tmp_path / "traj.csv")
    _nc_like_table(robots["II"], tmp_path / "outside.csv", shift=2.0)
    before = sorted(p.name for p in tmp_path.iterdir())
    assert main(["simulate", "--output", "s", "--quiet", *argv]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("pmwm: error") or "usage" in err[0]
    import re

    assert re.search(needle, err[-1]), err
    assert sorted(p.name for p in tmp_path.iterdir()) == before

def test_settings_are_checked_on_creation():
    with pytest.raises(InvalidInput, match="engine"):
        SimulationConfig(engine="ode")
    with pytest.raises(InvalidInput, match="controller"):
        SimulationConfig(controller="lqr")
    with pytest.raises(InvalidInput, match="duration"):
        SimulationConfig(duration=float("inf"))
    with pytest.raises(InvalidInput, match="reference"):
        SimulationConfig(reference="")

def test_a_run_that_leaves_its_reference_is_written_unstable_and_exits_1(
        robots, tmp_path, capsys, monkeypatch):
    """Gains the linearisation passes, a run that diverges all the same (here: the check
    forced open) is stopped, written with stable false, and the command ends with 1."""
    import pmwm_pin.tasks.simulate.run as run

    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(run, "check_stability", lambda spectrum, gains: None)
    assert main(["simulate", "--reference", "screw", "--bandwidth", "5", "--duration", "1",
                 "--output", "u", "--quiet", "--no-figures"]) == 1
    data = json.loads(Path("u/summary.json").read_text())
    assert data["stable"] is False and data["diverged_at_s"] > 0
    assert data["max_closed_loop_real_part"] > 0
    assert "unstable: the TCP left its reference" in capsys.readouterr().out

def test_a_run_starts_on_its_reference_and_records_it(runs):
    res = runs["screw", "mujoco", "pd"]
    assert res.a.shape == res.a_ref.shape == (len(res.t), 6)
    assert np.array_equal(res.a_ref, res.reference.sampled(res.t)[0])
    assert np.abs(res.a[0] - res.a_ref[0]).max() < 1e-9 and res.tcp_error[0] < 1e-9
    assert np.abs(res.a[-1] - res.a[0]).max() > 0.01  # it moved along the helix


def test_pmwm_ncs_trajectory_is_simulated_with_the_push_on_its_feed_moves(
        rs274, tmp_path, capsys, monkeypatch):
    """An NC program through ``pmwm nc``, its trajectory.csv through ``pmwm simulate``: the
    rapid carries no push, the cuts do (the leg forces say it)."""
    monkeypatch.chdir(tmp_path)
    Path("p.ngc").write_text("G21 G90\nG0 X0 Y0 Z2\nG1 Z-1 F600\nG1 X5\nM2\n")
    assert main(["nc", "p.ngc", "--output", "nc", "--quiet"]) == 0
    rows = np.loadtxt("nc/trajectory.csv", delimiter=",", skiprows=1)
    end = rows[-1, 0]
    assert main(["simulate", "--reference", "nc/trajectory.csv", "--duration", f"{end:.6f}",
                 "--output", "s", "--quiet", "--no-figures"]) == 0
    data = json.loads(Path("s/summary.json").read_text())
    assert data["stable"] and "on the feed rows" in data["process_wrench"]
    sim = np.loadtxt("s/simulation.csv", delimiter=",", skiprows=1)
    rapid_end = rows[rows[:, 10] == 2, 0].max()  # the G0 of line 2 ends here
    during_rapid = sim[sim[:, 0] < rapid_end - 0.01]
    during_cut = sim[sim[:, 0] > rapid_end + 0.05]
    assert np.abs(during_cut[:, -6:-3]).max() > np.abs(during_rapid[:, -6:-3]).max() + 3e3
