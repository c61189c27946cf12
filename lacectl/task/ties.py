"""Tie checks for lacectl.task.knots: the verdicts a shoe-tying search is judged by, the first throw (the laces'
linking integral near the shoe top) and the bow (two loops out of the knot core, a square knot once cut).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from lacectl.errors import ConfigError

from lacectl.task.curves import _curve, _length, _point, _shoe, closest_approach, lace_halves, linking_number
from lacectl.task.invariants import KnotInvariants, knot_invariants

#: |linking integral| between the two laces above which the first throw is made. The
#: calibration curves (docs/knots.md, tests/test_knots.py) give about 0 for laces hanging
#: apart (0.00-0.04), 0.42-0.51 crossed once, 0.86-0.98 wrapped once and 1.76-1.94 wrapped
#: twice; 0.75 sits midway between one crossing and one full wrap.
FIRST_THROW_LINK = 0.75


@dataclass(frozen=True)
class FirstThrowCheck:
    """The first throw's verdict: `linking` between the laces, where they cross, and why not."""
    ok: bool
    linking: float
    crossing_point: np.ndarray | None
    distance: float
    reason: str

    def __bool__(self) -> bool:
        return self.ok


def check_first_throw(curve, near_point, max_distance: float, shoe_index=None,
                      threshold: float = FIRST_THROW_LINK) -> FirstThrowCheck:
    """First throw (half knot): the laces wind round each other near the shoe top.

    Passes when |linking integral| of the two halves (shoe to tip) is at least `threshold`
    and their closest approach away from the shoe lies within `max_distance` of `near_point`.
    """
    c = _curve(curve, min_points=3)
    near = _point(near_point, "near_point")
    _length(max_distance, "max_distance")
    left, right = lace_halves(c, shoe_index)
    lk = linking_number(left, right)
    ca = closest_approach(left, right)
    point, dist = (None, math.inf) if ca is None else (ca[1], float(np.linalg.norm(ca[1] - near)))
    if abs(lk) < threshold:
        why = f"the laces' linking integral is {lk:+.2f}; a first throw needs |Lk| >= {threshold:.2f}"
    elif dist > max_distance:
        why = (f"the laces cross {dist:.3f} from the shoe top, farther than {max_distance:.3f}"
               if point is not None else "the laces never come close to each other")
    else:
        why = ""
    return FirstThrowCheck(not why, lk, point, dist, why)


@dataclass(frozen=True)
class Loop:
    """An excursion of the lace out of the knot core and back: indices into the curve."""
    start: int      # first point outside the core
    tip: int        # farthest point from the core centre
    end: int        # last point outside the core
    length: float   # arc length outside the core


def _excursions(c: np.ndarray, centre: np.ndarray, radius: float):
    """Runs of points outside the core ball, each with its arc length outside the ball."""
    d = np.linalg.norm(c - centre, axis=1)
    out = d > radius
    runs, k, n = [], 0, len(c)
    seg = np.linalg.norm(np.diff(c, axis=0), axis=1)
    while k < n:
        if not out[k]:
            k += 1
            continue
        a = k
        while k < n and out[k]:
            k += 1
        b = k - 1
        length = seg[a:b].sum()
        for inner, outer in ((a - 1, a), (b + 1, b)):     # the bit of segment beyond the ball
            if 0 <= inner < n:
                f = (d[outer] - radius) / (d[outer] - d[inner])
                length += f * np.linalg.norm(c[outer] - c[inner])
        runs.append((a, b, float(length), a + int(np.argmax(d[a:b + 1]))))
    return runs


def find_loops(curve, core_center, core_radius: float, shoe_index=None):
    """The lace's loops and tails relative to a knot core (a ball).

    A loop is a run of points outside the core that starts and ends in the core, its tip
    the point farthest from the core centre; the run holding the shoe (the standing part)
    is not a loop. Returns (left loops, right loops, (left tail length, right tail length)),
    loops on each side sorted farthest tip first; a tail is the run that reaches the tip
    (length 0 when the tip is in the core).
    """
    c = _curve(curve, min_points=3)
    centre = _point(core_center, "core_center")
    _length(core_radius, "core_radius")
    k = _shoe(c, shoe_index)
    d = np.linalg.norm(c - centre, axis=1)
    tails, left, right = [0.0, 0.0], [], []
    for a, b, length, tip in _excursions(c, centre, core_radius):
        if a == 0 or b == len(c) - 1:
            tails[0 if a == 0 else 1] = length
        elif not a <= k <= b:
            (left if b < k else right).append(Loop(a, tip, b, length))
    left.sort(key=lambda lp: -d[lp.tip])
    right.sort(key=lambda lp: -d[lp.tip])
    return left, right, (tails[0], tails[1])


