"""Hand-built curves with known topology, to test and calibrate lacectl.task.knots (tests/test_knots.py).

Closed knots come from standard parametrisations; `long_knot` opens one into a lace-like
open curve whose two ends leave far out to the left and right, `connected_sum` strings
long knots along a line, `slipped` and `bow` turn ends into loops, and `two_laces` builds
the first-throw calibration pairs on lacectl's shoe geometry. All return (n, 3) arrays.
"""
from __future__ import annotations

import numpy as np


def _ring(n: int) -> np.ndarray:
    return np.linspace(0.0, 2 * np.pi, n + 1)


def circle(radius: float = 1.0, n: int = 100) -> np.ndarray:
    """The unknot: a closed circle in the xy plane (last point == first)."""
    t = _ring(n)
    out = np.c_[radius * np.cos(t), radius * np.sin(t), np.zeros_like(t)]
    out[-1] = out[0]
    return out


def curly_unknot(kinks: int = 7, n: int = 400) -> np.ndarray:
    """An unknot drawn with many crossings seen from +z: a circle with `kinks` curls
    (Reidemeister-I loops) and one lobe folded over the opposite side (a Reidemeister-II
    overlap, two more crossings)."""
    t = _ring(n)
    g = np.exp(-((t - np.pi / 2) / 0.35) ** 2)          # the lobe at the top, pulled down
    x = 3 * np.cos(t) + 0.45 * np.cos(kinks * t)
    y = 3 * np.sin(t) + 0.45 * np.sin(kinks * t) - 7.5 * g
    z = 0.3 * np.sin(kinks * t + 0.7) + 1.5 * g
    out = np.c_[x, y, z]
    out[-1] = out[0]
    return out


def trefoil(handed: int = 1, n: int = 200) -> np.ndarray:
    """Trefoil (sin t + 2 sin 2t, cos t - 2 cos 2t, -sin 3t); handed=+1 right (positive
    crossings, v3 = +1), -1 left. The plain parametrisation is the left one."""
    t = _ring(n)
    out = np.c_[np.sin(t) + 2 * np.sin(2 * t), np.cos(t) - 2 * np.cos(2 * t), handed * np.sin(3 * t)]
    out[-1] = out[0]
    return out


def figure_eight(n: int = 200) -> np.ndarray:
    """Figure-eight ((2 + cos 2t) cos 3t, (2 + cos 2t) sin 3t, sin 4t): det 5, v2 -1, v3 0."""
    t = _ring(n)
    r = 2 + np.cos(2 * t)
    out = np.c_[r * np.cos(3 * t), r * np.sin(3 * t), np.sin(4 * t)]
    out[-1] = out[0]
    return out


def torus_knot(p: int, q: int, n: int = 300) -> np.ndarray:
    """(p, q) torus knot ((2 + cos qt) cos pt, (2 + cos qt) sin pt, -sin qt); (2, 3) is the right trefoil."""
    t = _ring(n)
    r = 2 + np.cos(q * t)
    out = np.c_[r * np.cos(p * t), r * np.sin(p * t), -np.sin(q * t)]
    out[-1] = out[0]
    return out


