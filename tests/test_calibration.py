"""Geometric calibration against independent routes: Pinocchio on the calibrated URDF, finite
differences, forward kinematics of the unidentifiable directions, a simulated machine."""

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import pmwm_pin
from pmwm_pin import InvalidInput
from pmwm_pin.analysis import calibration as cal
from pmwm_pin.analysis import measurement as ms
from pmwm_pin.design import description
from pmwm_pin.design.calibration import NAMES, UNITS, Calibration, drawing
from pmwm_pin.model import kinematics as kin
from pmwm_pin.model.core import PmwmModel
from pmwm_pin.model.joints import ACTUATED_COLUMNS

SETTINGS = settings(max_examples=25, deadline=None,
                    suppress_health_check=[HealthCheck.function_scoped_fixture])
DESIGN = pmwm_pin.Design.case("II")
ZERO = np.zeros(len(NAMES))


def build_errors(rng, length=3e-4, angle=1e-3):
    """A built machine: a few tenths of a millimetre at each centre, a milliradian a zero."""
    return np.where(np.array(UNITS) == "m", rng.normal(0, length, len(NAMES)),
                    rng.normal(0, angle, len(NAMES)))


@st.composite
def machines(draw):
    """(deviations, encoder readings (4, 6)) of a random built machine near mid-stroke."""
    seed = draw(st.integers(0, 2**31))
    rng = np.random.default_rng(seed)
    mid = DESIGN.l_min + DESIGN.stroke / 2
    a = np.column_stack([mid + rng.uniform(-0.2, 0.2, (4, 3)), rng.uniform(-3, 3, 4),
                         rng.uniform(0.2, 1.3, 4) * rng.choice([-1, 1], 4),
                         rng.uniform(-3, 3, 4)])
    return build_errors(rng, 1e-3, 5e-3), a


@pytest.fixture(scope="module")
def robot():
    return pmwm_pin.load("II", q0="reference")


def test_a_zero_calibration_renders_the_drawings_urdf_byte_for_byte():
    assert description.urdf(DESIGN, calibration=Calibration.zero()) == description.urdf(DESIGN)
    built = Calibration.from_vector(np.full(len(NAMES), 1e-4))
    assert description.urdf(DESIGN, calibration=built) != description.urdf(DESIGN)


def test_a_calibration_names_a_deviation_beyond_a_build_error():
    values = np.zeros(len(NAMES))
    values[NAMES.index("leg2_base_y")] = 0.2
    with pytest.raises(InvalidInput, match="leg2_base_y"):
        Calibration.from_vector(values)
    with pytest.raises(InvalidInput, match="27 values"):
        Calibration((0.0,) * 5)


@SETTINGS
@given(machines())
def test_the_calibrated_closed_form_is_pinocchios_calibrated_urdf(machine):
    """FK and IK of the per-leg geometry against Pinocchio's model of the calibrated URDF."""
    deviations, a = machine
    built = Calibration.from_vector(deviations)
    model = PmwmModel(DESIGN, calibration=built)
    fk = kin.forward_batch(model.geometry, a)
    assert fk.converged.all()
    for joints, p, r, enc in zip(fk.joints, fk.positions, fk.rotations, a, strict=True):
        q = model.q_from_joints(joints)
        assert model.closure_residual(q) < 1e-9
        placement = model.tool_placement(q)
        assert np.abs(placement.translation - p).max() < 1e-12
        assert np.abs(placement.rotation - r).max() < 1e-12
        back, _ = kin.inverse_one(model.geometry, p, r, enc)
        assert np.abs(np.array(back)[ACTUATED_COLUMNS] - enc).max() < 1e-9
        assert np.abs(np.array(back) - joints).max() < 1e-9


def test_the_calibrated_jacobian_is_pinocchios(robot):
    """J (ȧ = J ξ) of a built machine: the chains' closed form against Pinocchio's route."""
    built = Calibration.from_vector(build_errors(np.random.default_rng(3), 1e-3, 5e-3))
    model = PmwmModel(DESIGN, calibration=built)
    q = model.q0
    assert np.abs(model.closure_residual(q)) < 1e-12
    from pmwm_pin.model.jacobian import jacobian_at

    paper, pino = jacobian_at(model, q, method="paper"), jacobian_at(model, q, method="pinocchio")
    assert np.abs(paper - pino).max() < 1e-9 * np.abs(pino).max()
    drawn = jacobian_at(robot, robot.q0)
    assert np.abs(paper - drawn).max() > 1e-6  # the built geometry is used


