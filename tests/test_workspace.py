"""Workspace: closed-form measures vs SVD, sweep vs Gosselin sections, the desired fit."""

import math

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import pmwm_pin
from pmwm_pin.analysis import workspace as ws
from pmwm_pin.analysis.workspace import band
from pmwm_pin.analysis.workspace.cylinder import split_cells
from pmwm_pin.model.jacobian import paper_matrices, scaled
from pmwm_pin.model.joints import COLUMN, JOINT_NAMES
from pmwm_pin.model.kinematics import platform_configurations
from pmwm_pin.task import working_rotation


@pytest.fixture(scope="module")
def fits(robots):
    return {c: ws.desired_fit(robots[c]) for c in robots}


@settings(max_examples=300, deadline=None)
@given(st.lists(st.floats(-10, 10), min_size=9, max_size=9))
def test_closed_form_sigma_min_equals_svd(entries):
    """Error bound: rounding of σ_max; of σ_min amplified by (σ_max / σ_mid)²; and √eps of
    σ_min when σ_mid ≈ σ_min (a double root of the quadratic)."""
    k = np.array(entries).reshape(3, 3)
    s_max, s_mid, s_min = np.linalg.svd(k, compute_uv=False)
    got = ws.sigma_min_3x3([np.array([x]) for x in entries])[0]
    with np.errstate(over="ignore"):  # a huge bound (σ_mid ≈ 0) is no bound at all
        amplified = s_min * (s_max / s_mid) ** 2 if s_min > 0 else 0.0
    assert abs(got - s_min) <= 1e-14 * s_max + 1e-13 * amplified + 3e-8 * s_min


def test_parallel_measure_equals_the_paper_matrices_and_dl_do3(robots):
    """K from the leg-length gradients equals S_i3 · O4J_c of eq. (9), and σ_min matches; it
    is σ_min of ∂l/∂O3 by central differences of the closed form."""
    robot = robots["II"]
    rng = np.random.default_rng(2)
    pts = np.column_stack([rng.uniform(-0.3, 0.3, 50), rng.uniform(-0.3, 0.3, 50),
                           rng.uniform(1.1, 1.6, 50)])
    q = platform_configurations(robot, pts)
    m = paper_matrices(robot.geometry, robot.joints_from_q(q))
    _, ks = scaled(m.J_c, m.K, 0.55, robot.joints_from_q(q))
    expected = np.linalg.svd(ks, compute_uv=False)[:, -1]
    ev = ws.evaluate(ws.Problem.from_robot(robot), pts)
    assert np.allclose(ev.sigma_parallel, expected, atol=1e-7)
    legs = [JOINT_NAMES.index(f"leg{i}_slide") for i in (1, 2, 3)]
    h = 1e-6
    for k in range(0, 50, 7):
        cols = [(robot.joints_from_q(platform_configurations(robot, (pts[k] + h * e)[None]))
                 - robot.joints_from_q(platform_configurations(robot, (pts[k] - h * e)[None])))
                [0, legs] / (2 * h) for e in np.eye(3)]
        dl_do3 = np.column_stack(cols)
        assert ev.sigma_parallel[k] == pytest.approx(
            np.linalg.svd(dl_do3, compute_uv=False)[-1], abs=1e-7)
    # and the wrist measure vanishes with sin θ5
    t5 = robot.joints_from_q(q)[:, JOINT_NAMES.index("wrist_pitch")]
    assert np.allclose(ev.sigma_wrist, np.sqrt(1 - np.abs(np.cos(t5))), atol=1e-12)


def test_evaluation_agrees_with_tcp_inverse_kinematics(robots):
    robot = robots["III"]
    rng = np.random.default_rng(4)
    n = 4000
    pts = np.column_stack([rng.uniform(-0.7, 0.7, n), rng.uniform(-0.7, 0.7, n),
                           rng.uniform(0.5, 2.2, n)])
    ev = ws.evaluate(ws.Problem.from_robot(robot), pts)
    # independent: the TCP pose of each point, through the robot's inverse kinematics
    r06 = working_rotation()
    d = robot.design
    z3 = pts / np.linalg.norm(pts, axis=1, keepdims=True)
    tcp = pts + (d.d4 + d.d5) * z3 + d.d6 * r06[:, 2]
    ik = robot.inverse_kinematics_batch(tcp, np.broadcast_to(r06, (n, 3, 3)))
    assert 0.02 < ik.reachable.mean() < 0.9
    assert np.array_equal(ev.reachable, ik.reachable)
    # the binding constraint of an unreachable point is violated there
    bad = ~ev.reachable
    names = ev.binding_names()[bad]
    joints = ik.joints[bad]
    for name, row in zip(names[:200], joints[:200], strict=False):
        joint, side = name.rsplit(" ", 1)
        k = JOINT_NAMES.index(joint)
        if side == "lower":
            assert row[k] < robot.lower[k]
        else:
            assert row[k] > robot.upper[k]


