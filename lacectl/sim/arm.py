"""A serial arm carrying the scene's gripper: kinematics from a URDF, limits and link volumes from data (issue 29).

`ArmModel.load("iiwa14")` reads lacectl/data/robots/iiwa14.yaml and the URDF it names (from a maintained package,
pybullet_data's kuka_iiwa). Forward kinematics, the gripper frame's geometric Jacobian and the link capsules are
numpy, so that checking what the arms can do (lacectl.run.feasibility) needs no physics engine. The gripper is
mounted with its fingers along the flange's z axis (body +y, the direction the fingers point) and its finger
travel along the flange's x, the body's centre half its depth out from the flange face.
"""
from __future__ import annotations

import importlib.util
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from lacectl.errors import ConfigError
from lacectl.files import read_xml, read_yaml, require_keys
from lacectl.sim.lace_geometry import rpy_matrix

ROBOTS = Path(__file__).resolve().parents[1] / "data" / "robots"
# gripper frame in the flange frame: body x = flange x, body y (fingers) = flange z, body z = -flange y
FLANGE_TO_GRIPPER = np.array([[1.0, 0, 0], [0, 0, -1.0], [0, 1.0, 0]])


def _floats(text, n, what):
    try:
        v = [float(x) for x in (text or "").split()]
    except ValueError:
        v = []
    if len(v) != n or not all(math.isfinite(x) for x in v):
        raise ConfigError(f"{what} = {text!r}: expected {n} numbers")
    return v


@dataclass(frozen=True)
class Joint:
    name: str
    origin: np.ndarray      # 4x4, parent link frame -> joint frame at q = 0
    axis: np.ndarray        # (3,), in the joint frame
    lower: float
    upper: float


def _chain(urdf: Path, tip: str) -> list[Joint]:
    """The revolute joints from the URDF's root to link `tip`, in order."""
    root = read_xml(urdf, "URDF", ConfigError)
    by_child = {}
    for j in root.findall("joint"):
        child = j.find("child")
        if child is not None:
            by_child[child.get("link")] = j
    chain, link = [], tip
    while link in by_child:
        j = by_child[link]
        o = j.find("origin")
        T = np.eye(4)
        if o is not None:
            T[:3, :3] = rpy_matrix(_floats(o.get("rpy", "0 0 0"), 3, f"{urdf}: joint {j.get('name')} rpy"))
            T[:3, 3] = _floats(o.get("xyz", "0 0 0"), 3, f"{urdf}: joint {j.get('name')} xyz")
        if j.get("type") != "revolute":
            raise ConfigError(f"{urdf}: joint {j.get('name')} is {j.get('type')!r}; an arm's chain is revolute only")
        a, lim = j.find("axis"), j.find("limit")
        axis = np.array(_floats(a.get("xyz") if a is not None else "1 0 0", 3, f"joint {j.get('name')} axis"))
        chain.append(Joint(j.get("name"), T, axis / np.linalg.norm(axis), float(lim.get("lower")),
                           float(lim.get("upper"))))
        link = j.find("parent").get("link")
    if not chain:
        raise ConfigError(f"{urdf}: no joint leads to link {tip!r}")
    return chain[::-1]


