"""`lacectl/Shoe-v0`: the shoe-tying task as a Gymnasium environment; one step is one move.

    import gymnasium, lacectl.envs
    env = gymnasium.make("lacectl/Shoe-v0", backend="mujoco", stage=1, action_mode="residual")

`ShoeEnv` takes moves; `action_mode="residual"` wraps it in `ResidualActions`, a
gymnasium.ActionWrapper (what `gymnasium.make` does with `action_mode`).

## Description

Two floating parallel-jaw grippers face a shoe whose two laces hang from its top (the
scene of docs/scene-model.md). Each step the agent chooses one motion primitive: per
arm, a displacement of the gripper's commanded position and a change of its opening;
the simulator runs it until the grippers settle (or a time limit), as the thesis's
planners see the task. Stage 1 (4 moves) is "lift both laces over the shoe top", stage 2
(15 moves in all) the first throw of the knot.

## Action Space

`action_mode="move"` (default): `Box(low, high, (8,), float32)`, the move itself, in metres.

| Num | Action | Min | Max |
|---|---|---|---|
| 0 | left gripper dx (world x displacement of its commanded position) | -0.5 | 0.5 |
| 1 | left gripper dy | -0.5 | 0.5 |
| 2 | left gripper dz (up) | -0.5 | 0.5 |
| 3 | left gripper dw (change of the opening between the fingers) | -0.2 | 0.2 |
| 4-7 | the same for the right gripper | | |

`action_mode="residual"` (the `ResidualActions` wrapper): `Box(-1, 1, (8,), float32)`, the
same 8 entries as a residual on the demonstration's move for this step: move_t = demo_t + `residual_range` * action,
with `residual_range` 0.05 m by default (a number, 4 per-field numbers for both arms, or
8), so the action 0 replays the demonstration and +-1 moves each entry by at most
`residual_range` from it (as the AIS-MPC's box |u - u_bar| <= du). The move is then
clipped to the limits of the table above (only where demo_t +- range would pass them).

Every action inside the declared space is executed, its bounds included, whether it
arrives as float32 or float64 (the float32 bound 0.2 is 0.200000003 and is executed as
0.2). An action outside the space, of another shape, complex, or not finite is a
`MoveError` (a ValueError) that names the entry, e.g. `action[3] (left.dw) = 0.25 is
outside the action space [-0.2, 0.2]`; the episode is left as it was.

## Observation Space

`Box(low, high, (183,), float32)`, y of `lacectl.sim.spec`, in the world frame (z up,
the shoe along x, centred at (0, 0, 0.5) m):

| Num | Observation | Min | Max | Unit |
|---|---|---|---|---|
| 0-164 | the 55 lace keypoints, left tip -> shoe -> right tip, as x, y, z (`keypoint00.x` ...) | -Inf | Inf | m |
| 165-167 | left gripper position x, y, z | -Inf | Inf | m |
| 168-173 | left gripper rotation matrix, first two columns (r00, r10, r20, r01, r11, r21) | -1 | 1 | |
| 174-176 | right gripper position x, y, z | -Inf | Inf | m |
| 177-182 | right gripper rotation matrix, first two columns | -1 | 1 | |

The names are `lacectl.sim.spec.OBS_NAMES` (and `ACT_NAMES` for the actions). Positions are
unbounded (a diverging simulation can go anywhere); where the simulation blew up and an
entry is not finite it reads 0 in that (terminal) observation.

## Rewards

Minus the demonstration cost of the new observation (thesis eq. 4.1: the squared distance
to the nearest successful demonstration run's observation after as many moves, the
backend's shipped cost), 0 where no cost is given (`cost=None`), -1e6 where the state is
not finite. A successful stage-1 episode ends near -0.02, a missed lace near -3.

## Starting State

`reset(seed=)` draws the initial condition, per lace a translation U(-0.02, 0.02) m and a
rotation U(-0.2, 0.2) rad of its anchor (thesis 3.4), from the env's generator.
`reset(options={"condition": c})` uses an InitialCondition or an index into a shipped set,
`options={"condition_set": "heldout"}` (default "benchmark").

## Episode End

Terminated after the stage's moves (4 for stage 1), or when the simulation diverges. Never
truncated. At the end `info["is_success"]` says whether every stage's check passed
(`info["success"]` per stage, `info["failure"]` why not).

## Arguments

`backend` ("pybullet", "mujoco"; default the demonstration's, else pybullet), `stage` (1, 2
or "all"), `scene` (a SceneConfig), `demonstration` (default the backend's open-loop one:
it sets the task and the residual's reference moves), `cost` ("default", a
DemonstrationCost or None), `render_mode` ("rgb_array"), `randomization` (None, a Randomization, a
shipped name such as "default" or a file: each reset draws the episode's physics, shoe and camera
from the env's generator; the observation is then the camera's estimate, the reward the true
state's; info["variation"] at reset says what was drawn); to `gymnasium.make` also
`action_mode` and `residual_range` (ResidualActions').
The simulator is built once per env, on first use (so `gymnasium.make_vec(...,
vectorization_mode="async")` builds one per sub-env and none in the parent); `build_id`
says which build (process id, build number) an env holds.
"""
from __future__ import annotations

