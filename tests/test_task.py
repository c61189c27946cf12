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
    for bad, match in (({3: 4}, "stage 3"), ({1: 0}, "after 0 moves"), ({1: 2.5}, "after 2.5")):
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


def test_the_loop_refuses_a_step_after_the_end(system):
    loop = EpisodeLoop(system, Task(moves=1))
    loop.start()
    loop.step(AWAY)
    assert loop.done
    with pytest.raises(RuntimeError, match="start"):
        loop.step(AWAY)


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
