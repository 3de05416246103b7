"""LinuxCNC's canonical layer in pmwm (:mod:`pmwm_pin.tasks.nc.canon`) and how rs274 is run.

Each command against a hand derivation of what LinuxCNC's ``emccanon`` makes of it, and the
line marking against plain rs274 on awkward programs (the same motions, call for call).
"""

import re
import subprocess

import numpy as np
import pytest

import pmwm_pin
from pmwm_pin.task import Task
from pmwm_pin.tasks import nc
from pmwm_pin.tasks.nc.interpreter import Call, find_rs274, parse_calls


def _path(tmp_path, text: str | bytes, **kwargs):
    p = tmp_path / "p.ngc"
    p.write_bytes(text.encode() if isinstance(text, str) else text)
    return nc.load_path(p, **kwargs)


def _end_mm(path) -> np.ndarray:
    return path.points[-1] * 1e3


@pytest.mark.parametrize(("text", "end", "length"), [
    # G54 X10; G55 (X offset 50) X10 -> 60; G92 X0 there; X10 -> 70 (the program)
    ("G21 F600\nG10 L2 P2 X50\nG1 X10\nG55 G1 X10\nG92 X0\nG1 X10\nM2\n", (70, 0, 0), 70),
    # the work system turned 90 deg about z: X50 runs along y_P
    ("G21 F600\nG10 L2 P1 R90\nG1 X50\nM2\n", (0, 50, 0), 50),
    # a turned system with an offset: Rz(90) (10, 0) + (5, 0) = (5, 10)
    ("G21 F600\nG10 L2 P1 X5 R90\nG1 X10 Y0\nM2\n", (5, 10, 0), None),
    # X alone keeps the program's Y, which is where the tool is, seen from the turned
    # system: Rz(-90) ((0, 0) - (5, 0)) = (0, 5); so Rz(90) (10, 5) + (5, 0) = (0, 10)
    ("G21 F600\nG10 L2 P1 X5 R90\nG1 X10\nM2\n", (0, 10, 0), None),
    # G92 in inches: X1 here, so X2 is one inch on: 25.4 mm
    ("G20 F10\nG92 X1\nG1 X2\nM2\n", (25.4, 0, 0), 25.4),
    # G92 then G92.1 cancels it
    ("G21 F600\nG92 X5\nG92.1\nG1 X3\nM2\n", (3, 0, 0), 3),
    # an arc in a turned system stays an arc: quarter circle of radius 10 about (10, 0)
    ("G21 F600\nG10 L2 P1 R90\nG2 X20 Y0 I10 J0\nM2\n", (0, 20, 0), None),
])
def test_work_offsets_and_rotation_as_linuxcnc_applies_them(tmp_path, rs274, text, end,
                                                            length):
    path = _path(tmp_path, text)
    assert np.abs(_end_mm(path) - end).max() < 1e-3
    if length is not None:
        assert abs(path.lengths.sum() * 1e3 - length) < 1e-3


def test_an_arc_in_a_turned_system_keeps_its_radius(tmp_path, rs274):
    path = _path(tmp_path, "G21 F600\nG10 L2 P1 X7 Y3 R30\nG0 X0 Y0\nG2 X20 Y0 I10 J0\nM2\n")
    c = np.radians(30)
    centre = np.array([7 + 10 * np.cos(c), 3 + 10 * np.sin(c)])
    arc = path.line == 4
    r = np.hypot(*(path.points[arc, :2] * 1e3 - centre).T)
    assert np.abs(r - 10).max() < 1e-3
    assert np.abs(path.points[arc][-1, :2] * 1e3 - (7 + 20 * np.cos(c), 3 + 20 * np.sin(c))).max() \
        < 1e-3


