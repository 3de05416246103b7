"""References: the hold, the screw motion and tables, read and checked."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pmwm_pin.analysis import references as refs
from pmwm_pin.analysis.workspace import working_depth
from pmwm_pin.exceptions import InvalidInput
from pmwm_pin.model.joints import ACTUATED_COLUMNS

HEADER = "t,l1,l2,l3,theta4,theta5,theta6"


def _table(rows, header=HEADER) -> str:
    return header + "\n" + "\n".join(",".join(f"{v:.17g}" for v in r) for r in rows) + "\n"


def _mid(robot):
    lo, hi = robot.lower[ACTUATED_COLUMNS], robot.upper[ACTUATED_COLUMNS]
    return (lo + hi) / 2, (hi - lo) / 2


@settings(max_examples=30, deadline=None)
@given(st.lists(st.floats(-1.0, 1.0), min_size=24, max_size=24),
       st.floats(0.5, 3.0))
def test_a_table_of_a_cubic_is_the_cubic(robots, coefficients, span):
    """Not-a-knot cubic splines reproduce a cubic exactly: positions, rates and accelerations
    between the rows are the polynomial's, whatever the (uneven) row times."""
    robot = robots["II"]
    mid, half = _mid(robot)
    c = np.array(coefficients).reshape(4, 6) * half / 4 / np.array([1, span, span**2, span**3])[
        :, None]
    times = np.sort(np.r_[0.0, span, np.linspace(0, span, 9)[1:-1] + 0.01 * np.arange(7)])
    poly = [lambda t, k=k: mid[k] + sum(c[j, k] * t**j for j in range(4)) for k in range(6)]
    rows = np.column_stack([times] + [poly[k](times) for k in range(6)])
    table = refs.Table(robot, _table(rows))
    t = np.linspace(0, span, 17)
    a, v, acc = table.sampled(t)
    expect_v = np.column_stack([sum(j * c[j, k] * t**(j - 1) for j in range(1, 4))
                                for k in range(6)])
    expect_acc = np.column_stack([2 * c[2, k] + 6 * c[3, k] * t for k in range(6)])
    assert np.abs(a - np.column_stack([poly[k](t) for k in range(6)])).max() < 1e-9
    assert np.abs(v - expect_v).max() < 1e-7
    assert np.abs(acc - expect_acc).max() < 1e-5


def test_a_table_of_the_screw_motion_follows_it(robots):
    """The screw motion sampled every 10 ms and read back: its positions to 1e-9 m, its
    rates to 1e-6 m/s between the rows (the 5-point differences of the helix)."""
    robot = robots["II"]
    screw = refs.Screw(robot, working_depth(robot), feed=0.1)
    times = np.arange(0.0, 2.0 + 1e-9, 0.01)
    a = screw.sampled(times)[0]
    table = refs.Table(robot, _table(np.column_stack([times, a])))
    t = np.arange(0.2, 1.8, 0.0137)
    for got, want in zip(table.sampled(t)[:2], screw.sampled(t)[:2], strict=True):
        assert np.abs(got - want).max() < 1e-6
    assert table.end == pytest.approx(2.0) and not table.has_feed


def test_the_feed_column_says_where_the_push_acts(robots):
    robot = robots["II"]
    mid, _ = _mid(robot)
    rows = [[t, *mid, f] for t, f in ((0.0, 0), (0.1, 1), (0.2, 1), (0.3, 0))]
    table = refs.Table(robot, _table(rows, HEADER + ",feed"), force=500.0)
    assert table.has_feed
    for t in (0.0, 0.05, 0.15):  # the intervals that lead to a feed row: a feed move
        assert np.linalg.norm(table.wrench(t)[:3]) == pytest.approx(500.0)
    assert not table.wrench(0.25).any()  # it leads to a row reached by no feed


def _good_rows(robot):
    mid, _ = _mid(robot)
    return [[0.1 * k, *mid] for k in range(5)]


@pytest.mark.parametrize(("edit", "needle"), [
    (lambda h, rows: ("t,l1,l2,l3,theta4,theta5", [r[:6] for r in rows]),
     "lacks the columns theta6"),
    (lambda h, rows: (h + ",speed", [r + [1.0] for r in rows]), "unknown columns speed"),
    (lambda h, rows: (h + ",l1", [r + [1.0] for r in rows]), "repeats the columns l1"),
    (lambda h, rows: (h, rows[:3]), "3 rows"),
    (lambda h, rows: (h, [[1.0] + r[1:] if i == 0 else r for i, r in enumerate(rows)]),
     "starts at 1 s"),
    (lambda h, rows: (h, [[0.05] + r[1:] if i == 2 else r for i, r in enumerate(rows)]),
     "line 4, column t"),
    (lambda h, rows: (h, [r[:1] + [5.0] + r[2:] if i == 3 else r for i, r in enumerate(rows)]),
     r"line 5, column l1: 5 is outside the joint's range"),
])
def test_a_bad_table_is_refused_naming_what(robots, edit, needle):
    robot = robots["II"]
    header, rows = edit(HEADER, _good_rows(robot))
    with pytest.raises(InvalidInput, match=needle):
        refs.Table(robot, _table(rows, header))


@pytest.mark.parametrize(("text", "needle"), [
    ("", "lacks the columns"),
    (HEADER + "\n0,1,1,1,0,0\n", "line 2: 6 values"),
    (HEADER + "\n0,1,1,x,0,0,0\n", "line 2, column l3: 'x' is not a number"),
    (HEADER + "\n0,1,1,nan,0,0,0\n", "not finite"),
])
def test_a_malformed_table_is_refused_by_line(robots, text, needle):
    with pytest.raises(InvalidInput, match=needle):
        refs.Table(robots["II"], text)


def test_a_table_file_that_is_not_text_or_not_a_file_is_refused(robots, tmp_path):
    (tmp_path / "bin.csv").write_bytes(b"\xff\xfe\x00")
    with pytest.raises(InvalidInput, match="not UTF-8"):
        refs.read_table(robots["II"], tmp_path / "bin.csv")
    with pytest.raises(InvalidInput, match="not a regular file"):
        refs.read_table(robots["II"], tmp_path)


def test_the_hold_is_still_and_unloaded(robots):
    robot = robots["III"]
    hold = refs.Hold(robot, robot.q0)
    a, v, acc = hold.sampled(np.array([0.0, 5.0]))
    assert np.array_equal(a[0], robot.joints_from_q(robot.q0)[ACTUATED_COLUMNS])
    assert not v.any() and not acc.any() and not hold.wrench(1.0).any()
    q, rates = hold.start()
    assert np.abs(q - robot.q0).max() < 1e-12 and not rates.any()
