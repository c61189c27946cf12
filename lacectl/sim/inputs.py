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


def _real_array(value, shapes: tuple, what: str, error) -> np.ndarray:
    """`value` as a float array of one of `shapes` (the first is kept), finite and real, or `error`."""
    try:
        complex_entries = np.iscomplexobj(value)          # raises too for a ragged list
        a = None if complex_entries else np.asarray(value, dtype=float)
    except (TypeError, ValueError) as e:
        raise error(f"{what}: not an array of numbers ({e})") from None
    if complex_entries:
        raise error(f"{what}: complex entries {np.asarray(value).tolist()}; expected real numbers")
    if a.shape not in shapes:
        raise error(f"{what}: expected shape {' or '.join(map(str, shapes))}, got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise error(f"{what}: non-finite entries {a.tolist()}")
    return a.reshape(shapes[0])


@dataclass(frozen=True)
class Move:
    """Per arm (dx, dy, dz, dw): `array` has shape (2, 4), rows left and right."""
    array: np.ndarray
    name: str = ""

    def __post_init__(self):
        a = _real_array(self.array, ((2, 4), (8,)), f"move {self.name!r}", MoveError)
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
        a = _real_array(self.offsets, ((2, 6),), f"initial condition {self.label!r}", ConfigError)
        a.setflags(write=False)
        object.__setattr__(self, "offsets", a)

    @classmethod
    def nominal(cls) -> "InitialCondition":
        return cls(np.zeros((2, 6)), "nominal")