import os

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
from lacectl.run.executors import VariedSystems
from lacectl.run.rollout import EpisodeLoop
from lacectl.sim.backends import make_system
from lacectl.sim.inputs import MAX_DISPLACEMENT, MAX_WIDTH_CHANGE, InitialCondition, Move
from lacectl.sim.scene import SceneConfig
from lacectl.sim.spec import ACT_DIM, ACT_NAMES, GRIPPER_ROTATION, MOVE_FIELDS, OBS_DIM
from lacectl.task.conditions import NAMED_SETS, ROTATION_RANGE, TRANSLATION_RANGE, load_condition_set
from lacectl.task.cost import DemonstrationCost
from lacectl.task.randomization import Randomization

ENV_ID = "lacectl/Shoe-v0"
ACTION_MODES = ("move", "residual")
RESIDUAL_RANGE = 0.05    # m: the default residual range around each demonstration move entry
MOVE_LIMITS = np.tile([MAX_DISPLACEMENT] * 3 + [MAX_WIDTH_CHANGE], 2)     # (8,) float64, what a Move accepts
builds = 0          # simulators built by ShoeEnvs in this process


def observation_bounds() -> tuple[np.ndarray, np.ndarray]:
    """The true bounds of y: positions unbounded, rotation-matrix entries in [-1, 1] (float32)."""
    low, high = np.full(OBS_DIM, -np.inf, np.float32), np.full(OBS_DIM, np.inf, np.float32)
    for s in GRIPPER_ROTATION:
        low[s], high[s] = -1.0, 1.0
    return low, high


def to_observation(y) -> np.ndarray:
    """y as the env's float32 observation: non-finite entries (a blown-up simulation) read 0, rotation entries
    are kept within [-1, 1] (they leave it only by rounding)."""
    y = np.nan_to_num(np.asarray(y, dtype=float), nan=0.0, posinf=0.0, neginf=0.0)
    for s in GRIPPER_ROTATION:
        y[s] = np.clip(y[s], -1.0, 1.0)
    return y.astype(np.float32)


