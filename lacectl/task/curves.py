"""Curve geometry for lacectl.task.knots: polylines checked and built (the whole lace, its halves), the exact
Gauss linking and writhe integrals, the closure of an open curve, and where two laces come closest.

Everything works on plain ``(n, 3)`` numpy arrays; docs/knots.md has the conventions.
"""
from __future__ import annotations

import math

import numpy as np

from lacectl.errors import ConfigError

_FAR = 10.0          # closure sphere radius, in curve radii
_EPS = 1e-9          # relative tolerance for a closed curve's first == last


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



# ----------------------------------------------------------------------------- the two laces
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

