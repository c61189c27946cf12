"""AIS-MPC: the CasADi export equals torch, the QP equals independent solvers, bounds hold, failures are reported."""
from types import SimpleNamespace

import numpy as np
import pytest
import torch

from lacectl import AISMPC
from lacectl.ais.model import AISModel, ModelConfig
from lacectl.controllers.mpc import ExportedAIS, LatentQP


def linear_ais(n=4, k=2, T=5, seed=0):
    """An 'AIS' whose encoder is the identity on y: z = y, so it is exactly the linear system it models."""
    rng = np.random.default_rng(seed)
    A = np.eye(n) + 0.05 * rng.standard_normal((n, n))
    B = rng.standard_normal((n, k))
    L = rng.standard_normal((n, n))
    W = np.hstack([np.eye(n), np.zeros((n, T + 1))])
    return ExportedAIS([(W, np.zeros(n))], np.zeros(n), np.ones(n), T, A, B, L @ L.T)


def test_casadi_export_equals_torch():
    torch.manual_seed(0)
    m = AISModel(ModelConfig(horizon=7))
    with torch.no_grad():
        m.A.add_(0.01 * torch.randn(100, 100))
        m.B.copy_(torch.randn(100, 8))
        m.y_mean.normal_()
        m.y_std.uniform_(0.5, 2.0)
    m = m.double()
    ex = ExportedAIS.from_model(m)
    sigma, psi, cost = ex.casadi_functions()
    rng = np.random.default_rng(0)
    for t in (0, 3, 7):
        y, u = rng.normal(size=183), rng.normal(size=8)
        with torch.no_grad():
            zt = m.encode(torch.tensor(y[None]), t)[0]
            zn, ct = m.step(zt[None], torch.tensor(u[None]))[0], m.cost(zt[None])[0]
        zc = np.array(sigma(y, np.eye(8)[t])).ravel()
        assert np.abs(zc - zt.numpy()).max() < 1e-6
        assert np.abs(np.array(psi(zc, u)).ravel() - zn.numpy()).max() < 1e-6
        assert abs(float(cost(zc)) - float(ct)) < 1e-6 * max(1.0, abs(float(ct)))


def test_qp_equals_the_closed_form_when_no_bound_is_active():
    ais = linear_ais()
    qp = LatentQP(ais, np.zeros((5, 2)), horizon=5, du=100.0, u_max=1000.0)
    z1 = np.array([0.5, -0.2, 0.1, 0.3])
    P, q, lo, hi, m, _ = qp.problem(z1, 0)
    v_star = np.linalg.solve(P, -q)
    assert np.all(np.abs(v_star) < 1)                  # interior: the bounds are inactive
    U, info = qp.solve(z1, 0)
    assert info.success and np.abs(U.reshape(-1) - 100.0 * v_star).max() < 1e-6


@pytest.mark.parametrize("t", [0, 2, 4])
def test_qp_agrees_with_independent_solvers_and_keeps_its_bounds(t):
    ais = linear_ais()
    ubar = np.random.default_rng(1).uniform(-0.05, 0.05, (5, 2))
    z1 = np.array([0.5, -0.2, 0.1, 0.3])
    answers = {}
    for solver in ("osqp", "casadi-osqp", "ipopt", "qpsolvers:osqp"):
        U, info = LatentQP(ais, ubar, horizon=3, du=0.01, u_max=0.3, solver=solver).solve(z1, t)
        assert info.success, (solver, info.status)
        assert U.shape == (min(3, 5 - t), 2) and info.planned_moves == len(U)
        assert np.all(np.abs(U - ubar[t:t + len(U)]) <= 0.01 + 1e-12) and np.all(np.abs(U) <= 0.3)
        answers[solver] = U
    for solver, U in answers.items():
        assert np.abs(U - answers["ipopt"]).max() < 1e-6, solver


def test_bounds_hold_in_every_returned_move():
    ais = linear_ais(seed=2)
    ubar = np.full((5, 2), 0.295)                    # near |u| <= 0.3: both bounds matter
    qp = LatentQP(ais, ubar, horizon=5, du=0.01, u_max=0.3)
    for z1 in np.random.default_rng(3).normal(size=(20, 4)) * 5:
        U, info = qp.solve(z1, 0)
        assert info.success
        assert np.all(U <= 0.3 + 1e-12) and np.all(U >= 0.285 - 1e-12)


def _run_linear(policy, ais, x0, T=5):
    x, costs = x0.copy(), [float(x0 @ ais.C @ x0)]
    policy.reset(None)
    for t in range(T):
        u = policy.act(SimpleNamespace(y=x), t).array.reshape(-1)[:ais.act_dim]
        x = ais.A @ x + ais.B @ u
        costs.append(float(x @ ais.C @ x))
    return np.array(costs)


def test_aismpc_drives_the_cost_down_on_the_system_it_models():
    ais = linear_ais(n=8, k=8, seed=4)
    ubar = np.zeros((5, 8))
    mpc = AISMPC(ais, ubar, horizon=5, du=0.05)
    x0 = np.random.default_rng(5).normal(size=8)
    with_mpc = _run_linear(mpc, ais, x0)

    class Demo:
        def reset(self, obs, system=None):
            pass

        def act(self, obs, t, system=None):
            return SimpleNamespace(array=ubar[t])
    without = _run_linear(Demo(), ais, x0)
    assert with_mpc[1:].sum() < 0.8 * without[1:].sum()
    assert all(s.success and s.used == "mpc" for s in mpc.log) and len(mpc.log) == 5


def test_a_failed_solve_is_reported_and_not_used():
    ais = linear_ais(n=8, k=8)
    ubar = np.zeros((5, 8))
    ubar[:, 0] = 0.5                                    # |u| <= 0.3 and |u - 0.5| <= 0.01 cannot both hold
    mpc = AISMPC(ais, ubar, horizon=3, du=0.01, u_max=0.3)
    move = mpc.act(SimpleNamespace(y=np.ones(8)), 0)
    assert mpc.log[0].status.startswith("infeasible") and not mpc.log[0].success
    assert mpc.log[0].used == "demonstration" and np.array_equal(move.array.reshape(-1), ubar[0])
    tight = LatentQP(linear_ais(), np.zeros((5, 2)), horizon=5, solver="osqp",
                     solver_options={"max_iter": 1, "polishing": False})
    U, info = tight.solve(np.ones(4) * 5, 0)
    assert U is None and not info.success and "max" in info.status.lower()
    with pytest.raises(ValueError, match="u_bar: expected shape"):
        LatentQP(ais, np.zeros((4, 8)), horizon=3)
    with pytest.raises(ValueError, match="solver = 'gurobi'"):
        LatentQP(ais, ubar, horizon=3, solver="gurobi")