class ActionMap:
    """How an action becomes a move: `space`, and `move(action, t)` -> (8,) float64 within the Move limits.

    mode 'move': the action is the move. mode 'residual': move_t = reference[t] + range * action, action in
    [-1, 1]^8, reference the demonstration's (T, 8) moves. Both check the action against the declared space
    (float32 bounds compared as float64, so a float32 or float64 action on a bound is inside) and clip the
    move to the Move limits, which changes only what the float32 bound rounding or the residual adds past them.
    """

    def __init__(self, mode: str = "move", reference: np.ndarray | None = None, residual_range=RESIDUAL_RANGE):
        if mode not in ACTION_MODES:
            raise ConfigError(f"action_mode = {mode!r}: expected one of {ACTION_MODES}")
        self.mode = mode
        if mode == "move":
            hi = MOVE_LIMITS.astype(np.float32)
            self.space = spaces.Box(-hi, hi, dtype=np.float32)
            self.reference, self.range = None, None
        else:
            ref = np.asarray(reference, dtype=float)
            if ref.ndim != 2 or ref.shape[1] != ACT_DIM:
                raise ConfigError(f"residual reference moves: expected shape (T, {ACT_DIM}), got {ref.shape}")
            r = np.asarray(residual_range, dtype=float).reshape(-1)
            if r.size in (1, len(MOVE_FIELDS)):
                r = np.tile(np.broadcast_to(r, (len(MOVE_FIELDS),)), 2)
            if r.size != ACT_DIM or not np.all(np.isfinite(r)) or np.any(r <= 0):
                raise ConfigError(f"residual_range = {residual_range!r}: expected a positive number, 4 (dx, dy, dz, "
                                  f"dw) or 8 of them, in metres")
            self.reference, self.range = ref, r
            self.space = spaces.Box(-1.0, 1.0, shape=(ACT_DIM,), dtype=np.float32)
        self._low, self._high = self.space.low.astype(float), self.space.high.astype(float)

    def check(self, action) -> np.ndarray:
        """The action as (8,) float64, or a MoveError naming what is wrong with it."""
        try:
            complex_entries = np.iscomplexobj(action)
            a = np.asarray(action)
        except (TypeError, ValueError) as e:
            raise MoveError(f"action: expected {ACT_DIM} real numbers (per arm dx, dy, dz, dw), got {action!r} "
                            f"({e})") from None
        if a.shape != (ACT_DIM,) or complex_entries or not (np.issubdtype(a.dtype, np.number)
                                                             or a.dtype == bool):
            raise MoveError(f"action: expected {ACT_DIM} real numbers (per arm dx, dy, dz, dw), got "
                            f"shape {a.shape} of {a.dtype}")
        a = a.astype(float)
        bad = ~np.isfinite(a)
        if bad.any():
            i = int(np.argmax(bad))
            raise MoveError(f"action[{i}] ({ACT_NAMES[i]}) = {float(a[i])}: non-finite entries {a.tolist()}")
        out = (a < self._low) | (a > self._high)
        if out.any():
            i = int(np.argmax(out))
            raise MoveError(f"action[{i}] ({ACT_NAMES[i]}) = {float(a[i])!r} is outside the action space "
                            f"[{float(self.space.low[i]):.6g}, {float(self.space.high[i]):.6g}] "
                            f"(action_mode {self.mode!r})")
        return a

    def move(self, action, t: int) -> np.ndarray:
        a = self.check(action)
        if self.mode == "residual":
            a = self.reference[min(t, len(self.reference) - 1)] + self.range * a
        return np.clip(a, -MOVE_LIMITS, MOVE_LIMITS)