@pytest.mark.parametrize(("text", "dwell"), [("G21 F600\nG4 P2\nG1 X1\nM2\n", 2.0),
                                             ("G21 F600\nG82 X0 Y0 Z-2 R1 P0.5\nG80\nM2\n",
                                              0.5),
                                             ("G21 F600\nG1 X1\nG4 P1.5\nG4 P0.5\nM2\n", 2.0)])
def test_dwells_count_in_both_times(tmp_path, rs274, robots, text, dwell):
    path = _path(tmp_path, text)
    assert abs(path.dwell.sum() - dwell) < 1e-9
    moving = np.sum(path.lengths / np.where(path.rapid, 0.5, path.speed))
    assert abs(path.programmed_time(0.5) - dwell - moving) < 1e-9
    res = nc.analyse(robots["II"], path, task=Task(collision=False))
    assert res.cycle_time >= res.programmed_time - 1e-9
    assert np.all(np.diff(res.times) >= -1e-12) and res.times[-1] <= res.cycle_time + 1e-9


def test_feed_per_revolution_uses_the_spindle_speed(tmp_path, rs274):
    path = _path(tmp_path, "G21 S1000 M3\nG95 F0.1\nG1 X1\nM2\n")  # 0.1 mm/rev at 1000 rpm
    assert np.allclose(path.speed[1:], 0.1 * 1000 / 60 * 1e-3)
    with pytest.raises(pmwm_pin.InvalidInput, match=r"line 3: .*spindle speed"):
        _path(tmp_path, "G21\nG95 F0.1\nG1 X1\nM2\n")  # rs274's own refusal, on its line


def test_inverse_time_feeds_give_the_block_its_time(tmp_path, rs274):
    path = _path(tmp_path, "G21 F600\nG93\nG1 X10 F2\nM2\n")  # half a minute for the block
    assert abs(path.programmed_time(0.5) - 30.0) < 1e-6


def test_the_tool_length_offset_lifts_the_tcp_by_the_tool(tmp_path, rs274):
    table = tmp_path / "tools.tbl"
    table.write_text("T1 P1 Z5 D6 ; a 5 mm tool\nT2 P2 Z10 D3\n")
    for units, x, tool, end in (("G21 F600", "X1", "T2", (1, 0, 10)),
                                ("G20 F60", "X0.1", "T2", (2.54, 0, 10)),
                                ("G21 F600", "X1", "T1", (1, 0, 5))):
        path = _path(tmp_path, f"{units}\n{tool} M6 G43\nG1 {x}\nG49\nG1 {x} Z0\nM2\n",
                     tool_table=table)
        mid = path.line == 3
        assert np.abs(path.points[mid][-1] * 1e3 - end).max() < 1e-3
        assert np.abs(_end_mm(path) - (end[0], 0, 0)).max() < 1e-3  # G49 cancels it


@pytest.mark.parametrize(("text", "line", "reason"), [
    ("G21 F600\nG38.2 Z-5\nM2\n", 2, "G38 probing cannot be simulated"),
    ("G21 F600 S100 M3\nG33 Z-5 K1\nM2\n", 2, "spindle-synchronised motion"),
    ("G21 F600 S100 M3\nG33.1 Z-5 K1\nM2\n", 2, "spindle-synchronised motion"),
    ("G21 F600 S1000 M3\nG87 X1 Y1 Z-1 R1 I1 J1 K1\nG80\nG5 P0 Q1 X3 Y3\nM2\n", 4,
     "G5 without I and J takes LinuxCNC's cycle"),
    ("G21 F600\nG1 X1 A10\nM2\n", 2, "A, B and C words cannot be used"),
    ("G21 F600\nG1 X1\nG2 X3 Y0 I1 J0 B5\nM2\n", 3, "A, B and C words cannot be used"),
    ("G21 F600\nG10 L2 P1 C30\nG1 X1 C0\nM2\n", 3, "A, B and C words cannot be used"),
])
def test_what_cannot_be_simulated_is_refused_on_its_line(tmp_path, rs274, text, line, reason):
    with pytest.raises(pmwm_pin.InvalidInput, match=rf"p\.ngc: line {line}: {reason}"):
        _path(tmp_path, text)