def cut_at(curve, tips, keep: int) -> np.ndarray:
    """The piece of the curve between the cuts at `tips` (indices) that holds point `keep`.

    Cutting a loop at its tip and keeping the piece attached to the shoe turns that slipped
    loop into a plain end (the cut-off rest, with two free ends, just slides out); close
    the result with `close_curve` to read its knot.
    """
    c = _curve(curve)
    cuts = sorted(int(t) for t in tips)
    if any(not 0 <= t < len(c) for t in cuts) or not 0 <= keep < len(c):
        raise ConfigError(f"cut_at: tips {cuts} and keep {keep} must be indices into {len(c)} points")
    lo = max([t for t in cuts if t <= keep], default=0)
    hi = min([t for t in cuts if t >= keep], default=len(c) - 1)
    if lo == hi:
        raise ConfigError(f"cut_at: point {keep} is itself a cut")
    return c[lo:hi + 1].copy()


def unslip(curve, loops, shoe_index=None, seed: int = 0):
    """The knot left when each of `loops` is cut at its tip, the piece on the shoe kept and closed radially
    (cut_at): a bow's square knot, and a second throw's while its loops are still held."""
    c = _curve(curve, min_points=3)
    return knot_invariants(cut_at(c, [lp.tip for lp in loops], _shoe(c, shoe_index)), seed)


@dataclass(frozen=True)
class BowCheck:
    """The bow's verdict, with the numbers it rests on."""
    ok: bool
    knot: str                       # the knot left when both loops are cut ('square', 'granny', ...)
    whole: KnotInvariants           # the whole lace, closed
    unslipped: KnotInvariants | None
    loops: tuple[Loop, ...]         # (left loop, right loop) when found
    tail_lengths: tuple[float, float]
    reason: str

    def __bool__(self) -> bool:
        return self.ok


def check_bow(curve, core_center, core_radius: float, shoe_index=None, min_loop_length=None,
              min_tail_length=None, seed: int = 0) -> BowCheck:
    """A bow: a square knot with both ends slipped as loops.

    Closed as a whole the lace is the unknot (the loops slip out), one loop on each side of
    the shoe reaches out of the core by at least `min_loop_length` (default 4 of the curve's
    median segments), each tail by at least `min_tail_length` (default one segment), and
    cutting both loops at their tips (keeping the piece on the shoe, closed radially) leaves
    a square knot (det 9, v2 2, v3 0). A granny (v3 +-2) is reported as such and fails.
    """
    c = _curve(curve, min_points=3)
    step = float(np.median(np.linalg.norm(np.diff(c, axis=0), axis=1)))
    min_loop = 4 * step if min_loop_length is None else float(min_loop_length)
    min_tail = step if min_tail_length is None else float(min_tail_length)
    k = _shoe(c, shoe_index)
    whole = knot_invariants(c, seed)
    left, right, tails = find_loops(c, core_center, core_radius, k)

    def result(why, knot="", unslipped=None, loops=()):
        return BowCheck(not why, knot, whole, unslipped, tuple(loops), tails, why)

    if whole.key != (1, 0, 0):
        return result(f"closed as a whole the lace is not the unknot (det {whole.determinant}, "
                      f"v2 {whole.v2}, v3 {whole.v3}: {whole.name}); a bow's loops must slip out")
    if not left or not right:
        return result(f"found {len(left)} loop(s) left of the shoe and {len(right)} right of it; "
                      "a bow needs one on each side")
    loops = (left[0], right[0])
    short = [f"{side} loop reaches {lp.length:.3f} out of the core" for side, lp in
             zip(("left", "right"), loops) if lp.length < min_loop]
    if short:
        return result("; ".join(short) + f" (needs {min_loop:.3f})", loops=loops)
    short = [f"{side} tail is {t:.3f} long" for side, t in zip(("left", "right"), tails) if t < min_tail]
    if short:
        return result("; ".join(short) + f" (needs {min_tail:.3f})", loops=loops)
    unslipped = unslip(c, loops, k, seed)
    name = unslipped.name
    if name == "square":
        return result("", name, unslipped, loops)
    if name == "granny":
        return result(f"cutting the loops leaves a granny knot (v3 {unslipped.v3:+d}), not a square knot",
                      name, unslipped, loops)
    return result(f"cutting the loops leaves det {unslipped.determinant}, v2 {unslipped.v2}, "
                  f"v3 {unslipped.v3} ({name}), not a square knot", name, unslipped, loops)
