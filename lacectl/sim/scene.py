"""Scene parameters as typed dataclasses, with YAML in and out and validation.

Defaults follow the thesis's original Drake simulator (see
docs/scene-model.md for each deviation and why). Every field carries its valid
range in its metadata (`number`, `numbers`, `choice`); `read_fields` is the one
reader of such a dataclass from a mapping, for the scene's sections and for each
backend's engine settings (`backend_settings`), and `validate` walks the tree
and names the bad field.
"""
from __future__ import annotations

import dataclasses
import math
import typing
from dataclasses import dataclass, field
from pathlib import Path

from lacectl.errors import ConfigError
from lacectl.files import read_yaml, shipped, shipped_names, yaml_text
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


def number(default, lo=None, hi=None, lo_open=False, doc=""):
    """A number field in [lo, hi] ((lo, hi] where `lo_open`); an int where the field is annotated int, and
    None allowed where annotated `float | None`."""
    return field(default=default, metadata={"lo": lo, "hi": hi, "lo_open": lo_open, "doc": doc})


def numbers(default, n, lo=None, hi=None, lo_open=False, doc="", max_n=None, count="numbers"):
    """A tuple of `n` numbers (None: 1 to `max_n` of them, `count` saying what they are) each in [lo, hi]."""
    return field(default_factory=lambda: tuple(default),
                 metadata={"n": n, "max_n": max_n, "count": count, "lo": lo, "hi": hi, "lo_open": lo_open, "doc": doc})


def choice(default, options, doc=""):
    """A field that takes one of `options` (strings, or whole numbers where the field is annotated int)."""
    return field(default=default, metadata={"choices": tuple(options), "doc": doc})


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
    radius: float = number(0.09, **_LENGTH)
    length: float = number(0.5, **_LENGTH)
    center: tuple = numbers((0.0, 0.0, 0.5), 3, **_POSITION)
    friction: float = number(0.3, **_FRICTION)


@dataclass
class LaceConfig:
    """Each lace: a chain of capsules joined by two revolute joints (no twist, no stretch).

    The first link is welded to the shoe top and runs horizontally outwards from
    the anchor at (0, +-anchor_y, anchor_z); the rest hang from it.
    """
    link_lengths: tuple = numbers([0.05] * 12 + [0.10] * 7, None, **_LENGTH, max_n=MAX_LINKS_PER_LACE,
                              count="links per lace")
    radius: float = number(0.01, **_LENGTH)
    link_mass: float = number(0.02, **_MASS)
    joint_damping: float = number(0.001, 0, MAX_GAIN, doc="N m s/rad")
    joint_limit: float = number(1.0, 0, math.pi, lo_open=True, doc="rad, symmetric")
    friction: float = number(0.5, **_FRICTION)
    anchor_y: float = number(0.06, 0, REACH)
    anchor_z: float = number(0.6, **_POSITION)

    @property
    def length(self) -> float:
        return float(sum(self.link_lengths))


@dataclass
class ConnectorConfig:
    """The thin cylinder along y joining the two anchors, so the laces read as one."""
    radius: float = number(0.01, **_LENGTH)
    friction: float = number(0.0, **_FRICTION)


@dataclass
class GripperConfig:
    """A floating parallel-jaw gripper shaped like a Schunk WSG-50.

    Body frame: fingers slide along body x, point along body +y; z is the
    body's thickness. `width` is the gap between the fingers' inner faces;
    each finger carries an inward block over its last `block_size[1]` metres.
    """
    body_size: tuple = numbers((0.146, 0.0725, 0.0495), 3, **_LENGTH)
    body_mass: float = number(1.0, **_MASS)
    finger_size: tuple = numbers((0.016, 0.075, 0.02), 3, **_LENGTH)
    finger_mass: float = number(0.05, **_MASS)
    block_size: tuple = numbers((0.016, 0.02, 0.02), 3, **_LENGTH)
    block_inset: float = number(0.008, 0, REACH, doc="how far each block reaches inward")
    max_width: float = number(0.11, **{**_LENGTH, "doc": "2 x 0.055 m finger travel"})
    friction: float = number(1.0, **_FRICTION)
    left_position: tuple = numbers((0.0, -0.29, 0.5), 3, **_POSITION)
    left_rpy: tuple = numbers((0.14, 0.0, 0.0), 3, **_ANGLE)
    right_position: tuple = numbers((0.0, 0.29, 0.5), 3, **_POSITION)
    right_rpy: tuple = numbers((3.0, 0.0, 0.0), 3, **_ANGLE)
    start_width: float = number(0.01, 0, REACH)


