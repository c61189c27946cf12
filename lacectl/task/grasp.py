"""Which lace point each gripper pinches (issue 27: a bow needs real grasps, not hooks).

A gripper holds a lace where the lace's centre line crosses the fingers' mid-plane (the gripper's local z = 0,
half-way through the fingers' height) between the fingers' inner faces: across the gap no further than half the
width plus `slack`, along the fingers between the palm and the finger tips, the fingers closed to no more than the
lace's diameter plus `slack` and touching that lace. A lace that hangs over the fingers (the hook the first throw
uses) crosses no such window and is not held. `Hold.s` is the arc length from the lace's anchor, so a pinch that
slips along the lace shows as a change of `s` from one move to the next.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lacectl.sim.inputs import ARMS


@dataclass(frozen=True)
class Hold:
    """A lace pinched by a gripper: which lace, where along it (m from its anchor) and where in the gripper's
    window (m, gripper frame: x across the gap from its middle, y along the fingers from the body's centre)."""
    lace: str
    s: float
    x: float
    y: float


def lace_crossings(points: np.ndarray, rotations: np.ndarray, lengths, origin, rotation) -> list:
    """Where a lace (lace_links' start points (n, 3) and rotations (n, 3, 3), link lengths (n,)) crosses the plane
    z = 0 of the frame (origin (3,), rotation (3, 3) whose columns are its axes): (arc length, local point (3,))
    per crossing, anchor to tip."""
    lengths = np.asarray(lengths, dtype=float)
    starts = (np.asarray(points) - origin) @ rotation
    ends = starts + (np.asarray(rotations)[:, :, 2] * lengths[:, None]) @ rotation
    arc = np.concatenate([[0.0], np.cumsum(lengths)[:-1]])
    za, zb = starts[:, 2], ends[:, 2]
    out = []
    for i in np.flatnonzero((za <= 0) != (zb <= 0)):
        t = za[i] / (za[i] - zb[i])
        out.append((float(arc[i] + t * lengths[i]), starts[i] + t * (ends[i] - starts[i])))
    return out


def holds(system, slack: float = 0.004) -> list[list[Hold]]:
    """Per gripper (left, right) the laces it pinches now, each a Hold (a lace crossing the window twice, as a
    loop through the fingers would, gives two)."""
    g, lace = system.scene.gripper, system.scene.lace
    pos, rot, widths, _ = system.gripper_state()
    touching = system.gripper_lace_contacts()
    palm, tip = g.body_size[1] / 2, g.body_size[1] / 2 + g.finger_size[1]
    out = []
    for k in range(2):
        held = []
        if widths[k] <= 2 * lace.radius + slack:
            for j, name in enumerate(ARMS):
                if not touching[k, j]:
                    continue
                P, R = system.lace_links(name)
                for s, p in lace_crossings(P, R, lace.link_lengths, pos[k], rot[k]):
                    if abs(p[0]) <= widths[k] / 2 + slack and palm - slack <= p[1] <= tip + slack:
                        held.append(Hold(name, s, float(p[0]), float(p[1])))
        out.append(held)
    return out
