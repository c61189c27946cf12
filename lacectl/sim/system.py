"""The ShoeSystem interface every physics backend implements.

A backend supplies the engine: build and restore its world, place a lace and
the grippers, advance the physics by one control update, read the raw state
(lace link poses, gripper poses, contacts) and say when it has diverged. This
base class owns the control flow around it, the same for every backend:
reset() (the initial condition, the settle tail), move() and the loop of
setpoint updates, settle and divergence checks that runs it; and it turns the
raw state into the observation y in R^183 (lacectl.sim.spec), lace frames for
closed-loop primitives and the lace-defect check.

The contract a backend fulfils is in one place, ShoeSystem's two sections "engine
hooks" (what the control flow calls) and "the state a backend reads out" (what the
rest of lacectl reads); each method's docstring says what it takes and returns, in
which units and frames. lacectl.conformance.check_backend holds a backend to it.
"""
from __future__ import annotations

import abc
import math
import time
from dataclasses import dataclass, field

import numpy as np

from lacectl.errors import ConfigError, MoveError
from lacectl.sim.arm_drive import ArmDrive
from lacectl.sim.backends import registered_with_robot
from lacectl.sim.gripper_control import SetpointGenerator, set_move_goals, steps_per_update
from lacectl.sim.inputs import InitialCondition, Move
from lacectl.sim.lace_geometry import LaceGeometry, joint_angles
from lacectl.sim.scene import SceneConfig

LACES = ("left", "right")
SIDES = (-1.0, 1.0)     # the left lace and gripper are on -y, the right on +y


@dataclass(frozen=True)
class Frame:
    """A pose in the world: position (3,) and rotation matrix (3, 3)."""
    position: np.ndarray
    rotation: np.ndarray


@dataclass
class Observation:
    """What the simulator shows after a move.

    y: (183,) = 55 lace keypoints x 3, then per gripper position (3) and the
    first two columns of its rotation matrix (6), left then right.
    """
    keypoints: np.ndarray           # (55, 3), left tip -> shoe -> right tip
    gripper_positions: np.ndarray   # (2, 3)
    gripper_rotations: np.ndarray   # (2, 3, 3)
    widths: np.ndarray              # (2,)
    targets: np.ndarray             # (2, 4): commanded position and width per arm
    contacts: int
    time: float

    @property
    def y(self) -> np.ndarray:
        grip = [np.concatenate([p, r[:, 0], r[:, 1]])
                for p, r in zip(self.gripper_positions, self.gripper_rotations)]
        return np.concatenate([self.keypoints.reshape(-1), *grip])


@dataclass
class MoveResult:
    """How a move ended: settled, diverged, or neither (the time limit, grippers still moving)."""
    settled: bool
    diverged: bool
    reason: str
    duration: float        # sim seconds the move took
    max_contacts: int
    wall_time: float = 0.0
    max_grip_force: float = 0.0     # N: the largest gripper-lace normal force at any control update
    max_joint_excess: float = 0.0   # rad: how far the furthest lace joint went past its limit (0 within it)
    arm_error: MoveError | None = None  # with arms: the move's setpoints could not be followed (which arm, why)


@dataclass(frozen=True)
class RestShape:
    """A lace at rest: its links' directions after the anchor (n - 1, 3), world frame, and per joint angle the
    bound a placement keeps within (the joint limit, or the rest's own angle where a soft limit let it past)."""
    directions: np.ndarray
    bounds: np.ndarray


@dataclass(frozen=True)
class SystemInfo:
    """What a backend is, as data: its name, engine version, timestep and engine settings."""
    backend: str
    version: str
    timestep: float
    extras: dict = field(default_factory=dict)


# the camera every backend's render() starts from: the shoe, the hanging laces and the grippers up at 1.05 m in view
DEFAULT_CAMERA = {"target": [0.0, 0.0, 0.3], "distance": 2.0, "yaw": 60.0, "pitch": -15.0}


# 1/s: the mass-proportional damping the nominal laces settle to rest under, once at build; twice the
# slowest swing's angular frequency (a whole lace about its anchor, ~3 rad/s), so that swing is damped critically
REST_DECAY = 6.0
_REST_CACHE: dict = {}      # (backend class, scene YAML) -> rest joint positions: found once per process

