"""A model re-dimensioned from a template equals the model built from the rendered xacro."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pmwm_pin import InvalidDesign
from pmwm_pin.design.parameters import Design
from pmwm_pin.model.core import PmwmModel
from pmwm_pin.robot import Robot

TOL = 1e-12


@pytest.fixture(scope="module")
def template():
    return PmwmModel(Design.case("II"))


def designs():
    """Designs over the search's ranges and beyond, every length and mass moved."""
    def build(r_B, ratio, l_min, stroke, d4, d5, d6, tilt, sph, uni, cu, masses):
        names = ("m_housing", "m_rod", "m_joint", "m_central_tube", "m_central_rod",
                 "m_platform", "m_wrist_roll", "m_wrist_pitch", "m_spindle")
        return Design(r_B=r_B, r_P=ratio * r_B, l_min=l_min, stroke=stroke, d4=d4, d5=d5,
                      d6=d6, mount_tilt=tilt, spherical_range=(-sph, 0.9 * sph),
                      universal_range=(-uni, uni), central_u_range=(-cu, 1.1 * cu),
                      central_slide_range=(0.1, l_min + stroke + 0.5),
                      **dict(zip(names, masses, strict=True)))

    return st.builds(build, st.floats(0.2, 1.0), st.floats(0.2, 0.9), st.floats(0.5, 1.6),
                     st.floats(0.3, 1.2), st.floats(0.02, 0.3), st.floats(0.05, 0.4),
                     st.floats(0.17, 0.5), st.floats(0.0, 1.2), st.floats(0.1, 0.8),
                     st.floats(0.1, 0.6), st.floats(0.1, 0.6),
                     st.lists(st.floats(0.1, 50.0), min_size=9, max_size=9))


def differences(a: PmwmModel, b: PmwmModel) -> dict[str, float]:
    """Largest difference of each kind of number between two PMWM models."""
    out: dict[str, float] = {}

    def note(kind, x, y):
        out[kind] = max(out.get(kind, 0.0), float(np.max(np.abs(np.asarray(x) - np.asarray(y)))))

    ma, mb = a.model, b.model
    assert list(ma.names) == list(mb.names)
    for j in range(ma.njoints):
        note("joint placement", ma.jointPlacements[j].homogeneous,
             mb.jointPlacements[j].homogeneous)
        note("inertia", ma.inertias[j].toDynamicParameters(), mb.inertias[j].toDynamicParameters())
    for fa, fb in zip(ma.frames, mb.frames, strict=True):
        assert (fa.name, fa.parentJoint, fa.type) == (fb.name, fb.parentJoint, fb.type)
        note("frame placement", fa.placement.homogeneous, fb.placement.homogeneous)
        note("frame inertia", fa.inertia.toDynamicParameters(), fb.inertia.toDynamicParameters())
    note("limits", np.r_[ma.lowerPositionLimit, ma.upperPositionLimit],
         np.r_[mb.lowerPositionLimit, mb.upperPositionLimit])
    note("velocity and effort", np.r_[ma.velocityLimit, ma.effortLimit],
         np.r_[mb.velocityLimit, mb.effortLimit])
    note("gravity", ma.gravity.vector, mb.gravity.vector)
    ga, gb = a.collision_model, b.collision_model
    for oa, ob in zip(ga.geometryObjects, gb.geometryObjects, strict=True):
        assert (oa.name, oa.parentFrame, oa.parentJoint) == (ob.name, ob.parentFrame,
                                                               ob.parentJoint)
        assert type(oa.geometry) is type(ob.geometry)
        note("collision placement", oa.placement.homogeneous, ob.placement.homogeneous)
        note("collision size", [oa.geometry.radius, oa.geometry.halfLength],
             [ob.geometry.radius, ob.geometry.halfLength])
    assert [(p.first, p.second) for p in ga.collisionPairs] == \
        [(p.first, p.second) for p in gb.collisionPairs]
    for ca, cb in zip(a.constraint_models, b.constraint_models, strict=True):
        note("closure placement", np.r_[ca.joint1_placement.homogeneous,
                                        ca.joint2_placement.homogeneous],
             np.r_[cb.joint1_placement.homogeneous, cb.joint2_placement.homogeneous])
    return out


@settings(deadline=None, max_examples=25)
@given(design=designs())
def test_a_redimensioned_model_equals_the_rendered_one(template, design):
    fast = PmwmModel(design, template=template)
    diff = differences(fast, PmwmModel(design))
    assert max(diff.values()) <= TOL, diff
    np.testing.assert_array_equal(fast.lower, PmwmModel(design).lower)


def test_the_comparison_sees_a_difference(template):
    """The check above can fail: a model of another design differs in each kind of number."""
    other = Design(r_B=0.6, r_P=0.3, l_min=1.0, d4=0.12, d5=0.25, d6=0.3, m_housing=10.0,
                   m_spindle=10.0, mount_tilt=0.5, spherical_range=(-0.5, 0.5))
    diff = differences(PmwmModel(other, template=template), template)
    for kind in ("joint placement", "inertia", "frame placement", "frame inertia", "limits",
                 "gravity", "collision placement", "collision size", "closure placement"):
        assert diff[kind] > 1e-3, kind


def test_a_redimensioned_robot_renders_its_description_when_asked(template):
    design = Design(r_B=0.55, l_min=1.0)
    robot = Robot(design, q0="reference", template=template)
    assert robot._urdf is None and robot._srdf is None  # nothing rendered yet
    reference = Robot(design, q0="reference")
    assert robot.urdf == reference.urdf and robot.srdf == reference.srdf
    np.testing.assert_allclose(robot.q0, reference.q0, atol=1e-12)
    assert robot.q0_source == reference.q0_source
    assert robot.visual_model.ngeoms == reference.visual_model.ngeoms


def test_a_template_excludes_xml(template):
    from pmwm_pin import InvalidInput

    with pytest.raises(InvalidInput, match="template"):
        PmwmModel(Design(), template=template, urdf_xml=template.urdf)
    with pytest.raises(InvalidInput, match="template"):
        PmwmModel(Design(), template="II")


@pytest.mark.parametrize(("changes", "name"), [({"d6": 0.1}, "d6"), ({"l_min": 0.15}, "l_min"),
                                              ({"d4": 0.001, "d5": 0.001}, "d5")])
def test_a_design_whose_bodies_have_no_size_is_refused(changes, name):
    with pytest.raises(InvalidDesign, match=f"parameter {name}=.*length -") as info:
        Design(**changes)
    assert info.value.parameter == name
    assert math.isfinite(info.value.value)


@pytest.mark.parametrize(("base", "changes", "named", "other"),
                         [({}, {"r_B": 3.0}, "r_B", "l_min=0.9"),
                          ({}, {"l_min": 0.2}, "l_min", "r_B=0.5"),
                          ({"d5": 0.001}, {"d4": 0.001}, "d4", "d5=0.001")])
def test_a_body_sized_by_several_parameters_names_the_one_given(base, changes, named, other):
    """A capsule's length falls with a larger r_B (its radius) as with a shorter l_min."""
    start = Design.case("II", **base)
    makes = [lambda: start.replace(**changes)]
    if not base:  # overrides of a case; with both given, the first sizing one is named
        makes.append(lambda: Design.case("II", **changes))
    for make in makes:
        with pytest.raises(InvalidDesign, match=f"parameter {named}=.*with {other}, leaves "
                                                f"the description's .* length -") as info:
            make()
        assert info.value.parameter == named
        assert info.value.value == changes[named]
