"""Per-episode randomization: draws within their stated ranges and from their seed alone, the scene a draw
builds, the camera's estimate a policy sees, and episodes run under them on real MuJoCo (its stage-1 closed
loop takes about 0.2 s), evaluated, searched and continued from branch points."""
import dataclasses

import numpy as np
import pytest

import lacectl
from lacectl import Demonstration
from lacectl.errors import ConfigError, FileFormatError
from lacectl.run.branches import branch_for
from lacectl.run.evaluation import Results, evaluate, results_name
from lacectl.run.executors import Job, SerialExecutor
from lacectl.run.perception import SensedSystem, sensed
from lacectl.run.rollout import rollout
from lacectl.search import CMAPolicySearch, SearchConfig
from lacectl.sim.scene import SceneConfig
from lacectl.task.conditions import load_condition_set
from lacectl.task.randomization import Randomization, Variation, shipped_randomizations, variations

WIDE = Randomization(friction=0.3, link_mass=0.3, joint_damping=0.5, shoe_height=0.01, shoe_radius=0.15,
                     anchor_spacing=0.005, keypoint_noise=0.002, keypoint_drop=0.1)


@pytest.fixture(scope="module")
def mujoco():
    s = lacectl.make_system("mujoco")
    yield s
    s.close()


def test_draws_lie_in_their_ranges_and_come_from_the_seed_alone():
    draws = [WIDE.draw([7, 0, i]) for i in range(300)]
    assert WIDE.draw([7, 0, 3]) == draws[3] and WIDE.draw([7, 0, 4]) != draws[3]
    a = np.array([dataclasses.astuple(v)[:10] for v in draws])
    lo = [0.7, 0.7, 0.7, 0.7, 0.5, -0.01, 0.85, -0.005, 0.002, 0.0]
    hi = [1.3, 1.3, 1.3, 1.3, 1.5, 0.01, 1.15, 0.005, 0.002, 0.1]
    assert np.all(a >= lo) and np.all(a <= hi)
    assert np.all(a.max(0) - a.min(0) >= 0.9 * (np.array(hi) - lo))       # and fill them
    # a range set to 0 changes nothing else: the other draws are the same numbers
    cam = Randomization(keypoint_noise=0.002, keypoint_drop=0.1).draw([7, 0, 3])
    assert not cam.changes_physics and cam.keypoint_drop == draws[3].keypoint_drop and cam.seed == draws[3].seed
    assert variations(None, 0, 3) == [None] * 3
    assert variations(WIDE, 7, 2, stream=0) == draws[:2] and variations(WIDE, 7, 2, stream=1) != draws[:2]


def test_a_draw_builds_its_scene_keeping_the_shoe_top_where_the_height_says():
    base = SceneConfig()
    v = Variation(lace_friction=1.2, link_mass=0.8, joint_damping=1.5, shoe_dz=0.01, shoe_radius=0.9,
                  anchor_dy=-0.004)
    s = v.scene(base)
    assert s.lace.friction == pytest.approx(0.6) and s.lace.link_mass == pytest.approx(0.016)
    assert s.lace.joint_damping == pytest.approx(0.0015) and s.shoe.friction == base.shoe.friction
    assert s.shoe.radius == pytest.approx(0.081)
    assert s.shoe.center[2] + s.shoe.radius == pytest.approx(base.shoe.center[2] + base.shoe.radius + 0.01)
    assert s.lace.anchor_z == pytest.approx(0.61) and s.lace.anchor_y == pytest.approx(0.056)
    assert Variation(keypoint_noise=0.01).scene(base) is base        # the camera alone builds no new scene