class ShoeEnv(gym.Env):
    __doc__ = __doc__
    metadata = {"render_modes": ["rgb_array"], "render_fps": 2}

    def __init__(self, backend: str | None = None, stage: int | str = 1, scene: SceneConfig | None = None,
                 demonstration: str | None = None, cost="default", render_mode: str | None = None,
                 randomization=None):
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ConfigError(f"render_mode = {render_mode!r}: expected None or one of {self.metadata['render_modes']}")
        self.render_mode = render_mode
        self.demonstration, backend = resolve_demonstration(demonstration or "open-loop", backend)
        self.backend, self.scene, self.stage = backend, scene or SceneConfig(), stage
        cost = DemonstrationCost.resolve(cost, backend, stage)
        self.task = self.demonstration.task(stage, cost)
        self.actions = ActionMap("move")
        self.action_space = self.actions.space
        self.observation_space = spaces.Box(*observation_bounds(), dtype=np.float32)
        self.randomization = Randomization.resolve(randomization)
        if self.randomization is not None:
            self.randomization.check(self.scene)
        self._system, self._loop, self.build_id = None, None, None
        self._varied = None         # VariedSystems: where a draw that changes the physics runs (the last one kept)

    @property
    def system(self):
        """The simulator, built on first use and kept for the env's life."""
        if self._system is None:
            global builds
            self._system = make_system(self.backend, self.scene)
            builds += 1
            self.build_id = (os.getpid(), builds)
        return self._system

    @property
    def loop(self) -> EpisodeLoop:
        if self._loop is None:
            self._loop = EpisodeLoop(self.system, self.task)
        return self._loop

    @property
    def horizon(self) -> int:
        return self.task.moves

    @property
    def t(self) -> int:
        """Moves done in this episode (0 before the first reset)."""
        return 0 if self._loop is None else self._loop.t

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        options = options or {}
        cond = options.get("condition")
        set_name = options.get("condition_set", "benchmark")
        if cond is None:
            hi = np.array([TRANSLATION_RANGE] * 3 + [ROTATION_RANGE] * 3)
            cond = InitialCondition(self.np_random.uniform(-hi, hi, size=(2, 6)), "gym")
        elif not isinstance(cond, InitialCondition):
            if set_name not in NAMED_SETS:
                raise ConfigError(f"options['condition_set'] = {set_name!r}: expected one of {NAMED_SETS}")
            conds = load_condition_set(set_name)
            if not (isinstance(cond, (int, np.integer)) and 0 <= cond < len(conds)):
                raise ConfigError(f"options['condition'] = {cond!r}: expected an InitialCondition or a {set_name} "
                                  f"index 0 to {len(conds) - 1}")
            cond = conds[int(cond)]
        variation = None if self.randomization is None else self.randomization.draw(
            int(self.np_random.integers(2 ** 62)))
        if self._varied is None:
            self._varied = VariedSystems(self.backend, self.system, keep=1)
        self._loop = EpisodeLoop(self._varied(variation), self.task, variation=variation)
        obs = self.loop.start(cond)
        info = {"condition": cond.label, "contacts": obs.contacts}
        if variation is not None:
            info["variation"] = variation.summary()
        return to_observation(self.loop.seen(obs)[0].y), info

    def step(self, action):
        if self._loop is None or self.loop.done:
            raise RuntimeError("step() after the episode terminated (or before reset()): call reset()")
        t = self.loop.t
        move = self.actions.move(action, t)
        before = len(self.loop.trajectory.failures)
        obs, res = self.loop.step(Move(move))
        traj = self.loop.trajectory
        reward = self.task.reward(obs.y, self.loop.t)
        done = bool(self.loop.done)
        info = {"success": dict(traj.success), "contacts": obs.contacts, "max_contacts": res.max_contacts,
                "settled": res.settled, "failure": "; ".join(traj.failures[before:]), "t": self.loop.t,
                "move": move, "diverged": bool(res.diverged)}
        if done:
            info["is_success"] = traj.succeeded
        return to_observation(self.loop.seen(obs)[0].y), float(reward), done, False, info

    def render(self):
        if self.render_mode == "rgb_array":
            return (self.system if self._loop is None else self._loop.system).render(320, 240)
        return None

    def close(self):
        if self._varied is not None:
            self._varied.close()
            self._varied = None
        if self._system is not None:
            self._system.close()
            self._system, self._loop = None, None


class ResidualActions(gym.ActionWrapper, gym.utils.RecordConstructorArgs):
    """Residual actions on a ShoeEnv: action in [-1, 1]^8, move_t = demo_t + `residual_range` * action (clipped to
    the Move limits), demo_t the env's demonstration's move t (ActionMap 'residual'; ShoeEnv's docstring)."""

    def __init__(self, env: gym.Env, residual_range=RESIDUAL_RANGE):
        gym.utils.RecordConstructorArgs.__init__(self, residual_range=residual_range)
        gym.ActionWrapper.__init__(self, env)
        shoe = env.unwrapped
        demo = shoe.demonstration
        policy = demo.policy(shoe.stage)
        if not isinstance(policy, OpenLoopPolicy):
            raise ConfigError(f"action_mode 'residual': the demonstration {demo.name!r} is {demo.kind}; "
                              f"residuals need an open-loop one (moves as numbers)")
        self.actions = ActionMap("residual", policy.params.reshape(-1, ACT_DIM), residual_range)
        self.action_space = self.actions.space

    def action(self, action) -> np.ndarray:
        return self.actions.move(action, self.env.unwrapped.t)


def make_env(action_mode: str = "move", residual_range=RESIDUAL_RANGE, **kwargs) -> gym.Env:
    """`lacectl/Shoe-v0`'s entry point: a ShoeEnv (ShoeEnv's arguments in `kwargs`), for action_mode 'residual'
    wrapped in ResidualActions(residual_range)."""
    if action_mode not in ACTION_MODES:
        raise ConfigError(f"action_mode = {action_mode!r}: expected one of {ACTION_MODES}")
    env = ShoeEnv(**kwargs)
    return ResidualActions(env, residual_range) if action_mode == "residual" else env


if ENV_ID not in gym.registry:
    gym.register(ENV_ID, entry_point="lacectl.envs.shoe:make_env")
