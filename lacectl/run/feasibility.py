"""Can two arms follow a policy? The grippers' setpoints, replayed through the arms' differential IK (issue 29).

A policy's moves fix the grippers' setpoints exactly (each move adds its displacement to the commanded goal, and
the velocity-limited generator walks there in straight lines, `lacectl.sim.gripper_control`), and the gripper
keeps the scene's orientation throughout. `check_feasibility` walks those setpoints at the control rate through
`TwoArmDiffIK` from the arms' start configuration (IK of the grippers' start poses from the home posture) and
reports per move whether the arms kept both grippers on their setpoints (within `tolerance`), with the margins:
joint limits, speed, manipulability, the arms' distance to each other, to themselves and to the shoe. A move
that loses a gripper names the arm and what held it (joint limit, speed, collision, self-collision, or reach:
the setpoint beyond the arm).
Closed-loop moves depend on the laces, so they come from a rollout (`Trajectory.moves`); open-loop ones need none.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np

from lacectl.sim.diff_ik import TwoArmDiffIK
from lacectl.errors import ConfigError
from lacectl.controllers.policies import OpenLoopPolicy
from lacectl.run.rollout import rollout
from lacectl.sim.arm import ArmModel
from lacectl.sim.arm_drive import gripper_frames, shoe_obstacle, solve_ik, why_lost, write_joint_csv
from lacectl.sim.backends import make_system
from lacectl.sim.gripper_control import SetpointGenerator, set_move_goals
from lacectl.sim.inputs import ARMS, InitialCondition, Move
from lacectl.task.task import Task
from lacectl.text import md_cell

@dataclass
class MoveFeasibility:
    move: int
    name: str
    feasible: bool
    why: str                        # '' or "left arm: joint limit (joint 4)", ...
    max_position_error: list        # m, per arm
    max_rotation_error: list        # rad, per arm
    min_limit_margin: list          # rad, per arm: the closest any joint came to its position limit
    max_speed_fraction: list        # per arm, of the joint speed limits
    min_manipulability: list        # per arm
    min_arm_distance: float         # m between the arms' surfaces
    min_self_distance: list         # m, per arm: its closest pair of its own capsules (and gripper) not joined
    min_shoe_distance: float        # m, an arm to the shoe
    updates: int


@dataclass
class FeasibilityReport:
    robot: str
    policy: str
    tolerance: dict
    moves: list = field(default_factory=list)
    start: dict = field(default_factory=dict)       # the start configuration's IK: joints (deg), errors
    joints: np.ndarray | None = None                # (steps, 2, n) rad, one per IK step
    rates: np.ndarray | None = None                 # (steps, 2, n) rad/s, the step's joint rates
    widths: np.ndarray | None = None                # (steps, 2) m, the grippers' commanded widths
    times: np.ndarray | None = None                 # (steps,) s from the first move's start, at each step's end
    move_index: np.ndarray | None = None            # (steps,) the move each step belongs to

    @property
    def feasible(self) -> bool:
        return all(m.feasible for m in self.moves) and self.start.get("feasible", False)

    def to_dict(self) -> dict:
        return {"robot": self.robot, "policy": self.policy, "tolerance": self.tolerance, "feasible": self.feasible,
                "start": self.start, "moves": [asdict(m) for m in self.moves]}

    def table(self) -> str:
        lines = [f"Arms ({md_cell(self.robot)}) following {md_cell(self.policy)}: "
                 f"{'feasible' if self.feasible else 'NOT feasible'} (tolerance {self.tolerance['position']} m, "
                 f"{self.tolerance['rotation']} rad)", "",
                 "| move | name | feasible | why not | worst error (m) L / R | joint-limit margin (deg) L / R "
                 "| speed (of limit) L / R | manipulability L / R | arm-arm (m) | self (m) L / R | arm-shoe (m) |",
                 "|---|---|---|---|---|---|---|---|---|---|---|"]
        for m in self.moves:
            lines.append(
                f"| {m.move} | {md_cell(m.name)} | {'yes' if m.feasible else 'no'} | {md_cell(m.why) or '-'} | "
                f"{m.max_position_error[0]:.4f} / {m.max_position_error[1]:.4f} | "
                f"{np.degrees(m.min_limit_margin[0]):.1f} / {np.degrees(m.min_limit_margin[1]):.1f} | "
                f"{m.max_speed_fraction[0]:.2f} / {m.max_speed_fraction[1]:.2f} | "
                f"{m.min_manipulability[0]:.3f} / {m.min_manipulability[1]:.3f} | {m.min_arm_distance:.3f} | "
                f"{m.min_self_distance[0]:.3f} / {m.min_self_distance[1]:.3f} | {m.min_shoe_distance:.3f} |")
        return "\n".join(lines) + "\n"


def demonstration_moves(demo, stage, backend: str, scene, condition: InitialCondition | None = None):
    """The moves a demonstration makes up to the end of `stage`, and where they came from: an open loop's own, a
    closed loop's from a rollout on `backend` from `condition` (default nominal)."""
    policy = demo.policy(stage)
    if isinstance(policy, OpenLoopPolicy):
        return policy.moves, "its moves (open loop: no rollout needed)"
    condition = condition or InitialCondition.nominal()
    system = make_system(backend, scene)
    try:
        traj = rollout(system, policy, condition, task=Task(demo.stage_ends(stage)))
    finally:
        system.close()
    moves = [Move(r.move.reshape(2, 4), r.name) for r in traj.records]
    return moves, f"a {backend} rollout from {condition.label!r} ({len(moves)} moves)"


