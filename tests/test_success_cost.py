"""Topological tie check on hand-built curves, and the demonstration cost."""
import copy

import knot_curves as kc
import numpy as np
import pytest

from lacectl.errors import ConfigError
from lacectl.sim.scene import SceneConfig
from lacectl.task.cost import DIVERGED_COST, DemonstrationCost, ThrowCost
from lacectl.task.knots import whole_lace
from lacectl.run.trajectory import Trajectory
from lacectl.task.success import crossings, gauss_word, laces_wrap, shoe_top


def twisted_pair(half_turns, n=200, radius=0.05, length=1.0, handed=1):
    """Two strands wound round the z axis: `half_turns` crossings seen from the side."""
    t = np.linspace(0, 1, n)
    ang = np.pi / 2 + handed * np.pi * half_turns * t   # strands apart at both ends
    a = np.c_[radius * np.cos(ang), radius * np.sin(ang), length * t]
    b = np.c_[-radius * np.cos(ang), -radius * np.sin(ang), length * t]
    return a, b


def test_parallel_laces_do_not_cross():
    a = np.c_[np.zeros(20), np.full(20, -0.1), np.linspace(0, 1, 20)]
    b = a + [0, 0.2, 0]
    assert crossings(a, b, (1, 0, 0)) == [] and not laces_wrap(a, b, (1, 0, 0))


@pytest.mark.parametrize("half_turns", [1, 2, 3, 4])
def test_twisted_pair_crossing_count(half_turns):
    # seen along x, strands of a twist cross once per half turn
    a, b = twisted_pair(half_turns)
    cs = crossings(a, b, (1, 0, 0))
    assert len(cs) == half_turns
    assert len({c.sign for c in cs}) == 1           # a twist: all crossings alike
    assert laces_wrap(a, b, (1, 0, 0)) == (half_turns >= 2)


def test_handedness_flips_the_sign_and_alternates_over_under():
    a, b = twisted_pair(2, handed=1)
    c, d = twisted_pair(2, handed=-1)
    s1 = {x.sign for x in crossings(a, b, (1, 0, 0))}
    s2 = {x.sign for x in crossings(c, d, (1, 0, 0))}
    assert s1 == {-s for s in s2}
    code = gauss_word(a, b, (1, 0, 0))
    assert code.split()[0][0] != code.split()[1][0]      # over then under, as a twist goes
    assert code.count("+") + code.count("-") == 2


def test_a_single_crossing_is_not_a_wrap():
    a = np.c_[np.linspace(-1, 1, 10), np.zeros(10), np.zeros(10)]
    b = np.c_[np.zeros(10), np.linspace(-1, 1, 10), np.full(10, 0.1)]
    cs = crossings(a, b, (0, 0, 1))
    assert len(cs) == 1 and not cs[0].a_over
    assert gauss_word(a, b, (0, 0, 1)).startswith("U1")


class _Obs:
    def __init__(self, y):
        self._y = y

    @property
    def y(self):
        return self._y


def _traj(ys, ok=True):
    t = Trajectory(observations=[_Obs(y) for y in ys])
    t.success = {1: ok}
    return t


def test_cost_is_min_over_demonstrations(tmp_path):
    rng = np.random.default_rng(0)
    demos = [rng.normal(size=(5, 183)) for _ in range(3)]
    cost = DemonstrationCost.from_trajectories([_traj(d) for d in demos] + [_traj(demos[0] + 9, ok=False)])
    assert cost.references.shape == (3, 5, 183)
    assert cost(demos[1][2], 2) == 0.0
    y = demos[2][4] + 0.1
    assert cost(y, 4) == pytest.approx(min(np.sum((d[4] - y) ** 2) for d in demos))
    path = tmp_path / "cost.npz"
    cost.save(path)
    back = DemonstrationCost.load(path)
    assert np.array_equal(back.references, cost.references) and back.meta["n_demonstrations"] == 3
    with pytest.raises(ValueError, match="expected shape"):
        cost(np.zeros(10), 0)
    with pytest.raises(ValueError, match="t = 5"):
        cost(y, 5)
    with pytest.raises(ValueError, match="no successful"):
        DemonstrationCost.from_trajectories([_traj(demos[0], ok=False)])


def test_the_shoe_point_the_halves_share_is_not_a_crossing():
    # one real crossing seen from above (the left lace over the right); the halves also meet at the shoe,
    # which counted as a second crossing of the same sign when the left half ran from the shoe
    from types import SimpleNamespace
    from lacectl.task.success import tie_success
    left = np.array([[0, 0, 0], [1, 0, 0.1], [1, 1, 0.1], [-1, 1, 0.1]])    # shoe to tip
    right = np.c_[np.zeros(28), np.linspace(0, 2, 28), np.zeros(28)]       # shoe to tip
    seg = np.linspace(0, 1, 10)[:-1, None]
    left = np.concatenate([*(p + seg * (q - p) for p, q in zip(left[:-1], left[1:])), left[-1:]])[::-1]  # tip to shoe
    keypoints = np.r_[left, right[1:]]
    assert keypoints.shape == (55, 3) and (keypoints[27] == 0).all()
    assert len(crossings(left, right, (0, 0, 1))) == 1
    assert not tie_success(SimpleNamespace(keypoints=keypoints))


@pytest.mark.parametrize("turns, lo, hi", [(0.0, 0.9, 1.1), (0.5, 0.2, 0.5), (1.0, 0.0, 0.0), (2.0, 0.0, 0.0)])
def test_the_throw_cost_measures_how_far_a_throw_is_from_made(stage1, turns, lo, hi):
    """0 where stage 2's check passes (wrapped once or twice at the shoe top); about 1 for laces hanging apart;
    between for a single crossing; a throw made far from the shoe pays for the distance; NaN is divergence."""
    top = shoe_top(SceneConfig.from_dict(stage1.meta["scene"]))

    def ending_with(keypoints):
        t = copy.deepcopy(stage1)
        t.observations[-1].keypoints = keypoints
        return ThrowCost().of_episode(t)[0]
    lace = whole_lace(*kc.two_laces(turns, shoe_top=0.0)) + top
    assert lo <= ending_with(lace) <= hi
    if turns == 1.0:
        assert 0.9 < ending_with(lace + [0.0, 0.0, 0.3]) <= 2.0        # 0.3 m above the shoe top: 0.15 past the reach
        assert ending_with(lace * np.nan) == DIVERGED_COST
    assert ThrowCost().of_episode(stage1)[0] > 0.9                        # after the lift the laces are apart
    # a margin asks for more than the check: never cheaper, and a throw wrapped once (|Lk| < 0.98) that the
    # check passes still costs something when a margin of 0.5 asks for |Lk| >= 1.125
    margined = ThrowCost(0.5)
    t = copy.deepcopy(stage1)
    t.observations[-1].keypoints = lace
    assert margined.of_episode(t)[0] >= ThrowCost().of_episode(t)[0]
    if turns == 1.0:
        assert margined.of_episode(t)[0] > 0.1 and margined.meta == {"cost": "throw", "margin": 0.5}


@pytest.mark.parametrize("margin", [-0.1, 1.0, float("nan")])
def test_a_throw_margin_out_of_range_is_refused_naming_it(margin):
    with pytest.raises(ConfigError, match=f"throw margin = {margin}"):
        ThrowCost(margin)
