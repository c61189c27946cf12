"""Trajectories as files: one .npz of plain arrays with a JSON header, read back through lacectl.files.

Format `lacectl-trajectory`, version 2. The header (member `header`, JSON text) holds the format
name and version, the episode's record (backend, scene, stage ends, initial condition), the move
names, the stage verdicts and failures, and each move's policy info as plain data. The arrays hold
per observation (T + 1) the observation's parts and the lace link and gripper poses (`links_*`), per
move (T) each number of its MoveRecord (`moves`, `settled`, `contacts`, `grip_force`, `joint_excess`,
`sim_time`, `wall_time`: the members are built from MoveRecord's fields), the demonstration cost where
it was computed, and the poses between moves where they were kept (`frames_*`). Version 1, the same
without `grip_force` and `joint_excess`, still loads, with those two NaN (not recorded). Nothing in the
file is ever run: the arrays are read without pickles and the header with json (docs/security.md).
"""
from __future__ import annotations

import json
from dataclasses import fields
from pathlib import Path

import numpy as np

from lacectl.errors import ConfigError, FileFormatError
from lacectl.files import npz_json, read_npz, writing
from lacectl.run.records import LacePoses, MoveRecord
from lacectl.sim.scene import SceneConfig
from lacectl.sim.system import Observation

FORMAT = "lacectl-trajectory"
VERSION = 2
WHAT = "trajectory"

OBS_PARTS = {"keypoints": (None, 3), "gripper_positions": (2, 3), "gripper_rotations": (2, 3, 3),
             "widths": (2,), "targets": (2, 4), "contacts": (), "time": ()}
POSE_PARTS = {"time": (), "link_starts": (2, None, 3), "link_rotations": (2, None, 3, 3),
              "gripper_positions": (2, 3), "gripper_rotations": (2, 3, 3), "widths": (2,), "move": ()}
# per move, MoveRecord's numbers as array members {member: (field, kind, shape per move)} (a field's `member` metadata
# names its member where that is not the field's name); its name and policy info are the header's `move_names` and
# `policy_info`
MOVE_PARTS = {(f.metadata["member"] or f.name): (f.name, f.metadata["kind"], f.metadata["shape"])
              for f in fields(MoveRecord) if "kind" in f.metadata}
NOT_IN_VERSION_1 = ("grip_force", "joint_excess")


def _plain(x):
    """x as JSON-ready data: numpy values become numbers and lists, anything else its text."""
    if x is None or isinstance(x, (bool, int, float, str)):
        return x
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, dict):
        return {str(k): _plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_plain(v) for v in x]
    return str(x)


def _poses_arrays(poses: list, prefix: str) -> dict:
    if not poses:
        return {}
    return {f"{prefix}_{k}": np.array([getattr(p, k) for p in poses]) for k in POSE_PARTS}


def save_trajectory(traj, path) -> Path:
    """Write `traj` to `path` ('.npz' added where it lacks it); returns the path written."""
    path = Path(path)
    if path.suffix != ".npz":
        path = path.with_name(path.name + ".npz")
    records = traj.records
    header = {"format": FORMAT, "version": VERSION, "meta": _plain(traj.meta),
              "move_names": [str(r.name) for r in records], "policy_info": _plain([r.policy_info for r in records]),
              "success": {str(k): bool(v) for k, v in traj.success.items()}, "failures": list(traj.failures)}
    obs = traj.observations
    arrays = {f"obs_{k}": np.array([np.asarray(getattr(o, k)) for o in obs], dtype=float) for k in OBS_PARTS}
    arrays |= {member: np.array([getattr(r, name) for r in records], dtype=kind).reshape(len(records), *shape)
               for member, (name, kind, shape) in MOVE_PARTS.items()}
    if traj.costs is not None:
        arrays["costs"] = np.asarray(traj.costs, dtype=float)
    arrays.update(_poses_arrays(traj.links, "links"))
    arrays.update(_poses_arrays(traj.frames, "frames"))
    path.parent.mkdir(parents=True, exist_ok=True)
    with writing(path):
        np.savez_compressed(path, header=np.array(json.dumps(header)), **arrays)
    return path


def _check(arrays: dict, key: str, first: int | None, tail: tuple, path, n_links: list) -> np.ndarray:
    """arrays[key] if it has `first` rows (None: any) of shape `tail` (None: the lace's link count) and numbers."""
    a = arrays[key]
    if a.dtype.kind not in "biuf":
        raise FileFormatError(f"{WHAT} {path}: member {key!r} holds {a.dtype}, expected numbers")
    want = []
    for i, d in enumerate(tail):
        if d is None:       # any count, but the same in every member sharing `n_links`
            if not n_links:
                n_links.append(a.shape[1 + i] if a.ndim > 1 + i else -1)
            d = n_links[0]
        want.append(d)
    if a.ndim != 1 + len(tail) or (first is not None and a.shape[0] != first) or tuple(a.shape[1:]) != tuple(want):
        rows = "N" if first is None else str(first)
        raise FileFormatError(f"{WHAT} {path}: member {key!r} has shape {a.shape}, expected "
                              f"({', '.join([rows, *map(str, want)])})")
    return a


