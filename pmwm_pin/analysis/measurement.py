"""Measurement poses for a calibration, chosen for the observability index O1.

Candidates are drawn uniformly over the encoder ranges (legs over their stroke, wrist roll
and tool roll over a turn, wrist pitch over its range), each kept when it assembles on the
drawing with every joint at least :data:`MARGIN` inside its range (the built machine's joints
sit a little elsewhere) and free of self-collision. Among them, ``n`` poses are chosen by
Fedorov's exchange for the largest det(JᵀJ) of the scaled identification Jacobian
(:mod:`pmwm_pin.analysis.calibration`), which maximises O1 = det(JᵀJ)^(1/2r) / √n: a greedy
start, then swaps of a chosen pose for a candidate while one raises the determinant.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pmwm_pin.analysis import calibration as cal
from pmwm_pin.exceptions import InvalidInput
from pmwm_pin.model import collision
from pmwm_pin.model.joints import ACTUATED_COLUMNS, JOINT_NAMES
from pmwm_pin.validation import integer

#: how far inside its range every joint of a planned pose stays [m for slides, rad]
MARGIN = {"length": 0.005, "angle": 0.02}
#: candidates drawn per pose asked for (at least :data:`FEWEST_CANDIDATES`)
CANDIDATES_PER_POSE, FEWEST_CANDIDATES = 40, 2000
#: exchange passes at most
PASSES = 10


@dataclass(frozen=True)
class PosePlan:
    """Planned measurement poses.

    Attributes:
        a: (n, 6) encoder readings (l1, l2, l3 [m], θ4, θ5, θ6 [rad]).
        identifiability: of those poses on the drawing.
        random: identifiability of as many poses drawn at random from the same candidates.
        candidates: how many feasible candidates there were, of how many drawn.
    """

    a: np.ndarray
    identifiability: cal.Identifiability
    random: cal.Identifiability
    candidates: tuple[int, int]


def inner_ranges(robot) -> tuple[np.ndarray, np.ndarray]:
    """(24,) joint ranges shrunk by :data:`MARGIN` (lengths for slides, angles otherwise)."""
    slides = np.array([n.endswith("slide") for n in JOINT_NAMES])
    margin = np.where(slides, MARGIN["length"], MARGIN["angle"])
    return robot.lower + margin, robot.upper - margin


def candidates(robot, count: int, rng: np.random.Generator) -> np.ndarray:
    """The feasible encoder readings (M, 6) of ``count`` drawn (module doc)."""
    lo, hi = inner_ranges(robot)
    a = rng.uniform(lo[ACTUATED_COLUMNS], hi[ACTUATED_COLUMNS], (count, 6))
    fk = cal.tcp(robot.design, np.zeros(len(cal.NAMES)), a)
    ok = fk.converged & ((fk.joints >= lo) & (fk.joints <= hi)).all(axis=1)
    q = robot.q_from_joints(fk.joints[ok])
    return a[ok][~collision.in_collision_batch(robot, q)]


def logdet(rows: np.ndarray) -> float:
    """The log det(JᵀJ) of stacked scaled rows (-inf when singular)."""
    sign, value = np.linalg.slogdet(rows.T @ rows)
    return float(value) if sign > 0 else -np.inf


def exchange(blocks: np.ndarray, n: int, bar=None) -> list[int]:
    """Indices of ``n`` of the candidates' (M, 3, r) scaled Jacobian blocks: largest det.

    ``bar``: a tqdm bar, advanced once a pose of the greedy start and once an exchange pass.
    """
    r = blocks.shape[2]
    info = 1e-9 * np.eye(r)
    chosen: list[int] = []
    for _ in range(n):  # greedy: the candidate that adds most, det(I + J A⁻¹ Jᵀ)
        gain = _gains(blocks, np.linalg.inv(info))
        gain[chosen] = -np.inf
        k = int(np.argmax(gain))
        chosen.append(k)
        info = info + blocks[k].T @ blocks[k]
        if bar is not None:
            bar.update()
    for _ in range(PASSES):
        if bar is not None:
            bar.update()
        swapped = False
        for slot in range(n):
            out = chosen[slot]
            rest = info - blocks[out].T @ blocks[out]
            gain = _gains(blocks, np.linalg.inv(rest))
            gain[chosen] = -np.inf
            k = int(np.argmax(gain))
            if gain[k] > _gains(blocks[out:out + 1], np.linalg.inv(rest))[0] + 1e-9:
                chosen[slot], info, swapped = k, rest + blocks[k].T @ blocks[k], True
        if not swapped:
            break
    return chosen


def _gains(blocks: np.ndarray, inverse: np.ndarray) -> np.ndarray:
    """The log det(I3 + J_c A⁻¹ J_cᵀ) of each candidate block J_c."""
    scaled = (blocks.reshape(-1, blocks.shape[2]) @ inverse).reshape(blocks.shape)
    m = np.matmul(scaled, blocks.transpose(0, 2, 1)) + np.eye(3)
    sign, value = np.linalg.slogdet(m)
    return np.where(sign > 0, value, -np.inf)


def plan(robot, n: int, *, seed: int = 0, progress: bool = False) -> PosePlan:
    """``n`` measurement poses of ``robot``'s design for the largest O1 (module doc).

    ``progress``: a tqdm bar over the candidates' checks and the selection.

    Raises:
        InvalidInput: ``n`` too few for the identifiable parameters (how many are needed) or
            beyond the candidates; no feasible candidate.
    """
    n = integer("poses", n, 1, 10_000)
    rng = np.random.default_rng(integer("seed", seed, 0, 2**32 - 1))
    cal.check_pose_count(robot.design, n)
    drawn = max(FEWEST_CANDIDATES, CANDIDATES_PER_POSE * n)
    from tqdm import tqdm

    bar = tqdm(total=1 + n + PASSES, desc="calibrate plan", unit="step", leave=False,
               disable=not progress)
    try:
        return _plan(robot, n, drawn, rng, bar)
    finally:
        bar.close()


def _plan(robot, n: int, drawn: int, rng: np.random.Generator, bar) -> PosePlan:
    a = candidates(robot, drawn, rng)
    bar.update()
    if len(a) < 2 * n:
        raise InvalidInput("poses", f"{len(a)} of {drawn} candidate poses of design "
                           f"{robot.design.name} are in range and free of collision: too few "
                           f"to choose {n} from")
    j = cal.jacobian(robot.design, np.zeros(len(cal.NAMES)), a)
    ident = cal.identifiability(j)
    scale = cal.pose_scale(j)  # one scale for the candidates, the chosen and the random
    flat = cal.scaled(j, scale)[:, list(ident.identified)]
    chosen = exchange(flat.reshape(len(a), 3, -1), n, bar)
    randomly = rng.choice(len(a), n, replace=False)
    return PosePlan(a[chosen], cal.identifiability(j[chosen], scale),
                    cal.identifiability(j[randomly], scale), (len(a), drawn))

