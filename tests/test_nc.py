"""Machining programs through LinuxCNC's interpreter and the robot."""

import json
import math
import re

import numpy as np
import pytest

import pmwm_pin
from pmwm_pin.cli import main
from pmwm_pin.model.joints import ACTUATED_COLUMNS, ACTUATED_NAMES
from pmwm_pin.tasks import nc


def program(tmp_path, text, name="p.ngc"):
    path = tmp_path / name
    path.write_text(text)
    return path


def toolpath(tmp_path, text, tolerance=1e-5):
    calls = nc.canonical(program(tmp_path, text))
    return nc.from_calls(calls, tolerance=tolerance, source="p.ngc")


@pytest.mark.parametrize(("plane", "arc", "axes", "centre"), [
    ("G18", "G2 X20 Z0 I10 K0", (0, 2), (10.0, 0.0)),    # XZ plane: (x, z), centre (10, 0)
    ("G19", "G3 Y20 Z0 J10 K0", (1, 2), (10.0, 0.0)),    # YZ plane: (y, z)
    ("G17", "G2 X20 Y0 I10 J0", (0, 1), (10.0, 0.0)),    # XY plane
])
def test_arcs_in_every_plane_follow_the_exact_circle(tmp_path, rs274, plane, arc, axes,
                                                      centre):
    path = toolpath(tmp_path, f"G21 G90\nG0 X0 Y0 Z0\n{plane} G1 F300\n{arc}\nM2\n")
    on_arc = path.line == 4
    pts = path.points[on_arc] * 1e3  # mm
    u, v = pts[:, axes[0]] - centre[0], pts[:, axes[1]] - centre[1]
    assert np.abs(np.hypot(u, v) - 10.0).max() < 1e-3  # on the circle (rs274 rounds to 1e-4)
    assert np.abs(pts[-1, axes[0]] - 20.0) < 1e-9 and on_arc.sum() >= 35  # π / 2acos(1 - 1e-3)
    chords = np.hypot(np.diff(u), np.diff(v))  # the chordal error of each chord
    assert (10.0 - np.sqrt(100.0 - (chords / 2) ** 2)).max() <= 0.01 + 1e-9


def test_a_helix_descends_linearly_with_its_angle(tmp_path, rs274):
    path = toolpath(tmp_path, "G21 G90\nG0 X10 Y0 Z0\nG3 X10 Y0 Z-4 I-10 J0 P2 F500\nM2\n")
    first = int(np.argmax(path.line == 3))
    pts = path.points[first - 1:][path.line[first - 1:] >= 2] * 1e3  # from the helix's start
    angle = np.unwrap(np.arctan2(pts[:, 1], pts[:, 0]))
    assert angle[-1] - angle[0] == pytest.approx(4 * math.pi, abs=1e-3)  # P2: two turns
    assert np.polyfit(angle, pts[:, 2], 1)[0] == pytest.approx(-4 / (4 * math.pi), rel=1e-3)


def test_subroutines_parameters_cycles_and_inches(tmp_path, rs274):
    text = ("G20 G90\no100 sub\nG1 X#1 Y[#1*2] F10\no100 endsub\nG0 Z0.1\no100 call [0.5]\n"
            "G81 X1 Y0 Z-0.2 R0.1 F5\nG80\nM2\n")
    path = toolpath(tmp_path, text)
    sub = path.points[path.line == 3]
    assert sub[-1] == pytest.approx([0.5 * 0.0254, 1.0 * 0.0254, 0.1 * 0.0254], abs=1e-9)
    drill = path.points[path.line == 7]
    assert drill[:, 2].min() == pytest.approx(-0.2 * 0.0254, abs=1e-9)  # the G81 depth
    assert path.speed[path.line == 3][-1] == pytest.approx(10 * 0.0254 / 60)


def test_every_point_is_solved_and_fk_reproduces_it(tmp_path, rs274, robots):
    robot = robots["II"]
    path = toolpath(tmp_path, "G21 G90\nG0 X0 Y0 Z2\nG1 Z-1 F600\nG1 X40\n"
                              "G3 X40 Y40 I0 J20\nG1 X0\nM2\n")
    res = nc.analyse(robot, path)
    assert res.reachable and res.collisions == 0 and res.min_sigma > 0.05
    fk = robot.forward_kinematics_batch(res.joints[:, [list(pmwm_pin.model.joints.JOINT_NAMES)
                                                       .index(n) for n in ACTUATED_NAMES]])
    assert np.abs(fk.positions - res.positions).max() < 1e-9
    # the programmed path, placed: program zero at the working TCP, z_P = -z_W
    home = robot.tool_placement(robot.q0).translation
    r0p = nc.analysis.workpiece_rotation(robot.design)
    assert np.abs(res.positions - home - path.points @ r0p.T).max() < 1e-12
    assert np.allclose(r0p[:, 2], -robot.tool_placement(robot.q0).rotation[:, 2], atol=1e-12)


