"""AIS-MPC (thesis 5.6): the learned model as numpy arrays and CasADi functions, and eq. 5.13 as a QP.

At move t, with z_1 = sigma(y_t, t) and the shrinking horizon h = min(T, t + H)
(m = h - t moves planned, non-receding as in the thesis):

    minimize    sum_{i=1..m} z_{i+1}^T C z_{i+1}
    subject to  z_{i+1} = A z_i + B u_i,  |u_i - u_bar_{t+i}| <= du,  |u_i| <= u_max

The latents are eliminated (condensed form), leaving a QP in the moves alone
with box bounds: z_{i+1} = A^i z_1 + Phi_i U. Its Hessian for each m and the
map from z_1 to its gradient are computed once, by CasADi's derivatives of the exported
dynamics and cost (`condensed_from_casadi`). The moves are scaled,
v = (u - u_bar) / du, so the solver sees a well-conditioned box [-1, 1].

Solvers (`solver=`, one class each in lacectl.controllers.qp, built once per LatentQP):
- "osqp" (default): OSQP set up once per planned-move count m (H setups, at
  construction); each move updates q and the bounds in place and solves, then an
  exact active-set step finishes from OSQP's answer (OSQP's own tolerance is loose
  against these ill-conditioned problems; see lacectl.controllers.qp). Solves
  without CasADi or qpsolvers (CasADi condenses the QP once, at construction).
- "casadi-osqp": the same QP through CasADi's conic interface. It is built once,
  but each call hands over the Hessian again and OSQP refactors it; measured
  about 5x slower than "osqp" (benchmarks/mpc.py), which is why it is not the default.
- "ipopt": CasADi's nlpsol with IPOPT, a general NLP solver, for comparison.
- "qpsolvers:<name>": qpsolvers.solve_qp with a new setup each call.

A solve that does not report success is never used silently: the step's info
records the status, and the policy falls back to the demonstration's move.
"""
from __future__ import annotations

import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from lacectl.controllers.demonstration import Demonstration
from lacectl.controllers.qp import QPSolver, make_solver
from lacectl.errors import ConfigError, FileFormatError
from lacectl.files import read_model
from lacectl.sim.inputs import Move
from lacectl.sim.spec import ACT_DIM


@dataclass
class ExportedAIS:
    """The AIS model's numbers as numpy arrays, and CasADi functions built from them."""
    weights: list            # [(W, b), ...] of the encoder's linear layers
    y_mean: np.ndarray
    y_std: np.ndarray
    horizon: int             # T
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray

    @classmethod
    def from_model(cls, model) -> "ExportedAIS":
        import torch
        lin = [m for m in model.encoder if isinstance(m, torch.nn.Linear)]
        d = lambda t: t.detach().cpu().double().numpy()
        return cls([(d(m.weight), d(m.bias)) for m in lin], d(model.y_mean), d(model.y_std),
                   model.config.horizon, d(model.A), d(model.B), d(model.C))

    @classmethod
    def from_checkpoint(cls, ckpt: dict) -> "ExportedAIS":
        """From a checkpoint's contents (lacectl.files.read_model), without building the torch model.

        The state_dict holds the encoder's Linear layers as encoder.{i}.weight / .bias (ReLUs
        between them), A, B, L (C = L L^T) and the y_mean / y_std buffers; config["horizon"] is T.
        The arrays are the same, bit for bit, as from_model(AISModel.from_checkpoint(ckpt)).
        """
        try:
            sd, config = ckpt["state_dict"], ckpt["config"]
            layers = sorted(int(k.split(".")[1]) for k in sd if k.startswith("encoder.") and k.endswith(".weight"))
            d = lambda t: t.detach().cpu().double().numpy()
            weights = [(d(sd[f"encoder.{i}.weight"]), d(sd[f"encoder.{i}.bias"])) for i in layers]
            L = sd["L"]
            arrays = [d(sd["y_mean"]), d(sd["y_std"]), int(config["horizon"]), d(sd["A"]), d(sd["B"]), d(L @ L.T)]
            hidden = config.get("hidden")
        except (KeyError, TypeError, AttributeError, IndexError, ValueError) as e:
            raise FileFormatError(f"checkpoint: not an AIS model (state_dict with encoder.*, A, B, L, y_mean, "
                                  f"y_std and a config with horizon): {type(e).__name__}: {e}") from e
        if not weights or (hidden is not None and len(weights) != len(hidden) + 1):
            raise FileFormatError(f"checkpoint: {len(weights)} encoder layers, expected {len(hidden or []) + 1} "
                                  f"(config hidden = {hidden!r})")
        return cls(weights, *arrays)

    @property
    def latent(self) -> int:
        return self.A.shape[0]

    @property
    def act_dim(self) -> int:
        return self.B.shape[1]

    def casadi_functions(self):
        """(sigma(y, t_onehot), psi(z, u), c(z)) as casadi.Function: the encoder an SX expression of its weights,
        the latent dynamics and cost MX expressions of their matrices."""
        import casadi as ca
        y = ca.SX.sym("y", len(self.y_mean))
        onehot = ca.SX.sym("t_onehot", self.horizon + 1)
        x = ca.vertcat((y - ca.DM(self.y_mean)) / ca.DM(self.y_std), onehot)
        for k, (W, b) in enumerate(self.weights):
            x = ca.mtimes(ca.DM(W), x) + ca.DM(b)
            if k < len(self.weights) - 1:
                x = ca.fmax(x, 0)
        z = ca.MX.sym("z", self.latent)      # MX: A, B and C stay matrices, so their derivatives stay cheap
        u = ca.MX.sym("u", self.act_dim)
        sigma = ca.Function("sigma", [y, onehot], [x], ["y", "t_onehot"], ["z"])
        psi = ca.Function("psi", [z, u], [ca.mtimes(ca.DM(self.A), z) + ca.mtimes(ca.DM(self.B), u)],
                          ["z", "u"], ["z_next"])
        cost = ca.Function("cost", [z], [ca.mtimes([z.T, ca.DM(self.C), z])], ["z"], ["c"])
        return sigma, psi, cost

    def encode(self, y, t: int) -> np.ndarray:
        x = np.concatenate([(np.asarray(y, float) - self.y_mean) / self.y_std, np.eye(self.horizon + 1)[t]])
        for k, (W, b) in enumerate(self.weights):
            x = W @ x + b
            if k < len(self.weights) - 1:
                x = np.maximum(x, 0)
        return x