def test_first_order_distance_is_the_distance_to_the_boundary(robots):
    """From points 5-30 mm inside, walk down the binding margin: the boundary is where predicted.

    The first-order distance m / |∇m| matches the distance along the steepest descent of the
    binding constraint's margin to within 2 % (the boundaries are smooth and barely curved at
    that scale).
    """
    robot = robots["II"]
    prob = ws.Problem.from_robot(robot)
    rng = np.random.default_rng(8)
    pts = np.column_stack([rng.uniform(-0.4, 0.4, 3000), rng.uniform(-0.4, 0.4, 3000),
                           rng.uniform(1.1, 1.6, 3000)])
    ev = ws.evaluate(prob, pts)
    pick = np.flatnonzero((ev.clearance > 0.005) & (ev.clearance < 0.03))[:25]
    assert len(pick) >= 10

    def margin(x, c):
        return ws.raw_margins(prob, ws.point_measures(prob, np.asarray(x, float).reshape(3, -1)))[c]

    for k in pick:
        c, p = int(ev.binding[k]), pts[k]
        h = 1e-7
        grad = np.array([(margin(p + h * e, c) - margin(p - h * e, c))[0] / (2 * h)
                         for e in np.eye(3)])
        step = -grad / np.linalg.norm(grad)
        a, b = 0.0, 3 * ev.clearance[k]
        assert margin(p + b * step, c)[0] < 0
        for _ in range(60):
            mid = 0.5 * (a + b)
            a, b = (mid, b) if margin(p + mid * step, c)[0] >= 0 else (a, mid)
        assert a == pytest.approx(ev.clearance[k], rel=0.02)


def test_points_either_side_of_every_section_boundary(robots):
    robot = robots["II"]
    prob = ws.Problem.from_robot(robot)
    sec = ws.sections(robot, [1.2, 1.45], n_rays=72)
    for s in sec:
        checked = set()
        for psi, ivs, tags in zip(s.angles, s.intervals, s.binding, strict=True):
            u = np.array([math.cos(psi), math.sin(psi), 0.0])
            for (r0, r1), (_, outer) in zip(ivs, tags, strict=True):
                inside = ws.evaluate(prob, (u * (r1 - 1e-5) + [0, 0, s.z])[None])
                outside = ws.evaluate(prob, (u * (r1 + 1e-5) + [0, 0, s.z])[None],
                                      distances=True)
                assert inside.feasible[0] and not outside.feasible[0]
                # the section's binding constraint is the violated one (ties are exact:
                # leg1_sx ≡ central_ux, and legs 2 and 3 mirror each other on y0 = 0)
                got = outside.distances[ws.CONSTRAINTS.index(outer), 0]
                assert got == pytest.approx(outside.clearance[0], rel=1e-5)
                checked.add(outer.rsplit(" ", 1)[0].rstrip("123"))
                if r0 > 0:
                    assert not ws.evaluate(prob, (u * (r0 - 1e-5) + [0, 0, s.z])[None]).feasible[0]
        assert len(checked) >= 2  # several different constraints bound the section


def test_sections_and_the_dense_sweep_agree(robots):
    robot = robots["III"]
    prob = ws.Problem.from_robot(robot)
    h = 0.004
    for z in (1.3, 1.6, 1.9):
        s = ws.sections(robot, [z], n_rays=720)[0]
        xs = np.arange(-1.2, 1.2, h)
        x, y = np.meshgrid(xs, xs)
        ev = ws.evaluate(prob, np.column_stack([x.ravel(), y.ravel(), np.full(x.size, z)]))
        area_grid = ev.feasible.sum() * h * h
        b = s.boundary_points()
        perimeter = np.linalg.norm(np.diff(np.vstack([b, b[:1]])[:, :2], axis=0), axis=1).sum()
        assert abs(area_grid - s.area) <= perimeter * h, (z, area_grid, s.area)
        assert s.area > 0.1
    sweep = ws.sweep(robot, spacing=0.025, collision=False)
    secs = ws.sections(robot, np.arange(0.0125, 2.3, 0.025), n_rays=180, samples=150)
    assert sweep.volume == pytest.approx(ws.volume_from_sections(secs), rel=0.03)


