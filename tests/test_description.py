import io
import math
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yourdfpy

from pmwm_pin import Design
from pmwm_pin.design import description
from pmwm_pin.design.description import URDF_XACRO, loop_closures, reference_states
from pmwm_pin.exceptions import DescriptionError

LEG_JOINTS = [("sx", "RX", 25), ("sy", "RY", 25), ("sz", "RZ", 25), ("slide", "PZ", None),
              ("ux", "RX", 20), ("uy", "RY", 20)]


def expected_joints(d: Design):
    """Joint name -> (Pinocchio type suffix, lower, upper), from the conventions and Table II."""
    out = {}
    for i in (1, 2, 3):
        for j, kind, deg in LEG_JOINTS:
            rng = (d.l_min, d.l_min + d.stroke) if deg is None else (-math.radians(deg),
                                                                      math.radians(deg))
            out[f"leg{i}_{j}"] = (kind, *rng)
    out["central_ux"] = ("RX", -math.radians(25), math.radians(25))
    out["central_uy"] = ("RY", -math.radians(25), math.radians(25))
    out["central_slide"] = ("PZ", *d.central_slide_range)
    out["wrist_roll"] = ("RZ", -math.pi, math.pi)
    out["wrist_pitch"] = ("RY", -math.pi / 2, math.pi / 2)
    out["tool_roll"] = ("RZ", -math.pi, math.pi)
    return out


def test_joints_types_and_limits_follow_the_conventions(case):
    d = Design.case(case)
    model = pin.buildModelFromXML(description.urdf(d))
    expected = expected_joints(d)
    names = list(model.names)[1:]
    assert sorted(names) == sorted(expected)
    assert model.nq == model.nv == 24
    for name, (kind, lo, hi) in expected.items():
        jid = model.getJointId(name)
        assert model.joints[jid].shortname() == f"JointModel{kind}", name
        k = model.idx_qs[jid]
        assert model.lowerPositionLimit[k] == pytest.approx(lo, abs=1e-12), name
        assert model.upperPositionLimit[k] == pytest.approx(hi, abs=1e-12), name


def test_urdf_loads_in_yourdfpy_and_meshes_resolve(case):
    xml = description.urdf(Design.case(case))
    robot = yourdfpy.URDF.load(io.BytesIO(xml.encode()), build_collision_scene_graph=True,
                               load_collision_meshes=True)
    assert robot.validate()
    assert robot.validate_filenames()
    # + ground and world mounts, 3 platform frames, rod, tool
    assert len(robot.robot.joints) == 24 + 7 and robot.base_link == "ground"
    meshes = [v.geometry.mesh.filename for link in robot.robot.links for v in link.visuals
              if v.geometry.mesh is not None]
    assert len(meshes) == 3 * 2 + 7
    assert all(Path(m).is_file() for m in meshes)


def test_visual_model_meshes_exist_and_scale_with_the_design():
    small, large = (description.urdf(Design.case(c)) for c in ("I", "III"))
    scales = []
    for xml in (small, large):
        model = pin.buildModelFromXML(xml)
        visual = pin.buildGeomFromUrdfString(model, xml, pin.GeometryType.VISUAL)
        housing = [g for g in visual.geometryObjects if g.name.startswith("leg1_housing")][0]
        assert Path(housing.meshPath).is_file()
        scales.append(np.array(housing.meshScale))
    # housing radius 0.08 r_B, length l_min - 0.08
    assert scales[0] == pytest.approx([0.024, 0.024, 0.52])
    assert scales[1] == pytest.approx([0.04, 0.04, 1.12])


def test_xacro_command_line_gives_the_same_model(tmp_path, case):
    exe = shutil.which("xacro", path=str(Path(sys.executable).parent)) or shutil.which("xacro")
    assert exe, "the xacro console script is installed with the xacro package"
    d = Design.case(case)
    out = tmp_path / "cli.urdf"
    args = [f"{k}:={v}" for k, v in d.xacro_args().items()]
    subprocess.run([exe, str(URDF_XACRO), *args, "-o", str(out)], check=True)
    a = pin.buildModelFromXML(out.read_text())
    b = pin.buildModelFromXML(description.urdf(d))
    assert list(a.names) == list(b.names)
    assert [f.name for f in a.frames] == [f.name for f in b.frames]
    for ja, jb in zip(a.jointPlacements, b.jointPlacements, strict=True):
        assert ja.isApprox(jb, 1e-12)
    for ia, ib in zip(a.inertias, b.inertias, strict=True):
        assert np.allclose(ia.toDynamicParameters(), ib.toDynamicParameters(), atol=1e-12)
    assert np.array_equal(a.lowerPositionLimit, b.lowerPositionLimit)
    assert np.array_equal(a.upperPositionLimit, b.upperPositionLimit)
    assert loop_closures(out.read_text()) == loop_closures(description.urdf(d))


