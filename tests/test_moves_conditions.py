import numpy as np
import pytest

import lacectl
from lacectl import LacectlError, InitialCondition, Move, load_condition_set, sample_conditions
from lacectl.task.conditions import ROTATION_RANGE, TRANSLATION_RANGE
from lacectl.controllers.demonstration import Demonstration
from lacectl.errors import MoveError


@pytest.mark.parametrize("array, message", [
    (np.zeros(7), "expected shape (2, 4) or (8,)"),
    ([[0, 0, 0, np.nan], [0, 0, 0, 0]], "non-finite"),
    ([[0, np.inf, 0, 0], [0, 0, 0, 0]], "non-finite"),
    ([[0, 0, 0, 0], [0, 0, 0.7, 0]], "right dz = 0.7 exceeds"),
    ([[0, 0, 0, -0.5], [0, 0, 0, 0]], "left dw = -0.5 exceeds"),
])
def test_bad_moves_are_rejected(array, message):
    with pytest.raises(MoveError) as e:
        Move(array)
    assert message in str(e.value)


def test_move_round_trip():
    m = Move.from_arms([0.1, 0, 0, 0.01], [0, -0.2, 0.05, 0])
    assert Move(m.vector) == m
    assert m.vector.shape == (8,)


def test_sampler_ranges_and_seeding():
    a = sample_conditions(500, seed=7)
    b = sample_conditions(500, seed=7)
    c = sample_conditions(500, seed=8)
    A = np.stack([x.offsets for x in a])
    assert np.array_equal(A, np.stack([x.offsets for x in b]))
    assert not np.array_equal(A, np.stack([x.offsets for x in c]))
    assert np.abs(A[..., :3]).max() <= TRANSLATION_RANGE and np.abs(A[..., 3:]).max() <= ROTATION_RANGE
    # all of the range is used, independently for the two laces
    assert np.abs(A[..., :3]).max() > 0.95 * TRANSLATION_RANGE
    assert abs(np.corrcoef(A[:, 0, 1], A[:, 1, 1])[0, 1]) < 0.15


def test_shipped_condition_sets():
    bench, held = load_condition_set("benchmark"), load_condition_set("heldout")
    assert len(bench) == len(held) == 100
    B = np.stack([x.offsets for x in bench])
    assert not np.allclose(B, np.stack([x.offsets for x in held]))
    from lacectl.task.conditions import SET_SEEDS
    regen = np.stack([x.offsets for x in sample_conditions(100, SET_SEEDS["benchmark"])])
    assert np.allclose(B, regen, atol=1e-6)
    with pytest.raises(LacectlError, match="named sets"):
        load_condition_set("benchmarks")


def test_bad_condition_shape():
    with pytest.raises(ValueError, match=r"expected shape \(2, 6\)"):
        InitialCondition(np.zeros(6))


def test_demonstration_data():
    demo = Demonstration.load("pybullet-open-loop")
    assert len(demo.full_policy) == 15 and demo.stage_ends(1) == {1: 4}
    assert demo.stage_ends("all") == {1: 4, 2: 15}
    sparse = Demonstration.load("pybullet-open-loop-sparse7")
    assert sparse.stage_ends(1) == {1: 7}
    # the same path, cut into more moves
    np.testing.assert_allclose(sparse.policy(1).params.sum(axis=0), demo.policy(1).params.sum(axis=0),
                               atol=1e-12)
    with pytest.raises(LacectlError, match="built-ins"):
        Demonstration.load("nope")


def test_unknown_backend_lists_installed():
    with pytest.raises(ValueError) as e:
        lacectl.make_system("gazebo")
    assert "unknown backend 'gazebo'" in str(e.value) and "pybullet" in str(e.value)