def test_desired_fit_matches_the_paper(fits, robots):
    assert not fits["I"].meets and fits["I"].depth_band is None
    assert fits["II"].meets and fits["III"].meets
    for case in ("II", "III"):
        f = fits[case]
        lo, hi = f.depth_band
        assert lo < f.working_depth < hi and f.working_depth == pytest.approx((lo + hi) / 2)
        assert f.resolution <= 0.001
        assert f.working.fits and f.working.unresolved == 0
        assert min(f.margins().values()) > 0
        assert len(f.limits) == 2 and all(not c.fits for c in f.limits)
        # the closest bodies are really that far apart somewhere in the cylinder
        gap = f.margins()["self-collision"]
        assert 0.05 < gap < 1.0 and all(robots[case].model.existFrame(n)
                                        for n in f.working.collision_pair)
    best = fits["I"].limits[0]
    assert best.clearance < 0 and best.binding.rsplit(" ", 1)[1] in ("lower", "upper")


@pytest.mark.parametrize("case", ["II", "III"])
def test_smallest_margin_only_keeps_the_smallest_margin(robots, fits, case):
    """The design search's fit: the same smallest margin and binding constraint; the
    self-collision entry only where it is that smallest margin."""
    full = fits[case].margins()
    fit = ws.desired_fit(robots[case], smallest_margin=True)
    smallest = fit.margins()
    assert (fit.depth_band, fit.working_depth) == (fits[case].depth_band, fits[case].working_depth)
    assert next(iter(smallest.items())) == next(iter(full.items()))
    assert smallest == {k: v for k, v in full.items()
                        if k != "self-collision" or k == next(iter(full))}


@pytest.mark.parametrize("case", ["II", "III"])
def test_band_ends_are_confirmed_by_brute_force(robots, fits, case):
    """The band is conservative: at its very ends a dense fixed grid finds no violation (the
    old band's end for II, 1360.0 mm, held one of 0.17 mm on the rim); 3 mm outside it finds
    one (the ends are verified, rounded inward to 1 mm: within 2 mm of the true ends)."""
    robot = robots[case]
    prob = ws.Problem.from_robot(robot)
    lo, hi = fits[case].depth_band

    def brute_min(zc):
        ring = np.linspace(0, 2 * math.pi, 1200, endpoint=False)
        zs = np.linspace(zc - 0.2, zc + 0.2, 201)
        rim = np.column_stack([np.tile(0.3 * np.cos(ring), len(zs)),
                               np.tile(0.3 * np.sin(ring), len(zs)), np.repeat(zs, len(ring))])
        xs = np.arange(-0.3, 0.3001, 0.003)
        x, y = np.meshgrid(xs, xs)
        inside = x**2 + y**2 <= 0.09
        faces = np.vstack([np.column_stack([x[inside], y[inside], np.full(inside.sum(), z)])
                           for z in (zc - 0.2, zc + 0.2)])
        ev = ws.evaluate(prob, np.vstack([rim, faces]))
        return ev.clearance.min()

    assert brute_min(lo) >= 0 and brute_min(hi) >= 0
    assert brute_min(lo - 0.003) < 0 and brute_min(hi + 0.003) < 0


def test_band_limits_are_violations_or_unverified_cells(fits, robots):
    """Each check beyond a band end holds a sample inside the cylinder of its depth that
    violates a constraint or lies within reach of a boundary from a cell of the finest size
    (so the cell cannot be certified), by an independent evaluation; and the band ends are
    within twice the resolution of those depths (verified, then rounded inward)."""
    for case in ("II", "III"):
        f = fits[case]
        prob = ws.Problem.from_robot(robots[case])
        for limit, end, sign in zip(f.limits, f.depth_band, (-1, 1), strict=True):
            p = limit.worst_point
            assert np.hypot(p[0], p[1]) <= f.radius + 1e-12
            assert abs(p[2] - limit.depth) <= f.height / 2 + 1e-12
            reach = ws.SAFETY * math.sqrt(3) / 2 * f.resolution
            assert ws.evaluate(prob, p[None]).clearance[0] < reach
            assert 0 < sign * (limit.depth - end) <= 2 * f.resolution * (1 + 1e-9)