def test_a_canonical_command_pmwm_does_not_know_is_refused():
    calls = [Call("SET_FEED_RATE", ("600",), 1, None), Call("STRAIGHT_FEED", ("1", "0", "0"),
                                                            2, None),
             Call("WARP_DRIVE", ("9",), 3, None)]
    with pytest.raises(pmwm_pin.InvalidInput, match="line 3: rs274 printed WARP_DRIVE, which "
                                                    "pmwm does not know"):
        nc.from_calls(calls)
    lines = parse_calls("    1 N..... SPINDLE.0.WAIT_ORIENT_COMPLETE(1.0000)\n"
                        "    2 N..... something odd\n")
    assert [c.name for c in lines] == ["SPINDLE.0.WAIT_ORIENT_COMPLETE",
                                       "2 N..... something odd"]
    with pytest.raises(pmwm_pin.InvalidInput, match="rs274 printed 2 N..... something odd"):
        nc.from_calls([calls[0], calls[1], lines[1]])


def test_the_longest_line_is_the_one_rs274_takes_alone(tmp_path, rs274):
    """A 252-character line passes (rs274's own limit), a 253-character one is refused.

    So is a program without an end (M2, M30 or %): plain rs274 refuses both the same way.
    """
    with pytest.raises(pmwm_pin.InvalidInput, match="line 3: File ended with no percent"):
        nc.canonical(_write(tmp_path, b"G21 F600\nG1 X1\nG1 Y1\n"))
    for extra, ok in ((244, True), (245, False)):
        data = b"G21 F600\nG1 X1 (" + b"x" * extra + b")\nM2\n"
        if ok:
            assert _plain(tmp_path, data)
            assert nc.canonical(_write(tmp_path, data))
        else:
            with pytest.raises(pmwm_pin.InvalidInput, match="line 2: Command too long"):
                nc.canonical(_write(tmp_path, data))


def test_every_command_rs274_prints_is_classified():
    from pmwm_pin.tasks.nc import canon

    groups = [canon.MOTIONS, canon.SPLINES, canon.STATE, canon.INERT, set(canon.REFUSED)]
    names = set().union(*groups)
    assert sum(len(g) for g in groups) == len(names)  # in one group each
    # the canonical calls the standalone interpreter can print (its saicanon), by name
    printed = {
        "ARC_FEED", "CANON_ERROR", "CHANGE_TOOL", "CHANGE_TOOL_NUMBER", "CLAMP_AXIS",
        "CLEAR_AUX_OUTPUT_BIT", "CLEAR_MOTION_OUTPUT_BIT", "COMMENT", "DISABLE_ADAPTIVE_FEED",
        "DISABLE_FEED_HOLD", "DISABLE_FEED_OVERRIDE", "DISABLE_SPEED_OVERRIDE", "DWELL",
        "ENABLE_ADAPTIVE_FEED", "ENABLE_FEED_HOLD", "ENABLE_FEED_OVERRIDE",
        "ENABLE_SPEED_OVERRIDE", "FINISH", "FLOOD_OFF", "FLOOD_ON", "LOG", "LOGAPPEND",
        "LOGCLOSE", "LOGOPEN", "MESSAGE", "MIST_OFF", "MIST_ON", "NURBS_FEED", "NURBS_G5_FEED",
        "ON_RESET", "OPTIONAL_PROGRAM_STOP", "ORIENT_SPINDLE", "PALLET_SHUTTLE", "PROGRAM_END",
        "PROGRAM_STOP", "RELOAD_TOOLDATA", "RIGID_TAP", "SELECT_PLANE", "SELECT_TOOL",
        "SET_AUX_OUTPUT_BIT", "SET_AUX_OUTPUT_VALUE", "SET_CUTTER_RADIUS_COMPENSATION",
        "SET_FEED_MODE", "SET_FEED_RATE", "SET_FEED_REFERENCE", "SET_G5X_OFFSET",
        "SET_G92_OFFSET", "SET_MOTION_OUTPUT_BIT", "SET_MOTION_OUTPUT_VALUE",
        "SET_NAIVECAM_TOLERANCE", "SET_SPINDLE_MODE", "SET_SPINDLE_SPEED",
        "SET_TOOL_TABLE_ENTRY", "SET_TRAVERSE_RATE", "SET_XY_ROTATION", "SPINDLE_RETRACT",
        "SPINDLE_RETRACT_TRAVERSE", "START_CHANGE", "START_CUTTER_RADIUS_COMPENSATION",
        "START_SPEED_FEED_SYNCH", "START_SPINDLE_CLOCKWISE", "START_SPINDLE_COUNTERCLOCKWISE",
        "STOP_CUTTER_RADIUS_COMPENSATION", "STOP_SPEED_FEED_SYNCH", "STOP_SPINDLE_TURNING",
        "STRAIGHT_FEED", "STRAIGHT_PROBE", "STRAIGHT_TRAVERSE", "TURN_PROBE_OFF",
        "TURN_PROBE_ON", "UNCLAMP_AXIS", "USE_LENGTH_UNITS", "USE_NO_SPINDLE_FORCE",
        "USE_TOOL_LENGTH_OFFSET", "SPINDLE.0.WAIT_ORIENT_COMPLETE"}
    assert printed - names == {"CANON_ERROR"}  # an error: refused as unknown, with its text


