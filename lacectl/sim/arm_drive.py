"""Two arms carrying the grippers inside a simulation (issue 29; `scene.robot.kind: iiwa`).

A backend with arms hands every control update's setpoints to `ArmDrive.command`, which runs one step of the
two-arm differential IK (lacectl.sim.diff_ik: a QP solved by OSQP) from the joint positions it commanded
last and returns the new joint positions and rates for the engine's joint servos. The IK runs on the commanded
joints, as a position-controlled arm's trajectory streaming does (KUKA's FRI, ROS's joint trajectory controllers):
the servos' lag under load is the engine's to show, and the IK stays a deterministic function of the setpoints.
Where the IK can no longer keep a gripper within the scene's tolerances of its setpoint, `lost` says which arm
and why, and the move ends there (ShoeSystem.update), never a silent drift.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from lacectl.errors import ConfigError
from lacectl.sim.diff_ik import Obstacle, TwoArmDiffIK, rotation_error
from lacectl.sim.arm import ArmModel
from lacectl.sim.inputs import ARMS
from lacectl.sim.lace_geometry import rpy_matrix

REACH_SLACK = 0.005     # m: a setpoint this far past the arm's straightened reach is 'reach', not a limit
ROBOT_MODELS = {"iiwa": "iiwa14"}       # scene.robot.kind -> lacectl/data/robots/<name>.yaml
# the arms' joint servos in an engine that servos joints implicitly (MuJoCo's position actuators, Drake's SAP PD):
# stiff as a joint impedance controller run stiff (the iiwa's own goes to 5000 N m/rad), damped near critically for
# the links' inertia with the rotors' (armature), under KUKA's torque limits (the robot file's)
SERVO_KP = 3000.0           # N m/rad
SERVO_KV = 100.0            # N m s/rad
ROTOR_INERTIA = 0.1         # kg m^2, each joint's reflected rotor inertia (about the iiwa's)


def shoe_obstacle(scene) -> Obstacle:
    """The shoe as the capsule the IK keeps the arms from."""
    c, L = np.array(scene.shoe.center, dtype=float), scene.shoe.length
    return Obstacle(c - [L / 2, 0, 0], c + [L / 2, 0, 0], scene.shoe.radius)


def gripper_frames(scene, points) -> np.ndarray:
    """(2, 4, 4) gripper targets at `points` (2, >= 3: x, y, z first), the scene's gripper orientations kept."""
    rots = [rpy_matrix(scene.gripper.left_rpy), rpy_matrix(scene.gripper.right_rpy)]
    T = np.tile(np.eye(4), (2, 1, 1))
    for s in range(2):
        T[s, :3, :3] = rots[s]
        T[s, :3, 3] = points[s][:3]
    return T


def solve_ik(arm: ArmModel, base, T, q, iterations: int = 100):
    """Damped least-squares (Levenberg-Marquardt) IK of frame T from q; the joints and the remaining position and
    rotation errors."""
    for _ in range(iterations):
        G, J, _, _ = arm.jacobian(q, base)
        e = np.concatenate([T[:3, 3] - G[:3, 3], rotation_error(G[:3, :3], T[:3, :3])])
        if np.abs(e).max() < 1e-10:
            break
        q = q + J.T @ np.linalg.solve(J @ J.T + 1e-6 * np.eye(6), e)
    return q, float(np.linalg.norm(e[:3])), float(np.linalg.norm(e[3:]))


def why_lost(arm: ArmModel, target, report, side: int) -> str:
    """What held arm `side` back from `target` (4x4) in this IK step: 'reach' where the target lies beyond the
    straightened arm, else the constraint the QP found binding, else 'singularity'."""
    shoulder = arm.frames(arm.home, arm.bases[ARMS[side]])[0][1]
    reach = sum(np.linalg.norm(arm.joints[i].origin[:3, 3]) for i in range(2, arm.dof)) + arm.flange_offset + \
        arm.gripper_offset
    if np.linalg.norm(target[:3, 3] - shoulder) > reach + REACH_SLACK:
        return "reach"
    return report.binding or "singularity"


