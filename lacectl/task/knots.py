"""Knot topology of a lace from 3-D polylines: linking, writhe, knot invariants, tie checks.

Everything here works on plain ``(n, 3)`` numpy arrays of points (a polyline), so it
applies to any backend's keypoints, to hand-built curves and to recorded data alike.
Definitions, conventions and calibration are in ``docs/knots.md``. In short:

* The whole lace is one open curve: left tip ... left anchor, the connector through the
  shoe, right anchor ... right tip (lacectl's 55 keypoints already run this way, the
  connector's middle at index 27 = ``len // 2``).
* ``linking_number`` / ``writhe``: the Gauss double integral between polylines, summed
  exactly segment pair by segment pair (the signed solid angle of Klenin & Langowski
  2000); no projection is chosen.
* ``close_curve``: an open curve is closed by carrying each end radially out from the
  curve's centroid to a far sphere (10x its radius) and joining the two far points along
  a great circle. One deterministic closure; the far arc cannot add entanglement.
* ``gauss_code`` of the closed curve in a random generic projection (seeded, redrawn if
  a crossing is nearly degenerate), and from it ``determinant`` (|Alexander(-1)|),
  ``vassiliev_v2`` (Casson) and ``vassiliev_v3`` via Polyak-Viro Gauss-diagram formulas;
  ``knot_invariants`` is the one entry point.
* ``check_first_throw`` and ``check_bow``: the verdicts a shoe-tying search is judged by.

Crossing signs are right-handed positive; the right trefoil has v3 = +1, v2 = 1, det 3.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from itertools import combinations, permutations

import numpy as np

from lacectl.errors import ConfigError

__all__ = [
    "FIRST_THROW_LINK", "BowCheck", "FirstThrowCheck", "GaussCode", "KnotInvariants", "Loop",
    "check_bow", "check_first_throw", "close_curve", "closest_approach", "cut_at", "determinant",
    "find_loops", "gauss_code", "is_closed", "knot_invariants", "lace_halves", "linking_number",
    "resample", "vassiliev_v2", "vassiliev_v3", "whole_lace", "writhe",
]

#: |linking integral| between the two laces above which the first throw is made. The
#: calibration curves (docs/knots.md, tests/test_knots.py) give about 0 for laces hanging
#: apart (0.00-0.04), 0.42-0.51 crossed once, 0.86-0.98 wrapped once and 1.76-1.94 wrapped
#: twice; 0.75 sits midway between one crossing and one full wrap.
FIRST_THROW_LINK = 0.75

_FAR = 10.0          # closure sphere radius, in curve radii
_EPS = 1e-9          # relative tolerance for a closed curve's first == last
_TOL = 1e-8          # relative tolerance for a degenerate projection (and sine of a parallel pair)


# ----------------------------------------------------------------------------- input
def _curve(points, name: str = "curve", min_points: int = 2) -> np.ndarray:
    """`points` as a float (n, 3) array, or a ConfigError naming what is wrong."""
    try:
        c = np.asarray(points, dtype=float)
    except (TypeError, ValueError) as e:
        raise ConfigError(f"{name}: not an array of numbers ({e})") from None
    if c.ndim != 2 or c.shape[1] != 3:
        raise ConfigError(f"{name}: expected an (n, 3) array of points, got shape {c.shape}")
    if len(c) < min_points:
        raise ConfigError(f"{name}: needs at least {min_points} points, got {len(c)}")
    bad = ~np.isfinite(c).all(axis=1)
    if bad.any():
        raise ConfigError(f"{name}: point {int(np.argmax(bad))} is not finite: {c[bad][0].tolist()}")
    return c


def _point(value, name: str) -> np.ndarray:
    """`value` as a finite 3-vector, or a ConfigError naming `name`."""
    p = np.asarray(value, dtype=float)
    if p.shape != (3,) or not np.isfinite(p).all():
        raise ConfigError(f"{name} = {value!r}: expected three finite coordinates")
    return p


def _length(value, name: str) -> float:
    """`value` as a positive finite length, or a ConfigError naming `name`."""
    if not (np.isfinite(value) and value > 0):
        raise ConfigError(f"{name} = {value!r}: must be a positive length")
    return float(value)


def _scale(c: np.ndarray) -> float:
    return float(np.linalg.norm(c.max(axis=0) - c.min(axis=0)))


def is_closed(curve, tol: float = _EPS) -> bool:
    """True if the first and last points coincide within `tol` times the curve's extent."""
    c = _curve(curve)
    return bool(np.linalg.norm(c[0] - c[-1]) <= tol * max(_scale(c), 1e-300))