# ---------------------------------------------------------------------------- the marking
def _plain(tmp_path, data: bytes, tools: str = "T1 P1 D0.3937 Z0\n") -> list[tuple]:
    """The calls (name, arguments) plain rs274 prints for the program as it is.

    What a PRINT comment writes among the calls comes as the MESSAGE pmwm has for it (its
    copy turns PRINT into DEBUG, whose text rs274 prints as a MESSAGE call).
    """
    exe, env = find_rs274()
    work = tmp_path / "plain"
    work.mkdir(exist_ok=True)
    (work / "p.ngc").write_bytes(data)
    (work / "t.tbl").write_text(tools)
    out = subprocess.run([exe, "-t", "t.tbl", "-n", "0", "-g", "p.ngc"], cwd=work, env=env,
                         capture_output=True, timeout=60, stdin=subprocess.DEVNULL)
    assert b"executing" in out.stderr and len(out.stderr.split(b"\n")) <= 3, out.stderr
    return [_message(c) for c in parse_calls(out.stdout.decode("latin-1"))
            if c.name not in _NOT_COMPARED]


def _message(call) -> tuple:
    """A call as compared: a MESSAGE by its text, a line that is no call (a PRINT's) too."""
    if call.name == "MESSAGE":
        return "MESSAGE", call.args[0].strip('" ')
    if not re.fullmatch(r"[A-Z][A-Z_0-9.]*", call.name):
        return "MESSAGE", call.name.strip()
    return call.name, call.args


#: inert calls that differ between runs: the marks, and rs274's last reset at its exit
_NOT_COMPARED = ("COMMENT", "ON_RESET")


