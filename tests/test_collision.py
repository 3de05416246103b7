"""Self-collision queries: each one independent of the one before it."""

import numpy as np
import pinocchio as pin

from pmwm_pin import collision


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
            for req in gdata.collisionRequests:
                assert not req.enable_cached_gjk_guess
                assert req.gjk_initial_guess == coal.GJKInitialGuess.DefaultGuess


def test_batched_and_single_queries_agree(robots):
    robot = robots["II"]
    qs = extreme_configurations(robot, 600, 11)
    batch = collision.in_collision_batch(robot, qs, threads=2)
    single = np.array([robot.in_collision(q) for q in qs])
    assert batch.any() and (batch == single).all()