@dataclass
class SolveInfo:
    t: int
    status: str
    success: bool
    solve_time: float
    planned_moves: int
    predicted_costs: list = field(default_factory=list)   # z^T C z after each planned move
    used: str = "mpc"                                      # "mpc", or "demonstration" after a failed solve


def condensed_from_casadi(ais: ExportedAIS, H: int) -> tuple[dict, dict]:
    """Eq. 5.13 condensed, from the CasADi export: for m = 1..H moves planned, the Hessian of
    J_m = sum_{i <= m} c(z_{i+1}) in the moves U = (u_1, ..., u_H), and the map from z_1 to its gradient in U
    at U = 0, where z_{i+1} = psi(z_i, u_i). CasADi's derivatives of the exported psi and c give both, so the
    CasADi model is the one source of the controller; J_m is quadratic, so both are constants, computed once."""
    import casadi as ca
    _, psi, cost = ais.casadi_functions()
    n, k = ais.latent, ais.act_dim
    z1, U = ca.MX.sym("z1", n), ca.MX.sym("U", H * k)
    z, J, derivatives = z1, 0, []
    for m in range(1, H + 1):
        z = psi(z, U[(m - 1) * k:m * k])
        J = J + cost(z)
        g = ca.gradient(J, U)
        derivatives += [ca.jacobian(g, U), ca.jacobian(g, z1)]
    values = ca.Function("condensed", [z1, U], derivatives)(np.zeros(n), np.zeros(H * k))
    return ({m: np.array(values[2 * m - 2]) for m in range(1, H + 1)},
            {m: np.array(values[2 * m - 1]) for m in range(1, H + 1)})


