"""Dynamics: inverse vs forward, statics and gravity special cases, KKT, simulation bounds."""

import numpy as np
import pinocchio as pin
import pytest

from pmwm_pin.analysis import dynamics as dyn
from pmwm_pin.analysis import screw
from pmwm_pin.model.joints import ACTUATED_COLUMNS
from pmwm_pin.task import helix_at, helix_length, working_rotation, working_wrench


@pytest.fixture(scope="module")
def states(robots, random_configurations):
    rng = np.random.default_rng(31)
    out = {}
    for case, robot in robots.items():
        out[case] = [dyn.complete_motion(robot, q, rng.normal(0, 0.2, 6), rng.normal(0, 2, 6))
                     for q in random_configurations(robot, rng, 3)]
    return out


def test_completed_motions_satisfy_the_constraints(robots, states):
    from pmwm_pin.model import closure

    for case, robot in robots.items():
        for m in states[case]:
            jc = closure.constraint_jacobian(robot.model, robot.data, robot.closures, m.q)
            gamma = dyn.constraint_drift(robot.model, robot.data, robot.closures, m.q, m.v)
            assert np.abs(jc @ m.v).max() < 1e-12
            assert np.abs(jc @ m.a + gamma).max() < 1e-10
            # γ is the derivative of Jc q̇ along the motion: finite differences of Jc(q(t)) v(t)
            h = 1e-6
            qp = pin.integrate(robot.model, m.q, h * m.v)
            vp = m.v + h * m.a
            jp = closure.constraint_jacobian(robot.model, robot.data, robot.closures, qp)
            assert np.allclose((jp @ vp - jc @ m.v) / h, 0.0, atol=1e-5)


def test_inverse_then_forward_reproduces_the_accelerations(robots, states):
    payload = dyn.Payload(4.0, (0.01, 0.0, 0.06), (0.02, 0.02, 0.01, 0, 0, 0))
    for case, robot in robots.items():
        w = working_wrench(working_rotation())
        for m in states[case]:
            res = dyn.inverse_dynamics(robot, m, wrench=None)
            ddq, forces = dyn.forward_dynamics(robot, m.q, m.v, res.efforts)
            assert np.abs(ddq - m.a).max() <= 1e-8 * max(1.0, np.abs(m.a).max())
            assert np.allclose(forces, res.multipliers, rtol=1e-8, atol=1e-6)
            # every passive joint's generalized force vanishes with the closure forces applied
            assert res.passive_residual <= 1e-9 * max(1.0, np.abs(res.efforts).max())
            loaded = dyn.inverse_dynamics(robot, m, wrench=w, payload=payload)
            assert loaded.passive_residual <= 1e-9 * np.abs(loaded.efforts).max()


def test_constraint_dynamics_agrees_with_a_dense_kkt_solve(robots, states):
    rng = np.random.default_rng(2)
    for case, robot in robots.items():
        for m in states[case]:
            tau = rng.normal(0, 500, 6)
            a1, f1 = dyn.forward_dynamics(robot, m.q, m.v, tau)
            a2, f2 = dyn.kkt_forward_dynamics(robot, m.q, m.v, tau)
            assert np.abs(a1 - a2).max() <= 1e-9 * max(1.0, np.abs(a2).max())
            assert np.abs(f1 - f2).max() <= 1e-9 * max(1.0, np.abs(f2).max())


def test_at_rest_without_gravity_the_dynamics_is_eq_12(robots, states):
    rng = np.random.default_rng(4)
    for case, robot in robots.items():
        for m in states[case]:
            still = dyn.Motion(m.q, np.zeros_like(m.v), np.zeros_like(m.a))
            w = rng.normal(0, 3000, 6)
            res = dyn.inverse_dynamics(robot, still, wrench=w, gravity=False)
            tau = robot.actuator_efforts(m.q, w)
            assert np.abs(res.efforts - tau).max() <= 1e-9 * np.abs(tau).max()
            cw = robot.central_axis_wrench(m.q, w)
            assert np.allclose(res.central_wrench, np.concatenate([cw.force[0], cw.moment[0]]),
                               atol=1e-7 * np.abs(w).max())


def test_gravity_only_gives_the_holding_forces_of_virtual_work(robots, states):
    """τ_g · δa = δV: the holding efforts do the work that raises the potential energy."""
    for case, robot in robots.items():
        for m in states[case]:
            still = dyn.Motion(m.q, np.zeros_like(m.v), np.zeros_like(m.a))
            tau = dyn.inverse_dynamics(robot, still).efforts
            a = robot.joints_from_q(m.q)[ACTUATED_COLUMNS]
            data = robot.model.createData()
            for k in range(6):
                da = np.zeros(6)
                da[k] = 1e-6
                plus = robot.forward_kinematics(a + da, check_limits=False).q
                minus = robot.forward_kinematics(a - da, check_limits=False).q
                dv = (pin.computePotentialEnergy(robot.model, data, plus)
                      - pin.computePotentialEnergy(robot.model, data, minus)) / 2e-6
                assert tau[k] == pytest.approx(dv, rel=1e-6, abs=1e-6)