@SETTINGS
@given(machines())
def test_the_identification_jacobian_is_its_finite_differences(machine):
    deviations, a = machine
    j = cal.jacobian(DESIGN, deviations, a)
    step = 1e-7
    for k in range(len(NAMES)):
        e = np.zeros(len(NAMES))
        e[k] = step
        fd = (cal.tcp(DESIGN, deviations + e, a).positions
              - cal.tcp(DESIGN, deviations - e, a).positions) / (2 * step)
        assert np.abs(j[:, :, k] - fd).max() < 1e-6, NAMES[k]


def test_what_positions_cannot_identify_is_named_and_moves_no_tcp(robot):
    """The fixed parameters, and each one's stated combination, leave every TCP in place."""
    a = ms.candidates(robot, 800, np.random.default_rng(0))
    ident = cal.identifiability(cal.jacobian(DESIGN, ZERO, a))
    assert set(ident.fixed) == {"leg3_platform_z", "d5", "tool_roll_zero"}
    assert len(ident.identified) == 24
    text = dict(c.split(": ", 1) for c in ident.combinations)
    assert text["tool_roll_zero"] == "moves no measured TCP position"
    assert text["d5"] == "acts as 1·d4"
    assert text["leg3_platform_z"] == "acts as - 1·leg1_platform_z - 1·leg2_platform_z - 1·d4"
    # forward kinematics along each null direction: the TCP does not move
    for direction in ({"tool_roll_zero": 1}, {"d5": 1, "d4": -1},
                      {"leg3_platform_z": 1, "leg1_platform_z": 1, "leg2_platform_z": 1,
                       "d4": 1}):
        v = np.zeros(len(NAMES))
        for name, c in direction.items():
            v[NAMES.index(name)] = 2e-3 * c
        moved = cal.tcp(DESIGN, v, a).positions - cal.tcp(DESIGN, ZERO, a).positions
        assert np.abs(moved).max() < 1e-12, direction
    # and a parameter kept does move it
    v = np.zeros(len(NAMES))
    v[NAMES.index("leg1_platform_z")] = 2e-3
    assert np.abs(cal.tcp(DESIGN, v, a).positions - cal.tcp(DESIGN, ZERO, a).positions).max() \
        > 1e-4
    assert ident.weak  # the platform centres along z3 against the length offsets
    assert all("length_offset" in w for w in ident.weak)


def test_o1_is_the_geometric_mean_of_the_singular_values():
    rng = np.random.default_rng(2)
    flat = rng.normal(size=(30, 5))
    sv = np.linalg.svd(flat, compute_uv=False)
    assert cal.observability(flat, 10) == pytest.approx(np.prod(sv) ** (1 / 5) / np.sqrt(10))
    # D-optimality: log det(JᵀJ) = 2 r log(O1 √n)
    assert cal.observability(flat, 10) == pytest.approx(
        np.exp(ms.logdet(flat) / 10) / np.sqrt(10))


def test_planned_poses_are_feasible_and_beat_random_ones(robot):
    plan = ms.plan(robot, 20)
    assert plan.a.shape == (20, 6)
    lo, hi = ms.inner_ranges(robot)
    fk = robot.forward_kinematics_batch(plan.a)
    assert fk.converged.all()
    assert ((fk.joints >= lo) & (fk.joints <= hi)).all()
    assert not any(robot.in_collision(q) for q in robot.q_from_joints(fk.joints))
    assert plan.identifiability.observability > 1.2 * plan.random.observability
    assert plan.identifiability.condition_number < plan.random.condition_number
    assert plan.identifiability.fixed == ("leg3_platform_z", "d5", "tool_roll_zero")


def test_too_few_poses_say_how_many_are_needed(robot):
    with pytest.raises(InvalidInput, match="at least 9 needed"):
        ms.plan(robot, 8)
    a = ms.candidates(robot, 400, np.random.default_rng(1))
    with pytest.raises(InvalidInput, match="9 needed"):
        cal.fit(DESIGN, a[:8], cal.tcp(DESIGN, ZERO, a[:8]).positions)