class LatentQP:
    """Eq. 5.13 for one model, horizon and reference moves: condensed once, solved per move.

    The solver (`solver`, `solver_options`: lacectl.controllers.qp.make_solver) is built once, at
    construction; a pickled copy leaves it behind and builds its own at its first solve.
    """

    def __init__(self, ais: ExportedAIS, u_bar: np.ndarray, horizon: int, du: float = 0.01, u_max: float = 0.3,
                 solver: str = "osqp", solver_options: dict | None = None):
        self.ais = ais
        self.u_bar = np.asarray(u_bar, dtype=float)
        T, k = self.u_bar.shape
        if T != ais.horizon or k != ais.act_dim:
            raise ValueError(f"u_bar: expected shape ({ais.horizon}, {ais.act_dim}) (the model's T moves), "
                             f"got {self.u_bar.shape}")
        if int(horizon) != horizon or horizon < 1:
            raise ValueError(f"horizon = {horizon!r}: must be a positive integer")
        if not (du > 0 and u_max > 0):
            raise ValueError(f"du = {du!r}, u_max = {u_max!r}: must be positive")
        self.T, self.k, self.H = T, k, int(min(horizon, T))
        self.du, self.u_max = float(du), float(u_max)
        self.hess, self.grad_z = condensed_from_casadi(ais, self.H)
        self.solver = solver
        self.solver_options = dict(solver_options or {})
        self._qp_solver = None
        self._qp_solver = self.qp_solver           # built (and an unknown name refused) now, once

    @property
    def qp_solver(self) -> QPSolver:
        """The solver object (lacectl.controllers.qp); rebuilt where an unpickled copy first needs it."""
        if self._qp_solver is None:
            S = self.du
            self._qp_solver = make_solver(self.solver, {m: h * S * S for m, h in self.hess.items()},
                                          self.H * self.k, self.solver_options)
        return self._qp_solver

    def __getstate__(self):            # solver objects (OSQP, CasADi) do not pickle: rebuilt where it runs
        return {**self.__dict__, "_qp_solver": None}

    def problem(self, z1: np.ndarray, t: int):
        """The scaled QP at move t: minimize 1/2 v'Pv + q'v over lb <= v <= ub; and m, the moves planned."""
        if not 0 <= t < self.T:
            raise ValueError(f"t = {t}: moves are 0..{self.T - 1}")
        m = min(self.H, self.T - t)
        ubar = np.zeros((self.H, self.k))
        ubar[:m] = self.u_bar[t:t + m]
        ub_flat = ubar.reshape(-1)
        S = self.du
        P = self.hess[m] * S * S
        q = S * (self.grad_z[m] @ z1 + self.hess[m] @ ub_flat)
        lo = np.maximum(-1.0, (-self.u_max - ub_flat) / S)
        hi = np.minimum(1.0, (self.u_max - ub_flat) / S)
        lo[m * self.k:] = hi[m * self.k:] = 0.0          # moves beyond the task's end do not exist
        return P, q, lo, hi, m, ub_flat

    def solve(self, z1: np.ndarray, t: int) -> tuple[np.ndarray | None, SolveInfo]:
        """The planned moves (m, k) from latent z1 at move t, or None where the solver did not succeed."""
        P, q, lo, hi, m, ub_flat = self.problem(np.asarray(z1, dtype=float), t)
        if np.any(lo > hi):
            return None, SolveInfo(t, "infeasible: |u| <= u_max excludes every move near the demonstration",
                                   False, 0.0, m)
        t0 = time.perf_counter()
        v, status, ok = self.qp_solver.solve(P, q, lo, hi, m)
        dt = time.perf_counter() - t0
        if ok and v is not None and np.all(np.isfinite(v)):
            v = np.clip(v, lo, hi)         # a solver's tolerance, never more than ~1e-9 of a scaled unit
            U = (ub_flat + self.du * v).reshape(self.H, self.k)[:m]
            return U, SolveInfo(t, status, True, dt, m, self.predicted_costs(z1, U).tolist())
        return None, SolveInfo(t, status, False, dt, m)

    def predicted_costs(self, z1, U) -> np.ndarray:
        """z^T C z after each of the moves U (m, k), rolled from z1 with the linear dynamics."""
        z, out = np.asarray(z1, float), []
        for u in U:
            z = self.ais.A @ z + self.ais.B @ u
            out.append(float(z @ self.ais.C @ z))
        return np.array(out)