def test_every_depth_inside_a_band_fits_on_its_own(fits, robots):
    """The band is certified by slabs of the union of cylinders; each cylinder alone agrees
    (at the very ends, to the resolution: a violation there is smaller than it)."""
    robot = robots["III"]
    prob = ws.Problem.from_robot(robot)
    f = fits["III"]
    lo, hi = f.depth_band
    for z in np.linspace(lo + f.resolution, hi - f.resolution, 12):
        assert ws.check_cylinder(robot, prob, float(z), collision=False).fits, z
    for z in (lo, hi):
        check = ws.check_cylinder(robot, prob, z, collision=False)
        assert check.fits or check.clearance > -f.resolution


@settings(max_examples=200, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_violations_are_where_the_smallest_margin_is_negative(robots, seed):
    """By comparisons alone, the same points as the margins: values at their bounds,
    beyond them, NaN and infinities included."""
    from pmwm_pin.analysis.workspace import measures

    prob = ws.Problem.from_robot(robots["II"])
    rng = np.random.default_rng(seed)
    n = 64
    lo, hi = prob.lower[:, None], prob.upper[:, None]
    m = np.empty((measures.N_MEASURES, n))
    m[:measures.N_JOINTS] = lo + rng.uniform(-0.02, 1.02, (measures.N_JOINTS, n)) * (hi - lo)
    m[measures.N_JOINTS:] = rng.uniform(0.0, 0.2, (2, n))
    for value in (lo, hi):  # exactly at a bound
        at = rng.random((measures.N_JOINTS, n)) < 0.05
        m[:measures.N_JOINTS][at] = np.broadcast_to(value, at.shape)[at]
    m[measures.N_JOINTS:][rng.random((2, n)) < 0.05] = prob.sigma_threshold
    m[rng.random(m.shape) < 0.005] = rng.choice([np.nan, np.inf, -np.inf])
    raw = ws.measures.smallest_margin(prob, m)[0]
    assert np.array_equal(measures.violated(prob, m), raw < 0)
    assert np.array_equal(measures.violations(prob, m), np.where(raw < 0, raw, np.inf))


def test_prescreen_rules_out_only_real_violations(robots):
    robot = robots["I"]
    prob = ws.Problem.from_robot(robot)
    levels = np.arange(0.05, 1.75, 0.008)
    screen = ws.prescreen(prob, levels, 0.3)
    assert 20 < len(screen.checks) < len(levels) - 20
    for k, c in screen.checks.items():
        p = c.worst_point
        assert np.hypot(p[0], p[1]) <= 0.3 + 1e-12 and p[2] == levels[k]
        assert ws.feasibility(prob, p[:, None].copy())[0][0] < 0 and c.clearance < 0


@pytest.mark.parametrize("case", ["I", "II"])
def test_prescreen_in_two_passes_equals_every_sample_at_once(robots, case):
    """The first pass's subset decides the discs it finds bad; the others are sampled
    whole, and a bad disc's check, asked for one by one or all at once, is its most
    violated sample among all of them, as one evaluation of every sample gives."""
    prob = ws.Problem.from_robot(robots[case])
    levels = np.arange(0.05, 2.2, 0.008)
    cells, size = ws.cylinder.cylinder_cells(0.0, 0.3, 0.06, 0.06)
    _, disc = ws.cylinder.project_cells(cells, size, 0.3)
    pts = np.repeat(disc[None], len(levels), axis=0)
    pts[:, :, 2] = levels[:, None]
    raw = ws.feasibility(prob, pts.reshape(-1, 3).T.copy())[0].reshape(len(levels), -1)
    screen = ws.prescreen(prob, levels, 0.3)
    assert np.array_equal(screen.bad, (raw < 0).any(axis=1))
    assert 20 < screen.bad.sum() < len(levels) - 20
    bad = np.flatnonzero(screen.bad)
    some = screen.checks_of(bad[::7].tolist())  # a few first, the others afterwards
    every = screen.checks
    assert set(every) == set(bad.tolist()) and all(every[k] is c for k, c in some.items())
    for k, c in every.items():
        assert np.array_equal(c.worst_point, pts[k, np.argmin(raw[k])])
    shallow = ws.prescreen(prob, levels[:15], 0.3)  # every disc bad in the first pass
    assert shallow.bad.all() and len(shallow.checks) == 15


@pytest.mark.parametrize("size", [(0.04, 0.04, 0.04), (0.04, 0.04, 0.005), (0.003, 0.003, 0.0007)])
def test_split_cells_tile_their_parent(size):
    size = np.array(size)
    centre = np.array([[0.1, -0.2, 1.3]])
    children, child = split_cells(centre, size, 0.001)
    assert np.prod(child) * len(children) == pytest.approx(np.prod(size))
    assert (np.abs(children - centre) <= size / 2 - child / 2 + 1e-15).all()
    assert len({tuple(c) for c in np.round(children, 12)}) == len(children)
    assert (child >= np.minimum(size, 0.001) - 1e-15).all()  # no axis cut below the finest
    assert child.max() <= max(size.max() / 2, 0.001) + 1e-15 or size.max() <= 0.001


def _gaps(good, lo, hi):
    """The sub-intervals of [lo, hi] outside the union of intervals ``good``."""
    gaps, at = [], lo
    for a, b in good:
        if b < lo or a > hi:
            continue
        if a > at:
            gaps.append((at, a))
        at = max(at, b)
    if at < hi:
        gaps.append((at, hi))
    return [(a, b) for a, b in gaps if b - a > 1e-12]


def _assert_bands_match(bands, truth, res):
    for lo, hi in bands:  # each found band lies in a true band, to the resolution
        t_lo, t_hi = next(t for t in truth if t[0] - 1e-9 <= lo and hi <= t[1] + 1e-9)
        assert lo <= t_lo + 2 * res + 1e-9 and hi >= t_hi - 2 * res - 1e-9
    for t_lo, t_hi in truth:  # every true band wider than the resolution is found
        if t_hi - t_lo > 3 * res:
            assert any(lo <= hi and t_lo - 1e-9 <= lo and hi <= t_hi + 1e-9
                       for lo, hi in bands), (t_lo, t_hi, bands)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(0.07, 1.93), min_size=2, max_size=8, unique=True), st.booleans(),
       st.data())
