"""Distance bounds of the collision bodies: numpy placements vs Pinocchio, bounds vs coal."""

import math

import coal
import numpy as np
import pinocchio as pin
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from test_collision import extreme_configurations, pair_distances, segment_distance

from pmwm_pin.exceptions import PmwmError
from pmwm_pin.model import collision, proximity


@pytest.fixture(scope="module")
def configurations(robots):
    """Closed configurations of case II with legs near their ends (many collide)."""
    return extreme_configurations(robots["II"], 300, 11)


def test_placements_equal_pinocchio(robots, configurations):
    robot = robots["II"]
    bodies = proximity.bodies_of(robot)
    axes, centres = bodies.placements(configurations)
    gdata = pin.GeometryData(robot.collision_model)
    for n, q in enumerate(configurations[::7]):
        pin.updateGeometryPlacements(robot.model, robot.data, robot.collision_model, gdata, q)
        for g, m in enumerate(gdata.oMg):
            np.testing.assert_allclose(axes[:, g, 7 * n], m.rotation[:, 2], atol=1e-14)
            np.testing.assert_allclose(centres[:, g, 7 * n], m.translation, atol=1e-14)


def test_bounds_never_exceed_coal_and_are_exact_for_two_capsules(robots, configurations):
    """Every bound is at most coal's distance wherever two bodies are apart; the capsule
    bound of two capsules is their distance; the slab bound makes a plate's bound tight."""
    robot = robots["II"]
    bodies = proximity.bodies_of(robot)
    placed = bodies.placements(configurations)
    lower, sphere = bodies.lower_bounds(placed), bodies.sphere_bounds(placed)
    gdata = collision.independent(pin.GeometryData(robot.collision_model))
    exact = pair_distances(robot, gdata, configurations).T  # (P, N)
    apart = exact > 0
    assert apart.sum() > 5000 and (~apart).sum() > 50
    assert np.all(lower[apart] <= exact[apart] + 1e-12)
    assert np.all(sphere[apart] <= exact[apart] + 1e-12)
    capsules = ~(bodies.flat[bodies.first] | bodies.flat[bodies.second])
    both = apart & capsules[:, None]
    np.testing.assert_allclose(lower[both], exact[both], atol=1e-9)
    # a cylinder pair's bound is within the cylinders' sizes of its distance
    plates = apart & ~capsules[:, None]
    assert np.median(exact[plates] - lower[plates]) < 0.05


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(-1, 1), min_size=12, max_size=12), st.sampled_from(
    ["general", "parallel", "point", "both points"]))
def test_segment_distance_equals_the_closed_form(coords, kind):
    a0, a1, b0, b1 = np.array(coords).reshape(4, 3)
    if kind == "parallel":
        b1 = b0 + 0.7 * (a1 - a0)
    elif kind == "point":
        a1 = a0.copy()
    elif kind == "both points":
        a1, b1 = a0.copy(), b0.copy()
    if kind != "both points":
        assume(np.linalg.norm(b1 - b0) > 1e-3)
    if kind in ("general", "parallel"):
        assume(np.linalg.norm(a1 - a0) > 1e-3)
    got = proximity._segment_distance(*(p[:, None] for p in (a0, a1, b0, b1)))[0]
    if kind in ("point", "both points"):  # the closed form's edges need two segments
        ts = np.linspace(0, 1, 20001)
        expected = np.linalg.norm(a0[:, None] - (b0[:, None] + ts * (b1 - b0)[:, None]),
                                  axis=0).min()
        assert expected - 1e-4 * np.linalg.norm(b1 - b0) <= got <= expected + 1e-12
    else:
        assert got == pytest.approx(segment_distance(a0, a1, b0, b1), abs=1e-12)


def exhaustive_min_distance(robot, q):
    """Every pair by coal at every configuration (min_distance before the bounds)."""
    gdata = collision.independent(pin.GeometryData(robot.collision_model))
    d = pair_distances(robot, gdata, q)
    n, k = np.unravel_index(np.argmin(d), d.shape)
    cp = robot.collision_model.collisionPairs[int(k)]
    return float(d[n, k]), tuple(collision.link_of(robot.model, robot.collision_model, i)
                                 for i in (cp.first, cp.second))


@pytest.mark.parametrize("case", ["II", "III"])
def test_min_distance_equals_every_pair_by_coal(robots, case, random_configurations):
    """Over sets of configurations apart (the working cylinder), colliding and mixed."""
    robot = robots[case]
    rng = np.random.default_rng(4)
    apart = np.array(random_configurations(robot, rng, 60))
    extreme = extreme_configurations(robot, 60, 2)
    for q in (apart, extreme, np.vstack([apart[:30], extreme[:5]]), apart[:1]):
        assert collision.min_distance(robot, q) == exhaustive_min_distance(robot, q)


def test_min_distance_below_a_cap_is_exact_or_nothing(robots, random_configurations):
    """``below``: the nearest distance when it is below the cap, else (inf, None)."""
    robot = robots["II"]
    q = np.array(random_configurations(robot, np.random.default_rng(5), 60))
    exact = exhaustive_min_distance(robot, q)
    for below in (exact[0] * (1 + 1e-9), exact[0] + 0.01, 1.0, math.inf):
        assert collision.min_distance(robot, q, below=below) == exact
    for below in (exact[0], exact[0] * (1 - 1e-9), exact[0] / 2, 0.0, -1.0):
        assert collision.min_distance(robot, q, below=below) == (math.inf, None)


def test_unbounded_bodies_fall_back_to_every_pair(robots):
    """A body other than a capsule or a cylinder: no bounds, every pair to coal."""
    robot = robots["II"]
    geom = robot.collision_model.copy()
    box = pin.GeometryObject("box", geom.geometryObjects[0].parentJoint, pin.SE3.Identity(),
                             coal.Box(0.1, 0.1, 0.1))
    geom.addGeometryObject(box)
    with pytest.raises(PmwmError, match="box: a Box"):
        proximity.Bodies.of(robot.model, geom)


def test_bodies_follow_a_collision_model_changed_in_place(random_configurations):
    """Remove the nearest pair, or move a body, after a first query: the bounds are made
    again (no stale pair indices), and the answer is still every pair's by coal."""
    import pmwm_pin

    robot = pmwm_pin.load("II", q0="reference")
    q = np.array(random_configurations(robot, np.random.default_rng(9), 20))
    first = collision.min_distance(robot, q)
    kept = proximity.bodies_of(robot)
    geom = robot.collision_model
    nearest = next(p for p in geom.collisionPairs
                   if {collision.link_of(robot.model, geom, i) for i in (p.first, p.second)}
                   == set(first[1]))
    geom.removeCollisionPair(nearest)
    assert proximity.bodies_of(robot) is not kept
    second = collision.min_distance(robot, q)
    assert second == exhaustive_min_distance(robot, q) and second[0] > first[0]
    base = next(i for i, o in enumerate(geom.geometryObjects) if o.name.startswith("base"))
    geom.geometryObjects[base].placement = pin.SE3(np.eye(3), np.array([0.0, 0.0, 0.9]))
    third = collision.min_distance(robot, q)  # the base plate moved among the legs
    assert third == exhaustive_min_distance(robot, q) and third[0] < second[0]
    assert "base_link" in third[1]
