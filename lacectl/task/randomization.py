"""Per-episode randomization of the physics, the shoe and what the policy sees (domain randomization).

A real robot meets neither simulator's physics nor one shoe, and sees the lace through a camera. A
`Randomization` states a range for each of those, and `draw(seed)` picks one episode's `Variation` from them,
uniformly: the friction of the shoe, the lace and the fingers and the lace's link mass and joint damping,
each scaled by a factor in [1 - r, 1 + r]; the shoe moved up or down by up to `shoe_height` metres (its lace
anchors with it), its radius scaled (its top held where it was) and the anchors' spacing changed by up to
`anchor_spacing` metres each; and the camera's estimate of the lace keypoints, off by Gaussian noise of
`keypoint_noise` metres per axis, each keypoint missing with probability up to `keypoint_drop` (a missing one
is filled in from its visible neighbours, as a tracker would; lacectl.run.perception). Every range is 0 by
default: no randomization. The shipped ranges are data (lacectl/data/randomization/<name>.yaml).

A draw uses every range's random number whether or not the range is 0, so the same seed gives the same
episode under every randomization that shares its nonzero ranges.
"""
from __future__ import annotations

import dataclasses
import hashlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from lacectl.errors import ConfigError, FileFormatError
from lacectl.files import read_yaml, shipped, shipped_names
from lacectl.sim.scene import SceneConfig, number, read_fields

_SCALE = {"lo": 0.0, "hi": 0.9, "doc": "relative: a factor drawn in [1 - r, 1 + r]"}


@dataclass(frozen=True)
class Randomization:
    """The ranges an episode's physics, shoe and perception are drawn from (see the module docstring)."""
    friction: float = number(0.0, **_SCALE)
    link_mass: float = number(0.0, **_SCALE)
    joint_damping: float = number(0.0, **_SCALE)
    shoe_height: float = number(0.0, 0.0, 0.05, doc="m, either way")
    shoe_radius: float = number(0.0, 0.0, 0.5, doc="relative")
    anchor_spacing: float = number(0.0, 0.0, 0.02, doc="m, each anchor's distance from the shoe's middle")
    keypoint_noise: float = number(0.0, 0.0, 0.05, doc="m, standard deviation per axis")
    keypoint_drop: float = number(0.0, 0.0, 0.5, doc="probability a keypoint is missing")
    name: str = ""

    @classmethod
    def load(cls, name_or_path) -> "Randomization":
        """A shipped randomization by name ('default', 'physics', 'perception') or a YAML file of ranges."""
        path = _shipped_path(name_or_path)
        if path is None:
            path = Path(name_or_path)
            if not path.is_file():
                raise FileFormatError(f"randomization {name_or_path!r}: no such file or shipped randomization; "
                                      f"shipped: {shipped_randomizations()}")
        data = read_yaml(path, "randomization")
        data.pop("about", None)
        data.setdefault("name", path.stem)
        try:
            return read_fields(cls, data, "randomization")
        except ConfigError as e:
            raise ConfigError(f"randomization {path}: {e}") from e

    @classmethod
    def resolve(cls, value) -> "Randomization | None":
        """None (no randomization), a Randomization, or what `load` takes."""
        if value is None or isinstance(value, Randomization):
            return value
        if isinstance(value, (str, Path)):
            return cls.load(value)
        raise ConfigError(f"randomization = {value!r}: expected None, a Randomization, a shipped name or a file")

    @property
    def ranges(self) -> dict:
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self) if f.name != "name"}

    def draw(self, seed) -> "Variation":
        """One episode's variation, from `seed` (an int or a sequence of ints, as numpy's SeedSequence)."""
        rng = np.random.default_rng(seed)
        u = rng.uniform(-1.0, 1.0, size=8)
        drop = rng.uniform(0.0, 1.0)
        return Variation(shoe_friction=1 + self.friction * u[0], lace_friction=1 + self.friction * u[1],
                         gripper_friction=1 + self.friction * u[2], link_mass=1 + self.link_mass * u[3],
                         joint_damping=1 + self.joint_damping * u[4], shoe_dz=self.shoe_height * u[5],
                         shoe_radius=1 + self.shoe_radius * u[6], anchor_dy=self.anchor_spacing * u[7],
                         keypoint_noise=self.keypoint_noise, keypoint_drop=self.keypoint_drop * drop,
                         seed=int(rng.integers(2 ** 62)))

    def check(self, scene: SceneConfig) -> None:
        """A ConfigError where a draw at the ranges' ends gives a scene `scene` cannot be (e.g. anchors so close
        that the keypoints no longer fit), naming this randomization."""
        for sign in (-1.0, 1.0):
            v = Variation(*(1 + sign * r for r in (self.friction,) * 3 + (self.link_mass, self.joint_damping)),
                          shoe_dz=sign * self.shoe_height, shoe_radius=1 + sign * self.shoe_radius,
                          anchor_dy=sign * self.anchor_spacing)
            try:
                v.scene(scene)
            except ConfigError as e:
                raise ConfigError(f"randomization {self.name or self.ranges}: at the ends of its ranges the "
                                  f"scene is invalid: {e}") from None


