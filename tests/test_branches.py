"""Branch points: a stage searched alone continues every candidate from the earlier stages' saved state, with
the results of running it from reset (bitwise on MuJoCo), and a condition whose earlier stages failed is reported,
not searched on. Real MuJoCo, a 6-move tie (the lift, then two moves of stage 2) to keep it short."""
from collections import deque

import numpy as np
import pytest

from lacectl import Demonstration
from lacectl.errors import ConfigError
from lacectl.run.branches import Branch, branch_for
from lacectl.run.executors import Job, SerialExecutor, take_job
from lacectl.search import CMAPolicySearch, SearchConfig
from lacectl.task.conditions import load_condition_set
from lacectl.task.cost import DemonstrationCost, ThrowCost
from lacectl.task.task import Task

LIFTS, MISSES = 0, 4        # MuJoCo's open-loop demonstration lifts both laces from benchmark-0, not from benchmark-4


@pytest.fixture(scope="module")
def short():
    """MuJoCo's open-loop demonstration cut after two moves of stage 2."""
    d = Demonstration.load("mujoco-open-loop")
    return Demonstration("short-tie", d.full_policy.truncated(6), d.stages[:6], "mujoco")


@pytest.fixture(scope="module")
def mujoco():
    with SerialExecutor("mujoco") as ex:
        yield ex


def _nudged(policy, k, scale=0.004):
    """The policy with its stage-2 moves (after move 4) nudged by seed k."""
    v = policy.vector
    v[32:] += np.random.default_rng(k).normal(0.0, scale, v.size - 32)
    return policy.with_vector(np.clip(v, *policy.bounds))


def _same_episode(a, b):
    return (len(a.observations) == len(b.observations) and a.success == b.success and a.failures == b.failures
            and all(np.array_equal(x.y, y.y) for x, y in zip(a.observations, b.observations)))


@pytest.mark.slow
def test_an_episode_from_a_branch_point_is_the_episode_from_reset(short, mujoco):
    task, cond = short.task(2), load_condition_set("benchmark")[LIFTS]
    policies = [_nudged(short.policy(2), k) for k in range(3)]
    branch = branch_for(policies[0], 4, cond, task)
    assert all(branch_for(p, 4, cond, task) == branch for p in policies)     # the first 4 moves are shared
    reset = dict(mujoco.run([Job(i, p, cond, task) for i, p in enumerate(policies)]))
    branched = dict(mujoco.run([Job(i, p, cond, task, branch=branch) for i, p in enumerate(policies)]))
    assert [branched[i].branch for i in range(3)] == ["made", "reused", "reused"]
    for i in range(3):
        assert _same_episode(reset[i].trajectory, branched[i].trajectory), i
        assert len(branched[i].trajectory.records) == 6 and branched[i].trajectory.success[1]
    assert not _same_episode(reset[0].trajectory, reset[1].trajectory)      # the nudges matter


def test_a_failed_earlier_stage_ends_the_episode_at_the_branch_point(short, mujoco):
    task, cond = short.task(2), load_condition_set("benchmark")[MISSES]
    p = short.policy(2)
    jobs = [Job(i, p, cond, task, branch=branch_for(p, 4, cond, task)) for i in range(2)]
    out = dict(mujoco.run(jobs))
    for i, how in enumerate(("made", "reused")):
        traj = out[i].trajectory
        assert out[i].branch == how and len(traj.records) == 4
        assert traj.success == {1: False, 2: False} and traj.failures[0].startswith("stage 1: ")


def test_the_scheduler_keeps_a_workers_branch_points_with_it():
    a, b = Branch("a", 4), Branch("b", 4)
    queue = deque(Job(i, None, None, None, branch=br) for i, br in enumerate([a, a, b, b]))
    mine, theirs = set(), set()
    assert take_job(queue, mine, [theirs]).index == 0 and mine == {"a"}
    assert take_job(queue, theirs, [mine]).index == 2 and theirs == {"b"}     # not a: the other worker made it
    assert take_job(queue, theirs, [mine]).index == 3                         # its own, though a's job is first
    assert take_job(queue, theirs, [mine]).index == 1 and theirs == {"a", "b"}   # nothing else left: it remakes a
    plain = deque(Job(i, None, None, None) for i in range(3))
    assert take_job(plain, set(), [{"x"}]).index == 0


def test_a_job_with_a_branch_point_keeps_poses_per_move_only():
    with pytest.raises(ConfigError, match="pose_every = 0.1 with a branch point"):
        Job(0, None, None, None, pose_every=0.1, branch=Branch("a", 4))


