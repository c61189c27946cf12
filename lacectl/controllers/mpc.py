"""AIS-MPC (thesis 5.6): the learned model as CasADi functions, and eq. 5.13 as a QP solved by OSQP.

At move t, with z_1 = sigma(y_t, t) and the shrinking horizon h = min(T, t + H)
(m = h - t moves planned, non-receding as in the thesis):

    minimize    sum_{i=1..m} z_{i+1}^T C z_{i+1}
    subject to  z_{i+1} = A z_i + B u_i,  |u_i - u_bar_{t+i}| <= du,  |u_i| <= u_max

The latents are eliminated (condensed form), leaving a QP in the moves alone
with box bounds: z_{i+1} = A^i z_1 + Phi_i U. Its Hessian for each m and the
map from z_1 to its gradient are computed once. The moves are scaled,
v = (u - u_bar) / du, so the solver sees a well-conditioned box [-1, 1].

Solvers (`solver=`):
- "osqp" (default): OSQP set up once per planned-move count m (H setups, at
  construction); each move updates q and the bounds in place and solves. No
  setup or factorization per move.
- "casadi-osqp": the same QP through CasADi's conic interface. It is built once,
  but each call hands over the Hessian again and OSQP refactors it; measured
  about 5x slower than "osqp" (benchmarks/mpc.py), which is why it is not the default.
- "ipopt": CasADi's nlpsol with IPOPT, a general NLP solver, for comparison.
- "qpsolvers:<name>": qpsolvers.solve_qp with a new setup each call. A solve that does not report success is never used silently:
the step's info records the status, and the policy falls back to the
demonstration's move.
"""
from __future__ import annotations

import time
from dataclasses import asdict, dataclass, field

import numpy as np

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

    @property
    def latent(self) -> int:
        return self.A.shape[0]

    @property
    def act_dim(self) -> int:
        return self.B.shape[1]

    def casadi_functions(self):
        """(sigma(y, t_onehot), psi(z, u), c(z)) as casadi.Function; the encoder is an expression of its weights."""
        import casadi as ca
        y = ca.SX.sym("y", len(self.y_mean))
        onehot = ca.SX.sym("t_onehot", self.horizon + 1)
        x = ca.vertcat((y - ca.DM(self.y_mean)) / ca.DM(self.y_std), onehot)
        for k, (W, b) in enumerate(self.weights):
            x = ca.mtimes(ca.DM(W), x) + ca.DM(b)
            if k < len(self.weights) - 1:
                x = ca.fmax(x, 0)
        z = ca.SX.sym("z", self.latent)
        u = ca.SX.sym("u", self.act_dim)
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


