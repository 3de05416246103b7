"""The bundle outside Python: moved, then read by urdfdom, yourdfpy, Pinocchio, MuJoCo and us."""

import os
import shutil
import subprocess

import numpy as np
import pinocchio as pin
import pytest
import yaml

import pmwm_pin
from pmwm_pin.analysis import dynamics
from pmwm_pin.cli import main
from pmwm_pin.design import description
from pmwm_pin.exceptions import DescriptionError, OutputError
from pmwm_pin.model import closure, collision, drives, kinematics
from pmwm_pin.model.joints import ACTUATED_COLUMNS, ACTUATED_NAMES, JOINT_NAMES
from pmwm_pin.outputs import mjcf


@pytest.fixture(scope="module")
def bundle(tmp_path_factory):
    """Case II exported, then moved to another folder (so no absolute path can survive)."""
    first = tmp_path_factory.mktemp("made") / "pmwm_II"
    pmwm_pin.export(pmwm_pin.Design.case("II"), first)
    moved = tmp_path_factory.mktemp("moved") / "elsewhere"
    shutil.move(str(first), moved)
    assert not first.exists()
    return moved


def test_the_bundle_holds_its_files(bundle):
    names = {p.name for p in bundle.iterdir()}
    assert {"pmwm.urdf", "pmwm.srdf", "meshes", "closures.yaml", "pmwm.xml", "design.json",
            "README.md", ".pmwm-manifest.json"} == names
    assert {p.name for p in (bundle / "meshes").iterdir()} == {
        p.name for p in description.MESH_DIR.glob("*.stl")}
    assert "filename=\"meshes/" in (bundle / "pmwm.urdf").read_text()
    assert "/" + str(description.MESH_DIR).strip("/") not in (bundle / "pmwm.urdf").read_text()


def test_urdfdom_checks_the_moved_urdf(bundle, check_urdf):
    res = subprocess.run([check_urdf, str(bundle / "pmwm.urdf")], capture_output=True,
                         text=True, timeout=60)
    assert res.returncode == 0, res.stdout + res.stderr
    assert "Successfully Parsed XML" in res.stdout and "root Link: ground" in res.stdout


def test_yourdfpy_finds_every_mesh(bundle):
    import yourdfpy

    urdf = yourdfpy.URDF.load(str(bundle / "pmwm.urdf"), load_meshes=True,
                              build_scene_graph=True)
    assert urdf.validate_filenames()
    meshes = [v.geometry.mesh.filename for link in urdf.robot.links for v in link.visuals
              if v.geometry.mesh is not None]
    in_file = (bundle / "pmwm.urdf").read_text().count("<mesh ")
    assert len(meshes) == in_file > 10 and all((bundle / m).is_file() for m in meshes)
    assert set(urdf.actuated_joint_names) >= set(JOINT_NAMES)


def test_pinocchio_builds_model_and_geometry_from_the_moved_bundle(bundle):
    model = pin.buildModelFromUrdf(str(bundle / "pmwm.urdf"))
    visual = pin.buildGeomFromUrdf(model, str(bundle / "pmwm.urdf"), pin.GeometryType.VISUAL,
                                   package_dirs=[str(bundle)])
    assert model.nq == 24 and visual.ngeoms == 26


def _plain(bundle):
    """The bundle as a plain Pinocchio user builds it, and a map from our q to its q."""
    model = pin.buildModelFromUrdf(str(bundle / "pmwm.urdf"))

    def q_of(robot, q):
        joints = robot.joints_from_q(q)
        out = pin.neutral(model)
        for k, name in enumerate(JOINT_NAMES):
            out[model.idx_qs[model.getJointId(name)]] = joints[k]
        return out
    return model, q_of