class ArmDrive:
    """Both arms' commanded joints and their IK, for one system (left arm, then right). `update` is the control
    update's period (s); the IK steps every `scene.robot.ik_period`, and each update's servo targets move straight
    from one IK step's joints towards the next's."""

    def __init__(self, scene, update: float):
        self.scene = scene
        g, rob = scene.gripper, scene.robot
        ratio = rob.ik_period / update
        if ratio < 1 - 1e-9 or abs(ratio - round(ratio)) > 1e-6:
            raise ConfigError(f"scene.robot.ik_period = {rob.ik_period}: must be a whole number of control updates "
                              f"(controller.update_period {update})")
        self.per_step, self.update = int(round(ratio)), update
        self.dt = self.per_step * update
        self.arm = ArmModel.load(ROBOT_MODELS[rob.kind], gripper_depth=g.body_size[1])
        self.start = self.start_joints()
        self._ik_args = dict(obstacles=[shoe_obstacle(scene)], gripper_half_length=g.body_size[0] / 2)
        self.reset()

    def start_joints(self) -> np.ndarray:
        """(2, n) the arms' joints at the grippers' start poses: IK from the robot file's `start_deg` (chosen to
        keep the most joint margin along the shipped lift), so that a scene with other start poses takes the same
        branch of the arms' redundancy. A ConfigError where a start pose is out of the arms' reach."""
        g = self.scene.gripper
        T = gripper_frames(self.scene, [g.left_position, g.right_position])
        q = np.empty((2, self.arm.dof))
        lo, hi = self.arm.lower + self.arm.limit_margin, self.arm.upper - self.arm.limit_margin
        for s, side in enumerate(ARMS):
            q[s], pe, re = solve_ik(self.arm, self.arm.bases[side], T[s], self.arm.start[s].copy())
            if pe > 1e-6 or re > 1e-6 or np.any(q[s] < lo) or np.any(q[s] > hi):
                raise ConfigError(f"scene.gripper.{side}_position = {list(T[s, :3, 3])}: the {side} arm "
                                  f"({self.arm.name}) cannot reach it within its joint limits (error {pe:.3g} m, "
                                  f"{re:.3g} rad)")
        return q

    def _new_ik(self) -> None:
        self.ik = TwoArmDiffIK(self.arm, self.dt, **self._ik_args)
        self.ik.posture_target = self.start.copy()

    def reset(self) -> None:
        """The arms at their start, the IK's QP set up afresh (OSQP's state, its rho included, as built)."""
        self._new_ik()
        self.q = self.start.copy()          # the joints the servos are commanded to now
        self.q_from = self.q_to = self.start.copy()     # this IK step's joints, and the next's
        self.phase = self.per_step          # updates into the IK step; a full one: the next update steps the IK
        self.lost = ""
        self._last = None

    def gripper_poses(self, q=None) -> np.ndarray:
        """(2, 4, 4) each gripper's frame at joints q (default: the commanded ones)."""
        q = self.q if q is None else q
        return np.array([self.arm.frames(q[s], self.arm.bases[side])[2] for s, side in enumerate(ARMS)])

    def command(self, setpoints) -> tuple[np.ndarray, np.ndarray]:
        """One control update towards `setpoints` (each `.current`: x, y, z, width): the commanded joints (2, n)
        and rates (2, n). Every `per_step`-th update steps the IK towards the setpoints, their velocity since its
        last step as feed-forward; `lost` is set once a gripper's IK is further than the scene's tolerances from
        its setpoint."""
        if self.phase == self.per_step:
            self._step_ik(np.array([sp.current[:3] for sp in setpoints]))
        self.phase += 1
        qd = self.ik.qd.reshape(2, -1)
        self.q = self.q_from + qd * (self.phase * self.update)
        return self.q.copy(), qd.copy()

    def _step_ik(self, points) -> None:
        frames = gripper_frames(self.scene, points)
        v = np.zeros((2, 6))
        if self._last is not None:
            v[:, :3] = (points - self._last) / self.dt
        self._last = points
        self.q_from = self.q_to
        self.q_to, report = self.ik.step(self.q_from, frames, v)
        self.phase = 0
        rob = self.scene.robot
        off = (report.position_error > rob.position_tolerance) | (report.rotation_error > rob.rotation_tolerance)
        if off.any() and not self.lost:
            s = int(np.argmax(off))
            self.lost = (f"{ARMS[s]} arm: {why_lost(self.arm, frames[s], report, s)} (gripper "
                         f"{report.position_error[s] * 1e3:.1f} mm, {report.rotation_error[s]:.3f} rad off its "
                         f"setpoint)")

    def pressed(self, forces) -> str:
        """Why the move stops where a gripper presses a lace too hard: `forces` (2, 2) N, [gripper, lace]."""
        g, lace = np.unravel_index(int(np.argmax(forces)), forces.shape)
        return (f"{ARMS[g]} arm: contact force {forces[g, lace]:.0f} N on the {ARMS[lace]} lace, past "
                f"robot.max_contact_force {self.scene.robot.max_contact_force:g} N (where a robot's collision "
                f"detection stops it)")

    def state(self):
        """What restore() takes back: the commanded joints, the IK step's, its rates and phase, the last setpoints,
        whether a gripper is lost."""
        copy = (lambda a: None if a is None else a.copy())
        return (self.q.copy(), self.q_from.copy(), self.q_to.copy(), self.ik.qd.copy(), self.phase,
                copy(self._last), self.lost)

    def restore(self, state) -> None:
        """Back to `state`: the QP set up afresh and warm-started from the saved rates, so every restore of one
        state continues bitwise the same."""
        q, q_from, q_to, qd, self.phase, last, self.lost = state
        self._new_ik()
        self.ik.qd = qd.copy()
        self.ik.solver.warm_start(x=qd.copy())
        self.q, self.q_from, self.q_to = q.copy(), q_from.copy(), q_to.copy()
        self._last = None if last is None else last.copy()


