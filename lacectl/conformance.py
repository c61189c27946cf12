"""What every ShoeSystem backend must do, as checks a backend anywhere can run against itself.

    from lacectl.conformance import check_backend
    check_backend("mujoco")                     # a registered backend, by name
    check_backend(MyEngineShoeSystem, demonstration="my-open-loop.yaml", sparse_demonstration=None)

Each check builds on the real engine and runs short rollouts; together they take about 15 s on MuJoCo, 2 minutes
on PyBullet and 6 on Drake (measured on a busy 2-core machine). check_backend runs them all (or those named in
`checks`) and raises a ConformanceError naming every check that failed and why; tests/conformance/ runs each as its
own test. The contract they hold a backend to is ShoeSystem's (lacectl.sim.system) and docs/writing-a-backend.md.
"""
from __future__ import annotations

import re
from typing import Callable

import numpy as np

from lacectl.controllers.demonstration import Demonstration
from lacectl.controllers.policies import OpenLoopPolicy
from lacectl.errors import MoveError
from lacectl.run.rollout import rollout, run_demonstration
from lacectl.sim import system as base
from lacectl.sim.backends import backend_entry, make_system
from lacectl.sim.inputs import Move
from lacectl.sim.lace_geometry import KEYPOINT_SPACING
from lacectl.sim.scene import SceneConfig
from lacectl.sim.system import ShoeSystem, SystemInfo
from lacectl.task.conditions import load_condition_set
from lacectl.task.task import Task

LACES = ("left", "right")


class ConformanceError(AssertionError):
    """A backend failed checks: `failures` maps each failed check's name to why."""

    def __init__(self, failures: dict):
        self.failures = dict(failures)
        super().__init__("; ".join(f"{name}: {why}" for name, why in failures.items()))


class BackendUnderTest:
    """A backend and what the checks need of it: a factory `make(scene or None) -> ShoeSystem`, the name it
    registers under (None for one given by its class), and its stage-1 demonstrations. `system` is one system
    built on first use and shared by the checks: reset() between them is the point."""

    def __init__(self, backend, demonstration="", sparse_demonstration=""):
        if isinstance(backend, str):
            backend_entry(backend)      # an UnknownBackendError or MissingExtraError, naming it, before anything
            self.name = backend
            self.make = lambda scene=None: make_system(backend, scene)
        elif callable(backend):
            self.name = None
            self.make = lambda scene=None: backend(SceneConfig() if scene is None else scene)
        else:
            raise TypeError(f"backend = {backend!r}: expected a registered backend's name or a ShoeSystem factory")
        self._demonstrations = {"": demonstration, "-sparse7": sparse_demonstration}
        self._system = None

    @property
    def system(self) -> ShoeSystem:
        if self._system is None:
            self._system = self.make()
        return self._system

    def demonstration(self, sparse: bool = False) -> Demonstration | None:
        """The stage-1 demonstration (sparse: in 7 moves) as given, loaded; "" is the built-in of the backend's
        name, `<name>-open-loop[-sparse7]`; None where the sparse one was given as None."""
        key = "-sparse7" if sparse else ""
        demo = self._demonstrations[key]
        if demo is None and sparse:
            return None
        if not isinstance(demo, Demonstration):
            demo = Demonstration.load(demo or f"{self.system.info.backend}-open-loop{key}")
            self._demonstrations[key] = demo
        return demo

    def close(self) -> None:
        if self._system is not None:
            self._system.close()
            self._system = None


def check_backend(backend, *, demonstration="", sparse_demonstration="", checks=None) -> list[str]:
    """Run the conformance checks (CHECKS, or the names in `checks`) against `backend`: a registered backend's
    name, a factory `scene -> ShoeSystem` (such as the class), or a BackendUnderTest (whose system is kept open).
    `demonstration` and `sparse_demonstration` (stage 1 in 7 moves; None skips its check) are Demonstrations, or
    their names or files; "" (the default) is the built-in of the backend's name, `<name>-open-loop[-sparse7]`.
    Returns the names of the checks run; a ConformanceError names each that failed and why."""
    names = list(CHECKS) if checks is None else list(checks)
    unknown = [n for n in names if n not in CHECKS]
    if unknown:
        raise ValueError(f"checks: unknown check {unknown[0]!r}; known: {', '.join(CHECKS)}")
    subject = (backend if isinstance(backend, BackendUnderTest)
               else BackendUnderTest(backend, demonstration, sparse_demonstration))
    failures, first = {}, None
    try:
        for name in names:
            try:
                CHECKS[name](subject)
            except Exception as e:      # a crash fails the check as an unmet expectation does
                failures[name] = f"{type(e).__name__}: {e}"
                first = first or e
    finally:
        if subject is not backend:
            subject.close()
    if failures:
        raise ConformanceError(failures) from first
    return names