def _closed_configurations(robot, n, seed):
    rng = np.random.default_rng(seed)
    lo, hi = robot.lower[ACTUATED_COLUMNS], robot.upper[ACTUATED_COLUMNS]
    fk = kinematics.forward_batch(robot.geometry, lo + (hi - lo) * rng.random((n, 6)))
    return np.array([robot.q_from_joints(j) for j in fk.joints[fk.converged]])


def test_plain_pinocchio_gets_the_projects_gravity_and_holding_forces(bundle, robots):
    """buildModelFromUrdf puts gravity at -9.81 along the root's z: the root ``ground`` has z
    up, so the tilt reaches a plain user; generalized gravity and the actuators' holding
    forces (virtual work through the closed chain) are the project's."""
    robot = robots["II"]
    model, q_of = _plain(bundle)
    data = model.createData()
    assert model.frames[1].name == "ground" and np.allclose(model.gravity.linear, [0, 0, -9.81])
    by_name = [model.idx_vs[model.getJointId(n)] for n in JOINT_NAMES]
    for q in [robot.q0, *_closed_configurations(robot, 5, 11)]:
        ours = pin.computeGeneralizedGravity(robot.model, robot.data, q)[robot.v_index]
        theirs = pin.computeGeneralizedGravity(model, data, q_of(robot, q))[by_name]
        assert np.abs(ours - theirs).max() < 1e-9 * np.abs(ours).max()
        pin.framesForwardKinematics(model, data, q_of(robot, q))
        base = data.oMf[model.getFrameId("base_link")]
        tool = base.actInv(data.oMf[model.getFrameId("tool")])
        assert tool.isApprox(robot.tool_placement(q), 1e-12)
    held = dynamics.actuated_inertia(robot, robot.q0)[1]  # S^T g: the holding efforts
    s = dynamics.complete_motion(robot, robot.q0, np.eye(6)[0], np.zeros(6)).v
    g_plain = pin.computeGeneralizedGravity(model, data, q_of(robot, robot.q0))[by_name]
    assert s[robot.v_index] @ g_plain == pytest.approx(held[0], rel=1e-9)  # leg 1, virtual work
    assert held[0] > 0 > held[1]  # case II tilted: leg 1 pushes, legs 2 and 3 pull


def test_the_srdf_states_give_every_joint_closed(bundle, robots):
    """loadReferenceConfigurations of the bundle's SRDF gives closed configurations."""
    robot = robots["II"]
    model, q_of = _plain(bundle)
    data = model.createData()
    pin.loadReferenceConfigurations(model, str(bundle / "pmwm.srdf"), False)
    states = {e.key(): e.data() for e in model.referenceConfigurations}
    assert set(states) == {"q0", "home"}
    for name, q in states.items():
        pin.framesForwardKinematics(model, data, q)
        for i in (1, 2, 3):
            gap = data.oMf[model.getFrameId(f"leg{i}_end")].actInv(
                data.oMf[model.getFrameId(f"platform_p{i}")])
            assert np.abs(pin.log6(gap).vector).max() < 1e-9, (name, i)
        assert np.abs(q - q_of(robot, robot.reference_configurations[name])).max() < 1e-15


def test_load_bundle_gives_the_same_robot(bundle, robots):
    ours, theirs = pmwm_pin.load_bundle(bundle), robots["II"]
    assert ours.visual_model.ngeoms == 26  # meshes from the moved folder
    rng = np.random.default_rng(3)
    for _ in range(5):
        a = theirs.inverse_kinematics(theirs.tool_placement(theirs.q0)).a + rng.normal(0, 0.01, 6)
        f1, f2 = ours.forward_kinematics(a), theirs.forward_kinematics(a)
        assert np.abs(f1.pose.homogeneous - f2.pose.homogeneous).max() < 1e-12
        i1, i2 = ours.inverse_kinematics(f1.pose), theirs.inverse_kinematics(f2.pose)
        assert np.abs(i1.q - i2.q).max() < 1e-12
        assert np.abs(ours.jacobian(i1.q) - theirs.jacobian(i2.q)).max() < 1e-12
        assert np.abs(ours.jacobian(i1.q, method="pinocchio")
                      - theirs.jacobian(i2.q, method="pinocchio")).max() < 1e-12
    assert np.abs(ours.q0 - theirs.q0).max() < 1e-12