def whole_lace(left, right, connector=None) -> np.ndarray:
    """The whole lace as one open curve: left tip ... left anchor, connector, right anchor ... right tip.

    `left` and `right` run anchor to tip (n, 3); `connector` is the optional points strictly
    between the anchors, left to right (None: the straight connector, represented by its
    midpoint so that, for equal lace lengths, the shoe is at index ``len // 2`` as in
    lacectl's 55 keypoints).
    """
    a, b = _curve(left, "left", 1), _curve(right, "right", 1)
    mid = (0.5 * (a[0] + b[0]))[None] if connector is None else _curve(connector, "connector", 1)
    return np.vstack([a[::-1], mid, b])


def resample(curve, max_segment: float) -> np.ndarray:
    """The same polyline with each segment split evenly so that none is longer than `max_segment`."""
    c = _curve(curve)
    if not (np.isfinite(max_segment) and max_segment > 0):
        raise ConfigError(f"max_segment = {max_segment!r}: must be a positive length")
    d = np.diff(c, axis=0)
    k = np.maximum(1, np.ceil(np.linalg.norm(d, axis=1) / max_segment).astype(int))
    seg = np.repeat(np.arange(len(d)), k)
    t = np.arange(k.sum()) - np.repeat(np.cumsum(k) - k, k)
    return np.vstack([c[seg] + (t / k[seg])[:, None] * d[seg], c[-1:]])


def _unit(v: np.ndarray) -> np.ndarray:
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return np.divide(v, n, out=np.zeros_like(v), where=n > 0)


# ----------------------------------------------------------------------------- Gauss integrals
def _solid_angles(a0, a1, b0, b1) -> np.ndarray:
    """Signed solid angle (4 pi x Gauss integral) of segment a0->a1 against b0->b1, broadcast.

    Klenin & Langowski (2000), eq. 15-16: the quadrangle of the four vectors between the
    segments' ends, seen on the unit sphere; exact for straight segments.
    """
    r13, r14, r23, r24 = b0 - a0, b1 - a0, b0 - a1, b1 - a1
    n1, n2 = _unit(np.cross(r13, r14)), _unit(np.cross(r14, r24))
    n3, n4 = _unit(np.cross(r24, r23)), _unit(np.cross(r23, r13))

    def asin_dot(u, v):
        return np.arcsin(np.clip(np.einsum("...k,...k->...", u, v), -1.0, 1.0))

    omega = asin_dot(n1, n2) + asin_dot(n2, n3) + asin_dot(n3, n4) + asin_dot(n4, n1)
    db, da = b1 - b0, a1 - a0
    side = np.einsum("...k,...k->...", np.cross(db, da), r13)
    size = np.linalg.norm(db, axis=-1) * np.linalg.norm(da, axis=-1) * np.linalg.norm(r13, axis=-1)
    flat = np.abs(side) <= 1e-10 * size          # coplanar segments see no solid angle
    return np.where(flat, 0.0, omega * np.sign(side))


def linking_number(a, b) -> float:
    """Gauss linking integral of polylines `a` and `b` (open or closed; an integer if both are closed)."""
    a, b = _curve(a, "a"), _curve(b, "b")
    om = _solid_angles(a[:-1, None], a[1:, None], b[None, :-1], b[None, 1:])
    return float(om.sum() / (4 * np.pi))


def writhe(curve) -> float:
    """Writhe of one polyline: the Gauss integral over its non-adjacent segment pairs.

    Closed (first point == last) curves also skip the pair that meets at the closing point.
    """
    c = _curve(curve)
    m = len(c) - 1
    i, j = np.triu_indices(m, k=2)
    if is_closed(c) and m > 2:
        keep = ~((i == 0) & (j == m - 1))
        i, j = i[keep], j[keep]
    if len(i) == 0:
        return 0.0
    om = _solid_angles(c[i], c[i + 1], c[j], c[j + 1])
    return float(2 * om.sum() / (4 * np.pi))