def test_bad_randomizations_are_clear_errors(tmp_path):
    with pytest.raises(ConfigError, match=r"randomization.friction = 1.5: must be <= 0.9"):
        Randomization.resolve(_yaml(tmp_path, "friction: 1.5"))
    with pytest.raises(ConfigError, match="'frction' is unknown"):
        Randomization.resolve(_yaml(tmp_path, "frction: 0.1"))
    with pytest.raises(FileFormatError, match="shipped: .*'default'"):
        Randomization.resolve("nosuch")
    with pytest.raises(ConfigError, match="expected None, a Randomization"):
        Randomization.resolve(3)
    with pytest.raises(ConfigError, match="keypoint_noise = nan"):
        Variation(keypoint_noise=float("nan"))
    # the scene cannot hold anchors 2 x 0.04 m apart: the 55 keypoints no longer fit on laces and connector
    with pytest.raises(ConfigError, match="randomization narrow: at the ends of its ranges .*keypoints"):
        Randomization(anchor_spacing=0.02, name="narrow").check(SceneConfig())
    assert set(shipped_randomizations()) >= {"default", "physics", "shoe", "perception"}
    default = Randomization.load("default")
    assert default.name == "default" and all(v > 0 for v in default.ranges.values())
    parts = [Randomization.load(n).ranges for n in ("physics", "shoe", "perception")]
    assert {k: max(p[k] for p in parts) for k in default.ranges} == default.ranges      # default is all three


def _yaml(tmp_path, text):
    path = tmp_path / "r.yaml"
    path.write_text(text + "\n")
    return path


def test_the_camera_estimate_is_noisy_fills_in_what_it_missed_and_moves_the_lace_points(mujoco):
    obs = mujoco.reset(None)
    assert sensed(obs, mujoco, None, 0) == (obs, mujoco)
    assert sensed(obs, mujoco, Variation(), 0) == (obs, mujoco)
    noisy = Variation(keypoint_noise=0.003, seed=5)
    seen, system = sensed(obs, mujoco, noisy, 2)
    err = seen.keypoints - obs.keypoints
    assert isinstance(system, SensedSystem) and 0.0027 < err.std() < 0.0033 and abs(err.mean()) < 0.0005
    assert np.array_equal(sensed(obs, mujoco, noisy, 2)[0].keypoints, seen.keypoints)       # from (seed, t)
    assert not np.array_equal(sensed(obs, mujoco, noisy, 3)[0].keypoints, seen.keypoints)
    assert np.array_equal(seen.gripper_positions, obs.gripper_positions)      # the arms are known exactly
    # lace points carry the keypoints' error: at keypoint 10 (on the left lace), exactly its error
    g = mujoco.geometry
    s = g.lace_length - g.keypoint_u[10]
    assert np.allclose(system.point_on_lace("left", s).position - mujoco.point_on_lace("left", s).position, err[10])
    # without noise, a missing keypoint is the chord between its visible neighbours
    seen, _ = sensed(obs, mujoco, Variation(keypoint_drop=0.5, seed=1), 0)
    moved = np.flatnonzero(np.any(seen.keypoints != obs.keypoints, axis=1))
    kept = np.setdiff1d(np.arange(len(obs.keypoints)), moved)
    assert 10 < len(moved) < 45
    k = next(k for k in moved if 0 < k < len(obs.keypoints) - 1 and k - 1 in kept and k + 1 in kept)
    assert np.allclose(seen.keypoints[k], 0.5 * (obs.keypoints[k - 1] + obs.keypoints[k + 1]))


def test_the_policy_sees_the_camera_and_the_simulator_the_draw(mujoco):
    demo = Demonstration.load("mujoco-closed-loop")
    task, policy, ic = demo.task(1), demo.policy(1), load_condition_set("benchmark")[0]
    exact = rollout(mujoco, policy, ic, task=task)
    cam = Variation(keypoint_noise=0.005, seed=3)
    seen = rollout(mujoco, policy, ic, task=task, variation=cam)
    assert np.array_equal(exact.observations[0].y, seen.observations[0].y)         # same start, true obs kept
    assert not np.allclose(exact.moves[0], seen.moves[0])                           # aimed from the estimate
    assert np.array_equal(rollout(mujoco, policy, ic, task=task, variation=cam).moves, seen.moves)
    assert seen.meta["variation"]["keypoint_noise"] == 0.005 and "variation" not in exact.meta
    # through an executor, a draw that changes the physics runs on a system built for it
    heavy = Variation(lace_friction=1.25, link_mass=1.2)
    with SerialExecutor(system=mujoco) as ex:
        out = dict(ex.run([Job(0, policy, ic, task, variation=heavy), Job(1, policy, ic, task)]))
    assert out[0].trajectory.meta["scene"]["lace"]["friction"] == pytest.approx(0.625)
    assert out[0].trajectory.meta["scene"]["lace"]["link_mass"] == pytest.approx(0.024)
    assert out[1].trajectory.meta["scene"]["lace"]["friction"] == 0.5
    assert not np.allclose(out[0].trajectory.observations[-1].y, out[1].trajectory.observations[-1].y)
    assert np.array_equal(out[1].trajectory.observations[-1].y, exact.observations[-1].y)


