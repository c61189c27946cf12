"""The ShoeSystem interface every physics backend implements.

A backend supplies the raw state (lace link poses, gripper poses, contacts)
and the physics; this base class turns it into the observation y in R^183,
lace frames for closed-loop primitives, and the divergence checks, so every
backend reports them the same way.
"""
from __future__ import annotations

import abc
import math
from dataclasses import dataclass, field

import numpy as np

from .lace_geometry import LaceGeometry, joint_angles
from .primitives import Move
from .scene import SceneConfig

LACES = ("left", "right")


@dataclass(frozen=True)
class Frame:
    """A pose in the world: position (3,) and rotation matrix (3, 3)."""
    position: np.ndarray
    rotation: np.ndarray


@dataclass
class Observation:
    """What the simulator shows after a move.

    y: (183,) = 55 lace keypoints x 3, then per gripper position (3) and the
    first two columns of its rotation matrix (6), left then right.
    """
    keypoints: np.ndarray           # (55, 3), left tip -> shoe -> right tip
    gripper_positions: np.ndarray   # (2, 3)
    gripper_rotations: np.ndarray   # (2, 3, 3)
    widths: np.ndarray              # (2,)
    targets: np.ndarray             # (2, 4): commanded position and width per arm
    contacts: int
    time: float

    @property
    def y(self) -> np.ndarray:
        grip = [np.concatenate([p, r[:, 0], r[:, 1]])
                for p, r in zip(self.gripper_positions, self.gripper_rotations)]
        return np.concatenate([self.keypoints.reshape(-1), *grip])


@dataclass
class MoveResult:
    """How a move ended: settled, timed out (grippers still moving) or diverged."""
    settled: bool
    diverged: bool
    reason: str
    duration: float        # sim seconds the move took
    max_contacts: int
    wall_time: float = 0.0

    @property
    def timed_out(self) -> bool:
        return not self.settled and not self.diverged


@dataclass(frozen=True)
class SystemInfo:
    """What a backend is and can do, as data."""
    backend: str
    version: str
    timestep: float
    can_render: bool = True
    extras: dict = field(default_factory=dict)


# the camera both backends' render() start from: the shoe, both laces and both grippers in view
DEFAULT_CAMERA = {"target": [0.0, 0.0, 0.2], "distance": 1.45, "yaw": 60.0, "pitch": -15.0}


def _max_angle(rots) -> float:
    return float(np.abs(joint_angles(rots)).max())


class ShoeSystem(abc.ABC):
    """A shoe scene; reset() returns it to an initial condition, bitwise as a freshly built system would be."""

    def __init__(self, scene: SceneConfig):
        self.scene = scene
        self.geometry = LaceGeometry(scene.lace)

    # --- what a backend implements ---------------------------------------------
    @property
    @abc.abstractmethod
    def info(self) -> SystemInfo: ...

    @abc.abstractmethod
    def reset(self, ic=None) -> Observation:
        """Restore the built scene, apply initial condition `ic` (None: nominal), settle."""

    @abc.abstractmethod
    def move(self, move: Move, callback=None) -> MoveResult:
        """Run one motion primitive until both grippers settle or the time limit.

        `callback(system)`, if given, is called at every setpoint update (for rendering).
        """

    @abc.abstractmethod
    def lace_links(self, lace: str) -> tuple[np.ndarray, np.ndarray]:
        """Per link, anchor to tip: start points (n, 3) and rotations (n, 3, 3), z along the lace."""

    @abc.abstractmethod
    def gripper_state(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Positions (2, 3), rotations (2, 3, 3), widths (2,), commanded targets (2, 4)."""

    @abc.abstractmethod
    def contacts(self) -> int: ...

    @abc.abstractmethod
    def gripper_lace_contacts(self) -> np.ndarray:
        """(2, 2) bool: [gripper, lace] touching, grippers and laces left then right."""

    @abc.abstractmethod
    def penetration(self) -> float:
        """The deepest interpenetration of any contact now, in metres (0 without contacts)."""

    @abc.abstractmethod
    def sim_time(self) -> float: ...

    @abc.abstractmethod
    def save_state(self): ...

    @abc.abstractmethod
    def restore_state(self, state) -> None: ...

    @abc.abstractmethod
    def render(self, width: int = 640, height: int = 480) -> np.ndarray:
        """An RGB image (height, width, 3) uint8 of the shoe, both laces and both grippers."""

    def close(self) -> None:
        pass

    # --- shared by every backend ---------------------------------------------------
    def observe(self) -> Observation:
        left, right = self.lace_links("left"), self.lace_links("right")
        pos, rot, widths, targets = self.gripper_state()
        return Observation(
            keypoints=self.geometry.keypoints(left[0], left[1], right[0], right[1]),
            gripper_positions=pos, gripper_rotations=rot, widths=widths, targets=targets,
            contacts=self.contacts(), time=self.sim_time())

    def point_on_lace(self, lace: str, s: float) -> Frame:
        """The frame `s` metres along `lace` ('left' or 'right') from its anchor at the shoe."""
        if lace not in LACES:
            raise ValueError(f"lace = {lace!r}: expected one of {LACES}")
        starts, rots = self.lace_links(lace)
        p, r = self.geometry.frame_at(starts, rots, s)
        return Frame(p, r)

    def joint_bend(self, lace: str) -> float:
        """The largest universal-joint angle along `lace` (rad), from its link frames."""
        return _max_angle(self.lace_links(lace)[1])

    def lace_defect(self) -> str:
        """'' if the laces are sound, else why not (NaN, a torn link, a joint far past its limit:
        the solver has lost the lace, as PyBullet does with too few iterations or too long a step)."""
        sim, limit = self.scene.sim, self.scene.lace.joint_limit
        for lace in LACES:
            starts, rots = self.lace_links(lace)
            if not (np.all(np.isfinite(starts)) and np.all(np.isfinite(rots))):
                return f"{lace} lace state is not finite"
            gap = self.geometry.max_gap(starts, rots)
            if gap > sim.max_link_gap:
                return f"{lace} lace torn: links {gap:.3f} m apart"
            bend = _max_angle(rots)
            if limit < math.pi and bend > limit + sim.max_joint_excess:
                return f"{lace} lace broke its joint limit: a joint at {bend:.2f} rad, limit {limit} rad"
        return ""

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