@dataclass
class ControllerConfig:
    """Velocity-limited setpoint controller over a spatial-force PID (thesis 2.2)."""
    max_speed: float = number(0.06, 0, 10.0, lo_open=True, doc="m/s on the leading axis (under sim.max_speed's "
                            "20 m/s, past which a body has diverged)")
    update_period: float = number(0.005, 0, 0.1, lo_open=True, doc="s between setpoint updates (at most 20 x the "
                                "default; at least sim.timestep)")
    max_width_step: float = number(0.001, 0, 0.1, lo_open=True, doc="m per setpoint update (the gripper opens 0.11 m)")
    kp: float = number(10000.0, **_GAIN, doc="N/m")
    ki: float = number(1.0, **_GAIN, doc="N/(m s)")
    kd: float = number(200.0, **_GAIN, doc="N s/m")
    kp_rot: float = number(100.0, **_GAIN, doc="N m/rad")
    ki_rot: float = number(0.1, **_GAIN)
    kd_rot: float = number(1.0, **_GAIN, doc="N m s/rad")
    force_limit: float = number(10000.0, **_FORCE)
    torque_limit: float = number(100.0, **_FORCE)
    gravity_compensation: bool = True
    finger_force_limit: float = number(40.0, **_FORCE)
    settle_speed: float = number(0.02, 0, 10.0, lo_open=True, doc="m/s: a move ends below this")
    move_time_limit: float = number(8.0, **{**_DURATION, "lo_open": True}, doc="s of sim time per move")


@dataclass
class SimConfig:
    timestep: float = number(0.001, MIN_TIMESTEP, MAX_TIMESTEP, doc="s: the physics step of a backend whose own "
                             "(backend.<name>.timestep) is None; Drake's and PyBullet's by default")
    solver_iterations: int = number(50, 1, 10000, doc="per step: MuJoCo's, and PyBullet's where its own "
                                    "(backend.pybullet.numSolverIterations) is None")
    gravity: float = number(-9.81, -100.0, 100.0, doc="m/s^2 along z, within 10 g")
    settle_time: float = number(1.5, **_DURATION, doc="s the laces settle after an initial condition is placed "
                                "(damped, from the rest shape; undamped where rest_settle_time is 0)")
    rest_settle_time: float = number(3.0, **_DURATION, doc="s the nominal laces settle, damped, once when the system "
                                     "is built: the rest shape every initial condition is placed in (0: hanging "
                                     "straight from the anchors and swinging; with settle_time 0.5, the start before "
                                     "December 2026)")
    max_speed: float = number(20.0, 0, 1000.0, lo_open=True, doc="m/s above which a body has diverged")
    max_link_gap: float = number(0.01, 0, REACH, lo_open=True, doc="m: lace links further apart are torn")
    max_joint_excess: float = number(0.5, 0, 2 * math.pi, lo_open=True, doc="rad past lace.joint_limit at which a "
                                   "lace is broken")


ROBOTS = ("floating", "iiwa")


