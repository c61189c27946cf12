"""The Gymnasium env as RL libraries use it: gymnasium's and Stable-Baselines3's checkers, every action in
the declared space (bounds included) on both backends, true observation bounds, residual actions, async
vector envs, a few PPO updates, and a trained agent evaluated like any other policy."""
import os
import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import lacectl
import lacectl.envs  # noqa: F401  importing it registers lacectl/Shoe-v0
from lacectl.envs import AgentPolicy
from lacectl.envs import shoe as shoe_module
from lacectl.errors import ConfigError, FileFormatError, MoveError
from lacectl.run.evaluation import evaluate
from lacectl.sim.spec import ACT_NAMES

BACKENDS = ("pybullet", "mujoco")


@pytest.fixture(scope="module")
def env():
    e = gymnasium.make("lacectl/Shoe-v0", stage=1)      # registered by name on import
    yield e
    e.close()


@pytest.fixture(scope="module")
def residual():
    e = gymnasium.make("lacectl/Shoe-v0", backend="mujoco", stage=1, action_mode="residual")
    yield e
    e.close()


@pytest.mark.slow
def test_env_passes_the_gymnasium_checker(env):
    check_env(env.unwrapped, skip_render_check=True)


@pytest.mark.slow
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
    assert info["success"] == {1: True} and info["is_success"] and info["contacts"] > 0
    assert all(r < 0 for r in rewards)
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(8, dtype=np.float32))
    env.reset(seed=0)
    with pytest.raises(ValueError, match="non-finite"):
        env.step(np.full(8, np.nan, dtype=np.float32))


def _episode(env, actions):
    """Step `actions` from a seeded reset; every observation must lie in the declared space."""
    obs, _ = env.reset(seed=1)
    assert env.observation_space.contains(obs)
    infos = []
    for a in actions:
        obs, r, terminated, truncated, info = env.step(a)
        assert env.observation_space.contains(obs) and np.isfinite(r) and not truncated
        infos.append(info)
        if terminated:
            break
    return infos


@pytest.mark.slow
@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("mode", ["move", "residual"])
def test_every_action_in_the_declared_space_runs_bounds_included(backend, mode):
    """low, high (float32 and float64) and random samples: all executed, none refused (the float32 bound 0.2
    is 0.200000003 > 0.2, which the Move check refused before)."""
    env = gymnasium.make("lacectl/Shoe-v0", backend=backend, stage=1, action_mode=mode)
    try:
        space = env.action_space
        space.seed(0)
        assert space.dtype == np.float32
        if mode == "residual":
            assert np.array_equal(space.low, -np.ones(8)) and np.array_equal(space.high, np.ones(8))
        actions = [space.high, space.low.astype(np.float64), space.sample(), space.sample().astype(np.float64)]
        infos = _episode(env, actions)
        assert len(infos) == 4 and "is_success" in infos[-1]
        if mode == "move":      # the bound itself, as the Move limits in float64
            assert np.array_equal(infos[0]["move"], [0.5, 0.5, 0.5, 0.2] * 2)
            assert np.array_equal(infos[1]["move"], [-0.5, -0.5, -0.5, -0.2] * 2)
    finally:
        env.close()


def test_an_action_outside_the_space_is_an_error_naming_the_entry(residual):
    env = gymnasium.make("lacectl/Shoe-v0", backend="mujoco", stage=1)
    try:
        env.reset(seed=0)
        high = env.action_space.high
        a = high.copy()
        a[3] = np.nextafter(high[3], np.float32(1))           # one float32 step past the bound
        with pytest.raises(MoveError, match=r"action\[3\] \(left.dw\) = 0.2000000\d* is outside the action space "
                                            r"\[-0.2, 0.2\]"):
            env.step(a)
        b = np.zeros(8)
        b[6] = -0.5000001
        with pytest.raises(MoveError, match=r"action\[6\] \(right.dz\) = -0.5000001 is outside"):
            env.step(b)
        assert env.unwrapped.loop.t == 0       # refused actions leave the episode as it was
        env.step(np.zeros(8))
        assert env.unwrapped.loop.t == 1
    finally:
        env.close()
    residual.reset(seed=0)
    with pytest.raises(MoveError, match=r"action\[0\] \(left.dx\) = 1.01 is outside the action space \[-1, 1\] "
                                        r"\(action_mode 'residual'\)"):
        residual.step(np.r_[1.01, np.zeros(7)])
    assert ACT_NAMES[3] == "left.dw"