class AISMPC:
    """A policy: at each move, plan with the latent QP from sigma(y_t, t) and execute the first planned move.

    Usable with `rollout` and `evaluate` like any policy; `log` holds each step's SolveInfo.
    `qp` is the LatentQP it validated and built at construction, kept for every move; a pickled
    copy (e.g. in a worker process) rebuilds only the solver object, where it first solves.
    `stage_ends` ({stage: moves}, default {1: the moves of u_bar}) is the task it runs in, and
    `backend` the one its demonstration was made on ('' if unknown): `evaluate(mpc, conditions)`
    reads both.
    """
    kind = "ais-mpc"

    def __init__(self, ais: ExportedAIS, u_bar: np.ndarray, horizon: int = 7, du: float = 0.01,
                 u_max: float = 0.3, solver: str = "osqp", name: str = "ais-mpc", *,
                 stage_ends: dict | None = None, backend: str = "", solver_options: dict | None = None):
        self.qp = LatentQP(ais, u_bar, horizon, du, u_max, solver, solver_options)
        self.horizon, self.name = horizon, name
        T = len(self.qp.u_bar)
        ends = {1: T} if stage_ends is None else dict(stage_ends)
        if not ends or any(not isinstance(e, (int, np.integer)) or e < 1 for e in ends.values()) \
                or max(ends.values()) != T:
            raise ConfigError(f"stage_ends = {stage_ends!r}: expected {{stage: moves}} with the last stage "
                              f"ending at the {T} moves of u_bar")
        self.stage_ends = {int(s): int(e) for s, e in ends.items()}
        self.backend = str(backend or "")
        self.log: list[SolveInfo] = []

    ais = property(lambda self: self.qp.ais, doc="The exported model (ExportedAIS).")
    u_bar = property(lambda self: self.qp.u_bar, doc="The reference moves (T, k).")
    du = property(lambda self: self.qp.du, doc="The trust region |u - u_bar| <= du.")
    u_max = property(lambda self: self.qp.u_max, doc="The input bound |u| <= u_max.")
    solver = property(lambda self: self.qp.solver, doc="The QP solver's name.")

    @classmethod
    def from_checkpoint(cls, path, horizon: int = 7, demonstration=None, stage: int | None = None,
                        **options) -> "AISMPC":
        """From a trained model (a folder holding best.pt, or the file), read with lacectl.files.read_model.

        u_bar is the demonstration's moves up to `stage`, by default those of the demonstration the
        model's dataset was generated around (a name, a YAML file or a Demonstration), and by default the
        stage whose end is the model's T moves (a model of stage 1's moves plans the lift, one of the whole
        tie's plans every move of it); stage_ends and
        backend come from that demonstration (backend: else the dataset's). Other options
        (du, u_max, solver, solver_options, name, ...) go to AISMPC.
        """

        p = Path(path)
        p = p / "best.pt" if p.is_dir() else p
        ckpt = read_model(p)
        if not isinstance(ckpt, dict):
            raise FileFormatError(f"model {p}: not a checkpoint (a {type(ckpt).__name__}, expected a dict)")
        dataset = ckpt.get("dataset") or {}
        demonstration = demonstration or dataset.get("demonstration")
        if not demonstration:
            raise ConfigError(f"model {p}: its checkpoint names no dataset demonstration; pass demonstration=")
        demo = demonstration if isinstance(demonstration, Demonstration) else Demonstration.load(demonstration)
        try:
            ais = ExportedAIS.from_checkpoint(ckpt)
        except FileFormatError as e:
            raise FileFormatError(f"model {p}: {e}") from e
        if stage is None:
            ends = demo.stage_ends()
            stage = next((s for s, end in ends.items() if end == ais.horizon), None)
            if stage is None:
                raise ConfigError(f"model {p}: its {ais.horizon} moves end none of {demo.name}'s stages "
                                  f"(moves at each stage's end: {ends}); pass stage=")
        u_bar = demo.policy(stage).params.reshape(-1, ACT_DIM)
        options.setdefault("name", f"ais-mpc-H{horizon}")
        options.setdefault("stage_ends", demo.stage_ends(stage))
        options.setdefault("backend", demo.backend or dataset.get("backend", ""))
        return cls(ais, u_bar, horizon, **options)

    def __len__(self):
        return len(self.u_bar)

    def reset(self, observation, system=None) -> None:
        self.log = []

    def act(self, observation, t: int, system=None) -> tuple:
        """(the move at `t`, the solve's SolveInfo as a dict): the first planned move, or the demonstration's
        where the solve failed; rollout keeps the info with the move (Trajectory.policy_info)."""
        z1 = self.ais.encode(observation.y, t)
        U, info = self.qp.solve(z1, t)
        if U is None:
            info.used = "demonstration"
            u = self.u_bar[t]
        else:
            u = U[0]
        self.log.append(info)
        return Move(u.reshape(2, 4), f"mpc t={t} ({info.status})"), asdict(info)