# --- helpers --------------------------------------------------------------------------------------------------
def _require(ok, why: str) -> None:
    if not ok:
        raise AssertionError(why)


def _close(actual, expected, atol: float, what: str) -> None:
    np.testing.assert_allclose(actual, expected, rtol=1e-7, atol=atol, err_msg=what)


def _refused(error, pattern: str, what: str, call) -> None:
    """`call()`, which does `what`, raises `error` with a message matching `pattern`."""
    try:
        call()
    except error as e:
        _require(re.search(pattern, str(e)), f"{what}: {error.__name__} {str(e)!r} does not match {pattern!r}")
        return
    raise AssertionError(f"{what}: no {error.__name__} (expected one matching {pattern!r})")


def _arc_spacing(keypoints):
    return np.linalg.norm(np.diff(keypoints, axis=0), axis=1)


def _lace_points(system):
    return np.concatenate([system.lace_links(lace)[0] for lace in LACES])


def _stage1(subject):
    demo = subject.demonstration()
    return demo.policy(1), Task(demo.stage_ends(1))


CHECKS: dict[str, Callable[[BackendUnderTest], None]] = {}


def _check(fn):
    """Register `fn` as the check named after it."""
    CHECKS[fn.__name__] = fn
    return fn


# --- the checks -------------------------------------------------------------------------------------------------
@_check
def registered_and_describes_itself(b):
    """A ShoeSystem; its SystemInfo names the backend (as registered), the engine's version and the timestep the
    base class steps at."""
    s = b.system
    _require(isinstance(s, ShoeSystem), f"{type(s).__name__} is not a lacectl.sim.system.ShoeSystem")
    info = s.info
    _require(isinstance(info, SystemInfo), f"info = {info!r}: expected a SystemInfo")
    _require(isinstance(info.backend, str) and info.backend, f"info.backend = {info.backend!r}: expected a name")
    _require(b.name is None or info.backend == b.name, f"info.backend = {info.backend!r}, registered as {b.name!r}")
    _require(info.version, f"info.version = {info.version!r}: expected the engine's version")
    _require(0 < info.timestep <= 0.01, f"info.timestep = {info.timestep!r}: expected (0, 0.01] s")
    period = s.scene.controller.update_period        # both set by ShoeSystem.__init__ from the backend's timestep
    _require(s.dt == info.timestep and abs(s.steps_per_update * s.dt - period) < 1e-9, f"dt {s.dt} s, "
             f"steps_per_update {s.steps_per_update}: expected info.timestep and steps of the {period} s update")


@_check
def observation_layout(b):
    """y in R^183 in the documented order (lacectl.sim.spec), orthonormal gripper rotations, the scene's start
    poses and widths, time 0 after reset."""
    obs = b.system.reset()
    _require(obs.y.shape == (183,) and obs.keypoints.shape == (55, 3), f"y {obs.y.shape}, keypoints "
             f"{obs.keypoints.shape}: expected (183,) and (55, 3)")
    shapes = (obs.gripper_positions.shape, obs.gripper_rotations.shape, obs.widths.shape, obs.targets.shape)
    _require(shapes == ((2, 3), (2, 3, 3), (2,), (2, 4)), f"gripper positions, rotations, widths, targets: "
             f"shapes {shapes}, expected ((2, 3), (2, 3, 3), (2,), (2, 4))")
    _close(obs.y[:165], obs.keypoints.reshape(-1), 0, "y[:165]: the keypoints")
    for arm, at in ((0, 165), (1, 174)):
        R = obs.gripper_rotations[arm]
        _close(obs.y[at:at + 3], obs.gripper_positions[arm], 0, f"y[{at}:{at + 3}]: gripper {arm}'s position")
        _close(obs.y[at + 3:at + 9], np.r_[R[:, 0], R[:, 1]], 0, f"y[{at + 3}:{at + 9}]: its rotation's x, y")
        _close(R.T @ R, np.eye(3), 1e-6, f"gripper {arm}'s rotation is orthonormal")
    k = obs.keypoints        # left tip (y < 0, low) -> shoe -> right tip (y > 0, low)
    _require(k[0, 1] < -0.1 and k[-1, 1] > 0.1, f"keypoints run from y = {k[0, 1]:.3f} to {k[-1, 1]:.3f}: expected "
             f"the left tip (y < -0.1) first and the right tip (y > 0.1) last")
    _require(k[0, 2] < -0.5 and abs(k[27, 2] - 0.6) <= 1e-3, f"keypoint 0 at z = {k[0, 2]:.3f}, 27 at "
             f"z = {k[27, 2]:.4f}: expected the tip hanging below -0.5 and the middle on the connector at 0.6")
    g = SceneConfig().gripper
    _close(obs.gripper_positions, [g.left_position, g.right_position], 2e-3, "grippers at the scene's start")
    _close(obs.widths, [g.start_width] * 2, 1e-3, "gripper widths: the scene's start_width")
    _require(abs(obs.gripper_rotations[0][1, 1] - np.cos(g.left_rpy[0])) <= 0.01, "the left gripper's start roll")
    _require(obs.time == 0.0 and obs.contacts >= 0, f"time {obs.time}, contacts {obs.contacts} after reset")


