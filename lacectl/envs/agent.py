"""A trained agent of `lacectl/Shoe-v0` as a lacectl policy, so `evaluate()` runs it like every other method.

`AgentPolicy` is a deterministic MLP actor (its layers as arrays) with the env's action
mapping and the observation normalization it was trained with. It has `reset` and `act`,
runs on any backend and executor (it pickles as plain arrays), and needs neither torch nor
the RL library that trained it. `AgentPolicy.from_sb3(model, env)` takes the deterministic
actor of a Stable-Baselines3 PPO or SAC model (MlpPolicy); `save`/`load` keep it as an
.npz of plain arrays read through lacectl.files, so a policy file from others runs no code
(an SB3 .zip would: it holds pickles).

    policy = AgentPolicy.from_sb3(model, env, obs_rms=vec_normalize.obs_rms)
    results = evaluate(policy, "heldout", task=policy.task(), backend="pybullet", executor="serial")
"""
from __future__ import annotations

import json

import numpy as np

from lacectl.envs.shoe import ActionMap, ShoeEnv, to_observation
from lacectl.errors import ConfigError, FileFormatError
from lacectl.files import npz_json, read_npz
from lacectl.sim.inputs import Move
from lacectl.sim.spec import ACT_DIM, OBS_DIM
from lacectl.task.task import Task

ACTIVATIONS = {"tanh": np.tanh, "relu": lambda x: np.maximum(x, 0.0), "identity": lambda x: x}
SQUASHES = ("clip", "tanh")       # PPO's Gaussian mean is clipped to the space, SAC's squashed by tanh