def test_band_search_finds_the_bands_of_a_known_set(ends, screened, data):
    """The search logic alone, on a stand-in feasible set: disc heights in a union of
    intervals G (a cylinder fits iff its height range lies in G), with or without a
    prescreen that knows G at its discs. Every band of feasible centre depths wider than the
    resolution is found, within twice the resolution (ends rounded inward) and inside the
    true band, and no other."""
    ends = sorted(ends)
    good = list(zip(ends[::2], ends[1::2], strict=False))
    h, res, step = 0.4, 0.001, 0.008

    def bad_point(lo, hi):  # a height in [lo, hi] outside G, or None
        gaps = _gaps(good, lo, hi)
        if not gaps:
            return None
        a, b = gaps[data.draw(st.integers(0, len(gaps) - 1))]
        return a + (b - a) * data.draw(st.floats(0.01, 0.99))

    def violation(depth, zeta):
        return ws.CylinderCheck(depth, False, -0.001, np.array([0.3, 0.0, zeta]), "stand-in", 1, 0)

    def check(depth, height):
        zeta = bad_point(depth - height / 2, depth + height / 2)
        if zeta is None:
            return ws.CylinderCheck(depth, True, 0.01, np.array([0.0, 0.0, depth]), "", 1, 0)
        return violation(depth, zeta)

    levels = np.arange(0.0, 2.0 + 1e-9, step)
    bad = [z for z in levels if screened and not any(a <= z <= b for a, b in good)]
    edges = ([(levels[0] - step, violation(0.0, levels[0] - step))]
             + [(z, violation(z, z)) for z in bad]
             + [(levels[-1] + step, violation(0.0, levels[-1] + step))])
    found = band.search(check, band.initial_runs(edges, step, h, res), height=h, resolution=res)
    # an interval as long as the cylinder to rounding holds a band of one depth: the
    # checker's own sums may fit the cylinder there (1.9 - 1.5 < 0.4 by an ulp)
    truth = [(a + h / 2, b - h / 2) for a, b in good if b - a >= h - 1e-12]
    _assert_bands_match(sorted(found.found), truth, res)
    for (lo, hi), limits in found.found.items():
        assert len(limits) == 2 and not any(c.fits for c in limits)
        for limit, end, sign in zip(limits, (lo, hi), (-1, 1), strict=True):
            assert 0 < sign * (limit.depth - end) <= 2 * res + 1e-12
            assert abs(limit.worst_point[2] - limit.depth) <= h / 2 + 1e-9