def test_the_timed_path_respects_f_and_every_limit(tmp_path, rs274, robots):
    robot = robots["II"]
    path = toolpath(tmp_path, "G21 G90\nG1 X60 F3000\nG1 Y60\nG1 X0 F12000\nM2\n")
    res = nc.analyse(robot, path)
    feed_time = sum(np.where(path.lengths > 0, path.lengths / path.speed, 0.0))
    assert res.cycle_time >= feed_time * (1 - 1e-3)
    t = res.times
    a = res.joints[:, [pmwm_pin.model.joints.COLUMN[n] for n in ACTUATED_NAMES]]
    keep = np.concatenate([[True], np.diff(t) > 1e-6])
    rates = np.abs(np.diff(a[keep], axis=0) / np.diff(t[keep])[:, None])
    vmax = np.abs(robot.model.velocityLimit[robot.v_index[
        [pmwm_pin.model.joints.COLUMN[n] for n in ACTUATED_NAMES]]])
    assert (rates <= vmax * 1.02).all()
    tcp = np.linalg.norm(np.diff(res.positions[keep], axis=0), axis=1) / np.diff(t[keep])
    assert (tcp <= 12000e-3 / 60 * 1.02).all()


def test_an_unreachable_program_names_its_line(tmp_path, rs274, robots, capsys, monkeypatch):
    text = "G21 G90\nG0 X0 Y0 Z5\nN120 G1 X0 Y0 Z-900 F600\nM2\n"
    res = nc.analyse(robots["II"], toolpath(tmp_path, text))
    assert not res.reachable and res.failures[0]["line"] == 3
    assert res.failures[0]["n"] == "120" and res.failures[0]["joint"].endswith("upper")
    monkeypatch.chdir(tmp_path)
    program(tmp_path, text, "far.ngc")
    assert main(["nc", "far.ngc", "--output", "out"]) == 1
    out = capsys.readouterr().out
    assert out.startswith("line 3 (N120): leg") and "exceeded by" in out
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["reachable"] is False and summary["failures"][0]["line"] == 3