@pytest.fixture(scope="module")
def simulated(robot):
    """A machine with known errors measured at 30 planned poses with 10 µm noise."""
    rng = np.random.default_rng(7)
    truth = build_errors(rng)
    plan = ms.plan(robot, 30)
    measured = cal.tcp(DESIGN, truth, plan.a).positions + rng.normal(0, 1e-5, (30, 3))
    held = ms.candidates(robot, 2000, rng)
    return truth, plan, cal.fit(DESIGN, plan.a, measured), held


def test_the_calibration_recovers_the_errors_within_their_standard_deviations(simulated):
    truth, _, found, _ = simulated
    kept = list(found.identifiability.identified)
    z = (found.calibration.vector - truth)[kept] / found.std[kept]
    assert np.mean(np.abs(z) < 1) >= 0.5
    assert (np.abs(z) < 3).all()
    assert found.noise == pytest.approx(1e-5, rel=0.3)  # the residuals are the noise


def test_held_out_poses_are_predicted_within_30_um(simulated):
    truth, _, found, held = simulated
    real = cal.tcp(DESIGN, truth, held).positions
    before = cal.rms(cal.errors_of(DESIGN, ZERO, held, real))
    after = cal.rms(cal.errors_of(DESIGN, found.calibration.vector, held, real))
    assert before > 8e-4  # about a millimetre off on the drawing
    assert after < 3e-5


def test_the_calibrated_ik_puts_the_real_tool_on_its_targets(simulated):
    """Compensation: the calibrated model's IK, run on the erroneous machine."""
    truth, _, found, held = simulated
    targets = cal.tcp(DESIGN, ZERO, held)  # the poses asked for
    model = PmwmModel(DESIGN, calibration=found.calibration)
    inv = kin.inverse_batch(model.geometry, targets.positions, targets.rotations, held)
    commands = inv.joints[:, ACTUATED_COLUMNS]
    reached = cal.tcp(DESIGN, truth, commands).positions
    assert cal.rms(reached - targets.positions) < 3e-5
    uncompensated = cal.tcp(DESIGN, truth, held).positions
    assert cal.rms(uncompensated - targets.positions) > 8e-4


def test_the_calibration_stops_working_at_a_tracker_ten_times_worse(robot, simulated):
    """At 100 µm of noise the same 30 poses no longer predict within 30 µm."""
    truth, plan, _, held = simulated
    rng = np.random.default_rng(8)
    measured = cal.tcp(DESIGN, truth, plan.a).positions + rng.normal(0, 1e-4, (30, 3))
    found = cal.fit(DESIGN, plan.a, measured)
    real = cal.tcp(DESIGN, truth, held).positions
    assert cal.rms(cal.errors_of(DESIGN, found.calibration.vector, held, real)) > 3e-5


def test_the_drawings_values_are_the_designs():
    v = drawing(DESIGN)
    assert v[NAMES.index("leg2_base_y")] == pytest.approx(DESIGN.r_B * np.sin(2 * np.pi / 3))
    assert v[NAMES.index("d6")] == DESIGN.d6
    built = PmwmModel(DESIGN, calibration=Calibration.from_vector(np.full(len(NAMES), 1e-4)))
    frame = built.model.frames[built.model.getFrameId("platform_p2")]
    assert frame.placement.translation == pytest.approx(v[12:15] + 1e-4, abs=1e-15)
    assert isinstance(pin.SE3.Identity(), pin.SE3)


def test_the_exchange_leaves_no_swap_that_raises_the_determinant():
    """Fedorov's exchange against brute force on random blocks: no single swap is better,
    and the greedy start alone is not better than the exchange."""
    rng = np.random.default_rng(5)
    blocks = rng.normal(size=(60, 3, 5)) * rng.uniform(0.2, 2.0, (60, 1, 1))
    chosen = ms.exchange(blocks, 6)
    assert len(set(chosen)) == 6

    def value(idx):
        return ms.logdet(blocks[idx].reshape(-1, 5))

    best = value(chosen)
    for slot in range(6):
        for k in set(range(60)) - set(chosen):
            trial = list(chosen)
            trial[slot] = k
            assert value(trial) <= best + 1e-9
    randomly = [value(list(rng.choice(60, 6, replace=False))) for _ in range(50)]
    assert best > max(randomly)
