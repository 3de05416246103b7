"""The search for the bands of centre depths at which a cylinder fits, on a given checker.

Pure logic: it knows heights and checks, not robots. The cylinder at centre depth z fits iff
every disc z' = const of it, z' in [z - h/2, z + h/2], fits; so a violating sample at height
ζ rules out every centre depth within h/2 of ζ, and the cylinders of all centre depths in
[a, b] together fill one cylinder of height h + b - a: a band end moves from a to b by a
check of the *slab* that union gains.

``check(depth, height)`` returns a
:class:`~pmwm_pin.analysis.workspace.cylinder.CylinderCheck` of the
cylinder of that centre depth and height [m]: ``fits`` only when verified, else
``worst_point`` holds a sample (a violation, or an unverified cell) inside it.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from itertools import accumulate

from pmwm_pin.analysis.workspace.cylinder import CylinderCheck

Check = Callable[[float, float], CylinderCheck]
#: checks of several cylinders at once: [(depth, height), ...] -> their checks, in order
CheckMany = Callable[[list[tuple[float, float]]], list[CylinderCheck]]


@dataclass
class Run:
    """Disc heights (lo, hi) strictly between two known violations, which may hold a band.

    ``lo_check``, ``hi_check``: the checks holding the violating samples at lo and hi;
    ``lo_guess``, ``hi_guess``: the outermost clean discs known inside (a prescreen's).
    """

    lo: float
    hi: float
    lo_check: CylinderCheck
    hi_check: CylinderCheck
    lo_guess: float | None = None
    hi_guess: float | None = None


@dataclass
class Bands:
    """What a search found.

    Attributes:
        found: band (lo, hi) of centre depths whose cylinders are verified -> the two checks
            beyond its ends (their ``depth`` set to the centre depth they rule out).
        failed: the checks of runs' middle cylinders that did not fit.
    """

    found: dict[tuple[float, float], list[CylinderCheck]] = field(default_factory=dict)
    failed: list[CylinderCheck] = field(default_factory=list)


def initial_runs(edges: Sequence[tuple[float, CylinderCheck]], step: float, height: float,
                 resolution: float) -> list[Run]:
    """The runs between consecutive violating heights ``edges`` ((height, check), sorted).

    Discs ``step`` apart were screened: the disc next to each violation is clean. Runs too
    short to hold a band wider than ``resolution`` are left out.
    """
    return [Run(a, b, ca, cb, a + step, b - step)
            for (a, ca), (b, cb) in zip(edges[:-1], edges[1:], strict=True)
            if b - a > height + resolution]


#: slabs a band end checks ahead of its bisection: each round also checks the slabs the
#: next AHEAD rounds would ask for if every check fitted (their checks do not depend on it);
#: those after the first that does not fit are wasted
AHEAD = 2


def _extend(a: float, bad: float, beyond: CylinderCheck, guess: float | None, sign: int,
            height: float, resolution: float):
    """Move the band end a (its cylinder fits) outwards, towards the violation at ``bad``.

    To ``resolution``, over verified slabs only. A generator: it yields the list of
    (depth, height) slabs to check this round (the bisection's next one, and the
    :data:`AHEAD` after it were it to fit) and is sent their checks; it returns the end, and
    the height and check of the violation beyond it. The same ends as one slab a round.
    """
    half = height / 2
    b = bad - sign * half  # the nearest centre depth whose cylinder holds the violation
    mid = None if guess is None else guess - sign * half

    def slab(start: float, end: float) -> tuple[float, float]:  # the slab the union gains
        near, far = start + sign * half, end + sign * half
        return 0.5 * (near + far), abs(far - near)

    def open_(start: float) -> bool:
        return abs(b - start) > resolution * (1 + 1e-9)

    while open_(a):
        if mid is None or not 0 < sign * (mid - a) < abs(b - a):
            mid = 0.5 * (a + b)
        steps = [mid]  # the ends the bisection reaches while every check fits
        while len(steps) <= AHEAD and open_(steps[-1]):
            steps.append(0.5 * (steps[-1] + b))
        starts = [a, *steps[:-1]]
        results = yield [slab(s, e) for s, e in zip(starts, steps, strict=True)]
        for start, end, res in zip(starts, steps, results, strict=True):
            if res.fits:
                a = end
                continue
            # the sample ζ lies in every cylinder centred between ζ ∓ h/2 and b
            b = start + sign * min(max(sign * (float(res.worst_point[2]) - sign * half - start),
                                       0.0), abs(end - start))
            bad, beyond = b + sign * half, res
            break
        mid = None
    return a, bad, beyond


def _together(check_many: CheckMany, ends: list, first: list) -> list:
    """Run the generators ``ends`` of :func:`_extend` side by side.

    Each has asked for its first slabs already; ``first`` holds their checks. Each round, the
    slabs they ask for next are checked in one call. Returns what each returns, in order.
    """
    asked, done = {}, {}

    def step(i: int, res: list[CylinderCheck] | None) -> None:
        try:
            asked[i] = ends[i].send(res)
        except StopIteration as stop:
            done[i] = stop.value
            asked.pop(i, None)

    for i, res in enumerate(first):
        step(i, res)
    while asked:
        order = list(asked)
        _, results = _check_asks(check_many, [asked[i] for i in order])
        for i, res in zip(order, results, strict=True):
            step(i, res)
    return [done[i] for i in range(len(ends))]


def _check_asks(check_many: CheckMany, asks: list[list], head: tuple = ()) -> tuple:
    """Check the cylinders ``head`` and every slab of ``asks`` (lists) in one call.

    Returns the checks of ``head``, and those of ``asks`` as lists of the same lengths.
    """
    flat = check_many([*head, *(slab for ask in asks for slab in ask)])
    cut = list(accumulate([len(head)] + [len(ask) for ask in asks]))
    return flat[:len(head)], [flat[a:b] for a, b in zip(cut[:-1], cut[1:], strict=True)]


def _explore(check_many: CheckMany, run: Run, out: Bands, height: float,
             resolution: float) -> list[Run]:
    """Test a run by its middle cylinder; record the band it holds; return the runs left.

    The first slabs of each end (which do not depend on the middle cylinder's check) are
    checked with it, in the same call: wasted when the middle cylinder does not fit.
    """
    centre = 0.5 * (run.lo + run.hi)
    ends = [_extend(centre, run.lo, run.lo_check, run.lo_guess, -1, height, resolution),
            _extend(centre, run.hi, run.hi_check, run.hi_guess, +1, height, resolution)]
    done: dict[int, tuple] = {}
    asks = []
    for i, end in enumerate(ends):
        try:
            asks.append(next(end))
        except StopIteration as stop:  # already within resolution of its violation
            done[i] = stop.value
    (res,), first = _check_asks(check_many, asks, ((centre, height),))
    if not res.fits:
        zeta = float(res.worst_point[2])
        out.failed.append(res)
        return [Run(run.lo, zeta, run.lo_check, res, run.lo_guess, None),
                Run(zeta, run.hi, res, run.hi_check, None, run.hi_guess)]
    half = height / 2
    live = [i for i in range(2) if i not in done]
    results = dict(zip(live, _together(check_many, [ends[i] for i in live], first),
                       strict=True)) | done
    (lo, lo_bad, lo_check), (hi, hi_bad, hi_check) = results[0], results[1]
    out.found[(lo, hi)] = [replace(lo_check, depth=lo_bad + half),
                           replace(hi_check, depth=hi_bad - half)]
    left = []  # what lies beyond the violations that stop the band
    if lo_bad > run.lo:
        left.append(Run(run.lo, lo_bad, run.lo_check, lo_check, run.lo_guess, None))
    if hi_bad < run.hi:
        left.append(Run(hi_bad, run.hi, hi_check, run.hi_check, None, run.hi_guess))
    return left


def search(check: Check | None, runs: list[Run], *, height: float, resolution: float,
           bar=None, check_many: CheckMany | None = None) -> Bands:
    """Every band of centre depths wider than ``resolution`` within ``runs``.

    1. a run (lo, hi) longer than ``height + resolution`` is tested by the cylinder at its
       middle; a violating sample ζ splits it into (lo, ζ) and (ζ, hi), each tested again;
    2. when that cylinder fits, each end of the band grows outwards by slab checks: first up
       to the run's known clean disc, then by bisection to ``resolution`` (a violating sample
       ζ bounds the end by ζ ∓ height / 2 at once); what lies beyond the violation that
       stops the band is a run again.

    The band ends are rounded inward to ``resolution`` (:func:`round_inward`). ``bar``: a
    tqdm bar counting the runs tested. The two ends of a band grow side by side: each
    round's slabs go to ``check_many`` in one call when it is given (the same checks, fewer
    calls), else to ``check`` one by one (None when ``check_many`` is given); their first
    slabs go with the run's middle cylinder (wasted when it does not fit). Each end's round
    also checks the :data:`AHEAD` slabs its bisection would ask for next were every check
    to fit (wasted after the first that does not): the same bands in fewer rounds.
    """
    if check_many is None:
        if check is None:
            raise TypeError("band.search needs check or check_many")

        def check_many(cylinders):
            return [check(depth, h) for depth, h in cylinders]
    out = Bands()
    runs = list(runs)
    while runs:
        run = runs.pop(0)
        if run.hi - run.lo > height + resolution:  # a shorter one holds no band wider than it
            runs += _explore(check_many, run, out, height, resolution)
        if bar is not None:
            bar.total = bar.n + 1 + len(runs)
            bar.update()
    if bar is not None:
        bar.refresh()
    out.found = {inward: out.found[band] for band in out.found
                 if (inward := round_inward(band, resolution)) is not None}
    return out


def round_inward(band: tuple[float, float], resolution: float) -> tuple[float, float] | None:
    """A verified band's ends rounded inward to multiples of ``resolution`` [m], or None.

    Rounding noise below 1e-9 m (a nanometre) is not counted as outward.
    """
    lo = resolution * math.ceil(band[0] / resolution - 1e-9 / resolution)
    hi = resolution * math.floor(band[1] / resolution + 1e-9 / resolution)
    return (lo, hi) if lo <= hi else None
