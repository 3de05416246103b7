"""The controllers and the closed loop's linearisation, each against an independent route."""

import numpy as np
import pinocchio as pin
import pytest
import scipy.linalg

from pmwm_pin.analysis import control
from pmwm_pin.analysis import dynamics as dyn
from pmwm_pin.analysis import references as refs
from pmwm_pin.analysis.workspace import working_depth, working_placement
from pmwm_pin.exceptions import InvalidInput
from pmwm_pin.model import drives
from pmwm_pin.model.joints import ACTUATED_COLUMNS
from pmwm_pin.tasks.simulate.engines import PinocchioEngine
from pmwm_pin.tasks.simulate.run import _run, check_stability


def _potential(robot, a):
    q, _ = control.state_of(robot, a, np.zeros(6))
    return pin.computePotentialEnergy(robot.model, robot.model.createData(), q)


def test_gravity_compensation_is_the_gradient_of_the_potential(robots, case):
    """g_a = ∂V/∂a along the closed chain (central differences of the potential energy)."""
    robot = robots[case]
    q = robot.q0 if working_placement(robot) is None else working_placement(robot)  # I: none
    a = robot.joints_from_q(q)[ACTUATED_COLUMNS]
    h = 1e-6
    grad = [(_potential(robot, a + h * e) - _potential(robot, a - h * e)) / (2 * h)
            for e in np.eye(6)]
    g = dyn.actuated_gravity(robot, q)
    assert np.abs(g - grad).max() < 1e-6 * np.abs(g).max()
    assert np.abs(g - dyn.actuated_inertia(robot, q)[1]).max() < 1e-9 * np.abs(g).max()


def test_computed_torque_gets_the_acceleration_it_asks_for(robots):
    """Efforts of the law, through constraintDynamics with the rotors' armature: ä_a = u."""
    robot = robots["II"]
    ref = refs.Screw(robot, working_depth(robot), feed=0.1, force=0.0)
    ctrl = control.Controller(robot, "computed-torque", control.Gains(), ref)
    rng = np.random.default_rng(4)
    for t in (0.0, 0.3, 1.1):
        a_d, v_d, acc_d = ref.actuated(t)
        a = a_d + rng.normal(0, 1e-3, 6)
        rates = v_d + rng.normal(0, 1e-2, 6)
        q, v = control.state_of(robot, a, rates)
        u = acc_d + ctrl.kd * (v_d - rates) + ctrl.kp * (a_d - a)
        engine = PinocchioEngine(robot, q, v)
        acc = engine._accel(q, v, ctrl.commanded(t, q, v), refs.NO_WRENCH)
        assert np.abs(acc[robot.actuated_v] - u).max() < 1e-7 * np.abs(u).max()


def test_pd_gains_are_the_joint_inertias_at_the_bandwidth(robots):
    robot = robots["I"]
    gains = control.Gains(bandwidth=25.0, damping=0.8)
    ref = refs.Hold(robot, robot.q0)
    ctrl = control.Controller(robot, "pd", gains, ref)
    m = np.diag(dyn.actuated_inertia(robot, robot.q0)[0]) + \
        drives.reflected_inertias(robot.design)
    w = 2 * np.pi * 25.0
    assert np.allclose(ctrl.kp, m * w * w, rtol=1e-12)
    assert np.allclose(ctrl.kd, 2 * 0.8 * m * w, rtol=1e-12)
    at_rest = ctrl.commanded(0.0, robot.q0, np.zeros(robot.model.nv))
    assert np.abs(at_rest - dyn.actuated_gravity(robot, robot.q0)).max() < 1e-9


def _analytic_one_sample_map(robot, q, ctrl):
    """Φ of the linear plant M δä = δτ - G δa under the PD law held over one sample."""
    m = dyn.actuated_inertia(robot, q)[0] + np.diag(drives.reflected_inertias(robot.design))
    a = robot.joints_from_q(q)[ACTUATED_COLUMNS]
    h = 1e-6
    grav = np.column_stack([
        (dyn.actuated_gravity(robot, control.state_of(robot, a + h * e, np.zeros(6))[0])
         - dyn.actuated_gravity(robot, control.state_of(robot, a - h * e,
                                                             np.zeros(6))[0])) / (2 * h)
        for e in np.eye(6)])
    minv = np.linalg.inv(m)
    a_c = np.block([[np.zeros((6, 6)), np.eye(6)], [-minv @ grav, np.zeros((6, 6))]])
    b_c = np.vstack([np.zeros((6, 6)), minv])
    period = 1.0 / ctrl.gains.sample_rate
    aug = scipy.linalg.expm(np.block([[a_c, b_c], [np.zeros((6, 18))]]) * period)
    ad, bd = aug[:12, :12], aug[:12, 12:]
    law = np.hstack([grav - np.diag(ctrl.kp), -np.diag(ctrl.kd)])  # δτ_k = G δa - Kp δa - Kd δȧ
    return ad + bd @ law