def test_bad_env_arguments_are_named():
    with pytest.raises(ConfigError, match="action_mode = 'absolute'"):
        gymnasium.make("lacectl/Shoe-v0", backend="mujoco", action_mode="absolute")
    with pytest.raises(ConfigError, match=r"residual_range = -0.1: expected a positive number"):
        gymnasium.make("lacectl/Shoe-v0", backend="mujoco", action_mode="residual", residual_range=-0.1)
    with pytest.raises(ConfigError, match="the demonstration 'mujoco-closed-loop' is closed-loop"):
        gymnasium.make("lacectl/Shoe-v0", demonstration="mujoco-closed-loop", action_mode="residual")


@pytest.mark.slow
def test_residual_actions_are_moves_around_the_demonstration(residual):
    """Action 0 replays the demonstration bitwise; +-1 moves each entry by exactly the stated range."""
    demo = lacectl.Demonstration.load("mujoco-open-loop")
    plain = gymnasium.make("lacectl/Shoe-v0", backend="mujoco", stage=1)
    try:
        cond = {"condition": 5, "condition_set": "heldout"}
        y0, info = residual.reset(options=cond)
        assert info["condition"] == "heldout-5"
        y1, _ = plain.reset(options=cond)
        for t in range(4):
            ra = residual.step(np.zeros(8, dtype=np.float32))
            pa = plain.step(demo.full_policy.params[t].reshape(8))
            assert np.array_equal(ra[0], pa[0]) and ra[1] == pa[1]
            assert np.array_equal(ra[4]["move"], demo.full_policy.params[t].reshape(8))
        residual.reset(seed=0)
        _, _, _, _, info = residual.step(np.array([1, -1, 1, 1, -1, 1, -1, -1], dtype=np.float32))
        expect = demo.full_policy.params[0].reshape(8) + 0.05 * np.array([1, -1, 1, 1, -1, 1, -1, -1])
        assert np.allclose(info["move"], expect, atol=1e-12)
    finally:
        plain.close()
    with pytest.raises(ConfigError, match="residual_range"):       # dw 0 is not a positive range
        gymnasium.make("lacectl/Shoe-v0", backend="mujoco", action_mode="residual",
                       residual_range=[0.01, 0.02, 0.03, 0.0])
    narrow = gymnasium.make("lacectl/Shoe-v0", backend="mujoco", action_mode="residual",
                            residual_range=[0.01, 0.02, 0.03, 0.04])
    assert np.array_equal(narrow.get_wrapper_attr("actions").range, [0.01, 0.02, 0.03, 0.04] * 2)


def _residual_wrapper(env):
    """The ResidualActions wrapper in `env`'s chain of wrappers (gymnasium.make adds its checkers around it)."""
    from lacectl.envs.shoe import ResidualActions
    while not isinstance(env, ResidualActions):
        env = env.env
    return env


def test_the_residual_mode_is_an_action_wrapper_on_the_move_env(residual):
    """ShoeEnv takes moves only; action_mode='residual' wraps it in ResidualActions, a gymnasium.ActionWrapper whose
    action() is the residual mapping: demo_t + range * action clipped to the Move limits, bitwise, and that is the
    move the ShoeEnv underneath executes (and AgentPolicy's mapping, the same ActionMap)."""
    from lacectl.envs.shoe import MOVE_LIMITS, ShoeEnv
    wrapper, shoe = _residual_wrapper(residual), residual.unwrapped
    assert isinstance(wrapper, gymnasium.ActionWrapper) and type(shoe) is ShoeEnv
    assert np.array_equal(shoe.action_space.high, MOVE_LIMITS.astype(np.float32)) and shoe.actions.mode == "move"
    assert residual.action_space == wrapper.action_space == gymnasium.spaces.Box(-1, 1, (8,), np.float32)
    reference = lacectl.Demonstration.load("mujoco-open-loop").policy(1).params.reshape(-1, 8)
    residual.reset(seed=2)
    rng = np.random.default_rng(0)
    for t in range(4):
        a = rng.uniform(-1, 1, 8).astype(np.float32)
        a[t] = 1.0                                             # a bound too
        expect = np.clip(reference[t] + 0.05 * a.astype(float), -MOVE_LIMITS, MOVE_LIMITS)
        assert np.array_equal(wrapper.action(a), expect)
        assert np.array_equal(residual.step(a)[4]["move"], expect)
    with pytest.raises(TypeError, match="action_mode"):
        ShoeEnv(backend="mujoco", action_mode="residual")


