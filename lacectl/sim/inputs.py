"""What a ShoeSystem consumes: moves and initial conditions.

A Move is one motion primitive as the grippers execute it: per arm (left,
right), a displacement (dx, dy, dz) of the gripper's commanded position and a
change dw of its width, all in metres (thesis 3.2). An InitialCondition is the
thesis's perturbation of each lace's anchor (section 3.4; sampling and the
shipped condition sets are the task's, in lacectl.task.conditions).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from lacectl.errors import ConfigError, MoveError

ARMS = ("left", "right")
MAX_DISPLACEMENT = 0.5  # m per axis and move: larger is surely a typo
MAX_WIDTH_CHANGE = 0.2  # m per move


@dataclass(frozen=True)
class Move:
    """Per arm (dx, dy, dz, dw): `array` has shape (2, 4), rows left and right."""
    array: np.ndarray
    name: str = ""

    def __post_init__(self):
        a = np.asarray(self.array, dtype=float)
        if a.shape == (8,):
            a = a.reshape(2, 4)
        if a.shape != (2, 4):
            raise MoveError(f"move {self.name!r}: expected shape (2, 4) or (8,), got {np.shape(self.array)}")
        if not np.all(np.isfinite(a)):
            raise MoveError(f"move {self.name!r}: non-finite entries {a.tolist()}")
        bad = np.abs(a[:, :3]) > MAX_DISPLACEMENT
        if bad.any():
            arm, axis = np.argwhere(bad)[0]
            raise MoveError(f"move {self.name!r}: {ARMS[arm]} d{'xyz'[axis]} = {a[arm, axis]} "
                            f"exceeds +-{MAX_DISPLACEMENT} m")
        bad = np.abs(a[:, 3]) > MAX_WIDTH_CHANGE
        if bad.any():
            arm = int(np.argmax(bad))
            raise MoveError(f"move {self.name!r}: {ARMS[arm]} dw = {a[arm, 3]} exceeds +-{MAX_WIDTH_CHANGE} m")
        a.setflags(write=False)
        object.__setattr__(self, "array", a)

    @classmethod
    def from_arms(cls, left: Sequence[float], right: Sequence[float], name: str = "") -> "Move":
        return cls(np.array([list(left), list(right)], dtype=float), name)

    @property
    def vector(self) -> np.ndarray:
        return self.array.reshape(8).copy()

    def __eq__(self, other):
        return isinstance(other, Move) and np.array_equal(self.array, other.array)

    def __hash__(self):
        return hash(self.array.tobytes())


@dataclass(frozen=True)
class InitialCondition:
    """`offsets` (2, 6): per lace (left, right) dx, dy, dz [m] and roll, pitch, yaw [rad]."""
    offsets: np.ndarray
    label: str = ""

    def __post_init__(self):
        a = np.asarray(self.offsets, dtype=float)
        if a.shape != (2, 6):
            raise ConfigError(f"initial condition {self.label!r}: expected shape (2, 6), got {a.shape}")
        if not np.all(np.isfinite(a)):
            raise ConfigError(f"initial condition {self.label!r}: non-finite offsets {a.tolist()}")
        a.setflags(write=False)
        object.__setattr__(self, "offsets", a)

    @classmethod
    def nominal(cls) -> "InitialCondition":
        return cls(np.zeros((2, 6)), "nominal")
