"""Lace keypoints and frames from link poses, the same for every backend.

Arc length is nominal: along a lace it is exact (links are rigid and do not
stretch); across the connector between the two anchors the nominal length
2 * anchor_y is spread evenly over the actual segment, so the 55 keypoints sit
at fixed arc lengths even when an initial condition moves the anchors.
"""
from __future__ import annotations

import math

import numpy as np

from lacectl.errors import ConfigError

N_KEYPOINTS = 55
KEYPOINT_SPACING = 0.05


class LaceGeometry:
    def __init__(self, lace_config):
        self.lengths = np.asarray(lace_config.link_lengths, dtype=float)
        self.cum = np.concatenate([[0.0], np.cumsum(self.lengths)])
        self.lace_length = float(self.cum[-1])
        self.connector_length = 2.0 * lace_config.anchor_y
        self.total_length = 2 * self.lace_length + self.connector_length
        span = (N_KEYPOINTS - 1) * KEYPOINT_SPACING
        if span > self.total_length:
            raise ConfigError(f"scene.lace.link_lengths: two laces of {self.lace_length:.3f} m and the connector's "
                              f"{self.connector_length:.3f} m (2 x scene.lace.anchor_y) are {self.total_length:.3f} m, "
                              f"shorter than the {span:.3f} m the {N_KEYPOINTS} keypoints span ({KEYPOINT_SPACING} m "
                              f"apart); lengthen the links or add some")
        start = 0.5 * (self.total_length - span)
        # whole-lace arc length of each keypoint, measured from the left tip
        self.keypoint_u = start + KEYPOINT_SPACING * np.arange(N_KEYPOINTS)

    def points_at(self, starts: np.ndarray, rots: np.ndarray, s: np.ndarray) -> np.ndarray:
        """Points at arc lengths s (from the anchor) along one lace."""
        s = np.clip(np.asarray(s, dtype=float), 0.0, self.lace_length)
        i = np.clip(np.searchsorted(self.cum, s, side="right") - 1, 0, len(self.lengths) - 1)
        return starts[i] + (s - self.cum[i])[:, None] * rots[i][:, :, 2]

    def keypoints(self, l_starts, l_rots, r_starts, r_rots) -> np.ndarray:
        u = self.keypoint_u
        L, c = self.lace_length, self.connector_length
        out = np.empty((len(u), 3))
        left, right = u < L, u > L + c
        mid = ~(left | right)
        out[left] = self.points_at(l_starts, l_rots, L - u[left])
        out[right] = self.points_at(r_starts, r_rots, u[right] - L - c)
        f = ((u[mid] - L) / c)[:, None]
        out[mid] = (1 - f) * l_starts[0] + f * r_starts[0]
        return out

    def frame_at(self, starts, rots, s: float):
        if not np.isfinite(s) or not 0.0 <= s <= self.lace_length:
            raise ConfigError(f"s = {s!r}: must lie in [0, {self.lace_length:.3f}] m along the lace")
        i = int(min(np.searchsorted(self.cum, s, side="right") - 1, len(self.lengths) - 1))
        return starts[i] + (s - self.cum[i]) * rots[i][:, 2], rots[i].copy()

    def max_gap(self, starts, rots) -> float:
        ends = starts[:-1] + self.lengths[:-1, None] * rots[:-1, :, 2]
        return float(np.max(np.linalg.norm(ends - starts[1:], axis=1))) if len(starts) > 1 else 0.0


def rpy_matrix(rpy) -> np.ndarray:
    """The scene's (and PyBullet's, ROS's, URDF's) fixed-axis roll, pitch, yaw: R = Rz(yaw) Ry(pitch) Rx(roll)."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def _universal(R_parent, direction):
    """Angles (about parent x, then y) pointing a child link's z along `direction`."""
    d = R_parent.T @ direction
    beta = math.asin(max(-1.0, min(1.0, d[0])))
    alpha = math.atan2(-d[1], d[2])
    return alpha, beta, _child_frame(R_parent, alpha, beta)


def _child_frame(R_parent, alpha, beta):
    """The child link's frame after a universal joint at angles alpha (about parent x), then beta (about y)."""
    ca, sa, cb, sb = math.cos(alpha), math.sin(alpha), math.cos(beta), math.sin(beta)
    Rx = np.array([[1, 0, 0], [0, ca, -sa], [0, sa, ca]])
    Ry = np.array([[cb, 0, sb], [0, 1, 0], [-sb, 0, cb]])
    return R_parent @ Rx @ Ry


def hanging_angles(R_anchor, n_links):
    """Joint angles hanging a lace straight down from its anchor link's outer end,
    the bend shared by the first two joints (each within the +-1 rad limits)."""
    down = np.array([0.0, 0.0, -1.0])
    mid = R_anchor[:, 2] + down
    angles, R = [], R_anchor
    for i, target in enumerate([mid / np.linalg.norm(mid), down] + [down] * (n_links - 3)):
        if i >= n_links - 1:
            break
        a, b, R = _universal(R, target)
        angles += [a, b]
    return angles


def angles_towards(R_anchor, directions, bounds):
    """Joint angles pointing each link after the anchor along `directions` ((n - 1, 3), world frame), link by
    link from the anchor, each angle held within +-bounds (2 (n - 1),: the joint limit, or the rest's own angle
    where a soft limit let it rest past that); a link the bounds keep from its direction is aimed from where
    they put it. With the directions of the nominal rest this places a perturbed lace in the rest's shape,
    hanging from its moved anchor; from the nominal anchor it gives the rest's own angles, to rounding."""
    angles, R = [], R_anchor
    for i, direction in enumerate(directions):
        a, b, child = _universal(R, direction)
        ba, bb = bounds[2 * i], bounds[2 * i + 1]
        if abs(a) > ba or abs(b) > bb:
            a, b = min(max(a, -ba), ba), min(max(b, -bb), bb)
            child = _child_frame(R, a, b)
        angles += [a, b]
        R = child
    return angles


def joint_angles(rots: np.ndarray) -> np.ndarray:
    """Universal-joint angles (n - 1, 2) between consecutive link frames (n, 3, 3): about
    the parent's x, then y, the inverse of the kinematics above. Any backend's lace links
    give them, so joint-limit violations can be compared across engines."""
    rel = np.einsum("nji,njk->nik", rots[:-1], rots[1:])       # R_parent^T R_child = Rx(a) Ry(b)
    return np.stack([np.arctan2(rel[:, 2, 1], rel[:, 1, 1]),
                     np.arcsin(np.clip(rel[:, 0, 2], -1.0, 1.0))], axis=1)