def test_loop_closures_are_declared_with_both_frames_in_the_tree(case):
    xml = description.urdf(Design.case(case))
    loops = loop_closures(xml)
    assert [(lp.name, lp.kind, lp.frame1, lp.frame2) for lp in loops] == [
        (f"leg{i}_loop", "6D", f"leg{i}_end", f"platform_p{i}") for i in (1, 2, 3)]
    model = pin.buildModelFromXML(xml)
    for lp in loops:
        f1 = model.frames[model.getFrameId(lp.frame1)]
        f2 = model.frames[model.getFrameId(lp.frame2)]
        assert model.names[f1.parentJoint] == lp.frame1.replace("_end", "_uy")
        assert model.names[f2.parentJoint] == "central_slide"


def test_inertias_are_physical_and_masses_are_the_design_masses(case):
    d = Design.case(case, m_platform=31.0)
    model = pin.buildModelFromXML(description.urdf(d))
    for inertia in model.inertias[1:]:
        assert inertia.mass > 0
        eig = np.linalg.eigvalsh(inertia.inertia)
        assert eig.min() > 0
        assert eig.max() <= eig.sum() - eig.max() + 1e-15  # triangle inequality
    expected = (3 * (d.m_housing + d.m_rod + 4 * d.m_joint) + d.m_joint + d.m_central_tube
                + d.m_central_rod + d.m_platform + d.m_wrist_roll + d.m_wrist_pitch + d.m_spindle)
    assert sum(i.mass for i in model.inertias) == pytest.approx(expected, rel=1e-12)
    # a cylinder of the housing: m (3 r^2 + h^2) / 12 about its centroid, transverse axis
    housing = model.inertias[model.getJointId("leg1_sz")]
    r, h = 0.08 * d.r_B, d.l_min - 0.08 - 0.06
    assert housing.mass == pytest.approx(d.m_housing)
    assert housing.inertia[0, 0] == pytest.approx(d.m_housing * (3 * r * r + h * h) / 12)
    assert housing.lever[2] == pytest.approx(0.5 * (0.06 + d.l_min - 0.08))


def test_srdf_names_existing_links_and_reference_states(case):
    d = Design.case(case)
    model = pin.buildModelFromXML(description.urdf(d))
    root = ET.fromstring(description.srdf(d))
    pairs = [(e.attrib["link1"], e.attrib["link2"]) for e in root.iter("disable_collisions")]
    assert len(pairs) >= 9
    for a, b in pairs:
        assert model.existFrame(a) and model.existFrame(b), (a, b)
    states = reference_states(description.srdf(d))
    assert set(states) == {"q0", "home"}
    mid = d.l_min + d.stroke / 2
    assert states["q0"] == pytest.approx({"leg1_slide": mid, "leg2_slide": mid, "leg3_slide": mid,
                                          "wrist_roll": 0.0, "wrist_pitch": math.pi / 4,
                                          "tool_roll": 0.0})
    assert states["home"]["wrist_pitch"] == 0.0


def test_the_xacro_declares_the_designs_arguments_and_no_other():
    """A design parameter is a xacro argument of the same name (ranges as _lower/_upper);
    the others are a built machine's geometry, which a calibration sets, and the meshes."""
    import re

    from pmwm_pin.design.calibration import Calibration

    declared = set(re.findall(r'<xacro:arg\s+name="([^"]+)"', Path(URDF_XACRO).read_text()))
    declared -= {"mesh_dir"}  # where the meshes are: not a design parameter
    d = Design.case("II")
    built = set(Calibration.from_vector([1e-4] * 27).xacro_args(d)) - set(d.xacro_args())
    assert built == {f"leg{i}_{k}" for i in (1, 2, 3) for k in ("base", "platform",
                                                                "length_offset")} | {
        "wrist_roll_zero", "wrist_pitch_zero", "tool_roll_zero"}
    assert declared == set(d.xacro_args()) | built


def test_the_root_ground_carries_the_tilt_and_is_dropped_for_the_base_frame():
    """ground -> base_link is Rx(π) Ry(-tilt) (z_ground = -z_W, up); pmwm's own tree starts
    at base_link; a ground that is not one link fixed to base_link is refused by name."""
    design = Design.case("I", mount_tilt=0.3)
    xml = description.urdf(design)
    model = pin.buildModelFromXML(xml)
    base = model.frames[model.getFrameId("base_link")].placement.rotation
    world = model.frames[model.getFrameId("world")].placement.rotation
    flip = np.diag([1.0, -1.0, -1.0])  # Rx(π)
    assert np.abs(world - flip).max() < 1e-15  # z_W = -z_ground, whatever the tilt
    assert np.abs(base - flip @ pin.rpy.rpyToMatrix(0, -0.3, 0)).max() < 1e-15
    inner = description.rooted_at_base(xml)
    assert description.rooted_at_base(inner) == inner
    assert pin.buildModelFromXML(inner).frames[1].name == "base_link"
    with pytest.raises(DescriptionError, match="ground"):
        description.rooted_at_base(xml.replace('<child link="base_link"/>',
                                               '<child link="world"/>', 1))
