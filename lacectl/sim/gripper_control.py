"""The thesis's gripper control (section 2.2), engine-independent.

A velocity-limited setpoint generator moves an intermediate target toward the
commanded pose in a straight line (max speed on the leading axis, updated every
`update_period`), and a spatial-force PID drives the gripper body to it.
Plain floats: it runs every physics step, where numpy's call overhead shows.
"""
from __future__ import annotations

import math

import numpy as np

from lacectl.errors import ConfigError


def steps_per_update(cfg, dt: float, field: str) -> int:
    """Physics steps per setpoint update. The setpoints advance max_speed * update_period each
    update, so the update must be a whole number of steps; `field` names the timestep's setting."""
    ratio = cfg.update_period / dt
    if ratio < 1 - 1e-9 or abs(ratio - round(ratio)) > 1e-6:
        raise ConfigError(f"{field} = {dt!r}: controller.update_period {cfg.update_period} must be a whole "
                          f"number of timesteps")
    return int(round(ratio))


def check_explicit_damping(cfg, dt: float, mass: float, inertia: float, backend: str, field: str) -> None:
    """A ConfigError unless the spatial PID, applied explicitly every step (PyBullet, Drake), keeps its damping
    stable: kd dt / mass and kd_rot dt / inertia below 2, or every step overshoots the last. `inertia` is the
    gripper's smallest moment (about its x axis: kd_rot 1 is 1.45 at 1 ms and 3.6 at 2.5 ms). The full condition
    for the explicit PD is kp dt^2 / I + 2 kd dt / I < 4; with these gains the damping dominates it, and a
    stiffness past it is left to diverge and be reported. `field` names the timestep's setting."""
    for name, kd, m, unit in (("kd", cfg.kd, mass, "kg"), ("kd_rot", cfg.kd_rot, inertia, "kg m^2")):
        if kd * dt / m >= 2:
            steps = math.floor(cfg.update_period * kd / (2 * m)) + 1      # per update, the fewest stable
            raise ConfigError(f"scene.controller.{name} = {kd}: {backend} applies the gripper PID explicitly, "
                              f"and {name} * {field} / {m:.3g} {unit} = {kd * dt / m:.3g} must stay "
                              f"below 2; lower {name} or {field} (at most {cfg.update_period / steps:.3g} s, "
                              f"{steps} steps a control update)")


class SetpointGenerator:
    """Intermediate target for one gripper: position (3) and width, rate limited."""

    def __init__(self, cfg, position, width):
        self.step = cfg.max_speed * cfg.update_period
        self.width_step = cfg.max_width_step
        self.current = [float(v) for v in position] + [float(width)]
        self.goal = list(self.current)

    def set_goal(self, position, width):
        self.goal = [float(v) for v in position] + [float(width)]

    def update(self) -> None:
        """One update: the position a step of at most max_speed * update_period along its leading axis (all three
        axes in proportion, so the path is straight), the width by at most max_width_step. Unrolled floats: it
        runs every control update."""
        g, c, step, ws = self.goal, self.current, self.step, self.width_step
        dx, dy, dz = g[0] - c[0], g[1] - c[1], g[2] - c[2]
        lead = max(abs(dx), abs(dy), abs(dz))
        scale = 1.0 if lead <= step else step / lead
        c[0] += dx * scale
        c[1] += dy * scale
        c[2] += dz * scale
        dw = g[3] - c[3]
        c[3] += ws if dw > ws else (-ws if dw < -ws else dw)

    @property
    def reached(self) -> bool:
        return self.current == self.goal

    def state(self):
        return (list(self.current), list(self.goal))

    def set_state(self, state):
        self.current, self.goal = list(state[0]), list(state[1])


def move_updates(moves, cfg) -> np.ndarray:
    """The control updates SetpointGenerator takes to walk each of `moves` ((T, 2, 4): per move and arm dx, dy, dz,
    dw), the slower arm's: a plan's length before it runs (the width's clipping to its range left out)."""
    d = np.abs(np.asarray(moves, dtype=float))
    steps = np.maximum(d[..., :3].max(axis=-1) / (cfg.max_speed * cfg.update_period), d[..., 3] / cfg.max_width_step)
    return np.ceil(steps.max(axis=-1) - 1e-9)


def set_move_goals(setpoints, move, max_width: float) -> None:
    """Add a Move's per-arm (dx, dy, dz, dw) to each setpoint's goal, the width kept in [0, max_width]."""
    for sp, d in zip(setpoints, move.array):
        goal = sp.goal
        sp.set_goal([goal[k] + d[k] for k in range(3)], min(max_width, max(0.0, goal[3] + d[3])))


def _clip_norm(v, limit):
    n = math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
    return v if n <= limit else [x * limit / n for x in v]


def quat_error(q, q_ref):
    """Rotation vector taking orientation q to q_ref (quaternions x, y, z, w), world frame."""
    x1, y1, z1, w1 = q_ref
    x2, y2, z2, w2 = -q[0], -q[1], -q[2], q[3]   # conjugate of q
    # q_err = q_ref * conj(q)
    w = w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2
    x = w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2
    y = w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2
    z = w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2
    if w < 0:
        w, x, y, z = -w, -x, -y, -z
    s = math.sqrt(x * x + y * y + z * z)
    if s < 1e-12:
        return [2 * x, 2 * y, 2 * z]
    angle = 2 * math.atan2(s, w)
    return [angle * x / s, angle * y / s, angle * z / s]


class SpatialPID:
    """Force/torque PID on a floating body toward a target pose, with force limits."""

    def __init__(self, cfg, dt: float, weight: float = 0.0):
        self.cfg, self.dt = cfg, dt
        self.weight = weight if cfg.gravity_compensation else 0.0  # N to hold up
        self.integral = [0.0] * 6

    def reset(self):
        self.integral = [0.0] * 6

    def __call__(self, pos, quat, vel, omega, target_pos, target_quat):
        c, dt, it = self.cfg, self.dt, self.integral
        e = [t - p for t, p in zip(target_pos, pos)]
        r = quat_error(quat, target_quat)
        for k in range(3):
            it[k] += e[k] * dt
            it[3 + k] += r[k] * dt
        force = [c.kp * e[k] + c.ki * it[k] - c.kd * vel[k] for k in range(3)]
        force[2] += self.weight
        torque = [c.kp_rot * r[k] + c.ki_rot * it[3 + k] - c.kd_rot * omega[k] for k in range(3)]
        return _clip_norm(force, c.force_limit), _clip_norm(torque, c.torque_limit)