def setpoint_path(scene, moves):
    """Per control update the two grippers' setpoints (updates, 2, 4: x, y, z, width) and each update's move
    index, from the scene's start poses, exactly as the simulator's generators walk them."""
    g = scene.gripper
    gens = [SetpointGenerator(scene.controller, g.left_position, g.start_width),
            SetpointGenerator(scene.controller, g.right_position, g.start_width)]
    path, index = [], []
    for t, move in enumerate(moves):
        set_move_goals(gens, move if isinstance(move, Move) else Move(move), g.max_width)
        while not all(sp.reached for sp in gens):
            for sp in gens:
                sp.update()
            path.append([list(sp.current) for sp in gens])
            index.append(t)
        if not path or index[-1] != t:                     # a move that asks for no motion: one update
            path.append([list(sp.current) for sp in gens])
            index.append(t)
    return np.array(path), np.array(index)


def start_configuration(arm, scene, path=None, every: int = 100):
    """IK of the grippers' start poses, the arm's redundancy and wrist branch chosen to last: every solution from a
    grid of seeds round the home posture that lies within the joint limits (less the margin) is followed by
    point-wise IK along the setpoint `path` (every `every`-th update; None: the start alone), and the one that
    keeps the most margin to the limits the whole way is taken. Joint positions (2, n) and the start's position
    and rotation errors per arm (2, 2)."""
    starts = np.array([scene.gripper.left_position, scene.gripper.right_position], dtype=float)
    T = gripper_frames(scene, starts)
    lo, hi = arm.lower + arm.limit_margin, arm.upper - arm.limit_margin
    q, err = np.tile(arm.home, (2, 1)), np.full((2, 2), np.inf)
    seeds = [arm.home + np.radians([a, b, 0, c, d, e, f]) for a in (-45, 0, 45) for b in (-40, 0, 40)
             for c in (-40, 0, 40) for d in (-90, 90) for e in (-60, 60) for f in (-90, 90)]
    later = [] if path is None else [gripper_frames(scene, p) for p in path[::every]]
    for s, side in enumerate(ARMS):
        found = []
        for seed in seeds:
            sol, pe, re = solve_ik(arm, arm.bases[side], T[s], seed.copy(), 30)
            sol = (sol + np.pi) % (2 * np.pi) - np.pi
            if pe < 1e-8 and re < 1e-8 and np.all(sol >= lo) and np.all(sol <= hi) and \
                    not any(np.abs(sol - f).max() < 1e-3 for f in found):
                found.append(sol)
        best = -np.inf
        for sol in found:
            worst, qk = np.minimum(sol - lo, hi - sol).min(), sol
            for F in later:
                qk, pe, _ = solve_ik(arm, arm.bases[side], F[s], qk.copy(), 20)
                worst = min(worst, np.minimum(qk - lo, hi - qk).min() if pe < 1e-4 else -np.inf)
                if worst <= best:
                    break
            if worst > best:
                best, q[s] = worst, sol
                err[s] = 0.0, 0.0
        if not found:
            q[s], pe, re = solve_ik(arm, arm.bases[side], T[s], arm.home.copy())
            err[s] = pe, re
    return q, err


