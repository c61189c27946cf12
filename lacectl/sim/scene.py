"""Scene parameters as typed dataclasses, with YAML in and out and validation.

Defaults follow the thesis's original Drake simulator (see
docs/scene-model.md for each deviation and why). Every field carries its valid
range in its metadata; `validate` walks the tree and names the bad field.
"""
from __future__ import annotations

import dataclasses
import math
import typing
from dataclasses import dataclass, field
from pathlib import Path

from lacectl.errors import ConfigError
from lacectl.files import read_yaml, yaml_text
from lacectl.sim.lace_geometry import LaceGeometry



# Ranges. Every numeric setting has both ends, so that no value the scene accepts hangs a run or runs away
# (issue 31). Each is wide enough for every shipped scene and stored result, and the reason is stated once here:
MIN_TIMESTEP = 1e-4     # s: a fifth of the thesis's 0.5 ms, the finest any scene uses; an 8 s move is then 80 000 steps
MAX_TIMESTEP = 0.01     # s: the bound it always had, twice the 5 ms control update the step must divide
MAX_DURATION = 60.0     # s of sim time a move, a settle or the rest settle may last: 7.5 x the 8 s move limit
MAX_LINKS_PER_LACE = 128    # twice the 60 links studied (benchmarks/backend_study.py) and PyBullet's 64; on Drake, the
#                             slowest, 128 links build in 3 s and step at 42 ms (an 8 s move: 6 minutes, measured)
REACH = 5.0             # m: every length and position; the scene is about a metre across, further is a typo
MAX_FRICTION = 10.0     # a friction coefficient: rubber on rubber is about 1-2
MAX_MASS = 100.0        # kg: the gripper body is 1 kg, a lace link 20 g
# a gain or a force limit bounds none of the work: an unstable PID diverges and is reported as such (tests drive it
# there with kp 1e10 and a force limit of 1e14); these only keep the arithmetic finite
MAX_GAIN = 1e12
MAX_FORCE = 1e15        # N (and N m): the defaults are 1e4 N and 100 N m


def _num(default, lo=None, hi=None, lo_open=False, doc=""):
    return field(default=default, metadata={"lo": lo, "hi": hi, "lo_open": lo_open, "doc": doc})


def _vec(default, n, lo=None, hi=None, lo_open=False, doc="", max_n=None, count="numbers"):
    """A tuple of `n` numbers (None: 1 to `max_n` of them, `count` saying what they are) each in [lo, hi]."""
    return field(default_factory=lambda: tuple(default),
                 metadata={"n": n, "max_n": max_n, "count": count, "lo": lo, "hi": hi, "lo_open": lo_open, "doc": doc})


_LENGTH = {"lo": 0, "hi": REACH, "lo_open": True}       # a size: positive, within reach
_POSITION = {"lo": -REACH, "hi": REACH}
_ANGLE = {"lo": -2 * math.pi, "hi": 2 * math.pi, "doc": "rad, a turn either way"}
_FRICTION = {"lo": 0, "hi": MAX_FRICTION}
_MASS = {"lo": 0, "hi": MAX_MASS, "lo_open": True}
_GAIN = {"lo": 0, "hi": MAX_GAIN}
_FORCE = {"lo": 0, "hi": MAX_FORCE, "lo_open": True}
_DURATION = {"lo": 0, "hi": MAX_DURATION}


@dataclass
class ShoeConfig:
    """The shoe: a cylinder along world x, welded to the world."""
    radius: float = _num(0.09, **_LENGTH)
    length: float = _num(0.5, **_LENGTH)
    center: tuple = _vec((0.0, 0.0, 0.5), 3, **_POSITION)
    friction: float = _num(0.3, **_FRICTION)


