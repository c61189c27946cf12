"""Both parameterizations: flat vectors that round-trip, clear errors, and how their targets react to the laces."""
import numpy as np
import pytest

import lacectl
from lacectl import ClosedLoopPolicy, Demonstration, InitialCondition, OpenLoopPolicy, PolicyError
from lacectl.task.task import Task


@pytest.fixture(scope="module")
def closed():
    return Demonstration.load("pybullet-closed-loop")


def test_open_loop_vector_round_trips_exactly(demo):
    pol = demo.full_policy
    assert isinstance(pol, OpenLoopPolicy) and pol.vector.shape == (15 * 8,)
    assert pol.names[:5] == ["m00.left.dx", "m00.left.dy", "m00.left.dz", "m00.left.dw", "m00.right.dx"]
    lo, hi = pol.bounds
    v = np.random.default_rng(0).uniform(lo, hi)
    again = pol.with_vector(v)
    assert np.array_equal(again.vector, v) and again.with_vector(pol.vector) == pol
    assert [m.name for m in again.moves] == pol.move_names


def test_closed_loop_vector_round_trips_exactly(closed):
    pol = closed.full_policy
    assert isinstance(pol, ClosedLoopPolicy) and pol.vector.shape == (10 * len(pol),)
    assert pol.names[5:10] == ["m00.right.ox", "m00.right.oy", "m00.right.oz", "m00.right.dw", "m00.right.p"]
    lo, hi = pol.bounds
    assert hi[4] == pytest.approx(1.3) and lo[4] == 0.0
    v = np.random.default_rng(1).uniform(lo, hi)
    assert np.array_equal(pol.with_vector(v).vector, v)
    assert pol.with_vector(v).laces == pol.laces


@pytest.mark.parametrize("name", ["pybullet-open-loop", "pybullet-closed-loop"])
def test_demonstration_file_round_trips(tmp_path, name):
    d = Demonstration.load(name)
    d.save(tmp_path / "d.yaml")
    again = Demonstration.load(str(tmp_path / "d.yaml"))
    assert again.full_policy == d.full_policy and again.stages == d.stages and again.kind == d.kind


def test_bad_vectors_are_clear_errors(demo, closed):
    pol = demo.full_policy
    with pytest.raises(PolicyError, match="expected 120 numbers"):
        pol.with_vector(np.zeros(119))
    v = pol.vector
    v[1] = np.nan
    with pytest.raises(PolicyError, match=r"m00.left.dy is nan"):
        pol.with_vector(v)
    v = closed.full_policy.vector
    v[4] = 2.0
    with pytest.raises(PolicyError, match=r"m00.left.p = 2.0 outside \[0.0, 1.3\]"):
        closed.full_policy.with_vector(v)
    with pytest.raises(PolicyError, match="laces"):
        ClosedLoopPolicy(np.zeros((1, 2, 5)), [("left", "middle")])


@pytest.mark.slow
def test_closed_loop_demo_commands_the_open_loop_targets_from_nominal(system, demo, closed):
    ends = demo.stage_ends(1)
    a = lacectl.rollout(system, demo.policy(1), None, task=Task(ends))
    b = lacectl.rollout(system, closed.policy(1), None, task=Task(ends))
    ta = np.array([o.targets for o in a.observations])
    tb = np.array([o.targets for o in b.observations])
    np.testing.assert_allclose(ta, tb, atol=1e-5)
    assert b.success == {1: True}


@pytest.mark.slow
def test_closed_loop_targets_follow_the_lace_and_open_loop_ones_do_not(system, demo, closed):
    shifted = InitialCondition(np.array([[0, 0.02, 0, 0, 0, 0], [0, 0, 0, 0, 0, 0]]), "left lace +2 cm in y")
    moves = {}
    for ic in (None, shifted):
        obs = system.reset(ic)
        moves[ic is None] = (closed.full_policy.act(obs, 0, system).array, demo.full_policy.act(obs, 0, system).array)
    (cl_nom, ol_nom), (cl_shift, ol_shift) = moves[True], moves[False]
    assert np.array_equal(ol_nom, ol_shift)                     # open loop: blind to the lace
    d = cl_shift - cl_nom
    assert d[0, 1] == pytest.approx(0.02, abs=0.004)             # left gripper follows its lace in y
    np.testing.assert_allclose(d[1], 0, atol=1e-3)               # right lace did not move
    with pytest.raises(PolicyError, match="needs the system"):
        closed.full_policy.act(obs, 0)