class JointLog:
    """A rollout callback for `system` (it must have arms) that keeps, at every control update, what the arms were
    commanded: the joints (2, n) to be reached by the update's end, their rates and the grippers' widths. Set
    `move` to the move being run (the demo's policy does). `write(path)` writes write_joint_csv's file (below), the
    move the arms lost (if they did) marked as not followed."""

    def __init__(self, system):
        if system.arms is None:
            raise ConfigError("--export-joints: the scene has no arms (scene.robot.kind is 'floating'); add --robot "
                              "iiwa")
        self.system, self.move = system, 0
        self.times, self.moves, self.joints, self.rates, self.widths = [], [], [], [], []

    def __call__(self, system) -> None:
        arms = system.arms
        t = system.sim_time() + system.steps_per_update * system.dt
        if self.times and abs(t - self.times[-1]) < 1e-9:
            # the update a move settled in steps no physics: the next move's first update takes its place
            for rows in (self.times, self.moves, self.joints, self.rates, self.widths):
                rows.pop()
        self.times.append(t)
        self.moves.append(self.move)
        self.joints.append(arms.q.copy())
        self.rates.append(arms.ik.qd.reshape(2, -1).copy())
        self.widths.append([sp.current[3] for sp in system.setpoints])

    def write(self, path) -> str:
        """The CSV file at `path` (the update that lost a gripper is not in it); a line saying what was written."""
        lost = self.move if self.system.arms.lost else None
        write_joint_csv(path, self.times, self.moves, [m != lost for m in self.moves], self.joints, self.rates,
                        self.widths)
        return (f"wrote the arms' commanded joints ({len(self.times)} control updates, "
                f"{self.times[-1] if self.times else 0:.2f} s) to {path}"
                + ("" if lost is None else f"; the arms lost move {lost}: do not replay past it"))


def write_joint_csv(path, times, moves, followed, joints, rates, widths) -> None:
    """Two arms' joint trajectory as CSV, a row per step: time [s] (at the step's end, when the joints are to be
    where the row says), move, whether the arms followed that move (`feasible`), then per arm (left, right) its
    joint positions q1..qn [rad] and rates qd1..qn [rad/s], then each gripper's commanded width [m]. `joints`,
    `rates`: (steps, 2, n); `widths`: (steps, 2)."""
    joints, rates, widths = np.asarray(joints), np.asarray(rates), np.asarray(widths)
    n = joints.shape[2]
    head = ["time_s", "move", "feasible"]
    for arm in ARMS:
        head += [f"{arm}_q{i}" for i in range(1, n + 1)] + [f"{arm}_qd{i}" for i in range(1, n + 1)]
    head += [f"{arm}_width_m" for arm in ARMS]
    lines = [",".join(head)]
    for k, t in enumerate(times):
        cells = [f"{t:.4f}", str(int(moves[k])), str(int(followed[k]))]
        for s in range(2):
            cells += [f"{x:.6f}" for x in joints[k, s]] + [f"{x:.6f}" for x in rates[k, s]]
        lines.append(",".join(cells + [f"{w:.5f}" for w in widths[k]]))
    Path(path).write_text("\n".join(lines) + "\n")