def check_feasibility(scene, moves, robot: str = "iiwa14", policy: str = "", position_tolerance: float = 0.005,
                      rotation_tolerance: float = 0.05, stride: int = 1) -> FeasibilityReport:
    """Whether the arms follow these moves' setpoints; `stride` control updates per IK step (1: the control rate)."""
    if stride < 1:
        raise ConfigError(f"stride = {stride}: must be >= 1")
    arm = ArmModel.load(robot, gripper_depth=scene.gripper.body_size[1])
    dt = scene.controller.update_period * stride
    g = scene.gripper
    ik = TwoArmDiffIK(arm, dt, obstacles=[shoe_obstacle(scene)], gripper_half_length=g.body_size[0] / 2)
    rep = FeasibilityReport(arm.name, policy, {"position": position_tolerance, "rotation": rotation_tolerance})
    path, index = setpoint_path(scene, moves)
    q, err = start_configuration(arm, scene, path[:, :, :3])
    ik.posture_target = q.copy()
    margin = np.minimum(q - arm.lower, arm.upper - q).min(axis=1)
    rep.start = {"feasible": bool(err[:, 0].max() < position_tolerance and err[:, 1].max() < rotation_tolerance),
                 "joints_deg": np.degrees(q).round(2).tolist(), "position_error": err[:, 0].tolist(),
                 "rotation_error": err[:, 1].tolist(), "limit_margin_deg": np.degrees(margin).round(2).tolist()}
    path, index = path[stride - 1::stride], index[stride - 1::stride]
    names = [getattr(m, "name", "") for m in moves]
    frames = [gripper_frames(scene, p) for p in path]
    joints, rates = [], []
    for t in range(len(moves)):
        steps = np.flatnonzero(index == t)
        worst = {"pe": np.zeros(2), "re": np.zeros(2), "margin": np.full(2, np.inf), "speed": np.zeros(2),
                 "manip": np.full(2, np.inf), "arm": np.inf, "self": np.full(2, np.inf), "shoe": np.inf}
        why = ""
        for k in steps:
            v = None
            if k + 1 < len(frames):
                v = np.zeros((2, 6))
                v[:, :3] = (frames[k + 1][:, :3, 3] - frames[k][:, :3, 3]) / dt
            q, r = ik.step(q, frames[k], v)
            joints.append(q.copy())
            rates.append(ik.qd.reshape(2, -1).copy())
            worst["pe"] = np.maximum(worst["pe"], r.position_error)
            worst["re"] = np.maximum(worst["re"], r.rotation_error)
            worst["margin"] = np.minimum(worst["margin"], r.limit_margin)
            worst["speed"] = np.maximum(worst["speed"], r.speed_fraction)
            worst["manip"] = np.minimum(worst["manip"], r.manipulability)
            worst["arm"], worst["shoe"] = min(worst["arm"], r.arm_distance), min(worst["shoe"], r.shoe_distance)
            worst["self"] = np.minimum(worst["self"], r.self_distance)
            lost = (r.position_error > position_tolerance) | (r.rotation_error > rotation_tolerance)
            if lost.any() and not why:
                s = int(np.argmax(lost))
                cause = why_lost(arm, frames[k][s], r, s)
                why = (f"{ARMS[s]} arm: {cause} at {k * dt:.2f} s (error {r.position_error[s] * 1e3:.1f} mm, "
                       f"{r.rotation_error[s]:.3f} rad)")
        rep.moves.append(MoveFeasibility(
            t, names[t] if t < len(names) else "", not why, why, worst["pe"].tolist(), worst["re"].tolist(),
            worst["margin"].tolist(), worst["speed"].tolist(), worst["manip"].tolist(), float(worst["arm"]),
            worst["self"].tolist(), float(worst["shoe"]), int(steps.size)))
    rep.joints, rep.rates = np.array(joints), np.array(rates)
    rep.widths, rep.move_index = path[:, :, 3].copy(), index.copy()
    rep.times = (np.arange(len(index)) + 1) * dt
    return rep


def write_joint_trajectory(report: FeasibilityReport, path) -> None:
    """The checker's joint trajectory as CSV (write_joint_csv), a row per IK step. Replay only a trajectory feasible
    throughout."""
    ok = {m.move: m.feasible for m in report.moves}
    write_joint_csv(path, report.times, report.move_index, [ok[int(m)] for m in report.move_index], report.joints,
                    report.rates, report.widths)
