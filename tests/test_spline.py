"""G5, G5.1 and G5.2 splines (:mod:`pmwm_pin.tasks.nc.spline`) against LinuxCNC's own formulas.

The curve against a literal port of LinuxCNC's ``Nmix``/``nurbs_point`` (its recursion on
closed knot intervals) and against the Bernstein form of the Béziers that G5 and G5.1 are;
the control points against the words of the program, derived by hand; the sampling
against the chordal tolerance, measured on a dense evaluation.
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import pmwm_pin
from pmwm_pin.tasks import nc
from pmwm_pin.tasks.nc import spline


def _linuxcnc_point(points, weights, k, u):
    """LinuxCNC's nurbs_point (nurbs_additional_functions.cc), transcribed literally."""
    n = len(points) - 1
    knots = [0 if i < k else (i - k + 1 if i <= n else n - k + 2) for i in range(n + k + 1)]

    def nmix(i, kk):
        if kk == 1:
            return 1.0 if knots[i] <= u <= knots[i + 1] else 0.0
        a, b = knots[i + kk - 1] - knots[i], knots[i + kk] - knots[i + 1]
        if a == 0 and b != 0:
            return (knots[i + kk] - u) * nmix(i + 1, kk - 1) / b
        if b == 0 and a != 0:
            return (u - knots[i]) * nmix(i, kk - 1) / a
        if a == 0 and b == 0:
            return 0.0
        return (u - knots[i]) * nmix(i, kk - 1) / a + (knots[i + kk] - u) * nmix(i + 1, kk - 1) / b

    den = sum(nmix(i, k) * weights[i] for i in range(n + 1))
    return sum(points[i] * nmix(i, k) * weights[i] / den for i in range(n + 1))


@settings(max_examples=60, deadline=None)
@given(st.integers(3, 5), st.integers(0, 4), st.data())
def test_the_curve_is_linuxcncs_nurbs(order, extra, data):
    count = order + extra
    pts = np.array(data.draw(st.lists(st.tuples(st.floats(-50, 50), st.floats(-50, 50)),
                                      min_size=count, max_size=count)))
    weights = np.array(data.draw(st.lists(st.floats(0.2, 5), min_size=count,
                                          max_size=count)))
    top = count - order + 1
    u = data.draw(st.floats(0, top))
    if abs(u - round(u)) < 1e-6 and 0 < round(u) < top:  # at an inner knot the literal
        u = round(u) + 0.25  # recursion counts both spans: it is defined between them
    ours = spline.evaluate(pts, weights, order, np.array([u]))[0]
    assert np.allclose(ours, _linuxcnc_point(pts, weights, order, u), atol=1e-9)


def test_g5_and_g51_are_the_beziers_of_their_words():
    t = np.linspace(0, 1, 7)
    p = np.array([[0.0, 0.0], [1.0, 3.0], [4.0, -1.0], [5.0, 1.0]])
    bern = ((1 - t) ** 3)[:, None] * p[0] + (3 * t * (1 - t) ** 2)[:, None] * p[1] + \
        (3 * t**2 * (1 - t))[:, None] * p[2] + (t**3)[:, None] * p[3]
    assert np.allclose(spline.evaluate(p, np.ones(4), 4, t), bern, atol=1e-12)
    q = p[:3]
    quad = ((1 - t) ** 2)[:, None] * q[0] + (2 * t * (1 - t))[:, None] * q[1] + \
        (t**2)[:, None] * q[2]
    assert np.allclose(spline.evaluate(q, np.ones(3), 3, t), quad, atol=1e-12)


def _distance_to_polyline(dense, poly):
    best = np.full(len(dense), np.inf)
    for a, b in zip(poly[:-1], poly[1:], strict=True):
        d = b - a
        s = np.clip(((dense - a) @ d) / max(d @ d, 1e-30), 0, 1)
        best = np.minimum(best, np.linalg.norm(dense - (a + s[:, None] * d), axis=1))
    return best


@pytest.mark.parametrize("tolerance", [0.1, 0.01, 0.001])
def test_the_samples_keep_the_chordal_tolerance(tolerance):
    p = np.array([[0.0, 0.0], [0.0, 10.0], [20.0, -10.0], [10.0, 0.0]])
    xy = spline.sample(p, np.ones(4), 4, tolerance, 2.0, most=10**6)
    poly = np.vstack([p[:1], xy])
    dense = spline.evaluate(p, np.ones(4), 4, np.linspace(0, 1, 100_001))
    err = _distance_to_polyline(dense, poly)
    assert err.max() <= tolerance and err.max() > 0.3 * tolerance  # not needlessly dense
    assert np.abs(xy[-1] - p[-1]).max() == 0 and (np.linalg.norm(np.diff(poly, axis=0),
                                                                 axis=1) <= 2.0 + 1e-9).all()


def _path(tmp_path, text, **kw):
    f = tmp_path / "p.ngc"
    f.write_text(text)
    return nc.load_path(f, tolerance=kw.pop("tolerance", 1e-6), **kw)


def _on_curve(path, line, cps, weights, order, scale=1.0):
    """Every point of ``line`` on the curve of ``cps`` (program units × scale -> mm)."""
    pts = path.points[path.line == line][:, :2] * 1e3
    dense = spline.evaluate(np.asarray(cps, float) * scale, np.asarray(weights, float), order,
                            np.linspace(0, len(cps) - order + 1, 200_001))
    gap = [np.min(np.linalg.norm(dense - p, axis=1)) for p in pts]
    return max(gap)


