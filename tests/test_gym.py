"""The Gymnasium env: passes gymnasium's own checker; a step is a move; seeding through reset(seed=)."""
import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import lacectl.envs  # noqa: F401  importing it registers lacectl/Shoe-v0


@pytest.fixture(scope="module")
def env():
    e = gymnasium.make("lacectl/Shoe-v0", stage=1)      # registered by name on import
    yield e
    e.close()


def test_env_passes_the_gymnasium_checker(env):
    check_env(env.unwrapped, skip_render_check=True)


def test_seeding_and_the_demonstration_as_actions(env, demo):
    a, _ = env.reset(seed=7)
    b, _ = env.reset(seed=7)
    c, _ = env.reset(seed=8)
    assert np.array_equal(a, b) and not np.array_equal(a, c) and a.shape == (183,)
    obs, info = env.reset(options={"condition": 3})       # benchmark condition 3: open loop lifts both
    assert info["condition"] == "benchmark-3"
    rewards = []
    for t in range(4):
        obs, r, terminated, truncated, info = env.step(demo.full_policy.params[t].reshape(8).astype(np.float32))
        rewards.append(r)
        assert terminated == (t == 3) and not truncated
    assert info["success"] == {1: True} and info["contacts"] > 0
    assert all(r < 0 for r in rewards)
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(8, dtype=np.float32))
    env.reset(seed=0)
    with pytest.raises(ValueError, match="non-finite"):
        env.step(np.full(8, np.nan, dtype=np.float32))