@dataclass(frozen=True)
class Variation:
    """One episode's draw: factors on the scene's friction, mass and damping, the shoe's offsets, and the
    camera's noise, drop rate and seed. The default is no variation at all."""
    shoe_friction: float = 1.0
    lace_friction: float = 1.0
    gripper_friction: float = 1.0
    link_mass: float = 1.0
    joint_damping: float = 1.0
    shoe_dz: float = 0.0
    shoe_radius: float = 1.0
    anchor_dy: float = 0.0
    keypoint_noise: float = 0.0
    keypoint_drop: float = 0.0
    seed: int = 0

    def __post_init__(self):
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if isinstance(v, bool) or not isinstance(v, (int, float, np.number)) or not np.isfinite(v):
                raise ConfigError(f"variation {f.name} = {v!r}: expected a finite number")
            object.__setattr__(self, f.name, int(v) if f.name == "seed" else float(v))

    @property
    def physics(self) -> tuple:
        """What the simulator is built from (the rest is what the policy sees)."""
        return dataclasses.astuple(self)[:8]

    @property
    def changes_physics(self) -> bool:
        return self.physics != Variation().physics

    @property
    def changes_perception(self) -> bool:
        return self.keypoint_noise > 0 or self.keypoint_drop > 0

    @property
    def key(self) -> str:
        """A digest of the whole draw: episodes with the same key run identically."""
        return hashlib.sha256(repr(dataclasses.astuple(self)).encode()).hexdigest()[:16]

    def scene(self, base: SceneConfig) -> SceneConfig:
        """`base` with this draw's physics and shoe; a ConfigError where that scene is invalid."""
        if not self.changes_physics:
            return base
        d = base.to_dict()
        shoe, lace, grip = d["shoe"], d["lace"], d["gripper"]
        top = shoe["center"][2] + shoe["radius"]
        shoe["friction"] *= self.shoe_friction
        lace["friction"] *= self.lace_friction
        grip["friction"] *= self.gripper_friction
        lace["link_mass"] *= self.link_mass
        lace["joint_damping"] *= self.joint_damping
        shoe["radius"] *= self.shoe_radius
        shoe["center"][2] = top + self.shoe_dz - shoe["radius"]
        lace["anchor_z"] += self.shoe_dz
        lace["anchor_y"] += self.anchor_dy
        return SceneConfig.from_dict(d)

    def summary(self) -> dict:
        """The draw as plain numbers, for a results file."""
        return {k: (int(v) if k == "seed" else round(float(v), 6)) for k, v in dataclasses.asdict(self).items()}


def variations(randomization: Randomization | None, seed: int, n: int, stream: int = 0) -> list:
    """n episodes' draws (None each without a randomization): episode i's from (seed, stream, i)."""
    if randomization is None:
        return [None] * n
    return [randomization.draw([int(seed), int(stream), i]) for i in range(n)]


def _shipped_path(name) -> Path | None:
    if not isinstance(name, str) or name not in shipped_randomizations():
        return None
    return shipped("randomization", name)


def shipped_randomizations() -> list[str]:
    return shipped_names("randomization")