# ----------------------------------------------------------------------------- closure
def close_curve(curve, far: float = _FAR) -> np.ndarray:
    """The curve closed without adding entanglement; its last point equals its first.

    A closed curve (first == last) is returned as is. Otherwise each end is carried
    radially out from the curve's centroid (arc-length weighted) to a sphere `far` times
    the curve's radius and the two far points are joined along a great circle there.
    Outside the curve's ball every arc between the two far points is isotopic to every
    other, so only the two radial rays decide the knot type; an end at the centroid
    leaves along its own tangent instead.
    """
    c = _curve(curve)
    if not (np.isfinite(far) and far > 1):
        raise ConfigError(f"far = {far!r}: the closing sphere must lie outside the curve (far > 1)")
    if is_closed(c):
        out = c.copy()
        out[-1] = out[0]
        return out
    seg = np.linalg.norm(np.diff(c, axis=0), axis=1)
    if seg.sum() <= 0:
        raise ConfigError("curve: all its points coincide")
    centre = (seg[:, None] * 0.5 * (c[1:] + c[:-1])).sum(axis=0) / seg.sum()
    radius = float(np.linalg.norm(c - centre, axis=1).max())

    def outward(end, inner):
        d = end - centre
        if np.linalg.norm(d) <= 1e-9 * radius:
            d = end - inner
        return d / np.linalg.norm(d)

    d0 = outward(c[0], c[np.argmax(np.linalg.norm(c - c[0], axis=1) > 0)])
    d1 = outward(c[-1], c[len(c) - 1 - np.argmax(np.linalg.norm(c[::-1] - c[-1], axis=1) > 0)])
    angle = math.acos(float(np.clip(d1 @ d0, -1.0, 1.0)))
    axis = np.cross(d1, d0)
    if np.linalg.norm(axis) < 1e-9:          # antipodal or equal ends: any great circle will do
        helper = np.eye(3)[int(np.argmin(np.abs(d1)))]
        axis = np.cross(d1, helper)
    axis /= np.linalg.norm(axis)
    k = max(2, int(math.ceil(angle / (math.pi / 12))) + 1)
    th = np.linspace(0.0, angle, k)[:, None]
    arc = np.cos(th) * d1 + np.sin(th) * np.cross(axis, d1)   # rotates d1 towards d0 about axis
    far_pts = centre + far * radius * arc
    far_pts[-1] = centre + far * radius * d0
    return np.vstack([c, far_pts, c[:1]])


# ----------------------------------------------------------------------------- diagrams
@dataclass(frozen=True)
class GaussCode:
    """A knot diagram as met along the curve: passage k is crossing `crossing[k]`, over or under.

    `sign[c]` is crossing c's sign (right-handed +1); `direction` the projection direction
    (towards the viewer). Two passages per crossing, in curve order from the curve's start.
    """
    crossing: np.ndarray   # (2n,) int
    over: np.ndarray       # (2n,) bool
    sign: np.ndarray       # (n,) int
    direction: np.ndarray  # (3,)

    def __len__(self) -> int:
        return len(self.sign)

    def __str__(self) -> str:
        return " ".join(f"{'O' if o else 'U'}{c + 1}{'+' if self.sign[c] > 0 else '-'}"
                        for c, o in zip(self.crossing, self.over))

    def positions(self) -> tuple[np.ndarray, np.ndarray]:
        """For each crossing, the passage index of its over and of its under pass."""
        n = len(self)
        po, pu = np.empty(n, int), np.empty(n, int)
        k = np.arange(2 * n)
        po[self.crossing[self.over]] = k[self.over]
        pu[self.crossing[~self.over]] = k[~self.over]
        return po, pu

    def without_kinks(self) -> "GaussCode":
        """The code with Reidemeister-I kinks (a crossing's two passes adjacent) removed, repeatedly."""
        cr, ov, sg = self.crossing, self.over, self.sign
        while len(cr):
            kink = cr == np.roll(cr, -1)
            if not kink.any():
                break
            gone = np.zeros(len(sg), bool)
            gone[cr[kink]] = True
            keep = ~gone[cr]
            new_id = np.cumsum(~gone) - 1
            cr, ov, sg = new_id[cr[keep]], ov[keep], sg[~gone]
        return GaussCode(cr, ov, sg, self.direction)