def load_trajectory(path) -> dict:
    """The parts of the Trajectory in `path` as its constructor takes them (Trajectory.load builds it), or a
    FileFormatError naming the file and what is wrong with it."""
    arrays = read_npz(path, WHAT)
    if "header" not in arrays:
        raise FileFormatError(f"{WHAT} {path}: not a lacectl trajectory file (no 'header' member; it holds "
                              f"{sorted(arrays) or 'nothing'}); Trajectory.save and `lacectl demo --save` write them")
    header = npz_json(arrays, "header", path, WHAT)
    if header.get("format") != FORMAT:
        raise FileFormatError(f"{WHAT} {path}: format {header.get('format')!r}, expected {FORMAT!r}: "
                              f"not a lacectl trajectory file")
    version = header.get("version")
    if not isinstance(version, int) or isinstance(version, bool) or version < 1:
        raise FileFormatError(f"{WHAT} {path}: format version {version!r}, expected an integer >= 1")
    if version > VERSION:
        raise FileFormatError(f"{WHAT} {path}: format version {version}, written by a newer lacectl; this one "
                              f"reads versions up to {VERSION}")
    need = ([f"obs_{k}" for k in OBS_PARTS] + [k for k in MOVE_PARTS if version > 1 or k not in NOT_IN_VERSION_1]
            + [f"links_{k}" for k in POSE_PARTS])
    missing = [k for k in need if k not in arrays]
    if missing:
        raise FileFormatError(f"{WHAT} {path}: missing {', '.join(map(repr, missing))} (truncated or not "
                              f"written by Trajectory.save)")
    for k, kind in (("meta", dict), ("move_names", list), ("success", dict), ("failures", list),
                    ("policy_info", list)):
        if not isinstance(header.get(k), kind):
            raise FileFormatError(f"{WHAT} {path}: header field {k!r} is {type(header.get(k)).__name__}, "
                                  f"expected a {kind.__name__}")
    if "scene" in header["meta"]:         # what a replay rebuilds the scene from: checked here, naming the file
        try:
            SceneConfig.from_dict(header["meta"]["scene"])
        except ConfigError as e:
            raise FileFormatError(f"{WHAT} {path}: its scene (header meta.scene): {e}") from e
    T = arrays["moves"].shape[0] if arrays["moves"].ndim == 2 else -1
    n_links: list = []
    got = {k: _check(arrays, k, T, tail, path, n_links) if k in arrays else np.full(T, np.nan)    # version 1
           for k, (_, _, tail) in MOVE_PARTS.items()}
    obs = {k: _check(arrays, f"obs_{k}", T + 1, tail, path, []) for k, tail in OBS_PARTS.items()}
    links = {k: _check(arrays, f"links_{k}", T + 1, tail, path, n_links) for k, tail in POSE_PARTS.items()}
    frames = {}
    if any(k.startswith("frames_") for k in arrays):
        F = arrays.get("frames_time", np.zeros((0,))).shape[0]
        frames = {k: _check(arrays, f"frames_{k}", F, tail, path, n_links) for k, tail in POSE_PARTS.items()
                  if f"frames_{k}" in arrays or _missing(path, f"frames_{k}")}
    if len(header["move_names"]) != T or len(header["policy_info"]) != T:
        raise FileFormatError(f"{WHAT} {path}: {len(header['move_names'])} move names and "
                              f"{len(header['policy_info'])} policy infos for {T} moves")
    try:
        success = {int(k): bool(v) for k, v in header["success"].items()}
    except ValueError as e:
        raise FileFormatError(f"{WHAT} {path}: stage verdicts {header['success']!r}: stages must be integers") from e

    def poses(parts: dict, i: int):
        return LacePoses(float(parts["time"][i]), parts["link_starts"][i].copy(), parts["link_rotations"][i].copy(),
                         parts["gripper_positions"][i].copy(), parts["gripper_rotations"][i].copy(),
                         parts["widths"][i].copy(), int(parts["move"][i]))

    observations = [Observation(obs["keypoints"][i].copy(), obs["gripper_positions"][i].copy(),
                                obs["gripper_rotations"][i].copy(), obs["widths"][i].copy(),
                                obs["targets"][i].copy(), int(obs["contacts"][i]), float(obs["time"][i]))
                    for i in range(T + 1)]
    records = [MoveRecord(name=str(header["move_names"][i]), policy_info=header["policy_info"][i],
                          **{name: np.array(got[k][i], dtype=kind) if shape else kind(got[k][i])
                             for k, (name, kind, shape) in MOVE_PARTS.items()})
               for i in range(T)]
    return dict(observations=observations, records=records, success=success,
                failures=[str(f) for f in header["failures"]],
                costs=arrays["costs"].astype(float) if "costs" in arrays else None,
                links=[poses(links, i) for i in range(T + 1)],
                frames=[poses(frames, i) for i in range(len(frames["time"]))] if frames else [], meta=header["meta"])


def _missing(path, key) -> bool:
    raise FileFormatError(f"{WHAT} {path}: missing {key!r} (it has some frames_ members but not all)")