@_check
def every_start_is_at_rest(b):
    """Nominal and perturbed: every lace link slower than 1 mm/s at t = 0, and still so after 3 s with the
    grippers holding."""
    for ic in (None, load_condition_set("benchmark")[7]):
        b.system.reset(ic)
        before = _lace_points(b.system)
        b.system.hold(0.05)
        speed = np.linalg.norm(_lace_points(b.system) - before, axis=1).max() / 0.05
        _require(speed < 1e-3, f"{ic.label if ic else 'nominal'}: a lace link at {speed:.3g} m/s at the start")
        b.system.hold(2.95)
        moved = np.linalg.norm(_lace_points(b.system) - before, axis=1).max()
        _require(moved < 1e-3, f"{ic.label if ic else 'nominal'}: a lace link moved {moved:.3g} m in 3 s")


@_check
def the_old_hanging_start_swings(b):
    """rest_settle_time 0 is the start before the rest: hung straight, it swings at about 0.1 m/s."""
    scene = SceneConfig.from_dict({"sim": {"rest_settle_time": 0.0, "settle_time": 0.5}})
    with b.make(scene) as s:
        before = _lace_points(s)
        s.hold(0.05)
        speed = np.linalg.norm(_lace_points(s) - before, axis=1).max() / 0.05
    _require(speed > 0.03, f"hung straight, the fastest lace link moves at {speed:.3g} m/s: expected > 0.03")


@_check
def the_rest_is_found_the_same_by_every_build(b):
    """A second build, the rest cache cleared, finds bitwise the same rest shape."""
    cached = b.system._rest
    base._REST_CACHE.clear()
    with b.make() as fresh:
        for arm, (x, y) in enumerate(zip(cached, fresh._rest)):
            _require(np.array_equal(x.directions, y.directions) and np.array_equal(x.bounds, y.bounds),
                     f"lace {arm}: the rest shape differs between two builds")


@_check
def a_perturbed_lace_hangs_in_the_rest_shape_from_its_moved_anchor(b):
    """An initial condition moves and turns the anchor link; the links after it keep their rest directions
    (the first joint takes up the turn), within the joint limits."""
    s = b.system
    s.reset()
    rest = [s.lace_links(lace)[1][1:, :, 2] for lace in LACES]
    s.reset(load_condition_set("benchmark")[2])
    _require(s.joint_excess() < 0.05, f"joint excess {s.joint_excess():.3g} rad after placing condition 2")
    for lace, r in zip(LACES, rest):
        dirs = s.lace_links(lace)[1][1:, :, 2]
        angle = np.median(np.arccos(np.clip(np.einsum("ij,ij->i", dirs, r), -1, 1)))
        _require(angle < 0.05, f"{lace} lace: its links turned a median {angle:.3g} rad from the rest directions")


@_check
def keypoints_are_5cm_apart_along_the_lace(b):
    """Arc-length keypoints: 5 cm chords on straight stretches, a little shorter across bends."""
    d = _arc_spacing(b.system.reset().keypoints)
    _require(np.all(d <= KEYPOINT_SPACING + 1e-6) and np.all(d > 0.045),
             f"keypoint spacing {d.min():.4f} to {d.max():.4f} m: expected (0.045, {KEYPOINT_SPACING}]")
    _require(abs(np.median(d) - KEYPOINT_SPACING) <= 1e-6, f"median keypoint spacing {np.median(d):.6f} m")