@dataclass
class ArmModel:
    """One arm: its joint chain, limits, link capsules and the gripper's mounting. Base frames are per arm
    (`bases`: name -> 4x4 world frame)."""
    name: str
    joints: list
    flange_offset: float
    gripper_offset: float           # m from the flange face to the gripper body's centre, along the flange z
    max_speed: np.ndarray           # rad/s per joint
    max_acceleration: float
    limit_margin: float             # rad
    max_torque: np.ndarray
    capsules: list                  # (from joint index, to joint index or 'flange', radius)
    bases: dict
    home: np.ndarray
    start: np.ndarray               # (2, n) rad: the seeds of the arms' start IK in a simulation, left then right
    urdf: Path                      # the model file the kinematics came from, for an engine to load

    @property
    def dof(self) -> int:
        return len(self.joints)

    @property
    def lower(self) -> np.ndarray:
        return np.array([j.lower for j in self.joints])

    @property
    def upper(self) -> np.ndarray:
        return np.array([j.upper for j in self.joints])

    @classmethod
    def load(cls, robot: str = "iiwa14", gripper_depth: float = 0.0725) -> "ArmModel":
        """The robot's data file (a name in lacectl/data/robots, or a path) and the URDF it names."""
        path = Path(robot) if str(robot).endswith((".yaml", ".yml")) else ROBOTS / f"{robot}.yaml"
        if not path.is_file():
            known = sorted(p.stem for p in ROBOTS.glob("*.yaml"))
            raise ConfigError(f"robot = {robot!r}: no such robot; known: {', '.join(known)}")
        d = require_keys(read_yaml(path, "robot", ConfigError), ("model", "max_joint_speed_deg",
                         "max_joint_acceleration", "joint_limit_margin_deg", "max_joint_torque", "capsules", "bases",
                         "home_deg"), path, "robot", ConfigError)
        m = require_keys(d["model"], ("package", "file", "flange_link", "flange_offset"), path, "robot model",
                         ConfigError)
        spec = importlib.util.find_spec(m["package"])
        if spec is None or not spec.submodule_search_locations:
            raise ConfigError(f"{path}: model package {m['package']!r} is not installed")
        urdf = Path(list(spec.submodule_search_locations)[0]) / m["file"]
        joints = _chain(urdf, m["flange_link"])
        n = len(joints)

        def vec(key, scale=1.0):
            v = np.asarray(d[key], dtype=float) * scale
            if v.shape != (n,):
                raise ConfigError(f"{path}: {key} has {v.size} entries; the arm has {n} joints")
            return v
        bases = {}
        for side, b in d["bases"].items():
            T = np.eye(4)
            T[:3, :3] = rpy_matrix((0.0, 0.0, math.radians(float(b.get("yaw_deg", 0.0)))))
            T[:3, 3] = _floats(" ".join(map(str, b["position"])), 3, f"{path}: bases.{side}.position")
            bases[side] = T
        caps = [(int(c["from"]), n if c["to"] == "flange" else int(c["to"]), float(c["radius"]))
                for c in d["capsules"]]
        starts = d.get("start_deg") or {}
        start = np.array([np.asarray(starts.get(side, d["home_deg"]), dtype=float) for side in ("left", "right")])
        if start.shape != (2, n):
            raise ConfigError(f"{path}: start_deg must give {n} joints for each of left and right")
        return cls(path.stem, joints, float(m["flange_offset"]), gripper_depth / 2, vec("max_joint_speed_deg",
                   math.pi / 180), float(d["max_joint_acceleration"]), math.radians(d["joint_limit_margin_deg"]),
                   vec("max_joint_torque"), caps, bases, vec("home_deg", math.pi / 180), np.radians(start), urdf)

    def flange_to_gripper(self) -> np.ndarray:
        """4x4: the gripper body's frame in the frame of the URDF's last link (its joint 7 frame)."""
        T = np.eye(4)
        T[:3, :3] = FLANGE_TO_GRIPPER
        T[2, 3] = self.flange_offset + self.gripper_offset
        return T

    def frames(self, q, base: np.ndarray):
        """World frames along the chain at q: `origins` (n + 1, 3), joint i's origin for i < n and the flange
        last; `axes` (n, 3), each joint's axis in the world; and the gripper body's 4x4 frame."""
        origins, axes, G = self.chains(np.asarray(q, dtype=float)[None], base[None])
        return origins[0], axes[0], G[0]

    def chains(self, Q, bases):
        """frames() for b arms at once: joints Q (b, n) on base frames (b, 4, 4) -> origins (b, n + 1, 3), axes
        (b, n, 3), gripper frames (b, 4, 4). Each joint's rotation is Rodrigues' formula over the whole batch,
        so the loop along the chain is two small matrix products a joint."""
        b, n = Q.shape
        c, s_ = np.cos(Q)[..., None, None], np.sin(Q)[..., None, None]
        rot = np.eye(3) + s_ * self._skew + (1 - c) * self._skew2          # (b, n, 3, 3)
        R, p = bases[:, :3, :3], bases[:, :3, 3]
        origins, axes = np.empty((b, n + 1, 3)), np.empty((b, n, 3))
        for i in range(n):
            p = p + R @ self._offsets[i]
            R = R @ self._turns[i]
            origins[:, i] = p
            axes[:, i] = R @ self._axes[i]
            R = R @ rot[:, i]
        origins[:, n] = p + R[:, :, 2] * self.flange_offset
        G = np.zeros((b, 4, 4))
        G[:, :3, :3] = R @ FLANGE_TO_GRIPPER
        G[:, :3, 3] = origins[:, n] + R[:, :, 2] * self.gripper_offset
        G[:, 3, 3] = 1.0
        return origins, axes, G

    def __post_init__(self):
        self._offsets = np.array([j.origin[:3, 3] for j in self.joints])
        self._turns = np.array([j.origin[:3, :3] for j in self.joints])
        self._axes = np.array([j.axis for j in self.joints])
        self._skew = np.array([[[0, -z, y], [z, 0, -x], [-y, x, 0]] for x, y, z in self._axes])
        self._skew2 = self._skew @ self._skew
        self._cap_ends = np.array([[a, b_] for a, b_, _ in self.capsules], dtype=int).reshape(-1, 2)
        self._cap_radii = np.array([r for _, _, r in self.capsules], dtype=float)

    @staticmethod
    def point_jacobian(origins, axes, point, upto: int) -> np.ndarray:
        """3 x n: how `point`, rigidly on the link after joint `upto - 1`, moves with each joint's rate."""
        return ArmModel.point_jacobians(origins[None], axes[None], np.asarray(point)[None], np.array([upto]))[0]

    @staticmethod
    def point_jacobians(origins, axes, points, upto) -> np.ndarray:
        """point_jacobian for m points at once: origins (m, >= n, 3), axes (m, n, 3), points (m, 3), upto (m,)
        -> (m, 3, n); joint j's column is axis_j x (point - origin_j) where j < upto, else 0."""
        n = axes.shape[1]
        r = (points[:, None, :] - origins[:, :n]).transpose(0, 2, 1)     # (m, 3, n)
        a = np.broadcast_to(axes.transpose(0, 2, 1), r.shape)
        # the cross product a x r written out: np.cross costs several times as much on a handful of rows
        J = np.stack([a[:, 1] * r[:, 2] - a[:, 2] * r[:, 1], a[:, 2] * r[:, 0] - a[:, 0] * r[:, 2],
                      a[:, 0] * r[:, 1] - a[:, 1] * r[:, 0]], axis=1)
        J *= (np.arange(n)[None, :] < np.asarray(upto)[:, None])[:, None, :]
        return J

    def jacobian(self, q, base):
        """The gripper frame (4x4) and its 6 x n geometric Jacobian (linear rows first, world frame)."""
        origins, axes, G = self.frames(q, base)
        J = np.vstack([self.point_jacobian(origins, axes, G[:3, 3], self.dof), axes.T])
        return G, J, origins, axes

    def segments(self, origins):
        """The link capsules at these origins (..., n + 1, 3): (..., k, 2, 3) end points and (k,) radii."""
        return origins[..., self._cap_ends, :], self._cap_radii