AWKWARD = {
    "a semicolon inside a comment": b"G21 F600\nG1 X10 (depth; pass 1) Y2\nM2\n",
    "parentheses after a semicolon": b"G21 F600\nG1 X10 ; a (note) here\nG1 Y3\nM2\n",
    "the longest line rs274 takes": b"G21 F600\nG1 X1 (" + b"x" * 244 + b")\nM2\n",
    "Latin-1 in a comment": b"G21 F600\nG1 X1 (Fr\xe4sen)\nM2\n",
    "UTF-8 in a comment": "G21 F600\nG1 X1 (Fräsen, 5 µm)\nM2\n".encode(),
    "percent lines": b"%\nG21 F600\nG1 X1\n%\nG1 X9\n",
    "block delete": b"G21 F600\n/G1 X5\nG1 X1\nM2\n",
    "blank lines and CRLF": b"G21 F600\r\n\r\n\r\nG1 X1\r\n\r\nM2\r\n",
    "N words and a message": b"N10 G21 F600\nN20 (MSG, hello)\nN30 G1 X1\nM2\n",
    "an o-word loop": b"G21 F600\n#1=0\no1 while [#1 lt 3]\n#1=[#1+1]\nG1 X#1\no1 endwhile\nM2\n",
    "a canned cycle and a subroutine": b"G21 F600\no100 sub\nG1 X#1\no100 endsub\n"
                                       b"G81 X1 Y1 Z-1 R1\nG80\no100 call [4]\nM2\n",
    "cutter compensation": b"G21 F600 T1 M6\nG41 G1 X10 Y0\nG1 X10 Y10\nG40 G1 X0 Y0\nM2\n",
    "the line's own number": b"G21 F600\n\nG1 X#<_line> (DEBUG, at #<_LINE>)\n"
                              b"(PRINT, %.2f #< _line >)\nG1 Y[#<_line> * 2] ; #<_line>\nM2\n",
    "splines with expressions": b"G21 F600\n#1=2\nG5 I[#1*2] J 0 P-1 Q[0] X 5 Y1\n"
                                b"G5.1 I1 J1 X7 Y#1 (G5.3 in a comment)\nG5.2 X8 Y3 P1 L3\n"
                                b"X9 Y4 P[#1]\n/X10 Y2 P1\nG5.3\nM2\n",
}


@pytest.mark.parametrize("name", list(AWKWARD))
def test_the_marking_changes_no_motion_of_a_valid_program(tmp_path, rs274, name):
    """What pmwm runs is what plain rs274 makes of the program: call for call."""
    data = AWKWARD[name]
    ours = nc.canonical(_write(tmp_path, data))
    assert [_message(c) for c in ours if c.name not in _NOT_COMPARED
            and "pmwm-spline" not in "".join(c.args)] == _plain(tmp_path, data)
    motions = [c for c in ours if c.name in ("STRAIGHT_FEED", "ARC_FEED", "STRAIGHT_TRAVERSE",
                                             "NURBS_FEED")]
    assert motions and all(c.line > 0 for c in motions)


def test_an_error_names_the_programs_own_lines(tmp_path, rs274):
    """rs274's own line numbers in a message are the program's, not its marked copy's."""
    with pytest.raises(pmwm_pin.InvalidInput, match=r"line 4: EOF in file:p\.ngc seeking "
                                                    r"o-word: o<100> from line: 4$"):
        nc.canonical(_write(tmp_path, b"G21 F600\n\nG1 X1\no100 call\nM2\n"))


def _write(tmp_path, data: bytes):
    path = tmp_path / "p.ngc"
    path.write_bytes(data)
    return path


def test_each_call_knows_its_line_and_an_error_names_it(tmp_path, rs274):
    calls = nc.canonical(_write(tmp_path, b"G21 F600\n\nG1 X1 (a; b)\nG1 Y1 ; c (d\nM2\n"))
    assert [c.line for c in calls if c.name == "STRAIGHT_FEED"] == [3, 4]
    for text, line in ((b"G21 F600\nG1 X1\n\n(x; y)\nG1 X[1/0]\nG1 X[1/0]\n", 5),
                       (b"G21\nG1 X1 Y\n", 2), (b"G21 F600\nG1 X1 (" + b"y" * 260 + b")\n", 2)):
        with pytest.raises(pmwm_pin.InvalidInput, match=rf"line {line}: "):
            nc.canonical(_write(tmp_path, text))