def test_g5_g51_and_g52_through_rs274_follow_their_control_points(tmp_path, rs274):
    text = ("G21 G17 F600\nG1 X1 Y1\n"
            "G5 I0 J10 P10 Q-10 X10 Y0\n"       # line 3: (1,1) (1,11) (20,-10) (10,0)
            "G5 P2 Q3 X20 Y0\n"                  # line 4: I, J = -(10, -10), P, Q of line 3
            "G5.1 I2 J3 X25 Y5\n"                # line 5: (20,0) (22,3) (25,5)
            "G91\nG5.2 X5 Y5 P1 L4\nX10 Y5 P2\nX10 Y-5 P1\nX15 Y0 P1\nG5.3\nG90\n"
            "G1 X0 Y0\nM2\n")                    # line 7-11: incremental from (25, 5)
    path = _path(tmp_path, text)
    assert _on_curve(path, 3, [[1, 1], [1, 11], [20, -10], [10, 0]], [1] * 4, 4) < 2e-3
    assert _on_curve(path, 4, [[10, 0], [0, 10], [22, 3], [20, 0]], [1] * 4, 4) < 2e-3
    assert _on_curve(path, 5, [[20, 0], [22, 3], [25, 5]], [1] * 3, 3) < 2e-3
    start = np.array([25.0, 5.0])
    cps = [start, start + (5, 5), start + (10, 5), start + (10, -5), start + (15, 0)]
    assert _on_curve(path, 11, cps, [1, 1, 2, 1, 1], 4) < 2e-3
    for line, end in ((3, (10, 0)), (4, (20, 0)), (5, (25, 5)), (11, (40, 5))):
        assert np.abs(path.points[path.line == line][-1, :2] * 1e3 - end).max() < 1e-9


def test_a_spline_in_inches_in_a_turned_work_system(tmp_path, rs274):
    """G20 and G10 L2 R90: the curve is turned with its control points, in inches."""
    path = _path(tmp_path, "G20 G17 F20\nG10 L2 P1 R90\nG5.1 I1 J0 X1 Y1\nM2\n")
    turned = np.array([[0, 0], [0, 1], [-1, 1]]) * 25.4  # Rz(90) of (0,0) (1,0) (1,1)
    assert _on_curve(path, 3, turned, [1, 1, 1], 3) < 2e-3


def test_a_spline_pmwm_cannot_read_is_refused(tmp_path, rs274):
    (tmp_path / "curve.ngc").write_text("o<curve> sub\nG5.1 I1 J1 X2 Y0\no<curve> endsub\nM2\n")
    with pytest.raises(pmwm_pin.InvalidInput, match="line 2: a spline whose words pmwm could "
                                                    "not read"):
        _path(tmp_path, "G21 F600\no<curve> call\nM2\n")
    with pytest.raises(pmwm_pin.InvalidInput, match="line 3: Splines must be in the XY plane"):
        _path(tmp_path, "G21 F600\nG18\nG5 I0 J1 P1 Q0 X1 Z1\nM2\n")


def test_a_spline_beyond_the_paths_budget_or_reach_is_refused(tmp_path, rs274):
    """Refused before its points are made: too many of them, or a control point 10 m out."""
    with pytest.raises(ValueError):
        spline.sample(np.array([[0.0, 0.0], [0.0, 10.0], [10.0, 0.0]]), np.ones(3), 3, 1e-9,
                      2.0, most=1000)
    with pytest.raises(pmwm_pin.InvalidInput, match=r"line 2: a move of .* m: the path "
                                                    r"would need more than 1,000,000 points"):
        _path(tmp_path, "G21 F600\nG5.1 I0 J3000 X9000 Y0\nM2\n", tolerance=1e-12)
    with pytest.raises(pmwm_pin.InvalidInput, match="line 2: a control point: x = 2e\\+07 mm "
                                                    "is beyond 10 m"):
        _path(tmp_path, "G21 F600\nG5.1 I20000000 J0 X1 Y0\nM2\n")


def test_splines_in_a_loop_and_in_a_subroutine_of_the_program(tmp_path, rs274):
    text = ("G21 F600\no10 sub\nG5.1 I1 J1 X[#1] Y0\no10 endsub\n#2=1\n"
            "o20 while [#2 le 3]\no10 call [#2 * 2]\n#2=[#2+1]\no20 endwhile\nM2\n")
    path = _path(tmp_path, text)
    ends = [path.points[k, 0] * 1e3 for k in range(1, len(path.points))
            if path.move[k] != path.move[k - 1] or k == len(path.points) - 1]
    assert path.moves == 3 and np.allclose(path.points[-1, :2] * 1e3, (6, 0))
    assert len(ends) >= 3


@settings(max_examples=300, deadline=None)
@given(st.text(alphabet="gG5.123xyijpqlXYIJPQL0-9[]#<>_+-*/ ();,aAbs\t", max_size=60))
def test_any_line_is_captured_or_left_alone(text):
    """The marking reads every line without failing: a spline's words, or nothing."""
    from pmwm_pin.tasks.nc.marking import marked

    copy, origin = marked(f"G21 F600\n{text}\nM2\n".encode("latin-1"))
    assert len(origin) == len(copy.split(b"\n"))  # a number for each line of the copy
    assert text.encode("latin-1") in copy or "#<_line>" in text.lower() or "print" in \
        text.lower()