@dataclass
class RobotConfig:
    """What carries the grippers. 'floating': each gripper a free body driven by its spatial-force PID (the thesis's
    simulator, the default). 'iiwa': two KUKA LBR iiwa 14 arms (lacectl/data/robots/iiwa14.yaml, docs/arms.md), each
    gripper fixed at a flange; the setpoints are tracked by differential IK (one OSQP QP per control update,
    lacectl.sim.arm_drive) and the engine's joint servos. A gripper the arms cannot keep within the tolerances of its
    setpoint ends the move, its MoveResult naming the arm and why (joint limit, reach, collision, speed), and so does
    a gripper pressing a lace harder than `max_contact_force`."""
    kind: str = choice("floating", ROBOTS)
    position_tolerance: float = number(0.005, 0, REACH, lo_open=True, doc="m: a gripper's IK further from its setpoint "
                                       "has lost it")
    rotation_tolerance: float = number(0.05, 0, math.pi, lo_open=True, doc="rad")
    ik_period: float = number(0.02, 0, 0.1, lo_open=True, doc="s between the IK's steps, a whole number of control "
                              "updates (50 Hz, as a streamed arm trajectory); the servos' targets run straight between")
    max_contact_force: float = number(100.0, 0, MAX_FORCE, lo_open=True, doc="N: a gripper pressing a lace harder "
                                      "stops the move, as an arm's collision detection (KUKA's external-torque "
                                      "monitoring) would; the bound lacectl holds its best runs to")


@dataclass
class SceneConfig:
    """Everything that defines a shoe scene. `backend` holds per-engine extras. `robot` may be given as its kind
    alone (`robot: iiwa`); a floating scene's YAML leaves it out, as it was before arms existed."""
    shoe: ShoeConfig = field(default_factory=ShoeConfig)
    lace: LaceConfig = field(default_factory=LaceConfig)
    connector: ConnectorConfig = field(default_factory=ConnectorConfig)
    gripper: GripperConfig = field(default_factory=GripperConfig)
    controller: ControllerConfig = field(default_factory=ControllerConfig)
    sim: SimConfig = field(default_factory=SimConfig)
    backend: dict = field(default_factory=dict)
    robot: RobotConfig = field(default_factory=RobotConfig)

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
            if f.name == "robot" and v == RobotConfig():
                continue        # so every floating scene's YAML, and each fingerprint made of it, stays as it was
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
            if key == "robot" and isinstance(value, str):
                value = {"kind": value}
            kwargs[key] = read_fields(sub, value, f"scene.{key}")
        return cls(**kwargs)

    @classmethod
    def load(cls, name_or_path: str | Path) -> "SceneConfig":
        """A shipped scene by name (lacectl/data/scenes/<name>.yaml: 'pinch') or a scene file."""
        if isinstance(name_or_path, str) and name_or_path in shipped_names("scenes"):
            return cls.from_yaml(shipped("scenes", name_or_path))
        path = Path(name_or_path)
        if not path.suffix and not path.exists():      # a name, not a file
            raise ConfigError(f"scene {str(name_or_path)!r}: no such shipped scene or file; shipped: "
                              f"{shipped_names('scenes')}")
        return cls.from_yaml(path)

    @classmethod
    def from_yaml(cls, path: str | Path) -> "SceneConfig":
        """A scene file (lacectl.files.read_yaml: plain YAML only); an empty file is the defaults. A top-level
        `about` says what the scene is for and is not part of it."""
        data = read_yaml(path, "scene", allow_empty=True)
        data.pop("about", None)
        try:
            return cls.from_dict(data)
        except ConfigError as e:
            raise ConfigError(f"scene {path}: {e}") from e

    def to_yaml(self, path: str | Path | None = None) -> str:
        text = yaml_text(self.to_dict(), sort_keys=False)
        if path is not None:
            Path(path).write_text(text)
        return text