def _basis(v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    helper = np.eye(3)[int(np.argmin(np.abs(v)))]
    e1 = np.cross(v, helper)
    e1 /= np.linalg.norm(e1)
    return e1, np.cross(v, e1)


def _diagram(closed: np.ndarray, v: np.ndarray):
    """Crossings of a closed polyline seen along v, or None if one is nearly degenerate."""
    p0, d = closed[:-1], np.diff(closed, axis=0)
    m = len(d)
    e1, e2 = _basis(v)
    P, D = np.c_[p0 @ e1, p0 @ e2], np.c_[d @ e1, d @ e2]
    h0, dh = p0 @ v, d @ v
    eps = _TOL * _scale(closed)
    # broad phase: pairs of non-adjacent segments whose projected bounding boxes overlap
    lo, hi = np.minimum(P, P + D) - eps, np.maximum(P, P + D) + eps
    box = ((lo[:, None, 0] <= hi[None, :, 0]) & (lo[None, :, 0] <= hi[:, None, 0])
           & (lo[:, None, 1] <= hi[None, :, 1]) & (lo[None, :, 1] <= hi[:, None, 1]))
    box = np.triu(box, 2)
    box[0, m - 1] = False
    i, j = np.nonzero(box)
    r, s, q = D[i], D[j], P[j] - P[i]
    den = r[:, 0] * s[:, 1] - r[:, 1] * s[:, 0]
    lr, ls = np.linalg.norm(r, axis=1), np.linalg.norm(s, axis=1)
    ok = np.abs(den) > _TOL * lr * ls          # not (nearly) parallel in the projection
    den = np.where(ok, den, 1.0)
    t = (q[:, 0] * s[:, 1] - q[:, 1] * s[:, 0]) / den
    u = (q[:, 0] * r[:, 1] - q[:, 1] * r[:, 0]) / den
    et, eu = eps / np.maximum(lr, 1e-300), eps / np.maximum(ls, 1e-300)
    near = ok & (t > -et) & (t < 1 + et) & (u > -eu) & (u < 1 + eu)
    inner = ok & (t > et) & (t < 1 - et) & (u > eu) & (u < 1 - eu)
    if (near & ~inner).any():
        return None                          # a crossing at (or next to) a vertex
    if (~ok).any():                          # nearly parallel: degenerate if (nearly) collinear
        pi_, pj = i[~ok], j[~ok]
        cross = np.abs((P[pj, 0] - P[pi_, 0]) * D[pi_, 1] - (P[pj, 1] - P[pi_, 1]) * D[pi_, 0])
        if (cross <= eps * np.maximum(lr[~ok], 1e-300)).any():
            return None
    i, j, t, u = i[inner], j[inner], t[inner], u[inner]
    hi_, hj = h0[i] + t * dh[i], h0[j] + u * dh[j]
    if (np.abs(hi_ - hj) <= eps).any():
        return None                          # the curve (nearly) meets itself
    x = P[i] + t[:, None] * D[i]
    if len(x) > 1:
        gap = np.linalg.norm(x[:, None] - x[None], axis=2) + np.eye(len(x)) * 1e300
        if (gap <= eps).any():
            return None                      # a triple point
    i_over = hi_ > hj
    over_d = np.where(i_over[:, None], d[i], d[j])
    under_d = np.where(i_over[:, None], d[j], d[i])
    sign = np.sign(np.cross(over_d, under_d) @ v).astype(int)
    return i + t, j + u, i_over, sign


def gauss_code(curve, seed: int = 0, direction=None, max_tries: int = 50) -> GaussCode:
    """Gauss code of the curve (closed by `close_curve` if open) in a generic projection.

    The direction (towards the viewer) is drawn at random from `seed` and redrawn while a
    crossing is nearly degenerate (at a vertex, a triple point, or where the curve nearly
    meets itself in 3-D); or it is `direction`, which must then be generic.
    """
    closed = close_curve(curve)
    keep = np.r_[True, np.linalg.norm(np.diff(closed, axis=0), axis=1) > 0]
    closed = closed[keep]
    if len(closed) < 4:
        raise ConfigError("curve: needs at least three distinct points")
    if direction is not None:
        v = np.asarray(direction, dtype=float)
        if v.shape != (3,) or not np.isfinite(v).all() or not np.linalg.norm(v) > 0:
            raise ConfigError(f"direction = {direction!r}: expected a non-zero 3-vector")
        v = v / np.linalg.norm(v)
        got = _diagram(closed, v)
        if got is None:
            raise ConfigError(f"direction {v.round(3).tolist()}: a crossing is degenerate seen this way")
    else:
        rng = np.random.default_rng(seed)
        for _ in range(max_tries):
            v = rng.normal(size=3)
            v /= np.linalg.norm(v)
            got = _diagram(closed, v)
            if got is not None:
                break
        else:
            raise ConfigError(f"curve: every one of {max_tries} projections is degenerate; "
                              "the curve (nearly) passes through itself")
    sa, sb, a_over, sign = got
    n = len(sign)
    par = np.r_[sa, sb]
    order = np.argsort(par, kind="stable")
    ids = np.r_[np.arange(n), np.arange(n)][order]
    over = np.r_[a_over, ~a_over][order]
    return GaussCode(ids.astype(int), over.astype(bool), sign, v)


# ----------------------------------------------------------------------------- invariants
def _int_det(m: np.ndarray) -> int:
    """Exact determinant of an integer matrix (Bareiss), for when the float one is not clearly integral."""
    a = [[int(x) for x in row] for row in m]
    n, sgn, prev = len(a), 1, 1
    for k in range(n - 1):
        if a[k][k] == 0:
            sw = next((r for r in range(k + 1, n) if a[r][k] != 0), None)
            if sw is None:
                return 0
            a[k], a[sw] = a[sw], a[k]
            sgn = -sgn
        for i in range(k + 1, n):
            for j in range(k + 1, n):
                a[i][j] = (a[i][j] * a[k][k] - a[i][k] * a[k][j]) // prev
        prev = a[k][k]
    return sgn * a[-1][-1] if n else 1


def determinant(code: GaussCode) -> int:
    """|Alexander polynomial at -1|: |det| of the coloring matrix with one row and column deleted.

    Arcs run from one under pass to the next; crossing c gives the relation
    2 x(over arc) - x(arc in) - x(arc out) = 0 (Fox colorings).
    """
    code = code.without_kinks()
    n = len(code)
    if n < 2:
        return 1
    under = ~code.over
    arc = (np.cumsum(under) - 1) % n            # arc of passage k: the one begun by the last under pass
    po, pu = code.positions()
    mat = np.zeros((n, n))
    np.add.at(mat, (np.arange(n), arc[po]), 2.0)
    np.add.at(mat, (np.arange(n), arc[pu]), -1.0)            # the arc that starts at this under pass
    np.add.at(mat, (np.arange(n), (arc[pu] - 1) % n), -1.0)  # and the one that ends there
    minor = mat[1:, 1:]
    d = abs(np.linalg.det(minor))
    if abs(d - round(d)) < 1e-6 * max(1.0, d):
        return int(round(d))
    return abs(_int_det(minor.astype(int)))


def vassiliev_v2(code: GaussCode) -> int:
    """Casson invariant (Polyak-Viro): sum of e(a) e(b) over crossing pairs met, from the base
    point, as a under, b over, a over, b under."""
    code = code.without_kinks()
    if len(code) < 2:
        return 0
    po, pu = code.positions()
    s = code.sign
    hit = (pu[:, None] < po[None, :]) & (po[None, :] < po[:, None]) & (po[:, None] < pu[None, :])
    return int((hit * s[:, None] * s[None, :]).sum())


def _chords(code: GaussCode):
    """Each crossing as a chord of the Gauss diagram: its first and second pass, whether the first is over."""
    po, pu = code.positions()
    return np.minimum(po, pu), np.maximum(po, pu), po < pu


def vassiliev_v3(code: GaussCode) -> int:
    """Degree-3 Vassiliev invariant, normalised so that the right trefoil has +1.

    Polyak-Viro (1994): v3 = 1/2 <A> + <B> with the unbased arrow diagrams, read round the
    circle, A = (1o 2o 3u 1u 3o 2u) and B = (1o 2u 3o 1u 2o 3u). Cut at the base point,
    each is a few linear chord patterns, counted with n x n matrix products (O(n^3) flops,
    O(n^2) memory) rather than over all triples.
    """
    code = code.without_kinks()
    n = len(code)
    if n < 3:
        return 0
    a, b, first_over = _chords(code)
    s = code.sign.astype(float)
    so, su = s * first_over, s * ~first_over                 # signs of chords starting over / under
    A, B = a[:, None], b[:, None]
    X = ((A < a) & (a < B) & (B < b)).astype(float)           # X[c, d]: c starts first and crosses d
    N = ((A < a) & (b < B)).astype(float)                     # N[c, d]: d nested inside c
    Dj = (B < a).astype(float)                                # Dj[c, d]: c ends before d starts
    # <A>: one chord crossing two that do not cross; the three ways to cut the circle
    p = (N * np.outer(so, su) * (X.T @ (s[:, None] * X))).sum()
    q = (N * np.outer(so, su) * (X @ (s[:, None] * X.T))).sum()
    r = (Dj * np.outer(su, su) * (X @ (s[:, None] * X))).sum()
    # <B>: three pairwise crossing chords whose passes alternate over/under round the circle
    bsum = (X * np.outer(so, so) * (X @ (su[:, None] * X))).sum() \
        + (X * np.outer(su, su) * (X @ (so[:, None] * X))).sum()
    twice = int(round(p + q + r + 2 * bsum))
    if twice % 2:
        raise ArithmeticError(f"Polyak-Viro sum is odd ({twice}): the Gauss code is not a knot's")
    return twice // 2


@lru_cache(maxsize=None)
def _v3_weights() -> np.ndarray:
    """2 v3 weight of each order of three chords' six passes (labels 2 c + under), any rotation."""
    pa = [(0, 0), (1, 0), (2, 1), (0, 1), (2, 0), (1, 1)]
    pb = [(0, 0), (1, 1), (2, 0), (0, 1), (1, 0), (2, 1)]
    table = np.zeros(6 ** 6, np.int64)
    for pattern, w in ((pa, 1), (pb, 2)):
        seen = set()
        for rot in range(6):
            seq = pattern[rot:] + pattern[:rot]
            for perm in permutations(range(3)):
                seen.add(sum((2 * perm[c] + u) * 6 ** k for k, (c, u) in enumerate(seq)))
        table[list(seen)] += w
    return table


def _v3_by_triples(code: GaussCode) -> int:
    """v3 straight from the definition, over every triple of crossings (a check on vassiliev_v3)."""
    code = code.without_kinks()
    n = len(code)
    if n < 3:
        return 0
    po, pu = code.positions()
    s = code.sign
    i, j, k = np.array([t for t in combinations(range(n), 3)]).T
    pos = np.stack([po[i], pu[i], po[j], pu[j], po[k], pu[k]], axis=1)
    codes = np.argsort(pos, axis=1) @ (6 ** np.arange(6))
    return int((_v3_weights()[codes] * s[i] * s[j] * s[k]).sum()) // 2


_NAMES = {(1, 0, 0): "unknot", (3, 1, 1): "right trefoil", (3, 1, -1): "left trefoil",
          (5, -1, 0): "figure-eight", (9, 2, 0): "square", (9, 2, 2): "granny", (9, 2, -2): "granny",
          (5, 3, 5): "right cinquefoil", (5, 3, -5): "left cinquefoil"}


@dataclass(frozen=True)
class KnotInvariants:
    """Knot invariants of one closed curve; `crossings` counts the projection's crossings."""
    determinant: int
    v2: int
    v3: int
    crossings: int

    @property
    def key(self) -> tuple[int, int, int]:
        return self.determinant, self.v2, self.v3

    @property
    def name(self) -> str:
        """'unknot', 'right trefoil', 'square', 'granny', ... or 'unknown' (by (det, v2, v3))."""
        return _NAMES.get(self.key, "unknown")


def knot_invariants(curve, seed: int = 0) -> KnotInvariants:
    """det, v2, v3 of a curve: closed if first == last, else closed by `close_curve`."""
    code = gauss_code(curve, seed)
    return KnotInvariants(determinant(code), vassiliev_v2(code), vassiliev_v3(code), len(code))


# ----------------------------------------------------------------------------- lace checks
def _shoe(curve: np.ndarray, shoe_index) -> int:
    k = len(curve) // 2 if shoe_index is None else int(shoe_index)
    if not 0 < k < len(curve) - 1:
        raise ConfigError(f"shoe_index = {shoe_index!r}: must lie strictly inside the curve's "
                          f"{len(curve)} points")
    return k


def lace_halves(curve, shoe_index=None) -> tuple[np.ndarray, np.ndarray]:
    """Left and right halves of the whole lace, each from the shoe (connector middle) to its tip."""
    c = _curve(curve, min_points=3)
    k = _shoe(c, shoe_index)
    return c[:k + 1][::-1].copy(), c[k:].copy()


def _segment_distances(p0, p1, q0, q1):
    """Closest distance, and the points, between segments p0p1 and q0q1 (broadcast)."""
    d1, d2, r = p1 - p0, q1 - q0, p0 - q0
    a = np.maximum(np.einsum("...k,...k", d1, d1), 1e-300)
    e = np.maximum(np.einsum("...k,...k", d2, d2), 1e-300)
    b, c, f = np.einsum("...k,...k", d1, d2), np.einsum("...k,...k", d1, r), np.einsum("...k,...k", d2, r)
    den = a * e - b * b
    s = np.where(den > 1e-12 * a * e, np.clip((b * f - c * e) / np.where(den > 0, den, 1), 0, 1), 0.0)
    t = (b * s + f) / e
    s = np.where(t < 0, np.clip(-c / a, 0, 1), np.where(t > 1, np.clip((b - c) / a, 0, 1), s))
    t = np.clip(t, 0, 1)
    x, y = p0 + s[..., None] * d1, q0 + t[..., None] * d2
    return np.linalg.norm(x - y, axis=-1), x, y, s, t


def closest_approach(a, b, ratio: float = 0.5):
    """Where polylines a and b, both starting at the shoe, come closest away from the shoe.

    Only pairs of points closer in space than `ratio` times their distance along the lace
    (through the shoe) count, which leaves out the shared start. Returns (distance,
    midpoint) or None if no pair qualifies.
    """
    a, b = _curve(a, "a"), _curve(b, "b")
    sa = np.r_[0, np.cumsum(np.linalg.norm(np.diff(a, axis=0), axis=1))]
    sb = np.r_[0, np.cumsum(np.linalg.norm(np.diff(b, axis=0), axis=1))]
    dist, x, y, s, t = _segment_distances(a[:-1, None], a[1:, None], b[None, :-1], b[None, 1:])
    along = (sa[:-1, None] + s * np.diff(sa)[:, None]) + (sb[None, :-1] + t * np.diff(sb)[None, :])
    ok = dist < ratio * along
    if not ok.any():
        return None
    k = np.unravel_index(np.argmin(np.where(ok, dist, np.inf)), dist.shape)
    return float(dist[k]), 0.5 * (x[k] + y[k])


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
    unslipped = knot_invariants(cut_at(c, [loops[0].tip, loops[1].tip], k), seed)
    name = unslipped.name
    if name == "square":
        return result("", name, unslipped, loops)
    if name == "granny":
        return result(f"cutting the loops leaves a granny knot (v3 {unslipped.v3:+d}), not a square knot",
                      name, unslipped, loops)
    return result(f"cutting the loops leaves det {unslipped.determinant}, v2 {unslipped.v2}, "
                  f"v3 {unslipped.v3} ({name}), not a square knot", name, unslipped, loops)