@dataclass
class LaceConfig:
    """Each lace: a chain of capsules joined by two revolute joints (no twist, no stretch).

    The first link is welded to the shoe top and runs horizontally outwards from
    the anchor at (0, +-anchor_y, anchor_z); the rest hang from it.
    """
    link_lengths: tuple = _vec([0.05] * 12 + [0.10] * 7, None, **_LENGTH, max_n=MAX_LINKS_PER_LACE,
                              count="links per lace")
    radius: float = _num(0.01, **_LENGTH)
    link_mass: float = _num(0.02, **_MASS)
    joint_damping: float = _num(0.001, 0, MAX_GAIN, doc="N m s/rad")
    joint_limit: float = _num(1.0, 0, math.pi, lo_open=True, doc="rad, symmetric")
    friction: float = _num(0.5, **_FRICTION)
    anchor_y: float = _num(0.06, 0, REACH)
    anchor_z: float = _num(0.6, **_POSITION)

    @property
    def length(self) -> float:
        return float(sum(self.link_lengths))


@dataclass
class ConnectorConfig:
    """The thin cylinder along y joining the two anchors, so the laces read as one."""
    radius: float = _num(0.01, **_LENGTH)
    friction: float = _num(0.0, **_FRICTION)


@dataclass
class GripperConfig:
    """A floating parallel-jaw gripper shaped like a Schunk WSG-50.

    Body frame: fingers slide along body x, point along body +y; z is the
    body's thickness. `width` is the gap between the fingers' inner faces;
    each finger carries an inward block over its last `block_size[1]` metres.
    """
    body_size: tuple = _vec((0.146, 0.0725, 0.0495), 3, **_LENGTH)
    body_mass: float = _num(1.0, **_MASS)
    finger_size: tuple = _vec((0.016, 0.075, 0.02), 3, **_LENGTH)
    finger_mass: float = _num(0.05, **_MASS)
    block_size: tuple = _vec((0.016, 0.02, 0.02), 3, **_LENGTH)
    block_inset: float = _num(0.008, 0, REACH, doc="how far each block reaches inward")
    max_width: float = _num(0.11, **{**_LENGTH, "doc": "2 x 0.055 m finger travel"})
    friction: float = _num(1.0, **_FRICTION)
    left_position: tuple = _vec((0.0, -0.29, 0.5), 3, **_POSITION)
    left_rpy: tuple = _vec((0.14, 0.0, 0.0), 3, **_ANGLE)
    right_position: tuple = _vec((0.0, 0.29, 0.5), 3, **_POSITION)
    right_rpy: tuple = _vec((3.0, 0.0, 0.0), 3, **_ANGLE)
    start_width: float = _num(0.01, 0, REACH)


@dataclass
class ControllerConfig:
    """Velocity-limited setpoint controller over a spatial-force PID (thesis 2.2)."""
    max_speed: float = _num(0.06, 0, 10.0, lo_open=True, doc="m/s on the leading axis (under sim.max_speed's "
                            "20 m/s, past which a body has diverged)")
    update_period: float = _num(0.005, 0, 0.1, lo_open=True, doc="s between setpoint updates (at most 20 x the "
                                "default; at least sim.timestep)")
    max_width_step: float = _num(0.001, 0, 0.1, lo_open=True, doc="m per setpoint update (the gripper opens 0.11 m)")
    kp: float = _num(10000.0, **_GAIN, doc="N/m")
    ki: float = _num(1.0, **_GAIN, doc="N/(m s)")
    kd: float = _num(200.0, **_GAIN, doc="N s/m")
    kp_rot: float = _num(100.0, **_GAIN, doc="N m/rad")
    ki_rot: float = _num(0.1, **_GAIN)
    kd_rot: float = _num(1.0, **_GAIN, doc="N m s/rad")
    force_limit: float = _num(10000.0, **_FORCE)
    torque_limit: float = _num(100.0, **_FORCE)
    gravity_compensation: bool = True
    finger_force_limit: float = _num(40.0, **_FORCE)
    settle_speed: float = _num(0.02, 0, 10.0, lo_open=True, doc="m/s: a move ends below this")
    move_time_limit: float = _num(8.0, **{**_DURATION, "lo_open": True}, doc="s of sim time per move")