def test_observation_bounds_are_true():
    space = gymnasium.make("lacectl/Shoe-v0", backend="mujoco").observation_space
    assert np.all(np.isneginf(space.low[:165])) and np.all(np.isposinf(space.high[:165]))
    assert np.array_equal(space.low[168:174], -np.ones(6)) and np.array_equal(space.high[177:183], np.ones(6))
    blown = np.full(183, np.nan)
    blown[170] = 1 + 1e-12                    # a rotation entry past 1 by rounding
    obs = shoe_module.to_observation(blown)
    assert space.contains(obs) and obs[0] == 0 and obs[170] == 1


def test_async_vector_env_seeds_each_sub_env_and_builds_each_simulator_once():
    built_here = shoe_module.builds
    envs = gymnasium.make_vec("lacectl/Shoe-v0", num_envs=2, vectorization_mode="async", backend="mujoco",
                              action_mode="residual")
    try:
        assert shoe_module.builds == built_here            # the parent's probe env built no simulator
        a, _ = envs.reset(seed=3)
        ids = envs.get_attr("build_id")
        assert len({pid for pid, _ in ids}) == 2 and os.getpid() not in {pid for pid, _ in ids}
        assert not np.array_equal(a[0], a[1])               # sub-env i is seeded 3 + i
        for _ in range(4):
            obs, r, term, trunc, info = envs.step(np.zeros((2, 8), dtype=np.float32))
        assert term.all() and np.all(r < 0)
        b, _ = envs.reset(seed=3)
        assert np.array_equal(a, b) and envs.get_attr("build_id") == ids   # same seeds, same simulators
    finally:
        envs.close()


@pytest.mark.slow
def test_stable_baselines3_check_env_passes(residual):
    from stable_baselines3.common.env_checker import check_env as sb3_check_env
    with warnings.catch_warnings():
        warnings.simplefilter("error")          # residual mode: no warning at all (normalized symmetric actions)
        sb3_check_env(_residual_wrapper(residual), warn=True)
    moves = gymnasium.make("lacectl/Shoe-v0", backend="mujoco", stage=1)
    try:
        with pytest.warns(UserWarning, match="symmetric and normalized Box action space"):
            sb3_check_env(moves.unwrapped, warn=True)     # move mode passes too; SB3 suggests normalized actions
    finally:
        moves.close()


def _ppo(seed):
    from stable_baselines3 import PPO
    e = gymnasium.make("lacectl/Shoe-v0", backend="mujoco", stage=1, action_mode="residual")
    model = PPO("MlpPolicy", e, n_steps=8, batch_size=8, n_epochs=2, seed=seed, device="cpu",
                policy_kwargs={"net_arch": [16]})
    return model, e