@_check
def point_on_lace(b):
    """Frames measured from the anchor; errors naming a bad `s` or lace."""
    s = b.system
    s.reset()
    f0 = s.point_on_lace("left", 0.0)
    _close(f0.position, [0, -0.06, 0.6], 1e-6, "the left lace's frame at s = 0: its anchor")
    _close(f0.rotation[:, 2], [0, -1, 0], 1e-6, "the left lace runs outwards (-y) from its anchor")
    _require(s.point_on_lace("right", 1.3).position[2] < -0.5, "the right lace's tip hangs below z = -0.5")
    _refused(ValueError, "s = 1.5", "point_on_lace('left', 1.5)", lambda: s.point_on_lace("left", 1.5))
    _refused(ValueError, "lace = 'middle'", "point_on_lace('middle', 0.1)", lambda: s.point_on_lace("middle", 0.1))


@_check
def gripper_tracks_a_commanded_displacement(b):
    """Within 2 mm and 2 mm of width, at the setpoint's speed limit, rotation held."""
    s = b.system
    start = s.reset().gripper_positions
    res = s.move(Move.from_arms([0.0, -0.05, 0.08, 0.02], [0.03, 0.02, -0.04, 0.0]))
    _require(res.settled and not res.diverged and res.wall_time > 0, f"the move ended {res}")
    obs = s.observe()
    _close(obs.gripper_positions - start, [[0, -0.05, 0.08], [0.03, 0.02, -0.04]], 0.002, "gripper displacements")
    _close(obs.widths, [0.03, 0.01], 0.002, "gripper widths")
    _close(obs.targets[:, 3], [0.03, 0.01], 0, "commanded widths")
    # 8 cm at 0.06 m/s on the leading axis: the setpoint's speed limit shows in the duration
    _require(0.08 / 0.06 < res.duration < 0.08 / 0.06 + 1.0, f"the move took {res.duration:.3f} s: expected "
             f"{0.08 / 0.06:.3f} to {0.08 / 0.06 + 1:.3f} s")
    _require(abs(obs.time - res.duration) <= 1e-6 * res.duration + 1e-12, f"time {obs.time}, the move's "
             f"duration {res.duration}")
    _close(obs.gripper_rotations, s.reset().gripper_rotations, 0.01, "the grippers' rotations are held")


@_check
def lace_length_and_joint_limits_kept_while_grippers_push_it(b):
    """No stretch or tear under contact, joint angles within their limits (+0.05 rad), measured from the link
    frames (system.joint_bend(lace)) and sampled at every control update."""
    s = b.system
    policy, task = _stage1(b)
    traj = rollout(s, policy, load_condition_set("benchmark")[0], task=task)
    _require(max(traj.max_contacts) > 0, "the grippers never touched the laces")
    for t, obs in enumerate(traj.observations):
        gap = _arc_spacing(obs.keypoints).max()
        _require(gap <= KEYPOINT_SPACING + 1e-4, f"after move {t - 1}: keypoints {gap:.4f} m apart (stretched)")
    _require(s.lace_defect() == "", f"lace defect: {s.lace_defect()}")
    for lace in LACES:
        _require(s.joint_bend(lace) < s.scene.lace.joint_limit + 0.05, f"{lace} lace bent {s.joint_bend(lace):.3f} "
                 f"rad, past its {s.scene.lace.joint_limit} rad limit")
    _require(0.0 <= max(traj.max_joint_excess) < 0.05, f"joint excess {max(traj.max_joint_excess):.3g} rad")


@_check
def stage1_succeeds_from_nominal(b):
    """The backend's demonstration lifts both laces, each by its own gripper, touching without passing through."""
    s = b.system
    policy, task = _stage1(b)
    traj = rollout(s, policy, None, task=task)
    _require(traj.success == {1: True}, f"stage 1 failed: {traj.failure}")
    _require(all(traj.settled), f"moves settled: {traj.settled}")
    _require(traj.observations[-1].gripper_positions[:, 2].min() > 0.6, "the grippers end below z = 0.6")
    touching = s.gripper_lace_contacts().tolist()
    _require(touching == [[True, False], [False, True]], f"gripper-lace contacts {touching}: expected each gripper "
             f"on its own lace")
    _require(0.0 <= s.penetration() < s.scene.lace.radius, f"penetration {s.penetration():.4g} m: expected "
             f"[0, the lace radius {s.scene.lace.radius})")
    force = s.gripper_lace_forces()
    _require(force.shape == (2, 2) and force[0, 1] == force[1, 0] == 0.0, f"gripper-lace forces {force.tolist()}")
    lifted_weight = 5 * s.scene.lace.link_mass * 9.81     # at least the lace's lifted links
    _require(force[0, 0] > lifted_weight and force[1, 1] > lifted_weight, f"gripper-lace forces {force.tolist()} N: "
             f"each gripper should carry at least {lifted_weight:.2f} N of its lace")
    _require(0 < max(traj.max_grip_force) < 1000.0, f"max grip force {max(traj.max_grip_force)} N")