def test_payload_adds_the_statics_of_its_weight(robots):
    robot = robots["II"]
    payload = dyn.Payload(7.5, (0.02, -0.01, 0.08))
    q = robot.q0
    still = dyn.Motion(q, np.zeros(24), np.zeros(24))
    extra = (dyn.inverse_dynamics(robot, still, payload=payload).efforts
             - dyn.inverse_dynamics(robot, still).efforts)
    tool = robot.tool_placement(q)
    com = tool.act(np.array(payload.com))
    weight = payload.mass * robot.model.gravity.linear
    # the weight acts on the tool; as a wrench "applied to the work" it is its opposite
    w = -np.concatenate([weight, np.cross(com - tool.translation, weight)])
    assert np.allclose(extra, robot.actuator_efforts(q, w), rtol=1e-9, atol=1e-9)


def test_free_fall_keeps_the_loops_closed_and_the_energy(robots):
    """Motors off from q0: RK4 with dt = 1 ms and projection, 0.2 s.

    Stated bounds (dynamics module): closure drift removed per step < 1e-10, energy error
    < 1e-6 J (measured ~2e-10 J for case II).
    """
    robot = robots["II"]
    sim = dyn.simulate(robot, robot.q0, np.zeros(24), duration=0.2, dt=1e-3)
    assert np.abs(sim.q[-1] - sim.q[0]).max() > 0.1  # it really falls
    assert sim.drift.max() < 1e-10
    assert np.abs(sim.energy - sim.energy[0]).max() < 1e-6
    assert max(robot.closure_residual(q) for q in sim.q[::20]) < 1e-11


def test_computed_torque_tracks_the_screw_motion(robots):
    """The computed-torque law, continuous (at every RK4 stage), on the mechanism with its
    rotors: the screw motion followed to 1e-8 from its start (the law's model is exact)."""
    from pmwm_pin.analysis import control
    from pmwm_pin.analysis.references import Screw
    from pmwm_pin.model import drives

    robot = robots["III"]
    ref = Screw(robot, 1.57, feed=0.1, force=0.0)
    law = control.Controller(robot, "computed-torque", control.Gains(bandwidth=3.0), ref)
    q0, v0 = ref.start()
    sim = dyn.simulate(robot, q0, v0, duration=0.1, dt=2e-3, efforts=law,
                       armature=drives.reflected_inertias(robot.design))
    desired = ref.sampled(sim.t)[0]
    err = np.abs(robot.joints_from_q(sim.q)[:, ACTUATED_COLUMNS] - desired).max()
    assert err < 1e-8


def test_screw_dynamics_parts_add_up(robots):
    robot = robots["II"]
    payload = dyn.Payload(5.0, (0.0, 0.0, 0.05))
    d = screw.screw_dynamics(robot, 1.3466, feed=0.2, payload=payload, samples=31)
    parts = d.gravity + d.inertial + d.payload + d.process
    assert np.allclose(parts, d.total, atol=1e-8 * np.abs(d.total).max())
    # the process part is the statics of the 10 kN push
    w = working_wrench(working_rotation())
    assert np.allclose(d.process, robot.actuator_efforts(d.q, w), rtol=1e-9, atol=1e-6)
    req = d.requirements()
    assert set(req["legs"]) == {"leg1", "leg2", "leg3"}
    assert req["legs"]["leg1"]["peak_power"] > 0
    # the actuated rates are J ξ, with ξ the TCP twist of the helix run at the feed rate
    length = helix_length()
    des = robot.design
    for k in (0, 7, 19, 30):
        s = d.t[k] * d.feed / length
        phi = 4 * np.pi * s
        o3 = helix_at(d.t[k:k + 1], 1.3466, d.feed)[0]
        do3 = d.feed / length * np.array([-0.3 * 4 * np.pi * np.sin(phi),
                                          0.3 * 4 * np.pi * np.cos(phi), 0.4])
        z3 = o3 / np.linalg.norm(o3)
        dz3 = (do3 - z3 * (z3 @ do3)) / np.linalg.norm(o3)
        xi = np.concatenate([do3 + (des.d4 + des.d5) * dz3, np.zeros(3)])  # tool keeps R06
        assert np.allclose(d.rates[k], robot.jacobian(d.q[k]) @ xi, atol=1e-9)