@pytest.mark.slow
def test_a_few_ppo_updates_and_the_agent_evaluated_like_any_policy(tmp_path):
    """2 PPO updates (4 episodes), twice from the same seed: the same weights; the actor exported as an
    AgentPolicy acts as SB3's deterministic predict and runs through evaluate() on held-out conditions."""
    import torch
    models = []
    for _ in range(2):
        model, e = _ppo(seed=0)
        before = [p.detach().clone() for p in model.policy.parameters()]
        model.learn(total_timesteps=16)
        assert model.num_timesteps == 16
        models.append((model, e, before))
    (m1, e1, before), (m2, _, _) = models
    after = list(m1.policy.parameters())
    assert any(not torch.equal(a, b) for a, b in zip(after, before))             # it learned something
    assert all(torch.equal(a, b) for a, b in zip(after, m2.policy.parameters()))  # same seed, same result
    policy = AgentPolicy.from_sb3(m1, e1)
    policy.save(tmp_path / "ppo.npz")
    loaded = AgentPolicy.load(tmp_path / "ppo.npz")
    obs, _ = e1.reset(seed=4)
    for t in range(4):
        sb3, _ = m1.predict(obs, deterministic=True)
        assert np.allclose(loaded.action(obs), sb3, atol=1e-5)
        obs, *_ = e1.step(sb3)
    e1.close()


@pytest.mark.slow
def test_an_agent_policy_runs_through_evaluate_on_both_backends_as_in_the_env(tmp_path):
    """evaluate() of the exported actor on held-out condition 0 is bitwise the env's episode (MuJoCo), and the
    same policy runs on PyBullet (trained_on is a record, not a backend lock)."""
    model, e = _ppo(seed=1)
    policy = AgentPolicy.from_sb3(model, e)
    try:
        obs, _ = e.reset(options={"condition": 0, "condition_set": "heldout"})
        rewards = []
        for t in range(4):
            obs, r, term, _, info = e.step(policy.action(obs))
            rewards.append(r)
        cond = lacectl.load_condition_set("heldout")[:1]
        res = evaluate(policy, cond, task=policy.task(), backend="mujoco", executor="serial")
        ep = res.episodes[0]
        assert ep.success == info["success"] and ep.succeeded == info["is_success"] and ep.moves == 4
        assert ep.final_cost == pytest.approx(-rewards[-1], rel=1e-12)
        assert policy.trained_on == "mujoco" and res.backend == "mujoco"
        pb = evaluate(policy, cond, task=policy.task(), backend="pybullet", executor="serial")
        assert pb.backend == "pybullet" and pb.episodes[0].moves == 4 and set(pb.episodes[0].success) == {1}
    finally:
        e.close()
    (tmp_path / "x.npz").write_bytes(b"not a zip")
    with pytest.raises(FileFormatError, match="agent policy .*x.npz: unreadable"):
        AgentPolicy.load(tmp_path / "x.npz")


def test_a_randomized_env_draws_each_episode_from_its_seed_and_shows_the_camera():
    """MuJoCo, stage 1: a reset's draw comes from the env's generator (the same seed, the same shoe, physics and
    camera); the agent sees the camera's keypoints, the reward is the true state's."""
    env = gymnasium.make("lacectl/Shoe-v0", backend="mujoco", stage=1, randomization="default")
    plain = gymnasium.make("lacectl/Shoe-v0", backend="mujoco", stage=1)
    obs, info = env.reset(seed=5, options={"condition": 0})
    again, info2 = env.reset(seed=5, options={"condition": 0})
    other, info3 = env.reset(seed=6, options={"condition": 0})
    exact, _ = plain.reset(options={"condition": 0})
    assert info["variation"] == info2["variation"] != info3["variation"] and np.array_equal(obs, again)
    assert env.unwrapped.loop.system.scene.lace.friction == pytest.approx(0.5 * info3["variation"]["lace_friction"])
    env.reset(seed=5, options={"condition": 0})
    assert env.unwrapped.loop.system.scene.lace.friction == pytest.approx(0.5 * info["variation"]["lace_friction"])
    keypoint_error = (obs - exact)[:165]
    assert 0.001 < np.std(keypoint_error) < 0.05 and np.array_equal(obs[165:], exact[165:])   # the arms are exact
    demo = env.unwrapped.demonstration.policy(1)
    obs, reward, *_ = env.step(demo.params[0].reshape(8).astype(np.float32))
    true_y = env.unwrapped.loop.trajectory.observations[-1].y
    assert reward == pytest.approx(env.unwrapped.task.reward(true_y, 1)) and not np.allclose(obs[:165], true_y[:165])
    env.close()
    plain.close()