@_check
def stage1_as_seven_sparse_moves_also_lifts_both_laces(b):
    """The backend's sparse demonstration (stage 1 in 7 moves, for the AIS chapter) lifts both laces too."""
    demo = b.demonstration(sparse=True)
    if demo is None:
        return
    traj = run_demonstration(b.system, demo, stage=1)
    _require(len(traj.moves) == 7, f"{len(traj.moves)} moves: expected 7")
    _require(traj.success == {1: True}, f"stage 1 failed: {traj.failure}")


@_check
def stage1_check_fails_when_the_grippers_miss(b):
    """The success check can fail: grippers lifted clear of the laces touch nothing."""
    s = b.system
    miss = OpenLoopPolicy([Move.from_arms([0, 0, 0.1, 0], [0, 0, 0.1, 0])])
    traj = rollout(s, miss, None, task=Task({1: 1}))
    _require(traj.success == {1: False} and "does not touch" in traj.failure, f"a miss judged {traj.success}, "
             f"{traj.failure!r}")
    _require(not s.gripper_lace_contacts().any(), "gripper-lace contacts reported with the grippers clear")
    _require(s.contacts() == 0 and s.penetration() == 0.0, f"{s.contacts()} contacts, penetration "
             f"{s.penetration()} m with nothing touching")
    _require(not s.gripper_lace_forces().any() and max(traj.max_grip_force) == 0.0, "a grip force with no grip")


@_check
def reset_gives_bitwise_the_rollout_of_a_fresh_system(b):
    """Reset is exact: a used system, reset, rolls out bitwise as a freshly built one."""
    policy = b.demonstration().policy(1).truncated(3)
    ic = load_condition_set("benchmark")[3]
    rollout(b.system, policy, load_condition_set("benchmark")[5])    # dirty it
    again = rollout(b.system, policy, ic).y
    with b.make() as fresh:
        first = rollout(fresh, policy, ic).y
    _require(np.array_equal(first, again), f"after a reset, y differs from a fresh system's by up to "
             f"{np.abs(first - again).max():.3g}")


@_check
def save_and_restore_state(b):
    """Branches from one state agree bitwise, and within 1 mm of the run that went on."""
    s = b.system
    s.reset(load_condition_set("benchmark")[1])
    m = Move.from_arms([0.0, 0.05, -0.02, 0], [0.0, -0.05, -0.02, 0])
    s.move(m)
    saved, t = s.save_state(), s.sim_time()
    s.move(m)
    went_on = s.observe()
    _require(went_on.contacts > 0, "no contacts in the state after the second move (the check needs some)")
    s.restore_state(saved)
    _require(s.sim_time() == t, f"restored to time {s.sim_time()}, saved at {t}")
    s.move(m)
    y = s.observe().y
    s.restore_state(saved)
    s.move(m)
    _require(np.array_equal(s.observe().y, y), "two branches from one saved state differ")
    gap = np.abs(y - went_on.y).max()        # the contact solver's warm start may differ
    _require(gap < 1e-3, f"a branch is {gap:.3g} from the run that went on: expected < 1e-3")