class LatentQP:
    """Eq. 5.13 for one model, horizon and reference moves: condensed once, solved per move."""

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
        A, B, C = ais.A, ais.B, ais.C
        n, H = ais.latent, self.H
        # z_{i+1} = A^i z_1 + sum_{j < i} A^{i-1-j} B u_j, i = 1..H ; u = u_bar + du * v
        powers = [np.eye(n)]
        for _ in range(H):
            powers.append(A @ powers[-1])
        self.N = [powers[i] for i in range(1, H + 1)]                        # z_1 -> z_{i+1}
        self.Phi = [np.hstack([powers[i - 1 - j] @ B if j < i else np.zeros((n, k)) for j in range(H)])
                    for i in range(1, H + 1)]                                # U -> z_{i+1}
        self.hess, self.grad_z, self.grad_u = {}, {}, {}
        for m in range(1, H + 1):
            P = sum(Ph.T @ C @ Ph for Ph in self.Phi[:m])
            self.hess[m] = 2 * P
            self.grad_z[m] = 2 * sum(Ph.T @ C @ Nm for Ph, Nm in zip(self.Phi[:m], self.N[:m]))
        self.solver = solver
        self._build(solver_options or {})

    def _build(self, opts):
        import casadi as ca
        nv = self.H * self.k
        hs = ca.Sparsity.dense(nv, nv)
        if self.solver == "osqp":
            import osqp
            import scipy.sparse as sparse
            self._osqp = {}
            for m in range(1, self.H + 1):
                s = osqp.OSQP()   # the bounds and q given here are placeholders, set at every solve
                s.setup(sparse.csc_matrix(np.triu(self.hess[m] * self.du ** 2)), np.zeros(nv),
                        sparse.identity(nv, format="csc"), -np.ones(nv), np.ones(nv), **{"eps_abs": 1e-7, "eps_rel": 1e-7, "polishing": True, "max_iter": 20000,
                                   "verbose": False, **opts})
                self._osqp[m] = s
            return
        if self.solver == "casadi-osqp":
            o = {"osqp": {"eps_abs": 1e-9, "eps_rel": 1e-9, "max_iter": 20000, "polish": True, "verbose": False,
                          **opts}, "error_on_fail": False, "print_time": False}
            self._qp = ca.conic("latent_qp", "osqp", {"h": hs, "a": ca.Sparsity(0, nv)}, o)
        elif self.solver == "ipopt":
            v = ca.SX.sym("v", nv)
            Hs, g = ca.SX.sym("H", nv, nv), ca.SX.sym("g", nv)
            f = 0.5 * ca.mtimes([v.T, Hs, v]) + ca.mtimes(g.T, v)
            o = {"ipopt": {"print_level": 0, "tol": 1e-12, "acceptable_tol": 1e-12, **opts}, "print_time": False,
                 "error_on_fail": False}
            self._qp = ca.nlpsol("latent_nlp", "ipopt", {"x": v, "p": ca.vertcat(ca.vec(Hs), g), "f": f}, o)
        elif self.solver.startswith("qpsolvers"):
            self._qp = None
        else:
            raise ValueError(f"solver = {self.solver!r}: expected 'osqp', 'casadi-osqp', 'ipopt' or "
                             f"'qpsolvers:<name>'")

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
        v, status, ok = self._solve_scaled(P, q, lo, hi, m)
        dt = time.perf_counter() - t0
        if ok and v is not None and np.all(np.isfinite(v)):
            v = np.clip(v, lo, hi)         # solver tolerance, never more than ~1e-9 of a scaled unit
            U = (ub_flat + self.du * v).reshape(self.H, self.k)[:m]
            return U, SolveInfo(t, status, True, dt, m, self.predicted_costs(z1, U).tolist())
        return None, SolveInfo(t, status, False, dt, m)

    def _solve_scaled(self, P, q, lo, hi, m):
        import casadi as ca
        if self.solver == "osqp":
            s = self._osqp[m]
            s.update(q=q, l=lo, u=hi)
            r = s.solve(raise_error=False)
            return r.x, str(r.info.status), r.info.status == "solved"
        if self.solver == "casadi-osqp":
            r = self._qp(h=ca.DM(P), g=ca.DM(q), lbx=ca.DM(lo), ubx=ca.DM(hi), a=ca.DM(0, len(q)),
                         lba=ca.DM(0, 1), uba=ca.DM(0, 1))
            st = self._qp.stats()
            return np.array(r["x"]).ravel(), str(st.get("return_status", "")), bool(st.get("success"))
        if self.solver == "ipopt":
            r = self._qp(x0=ca.DM.zeros(len(q)), p=ca.vertcat(ca.vec(ca.DM(P)), ca.DM(q)), lbx=lo, ubx=hi)
            st = self._qp.stats()
            return np.array(r["x"]).ravel(), str(st.get("return_status", "")), bool(st.get("success"))
        import qpsolvers
        name = self.solver.split(":", 1)[1] if ":" in self.solver else "osqp"
        kw = {"eps_abs": 1e-9, "eps_rel": 1e-9, "polishing": True, "max_iter": 20000} if name == "osqp" else {}
        import scipy.sparse as sparse
        v = qpsolvers.solve_qp(sparse.csc_matrix(P), q, lb=lo, ub=hi, solver=name, **kw)
        return v, "solved" if v is not None else "failed", v is not None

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
    """
    kind = "ais-mpc"

    def __init__(self, ais: ExportedAIS, u_bar: np.ndarray, horizon: int = 7, du: float = 0.01,
                 u_max: float = 0.3, solver: str = "osqp", name: str = "ais-mpc"):
        self.ais, self.u_bar = ais, np.asarray(u_bar, dtype=float)
        self.horizon, self.du, self.u_max, self.solver, self.name = horizon, du, u_max, solver, name
        self._qp = None
        self.log: list[SolveInfo] = []
        LatentQP(ais, u_bar, horizon, du, u_max, solver)  # validate now, build again lazily where it runs

    @classmethod
    def from_checkpoint(cls, path, horizon: int = 7, demonstration: str | None = None,
                        stage: int = 1, **options) -> "AISMPC":
        """From a trained model (folder or best.pt); u_bar is the demonstration's moves for the stage,
        by default those of the demonstration the model's dataset was generated around."""
        from .ais.training import load_trained
        from lacectl.controllers.demonstration import Demonstration
        model, ckpt = load_trained(path)
        demonstration = demonstration or (ckpt.get("dataset") or {}).get("demonstration")
        if not demonstration:
            raise ValueError(f"model {path}: its checkpoint names no dataset demonstration; pass demonstration=")
        u_bar = Demonstration.load(demonstration).policy(stage).params.reshape(-1, ACT_DIM)
        return cls(ExportedAIS.from_model(model), u_bar, horizon, name=options.pop("name", f"ais-mpc-H{horizon}"),
                   **options)

    def __getstate__(self):            # CasADi solvers are rebuilt where the policy runs (e.g. in a worker)
        return {**self.__dict__, "_qp": None}

    @property
    def qp(self) -> LatentQP:
        if self._qp is None:
            self._qp = LatentQP(self.ais, self.u_bar, self.horizon, self.du, self.u_max, self.solver)
        return self._qp

    def __len__(self):
        return len(self.u_bar)

    def reset(self, observation, system=None) -> None:
        self.log = []

    def act(self, observation, t: int, system=None):
        from lacectl.sim.inputs import Move
        z1 = self.ais.encode(observation.y, t)
        U, info = self.qp.solve(z1, t)
        if U is None:
            info.used = "demonstration"
            u = self.u_bar[t]
        else:
            u = U[0]
        self.log.append(info)
        self.step_info = asdict(info)
        return Move(u.reshape(2, 4), f"mpc t={t} ({info.status})")
