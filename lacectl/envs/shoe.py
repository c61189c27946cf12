"""A Gymnasium environment: one step is one move, as the thesis's planners see the task.

    import gymnasium, lacectl.envs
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

from lacectl.errors import MissingExtraError

try:
    import gymnasium as gym
except ImportError as e:
    raise MissingExtraError("lacectl.envs needs Gymnasium: pip install 'lacectl[gym]'") from e
import numpy as np
from gymnasium import spaces

from lacectl.controllers.demonstration import resolve_demonstration
from lacectl.controllers.policies import OpenLoopPolicy
from lacectl.errors import ConfigError, MoveError
from lacectl.run.rollout import EpisodeLoop
from lacectl.sim.backends import make_system
from lacectl.sim.inputs import InitialCondition, Move
from lacectl.sim.scene import SceneConfig
from lacectl.sim.spec import ACT_DIM, OBS_DIM
from lacectl.task.conditions import ROTATION_RANGE, TRANSLATION_RANGE, load_condition_set
from lacectl.task.cost import DemonstrationCost

ENV_ID = "lacectl/Shoe-v0"
OBS_BOUND = 10.0         # m; y is clipped to it (only a blown-up simulation reaches it)


class ShoeEnv(gym.Env):
    metadata = {"render_modes": ["rgb_array"], "render_fps": 2}

    def __init__(self, backend: str | None = None, stage: int | str = 1, scene: SceneConfig | None = None,
                 demonstration: str | None = None, cost="default", render_mode: str | None = None):
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ConfigError(f"render_mode = {render_mode!r}: expected None or one of {self.metadata['render_modes']}")
        self.render_mode = render_mode
        demo, backend = resolve_demonstration(demonstration or "open-loop", backend)
        self.system = make_system(backend, scene or SceneConfig())
        cost = DemonstrationCost.shipped(backend, stage) if isinstance(cost, str) else cost
        self.task = demo.task(stage, cost)
        self.loop = EpisodeLoop(self.system, self.task)
        lo, hi = OpenLoopPolicy(np.zeros((1, 2, 4))).bounds
        self.action_space = spaces.Box(lo.astype(np.float32), hi.astype(np.float32), dtype=np.float32)
        self.observation_space = spaces.Box(-OBS_BOUND, OBS_BOUND, shape=(OBS_DIM,), dtype=np.float32)

    @property
    def horizon(self) -> int:
        return self.task.moves

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        cond = (options or {}).get("condition")
        if cond is None:
            hi = np.array([TRANSLATION_RANGE] * 3 + [ROTATION_RANGE] * 3)
            cond = InitialCondition(self.np_random.uniform(-hi, hi, size=(2, 6)), "gym")
        elif not isinstance(cond, InitialCondition):
            bench = load_condition_set("benchmark")
            if not (isinstance(cond, (int, np.integer)) and 0 <= cond < len(bench)):
                raise ConfigError(f"options['condition'] = {cond!r}: expected an InitialCondition or a benchmark "
                                  f"index 0 to {len(bench) - 1}")
            cond = bench[int(cond)]
        obs = self.loop.start(cond)
        return np.clip(obs.y, -OBS_BOUND, OBS_BOUND).astype(np.float32), {"condition": cond.label, "contacts": obs.contacts}

    def step(self, action):
        if self.loop.done:
            raise RuntimeError("step() after the episode terminated: call reset()")
        a = np.asarray(action)
        if a.shape != (ACT_DIM,) or not np.issubdtype(a.dtype, np.number) or np.iscomplexobj(a):
            raise MoveError(f"action: expected {ACT_DIM} real numbers (per arm dx, dy, dz, dw), got "
                            f"shape {a.shape} of {a.dtype}")
        before = len(self.loop.trajectory.failures)
        obs, res = self.loop.step(Move(a.astype(float)))
        traj = self.loop.trajectory
        y = obs.y
        reward = self.task.reward(y, self.loop.t)
        y = np.clip(np.nan_to_num(y, nan=0.0), -OBS_BOUND, OBS_BOUND).astype(np.float32)
        info = {"success": dict(traj.success), "contacts": obs.contacts, "max_contacts": res.max_contacts,
                "settled": res.settled, "failure": "; ".join(traj.failures[before:]), "t": self.loop.t}
        return y, float(reward), bool(self.loop.done), False, info

    def render(self):
        if self.render_mode == "rgb_array":
            return self.system.render(320, 240)
        return None

    def close(self):
        self.system.close()


if ENV_ID not in gym.registry:
    gym.register(ENV_ID, entry_point="lacectl.envs.shoe:ShoeEnv")