@_check
def a_run_in_the_engines_own_windows_is_the_run_update_by_update(b):
    """A move without a callback (where run_updates may take windows of updates) ends as the same move with one
    (every update run by the base class): the same state bitwise, the same end, duration and peaks. Skipped where
    the backend keeps the base class's run_updates."""
    if type(b.system).run_updates is ShoeSystem.run_updates:
        return
    s, moves = b.system, [Move.from_arms([0.0, 0.05, -0.02, 0], [0.0, -0.05, -0.02, 0]),
                          Move.from_arms([0, 0, 0.08, 0], [0, 0, 0.08, 0])]
    runs = []
    for callback in (None, lambda system: None):
        s.reset(load_condition_set("benchmark")[1])
        results = [s.move(m, callback=callback) for m in moves]
        runs.append(([(r.settled, r.diverged, r.reason, r.duration, r.max_contacts, r.max_joint_excess)
                      for r in results], [r.max_grip_force for r in results], s.observe().y))
    (ends, forces, y), (ends_by_hand, forces_by_hand, y_by_hand) = runs
    _require(ends == ends_by_hand, f"windows ended the moves as {ends}, update by update as {ends_by_hand}")
    _close(np.array(forces), np.array(forces_by_hand), 1e-9, "the largest gripper-lace force")
    _require(np.array_equal(y, y_by_hand), f"windows left y {np.abs(y - y_by_hand).max():.3g} from update by update")


@_check
def initial_conditions_move_the_laces(b):
    """The anchors move by the sampled translation."""
    s = b.system
    nominal = s.reset().keypoints
    ic = load_condition_set("benchmark")[2]
    moved = np.abs(s.reset(ic).keypoints - nominal).max()
    _require(0.005 < moved < 0.3, f"condition 2 moved the keypoints up to {moved:.3g} m: expected 0.005 to 0.3")
    for arm, lace, y in ((0, "left", -0.06), (1, "right", 0.06)):
        _close(s.point_on_lace(lace, 0.0).position, np.array([0, y, 0.6]) + ic.offsets[arm, :3], 1e-6,
               f"the {lace} anchor moved by the condition's translation")


@_check
def bad_input_is_refused_with_its_value(b):
    """NaN, wrong shapes, out-of-range moves, a wrong initial condition; nothing runs."""
    s = b.system
    s.reset()
    _refused(MoveError, "non-finite", "a NaN move", lambda: s.move(np.full(8, np.nan)))
    _refused(MoveError, r"shape \(2, 4\) or \(8,\), got \(3,\)", "a move of 3 numbers", lambda: s.move(np.zeros(3)))
    _refused(MoveError, "left dz = 0.9", "a move 0.9 m up", lambda: s.move(Move.from_arms([0, 0, 0.9, 0], [0] * 4)))
    _refused(TypeError, "expected an InitialCondition", "reset('condition 3')", lambda: s.reset("condition 3"))
    _require(s.observe().time == 0.0, f"time {s.observe().time} after refused input: something ran")


@_check
def a_diverging_simulation_is_a_failed_rollout(b):
    """A gain far past any timestep's stability limit ends in a failed rollout, not an exception."""
    scene = SceneConfig()
    scene.controller.kp = 1e8
    scene.controller.force_limit = 1e12
    with b.make(scene) as s:
        move = Move.from_arms([0, 0, 0.05, 0], [0, 0, 0.05, 0])
        traj = rollout(s, OpenLoopPolicy([move] * 3), None, task=Task({1: 3}))
    _require("diverged" in traj.failure and traj.failure.startswith("move 0"), f"failure {traj.failure!r}: expected "
             f"move 0 to have diverged")
    _require(traj.success == {1: False}, f"a diverged rollout judged {traj.success}")


@_check
def invalid_move_from_a_policy_ends_the_rollout(b):
    """A policy's NaN move is a failure with its reason."""
    class Bad:
        def reset(self, obs, system):
            pass

        def act(self, obs, t, system):
            return np.full(8, np.nan)
    traj = rollout(b.system, Bad(), None, task=Task(moves=2))
    _require("invalid move" in traj.failure and traj.moves == [], f"failure {traj.failure!r}, moves {traj.moves}")


@_check
def render_shows_the_scene(b):
    """Both laces in the picture, the left (red) on the left as the camera looks."""
    s = b.system
    s.reset()
    img = s.render(160, 120)
    _require(img.shape == (120, 160, 3) and img.dtype == np.uint8, f"image {img.shape} {img.dtype}: expected "
             f"(120, 160, 3) uint8")
    _require((img.reshape(-1, 3).std(axis=0) > 10).all(), "the image is nearly uniform")
    red = (img[..., 0] > 150) & (img[..., 1] < 90) & (img[..., 2] < 90)
    blue = (img[..., 2] > 150) & (img[..., 0] < 90)
    _require(red.sum() > 20 and blue.sum() > 20, f"{red.sum()} red and {blue.sum()} blue pixels: expected both laces")
    _require(np.argwhere(red)[:, 1].mean() < np.argwhere(blue)[:, 1].mean(), "the left (red) lace is on the right")
