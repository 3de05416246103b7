"""Elastic model of the PMWM: Cartesian stiffness at the TCP and tool deflection.

Linear elasticity, small deflections, no geometric stiffening by the preload. The structure
is statically determinate (:mod:`pmwm_pin.model.statics`): a tool wrench w (N, N·m, at O6 in base
axes) loads each elastic element with a load linear in w, ``f_e = B_e w``:

- each actuator, its axial force (eq. 12); compliance ``l_i / (E A) + 1 / k_drive``: a bar of
  the actuator's cross-section and length in series with the drive (screw, nut, bearings);
- each wrist joint, its torque; compliance ``1 / k_wrist``;
- the central axis, its constraint wrench ``[α x3 + β y3; μ n]`` at O0 (:class:`CentralAxisWrench`).
  As a beam of length θ3, free to rotate at the U joint, its complementary energy is
  ``∫ (|M_b(x)|² / 2EI + T² / 2GJ) dx`` with ``M(x) = μ n - x z3 × (α x3 + β y3)``, which gives
  (Castigliano) the compliance of its coordinates (α, β, μ): ``L³/3EI`` for α and β,
  ``L sin²θ2 / EI + L cos²θ2 / GJ`` for μ and ``-sin θ2 L² / 2EI`` between β and μ.

By the unit-load method, the Cartesian compliance is ``C = Σ_e B_eᵀ C_e B_e`` and the stiffness
``K = C⁻¹`` (6×6, [translation; rotation] of the TCP in base axes). The tool deflection under w
is ``δξ = C w`` [m, rad]. The tests check C against finite displacements of the kinematic model
(legs and wrist through forward kinematics; the central axis through its deformation
coordinates, with the legs held).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from pmwm_pin.model.equations import Geometry
from pmwm_pin.model.joints import COLUMN
from pmwm_pin.model.screws import chains
from pmwm_pin.model.statics import effort_matrix
from pmwm_pin.task import DEFAULT_TASK


@dataclass(frozen=True)
class Materials:
    """Sections and materials of the elastic elements (SI).

    Attributes:
        young: Young's modulus of the actuators and the central axis [Pa] (steel).
        shear: shear modulus [Pa].
        leg_diameter: diameter of the actuators' solid equivalent section [m].
        drive_stiffness: axial stiffness of each drive (screw, nut, bearings) [N/m].
        central_diameter: diameter of the central axis' solid section [m].
        wrist_stiffness: torsional stiffness of each wrist joint [N·m/rad].
    """

    young: float = 210e9
    shear: float = 81e9
    leg_diameter: float = 0.048
    drive_stiffness: float = 2.0e8
    central_diameter: float = 0.06
    wrist_stiffness: float = 1.0e5

    @classmethod
    def for_design(cls, design) -> Materials:
        """Solid sections of the description's outer diameters.

        The actuator tube (0.16 r_B) and the central tube (0.2 r_B).
        """
        return cls(leg_diameter=0.16 * design.r_B, central_diameter=0.2 * design.r_B)


@dataclass
class Compliance:
    """Elastic behaviour at N configurations.

    Attributes:
        C: (N, 6, 6) Cartesian compliance [m/N, m/(N·m), rad/N, rad/(N·m)].
        parts: the compliance of each element family ("legs", "wrist", "central"), (N, 6, 6).
        loads: the element loads per unit wrench B (N, 9, 6): 3 leg forces, 3 wrist torques,
            (α, β, μ) of the central axis.
    """

    C: np.ndarray
    parts: dict[str, np.ndarray]
    loads: np.ndarray

    @functools.cached_property
    def K(self) -> np.ndarray:
        """(N, 6, 6) Cartesian stiffness C⁻¹ (computed when first asked for)."""
        return np.linalg.inv(self.C)

    def deflection(self, wrench: np.ndarray) -> np.ndarray:
        """Tool deflection δξ = C w (N, 6): TCP displacement [m] and rotation [rad]."""
        return np.einsum("nij,j->ni", self.C, np.asarray(wrench, float))

    @property
    def min_translational_stiffness(self) -> np.ndarray:
        """Smallest stiffness of the TCP against a force in any direction [N/m] (N,).

        1 / (largest eigenvalue of the translational block of C): the force-displacement
        stiffness when no moment acts.
        """
        return 1.0 / np.linalg.eigvalsh(self.C[:, :3, :3])[:, -1]


def element_compliances(g: Geometry, joints: np.ndarray, materials: Materials) -> np.ndarray:
    """Block-diagonal compliance of the 9 element coordinates, (N, 9, 9)."""
    n = len(joints)
    e, gmod = materials.young, materials.shear
    area = math.pi * materials.leg_diameter**2 / 4
    inertia = math.pi * materials.central_diameter**4 / 64
    polar = 2 * inertia
    out = np.zeros((n, 9, 9))
    for i in range(3):
        length = joints[:, COLUMN[f"leg{i + 1}_slide"]]
        out[:, i, i] = length / (e * area) + 1.0 / materials.drive_stiffness
    for k in range(3, 6):
        out[:, k, k] = 1.0 / materials.wrist_stiffness
    span = joints[:, COLUMN["central_slide"]]
    s2 = np.sin(joints[:, COLUMN["central_uy"]])
    c2 = np.cos(joints[:, COLUMN["central_uy"]])
    out[:, 6, 6] = out[:, 7, 7] = span**3 / (3 * e * inertia)
    out[:, 8, 8] = span * s2**2 / (e * inertia) + span * c2**2 / (gmod * polar)
    out[:, 7, 8] = out[:, 8, 7] = -s2 * span**2 / (2 * e * inertia)
    return out


def element_loads(g: Geometry, joints: np.ndarray) -> np.ndarray:
    """B (N, 9, 6): the element loads per unit tool wrench (legs, wrist, central α β μ).

    The legs' and the wrist's rows are eq. (12)'s (:func:`~pmwm_pin.model.statics.effort_matrix`).
    The central axis' coordinates follow from the platform's equilibrium once the leg
    forces τ are known (:func:`~pmwm_pin.model.statics.central_axis_matrix` solves the same six
    equations for all six unknowns at once): with the tool wrench at O0, [f; m + o6 × f],
    ``α x3 + β y3 = f - Σ τ_i u_i`` and ``μ n = m + o6 × f - Σ τ_i P_i × u_i``, so α, β and
    μ are the projections on x3, y3 and n (orthogonal: n = e_x × y3 and x3, y3 ⟂ z3).
    """
    c = chains(g, joints)
    e = effort_matrix(g, joints, chains=c)
    legs = e[:, :3]  # (N, 3 legs, 6): τ per unit wrench
    x3, y3 = c.r03[:, :, 0], c.r03[:, :, 1]
    axis = np.cross(np.broadcast_to([1.0, 0.0, 0.0], y3.shape), y3)
    moments = np.cross(c.platform_points, c.leg_dirs)  # P_i × u_i
    central = np.zeros((len(e), 3, 6))
    # per unit wrench, e · f is e's j-th entry (j < 3); axis · (m + o6 × f) is the j-th
    # entry of axis × o6 (j < 3) or of axis (j ≥ 3)
    central[:, 0, :3], central[:, 1, :3] = x3, y3
    central[:, 2, :3], central[:, 2, 3:] = np.cross(axis, c.o6), axis
    for row, e_dir, arms in ((0, x3, c.leg_dirs), (1, y3, c.leg_dirs), (2, axis, moments)):
        central[:, row] -= ((arms @ e_dir[:, :, None]) * legs).sum(axis=1)  # Σ τ_i (e · a_i)
    central[:, 2] /= (axis * axis).sum(axis=1)[:, None]
    return np.concatenate([e, central], axis=1)


def compliance(g: Geometry, joints: np.ndarray, materials: Materials) -> Compliance:
    """Cartesian compliance and stiffness at closed configurations ``joints`` (N, 24)."""
    b = element_loads(g, joints)
    ce = element_compliances(g, joints, materials)
    parts = {}
    for name, sl in (("legs", slice(0, 3)), ("wrist", slice(3, 6)), ("central", slice(6, 9))):
        parts[name] = np.swapaxes(b[:, sl], 1, 2) @ ce[:, sl, sl] @ b[:, sl]  # B_eᵀ C_e B_e
    c = parts["legs"] + parts["wrist"] + parts["central"]
    return Compliance(c, parts, b)


def deformed_tool_pose(g: Geometry, joints: np.ndarray, deformation: np.ndarray,
                       *, tol: float = 1e-13) -> tuple[np.ndarray, np.ndarray]:
    """TCP position and R06 when the central axis deforms by (u_x, u_y, φ), legs held.

    The platform is the rigid central axis' end (R03, O3 = θ3 z3) translated by
    ``u_x x3 + u_y y3`` and turned by φ about n = e_x × y3 through O0 — the motions conjugate
    to (α, β, μ). The central-axis coordinates are solved (Newton, numerical Jacobian) so that
    every leg keeps its length; the wrist angles are held. For finite-difference checks.
    """
    import pinocchio as pin

    from pmwm_pin.model.screws import rot

    j = np.asarray(joints, float)
    lengths = j[[COLUMN[f"leg{i}_slide"] for i in (1, 2, 3)]]
    wrist = j[[COLUMN[n] for n in ("wrist_roll", "wrist_pitch", "tool_roll")]]
    ux, uy, phi = deformation

    def platform(theta):
        row = j.copy()
        row[[COLUMN["central_ux"], COLUMN["central_uy"], COLUMN["central_slide"]]] = theta
        c = chains(g, row[None])
        r03 = c.r03[0]
        x3, y3 = r03[:, 0], r03[:, 1]
        n = np.cross([1.0, 0.0, 0.0], y3)
        turn = pin.exp3(n * phi)
        return turn @ r03, turn @ c.o3[0] + ux * x3 + uy * y3

    def residual(theta):
        r, o = platform(theta)
        p = o[None] + (r @ g.platform_points.T).T
        return np.linalg.norm(p - g.base_points, axis=1) - lengths

    theta = j[[COLUMN["central_ux"], COLUMN["central_uy"], COLUMN["central_slide"]]].copy()
    for _ in range(30):
        f = residual(theta)
        if np.abs(f).max() < tol:
            break
        h = 1e-7
        jac = np.column_stack([(residual(theta + h * e) - residual(theta - h * e)) / (2 * h)
                               for e in np.eye(3)])
        theta = theta - np.linalg.solve(jac, f)
    r, o = platform(theta)
    r06 = r @ rot(2, wrist[0]) @ rot(1, wrist[1]) @ rot(2, wrist[2])
    return o + (g.d4 + g.d5) * r[:, 2] + g.d6 * r06[:, 2], r06


@dataclass
class StiffnessMap:
    """Deflection and stiffness over the desired cylinder at a centre depth.

    Attributes:
        points: (N, 3) platform centres O3 sampled in the cylinder [m].
        deflection: (N, 6) tool deflection under the wrench [m, rad].
        min_stiffness: (N,) smallest translational stiffness [N/m].
        wrench: (6,) the applied tool wrench.
    """

    points: np.ndarray
    deflection: np.ndarray
    min_stiffness: np.ndarray
    wrench: np.ndarray

    @property
    def displacement(self) -> np.ndarray:
        """|TCP displacement| (N,) [m]."""
        return np.linalg.norm(self.deflection[:, :3], axis=1)


def stiffness_map(robot, depth: float, *, materials: Materials | None = None,
                  wrench: np.ndarray | None = None, radius: float = DEFAULT_TASK.radius,
                  height: float = DEFAULT_TASK.height,
                  spacing: float = DEFAULT_TASK.stiffness_spacing) -> StiffnessMap:
    """Deflection and smallest stiffness over the desired cylinder.

    Under ``wrench`` (default: the 10 kN working push), on a grid of the cylinder (every
    ``spacing`` [m], rim and faces included).
    """
    from pmwm_pin.model.kinematics import platform_configurations
    from pmwm_pin.task import cylinder_grid, working_wrench

    materials = materials or Materials.for_design(robot.design)
    w = working_wrench() if wrench is None else np.asarray(wrench, float)
    pts = cylinder_grid(depth, radius, height, spacing)
    joints = robot.joints_from_q(platform_configurations(robot, pts))
    comp = compliance(robot.geometry, joints, materials)
    return StiffnessMap(pts, comp.deflection(w), comp.min_translational_stiffness, w)
