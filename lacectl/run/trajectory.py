"""Trajectory: one episode as data, per move one MoveRecord; saved and loaded as one file (the format is
lacectl.run.trajectory_file's)."""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from lacectl.run.trajectory_file import load_trajectory, save_trajectory


def _per_move(name: str, what: str) -> property:
    return property(lambda self: [getattr(r, name) for r in self.records],
                    doc=f"Per move, {what} (MoveRecord.{name}), as a new list.")


@dataclass
class Trajectory:
    """One episode: the observations, per move its MoveRecord (the move and what happened), and the verdicts.

    The per-move lists the code reads (`moves`, `max_grip_force`, ...) are read-only views over `records`."""
    observations: list = field(default_factory=list)   # Observation, T + 1 of them
    records: list = field(default_factory=list)        # MoveRecord, T of them
    success: dict = field(default_factory=dict)        # {stage: bool}
    failures: list = field(default_factory=list)       # every failure, in order
    costs: np.ndarray | None = None                    # demonstration cost per observation
    links: list = field(default_factory=list)          # per observation, both laces' links (see LacePoses)
    frames: list = field(default_factory=list)         # LacePoses every `pose_every` sim seconds, if asked
    meta: dict = field(default_factory=dict)           # backend, scene, stage ends, initial condition

    moves = _per_move("move", "the move's (8,) numbers")
    move_names = _per_move("name", "the Move's name ('' for bare numbers)")
    policy_info = _per_move("policy_info", "the info the policy's act returned with the move (None: none)")
    settled = _per_move("settled", "whether the grippers settled")
    max_contacts = _per_move("max_contacts", "the most contacts during it")
    max_grip_force = _per_move("max_grip_force", "N: the largest gripper-lace normal force during it")
    max_joint_excess = _per_move("max_joint_excess", "rad: the furthest past the joint limit during it")
    sim_time = _per_move("sim_time", "the sim seconds it took")
    wall_time = _per_move("wall_time", "the wall seconds it took")

    def save(self, path) -> Path:
        """Write the episode as one .npz file (arrays plus a JSON header, no pickles; '.npz' is added where
        `path` lacks it); returns the path written. Trajectory.load reads it back."""
        return save_trajectory(self, path)

    @classmethod
    def load(cls, path) -> "Trajectory":
        """A Trajectory from a file Trajectory.save wrote; a bad, truncated or foreign file, or one from a newer
        format version, is a FileFormatError naming the file and what is wrong."""
        return cls(**load_trajectory(path))

    @property
    def failure(self) -> str:
        """Every failure of the episode, '; '-separated ('' if none)."""
        return "; ".join(self.failures)

    @property
    def y(self) -> np.ndarray:
        return np.stack([o.y for o in self.observations])

    @property
    def succeeded(self) -> bool:
        return bool(self.success) and all(self.success.values()) and not self.failures
