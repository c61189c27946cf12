"""The task layer and the one episode loop: stages judged where they end, every failure kept, the
Gymnasium env and rollout() the same loop; where the backend comes from; condition sets by name."""
import gymnasium
import numpy as np
import pytest

import lacectl
import lacectl.envs  # noqa: F401  registers lacectl/Shoe-v0
from lacectl import Demonstration, Move, OpenLoopPolicy, Task
from lacectl.errors import BackendMismatchError, ConfigError
from lacectl.run.evaluation import evaluate
from lacectl.run.executors import SerialExecutor
from lacectl.run.rollout import EpisodeLoop, rollout
from lacectl.sim import spec
from lacectl.sim.backends import agreed_backend
from lacectl.task.conditions import resolve_conditions, sample_conditions
from lacectl.task.cost import DIVERGED_COST, DemonstrationCost

AWAY = Move(np.array([[0.0, -0.05, 0.0, 0.0], [0.0, 0.05, 0.0, 0.0]]), "away")   # nothing lifted


def test_a_task_says_where_each_stage_ends_and_refuses_nonsense():
    t = Task({1: 4, 2: 12})
    assert t.moves == 12 and t.ending_after(4) == [1] and t.ending_after(12) == [2] and t.ending_after(5) == []
    assert Task(moves=3).stage_ends == {} and Task({1: 2}, moves=5).moves == 5
    for bad, match in (({9: 4}, "stage 9"), ({1: 0}, "after 0 moves"), ({1: 2.5}, "after 2.5")):
        with pytest.raises(ConfigError, match=match):
            Task(bad)
    with pytest.raises(ConfigError, match="moves = 2"):
        Task({1: 4}, moves=2)
    with pytest.raises(ConfigError, match="stage_ends or a number of moves"):
        Task()
    assert Task.for_policy(OpenLoopPolicy([AWAY] * 3)).moves == 3      # a bare policy: its moves, no stage


def test_reward_is_minus_the_cost_and_worst_where_the_state_blew_up():
    refs = np.zeros((1, 3, spec.OBS_DIM))
    t = Task({1: 2}, cost=DemonstrationCost(refs))
    y = np.full(spec.OBS_DIM, 0.1)
    assert t.reward(y, 1) == pytest.approx(-spec.OBS_DIM * 0.01)
    assert t.reward(y, 7) == pytest.approx(-spec.OBS_DIM * 0.01)     # past the horizon: the final states
    assert t.reward(np.full(spec.OBS_DIM, np.nan), 1) == -DIVERGED_COST
    assert Task({1: 2}).reward(y, 1) == 0.0


@pytest.mark.slow
def test_every_failure_is_kept_in_order(system):
    """A run that misses stage 1 and then fails again reports both, the first one first."""
    class MissThenNaN:
        def reset(self, obs, system):
            pass

        def act(self, obs, t, system):
            return AWAY if t == 0 else np.full(8, np.nan)

    traj = rollout(system, MissThenNaN(), None, task=Task({1: 1}, moves=2))
    assert traj.success == {1: False} and len(traj.moves) == 1
    assert len(traj.failures) == 2
    assert traj.failures[0].startswith("stage 1: ") and "does not touch" in traj.failures[0]
    assert traj.failures[1].startswith("move 1: invalid move:") and "non-finite" in traj.failures[1]
    assert traj.failure == "; ".join(traj.failures) and not traj.succeeded


@pytest.mark.slow
def test_the_loop_refuses_a_step_after_the_end(system):
    loop = EpisodeLoop(system, Task(moves=1))
    loop.start()
    loop.step(AWAY)
    assert loop.done
    with pytest.raises(RuntimeError, match="start"):
        loop.step(AWAY)


