"""Dynamic identification: log-Cholesky, the data's checks, and the proof on a known robot."""

import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pmwm_pin.analysis import dynamics as dyn
from pmwm_pin.analysis import excitation as ex
from pmwm_pin.analysis import identification as idn
from pmwm_pin.analysis import regressor as reg
from pmwm_pin.exceptions import InvalidInput


@settings(max_examples=50, deadline=None)
@given(st.lists(st.floats(-2.0, 2.0), min_size=10, max_size=10))
def test_any_log_cholesky_point_is_a_body_and_comes_back(theta):
    pi = idn.from_log_cholesky(np.array(theta))
    assert idn.physical(pi) and pi[0] > 0
    inertia = np.array([[pi[4], pi[5], pi[7]], [pi[5], pi[6], pi[8]], [pi[7], pi[8], pi[9]]])
    c = pi[1:4] / pi[0]  # the rotational inertia about the centre of mass is one a body has
    about_com = inertia - pi[0] * (c @ c * np.eye(3) - np.outer(c, c))
    ev = np.linalg.eigvalsh(about_com)
    assert ev.min() > -1e-9 * ev.max() and ev.max() <= ev.sum() - ev.max() + 1e-9 * ev.max()
    assert np.allclose(idn.from_log_cholesky(idn.to_log_cholesky(pi)), pi, rtol=1e-9,
                       atol=1e-12 * np.abs(pi).max())


def test_a_body_with_negative_mass_is_not_physical():
    assert not idn.physical(np.r_[-1.0, 0, 0, 0, 1, 0, 1, 0, 0, 1])
    assert not idn.physical(np.r_[1.0, 0, 0, 0, 1, 0, 1, 0, 0, 3])  # triangle inequality


def _log(t, a):
    return np.zeros((len(t), 6)) + np.sin(t)[:, None], a


@pytest.mark.parametrize(("times", "needle"), [
    (np.r_[np.arange(0, 1, 0.002), 1.5 + np.arange(0, 1, 0.002)], "not evenly spaced"),
    (np.arange(0, 10, 0.01), "too low for the 20 Hz filter"),
    (np.arange(0, 0.1, 0.002), "samples; at least"),
])
def test_bad_logs_are_refused_naming_the_problem(robots, times, needle):
    robot = robots["II"]
    a = np.tile(robot.joints_from_q(robot.q0)[[3, 9, 15, 21, 22, 23]], (len(times), 1))
    with pytest.raises(InvalidInput, match=needle):
        idn.prepare(robot, times, a, np.zeros((len(times), 6)))


@pytest.fixture(scope="module")
def known(robots):
    """A robot with known truth: bodies ±15 %, a 5 kg payload, friction, rotors +10 %; two
    planned excitations (fit and held out), efforts with 2 % noise."""
    robot = robots["II"]
    rng = np.random.default_rng(3)
    truth = reg.nominal_parameters(robot, fv=np.r_[200.0, 200.0, 200.0, 10.0, 10.0, 10.0],
                                   fc=np.r_[30.0, 30.0, 30.0, 1.5, 1.5, 1.5],
                                   payload=dyn.Payload(5.0, (0.0, 0.0, 0.05),
                                                       (0.02, 0.02, 0.01, 0.0, 0.0, 0.0)))
    bodies = len(reg.body_names(robot.model))
    for b in range(bodies):
        if b != 5:  # the spindle: the drawing's (the payload is on it)
            truth[10 * b:10 * b + 10] *= 1 + rng.uniform(-0.15, 0.15)
    truth[-6:] *= 1.1
    runs = []
    for seed in (0, 1):
        plan = ex.plan(robot, 10.0, candidates=8, refinements=4, samples=100, seed=seed)
        t = np.arange(0.0, 10.0, 1.0 / ex.WRITTEN_RATE)
        a, v, acc = plan.excitation.at(t)
        clean = (reg.stacked(robot, ex.motions_from(robot, a, v, acc)) @ truth).reshape(-1, 6)
        noisy = clean + rng.normal(size=clean.shape) * 0.02 * clean.std(axis=0)
        runs.append((idn.prepare(robot, t, a, noisy), idn.prepare(robot, t, a, clean)))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # Levenberg-Marquardt's wild trials
        found = idn.identify(robot, runs[0][0])
    return robot, truth, runs, found


def test_held_out_efforts_are_predicted_within_the_noise(known):
    """The held-out run: the identified model within the filtered noise (2 % over √12.5),
    the drawing's off by more than half; against the noise-free truth within 3 %."""
    robot, truth, runs, found = known
    held, clean = runs[1]
    noise = 0.02 / np.sqrt(ex.WRITTEN_RATE / (2 * idn.CUTOFF))
    assert found.relative_rms(held) <= 1.5 * noise
    assert found.relative_rms(held, nominal=True) > 0.5
    assert found.relative_rms(clean) <= 0.03
    truth_efforts = (clean.w @ truth).reshape(-1, 6)
    assert np.abs(found.predict(clean) - truth_efforts).max() <= \
        0.03 * np.abs(truth_efforts).max()


def test_the_parameters_are_recovered_within_their_standard_deviations(known):
    robot, truth, runs, found = known
    z = (found.base_values - found.base.combination @ truth) / found.base_std
    assert (np.abs(z) <= 1).mean() >= 0.5 and (np.abs(z) <= 3).mean() >= 0.9
    friction = found.parameters[-18:-6]
    assert np.allclose(friction, truth[-18:-6], rtol=0.05)  # viscous and Coulomb, each drive
    for k in range(len(reg.body_names(robot.model)) + 1):
        block = found.parameters[10 * k:10 * k + 10]
        assert not block.any() or idn.physical(block)  # consistent (no payload: zeros)
