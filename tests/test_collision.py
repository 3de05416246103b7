"""Self-collision queries: each one independent of the one before it."""

import numpy as np
import pinocchio as pin

from pmwm_pin.model import collision


def extreme_configurations(robot, n, seed):
    """Closed configurations with legs near their ends and the wrist anywhere (many collide)."""
    d = robot.design
    rng = np.random.default_rng(seed)
    legs = np.clip(rng.choice([d.l_min, d.l_max], (n, 3)) + rng.uniform(-0.05, 0.05, (n, 3)),
                   d.l_min, d.l_max)
    a = np.column_stack([legs, rng.uniform(-3, 3, n), rng.uniform(-1.5, 1.5, n),
                         rng.uniform(-3, 3, n)])
    fk = robot.forward_kinematics_batch(a)
    return robot.q_from_joints(fk.joints[fk.converged])


def pairs(found):
    return sorted((c.link1, c.link2) for c in found)


def test_collision_queries_do_not_depend_on_the_one_before(robots):
    robot = robots["II"]
    qs = extreme_configurations(robot, 3000, 7)
    fresh = [pairs(collision.contacts(robot.model, robot.data, robot.collision_model,
                                      pin.GeometryData(robot.collision_model), q)) for q in qs]
    assert sum(map(bool, fresh)) > 200  # the sequence holds many colliding configurations
    for order in (range(len(qs)), reversed(range(len(qs)))):
        for k in order:
            assert pairs(robot.contacts(qs[k])) == fresh[k], k
            assert robot.in_collision(qs[k]) == bool(fresh[k]), k


def test_every_request_starts_from_the_default_guess(robots):
    import warnings

    import coal

    robot = robots["II"]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        for gdata in (robot.collision_data,
                      collision.independent(pin.GeometryData(robot.collision_model))):
            for req in [*gdata.collisionRequests, *gdata.distanceRequests]:
                assert not req.enable_cached_gjk_guess
                assert req.gjk_initial_guess == coal.GJKInitialGuess.DefaultGuess


def pair_distances(robot, gdata, qs):
    """(N, pairs) distance [m] of every active pair at configurations ``qs``, queried in order."""
    out = np.empty((len(qs), len(robot.collision_model.collisionPairs)))
    for i, q in enumerate(qs):
        pin.computeDistances(robot.model, robot.data, robot.collision_model, gdata, q)
        out[i] = [res.min_distance for res in gdata.distanceResults]
    return out


def segment_distance(a0, a1, b0, b1):
    """Distance between the segments a0-a1 and b0-b1 (closed form, an independent route).

    |a0 + s u - b0 - t v|² is a convex quadratic in (s, t) on [0, 1]²: its minimum is the
    stationary point when inside, else on an edge, where it is a 1-D quadratic clamped.
    """
    u, v, w = a1 - a0, b1 - b0, a0 - b0

    def at(s, t):
        return float(np.linalg.norm(w + s * u - t * v))

    options = []
    m = np.array([[u @ u, -(u @ v)], [-(u @ v), v @ v]])
    if abs(np.linalg.det(m)) > 1e-14:
        s, t = np.linalg.solve(m, [-(u @ w), v @ w])
        if 0 <= s <= 1 and 0 <= t <= 1:
            options.append(at(s, t))
    for s in (0.0, 1.0):  # edges s fixed: best t clamped
        options.append(at(s, float(np.clip((v @ (w + s * u)) / (v @ v), 0, 1))))
    for t in (0.0, 1.0):
        options.append(at(float(np.clip(-(u @ (w - t * v)) / (u @ u), 0, 1)), t))
    return min(options)


def test_distances_do_not_depend_on_the_query_before_and_are_converged(robots):
    """Every distance is the same in any order of queries, and converged to 1e-9 m.

    coal's defaults (a warm start from the previous query's guess, tolerance 1e-6) moved the
    distances of cylinder pairs by 2.6 µm with the order of the configurations.
    """
    robot = robots["II"]
    qs = extreme_configurations(robot, 400, 3)
    gdata = collision.independent(pin.GeometryData(robot.collision_model))
    forward = pair_distances(robot, gdata, qs)
    assert np.array_equal(forward, pair_distances(robot, gdata, qs[::-1])[::-1])
    tight = collision.independent(pin.GeometryData(robot.collision_model))
    for req in tight.distanceRequests:
        req.gjk_tolerance = 1e-13
    apart = forward > 0
    assert apart.sum() > 1000 and (~apart).sum() > 100
    assert np.abs(forward - pair_distances(robot, tight, qs))[apart].max() < 1e-9
    assert robot.collision_data.distanceRequests[0].gjk_tolerance == collision.DISTANCE_TOLERANCE


def test_capsule_distances_match_the_closed_form(robots):
    """Two capsules are apart by the distance of their segments less both radii."""
    import coal

    robot = robots["II"]
    geom = robot.collision_model
    gdata = collision.independent(pin.GeometryData(geom))
    caps = [k for k, cp in enumerate(geom.collisionPairs)
            if all(isinstance(geom.geometryObjects[i].geometry, coal.Capsule)
                   for i in (cp.first, cp.second))]
    assert len(caps) >= 10
    checked = 0
    for q in extreme_configurations(robot, 100, 5):
        pin.computeDistances(robot.model, robot.data, geom, gdata, q)
        for k in caps:
            cp = geom.collisionPairs[k]
            ends, radii = [], 0.0
            for i in (cp.first, cp.second):
                shape, m = geom.geometryObjects[i].geometry, gdata.oMg[i]
                axis = m.rotation[:, 2] * shape.halfLength
                ends += [m.translation - axis, m.translation + axis]
                radii += shape.radius
            expected = segment_distance(*ends) - radii
            if expected > 0:
                assert abs(gdata.distanceResults[k].min_distance - expected) < 1e-9, k
                checked += 1
    assert checked > 500


def test_batched_and_single_queries_agree(robots):
    robot = robots["II"]
    qs = extreme_configurations(robot, 600, 11)
    batch = collision.in_collision_batch(robot, qs, threads=2)
    single = np.array([robot.in_collision(q) for q in qs])
    assert batch.any() and (batch == single).all()
