"""Solvers for AIS-MPC's latent QP: minimize 1/2 v'Pv + q'v subject to lo <= v <= hi.

`LatentQP` (lacectl.controllers.mpc) condenses eq. 5.13 into this box-constrained QP
in the scaled moves v, with one Hessian per planned-move count m; it asks
`make_solver(name, hessians, n, options)` for a solver once and calls
`solve(P, q, lo, hi, m)` at every move. A solver answers (v, status, ok), and v is
used only where ok is true.

Solvers (`name`):
- "osqp" (default): OSQP set up once per m, q and the bounds updated in place at
  every solve, then `refine_box_qp` (below) finishes from OSQP's answer. The
  solves need neither CasADi nor qpsolvers (CasADi builds the QP, once, in LatentQP).
- "casadi-osqp": the same QP through CasADi's conic interface: built once, but
  every call hands over the Hessian again and OSQP refactors it.
- "ipopt": CasADi's nlpsol with IPOPT, a general NLP solver, for comparison.
- "qpsolvers:<name>": qpsolvers.solve_qp with a new setup each call ("qpsolvers"
  alone means OSQP).

Why the active-set finish. On trained models the Hessian is ill-conditioned
(condition number 1e8-1e11: C has one dominant direction, and B's singular values span
two orders of magnitude), and the optimum is a cancellation: with du = 0.1 the
summed predicted cost falls from about 4 at u_bar to about 1e-5. OSQP's
residual tolerance then says little about the objective: at eps 1e-7 most
solves ended 0.1-3 % above the optimum while reporting "solved". P and q are of
order 1 already, so normalising them changes nothing. Tightening eps to 1e-9
reaches the optimum but costs about 100x the time. `refine_box_qp` is a primal
active-set method. Each step solves the equality-constrained QP on the free
moves exactly (Cholesky), so it ends at a point that satisfies the KKT
conditions to rounding. From OSQP's answer on the shipped 7-step model it needs
one step at du = 0.01 (most bounds active) and a median of 11 (at most 27) at
du = 0.1: a median solve of about 0.2 and 0.7 ms (benchmarks/mpc.py).
`{"refine": False}` in the options turns it off.
"""
from __future__ import annotations

from typing import Protocol

import numpy as np

from lacectl.errors import ConfigError

OSQP_DEFAULTS = {"eps_abs": 1e-7, "eps_rel": 1e-7, "polishing": False, "max_iter": 20000, "verbose": False}


class QPSolver(Protocol):
    """A solver of min 1/2 v'Pv + q'v over lo <= v <= hi (n variables), built once per LatentQP.

    hessians: {m: P} for every planned-move count m, so a solver may factor each once. At each
    solve, P is hessians[m]; q, lo, hi change; variables with lo == hi are fixed.
    """
    name: str

    def __init__(self, hessians: dict[int, np.ndarray], n: int, options: dict) -> None: ...

    def solve(self, P: np.ndarray, q: np.ndarray, lo: np.ndarray, hi: np.ndarray,
              m: int) -> tuple[np.ndarray | None, str, bool]: ...


