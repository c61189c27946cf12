"""What an episode keeps, record by record: per move a MoveRecord, per instant LacePoses.

Plain data, below both the Trajectory that holds them (lacectl.run.trajectory) and its file
(lacectl.run.trajectory_file), which builds its per-move members from MoveRecord's fields.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


def _number(kind: type, shape: tuple = (), member: str | None = None):
    """A MoveRecord field kept in the file as an array member (named `member`, default the field's name): `kind`
    (bool, int or float) of `shape` per move."""
    return field(metadata={"kind": kind, "shape": shape, "member": member})


@dataclass(kw_only=True)
class MoveRecord:
    """One move of an episode: the move, what the policy returned with it, and what happened during it.

    The fields with `kind` metadata are the file's per-move array members; `name` and `policy_info` go to its
    JSON header (lacectl.run.trajectory_file)."""
    move: np.ndarray = _number(float, (8,), "moves")   # the move's numbers (Move.vector)
    name: str                                   # the Move's name ('' for bare numbers)
    policy_info: object                         # the info the policy's act returned with the move (None: none)
    settled: bool = _number(bool)               # the grippers settled before the move's time limit
    # the peaks during the move, named as in MoveResult (the file's members keep their names of version 1)
    max_contacts: int = _number(int, member="contacts")                 # most contacts
    max_grip_force: float = _number(float, member="grip_force")         # N: largest gripper-lace normal force
    max_joint_excess: float = _number(float, member="joint_excess")     # rad: furthest past the joint limit
    sim_time: float = _number(float)            # sim seconds the move took (and a stage's hold after it)
    wall_time: float = _number(float)           # wall seconds the move took


@dataclass
class LacePoses:
    """Where everything that moves is at one instant, to redraw it: per lace (left, right) each link's start
    point and rotation (z along the lace, anchor to tip), and per gripper its position, rotation and width."""
    time: float
    link_starts: np.ndarray       # (2, n_links, 3)
    link_rotations: np.ndarray    # (2, n_links, 3, 3)
    gripper_positions: np.ndarray  # (2, 3)
    gripper_rotations: np.ndarray  # (2, 3, 3)
    widths: np.ndarray            # (2,)
    move: int = 0                 # moves done when taken (during move t, and before it: t)

    @classmethod
    def of(cls, system, move: int = 0) -> "LacePoses":
        (ls, lr), (rs, rr) = system.lace_links("left"), system.lace_links("right")
        pos, rot, widths, _ = system.gripper_state()
        return cls(float(system.sim_time()), np.array([ls, rs], dtype=float), np.array([lr, rr], dtype=float),
                   np.array(pos, dtype=float), np.array(rot, dtype=float), np.array(widths, dtype=float), move)