def read_fields(cls, data, name: str):
    """The mapping `data` as the dataclass `cls`, each field it does not name at its default: the one reader of
    the scene's sections and of a backend's engine settings. A ConfigError names `name` and a key `cls` has no
    field for, or `name.<key>` and a value outside its field's type or range (its metadata: number, numbers,
    choice). A list is a tuple field's value, as YAML writes one."""
    if not isinstance(data, dict):
        raise ConfigError(f"{name} = {data!r}: expected a mapping")
    names = [f.name for f in dataclasses.fields(cls)]
    for key in data:
        if key not in names:
            raise ConfigError(f"{name}: {key!r} is unknown; known: {sorted(names)}")
    kinds = typing.get_type_hints(cls)
    value = cls(**{k: tuple(v) if isinstance(v, list) and kinds[k] is tuple else v for k, v in data.items()})
    check_fields(value, name)
    return value


def check_fields(value, name: str) -> None:
    """A ConfigError naming `name.<field>` for the first field of the dataclass `value` outside its type or
    range; a field annotated `<kind> | None` may also be None."""
    hints = typing.get_type_hints(type(value))
    for f in dataclasses.fields(value):
        kind, v = hints[f.name], getattr(value, f.name)
        kinds = typing.get_args(kind)
        if type(None) in kinds:
            if v is None:
                continue
            kind = next(k for k in kinds if k is not type(None))
        _check(f"{name}.{f.name}", v, f.metadata, kind)


def backend_settings(scene: "SceneConfig", backend: str, settings, **scene_values):
    """The scene's `backend: {<backend>: {...}}` section as the backend's settings dataclass `settings`
    (read_fields: a setting not given keeps its default; an unknown one or a bad value is refused, named in full,
    e.g. scene.backend.mujoco.timestep). No section, or an empty one, is every default. `scene_values` name the
    settings that fall back to a scene value where they are None (e.g. timestep=scene.sim.timestep)."""
    section = scene.backend.get(backend)
    eng = read_fields(settings, {} if section is None else section, f"scene.backend.{backend}")
    return dataclasses.replace(eng, **{k: v for k, v in scene_values.items() if getattr(eng, k) is None})


def _check(name: str, value, meta: dict, kind):
    """A ConfigError naming `name` and `value` unless the value is a `kind` within its field's metadata."""
    if kind is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{name} = {value!r}: expected true or false")
    elif kind is tuple:
        _check_list(name, value, meta)
    else:
        _check_kind(name, value, kind)
        _check_range(name, value, meta)


def _check_list(name: str, value, meta: dict):
    n = meta.get("n")
    if not isinstance(value, (tuple, list)):
        raise ConfigError(f"{name} = {value!r}: expected a list of {'' if n is None else f'{n} '}numbers")
    if n is not None and len(value) != n:
        raise ConfigError(f"{name} = {list(value)!r}: expected {n} numbers, got {len(value)}")
    if len(value) == 0:
        raise ConfigError(f"{name} = []: expected at least one number")
    max_n = meta.get("max_n")
    if max_n is not None and len(value) > max_n:
        raise ConfigError(f"{name}: {len(value)} {meta['count']}; at most {max_n}")
    for i, v in enumerate(value):
        _check(f"{name}[{i}]", v, meta, float)


def _check_kind(name: str, value, kind):
    if kind is str:
        if not isinstance(value, str):
            raise ConfigError(f"{name} = {value!r}: expected a string")
    elif isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f"{name} = {value!r}: expected a number")
    elif kind is int and not float(value).is_integer():
        raise ConfigError(f"{name} = {value!r}: expected an integer")
    elif not math.isfinite(value):
        raise ConfigError(f"{name} = {value!r}: must be finite")


def _check_range(name: str, value, meta: dict):
    choices, lo, hi = meta.get("choices"), meta.get("lo"), meta.get("hi")
    if choices is not None and value not in choices:
        raise ConfigError(f"{name} = {value!r}: expected one of {', '.join(repr(c) for c in choices)}")
    if lo is not None and (value < lo or (meta.get("lo_open") and value == lo)):
        op = ">" if meta.get("lo_open") else ">="
        raise ConfigError(f"{name} = {value!r}: must be {op} {lo}")
    if hi is not None and value > hi:
        raise ConfigError(f"{name} = {value!r}: must be <= {hi}")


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
        check_fields(sub, f"scene.{section.name}")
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
