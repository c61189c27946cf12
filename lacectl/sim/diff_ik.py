"""Differential inverse kinematics for two arms carrying the grippers: one QP per control update (issue 29).

Each update asks for joint rates qd (both arms at once, 2 n of them) that make each gripper frame move as its
setpoint asks, v* = v_ff + K (pose error), in the least-squares sense (rows weighted: metres and radians),
with a small pull towards the home posture in the Jacobian's null space (a damping term), subject to
- each joint's position limits less a margin, reached in no less than one update: (q_lo - q) / dt <= qd;
- its speed limit |qd| <= v_max, and its acceleration limit |qd - qd_prev| <= a_max dt;
- every pair of an arm's link capsules and the other arm's capsules or gripper, every pair of one arm's own
  capsules and gripper that no joint joins (self-collision), and each arm's capsules and the shoe, staying
  `clearance` apart: the distance d's rate, n . (J_a - J_b) qd, at least -(d - clearance) / tau,
  the linearised velocity-damper constraint of Faverjon and Tournassoud (1987).
OSQP is set up once, with every row's sparsity fixed, and updated in place each call (Px, Ax, q, l, u).
The controller reports which constraint was binding where the setpoint could not be followed.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import osqp
import scipy.sparse as sp

from lacectl.sim.arm import ArmModel


def segment_distances(P0, P1, Q0, Q1):
    """Closest points of segments P0-P1 and Q0-Q1, row by row (m, 3) (Ericson, Real-Time Collision Detection,
    5.1.9): distances (m,) and the points on each (m, 3)."""
    d1, d2, r = P1 - P0, Q1 - Q0, P0 - Q0
    a, e, f = (d1 * d1).sum(1), (d2 * d2).sum(1), (d2 * r).sum(1)
    c, b = (d1 * r).sum(1), (d1 * d2).sum(1)
    a_, e_ = np.maximum(a, 1e-12), np.maximum(e, 1e-12)
    den = a * e - b * b
    s = np.where(den > 1e-12, np.clip((b * f - c * e) / np.maximum(den, 1e-12), 0, 1), 0.0)
    t = (b * s + f) / e_
    s = np.where(t < 0, np.clip(-c / a_, 0, 1), np.where(t > 1, np.clip((b - c) / a_, 0, 1), s))
    t = np.clip(t, 0, 1)
    pa, pb = P0 + d1 * s[:, None], Q0 + d2 * t[:, None]
    return np.linalg.norm(pa - pb, axis=1), pa, pb


def rotation_error(R, R_ref) -> np.ndarray:
    """Rotation vector (world frame) taking R to R_ref."""
    return rotation_errors(R[None], R_ref[None])[0]


def rotation_errors(R, R_ref) -> np.ndarray:
    """rotation_error over a batch: (b, 3, 3) each -> (b, 3)."""
    E = R_ref @ R.transpose(0, 2, 1)
    c = np.clip((np.trace(E, axis1=1, axis2=2) - 1) / 2, -1.0, 1.0)
    w = np.stack([E[:, 2, 1] - E[:, 1, 2], E[:, 0, 2] - E[:, 2, 0], E[:, 1, 0] - E[:, 0, 1]], axis=1)
    angle = np.arccos(c)
    s = np.sin(angle)
    tiny = s < 1e-9
    out = w * (angle / (2 * np.where(tiny, 1.0, s)))[:, None]
    if tiny.any():          # no turn (the axis from w's first order) or a half turn (the axis from E's diagonal)
        half = np.pi * np.sqrt(np.clip((np.diagonal(E, axis1=1, axis2=2) + 1) / 2, 0, 1))
        out[tiny] = np.where((angle < 1.0)[tiny, None], 0.5 * w[tiny], half[tiny])
    return out


@dataclass
class Obstacle:
    """A capsule fixed in the world (the shoe: its axis and radius)."""
    a: np.ndarray
    b: np.ndarray
    radius: float


@dataclass
class StepReport:
    position_error: np.ndarray      # (2,) m, each gripper's distance to its setpoint after the step
    rotation_error: np.ndarray      # (2,) rad
    limit_margin: np.ndarray        # (2,) rad: each arm's closest joint to its position limits
    speed_fraction: np.ndarray      # (2,) the fastest joint's |qd| / v_max
    manipulability: np.ndarray      # (2,) sqrt(det(J J^T))
    arm_distance: float             # m between the arms' surfaces (capsules and the other's gripper)
    self_distance: np.ndarray       # (2,) m, each arm's closest pair of its own capsules (and gripper) not joined
    shoe_distance: float            # m, an arm's surface to the shoe's
    binding: str                    # '' or which constraint held a gripper back: joint limit, speed, collision
                                    # (with the other arm or the shoe), self-collision
    solved: bool


class TwoArmDiffIK:
    """The QP for both arms, left then right (`arm.bases`); `obstacles` are fixed capsules (the shoe)."""

    def __init__(self, arm: ArmModel, dt: float, obstacles=(), gripper_half_length: float = 0.073,
                 gripper_radius: float = 0.06, clearance: float = 0.02,
                 gain: float = 20.0, tau: float = 0.25, posture: float = 1e-3, rotation_weight: float = 0.3,
                 limit_gain: float = 1e-3):
        self.arm, self.dt, self.n = arm, dt, arm.dof
        self.bases = [arm.bases["left"], arm.bases["right"]]
        self.obstacles, self.clearance = list(obstacles), clearance
        # the gripper as a capsule along its finger travel (body x) through its centre, wide enough for the fingers
        self.gripper_half_length, self.gripper_radius = gripper_half_length, gripper_radius
        self.gain, self.tau, self.posture, self.wr, self.limit_gain = gain, tau, posture, rotation_weight, limit_gain
        k = len(arm.capsules)
        # distance rows: left capsule i (k: its gripper) against right capsule j (k: its gripper), grippers
        # against each other left out (the floating scene has them too); then each arm's capsules against each obstacle
        self.pairs = [(i, j) for i in range(k + 1) for j in range(k + 1) if (i, j) != (k, k)]
        self._pair_index = tuple(np.array(x) for x in zip(*self.pairs))
        self.shoe_rows = [(side, i, o) for side in range(2) for i in range(k) for o in range(len(self.obstacles))]
        # within one arm, capsules i and j (k: the gripper) two or more apart along the chain; neighbours share a
        # joint and always touch there
        self.self_rows = [(side, i, j) for side in range(2) for i in range(k + 1) for j in range(i + 2, k + 1)]
        N = 2 * self.n
        self.m = N + len(self.pairs) + len(self.shoe_rows) + len(self.self_rows)
        pattern = np.vstack([np.eye(N), np.ones((len(self.pairs), N)),
                             np.zeros((len(self.shoe_rows) + len(self.self_rows), N))])
        for r, (side, *_) in enumerate(self.shoe_rows + self.self_rows):
            pattern[N + len(self.pairs) + r, side * self.n:(side + 1) * self.n] = 1.0
        rows, cols = np.nonzero(pattern)
        order = np.lexsort((rows, cols))                     # CSC order: by column, then row
        self._A_idx = (rows[order], cols[order])
        iu = np.triu_indices(N)
        order = np.lexsort((iu[0], iu[1]))
        self._P_idx = (iu[0][order], iu[1][order])
        self.solver = osqp.OSQP()
        self.solver.setup(P=sp.triu(np.ones((N, N)), format="csc"), q=np.zeros(N), A=sp.csc_matrix(pattern),
                          l=-np.ones(self.m), u=np.ones(self.m), verbose=False, eps_abs=1e-7, eps_rel=1e-7,
                          polishing=False, max_iter=4000, warm_starting=True)
        self.qd = np.zeros(N)
        self.posture_target = np.tile(arm.home, (2, 1))   # the posture term's pull (the checker sets the start)
        self._mid, self._half = (arm.upper + arm.lower) / 2, (arm.upper - arm.lower) / 2
        self._bases = np.array(self.bases)
        self._weights = np.array([1.0, 1.0, 1.0, rotation_weight, rotation_weight, rotation_weight])
        self._ql, self._qu = arm.lower + arm.limit_margin, arm.upper - arm.limit_margin
        self._radii = np.append([r for _, _, r in arm.capsules], gripper_radius)
        self._moved = np.array([self._moved_by(c) for c in range(k + 1)])
        self._shoe = tuple(np.array(x, dtype=int).reshape(-1) for x in zip(*self.shoe_rows)) if self.shoe_rows else ()
        self._self = tuple(np.array(x, dtype=int) for x in zip(*self.self_rows))
        self._obstacle_ends = np.array([[o.a, o.b] for o in self.obstacles], dtype=float).reshape(-1, 2, 3)
        self._obstacle_radii = np.array([o.radius for o in self.obstacles], dtype=float)
        self._H0 = np.kron(np.eye(2), (posture + 1e-9) * np.eye(self.n))
        self._A0 = np.zeros((self.m, N))
        self._A0[:N] = np.eye(N)
        self._l0, self._u0 = np.full(self.m, -np.inf), np.full(self.m, np.inf)

    def step(self, q: np.ndarray, targets, target_velocities=None) -> tuple[np.ndarray, StepReport]:
        """One update from joint positions q (2, n) towards `targets` (two 4x4 gripper frames; their spatial
        velocities (2, 6) as feed-forward); the new q and the report (its errors and margins are those at q, the
        configuration this update starts from, against this update's targets). Both arms in one numpy pass."""
        n, N, dt, arm = self.n, 2 * self.n, self.dt, self.arm
        q, T = np.asarray(q, dtype=float), np.asarray(targets, dtype=float)
        origins, axes, G = arm.chains(q, self._bases)
        J = np.concatenate([arm.point_jacobians(origins, axes, G[:, :3, 3], (n, n)), axes.transpose(0, 2, 1)], 1)
        dp, dr = T[:, :3, 3] - G[:, :3, 3], rotation_errors(G[:, :3, :3], T[:, :3, :3])
        pe, re = np.linalg.norm(dp, axis=1), np.linalg.norm(dr, axis=1)
        margin = np.minimum(q - arm.lower, arm.upper - q).min(axis=1)
        manip = np.sqrt(np.maximum(np.linalg.det(J @ J.transpose(0, 2, 1)), 0.0))
        v = np.zeros((2, 6)) if target_velocities is None else np.array(target_velocities, dtype=float)
        v = v + self.gain * np.concatenate([dp, dr], axis=1)
        WJ = J * self._weights[:, None]
        H = self._H0.copy()                     # the posture term's and OSQP's regularization on the diagonal
        H[:n, :n] += J[0].T @ WJ[0]
        H[n:, n:] += J[1].T @ WJ[1]
        # the posture's pull to its target, and a push from the limits: the gradient of sum(((q - mid) / half)^8),
        # flat over most of the range and steep in its last fifth (the redundancy resolution of Liegeois, 1977)
        x = (q - self._mid) / self._half
        g = (-np.einsum("bkn,bk->bn", WJ, v) - self.posture * 0.5 * (self.posture_target - q)
             + self.limit_gain * 8 * x ** 7 / self._half).reshape(-1)
        brake, qd_prev = arm.max_acceleration * dt, self.qd.reshape(2, n)
        lo = np.maximum(np.maximum((self._ql - q) / dt, -arm.max_speed), qd_prev - brake).reshape(-1)
        hi = np.minimum(np.minimum((self._qu - q) / dt, arm.max_speed), qd_prev + brake).reshape(-1)
        half = self.gripper_half_length
        grip = np.stack([G[:, :3, 3] - half * G[:, :3, 0], G[:, :3, 3] + half * G[:, :3, 0]], axis=1)
        caps = arm.segments(origins)[0]                                     # (2, k, 2, 3)
        segs = np.concatenate([caps, grip[:, None]], axis=1)                # (2, k + 1, 2, 3): the gripper last
        bad = lo > hi                                        # a joint too fast to stop short of its limit
        lo[bad] = hi[bad] = 0.5 * (lo[bad] + hi[bad])
        A, l, u = self._A0.copy(), self._l0.copy(), self._u0.copy()
        l[:N], u[:N] = lo, hi
        I, J_ = self._pair_index
        d, pa, pb = segment_distances(segs[0, I, 0], segs[0, I, 1], segs[1, J_, 0], segs[1, J_, 1])
        d -= self._radii[I] + self._radii[J_]
        arm_distance = float(d.min())
        near = np.flatnonzero(d < 0.3)                  # beyond, no update can bring a pair within clearance
        if near.size:
            nrm = self._unit(pa[near] - pb[near])
            Ja = arm.point_jacobians(origins[:1], axes[:1], pa[near], self._moved[I[near]])
            Jb = arm.point_jacobians(origins[1:], axes[1:], pb[near], self._moved[J_[near]])
            A[N + near, :n] = np.einsum("mkn,mk->mn", Ja, nrm)
            A[N + near, n:] = -np.einsum("mkn,mk->mn", Jb, nrm)
            l[N + near] = -(d[near] - self.clearance) / self.tau
        shoe_distance = np.inf
        if self.shoe_rows:
            side, cap, obs = self._shoe
            S, O = caps[side, cap], self._obstacle_ends[obs]
            d, pa, pb = segment_distances(S[:, 0], S[:, 1], O[:, 0], O[:, 1])
            d -= self._radii[cap] + self._obstacle_radii[obs]
            shoe_distance = float(d.min())
            self._one_arm_rows(A, l, N + len(self.pairs), side, d, pa, pb, origins, axes, cap)
        side, ci, cj = self._self
        d, pa, pb = segment_distances(segs[side, ci, 0], segs[side, ci, 1], segs[side, cj, 0], segs[side, cj, 1])
        d -= self._radii[ci] + self._radii[cj]
        self_distance = np.array([d[side == s].min() for s in range(2)])
        self._one_arm_rows(A, l, N + len(self.pairs) + len(self.shoe_rows), side, d, pa, pb, origins, axes, ci, cj)
        self.solver.update(Px=H[self._P_idx], q=g, Ax=A[self._A_idx], l=l, u=u)
        qd = self._solve()
        solved = qd is not None
        if not solved:          # the limits cannot all hold (a pair closing faster than it can brake): drop the
            vmax = np.tile(self.arm.max_speed, 2)        # acceleration limits and keep the rest
            l[:N] = np.maximum((np.tile(self._ql, 2) - q.reshape(-1)) / dt, -vmax)
            u[:N] = np.minimum((np.tile(self._qu, 2) - q.reshape(-1)) / dt, vmax)
            self.solver.update(l=l, u=u)
            qd = self._solve()
        if qd is None:
            qd = np.zeros(N)    # nothing holds every constraint: stand still and say so
        self.qd = qd
        q_new = q + qd.reshape(2, n) * dt
        binding = ""
        act = A @ qd
        held = np.zeros(self.m, dtype=bool)                                 # distance rows at their bound
        live = np.flatnonzero(np.isfinite(l[N:])) + N
        held[live] = act[live] <= l[live] + 1e-6 * (1 + np.abs(l[live]))
        own = N + len(self.pairs) + len(self.shoe_rows)                    # the self-collision rows from here
        if held[:own].any():
            binding = "collision"
        elif held[own:].any():
            binding = "self-collision"
        elif np.any(near := np.minimum(q_new - self.arm.lower, self.arm.upper - q_new) < self.arm.limit_margin + 1e-3):
            s, j = divmod(int(np.argmax(near)), n)
            binding = f"joint limit (joint {j + 1})"
        elif np.any(np.abs(qd) >= np.tile(self.arm.max_speed, 2) * (1 - 1e-6)):
            binding = "speed"
        speed = (np.abs(qd).reshape(2, n) / self.arm.max_speed).max(axis=1)
        return q_new, StepReport(pe, re, margin, speed, manip, arm_distance, self_distance, shoe_distance, binding,
                                 solved)

    def _one_arm_rows(self, A, l, first, side, d, pa, pb, origins, axes, cap_a, cap_b=None):
        """Velocity-damper rows from `first` on for pairs within one arm's columns (`side`): point pa on capsule
        cap_a against pb on the same arm's cap_b (self-collision) or on a fixed obstacle (cap_b None), each pair
        closer than 0.3 m."""
        near = np.flatnonzero(d < 0.3)
        if not near.size:
            return
        n, sn = self.n, side[near]
        J = self.arm.point_jacobians(origins[sn], axes[sn], pa[near], self._moved[cap_a[near]])
        if cap_b is not None:
            J = J - self.arm.point_jacobians(origins[sn], axes[sn], pb[near], self._moved[cap_b[near]])
        rows = first + near
        A[rows[:, None], sn[:, None] * n + np.arange(n)] = np.einsum("mkn,mk->mn", J, self._unit(pa[near] - pb[near]))
        l[rows] = -(d[near] - self.clearance) / self.tau

    def _solve(self):
        res = self.solver.solve(raise_error=False)
        ok = res.x is not None and np.all(np.isfinite(res.x)) and res.info.status in ("solved", "solved inaccurate")
        return res.x if ok else None

    @staticmethod
    def _unit(x):
        return x / np.maximum(np.linalg.norm(x, axis=1), 1e-9)[:, None]

    def _moved_by(self, capsule: int) -> int:
        """How many joints, from the base, move a point of capsule `capsule` (the gripper's: all)."""
        caps = self.arm.capsules
        return self.n if capsule >= len(caps) else caps[capsule][1]