def refine_box_qp(P, q, lo, hi, v, max_steps: int | None = None,
                  snap: float = 1e-4) -> tuple[np.ndarray, int, str]:
    """The minimiser of 1/2 v'Pv + q'v on lo <= v <= hi, by a primal active-set method started from v.

    v is clipped into the box; entries within `snap` of a bound start on it. Each step
    minimises over the free entries with the others held at their bounds (a Cholesky
    solve). It then either stops at the first bound in the way, which joins the working
    set, or, at that face's minimiser, frees the bound with the most negative multiplier.
    The objective never increases. Returns (v, steps, why): why is "" where the answer
    satisfies the KKT conditions, else the reason it stopped (the step limit, default
    5 n + 20, or a Hessian that is not positive definite on the free entries). The v
    returned is then the best feasible point reached.
    """
    from scipy.linalg import lapack
    P, q = np.asarray(P, float), np.asarray(q, float)
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    out = np.minimum(np.maximum(np.asarray(v, float), lo), hi)
    fixed = lo >= hi
    out[fixed] = lo[fixed]
    idx = np.flatnonzero(~fixed)
    if not len(idx):
        return out, 0, ""
    Pr = P[idx[:, None], idx]
    qr = q[idx] + P[idx[:, None], np.flatnonzero(fixed)] @ out[fixed]
    l, h, x = lo[idx], hi[idx], out[idx].copy()
    state = np.zeros(len(idx), np.int8)                 # -1: held at l, +1: held at h, 0: free
    near = snap * np.maximum(h - l, 1.0)
    state[x - l <= near] = -1
    state[(h - x <= near) & (state == 0)] = 1
    x[state < 0], x[state > 0] = l[state < 0], h[state > 0]
    tol = 1e-12 * max(1.0, float(np.abs(qr).max()), float(np.abs(Pr).max()))
    limit = 5 * len(idx) + 20 if max_steps is None else int(max_steps)
    at_minimum, why = False, f"no KKT point within {limit} active-set steps"
    for step in range(limit):
        g = Pr @ x + qr
        if at_minimum:
            mult = -g * state                           # >= 0 at the optimum: g >= 0 at l, g <= 0 at h
            mult[state == 0] = np.inf
            j = int(np.argmin(mult))
            if mult[j] >= -tol:
                why = ""
                break
            state[j] = 0
        F = np.flatnonzero(state == 0)
        if not len(F):
            at_minimum = True
            continue
        c, pF, info = lapack.dposv(Pr[F[:, None], F], -g[F])
        if info != 0:
            why = "the Hessian is not positive definite on the free moves"
            break
        xF = x[F]
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = np.where(pF < 0, (l[F] - xF) / pF, np.where(pF > 0, (h[F] - xF) / pF, np.inf))
        k = int(np.argmin(ratio))
        if ratio[k] >= 1:
            x[F] = xF + pF
            at_minimum = True
        else:
            x[F] = xF + max(float(ratio[k]), 0.0) * pF
            j = F[k]
            state[j] = -1 if pF[k] < 0 else 1
            at_minimum = False
        np.clip(x, l, h, out=x)
        x[state < 0], x[state > 0] = l[state < 0], h[state > 0]
    else:
        step = limit
    out[idx] = x
    return out, step, why


def _objective(P, q, v):
    return 0.5 * v @ P @ v + q @ v


class OSQPSolver:
    """OSQP set up once per planned-move count; each solve updates q and the bounds, then refines.

    options: OSQP settings over OSQP_DEFAULTS, and "refine" (default True): finish with
    `refine_box_qp` from OSQP's answer where OSQP reports "solved".
    """
    name = "osqp"

    def __init__(self, hessians: dict[int, np.ndarray], n: int, options: dict) -> None:
        import osqp
        import scipy.sparse as sparse
        opts = dict(options)
        self.refine = bool(opts.pop("refine", True))
        self._osqp = {}
        for m, P in hessians.items():
            s = osqp.OSQP()      # the q and bounds given here are placeholders, set at every solve
            s.setup(sparse.csc_matrix(np.triu(P)), np.zeros(n), sparse.identity(n, format="csc"),
                    -np.ones(n), np.ones(n), **{**OSQP_DEFAULTS, **opts})
            self._osqp[m] = s

    def solve(self, P, q, lo, hi, m):
        s = self._osqp[m]
        s.update(q=q, l=lo, u=hi)
        r = s.solve(raise_error=False)
        status = str(r.info.status)
        if status != "solved" or not self.refine or r.x is None or not np.all(np.isfinite(r.x)):
            return r.x, status, status == "solved"
        start = np.clip(r.x, lo, hi)
        v, steps, why = refine_box_qp(P, q, lo, hi, start)
        f0 = _objective(P, q, start)
        if why or _objective(P, q, v) > f0 + 1e-12 * max(1.0, abs(f0)):     # more than rounding: keep OSQP's
            return start, f"solved (not refined: {why or 'the refinement did not improve'})", True
        return v, status, True