def test_evaluate_randomized_records_each_draw_and_repeats_from_its_seed(mujoco, tmp_path):
    conds = load_condition_set("heldout")[:3]
    with SerialExecutor(system=mujoco) as ex:
        a = evaluate("mujoco-closed-loop", conds, executor=ex, randomization="default", seed=4)
        b = evaluate("mujoco-closed-loop", conds, executor=ex, randomization="default", seed=4)
        plain = evaluate("mujoco-closed-loop", conds, executor=ex)
    assert a.outcomes() == b.outcomes() and a.outcomes() != plain.outcomes()
    assert [e.variation for e in a.episodes] == [v.summary() for v in variations(Randomization.load("default"), 4, 3)]
    assert a.summary()["randomization"]["name"] == "default" and a.summary()["randomization"]["seed"] == 4
    a.to_json(tmp_path / "r.json")
    back = Results.from_json(tmp_path / "r.json")
    assert back.randomization == a.randomization and back.episodes[0].variation == a.episodes[0].variation
    assert "randomization" not in plain.summary() and plain.episodes[0].variation is None
    assert results_name("p", 1, "heldout", ("default", 4)) == "p-stage1-heldout-randomized-default-4"


@pytest.mark.slow
def test_a_randomized_episode_from_a_branch_point_is_the_episode_from_reset():
    """MuJoCo, 6 moves (the lift and two of stage 2), a draw of physics and camera: the continuation sees the
    noise it would have seen from reset, on the system built for its draw."""
    d = Demonstration.load("mujoco-closed-loop")
    short = Demonstration("short-tie", d.full_policy.truncated(6), d.stages[:6], "mujoco")
    task, policy, cond = short.task(2), short.policy(2), load_condition_set("benchmark")[0]
    v = WIDE.draw(11)
    branch = branch_for(policy, 4, cond, task, v)
    assert branch != branch_for(policy, 4, cond, task) and branch != branch_for(policy, 4, cond, task, WIDE.draw(12))
    with SerialExecutor("mujoco") as ex:
        reset = dict(ex.run([Job(0, policy, cond, task, variation=v)]))[0].trajectory
        first, again = (dict(ex.run([Job(i, policy, cond, task, branch=branch, variation=v)]))[i] for i in (1, 2))
    assert (first.branch, again.branch) == ("made", "reused")
    for out in (first, again):
        t = out.trajectory
        assert len(t.observations) == len(reset.observations) == 7
        assert all(np.array_equal(x.y, y.y) for x, y in zip(t.observations, reset.observations))


@pytest.mark.slow
def test_a_randomized_search_draws_per_generation_and_checkpoints_its_ranges(tmp_path):
    cfg = SearchConfig(popsize=2, generations=1, seed=3, sigma0=0.005)
    search = CMAPolicySearch("mujoco-open-loop", stage=1, samples=2, cost="default",
                             executor="serial", config=cfg, out=tmp_path / "s", randomization="physics")
    assert search.variations_for(0) == variations(Randomization.load("physics"), 3, 2, stream=1)
    assert search.variations_for(0) != search.variations_for(1)
    search.run(progress=None)
    assert search.history[-1].evaluations == 4
    plain = CMAPolicySearch("mujoco-open-loop", stage=1, samples=2, executor="serial", config=cfg,
                            out=tmp_path / "s")
    with pytest.raises(lacectl.LacectlError, match="randomization"):
        plain.run(resume=True, progress=None)
