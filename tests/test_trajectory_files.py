"""Trajectory.save / Trajectory.load: a versioned file that round-trips an episode, refuses a bad or
foreign file with a message naming it, and the commands that write one (demo --save, benchmark --keep)."""
import json
import zipfile
from dataclasses import fields
from pathlib import Path

import numpy as np
import pytest

import lacectl
from lacectl.cli import main
from lacectl.errors import FileFormatError
from lacectl.run.records import MoveRecord
from lacectl.run.trajectory import Trajectory
from lacectl.run.trajectory_file import VERSION

DATA = Path(__file__).parent / "data"
# the per-move lists a Trajectory gives, each over one MoveRecord field
PER_MOVE = {"moves": "move", "move_names": "name", "policy_info": "policy_info", "settled": "settled",
            "max_contacts": "max_contacts", "max_grip_force": "max_grip_force", "max_joint_excess": "max_joint_excess",
            "sim_time": "sim_time",
            "wall_time": "wall_time"}


def _same_poses(a, b):
    assert len(a) == len(b)
    for p, q in zip(a, b):
        assert p.time == q.time and p.move == q.move
        for k in ("link_starts", "link_rotations", "gripper_positions", "gripper_rotations", "widths"):
            np.testing.assert_array_equal(getattr(p, k), getattr(q, k))


def test_an_episode_round_trips_bit_for_bit(stage1, tmp_path):
    path = stage1.save(tmp_path / "stage1")
    assert path.name == "stage1.npz"
    back = Trajectory.load(path)
    np.testing.assert_array_equal(back.y, stage1.y)
    assert [o.time for o in back.observations] == [o.time for o in stage1.observations]
    for o, p in zip(back.observations, stage1.observations):
        np.testing.assert_array_equal(o.gripper_rotations, p.gripper_rotations)
        np.testing.assert_array_equal(o.targets, p.targets)
        assert o.contacts == p.contacts
    np.testing.assert_array_equal(np.array(back.moves), np.array(stage1.moves))
    assert back.move_names == stage1.move_names == ["tilt up and align", "go towards the shoe",
                                                    "push into the lace", "lift the lace"]
    assert back.success == stage1.success == {1: True} and back.failures == stage1.failures
    assert back.settled == stage1.settled and back.max_contacts == stage1.max_contacts
    assert back.sim_time == stage1.sim_time
    assert set(PER_MOVE.values()) == {f.name for f in fields(MoveRecord)}
    for name, part in PER_MOVE.items():     # every per-move field, each as long as the episode and bit for bit
        got, want = getattr(back, name), getattr(stage1, name)
        assert len(want) == len(stage1.observations) - 1, name
        assert np.array_equal(np.array(got, dtype=object), np.array(want, dtype=object)), name
        assert [getattr(r, part) for r in back.records] == got, name
    assert (back.costs is None) == (stage1.costs is None)
    _same_poses(back.links, stage1.links)
    _same_poses(back.frames, stage1.frames)
    assert back.meta["backend"] == "mujoco" and back.meta["stage_ends"] == {"1": 4}
    assert lacectl.SceneConfig.from_dict(back.meta["scene"]) == lacectl.SceneConfig()


def test_the_poses_redraw_the_episode(stage1):
    """One pose per observation, at its time, and frames every 0.1 s between them."""
    assert len(stage1.links) == len(stage1.observations) == len(stage1.moves) + 1
    for poses, obs in zip(stage1.links, stage1.observations):
        assert poses.time == pytest.approx(obs.time)
        np.testing.assert_allclose(poses.gripper_positions, obs.gripper_positions)
        assert poses.link_starts.shape == (2, 19, 3) and poses.link_rotations.shape == (2, 19, 3, 3)
    times = np.array([f.time for f in stage1.frames])
    assert np.all(np.diff(times) > 0) and times[-1] == pytest.approx(stage1.observations[-1].time)
    assert np.median(np.diff(times)) == pytest.approx(0.1, abs=0.02)
    assert [f.move for f in stage1.frames][-1] == len(stage1.moves)
    lifted = stage1.links[-1].link_starts[:, 5, 2] - stage1.links[0].link_starts[:, 5, 2]
    assert np.all(lifted > 0.05), lifted          # both laces lifted: the poses moved with the episode


def _rewrite(src, dst, change):
    """Copy trajectory file `src` to `dst` with its members passed through change(name, array) -> array|None."""
    arrays = dict(np.load(src))
    out = {}
    for k, v in arrays.items():
        v = change(k, v)
        if v is not None:
            out[k] = v
    np.savez(dst, **out)
    return dst


def _write(path, data: bytes):
    path.write_bytes(data)
    return path


def _header(change):
    def f(k, v):
        if k != "header":
            return v
        h = json.loads(str(v))
        change(h)
        return np.array(json.dumps(h))
    return f