@pytest.mark.slow
def test_the_gymnasium_env_runs_the_same_loop_as_rollout(system, demo):
    """The same moves through the env and through rollout() give bitwise the same observations and verdicts."""
    env = gymnasium.make("lacectl/Shoe-v0", stage=1).unwrapped
    try:
        cond = lacectl.load_condition_set("benchmark")[3]
        env.reset(options={"condition": cond})
        for t in range(4):
            _, _, done, _, info = env.step(demo.full_policy.params[t].reshape(8))
        traj = rollout(system, demo.policy(1), cond, task=demo.task(1))
        assert done and info["success"] == traj.success == {1: True}
        assert np.array_equal(env.loop.trajectory.y, traj.y)
    finally:
        env.close()


def test_the_backend_comes_from_what_the_data_record():
    assert agreed_backend() == "pybullet"
    assert agreed_backend(None, dataset="mujoco") == "mujoco"
    assert agreed_backend("mujoco", cost="", executor="mujoco") == "mujoco"
    with pytest.raises(BackendMismatchError, match="dataset was recorded on backend 'mujoco'.*'pybullet'"):
        agreed_backend("pybullet", dataset="mujoco")
    with pytest.raises(BackendMismatchError, match="cost was recorded on backend 'pybullet'"):
        agreed_backend(None, executor="mujoco", cost="pybullet")


@pytest.mark.slow
def test_evaluate_refuses_a_demonstration_recorded_on_another_backend(system):
    mujoco_demo = Demonstration.load("mujoco-open-loop")
    with pytest.raises(BackendMismatchError, match="mujoco"):
        evaluate(mujoco_demo, 1, executor=SerialExecutor(system=system))
    # and an alias follows the executor's backend: 'open-loop' on a PyBullet executor is pybullet-open-loop
    res = evaluate("open-loop", 1, executor=SerialExecutor(system=system), cost=None)
    assert res.policy == "pybullet-open-loop" and res.backend == "pybullet"


def test_condition_sets_by_name_sample_and_list():
    name, conds = resolve_conditions("sample:3:7")
    assert name == "sample-7[:3]" and len(conds) == 3
    assert np.array_equal(conds[2].offsets, sample_conditions(3, 7)[2].offsets)
    assert resolve_conditions(sample_conditions(5, 9))[0] == "sample-9"        # a list keeps its label and seed
    assert resolve_conditions("12")[0] == "benchmark[:12]"
    for bad, match in (("sample:0:1", "sample:N:SEED"), ("sample:3", "sample:N:SEED"), ([], "empty")):
        with pytest.raises(ConfigError, match=match):
            resolve_conditions(bad)


def test_written_condition_sets_load_as_written(tmp_path):
    path = lacectl.write_condition_set(tmp_path / "mine.yaml", "mine", seed=5, n=4)
    name, conds = resolve_conditions(str(path))
    assert name == "mine" and [c.label for c in conds] == [f"mine-{i}" for i in range(4)]
    np.testing.assert_allclose(conds[1].offsets, sample_conditions(4, 5)[1].offsets, atol=1e-6)


def test_the_spec_names_every_entry_of_y_and_u(system):
    obs = system.reset()
    y = obs.y
    assert y.shape == (spec.OBS_DIM,) and len(spec.OBS_NAMES) == spec.OBS_DIM and len(spec.ACT_NAMES) == spec.ACT_DIM
    np.testing.assert_array_equal(y[spec.KEYPOINTS], obs.keypoints.reshape(-1))
    for arm in (0, 1):
        np.testing.assert_array_equal(y[spec.GRIPPER_POSITION[arm]], obs.gripper_positions[arm])
        R = obs.gripper_rotations[arm]
        np.testing.assert_array_equal(y[spec.GRIPPER_ROTATION[arm]], np.r_[R[:, 0], R[:, 1]])
    assert spec.OBS_NAMES[spec.GRIPPER_POSITION[1].start] == "right_gripper.x"
    assert spec.ACT_NAMES == [f"{a}.{f}" for a in ("left", "right") for f in ("dx", "dy", "dz", "dw")]


class _Keypoints:
    def __init__(self, keypoints):
        self.keypoints = keypoints