def hopf_link(n: int = 100, apart: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """Two unit rings, the second through the first when apart=1 (linking +-1), unlinked when apart > 2."""
    a = circle(1.0, n)
    b = circle(1.0, n)[:, [0, 2, 1]] + [apart, 0, 0]
    return a, b


def long_knot(closed: np.ndarray, leg=6.0, step: float = 0.5) -> np.ndarray:
    """A closed knot opened into a lace-like open curve, ends far out to the left and right.

    The knot is cut at its highest point (largest y) and the two ends go up above the knot
    and then out along -x and +x at the same height, `leg` (or (left, right)) beyond the
    knot, so nothing crosses the knot's outside. The result runs left end -> knot -> right
    end, leg points about `step` apart.
    """
    leg_l, leg_r = (leg, leg) if np.isscalar(leg) else leg
    c = np.asarray(closed, dtype=float)[:-1]
    top = int(np.argmax(c[:, 1]))
    c = np.roll(c, -top, axis=0)
    # drop the points around the cut so the two ends are clearly apart
    c = c[2:-1]
    h = c[:, 1].max() + 1.0
    if c[0, 0] > c[-1, 0]:
        c = c[::-1]                                     # the end nearer -x first
    lo, hi = c[0], c[-1]
    x0, x1 = c[:, 0].min() - leg_l, c[:, 0].max() + leg_r

    def line(p, q):
        p, q = np.asarray(p, dtype=float), np.asarray(q, dtype=float)
        k = max(2, int(np.ceil(np.linalg.norm(q - p) / step)) + 1)
        return p + np.linspace(0, 1, k)[:, None] * (q - p)

    left_leg = line([x0, h, lo[2]], [lo[0], h, lo[2]])
    down = line([lo[0], h, lo[2]], lo)[1:-1]
    up = line(hi, [hi[0], h, hi[2]])[1:]
    right_leg = line([hi[0], h, hi[2]], [x1, h, hi[2]])[1:]
    return np.vstack([left_leg, down, c, up, right_leg])


def connected_sum(*pieces: np.ndarray, gap: float = 1.0) -> np.ndarray:
    """Long knots joined end to start along x, `gap` apart: a lace-like connected sum."""
    out = [np.asarray(pieces[0], dtype=float)]
    for p in pieces[1:]:
        p = np.asarray(p, dtype=float)
        shift = out[-1][-1] + [gap, 0, 0] - p[0]
        shift[2] = 0.0
        p = p + shift
        join = np.linspace(out[-1][-1], p[0], 5)[1:-1]
        out += [join, p]
    return np.vstack(out)


def _closed_over_the_top(c: np.ndarray, height: float = 3.0) -> np.ndarray:
    """A long knot closed by a path above it: right end up, across, down to the left end."""
    up = [0.0, height, 0.0]
    return np.vstack([c, _path([c[-1], c[-1] + up, c[0] + up, c[0]])[1:]])


def square_knot(open_curve: bool = True) -> np.ndarray:
    """Right trefoil # left trefoil (det 9, v2 2, v3 0) as an open lace-like curve (or closed)."""
    c = connected_sum(long_knot(trefoil(1)), long_knot(trefoil(-1)))
    return c if open_curve else _closed_over_the_top(c)


def granny_knot(handed: int = 1, open_curve: bool = True) -> np.ndarray:
    """Trefoil # trefoil of the same hand (det 9, v2 2, v3 +-2)."""
    c = connected_sum(long_knot(trefoil(handed)), long_knot(trefoil(handed)))
    return c if open_curve else _closed_over_the_top(c)


def _path(points, step: float = 0.25) -> np.ndarray:
    pts = [np.asarray(points[0], dtype=float)]
    for q in points[1:]:
        q = np.asarray(q, dtype=float)
        k = max(1, int(np.ceil(np.linalg.norm(q - pts[-1]) / step)))
        pts += list(pts[-1] + np.linspace(0, 1, k + 1)[1:, None] * (q - pts[-1]))
    return np.array(pts)


def slipped(long: np.ndarray, back_to: int, offset=(0.0, 0.0, 0.08), tail: float = 8.0) -> np.ndarray:
    """A long knot whose right end is slipped: after the end (the loop's tip) the lace runs
    back alongside itself, `offset` away, to point `back_to`, and leaves upwards as the tail.

    Closed as a whole this is the knot of long[:back_to + 1] joined straight to the tail
    (for a slipped overhand, the unknot); cut at the tip it is the long knot again.
    """
    c = np.asarray(long, dtype=float)
    back = c[back_to:][::-1] + offset
    up = _path([back[-1], back[-1] + [0, tail, 0]])[1:]
    return np.vstack([c, back, up])


def bow(handed=(1, -1), offset=(0.0, 0.0, 0.08), loop: float = 6.0, tail: float = 12.0):
    """A hand-built bow: a square knot (handed (1, -1); (1, 1) a granny) with both ends slipped.

    Whole lace: left tip -> left tail -> back alongside the left trefoil -> left loop's tip
    -> left trefoil -> shoe (the join) -> right trefoil -> right loop's tip -> back alongside
    the right trefoil -> right tail -> right tip. The loops reach `loop` beyond the
    trefoils, the tails leave the shoe upwards `tail` long. Returns (curve, shoe index,
    core centre, core radius): the core ball holds both trefoils, not the loop tips or the
    tails' ends.
    """
    a = long_knot(trefoil(handed[0]), leg=(loop, 1.0))
    b = long_knot(trefoil(handed[1]), leg=(1.0, loop))
    k = connected_sum(a, b)
    shoe = len(a) + 1                                   # the join's middle point
    right_back = k[shoe + 1:][::-1] + offset            # from the right loop's tip back to the shoe
    left_back = k[:shoe][::-1] + offset                 # from the shoe out to the left loop's tip
    r_tail = _path([right_back[-1], right_back[-1] + [0, tail, 0]])[1:]
    l_tail = _path([left_back[0], left_back[0] + [0, tail, 0]])[1:][::-1]
    curve = np.vstack([l_tail, left_back, k, right_back, r_tail])
    shoe_index = len(l_tail) + len(left_back) + shoe
    centre = k[shoe] - [0.0, 2.5, 0.0]
    return curve, shoe_index, centre, 8.0


def _even(points: np.ndarray, n: int) -> np.ndarray:
    """n points evenly spaced by arc length along a polyline (its ends kept)."""
    s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))]
    u = np.linspace(0.0, s[-1], n)
    return np.c_[[np.interp(u, s, points[:, k]) for k in range(3)]].T


def two_laces(turns: float, n: int = 27, anchor: float = 0.06, shoe_top: float = 0.6,
              radius: float = 0.025, rise: float = 0.15, reach: float = 0.3, drop: float = 0.8,
              lean: float = 0.1, lift: float = 0.02, n_helix: int = 24):
    """First-throw calibration: left and right laces (anchor to tip) on lacectl's shoe.

    The laces leave the anchors (0, -+anchor, shoe_top), wind round the vertical axis over
    the shoe top by `turns` full turns (0: untouched, hanging apart; 0.5: crossed once;
    1: wrapped once; 2: wrapped twice; the sign is the hand) while rising `rise`, then run
    `reach` straight out away from the axis and hang `drop` down, the tips `lean` off the
    shoe's plane (the left forwards, the right backwards). The winding starts `lift` above
    the shoe top. Returns (left, right), each anchor to tip, `n` points evenly spaced (27
    each makes `whole_lace` 55 points with the shoe at index 27, like lacectl's keypoints).
    """
    out = []
    for side in (-1, 1):
        base = np.array([0.0, side * anchor, shoe_top])
        f = np.linspace(0.0, 1.0, n_helix)
        ang = side * np.pi / 2 + 2 * np.pi * turns * f
        helix = np.c_[radius * np.cos(ang), radius * np.sin(ang), shoe_top + lift + rise * f]
        end = helix[-1]
        radial = np.r_[end[:2] / np.linalg.norm(end[:2]), 0.0]
        corner = end + reach * radial
        tip = corner + [-side * lean, 0.0, -drop]
        tail = _path([end, corner, tip], step=0.05)[1:]
        rise_to = _path([base, helix[0]], step=0.05)[:-1]
        out.append(_even(np.vstack([rise_to, helix, tail]), n))
    return out[0], out[1]