def test_a_hand_edited_bundle_is_refused(tmp_path):
    folder = pmwm_pin.export(pmwm_pin.Design.case("I"), tmp_path / "b", mjcf=False)
    urdf = folder / "pmwm.urdf"
    urdf.write_text(urdf.read_text().replace('effort="20000"', 'effort="1"'))
    with pytest.raises(DescriptionError, match="changed after export"):
        pmwm_pin.load_bundle(folder)
    with pytest.raises(DescriptionError, match="not a pmwm bundle"):
        pmwm_pin.load_bundle(tmp_path)


def test_closures_yaml_matches_the_loader(bundle, robots):
    data = yaml.safe_load((bundle / "closures.yaml").read_text())
    assert data["type"] == ["6d", "6d", "6d"] and data["name_mot"] == list(ACTUATED_NAMES)
    model = robots["II"].model
    loops = [description.LoopClosure(f"loop{k}", "6D", a, b)
             for k, (a, b) in enumerate(data["closed_loop"])]
    assert all(model.existFrame(f) for pair in data["closed_loop"] for f in pair)
    built = closure.build_closures(model, loops)
    for ours, theirs in zip(built.rigid_models, robots["II"].closures.rigid_models, strict=True):
        assert (ours.joint1_id, ours.joint2_id) == (theirs.joint1_id, theirs.joint2_id)
        assert ours.joint1_placement.isApprox(theirs.joint1_placement, 1e-15)
        assert ours.joint2_placement.isApprox(theirs.joint2_placement, 1e-15)


# ---------------------------------------------------------------------------- MuJoCo
@pytest.fixture(scope="module")
def mj(bundle):
    import mujoco

    model = mujoco.MjModel.from_xml_path(str(bundle / "pmwm.xml"))
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("q0").id)
    mujoco.mj_forward(model, data)
    return model, data, pmwm_pin.load_bundle(bundle)


def test_mujoco_has_the_same_bodies_masses_and_mass_matrix(mj):
    import mujoco

    model, data, robot = mj
    assert model.njnt == 24 and model.nu == 12 and model.neq == 3
    assert model.body_mass.sum() == pytest.approx(sum(i.mass for i in robot.model.inertias),
                                                  abs=1e-9)
    q = mjcf.q_from_qpos(model, robot, data.qpos)
    assert np.abs(q - robot.q0).max() < 1e-12
    full = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, full)
    crba = pin.crba(robot.model, robot.data, robot.q0)
    crba = np.triu(crba) + np.triu(crba, 1).T
    crba[robot.actuated_v, robot.actuated_v] += drives.reflected_inertias(robot.design)  # rotors
    dofs = [model.jnt_dofadr[model.joint(n).id] for n in JOINT_NAMES]
    assert np.abs(full[np.ix_(dofs, dofs)] - crba[np.ix_(robot.v_index, robot.v_index)]).max() \
        < 1e-9
    base = data.body("base_link").xmat.reshape(3, 3)  # MuJoCo's world is ``ground``, z up
    assert np.abs(base.T @ model.opt.gravity - robot.model.gravity.linear).max() < 1e-12
    position, rotation = mjcf.in_base(model, data, "tool")
    tool = robot.tool_placement(robot.q0)
    assert np.abs(position - tool.translation).max() < 1e-12
    assert np.abs(rotation - tool.rotation).max() < 1e-12
    for a, b in mjcf.LOOPS:  # the loops hold at the keyframe
        assert np.abs(data.site(f"{a}_site").xpos - data.site(f"{b}_site").xpos).max() < 1e-9
        assert np.abs(data.site(f"{a}_site").xmat - data.site(f"{b}_site").xmat).max() < 1e-9