def _cost(short, mujoco):
    ((_, out),) = mujoco.run([Job(0, short.policy(2), None, short.task(2))])
    out.trajectory.success = {1: True, 2: True}      # stage 2 is cut short here: any run serves as the reference
    out.trajectory.failures = []
    return DemonstrationCost.from_trajectories([out.trajectory], {"backend": "mujoco", "stage": "2"})


@pytest.mark.slow
def test_a_stage_searched_from_branch_points_is_the_search_from_reset(short, mujoco):
    """Same fitness, candidate for candidate; the condition whose lift fails is counted, not searched on."""
    cost = _cost(short, mujoco)
    bench = load_condition_set("benchmark")
    conds = [bench[LIFTS], bench[MISSES]]

    def search(branch_points, executor):
        return CMAPolicySearch(short, stage=2, only_stage=True, branch_points=branch_points, conditions=conds,
                               cost=cost, executor=executor, failure_penalty=1.0,
                               config=SearchConfig(popsize=3, generations=2, seed=5, sigma0=0.004)).run(progress=None)
    with SerialExecutor("mujoco") as fresh:                 # its own worker, so its branch points are this search's
        a = search(True, fresh)
        points = fresh._runner.branches
        assert (points.made, points.reused) == (2, 10)      # 2 conditions' lifts run once; 12 episodes served
    b = search(False, mujoco)
    assert a.x0.size == 16 and np.array_equal(a.x0, short.policy(2).vector[32:])     # only stage 2's moves
    assert a.checkpoint.told and all(np.array_equal(f, g) for f, g in zip(a.checkpoint.told, b.checkpoint.told))
    assert [g.skipped for g in a.history] == [1, 1] == [g.skipped for g in b.history]
    assert len(set(a.checkpoint.told[0])) == 3          # the candidates were told apart by the condition that lifts
    best = a.best_demonstration("best")
    assert np.array_equal(best.full_policy.vector[:32], short.policy(2).vector[:32])
    assert np.array_equal(best.full_policy.vector[32:], a.best_x)


def test_only_stage_needs_an_earlier_stage_to_keep(short):
    with pytest.raises(ConfigError, match="no earlier stage to keep fixed"):
        CMAPolicySearch(short, stage=1, only_stage=True, executor="serial")
    with pytest.raises(ConfigError, match="name the stage to search"):
        CMAPolicySearch(short, stage="all", only_stage=True, executor="serial")


def test_a_search_scores_with_the_throw_cost_when_asked(short):
    s = CMAPolicySearch(short, stage=2, only_stage=True, cost="throw", executor="serial")
    assert isinstance(s.cost, ThrowCost) and s.fingerprint["cost"] == "throw" and s.fingerprint["fixed_moves"] == 4
    assert CMAPolicySearch(short, stage=2, executor="serial").cost.meta["stage"] == "2"    # shipped mujoco-stage2
    with pytest.raises(ConfigError, match="cost = 'knot': expected 'default', 'throw', 'throw:MARGIN', a Demonstr"):
        CMAPolicySearch(short, stage=2, cost="knot", executor="serial")
    s = CMAPolicySearch(short, stage=2, only_stage=True, cost="throw:0.2", require_sound=True, executor="serial")
    assert s.cost.margin == 0.2 and s.fingerprint["throw_margin"] == 0.2 and s.fingerprint["require_sound"]
    assert "throw_margin" not in CMAPolicySearch(short, stage=2, only_stage=True, cost="throw",
                                                 executor="serial").fingerprint  # old checkpoints still resume
    with pytest.raises(ConfigError, match="cost = 'throw:2'"):
        CMAPolicySearch(short, stage=2, cost="throw:2", executor="serial")


@pytest.mark.slow
def test_pybullets_branch_points_last_until_its_next_reset_and_are_made_again(demo):
    """PyBullet starts a new client at reset, where its saved states end: the branch point is made again, and a
    continuation from it is bitwise the one before (every continuation starts from a restore)."""
    policy, task = demo.policy(1).truncated(3), Task(moves=3)
    c0, c1 = load_condition_set("benchmark")[:2]
    b0, b1 = (branch_for(policy, 2, c, task) for c in (c0, c1))
    with SerialExecutor("pybullet") as ex:
        out = list(ex.run([Job(0, policy, c0, task, branch=b0), Job(1, policy, c0, task, branch=b0),
                           Job(2, policy, c1, task, branch=b1), Job(3, policy, c0, task, branch=b0)]))
    assert [o.branch for _, o in out] == ["made", "reused", "made", "made"]
    first, again, last = out[0][1].trajectory, out[1][1].trajectory, out[3][1].trajectory
    assert _same_episode(first, again) and _same_episode(first, last) and len(first.records) == 3