@settings(max_examples=40, deadline=None)
@given(st.lists(st.floats(0.07, 1.93), min_size=2, max_size=8, unique=True),
       st.integers(0, 3))
def test_band_ends_grown_side_by_side_give_the_same_bands(ends, ahead):
    """The two ends of a band grow side by side, each round's slabs checked in one call
    (the first ones with the run's middle cylinder), each end also checking the ``ahead``
    slabs its bisection asks for next if every check fits: the same bands, limits and
    failures as one check at a time without looking ahead, in no more calls."""
    ends = sorted(ends)
    good = list(zip(ends[::2], ends[1::2], strict=False))
    h, res, step = 0.4, 0.001, 0.008

    def check(depth, height):  # deterministic: the middle of the first gap
        gaps = _gaps(good, depth - height / 2, depth + height / 2)
        if not gaps:
            return ws.CylinderCheck(depth, True, 0.01, np.array([0.0, 0.0, depth]), "", 1, 0)
        zeta = 0.5 * sum(gaps[0])
        return ws.CylinderCheck(depth, False, -0.001, np.array([0.3, 0.0, zeta]), "x", 1, 0)

    def counted(calls):
        def check_many(cylinders):
            calls.append(len(cylinders))
            return [check(*c) for c in cylinders]
        return check_many

    levels = np.arange(0.0, 2.0 + 1e-9, step)
    edges = [(levels[0] - step, check(0.0, 0.0)), (levels[-1] + step, check(0.0, 0.0))]
    runs = band.initial_runs(edges, step, h, res)
    single, paired, ahead_calls = [], [], []
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(band, "AHEAD", 0)
        one = band.search(None, runs, height=h, resolution=res, check_many=counted(single))
        two = band.search(None, runs, height=h, resolution=res, check_many=counted(paired))
        mp.setattr(band, "AHEAD", ahead)
        more = band.search(None, runs, height=h, resolution=res,
                           check_many=counted(ahead_calls))
    for other in (two, more):
        assert list(one.found) == list(other.found)
        for a, b in zip(one.found.values(), other.found.values(), strict=True):
            assert [(c.depth, c.worst_point.tolist()) for c in a] == \
                [(c.depth, c.worst_point.tolist()) for c in b]
        assert [c.depth for c in one.failed] == [c.depth for c in other.failed]
    assert len(ahead_calls) <= len(paired) <= len(single)
    assert max(ahead_calls) <= 1 + 2 * (ahead + 1)
    if one.found:
        assert max(paired) == 3


def test_several_cylinders_checked_at_once_are_each_checked_alone(robots, fits):
    """check_cylinders refines several cylinders together; each result equals
    check_cylinder's alone: a whole cylinder that fits, one that violates, thin slabs at
    and beyond a band end (one unresolved or violating), self-collision on."""
    robot = robots["II"]
    prob = ws.Problem.from_robot(robot)
    lo, hi = fits["II"].depth_band
    cylinders = [(0.5 * (lo + hi), 0.4), (1.0, 0.4), (lo - 0.2 + 0.0005, 0.001),
                 (hi + 0.2 + 0.002, 0.004), (lo - 0.2 - 0.001, 0.002), (hi + 0.19, 0.02)]
    together = ws.cylinder.check_cylinders(robot, prob, cylinders)
    assert {c.fits for c in together} == {True, False}
    for (depth, height), got in zip(cylinders, together, strict=True):
        alone = ws.check_cylinder(robot, prob, depth, height=height)
        assert (got.depth, got.fits, got.clearance, got.binding, got.samples, got.unresolved,
                got.distances) == (alone.depth, alone.fits, alone.clearance, alone.binding,
                                   alone.samples, alone.unresolved, alone.distances)
        assert np.array_equal(got.worst_point, alone.worst_point)