class CasadiOSQPSolver:
    """OSQP through CasADi's conic interface: built once; each call hands over P again."""
    name = "casadi-osqp"

    def __init__(self, hessians: dict[int, np.ndarray], n: int, options: dict) -> None:
        import casadi as ca
        o = {"osqp": {"eps_abs": 1e-9, "eps_rel": 1e-9, "max_iter": 20000, "polish": True, "verbose": False,
                      **options}, "error_on_fail": False, "print_time": False}
        self._ca = ca
        self._qp = ca.conic("latent_qp", "osqp", {"h": ca.Sparsity.dense(n, n), "a": ca.Sparsity(0, n)}, o)

    def solve(self, P, q, lo, hi, m):
        ca = self._ca
        r = self._qp(h=ca.DM(P), g=ca.DM(q), lbx=ca.DM(lo), ubx=ca.DM(hi), a=ca.DM(0, len(q)),
                     lba=ca.DM(0, 1), uba=ca.DM(0, 1))
        st = self._qp.stats()
        return np.array(r["x"]).ravel(), str(st.get("return_status", "")), bool(st.get("success"))


class IpoptSolver:
    """CasADi's nlpsol with IPOPT, P and q as parameters: built once, a general NLP solver."""
    name = "ipopt"

    def __init__(self, hessians: dict[int, np.ndarray], n: int, options: dict) -> None:
        import casadi as ca
        v = ca.SX.sym("v", n)
        Hs, g = ca.SX.sym("H", n, n), ca.SX.sym("g", n)
        f = 0.5 * ca.mtimes([v.T, Hs, v]) + ca.mtimes(g.T, v)
        o = {"ipopt": {"print_level": 0, "tol": 1e-12, "acceptable_tol": 1e-12, "sb": "yes", **options},
             "print_time": False, "error_on_fail": False}
        self._ca = ca
        self._qp = ca.nlpsol("latent_nlp", "ipopt", {"x": v, "p": ca.vertcat(ca.vec(Hs), g), "f": f}, o)

    def solve(self, P, q, lo, hi, m):
        ca = self._ca
        r = self._qp(x0=ca.DM.zeros(len(q)), p=ca.vertcat(ca.vec(ca.DM(P)), ca.DM(q)), lbx=lo, ubx=hi)
        st = self._qp.stats()
        return np.array(r["x"]).ravel(), str(st.get("return_status", "")), bool(st.get("success"))


class QPSolversSolver:
    """qpsolvers.solve_qp with backend `solver` (e.g. "osqp"): a new setup each call."""
    name = "qpsolvers"

    def __init__(self, hessians: dict[int, np.ndarray], n: int, options: dict, solver: str = "osqp") -> None:
        import qpsolvers
        if solver not in qpsolvers.available_solvers:
            raise ConfigError(f"solver = 'qpsolvers:{solver}': qpsolvers has no {solver!r} installed; "
                              f"available: {sorted(qpsolvers.available_solvers)}")
        self.backend = solver
        self.name = f"qpsolvers:{solver}"
        defaults = {"eps_abs": 1e-9, "eps_rel": 1e-9, "polishing": True, "max_iter": 20000} if solver == "osqp" else {}
        self.options = {**defaults, **options}

    def solve(self, P, q, lo, hi, m):
        import qpsolvers
        import scipy.sparse as sparse
        v = qpsolvers.solve_qp(sparse.csc_matrix(P), q, lb=lo, ub=hi, solver=self.backend, **self.options)
        return v, "solved" if v is not None else "failed", v is not None


SOLVERS = {"osqp": OSQPSolver, "casadi-osqp": CasadiOSQPSolver, "ipopt": IpoptSolver}


def make_solver(name: str, hessians: dict[int, np.ndarray], n: int, options: dict | None = None) -> QPSolver:
    """The solver called `name` ("osqp", "casadi-osqp", "ipopt" or "qpsolvers:<name>"), built for these Hessians."""
    options = dict(options or {})
    if isinstance(name, str) and name in SOLVERS:
        return SOLVERS[name](hessians, n, options)
    if isinstance(name, str) and (name == "qpsolvers" or name.startswith("qpsolvers:")):
        return QPSolversSolver(hessians, n, options, name.partition(":")[2] or "osqp")
    known = ", ".join(repr(s) for s in SOLVERS)
    raise ConfigError(f"solver = {name!r}: no such QP solver; known: {known} and 'qpsolvers:<name>'")