@pytest.mark.parametrize("make, message", [
    (lambda p, d: d / "missing.npz", "no such file"),
    (lambda p, d: d, "is a folder"),
    (lambda p, d: _write(d / "text.npz", b"hello"), "not an .npz archive"),
    (lambda p, d: _write(d / "cut.npz", p.read_bytes()[: p.stat().st_size // 2]), "unreadable"),
    (lambda p, d: np.savez(d / "data.npz", y=np.zeros((3, 183))) or d / "data.npz",
     "not a lacectl trajectory file (no 'header' member"),
    (lambda p, d: _rewrite(p, d / "fmt.npz", _header(lambda h: h.update(format="lacectl-dataset"))),
     "format 'lacectl-dataset', expected 'lacectl-trajectory'"),
    (lambda p, d: _rewrite(p, d / "new.npz", _header(lambda h: h.update(version=VERSION + 1))),
     f"format version {VERSION + 1}, written by a newer lacectl"),
    (lambda p, d: _rewrite(p, d / "shape.npz", lambda k, v: v[:, :1] if k == "links_link_starts" else v),
     "member 'links_link_starts' has shape"),
    (lambda p, d: _rewrite(p, d / "drop.npz", lambda k, v: None if k == "moves" else v), "missing 'moves'"),
    (lambda p, d: _rewrite(p, d / "force.npz", lambda k, v: None if k == "grip_force" else v),
     "missing 'grip_force'"),
    (lambda p, d: _rewrite(p, d / "names.npz", _header(lambda h: h["move_names"].pop())),
     "3 move names and 4 policy infos for 4 moves"),
])
def test_a_bad_or_foreign_file_is_a_clear_error(stage1, tmp_path, make, message):
    good = stage1.save(tmp_path / "good.npz")
    bad = make(good, tmp_path)
    with pytest.raises(FileFormatError, match="trajectory") as e:
        Trajectory.load(bad)
    assert message in str(e.value) and str(bad) in str(e.value)


def test_a_version_1_file_still_loads(tmp_path):
    """tests/data/trajectory-v1.npz was written by the version-1 code (MuJoCo stage 1, open loop, no frames):
    it loads with every field it kept, the two it did not (grip force, joint excess) NaN, and saves as the
    current version."""
    path = DATA / "trajectory-v1.npz"
    assert json.loads(str(np.load(path)["header"]))["version"] == 1 and VERSION == 2
    traj = Trajectory.load(path)
    demo = lacectl.Demonstration.load("mujoco-open-loop")
    np.testing.assert_array_equal(np.array(traj.moves), demo.policy(1).params.reshape(-1, 8))
    assert traj.move_names == ["tilt up and align", "go towards the shoe", "push into the lace", "lift the lace"]
    assert traj.policy_info == [None] * 4 and traj.settled == [True] * 4 and traj.max_contacts == [0, 0, 6, 18]
    assert traj.sim_time == [0.8600000000000007, 1.274999999999976, 2.859999999999939, 3.3599999999999905]
    assert all(w > 0 for w in traj.wall_time) and traj.success == {1: True} and not traj.failures
    assert np.isnan(traj.max_grip_force).all() and np.isnan(traj.max_joint_excess).all()
    assert len(traj.links) == 5 and traj.frames == [] and traj.meta["backend"] == "mujoco"
    again = Trajectory.load(traj.save(tmp_path / "again.npz"))
    assert json.loads(str(np.load(tmp_path / "again.npz")["header"]))["version"] == VERSION
    for a, b in zip(again.records, traj.records, strict=True):
        for f in fields(MoveRecord):
            nan_is_nan = f.metadata.get("kind") is float
            assert np.array_equal(getattr(a, f.name), getattr(b, f.name), equal_nan=nan_is_nan), f.name


def test_a_file_holding_objects_is_refused_without_running_them(stage1, tmp_path):
    """A pickled member would run code when loaded with allow_pickle; the reader refuses it."""
    good = stage1.save(tmp_path / "good.npz")
    bad = tmp_path / "pickle.npz"
    _rewrite(good, bad, lambda k, v: np.array([{"x": 1}], dtype=object) if k == "moves" else v)
    with zipfile.ZipFile(bad) as z:
        assert "moves.npy" in z.namelist()
    with pytest.raises(FileFormatError, match="holds Python objects"):
        Trajectory.load(bad)


def test_demo_save_then_load(tmp_path, capsys):
    out = tmp_path / "demo.npz"
    assert main(["demo", "--backend", "mujoco", "--stage", "1", "--save", str(out)]) == 0
    assert f"wrote {out}" in capsys.readouterr().out
    traj = Trajectory.load(out)
    assert traj.success == {1: True} and len(traj.frames) > 10 * len(traj.moves)


@pytest.mark.slow
def test_benchmark_keep_writes_every_episode(tmp_path, capsys):
    assert main(["benchmark", "--backend", "mujoco", "--policy", "open-loop", "--conditions", "2",
                 "--executor", "serial", "--out", str(tmp_path), "--keep"]) == 0
    folder = tmp_path / "mujoco-open-loop-stage1-benchmark2-trajectories"
    files = sorted(folder.glob("episode-*.npz"))
    assert [f.name for f in files] == ["episode-000.npz", "episode-001.npz"]
    results = json.loads((tmp_path / "mujoco-open-loop-stage1-benchmark2.json").read_text())["episodes"]
    for f, r in zip(files, results):
        traj = Trajectory.load(f)
        assert traj.meta["condition"] == r["condition"] and len(traj.moves) == r["moves"]
        assert {str(k): v for k, v in traj.success.items()} == r["success"] and traj.frames
    assert "wrote 2 trajectories" in capsys.readouterr().out


def test_without_keep_no_trajectories_are_written(tmp_path):
    assert main(["benchmark", "--backend", "mujoco", "--policy", "open-loop", "--conditions", "1",
                 "--executor", "serial", "--out", str(tmp_path)]) == 0
    assert not list(tmp_path.glob("*-trajectories"))