def test_mujoco_collides_the_shapes_pinocchio_does(mj):
    """Capsules where Pinocchio has capsules; the self-collision verdicts of 1,000 closed
    configurations (every colliding one of 40,000 random, the rest free) agree."""
    import coal
    import mujoco

    model, data, robot = mj
    capsules = {g.name.rsplit("_", 1)[0] for g in robot.collision_model.geometryObjects
                if isinstance(g.geometry, coal.Capsule)}
    assert len(capsules) == 8
    for k in range(model.ngeom):
        kind = mujoco.mjtGeom.mjGEOM_CAPSULE if model.geom(k).name in capsules \
            else mujoco.mjtGeom.mjGEOM_CYLINDER
        assert model.geom_type[k] == kind, model.geom(k).name
    q = _closed_configurations(robot, 40_000, 5)
    ours = collision.in_collision_batch(robot, q)
    pick = np.r_[np.flatnonzero(ours), np.flatnonzero(~ours)[:1000 - ours.sum()]]
    assert len(pick) == 1000 and 20 <= ours.sum() < 400
    data = mujoco.MjData(model)
    theirs = []
    for k in pick:
        data.qpos[:] = mjcf.qpos_from_q(model, robot, q[k])
        mujoco.mj_kinematics(model, data)
        mujoco.mj_collision(model, data)
        theirs.append(any(data.contact[c].dist < 0 for c in range(data.ncon)))
    assert np.array_equal(np.array(theirs), ours[pick])


def test_mujoco_holds_q0_with_its_own_servos_and_no_python(bundle):
    """The keyframe and the servos alone (what a MuJoCo user runs): 10 s, the TCP still to
    1 µm; the servos' gains are the PD law's at q0; the motors are off in the keyframe."""
    import mujoco

    from pmwm_pin.analysis.control import Controller, Gains
    from pmwm_pin.analysis.references import Hold

    model = mujoco.MjModel.from_xml_path(str(bundle / "pmwm.xml"))
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("q0").id)
    mujoco.mj_forward(model, data)
    robot = pmwm_pin.load_bundle(bundle)
    law = Controller(robot, "pd", Gains(), Hold(robot, robot.q0))
    servos = [model.actuator(f"{n}_servo").id for n in ACTUATED_NAMES]
    assert np.allclose(model.actuator_gainprm[servos, 0], law.kp, rtol=1e-6)
    assert np.allclose(-model.actuator_biasprm[servos, 2], law.kd, rtol=1e-6)
    assert not data.ctrl[:6].any() and model.actuator_group[servos].tolist() == [1] * 6
    start = mjcf.in_base(model, data, "tool")[0].copy()
    worst = 0.0
    for _ in range(int(round(10.0 / model.opt.timestep))):
        mujoco.mj_step(model, data)
        mujoco.mj_kinematics(model, data)
        worst = max(worst, float(np.linalg.norm(mjcf.in_base(model, data, "tool")[0] - start)))
    assert worst <= 1e-6, worst