def test_the_first_throw_is_judged_by_linking_near_the_shoe(system):
    """Stage 2's check on hand-built laces over this shoe: wrapped once passes, crossed once and untouched
    do not, and a wrap lifted far above the shoe is not a throw at the shoe."""
    from knot_curves import two_laces
    from lacectl.task.knots import whole_lace
    judge = lambda kp: Task.judge(2, system, _Keypoints(kp))  # noqa: E731
    top = system.scene.shoe.center[2] + system.scene.shoe.radius
    wrapped = whole_lace(*two_laces(turns=1.0, shoe_top=top))
    assert judge(wrapped) == (True, "")
    for turns in (0.0, 0.5):
        ok, why = judge(whole_lace(*two_laces(turns=turns, shoe_top=top)))
        assert not ok and why.startswith("no first throw: the laces wind round each other by |Lk| = ")
    ok, why = judge(wrapped + [0.0, 0.0, 0.5])
    assert not ok and "not at the shoe" in why
    assert Task.settle(2) > 0 and Task.settle(1) == 0


@pytest.mark.slow
def test_a_stage_that_settles_is_judged_after_the_hold(system):
    """The grippers hold still before stage 2 is judged: the episode's last observation is after the hold."""
    traj = rollout(system, OpenLoopPolicy([AWAY]), None, task=Task({2: 1}))
    assert traj.success == {2: False} and "no first throw" in traj.failure
    res_time = traj.sim_time[0]
    plain = rollout(system, OpenLoopPolicy([AWAY]), None, task=Task(moves=1))
    assert res_time == pytest.approx(plain.sim_time[0] + Task.settle(2), abs=2 * system.info.timestep)
    assert not np.array_equal(traj.observations[-1].keypoints, plain.observations[-1].keypoints)


def test_failures_are_grouped_by_where_they_happened():
    from lacectl.run.evaluation import EpisodeResult, Results
    both = ("stage 1: left gripper does not touch the left lace; move 8: simulation diverged: right lace broke "
            "its joint limit: a joint at 1.50 rad, limit 1.0 rad")
    eps = [EpisodeResult(0, "c0", {1: False, 2: False}, both, None, None, 0, 0, 12, 0, ""),
           EpisodeResult(1, "c1", {1: True, 2: False}, "stage 2: no first throw: |Lk| = 0.09", None, None, 0, 0, 12, 0,
                         ""),
           EpisodeResult(2, "c2", {1: True, 2: True}, "", None, None, 0, 0, 12, 0, "")]
    r = Results("p", "open-loop", "all", "benchmark", "pybullet", "serial", 1, 1.0, eps)
    assert r.failures_by_stage() == {
        "during a move": {"simulation diverged: right lace broke its joint limit: a joint at # rad, limit # rad": 1},
        "stage 1": {"left gripper does not touch the left lace": 1},
        "stage 2": {"no first throw: |Lk| = #": 1}}
    assert r.successes() == 1 and r.successes(1) == 2 and sum(r.failures().values()) == 3


def test_a_run_past_100_n_or_005_rad_is_unsound_and_counted():
    from lacectl.run.evaluation import EpisodeResult, Results
    from lacectl.task.success import SOUND_EXCESS, SOUND_FORCE

    def ep(i, force, excess):
        return EpisodeResult(i, f"c{i}", {1: True}, "", None, None, 0, 0, 4, 0, "", max_grip_force=force,
                             max_joint_excess=excess)
    eps = [ep(0, SOUND_FORCE, SOUND_EXCESS), ep(1, 100.5, 0.0), ep(2, 20.0, 0.051), ep(3, None, None)]
    assert [e.sound for e in eps] == [True, False, False, True]     # at the limits is sound; unmeasured counts
    assert all(e.succeeded for e in eps)                              # soundness is its own verdict
    r = Results("p", "open-loop", "1", "benchmark", "mujoco", "serial", 1, 1.0, eps)
    assert r.summary()["unsound"] == 2