# physics steps one run of control updates (the rest settle, a settle, a move, a hold) may take: 25 x the default
# 8 s move at 1 ms, about two minutes of PyBullet (1 700 steps/s) and five of Drake on one core. Each duration and
# timestep the scene holds is within its range, but not every combination, and an engine's own timestep (MuJoCo's,
# Drake's) is not the scene's: checked once the backend knows its step, before it builds anything.
MAX_STEPS_PER_RUN = 200_000


def _max_angle(rots) -> float:
    return float(np.abs(joint_angles(rots)).max())


class Run:
    """One run of control updates (a settle, a move, a hold) as it goes: how many updates and physics steps, the
    settle threshold, and its MoveResult, whose peaks (max_...) rise at every update."""

    def __init__(self, system: "ShoeSystem", duration: float, stop_when_settled: bool, damp: bool = False):
        self.system, self.stop_when_settled, self.damp = system, stop_when_settled, damp
        self.damping = system.rest_damping() if damp else 1.0
        self.per_update = system.steps_per_update
        self.n_steps = int(round(duration / system.dt))
        self.updates = -(-self.n_steps // self.per_update)
        self.interval = self.per_update * system.dt
        self.settle_speed_squared = system.scene.controller.settle_speed ** 2
        self.t0 = system.sim_time()
        self.res = MoveResult(False, False, "", 0.0, 0)

    def steps_at(self, k: int) -> int:
        """Physics steps after update `k`: a whole update's, the last one what is left of the duration."""
        return min(self.per_update, self.n_steps - k * self.per_update)

    def end(self, divergence: str, settled: bool, lost: str = "") -> MoveResult:
        """The MoveResult: diverged where `divergence` names a reason, else ended where `lost` says why the arms lost
        a gripper, else settled or at the time limit."""
        res = self.res
        res.diverged = bool(divergence)
        res.settled = settled and not res.diverged and not lost
        res.reason = divergence or lost or ("settled" if settled else "time limit: grippers still moving")
        res.duration = self.system.sim_time() - self.t0
        return res


class ShoeSystem(abc.ABC):
    """A shoe scene; reset() returns it to an initial condition, bitwise as a freshly built system would be.

    A backend's constructor reads its engine settings (lacectl.sim.scene.backend_settings, into its settings
    dataclass), calls `super().__init__(scene, timestep, timestep_setting)` before it builds anything, builds its
    world and calls reset(). It implements every abstract method below; the base class calls the engine hooks.
    World frame: z up, the shoe along x, the left lace and gripper on -y. Units SI: m, s, rad, kg, N.
    """

    # the most links per lace the engine itself can build, where that is below the scene's own limit (None: no
    # such limit), and why: checked before anything is built
    max_links_per_lace: int | None = None
    max_links_why: str = ""
    # what may carry the grippers in this engine (scene.robot.kind): checked before anything is built
    robots: tuple = ("floating",)

    def __init__(self, scene: SceneConfig, timestep: float, timestep_setting: str):
        """`timestep`: the backend's physics step in s, from its setting `timestep_setting` (named in errors, e.g.
        'scene.backend.mujoco.timestep' or 'scene.sim.timestep'). Sets `dt` (s) and `steps_per_update` (physics
        steps per setpoint update), once the lace is within the engine's `max_links_per_lace`, the steps each of
        the scene's durations implies at that step within MAX_STEPS_PER_RUN, and the update a whole number of
        steps; a ConfigError otherwise."""
        n, limit = len(scene.lace.link_lengths), self.max_links_per_lace
        if limit is not None and n > limit:
            raise ConfigError(f"scene.lace.link_lengths: {n} links per lace; {self.max_links_why}")
        if scene.robot.kind not in self.robots:
            raise ConfigError(f"scene.robot.kind = {scene.robot.kind!r}: not in this engine ({type(self).__name__} "
                              f"carries the grippers as {', '.join(self.robots)}); engines with it: "
                              f"{', '.join(registered_with_robot(scene.robot.kind)) or 'none'}")
        self.scene = scene
        self.dt = float(timestep)
        self._timestep_setting = timestep_setting
        sim = scene.sim
        for what, seconds in (("scene.sim.rest_settle_time", sim.rest_settle_time),
                              ("scene.sim.settle_time", sim.settle_time),
                              ("scene.controller.move_time_limit", scene.controller.move_time_limit)):
            self._check_steps(what, seconds)
        self.steps_per_update = steps_per_update(scene.controller, self.dt, timestep_setting)
        self.geometry = LaceGeometry(scene.lace)
        self.setpoints: list[SetpointGenerator] = []     # one per gripper, left then right
        self._time = 0.0
        self._rest = None       # per lace, its links' directions at rest (found once, on the first reset)
        self.arms = None        # with arms (scene.robot.kind), their drive: lacectl.sim.arm_drive.ArmDrive
        if scene.robot.kind != "floating":
            self.arms = ArmDrive(scene, self.steps_per_update * self.dt)

    def _check_steps(self, what: str, seconds: float) -> None:
        steps = seconds / self.dt
        if steps > MAX_STEPS_PER_RUN:
            raise ConfigError(f"{what} = {seconds} s at {self._timestep_setting} = {self.dt} s: {round(steps)} physics "
                              f"steps, more than the {MAX_STEPS_PER_RUN} one run of control updates may take "
                              f"(lacectl.sim.system.MAX_STEPS_PER_RUN); shorten it or lengthen the step")

    # --- the control flow, the same for every backend -----------------------------
    def reset(self, ic: InitialCondition | None = None) -> Observation:
        """Back to the built world, apply initial condition `ic` (None: nominal) to the laces' rest shape
        (found once, on the first reset), settle for `scene.sim.settle_time` with the grippers holding their
        start (damped, as the rest was found), time back to 0."""
        ic = InitialCondition.nominal() if ic is None else ic
        if not isinstance(ic, InitialCondition):
            raise TypeError(f"ic = {ic!r}: expected an InitialCondition or None")
        if self._rest is None and self.scene.sim.rest_settle_time > 0:
            key = (type(self), self.scene.to_yaml())
            if key not in _REST_CACHE:
                _REST_CACHE[key] = self._find_rest()
            self._rest = _REST_CACHE[key]
        self._place_start(ic, self._rest)
        if self.scene.sim.settle_time > 0:
            # from the rest shape the laces settle damped, as the rest was found; hung straight, they swing
            self._run(self.scene.sim.settle_time, stop_when_settled=False, damp=self._rest is not None)
        self._time = 0.0
        return self.observe()

    def rest_damping(self) -> float:
        """The factor every lace velocity is scaled by at each control update of a damped settle: mass-proportional
        damping at REST_DECAY."""
        return math.exp(-REST_DECAY * self.steps_per_update * self.dt)

    def _place_start(self, ic: InitialCondition, rest) -> None:
        """The built world with each lace placed for `ic` (in the rest's shape, or hanging straight where
        `rest` is None) and the grippers at their start, time 0."""
        self.restore_world()
        for arm, offsets in enumerate(ic.offsets):
            self.place_lace(arm, offsets, None if rest is None else rest[arm])
        g = self.scene.gripper
        self.setpoints = [SetpointGenerator(self.scene.controller, p, g.start_width)
                          for p in (g.left_position, g.right_position)]
        self.place_grippers()
        self._time = 0.0

    def _find_rest(self) -> list:
        """The nominal laces' rest: hung straight, then `sim.rest_settle_time` s with the grippers holding
        their start and every lace velocity scaled by exp(-REST_DECAY * dt) at each control update: damping
        in proportion to mass, so every swing, the slowest included, dies at REST_DECAY / 2 per second or
        faster. Kept: each lace's link directions after its anchor (world frame), the shape an initial
        condition hangs from its moved anchor (lace_geometry.angles_towards)."""
        self._place_start(InitialCondition.nominal(), None)
        self._run(self.scene.sim.rest_settle_time, stop_when_settled=False, damp=True)
        limit = self.scene.lace.joint_limit if self.scene.lace.joint_limit < math.pi else math.inf
        return [RestShape(self.lace_links(lace)[1][1:, :, 2].copy(),
                          np.maximum(limit, np.abs(self.lace_joint_positions(arm))))
                for arm, lace in enumerate(LACES)]

    def move(self, move: Move, callback=None) -> MoveResult:
        """Run one motion primitive until both grippers settle or `controller.move_time_limit`.

        `callback(system)`, if given, is called at every setpoint update (for rendering).
        A blown-up simulation is reported in the result (diverged, with the reason), never raised.
        """
        if not isinstance(move, Move):
            move = Move(move)
        wall = time.perf_counter()
        set_move_goals(self.setpoints, move, self.scene.gripper.max_width)
        res = self._run(self.scene.controller.move_time_limit, stop_when_settled=True, callback=callback)
        res.wall_time = time.perf_counter() - wall
        if self.arms is not None and self.arms.lost:
            res.arm_error = MoveError(f"move {move.name!r}: {self.arms.lost}")
        return res

    def _run(self, duration: float, stop_when_settled: bool, callback=None, damp: bool = False) -> MoveResult:
        """Up to `duration` sim seconds of control updates: advance the setpoints, hand them to the
        engine, watch for divergence, stop once settled (if asked), step the physics. The largest
        gripper-lace force and joint excess are sampled at every update; `damp`: the laces damped at each
        (scale_lace_velocities by rest_damping()), as the rest is found. Without a callback a backend may run
        whole windows of updates itself (run_updates); what it cannot vouch for runs here, update by update. With
        arms, every update runs here (the IK is a QP an update), and a run ends once the arms have lost a gripper."""
        run = Run(self, duration, stop_when_settled, damp)
        self.begin_run()
        if self.arms is not None and self.arms.lost:
            return run.end(self.divergence(), settled=False, lost=self.arms.lost)
        k, by_hand = 0, 0           # by_hand: updates to run here before the backend's window is tried again
        if self.arms is not None:
            by_hand = run.updates
        while k < run.updates:
            if callback is None and by_hand == 0:
                done, k, by_hand = self.run_updates(run, k)
                if done is not None:
                    return done
                continue
            done = self.update(run, k, callback)
            if done is not None:
                return done
            self.advance(run.steps_at(k))
            k, by_hand = k + 1, max(0, by_hand - 1)
        return run.end(self.divergence(), settled=False)

    def update(self, run: "Run", k: int, callback=None) -> MoveResult | None:
        """Control update `k` of `run`, up to the physics step: the setpoints, the engine's targets, the callback,
        and from the second update on the checks; the run's MoveResult where it ends here, else None."""
        for sp in self.setpoints:
            sp.update()
        self.apply_setpoints()
        if self.arms is not None and self.arms.lost:
            return run.end(self.divergence(), settled=False, lost=self.arms.lost)
        if run.damp:
            self.scale_lace_velocities(run.damping)
        if callback is not None:
            callback(self)
        if not k:
            return None
        res = run.res
        res.max_contacts = max(res.max_contacts, self.contacts())
        reason = self.divergence_screen(run.interval)
        if reason:
            return run.end(reason, settled=False)
        forces = self.gripper_lace_forces()
        res.max_grip_force = max(res.max_grip_force, float(forces.max()))
        if self.arms is not None and forces.max() > self.scene.robot.max_contact_force:
            self.arms.lost = self.arms.pressed(forces)
            return run.end(self.divergence(), settled=False, lost=self.arms.lost)
        res.max_joint_excess = max(res.max_joint_excess, self.joint_excess())
        if run.stop_when_settled and self.settled(run):
            return run.end(self.divergence(), settled=True)
        return None

    def settled(self, run: "Run") -> bool:
        """Both setpoints at their goals and both grippers slower than controller.settle_speed."""
        return (all(sp.reached for sp in self.setpoints)
                and all(v < run.settle_speed_squared for v in self.gripper_speeds_squared()))

    def hold(self, seconds: float) -> MoveResult:
        """Let the physics run `seconds` with every gripper holding its commanded pose (e.g. to see whether a
        knot stays tied); divergence is reported as in a move. More than MAX_STEPS_PER_RUN steps is a ConfigError."""
        self._check_steps("hold: seconds", seconds)
        return self._run(seconds, stop_when_settled=False)

    def sim_time(self) -> float:
        return self._time

    # --- engine hooks: what the control flow (reset, move, hold) calls; a backend implements them ------------
    @abc.abstractmethod
    def restore_world(self) -> None:
        """Back to the world as built: every body where the build put it, at rest, and the engine's own state
        (warm starts, contact caches) as a fresh build has it, so that a reset system rolls out bitwise as a freshly
        built one. Restore rather than rebuild where the engine allows (MuJoCo's mj_resetData is exact)."""

    @abc.abstractmethod
    def place_lace(self, arm: int, offsets: np.ndarray, rest: RestShape | None) -> None:
        """Lace `arm` (0 left, 1 right) placed at rest. `offsets` (6,): its welded anchor link moved by
        offsets[:3] (m, world frame) and turned by roll, pitch, yaw offsets[3:] (rad, R = Rz Ry Rx, applied in
        the world frame after the anchor's built rotation) about its inner end at (0, -+lace.anchor_y,
        lace.anchor_z). The joints after it: the `rest` shape, lace_geometry.angles_towards(R_anchor,
        rest.directions, rest.bounds); where `rest` is None, hanging straight down, hanging_angles(R_anchor, n)."""

    @abc.abstractmethod
    def lace_joint_positions(self, arm: int) -> np.ndarray:
        """Lace `arm`'s joint angles (rad), shape (2 (n - 1),) for n links: per joint from the anchor to the tip,
        about the parent link's x, then its y (R_child = R_parent Rx(a) Ry(b)), the order place_lace sets them in.
        The base class bounds the rest shape and reads joint-limit excess with them."""

    @abc.abstractmethod
    def scale_lace_velocities(self, factor: float) -> None:
        """Every lace joint's velocity multiplied by `factor` (0 < factor <= 1): the base class damps the laces
        to rest with it at every control update of the rest settle and of the settle after a placement."""

    @abc.abstractmethod
    def place_grippers(self) -> None:
        """Both grippers at their start (scene.gripper's positions, rpy and start_width), at rest, with their
        controllers (PID integrals, the engine's servo targets) reset to the new `self.setpoints`."""

    def begin_run(self) -> None:
        """Optional: called before each run of control updates (e.g. to remember where bodies are)."""

    def run_updates(self, run: Run, k: int) -> tuple[MoveResult | None, int, int]:
        """Optional: run control updates from `k` of `run` in the engine's own loop, each exactly as update() and
        advance() would. Returns (the MoveResult where the run ended, else None; the next update; how many updates
        the base class is to run one by one before asking again, e.g. a window replayed after an anomaly it cannot
        judge). By default every update runs one by one."""
        return None, k, run.updates - k

    @abc.abstractmethod
    def apply_setpoints(self) -> None:
        """Hand each setpoint's current target to the engine's controllers: `sp.current` of `self.setpoints`
        (left then right) is x, y, z (m, world frame) and the finger width (m). Called at every control update,
        before advance()."""

    @abc.abstractmethod
    def advance(self, steps: int) -> None:
        """Step the physics `steps` timesteps of `dt` with the gripper control applied, adding the simulated
        time to `self._time` (s). An engine that fails part way stops there and says why in divergence()."""

    @abc.abstractmethod
    def gripper_speeds_squared(self) -> list:
        """Each gripper body's squared linear speed (m^2/s^2), left then right: a move has settled once both
        are below controller.settle_speed squared."""

    @abc.abstractmethod
    def divergence(self) -> str:
        """'' if the simulation is sound, else why not, in a few words naming the body (e.g. 'left gripper
        diverged: speed 31 m/s'): the full check, where a run of control updates ends. Every body slower than
        sim.max_speed, a finite state, no warning from the engine, then self.lace_defect()."""

    def divergence_screen(self, interval: float) -> str:
        """Optional: the check at every control update, `interval` s after the last; by default the full
        divergence(). A cheaper screen passes what is surely sound and defers to divergence() otherwise."""
        return self.divergence()

    # --- the state a backend reads out: what the rest of lacectl reads -----------------------------------------
    @property
    @abc.abstractmethod
    def info(self) -> SystemInfo:
        """What the backend is: its registered name, the engine's version, the timestep `dt` (s) and its engine
        settings (name -> value) in `extras`."""

    @abc.abstractmethod
    def lace_links(self, lace: str) -> tuple[np.ndarray, np.ndarray]:
        """Per link of lace `lace` ('left' or 'right'), anchor to tip, n = len(scene.lace.link_lengths): start
        points (n, 3) (m, world frame) and rotations (n, 3, 3), each link's z along the lace from its start."""

    @abc.abstractmethod
    def gripper_state(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Left then right: positions (2, 3) (m, world frame) and rotations (2, 3, 3) of each gripper's frame
        (its fingers slide along x and point along +y), widths (2,) (m, between the inner finger faces), and
        the commanded goals (2, 4), `sp.goal` of `self.setpoints` (x, y, z, width)."""

    @abc.abstractmethod
    def contacts(self) -> int:
        """The number of contact points now, between any two bodies."""

    @abc.abstractmethod
    def gripper_lace_contacts(self) -> np.ndarray:
        """(2, 2) bool: [gripper, lace] touching now, grippers and laces left then right (fingers included)."""

    @abc.abstractmethod
    def gripper_lace_forces(self) -> np.ndarray:
        """(2, 2) N: [gripper, lace] the normal force summed over their contact points now (fingers included);
        the base class samples its largest entry at every control update (MoveResult.max_grip_force)."""

    @abc.abstractmethod
    def penetration(self) -> float:
        """The deepest interpenetration of any contact now, in metres (0 without contacts)."""

    @abc.abstractmethod
    def save_state(self):
        """A branch point: an object restore_state takes back, every restore of which continues bitwise the
        same. It holds the engine's state and the controllers' (`self.setpoints`' state(), PID integrals,
        `self._time`)."""

    @abc.abstractmethod
    def restore_state(self, state) -> None:
        """Back to the branch point `state` (from save_state); a ValueError where it can no longer be restored."""

    @abc.abstractmethod
    def render(self, width: int = 640, height: int = 480, camera: dict | None = None) -> np.ndarray:
        """An RGB image (height, width, 3) uint8 of the shoe, both laces and both grippers, seen from
        DEFAULT_CAMERA updated by `camera` (its keys: target, distance, yaw, pitch, as PyBullet's camera)."""

    def close(self) -> None:
        """Release the engine (clients, renderers); the system is not used after it. By default nothing."""

    # --- shared by every backend ---------------------------------------------------
    def observe(self) -> Observation:
        left, right = self.lace_links("left"), self.lace_links("right")
        pos, rot, widths, targets = self.gripper_state()
        return Observation(
            keypoints=self.geometry.keypoints(left[0], left[1], right[0], right[1]),
            gripper_positions=pos, gripper_rotations=rot, widths=widths, targets=targets,
            contacts=self.contacts(), time=self.sim_time())

    def point_on_lace(self, lace: str, s: float) -> Frame:
        """The frame `s` metres along `lace` ('left' or 'right') from its anchor at the shoe."""
        if lace not in LACES:
            raise ConfigError(f"lace = {lace!r}: expected one of {LACES}")
        starts, rots = self.lace_links(lace)
        p, r = self.geometry.frame_at(starts, rots, s)
        return Frame(p, r)

    def joint_excess(self) -> float:
        """How far (rad) the furthest lace joint of either lace is past scene.lace.joint_limit now (0 within)."""
        limit = self.scene.lace.joint_limit
        if limit >= math.pi:
            return 0.0
        return max(0.0, max(float(np.abs(self.lace_joint_positions(arm)).max()) for arm in (0, 1)) - limit)

    def joint_bend(self, lace: str) -> float:
        """The largest universal-joint angle along `lace` (rad), from its link frames."""
        return _max_angle(self.lace_links(lace)[1])

    def lace_defect(self) -> str:
        """'' if the laces are sound, else why not (NaN, a torn link, a joint far past its limit:
        the solver has lost the lace, as PyBullet does with too few iterations or too long a step)."""
        sim, limit = self.scene.sim, self.scene.lace.joint_limit
        for lace in LACES:
            starts, rots = self.lace_links(lace)
            if not (np.all(np.isfinite(starts)) and np.all(np.isfinite(rots))):
                return f"{lace} lace state is not finite"
            gap = self.geometry.max_gap(starts, rots)
            if gap > sim.max_link_gap:
                return f"{lace} lace torn: links {gap:.3f} m apart"
            bend = _max_angle(rots)
            if limit < math.pi and bend > limit + sim.max_joint_excess:
                return f"{lace} lace broke its joint limit: a joint at {bend:.2f} rad, limit {limit} rad"
        return ""

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