@pytest.mark.parametrize("bandwidth", [5.0, 40.0])
def test_the_linearisation_is_the_linear_plant_under_the_held_law(robots, bandwidth):
    """At a hold, the numerical one-sample map's eigenvalues are those of M δä = δτ - G δa
    (M with the rotors, G the gravity's stiffness by finite differences) under the PD law
    held over the sample (ZOH, matrix exponentials)."""
    robot = robots["II"]
    q = working_placement(robot)
    ctrl = control.Controller(robot, "pd", control.Gains(bandwidth=bandwidth),
                              refs.Hold(robot, q))
    spectrum = control.closed_loop_spectrum(robot, ctrl, PinocchioEngine)
    expected = np.linalg.eigvals(_analytic_one_sample_map(robot, q, ctrl))
    got = spectrum.eigenvalues
    assert np.sort(np.abs(got)) == pytest.approx(np.sort(np.abs(expected)), abs=2e-5)
    assert spectrum.stable and spectrum.max_real_part < 0


def test_gains_the_linearisation_calls_unstable_do_diverge(robots):
    """The screw motion's 10 kN push at 5 Hz: refused, and integrated anyway it leaves the
    path (the wrist pitch's gain is below the push's negative stiffness F·d6)."""
    robot = robots["II"]
    ref = refs.Screw(robot, working_depth(robot), feed=0.1)
    gains = control.Gains(bandwidth=5.0)
    ctrl = control.Controller(robot, "pd", gains, ref)
    spectrum = control.closed_loop_spectrum(robot, ctrl, PinocchioEngine)
    assert not spectrum.stable and spectrum.max_real_part > 10
    with pytest.raises(InvalidInput, match=r"gains: .*unstable.*\+\d"):
        check_stability(spectrum, gains)
    from pmwm_pin.tasks.simulate.run import SimulationConfig

    times = np.arange(1001) / gains.sample_rate
    ref.prepare(times)
    q, v = ref.start()
    res = _run(robot, SimulationConfig(reference="screw", gains=gains), ctrl, ref,
               PinocchioEngine(robot, q, v), times, spectrum, False)
    assert res.diverged_at is not None and not res.stable
    assert np.isfinite(res.tcp).all()


def test_efforts_are_clipped_to_the_drives_and_counted(robots):
    robot = robots["II"]
    ref = refs.Hold(robot, robot.q0)
    ctrl = control.Controller(robot, "pd", control.Gains(), ref)
    a = robot.joints_from_q(robot.q0)[ACTUATED_COLUMNS] + np.r_[0.01, 0, 0, 0, 0, 0]
    q, v = control.state_of(robot, a, np.zeros(6))
    asked = ctrl.commanded(0.0, q, v)
    sent = ctrl(0.0, q, v)
    assert abs(asked[0]) > ctrl.limits[0] and sent[0] == -ctrl.limits[0]
    assert np.array_equal(sent[1:], asked[1:]) and ctrl.saturated.tolist() == [1, 0, 0, 0, 0, 0]


@pytest.mark.parametrize(("kwargs", "needle"), [
    ({"bandwidth": 0.0}, "bandwidth"), ({"bandwidth": float("nan")}, "bandwidth"),
    ({"damping": -0.1}, "damping"), ({"sample_rate": 0.0}, "sample_rate"),
    ({"sample_rate": 1e9}, "sample_rate")])
def test_bad_gains_are_refused_by_name(kwargs, needle):
    with pytest.raises(InvalidInput, match=needle):
        control.Gains(**kwargs)


def test_an_unknown_controller_is_refused(robots):
    with pytest.raises(InvalidInput, match="controller"):
        control.Controller(robots["II"], "lqr", control.Gains(),
                           refs.Hold(robots["II"], robots["II"].q0))