@dataclass
class SimConfig:
    timestep: float = _num(0.001, MIN_TIMESTEP, MAX_TIMESTEP, doc="s")
    solver_iterations: int = _num(50, 1, 10000, doc="per step: PyBullet's cost grows with it (50 by default)")
    gravity: float = _num(-9.81, -100.0, 100.0, doc="m/s^2 along z, within 10 g")
    settle_time: float = _num(1.5, **_DURATION, doc="s the laces settle after an initial condition is placed (damped, "
                              "from the rest shape; undamped where rest_settle_time is 0)")
    rest_settle_time: float = _num(3.0, **_DURATION, doc="s the nominal laces settle, damped, once when the system is "
                                   "built: the rest shape every initial condition is placed in (0: hanging straight "
                                   "from the anchors and swinging; with settle_time 0.5, the start before December "
                                   "2026)")
    max_speed: float = _num(20.0, 0, 1000.0, lo_open=True, doc="m/s above which a body has diverged")
    max_link_gap: float = _num(0.01, 0, REACH, lo_open=True, doc="m: lace links further apart are torn")
    max_joint_excess: float = _num(0.5, 0, 2 * math.pi, lo_open=True, doc="rad past lace.joint_limit at which a "
                                   "lace is broken")


@dataclass
class SceneConfig:
    """Everything that defines a shoe scene. `backend` holds per-engine extras."""
    shoe: ShoeConfig = field(default_factory=ShoeConfig)
    lace: LaceConfig = field(default_factory=LaceConfig)
    connector: ConnectorConfig = field(default_factory=ConnectorConfig)
    gripper: GripperConfig = field(default_factory=GripperConfig)
    controller: ControllerConfig = field(default_factory=ControllerConfig)
    sim: SimConfig = field(default_factory=SimConfig)
    backend: dict = field(default_factory=dict)

    def __post_init__(self):
        validate(self)

    # --- YAML -----------------------------------------------------------------
    def to_dict(self) -> dict:
        def conv(v):
            if isinstance(v, tuple):
                return [float(x) for x in v]
            return v
        out = {}
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            out[f.name] = ({g.name: conv(getattr(v, g.name)) for g in dataclasses.fields(v)}
                           if dataclasses.is_dataclass(v) else dict(v))
        return out

    @classmethod
    def from_dict(cls, data: dict | None) -> "SceneConfig":
        data = {} if data is None else data
        if not isinstance(data, dict):
            raise ConfigError(f"scene: expected a mapping, got {type(data).__name__}")
        hints = typing.get_type_hints(cls)
        kwargs = {}
        for key, value in data.items():
            if key not in hints:
                raise ConfigError(f"scene: unknown section {key!r}; known: {sorted(hints)}")
            sub = hints[key]
            if key == "backend":
                if not isinstance(value, dict):
                    raise ConfigError(f"scene.backend: expected a mapping, got {value!r}")
                kwargs[key] = value
                continue
            if not isinstance(value, dict):
                raise ConfigError(f"scene.{key}: expected a mapping, got {value!r}")
            names = {f.name for f in dataclasses.fields(sub)}
            for k in value:
                if k not in names:
                    raise ConfigError(f"scene.{key}: unknown field {k!r}; known: {sorted(names)}")
            kinds = typing.get_type_hints(sub)       # a list is a tuple field's value; elsewhere it stays a list
            conv = {k: tuple(v) if isinstance(v, list) and kinds[k] is tuple else v for k, v in value.items()}
            kwargs[key] = sub(**conv)
        return cls(**kwargs)

    @classmethod
    def from_yaml(cls, path: str | Path) -> "SceneConfig":
        """A scene file (lacectl.files.read_yaml: plain YAML only); an empty file is the defaults."""
        data = read_yaml(path, "scene", allow_empty=True)
        try:
            return cls.from_dict(data)
        except ConfigError as e:
            raise ConfigError(f"scene {path}: {e}") from e

    def to_yaml(self, path: str | Path | None = None) -> str:
        text = yaml_text(self.to_dict(), sort_keys=False)
        if path is not None:
            Path(path).write_text(text)
        return text


