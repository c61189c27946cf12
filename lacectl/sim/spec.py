"""The observation y and the action u as flat vectors: their sizes, slices and entry names, in one place.

y (183,): the 55 lace keypoints (left tip -> shoe -> right tip) as x, y, z, then per gripper
(left, right) its position (3) and the first two columns of its rotation matrix (6).
u (8,): per arm (left, right) the move's dx, dy, dz and dw, in metres.
The Gymnasium env, the AIS dataset and model, and the MPC all read their sizes from here.
"""
from __future__ import annotations

import numpy as np

from lacectl.sim.lace_geometry import N_KEYPOINTS

ARMS = ("left", "right")
MOVE_FIELDS = ("dx", "dy", "dz", "dw")
GRIPPER_FIELDS = ("x", "y", "z", "r00", "r10", "r20", "r01", "r11", "r21")

KEYPOINTS = slice(0, 3 * N_KEYPOINTS)                      # 0:165
GRIPPER = tuple(slice(KEYPOINTS.stop + 9 * a, KEYPOINTS.stop + 9 * (a + 1)) for a in range(2))
GRIPPER_POSITION = tuple(slice(g.start, g.start + 3) for g in GRIPPER)       # 165:168, 174:177
GRIPPER_ROTATION = tuple(slice(g.start + 3, g.stop) for g in GRIPPER)        # 168:174, 177:183
OBS_DIM = GRIPPER[-1].stop                                 # 183
ACT_DIM = len(ARMS) * len(MOVE_FIELDS)                     # 8

# every entry of y that is a position (keypoints and gripper positions), e.g. to translate a scene
POSITION_ENTRIES = np.r_[KEYPOINTS, GRIPPER_POSITION[0], GRIPPER_POSITION[1]]

OBS_NAMES = ([f"keypoint{k:02d}.{c}" for k in range(N_KEYPOINTS) for c in "xyz"]
             + [f"{arm}_gripper.{f}" for arm in ARMS for f in GRIPPER_FIELDS])
ACT_NAMES = [f"{arm}.{f}" for arm in ARMS for f in MOVE_FIELDS]
