"""Knot invariants for lacectl.task.knots: a closed curve's Gauss code in a seeded generic projection, and from
it the determinant and the Vassiliev invariants v2 and v3 (Polyak-Viro Gauss-diagram formulas); docs/knots.md.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from itertools import combinations, permutations

import numpy as np

from lacectl.errors import ConfigError

from lacectl.task.curves import _scale, close_curve

_TOL = 1e-8          # relative tolerance for a degenerate projection (and sine of a parallel pair)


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