class AgentPolicy:
    """obs -> normalize -> hidden layers (activation) -> output layer -> squash -> ActionMap -> Move."""
    kind = "rl"

    def __init__(self, weights: list, biases: list, activation: str, squash: str, action_mode: str,
                 reference=None, residual_range=None, stage_ends: dict | None = None, obs_mean=None,
                 obs_var=None, clip_obs: float = 10.0, epsilon: float = 1e-8, name: str = "agent",
                 trained_on: str = "", meta: dict | None = None):
        if activation not in ACTIVATIONS:
            raise ConfigError(f"activation = {activation!r}: expected one of {sorted(ACTIVATIONS)}")
        if squash not in SQUASHES:
            raise ConfigError(f"squash = {squash!r}: expected one of {SQUASHES}")
        self.weights = [np.asarray(w, dtype=float) for w in weights]
        self.biases = [np.asarray(b, dtype=float) for b in biases]
        n_in = OBS_DIM
        for i, (w, b) in enumerate(zip(self.weights, self.biases)):
            if w.ndim != 2 or w.shape[1] != n_in or b.shape != (w.shape[0],):
                raise ConfigError(f"layer {i}: weights {w.shape} and bias {b.shape} do not follow a layer of "
                                  f"{n_in} outputs")
            n_in = w.shape[0]
        if not self.weights or n_in != ACT_DIM or len(self.weights) != len(self.biases):
            raise ConfigError(f"an actor needs layers from {OBS_DIM} observations to {ACT_DIM} actions")
        self.activation, self.squash = activation, squash
        self.actions = ActionMap(action_mode, reference, residual_range if residual_range is not None else 0.05)
        self.stage_ends = dict(stage_ends or {})
        self.obs_mean = None if obs_mean is None else np.asarray(obs_mean, dtype=float)
        self.obs_var = None if obs_var is None else np.asarray(obs_var, dtype=float)
        self.clip_obs, self.epsilon = float(clip_obs), float(epsilon)
        self.name, self.trained_on = name, trained_on        # trained_on, not backend: it may run on any
        self.meta = dict(meta or {})

    # -- the lacectl policy interface --------------------------------------------------------------------
    def reset(self, observation, system=None) -> None:
        pass

    def action(self, obs: np.ndarray) -> np.ndarray:
        """The deterministic action (8,) float32 for the env's observation `obs`."""
        x = np.asarray(obs, dtype=np.float32).astype(float)
        if self.obs_mean is not None:
            x = np.clip((x - self.obs_mean) / np.sqrt(self.obs_var + self.epsilon), -self.clip_obs, self.clip_obs)
        act = ACTIVATIONS[self.activation]
        for w, b in zip(self.weights[:-1], self.biases[:-1]):
            x = act(w @ x + b)
        x = self.weights[-1] @ x + self.biases[-1]
        x = np.tanh(x) if self.squash == "tanh" else x
        return np.clip(x, self.actions.space.low, self.actions.space.high).astype(np.float32)

    def act(self, observation, t: int, system=None) -> Move:
        return Move(self.actions.move(self.action(to_observation(observation.y)), t), f"{self.name} move {t}")

    def task(self, cost=None) -> Task:
        """The task it was trained for."""
        return Task(self.stage_ends, cost=cost)

    # -- from Stable-Baselines3 ----------------------------------------------------------------------------
    @classmethod
    def from_sb3(cls, model, env, obs_rms=None, clip_obs: float = 10.0, epsilon: float = 1e-8,
                 name: str | None = None) -> "AgentPolicy":
        """The deterministic actor of an SB3 PPO or SAC MlpPolicy `model` trained on `env`, a ShoeEnv or its
        wrappers (the action mapping is the outermost one, ResidualActions' where it is wrapped in it; the task the
        ShoeEnv's); obs_rms: VecNormalize's running mean / var, if used."""
        import torch
        shoe = env.unwrapped if hasattr(env, "unwrapped") else env
        if not isinstance(shoe, ShoeEnv):
            raise ConfigError(f"env: expected a ShoeEnv, got {type(shoe).__name__}")
        algo = type(model).__name__
        p = model.policy
        if algo == "PPO":
            modules, out, squash = list(p.mlp_extractor.policy_net), p.action_net, "clip"
        elif algo == "SAC":
            modules, out, squash = list(p.actor.latent_pi), p.actor.mu, "tanh"
        else:
            raise ConfigError(f"model: a {algo}; from_sb3 reads PPO and SAC MlpPolicy actors")
        linears = [m for m in modules if isinstance(m, torch.nn.Linear)] + [out]
        acts = {type(m).__name__.lower() for m in modules if not isinstance(m, torch.nn.Linear)}
        if len(acts) > 1 or not acts <= set(ACTIVATIONS):
            raise ConfigError(f"model: activations {sorted(acts)}; expected one of {sorted(ACTIVATIONS)}")
        activation = acts.pop() if acts else "identity"
        a = env.get_wrapper_attr("actions")
        return cls([m.weight.detach().cpu().double().numpy() for m in linears],
                   [m.bias.detach().cpu().double().numpy() for m in linears], activation, squash, a.mode,
                   a.reference, a.range, shoe.task.stage_ends,
                   None if obs_rms is None else obs_rms.mean, None if obs_rms is None else obs_rms.var,
                   clip_obs, epsilon, name or algo.lower(), shoe.backend, {"algo": algo})

    # -- files -----------------------------------------------------------------------------------------------
    def save(self, path) -> None:
        meta = {"format": "lacectl-agent-policy-1", "activation": self.activation, "squash": self.squash,
                "action_mode": self.actions.mode, "layers": len(self.weights),
                "stage_ends": {str(k): v for k, v in self.stage_ends.items()}, "clip_obs": self.clip_obs,
                "epsilon": self.epsilon, "name": self.name, "trained_on": self.trained_on, "meta": self.meta}
        arrays = {f"w{i}": w for i, w in enumerate(self.weights)} | {f"b{i}": b for i, b in enumerate(self.biases)}
        if self.actions.mode == "residual":
            arrays |= {"reference": self.actions.reference, "residual_range": self.actions.range}
        if self.obs_mean is not None:
            arrays |= {"obs_mean": self.obs_mean, "obs_var": self.obs_var}
        np.savez(path, meta=np.array(json.dumps(meta)), **arrays)

    @classmethod
    def load(cls, path) -> "AgentPolicy":
        what = "agent policy"
        data = read_npz(path, what, keys=("meta",))
        meta = npz_json(data, "meta", path, what)
        if meta.get("format") != "lacectl-agent-policy-1":
            raise FileFormatError(f"{what} {path}: format {meta.get('format')!r}, expected 'lacectl-agent-policy-1'")
        try:
            n = int(meta["layers"])
            return cls([data[f"w{i}"] for i in range(n)], [data[f"b{i}"] for i in range(n)], meta["activation"],
                       meta["squash"], meta["action_mode"], data.get("reference"), data.get("residual_range"),
                       {int(k): int(v) for k, v in meta["stage_ends"].items()}, data.get("obs_mean"),
                       data.get("obs_var"), meta["clip_obs"], meta["epsilon"], meta["name"], meta["trained_on"],
                       meta.get("meta"))
        except (KeyError, TypeError, ValueError, AttributeError) as e:      # ConfigError is a ValueError
            raise FileFormatError(f"{what} {path}: not an agent policy ({type(e).__name__}: {e})") from e