def test_cli_runs_a_program_and_writes_its_results(tmp_path, rs274, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    program(tmp_path, "G21 G90\nG0 X0 Y0 Z2\nG1 Z-1 F600\nG2 X20 Y0 I10 J0\nM2\n")
    assert main(["nc", "p.ngc", "--output", "out", "--origin", "10", "0", "0"]) == 0
    assert "runs:" in capsys.readouterr().out
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    for key in ("program", "moves", "points", "reachable", "failures", "cycle_time_s",
                "programmed_time_s", "min_sigma", "collisions"):
        assert key in s
    header = (tmp_path / "out" / "trajectory.csv").read_text().splitlines()[0]
    assert header == "t,l1,l2,l3,theta4,theta5,theta6,x,y,z,line,feed"
    rows = np.loadtxt(tmp_path / "out" / "trajectory.csv", delimiter=",", skiprows=1)
    lines, feed = rows[:, 10].astype(int), rows[:, 11]
    assert set(feed[lines == 2][1:]) == {0.0}  # the G0 of line 2 (its first row: t 0)
    assert set(feed[lines >= 3]) == {1.0}  # the G1 and the G2: cuts
    html = (tmp_path / "out" / "report.html").read_text()
    assert "data:image/png" not in html and "--figures" in html  # drawn on request only
    assert not (tmp_path / "out" / "figures").exists()
    assert "cycle time" in (tmp_path / "out" / "report.md").read_text().lower()
    assert main(["nc", "p.ngc", "--output", "out", "--figures", "--quiet"]) == 0
    html = (tmp_path / "out" / "report.html").read_text()
    assert html.count("data:image/png;base64,") == 2  # the path and the actuators
    assert {p.name for p in (tmp_path / "out" / "figures").iterdir()} == {"path.png",
                                                                          "actuators.png"}
    program(tmp_path, "G21\nG1 X1 Y\n", "bad.ngc")
    assert main(["nc", "bad.ngc", "--output", "out2"]) == 2
    err = capsys.readouterr().err
    assert "line 2: No characters found in reading real value" in err  # plain rs274's
    assert len(err.splitlines()) == 1
    assert not (tmp_path / "out2").exists()


def test_cam_points_with_tool_axes_use_the_wrist(tmp_path, robots):
    csv = tmp_path / "cam.csv"
    csv.write_text("x,y,z,i,j,k,feed\n0,0,0,0,0,1,600\n20,0,0,0.2,0,1,600\n"
                   "20,20,-1,0,0.2,1,600\n")
    path = nc.from_csv(csv)
    res = nc.analyse(robots["II"], path)
    assert res.reachable
    r0p = nc.analysis.workpiece_rotation(robots["II"].design)
    want = -(r0p @ np.array([0.0, 0.2, 1.0]))
    assert np.allclose(res.rotations[-1][:, 2], want / np.linalg.norm(want), atol=1e-12)


def test_a_missing_interpreter_says_how_to_get_it(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("PMWM_RS274", str(tmp_path / "none"))
    program(tmp_path, "G21\nG0 X1\nM2\n")
    assert main(["nc", str(tmp_path / "p.ngc"), "--output", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "install_rs274.sh" in err and len(err.splitlines()) == 1


def test_loads_along_the_path_match_the_statics_of_the_push(tmp_path, rs274, robots):
    robot = robots["II"]
    path = toolpath(tmp_path, "G21 G90\nG1 X40 F600\nG1 Y40\nM2\n")
    res = nc.analyse(robot, path)
    ld = res.summary()["loads"]
    push = np.concatenate([res.rotations[:, :, 2] * 10_000.0, np.zeros((len(res.q), 3))],
                          axis=1)
    statics = np.abs(robot.actuator_efforts(res.q, push)[:, :3]).max()
    # gravity (a few hundred newtons) and inertia at 10 mm/s add little to the push
    assert abs(ld["peak_leg_force_N"] - statics) < 0.1 * statics
    assert 1e-5 < ld["max_deflection_m"] < 0.01 and ld["max_contour_error_m"] <= \
        ld["max_deflection_m"] + 1e-15
    assert ld["peak_leg_motor_torque_Nm"] == pytest.approx(
        ld["peak_leg_force_N"] * robot.design.leg_screw_lead
        / (2 * math.pi * robot.design.leg_gear_ratio * robot.design.leg_efficiency), rel=1e-9)
    assert ld["max_deflection_line"] in (2, 3) and ld["peak_leg_force_line"] in (2, 3)


def test_the_elastic_model_in_chunks_gives_the_same_deflections(tmp_path, robots, monkeypatch):
    from pmwm_pin.analysis.stiffness import Materials, compliance

    robot = robots["II"]
    csv = tmp_path / "cam.csv"
    csv.write_text("x,y,z\n0,0,0\n30,0,0\n30,30,-2\n")
    monkeypatch.setattr(nc.analysis, "LOAD_CHUNK", 7)  # 32 points: 5 chunks, the last short
    res = nc.analyse(robot, nc.from_csv(csv))
    assert len(res.q) % 7 and len(res.q) > 3 * 7
    comp = compliance(robot.geometry, res.joints, Materials.for_design(robot.design))
    whole = np.linalg.norm(np.einsum("nij,nj->ni", comp.C, nc.analysis.process_wrenches(
        res, np.array([0.0, 0.0, 10_000.0, 0.0, 0.0, 0.0])))[:, :3], axis=1)
    assert np.array_equal(res.deflection, whole)


def test_view_animates_a_program(tmp_path, rs274, capsys):
    prog = program(tmp_path, "G21 G90\nG0 X0 Y0 Z2\nG1 Z-1 F600\nG2 X20 Y0 I10 J0\nM2\n")
    page = tmp_path / "nc.html"
    assert main(["view", "--nc", str(prog), "--samples", "11", "--html", str(page)]) == 0
    assert page.stat().st_size > 500_000  # meshes, the path and the animation inside
    far = program(tmp_path, "G21\nG1 Z-900 F600\nM2\n", "far.ngc")
    assert main(["view", "--nc", str(far), "--html", str(tmp_path / "x.html")]) == 2
    assert "cannot run it (line 2" in capsys.readouterr().err
    assert not (tmp_path / "x.html").exists()


def test_the_timing_keeps_every_effort_within_its_limit(tmp_path, rs274, robots):
    robot = robots["II"]
    text = "G21 G90\nG1 X40 F6000\nG1 Y40\nM2\n"
    res = nc.analyse(robot, toolpath(tmp_path, text), wrench=(0, 0, 15_000.0, 0, 0, 0))
    assert res.reachable
    limit = np.abs(robot.model.effortLimit[robot.v_index[
        [pmwm_pin.model.joints.COLUMN[n] for n in ACTUATED_NAMES]]])
    assert (np.abs(res.efforts) <= limit * 1.02).all()
    heavy = nc.analyse(robot, toolpath(tmp_path, text), wrench=(0, 0, 25_000.0, 0, 0, 0))
    assert not heavy.reachable and heavy.failures[0]["joint"].endswith("effort")
    assert heavy.failures[0]["line"] in (2, 3) and heavy.failures[0]["excess"] > 0


def test_the_lines_where_the_actuators_not_f_limit_the_speed(tmp_path, rs274, robots):
    """A fast feed on a long line is limited by the legs' acceleration and speed, not by F."""
    text = "G21 G90\nG1 X5 F600\nG1 X200 F60000\nG1 X205 F600\nM2\n"
    res = nc.analyse(robots["II"], toolpath(tmp_path, text))
    assert res.reachable and 3 in res.actuator_limited_lines
    assert res.cycle_time > res.programmed_time


@pytest.mark.parametrize(("rows", "message"), [
    ("0,0,0\n1,abc,3\n", "row 3, column y: 'abc' is not a number"),
    ("0,0,nan\n", "row 2, column z: 'nan' is not finite"),
    ("0,0\n", "row 2, column z: missing"),
    ("0,0,0\n1e300,0,0\n", "row 3: x = 1e+300 mm is beyond 10 m of program zero"),
    ("0,0,0\n0,-2e7,0\n", "row 3: y = -2e+07 mm is beyond 10 m of program zero"),
])
def test_cam_points_name_the_row_and_column_of_a_bad_value(tmp_path, rows, message, capsys):
    csv = tmp_path / "cam.csv"
    csv.write_text("x,y,z\n" + rows)
    with pytest.raises(pmwm_pin.InvalidInput, match=f"^{csv}: {message}$".replace("+", r"\+")):
        nc.from_csv(csv)
    assert main(["nc", str(csv), "--output", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("pmwm: error: ") and message in err and len(err.splitlines()) == 1
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("feed", ["-5", "0", "1e-300", "0.0599", "600001", "1e308"])
def test_a_cam_feed_must_be_within_its_range(tmp_path, feed):
    csv = tmp_path / "cam.csv"
    csv.write_text(f"x,y,z,feed\n0,0,0,600\n1,2,3,{feed}\n")
    with pytest.raises(pmwm_pin.InvalidInput, match=r"row 3, column feed: feed .* is outside "
                                                     r"\[0\.06, 600000\] mm/min"):
        nc.from_csv(csv)
    csv.write_text("x,y,z,feed\n0,0,0,0.06\n1,2,3,600000\n")  # both ends are feeds
    assert np.allclose(nc.from_csv(csv).speed[[0, -1]], [1e-6, 10.0])


def _feed(line, x, y=0.0, z=0.0):
    return nc.interpreter.Call("STRAIGHT_FEED", (str(x), str(y), str(z)), line, None)


def test_a_path_too_long_to_sample_is_refused_before_it_is_built():
    """1,000,000 points at most (2 km of lines at 2 mm): a longer path is refused at its line.

    Both a far point (a 10 km move hung the command and filled the memory) and a path of
    many moves within reach, and an arc of many turns.
    """
    start = [nc.interpreter.Call("SET_FEED_RATE", ("100",), 1, None)]
    with pytest.raises(pmwm_pin.InvalidInput,
                       match=r"^p\.ngc: line 2: x = 1e\+07 mm is beyond 10 m of program zero$"):
        nc.from_calls([*start, _feed(2, 1e7)], source="p.ngc")
    moves = [_feed(k + 2, 9000.0 if k % 2 == 0 else -9000.0) for k in range(120)]
    path = nc.from_calls([*start, *moves[:100]], source="p.ngc")  # 1,791 m: 895,500 points
    assert len(path.points) == 1 + 4500 + 99 * 9000  # program zero, then the moves
    with pytest.raises(pmwm_pin.InvalidInput, match=r"^p\.ngc: line 113: a move of 18 m: the "
                                                    r"path would need more than 1,000,000 "
                                                    r"points \(2 mm apart\)$"):
        nc.from_calls([*start, *moves], source="p.ngc")
    arc = nc.interpreter.Call("ARC_FEED", ("0", "0", "5000", "0", "-300", "0"), 2, None)
    with pytest.raises(pmwm_pin.InvalidInput, match=r"line 2: a move of 9424\.78 m"):
        nc.from_calls([*start, arc], source="p.ngc")


def test_a_long_path_is_drawn_thinned_to_the_worst_point_of_each_run():
    from pmwm_pin.tasks.nc.figures import PLOTTED, thinned

    rng = np.random.default_rng(0)
    values = rng.uniform(size=3 * PLOTTED + 7)
    values[77_777], values[99] = -5.0, 9.0
    for worst, extreme in (("min", 77_777), ("max", 99)):
        shown = thinned(values, worst)
        assert len(shown) <= PLOTTED and extreme in shown
        assert (np.diff(shown) > 0).all() and shown[-1] < len(values)
        runs = np.array_split(np.arange(len(values)), len(shown))  # each run shows its worst
        assert all((values[i] <= values[r].min()) if worst == "min" else
                   (values[i] >= values[r].max()) for i, r in zip(shown[:50], runs[:50],
                                                                  strict=True))
    assert (thinned(values[:PLOTTED], "min") == np.arange(PLOTTED)).all()


def test_the_command_shows_its_steps_unless_quiet(tmp_path, capsys):
    csv = tmp_path / "cam.csv"
    csv.write_text("x,y,z\n0,0,0\n20,0,0\n")
    assert main(["nc", str(csv), "--output", str(tmp_path / "a")]) == 0
    err = capsys.readouterr().err
    states = [(int(a), int(b)) for a, b in re.findall(r"nc:[^\r\n]*?(\d+)/(\d+)", err)]
    assert states and all(t == 4 for _, t in states)
    assert [n for n, _ in states] == sorted(n for n, _ in states)
    for step in ("solve and check", "time", "loads", "results"):
        assert step in err
    assert main(["nc", str(csv), "--output", str(tmp_path / "b"), "--quiet"]) == 0
    assert capsys.readouterr().err == ""
    csv.write_text("x,y,z\n0,0,0\n5000,0,0\n")  # out of reach: neither timed nor loaded
    assert main(["nc", str(csv), "--output", str(tmp_path / "c")]) == 1
    err = capsys.readouterr().err
    states = [(int(a), int(b)) for a, b in re.findall(r"nc:[^\r\n]*?(\d+)/(\d+)", err)]
    assert {t for _, t in states} == {4} and "time, loads skipped" in err  # the total stays
    assert [n for n, _ in states] == sorted(n for n, _ in states) and states[-1][0] >= 3


def test_a_program_slower_than_programmed_says_where_and_why(tmp_path, rs274, robots, capsys,
                                                             monkeypatch):
    """One line on the terminal: the lines, their share of F and the actuator that holds them.

    Checked against trajectory.csv: the share is the run's programmed over its achieved
    time, and the named actuator reaches at least 90 % of that limit on those lines.
    """
    monkeypatch.chdir(tmp_path)
    program(tmp_path, "G21 G90\nN10 G1 X5 F600\nN20 G1 X200 F60000\nN30 G1 X205 F600\nM2\n")
    assert main(["nc", "p.ngc", "--output", "out", "--quiet", "--no-collision"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    slow = [ln for ln in lines if ln.startswith("slower than programmed: ")]
    assert len(slow) == 1 and re.search(r"lines? \d+(-\d+)? \(N\d+(-N\d+)?\): \d+ % of the "
                                        r"programmed speed, leg\d_slide (velocity|acceleration)",
                                        slow[0])
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    runs = s["slower_than_programmed"]
    assert runs and "Slower than programmed" in (tmp_path / "out" / "report.md").read_text()
    t = np.loadtxt(tmp_path / "out" / "trajectory.csv", delimiter=",", skiprows=1)
    xyz, line = t[:, 7:10], t[:, 10].astype(int)
    seg = np.linalg.norm(np.diff(xyz, axis=0), axis=1)
    feed = np.where(line[1:] == 3, 1.0, 0.01)  # F60000 and F600 mm/min [m/s]
    for run in runs:
        on = np.isin(line[1:], range(run["lines"][0], run["lines"][1] + 1)) & (seg > 0)
        planned, achieved = (seg[on] / feed[on]).sum(), np.diff(t[:, 0])[on].sum()
        assert abs(run["percent"] - 100 * planned / achieved) < 0.5
        name, kind = run["cause"].split()
        j = 1 + list(ACTUATED_NAMES).index(name)
        rate = np.abs(np.diff(t[:, j]) / np.maximum(np.diff(t[:, 0]), 1e-12))
        robot = robots["II"]
        limit = abs(robot.model.velocityLimit[robot.v_index[ACTUATED_COLUMNS[j - 1]]])
        if kind == "velocity":
            assert rate[on].max() >= 0.9 * limit
    program(tmp_path, "G21 G90\nG1 X5 F600\nM2\n", "calm.ngc")
    assert main(["nc", "calm.ngc", "--output", "calm", "--quiet", "--no-collision"]) == 0
    assert "slower than programmed" not in capsys.readouterr().out