def test_a_byte_order_mark_is_not_part_of_the_program(tmp_path, rs274):
    plain = nc.canonical(_write(tmp_path, b"G21 F600\nG1 X1\nM2\n"))
    marked = nc.canonical(_write(tmp_path, b"\xef\xbb\xbfG21 F600\nG1 X1\nM2\n"))
    assert [(c.name, c.args) for c in marked] == [(c.name, c.args) for c in plain]


# ---------------------------------------------------------------------------- tables, paths
def test_a_tool_table_is_read_as_linuxcnc_reads_it(tmp_path, rs274):
    table = tmp_path / "tools.tbl"
    table.write_text("; the shop's tools\nT1 P1 D6 Z50 ;end mill\n\nT7 P2 Z-1.5 D0.5 X0 Q1\n")
    path = _path(tmp_path, "G21 F600\nT7 M6 G43\nG1 X1\nM2\n", tool_table=table)
    assert abs(path.points[-1, 2] * 1e3 - (-1.5)) < 1e-3
    with pytest.raises(pmwm_pin.InvalidInput, match="Requested tool 3 not found"):
        _path(tmp_path, "G21 F600\nT3 M6\nG1 X1\nM2\n", tool_table=table)


@pytest.mark.parametrize(("text", "line", "what"), [
    ("T1 P1 Z5\nT1 P2\n", 2, "given twice"), ("T1 P1 K3\n", 1, "'K3' is not a tool-table"),
    ("P1 Z5\n", 1, "each of T"), ("T1.5 P1\n", 1, "whole numbers"),
    ("T1 P1 Z5 Z6\n", 1, "no word twice"), ("T1 P1 Zabc\n", 1, "is not a tool-table")])
def test_a_bad_tool_table_names_its_line(tmp_path, rs274, text, line, what):
    table = tmp_path / "bad.tbl"
    table.write_text(text)
    with pytest.raises(pmwm_pin.InvalidInput, match=rf"bad\.tbl: line {line}: .*{what}"):
        _path(tmp_path, "G21 F600\nG1 X1\nM2\n", tool_table=table)


def test_subroutines_are_found_beside_the_program_or_on_the_path(tmp_path, rs274):
    subs = tmp_path / "library"
    subs.mkdir()
    (subs / "square.ngc").write_text("o<square> sub\nG1 X#1\nG1 Y#1\no<square> endsub\nM2\n")
    text = "G21 F600\no<square> call [5]\nM2\n"
    with pytest.raises(pmwm_pin.InvalidInput, match="line 2: .*o<square>"):
        _path(tmp_path, text)
    path = _path(tmp_path, text, subroutine_path=[subs])
    assert np.abs(_end_mm(path) - (5, 5, 0)).max() < 1e-3
    (tmp_path / "square.ngc").write_text((subs / "square.ngc").read_text())
    assert np.abs(_end_mm(_path(tmp_path, text)) - (5, 5, 0)).max() < 1e-3  # beside it
    with pytest.raises(pmwm_pin.InvalidInput, match="--subroutine-path: .* is not a folder"):
        _path(tmp_path, text, subroutine_path=[tmp_path / "nowhere"])


def test_the_origin_is_along_the_unturned_part_frame(robots, tmp_path):
    """--origin moves program zero along {P}; --rotate turns the part about it."""
    robot = robots["II"]
    (tmp_path / "p.csv").write_text("x,y,z\n0,0,0\n5,0,0\n")
    path = nc.from_csv(tmp_path / "p.csv")
    r0p = nc.analysis.workpiece_rotation(robot.design)
    home = robot.tool_placement(robot.q0).translation
    origin = np.array([0.01, 0.02, 0.0])
    res = nc.analyse(robot, path, origin=origin, rotate=np.pi / 2, task=Task(collision=False))
    assert np.abs(res.positions[0] - (home + r0p @ origin)).max() < 1e-12
    turned = nc.analysis.workpiece_rotation(robot.design, np.pi / 2)
    assert np.abs(res.positions[-1] - (home + r0p @ origin + turned @ path.points[-1])).max() \
        < 1e-12