def _check(name: str, value, meta: dict, kind):
    if kind is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{name} = {value!r}: expected true or false")
        return
    if kind is tuple:
        if not isinstance(value, (tuple, list)):
            raise ConfigError(f"{name} = {value!r}: expected a list of numbers")
        n = meta.get("n")
        if n is not None and len(value) != n:
            raise ConfigError(f"{name} = {list(value)!r}: expected {n} numbers, got {len(value)}")
        if len(value) == 0:
            raise ConfigError(f"{name} = []: expected at least one number")
        max_n = meta.get("max_n")
        if max_n is not None and len(value) > max_n:
            raise ConfigError(f"{name}: {len(value)} {meta['count']}; at most {max_n}")
        for i, v in enumerate(value):
            _check(f"{name}[{i}]", v, meta, float)
        return
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f"{name} = {value!r}: expected a number")
    if kind is int and not float(value).is_integer():
        raise ConfigError(f"{name} = {value!r}: expected an integer")
    if not math.isfinite(value):
        raise ConfigError(f"{name} = {value!r}: must be finite")
    lo, hi = meta.get("lo"), meta.get("hi")
    if lo is not None and (value < lo or (meta.get("lo_open") and value == lo)):
        op = ">" if meta.get("lo_open") else ">="
        raise ConfigError(f"{name} = {value!r}: must be {op} {lo}")
    if hi is not None and value > hi:
        raise ConfigError(f"{name} = {value!r}: must be <= {hi}")


def engine_settings_from(scene: "SceneConfig", backend: str, defaults: dict) -> dict:
    """`defaults` updated by the scene's `backend: {<backend>: {...}}` mapping; a ConfigError for a section that
    is not a mapping or names an unknown setting (each backend then checks its values)."""
    extras = scene.backend.get(backend, {}) or {}
    if not isinstance(extras, dict):
        raise ConfigError(f"scene.backend.{backend} = {extras!r}: expected a mapping")
    unknown = sorted(set(extras) - set(defaults))
    if unknown:
        raise ConfigError(f"scene.backend.{backend}: unknown setting {unknown[0]!r}; known: {sorted(defaults)}")
    return {**defaults, **extras}


def validate(scene: SceneConfig) -> None:
    """Raise ConfigError naming the first field whose value is invalid."""
    for section in dataclasses.fields(scene):
        sub = getattr(scene, section.name)
        if section.name == "backend":
            if not isinstance(sub, dict):
                raise ConfigError(f"scene.backend = {sub!r}: expected a mapping")
            continue
        if not dataclasses.is_dataclass(sub):
            raise ConfigError(f"scene.{section.name} = {sub!r}: expected a mapping")
        hints = typing.get_type_hints(type(sub))
        for f in dataclasses.fields(sub):
            kind = hints[f.name]
            _check(f"scene.{section.name}.{f.name}", getattr(sub, f.name), f.metadata, kind)
    la = scene.lace
    for i, length in enumerate(la.link_lengths):
        if length <= 2 * la.radius:
            raise ConfigError(f"scene.lace.link_lengths[{i}] = {length}: must exceed the lace's diameter "
                              f"{2 * la.radius} (links i and i + 2 would overlap, and only neighbours are exempt "
                              f"from collision)")
    LaceGeometry(la)        # the 55 keypoints must fit on the laces and the connector
    g = scene.gripper
    if g.start_width > g.max_width:
        raise ConfigError(f"scene.gripper.start_width = {g.start_width}: must be <= max_width {g.max_width}")
    if scene.controller.update_period < scene.sim.timestep:
        raise ConfigError(f"scene.controller.update_period = {scene.controller.update_period}: "
                          f"must be >= sim.timestep {scene.sim.timestep}")