def test_coarse_cells_sample_self_collision_every_40_mm(robots, fits, monkeypatch):
    """A check from 80 mm cells (the band search's) gives coal the samples of 40 mm
    sub-cells of the cells it accepts: every point of the cylinder lies within a 40 mm
    cell's half-diagonal of a self-collision sample, as from 40 mm cells (the 80 mm cells'
    own samples alone leave points 60 mm away)."""
    robot = robots["II"]
    prob = ws.Problem.from_robot(robot)
    depth = sum(fits["II"].depth_band) / 2
    seen = []
    real = ws.cylinder.platform_configurations

    def record(model, points, **kw):
        seen.append(np.asarray(points).copy())
        return real(model, points, **kw)

    monkeypatch.setattr(ws.cylinder, "platform_configurations", record)
    rng = np.random.default_rng(3)
    r, phi = 0.3 * np.sqrt(rng.uniform(0, 1, 3000)), rng.uniform(0, 2 * np.pi, 3000)
    probe = np.column_stack([r * np.cos(phi), r * np.sin(phi),
                             depth + rng.uniform(-0.2, 0.2, 3000)])
    reach = {}
    for coarse in (0.04, 0.08):
        seen.clear()
        assert ws.cylinder.check_cylinders(robot, prob, [(depth, 0.4)], coarse=coarse)[0].fits
        samples = np.vstack(seen)
        reach[coarse] = np.sqrt(((probe[:, None] - samples[None]) ** 2).sum(-1)).min(1).max()
    assert reach[0.08] <= 0.5 * np.sqrt(3) * 0.04 + 1e-9
    assert reach[0.04] <= 0.5 * np.sqrt(3) * 0.04 + 1e-9


def test_a_dive_decides_a_check_as_the_full_refinement_does(robots, fits):
    """A dive (the few most nearly crossed cells a level) fails a cylinder only where the
    full refinement fails it too; where it does not fail, the full check is the result, so
    the fits, samples and margins equal check_cylinder's. Thin slabs at and beyond a band
    end (fitting, unresolved, violating), a whole cylinder, with dives of 1 and 4 cells."""
    robot = robots["II"]
    prob = ws.Problem.from_robot(robot)
    lo, hi = fits["II"].depth_band
    cylinders = [(0.5 * (lo + hi), 0.4)]
    for end, sign in ((lo, -1), (hi, 1)):
        cylinders += [(end + sign * (0.2 + k * 0.0005), 0.001) for k in range(-3, 6)]
    full = ws.cylinder.check_cylinders(robot, prob, cylinders)
    assert {c.fits for c in full} == {True, False}
    for dive in (1, 4):
        dived = ws.cylinder.check_cylinders(robot, prob, cylinders, dive=dive)
        assert [c.fits for c in dived] == [c.fits for c in full]
        for (_, height), got, want in zip(cylinders, dived, full, strict=True):
            if want.fits:
                assert (got.samples, got.clearance, got.distances) == \
                    (want.samples, want.clearance, want.distances)
            else:  # the dive's own worst sample: in the cylinder, and not certified
                assert got.clearance < 1e-3
                assert abs(got.worst_point[2] - got.depth) <= height / 2 + 1e-12
        failed = [(g.samples, w.samples) for g, w in zip(dived, full, strict=True)
                  if not w.fits]
        assert sum(g for g, _ in failed) < sum(w for _, w in failed)  # what a dive is for
    # dives and full checks in one call go level by level together, each as it goes alone
    dives = [4 * (k % 2) for k in range(len(cylinders))]
    mixed = ws.cylinder.check_cylinders(robot, prob, cylinders, dive=dives)
    for cylinder, k, got in zip(cylinders, dives, mixed, strict=True):
        alone = ws.cylinder.check_cylinders(robot, prob, [cylinder], dive=k)[0]
        assert (got.fits, got.clearance, got.samples, got.unresolved, got.distances) == \
            (alone.fits, alone.clearance, alone.samples, alone.unresolved, alone.distances)
        assert np.array_equal(got.worst_point, alone.worst_point)