def test_mujoco_follows_the_screw_motion_under_the_projects_efforts(mj):
    """Feed-forward inverse dynamics along 0.2 s of the screw motion: MuJoCo's actuated
    coordinates follow the planned ones."""
    import mujoco

    from pmwm_pin.analysis.screw import HelixTrajectory
    from pmwm_pin.analysis.workspace import working_depth

    model, _, robot = mj
    depth = working_depth(robot)
    traj = HelixTrajectory(robot, depth, 0.1)
    t = np.arange(0.0, 0.2 + 1e-12, model.opt.timestep)
    q = traj.configurations(t)
    a, rates, accel = traj.actuated(t)
    data = mujoco.MjData(model)
    start = dynamics.complete_motion(robot, q[0], rates[0], accel[0])
    data.qpos[:] = mjcf.qpos_from_q(model, robot, q[0])
    for k, name in enumerate(JOINT_NAMES):
        data.qvel[model.jnt_dofadr[model.joint(name).id]] = start.v[robot.v_index[k]]
    mujoco.mj_forward(model, data)
    worst = 0.0
    rotors = drives.reflected_inertias(robot.design)
    model.opt.disableactuator = 1 << mjcf.SERVO_GROUP
    for k in range(len(t) - 1):
        motion = dynamics.complete_motion(robot, q[k], rates[k], accel[k])
        data.ctrl[:6] = dynamics.inverse_dynamics(robot, motion).efforts + rotors * accel[k]
        mujoco.mj_step(model, data)
        got = robot.joints_from_q(mjcf.q_from_qpos(model, robot, data.qpos))
        worst = max(worst, float(np.abs(got[[JOINT_NAMES.index(n) for n in ACTUATED_NAMES[:3]]]
                                        - a[k + 1, :3]).max()))
    assert worst < 1e-4, worst  # 0.1 mm over 0.2 s, open loop


def test_cli_export_follows_the_write_rule(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["export", "--case", "III", "--output", "b", "--no-mjcf"]) == 0
    assert main(["export", "--case", "III", "--output", "b", "--no-mjcf"]) == 0  # ours: replaced
    (tmp_path / "b" / "notes.txt").write_text("mine")
    assert main(["export", "--output", "b"]) == 2
    assert "notes.txt" in capsys.readouterr().err
    with pytest.raises(OutputError):
        pmwm_pin.export(pmwm_pin.Design.case("II"), tmp_path / "b")
    assert (tmp_path / "b" / "notes.txt").read_text() == "mine"


def test_two_checkouts_in_other_folders_export_the_same_bytes(tmp_path):
    """A bundle names nothing of where pmwm_pin lies: the same design, the same bytes."""
    import sys
    from pathlib import Path

    root = Path(pmwm_pin.__file__).resolve().parent.parent
    bundles = []
    for where in ("a", "deeper/b"):
        checkout = tmp_path / where
        shutil.copytree(root / "pmwm_pin", checkout / "pmwm_pin",
                        ignore=shutil.ignore_patterns("__pycache__"))
        shutil.copytree(root / "description", checkout / "description")
        out = tmp_path / f"bundle-{len(bundles)}"
        subprocess.run([sys.executable, "-c", "import sys; from pmwm_pin.cli import main; "
                        f"sys.exit(main(['export', '--case', 'I', '--output', {str(out)!r}]))"],
                       cwd=checkout, env={**os.environ, "PYTHONPATH": str(checkout)},
                       check=True, capture_output=True, timeout=300)
        bundles.append(out)
    files = [sorted(p.relative_to(b).as_posix() for p in b.rglob("*") if p.is_file())
             for b in bundles]
    assert files[0] == files[1] and "design.json" in files[0]
    for name in files[0]:
        assert (bundles[0] / name).read_bytes() == (bundles[1] / name).read_bytes(), name


def test_the_readmes_mujoco_lines_hold_the_robot(bundle, monkeypatch, capsys):
    """The README's Python block, run as it stands in the bundle: the TCP where q0 has it."""
    import re

    import mujoco

    text = (bundle / "README.md").read_text()
    code = re.search(r"```python\n(.*?)```", text, re.DOTALL).group(1)
    monkeypatch.chdir(bundle)
    scope: dict = {}
    exec(compile(code, "README.md", "exec"), scope)  # noqa: S102 - the bundle's own lines
    model = scope["model"]
    start = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, start, model.key("q0").id)
    mujoco.mj_kinematics(model, start)
    mujoco.mj_kinematics(model, scope["data"])
    assert np.linalg.norm(scope["data"].body("tool").xpos - start.body("tool").xpos) <= 1e-6
    assert scope["data"].time == pytest.approx(10.0)
    assert "[" in capsys.readouterr().out
