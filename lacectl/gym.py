"""A Gymnasium environment: one step is one move, as the thesis's planners see the task.

    import gymnasium, lacectl.gym
    env = gymnasium.make("lacectl/Shoe-v0", backend="pybullet", stage=1)

Action: one open-loop move, per arm (dx, dy, dz, dw) (8 numbers, float32).
Observation: y in R^183 (float32). Reward: minus the demonstration cost of the
new observation (thesis eq. 4.1; zero where no cost is available, -1e6 where
the simulation blew up and the state is not finite). The episode
terminates when the stage's demonstration would end (4 moves for stage 1) or
the simulation diverges. `reset(seed=)` draws the initial condition from the
thesis's perturbation ranges with the env's generator;
`reset(options={"condition": ic})` uses a given InitialCondition or an index
into the benchmark set.
"""
from __future__ import annotations

try:
    import gymnasium as gym
except ImportError as e:
    raise ImportError("lacectl.gym needs Gymnasium: pip install 'lacectl[gym]'") from e
import numpy as np
from gymnasium import spaces

from .backends import make_system
from .conditions import ROTATION_RANGE, TRANSLATION_RANGE, InitialCondition, load_condition_set
from .cost import DemonstrationCost
from .evaluation import default_cost, resolve_policy
from .policies import OpenLoopPolicy
from .primitives import Move
from .rollout import check_stage
from .scene import SceneConfig

ENV_ID = "lacectl/Shoe-v0"
OBS_BOUND = 10.0         # m; y is clipped to it (only a blown-up simulation reaches it)
DIVERGED_REWARD = -1e6   # where the state is no longer finite; never better than a real outcome


class ShoeEnv(gym.Env):
    metadata = {"render_modes": ["rgb_array"], "render_fps": 2}

    def __init__(self, backend: str = "pybullet", stage: int | str = 1, scene: SceneConfig | None = None,
                 demonstration: str | None = None, cost="default", render_mode: str | None = None):
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ValueError(f"render_mode = {render_mode!r}: expected None or one of {self.metadata['render_modes']}")
        self.render_mode = render_mode
        self.system = make_system(backend, scene or SceneConfig())
        demo = resolve_policy(demonstration or "open-loop", backend)
        self.stage_ends = demo.stage_ends(stage)
        self.horizon = max(self.stage_ends.values())
        self.cost: DemonstrationCost | None = default_cost(backend, stage) if isinstance(cost, str) else cost
        lo, hi = OpenLoopPolicy(np.zeros((1, 2, 4))).bounds
        self.action_space = spaces.Box(lo.astype(np.float32), hi.astype(np.float32), dtype=np.float32)
        self.observation_space = spaces.Box(-OBS_BOUND, OBS_BOUND, shape=(183,), dtype=np.float32)
        self._t = 0
        self._success: dict = {}

    def _reward(self, y) -> float:
        if self.cost is None:
            return 0.0
        return -(self.cost(y, self._t) if self._t < self.cost.horizon else self.cost.final(y))

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        cond = (options or {}).get("condition")
        if cond is None:
            hi = np.array([TRANSLATION_RANGE] * 3 + [ROTATION_RANGE] * 3)
            cond = InitialCondition(self.np_random.uniform(-hi, hi, size=(2, 6)), "gym")
        elif not isinstance(cond, InitialCondition):
            cond = load_condition_set("benchmark")[int(cond)]
        obs = self.system.reset(cond)
        self._t, self._success = 0, {}
        return np.clip(obs.y, -OBS_BOUND, OBS_BOUND).astype(np.float32), {"condition": cond.label, "contacts": obs.contacts}

    def step(self, action):
        if self._t >= self.horizon:
            raise RuntimeError("step() after the episode terminated: call reset()")
        move = Move(np.asarray(action, dtype=float).reshape(8))
        res = self.system.move(move)
        obs = self.system.observe()
        self._t += 1
        terminated = res.diverged or self._t >= self.horizon
        failure = f"simulation diverged: {res.reason}" if res.diverged else ""
        for stage, end in self.stage_ends.items():
            if end == self._t and not res.diverged:
                ok, why = check_stage(self.system, stage, obs)
                self._success[stage] = ok
                failure = failure or ("" if ok else f"stage {stage}: {why}")
        if res.diverged:
            self._success = {s: False for s in self.stage_ends}
        y = obs.y
        reward = DIVERGED_REWARD if not np.all(np.isfinite(y)) else self._reward(y)
        y = np.clip(np.nan_to_num(y, nan=0.0), -OBS_BOUND, OBS_BOUND).astype(np.float32)
        info = {"success": dict(self._success), "contacts": obs.contacts, "max_contacts": res.max_contacts,
                "settled": res.settled, "failure": failure, "t": self._t}
        return y, float(reward), bool(terminated), False, info

    def render(self):
        if self.render_mode == "rgb_array":
            return self.system.render(320, 240)
        return None

    def close(self):
        self.system.close()


if ENV_ID not in gym.registry:
    gym.register(ENV_ID, entry_point="lacectl.gym:ShoeEnv")