def test_box_reach_is_the_margin_fall_to_the_box_corners(robots):
    """Evaluation.box, m / Σ|∂m/∂x_i| h_i, against the margins evaluated at the box's 8
    corners: to first order the margin falls most at a corner, by Σ|∂m/∂x_i| h_i; for boxes
    of 0.5-2 mm the ratio agrees within 2 % wherever a boundary is within reach (box < 20)."""
    robot = robots["II"]
    prob = ws.Problem.from_robot(robot)
    rng = np.random.default_rng(5)
    pts = np.column_stack([rng.uniform(-0.3, 0.3, 4000), rng.uniform(-0.3, 0.3, 4000),
                           rng.uniform(1.1, 1.6, 4000)])
    half = rng.uniform(0.25e-3, 1e-3, (4000, 3))
    ev = ws.measures.evaluate_serial(prob, pts, False, half=half)
    m0 = ws.raw_margins(prob, ws.point_measures(prob, pts.T.copy()))
    fall = np.zeros_like(m0)
    for signs in np.array(np.meshgrid(*[(-1.0, 1.0)] * 3)).reshape(3, -1).T:
        corner = ws.raw_margins(prob, ws.point_measures(prob, (pts + signs * half).T.copy()))
        fall = np.maximum(fall, m0 - corner)
    with np.errstate(all="ignore"):
        ratio = np.where(fall > 0, m0 / fall, np.inf).min(axis=0)
    near = np.isfinite(ratio) & (ratio > 0) & (ev.box < 20)
    assert near.sum() >= 50
    np.testing.assert_allclose(ev.box[near], ratio[near], rtol=0.02)
    # the ball is the weaker test: the box's reach is at most |∇m| × the half-diagonal
    ball = ev.clearance / np.linalg.norm(half, axis=1)
    assert np.all(ev.box[near] >= ball[near] * (1 - 1e-12))


def test_cylinder_check_reports_the_violation(robots):
    robot = robots["II"]
    prob = ws.Problem.from_robot(robot)
    bad = ws.check_cylinder(robot, prob, 1.0)
    assert not bad.fits and bad.clearance < 0
    assert np.hypot(*bad.worst_point[:2]) <= 0.3 + 1e-12
    assert abs(bad.worst_point[2] - 1.0) <= 0.2 + 1e-12
    assert bad.binding in ws.CONSTRAINTS


def test_sweep_classifies_and_collision_points_really_collide(robots):
    robot = robots["II"]
    sw = ws.sweep(robot, spacing=0.05)
    assert sw.volume > 0.2
    assert sw.evaluation.feasible.sum() > 1000
    # no self-collision in the workspace; a leg swung across the axis collides, with distance < 0
    q = np.repeat(robot.q0[None], 3, axis=0)
    q[1, robot.q_index[COLUMN["leg1_sy"]]] = -0.7
    q[2, robot.q_index[COLUMN["leg2_sy"]]] = -0.7
    hit = pmwm_pin.model.collision.in_collision_batch(robot, q)
    assert hit.tolist() == [False, True, True]
    for qq, h in zip(q, hit, strict=True):
        pin.computeDistances(robot.model, robot.data, robot.collision_model, robot.collision_data,
                             qq)
        dmin = min(r.min_distance for r in robot.collision_data.distanceResults)
        assert (dmin < 0) == h
        assert robot.in_collision(qq) == h


def test_leg_one_spherical_x_angle_is_the_central_axis_angle(robots):
    """A geometric identity the sections show: leg 1's sx equals θ1 (central_ux) everywhere.

    B1 lies on x0 and the y-z part of the platform x-axis, s2 (s1, -c1), is parallel to that
    of O3, θ3 c2 (-s1, c1): so B1 -> P1 has the direction angle of O3 about x0, and the two
    ±25° ranges bind together.
    """
    robot = robots["III"]
    rng = np.random.default_rng(1)
    pts = np.column_stack([rng.uniform(-0.5, 0.5, 500), rng.uniform(-0.5, 0.5, 500),
                           rng.uniform(1.0, 2.0, 500)])
    j = robot.joints_from_q(platform_configurations(robot, pts))
    assert np.allclose(j[:, JOINT_NAMES.index("leg1_sx")],
                       j[:, JOINT_NAMES.index("central_ux")], atol=1e-12)


def test_band_search_without_a_checker_is_refused():
    """band.search is given check_many, or check, or it says that it has neither."""
    with pytest.raises(TypeError, match="check or check_many"):
        band.search(None, [], height=0.4, resolution=0.001)
