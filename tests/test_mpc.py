"""AIS-MPC: the numpy and CasADi exports equal torch, the QP equals independent solvers, bounds hold,
failures are reported, and the policy knows its task and pickles."""
import ast
import pickle
import subprocess
import sys
from dataclasses import asdict
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
import torch

from lacectl import AISMPC
from lacectl.ais.model import AISModel, ModelConfig
from lacectl.controllers import mpc as mpc_module
from lacectl.controllers.mpc import ExportedAIS, LatentQP
from lacectl.controllers.qp import SOLVERS, make_solver, refine_box_qp
from lacectl.errors import ConfigError, FileFormatError
from lacectl.files import read_model
from lacectl.run.rollout import rollout
from lacectl.run.trajectory import Trajectory
from lacectl.task.task import Task

ROOT = Path(__file__).resolve().parents[1]
MODELS = ROOT / "benchmarks" / "results" / "ais" / "models"
SHIPPED = sorted(p.parent.name for p in MODELS.glob("*/best.pt"))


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


def numpy_condensing(ais, H):
    """Eq. 5.13 condensed by hand (z_{i+1} = A^i z_1 + Phi_i U): the cross-check of the CasADi-built QP."""
    A, B, C, n, k = ais.A, ais.B, ais.C, ais.latent, ais.act_dim
    powers = [np.eye(n)]
    for _ in range(H):
        powers.append(A @ powers[-1])
    N = powers[1:]
    Phi = [np.hstack([powers[i - 1 - j] @ B if j < i else np.zeros((n, k)) for j in range(H)])
           for i in range(1, H + 1)]
    return ({m: 2 * sum(P.T @ C @ P for P in Phi[:m]) for m in range(1, H + 1)},
            {m: 2 * sum(P.T @ C @ Nm for P, Nm in zip(Phi[:m], N[:m])) for m in range(1, H + 1)})


@pytest.mark.parametrize("which", ["linear", "trained-size"])
def test_the_qp_casadi_condenses_is_the_one_condensed_by_hand(which):
    if which == "linear":
        ais, H = linear_ais(), 5
    else:
        torch.manual_seed(1)
        m = AISModel(ModelConfig(horizon=7)).double()
        with torch.no_grad():
            m.A.add_(0.02 * torch.randn(100, 100))
        ais, H = ExportedAIS.from_model(m), 7
    hess, grad_z = mpc_module.condensed_from_casadi(ais, H)
    ref_h, ref_g = numpy_condensing(ais, H)
    assert sorted(hess) == list(range(1, H + 1))
    for m in hess:
        scale = max(np.abs(ref_h[m]).max(), np.abs(ref_g[m]).max())
        assert np.abs(hess[m] - ref_h[m]).max() <= 1e-12 * scale and np.abs(grad_z[m] - ref_g[m]).max() <= 1e-12 * scale
    qp = LatentQP(ais, np.zeros((ais.horizon, ais.act_dim)), horizon=H)
    assert all(np.array_equal(qp.hess[m], hess[m]) for m in hess)             # what the controller solves with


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
        move, _ = policy.act(SimpleNamespace(y=x), t)
        u = move.array.reshape(-1)[:ais.act_dim]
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
            return SimpleNamespace(array=ubar[t]), None
    without = _run_linear(Demo(), ais, x0)
    assert with_mpc[1:].sum() < 0.8 * without[1:].sum()
    assert all(s.success and s.used == "mpc" for s in mpc.log) and len(mpc.log) == 5


def test_a_failed_solve_is_reported_and_not_used():
    ais = linear_ais(n=8, k=8)
    ubar = np.zeros((5, 8))
    ubar[:, 0] = 0.5                                    # |u| <= 0.3 and |u - 0.5| <= 0.01 cannot both hold
    mpc = AISMPC(ais, ubar, horizon=3, du=0.01, u_max=0.3)
    move, _ = mpc.act(SimpleNamespace(y=np.ones(8)), 0)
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


# --- the exports against torch, on encoders whose ReLUs clip -------------------------------------------------

def _random_model(hidden=(32, 16), obs_dim=12, horizon=5, latent=6, seed=0):
    torch.manual_seed(seed)
    m = AISModel(ModelConfig(obs_dim=obs_dim, act_dim=3, horizon=horizon, latent=latent, hidden=list(hidden)))
    with torch.no_grad():
        for p in m.encoder.parameters():
            p.normal_()                                 # biases of both signs: many units clip at 0
        m.A.add_(0.05 * torch.randn(latent, latent))
        m.B.normal_()
        m.y_mean.normal_()
        m.y_std.uniform_(0.5, 2.0)
    return m


def test_numpy_and_casadi_encoders_equal_torch_through_relu_layers():
    m32 = _random_model()
    m64 = _random_model().double()
    ex32, ex64 = ExportedAIS.from_model(m32), ExportedAIS.from_model(m64)
    assert len(ex64.weights) == 3                      # two hidden layers: the ReLU branch runs twice
    sigma = ex64.casadi_functions()[0]
    rng = np.random.default_rng(0)
    clipped = []
    for t in range(6):
        y = m64.y_mean.numpy() + m64.y_std.numpy() * rng.normal(size=12)
        with torch.no_grad():
            z64 = m64.encode(torch.tensor(y[None]), t)[0].numpy()
            z32 = m32.encode(torch.tensor(y[None], dtype=torch.float32), t)[0].double().numpy()
        z_np = ex64.encode(y, t)
        z_ca = np.array(sigma(y, np.eye(6)[t])).ravel()
        scale = max(1.0, np.abs(z64).max())
        assert np.abs(z_np - z64).max() < 1e-12 * scale
        assert np.abs(z_ca - z64).max() < 1e-12 * scale and np.abs(z_ca - z_np).max() < 1e-12 * scale
        assert np.abs(ex32.encode(y, t) - z32).max() < 1e-5 * scale
        x = np.concatenate([(y - ex64.y_mean) / ex64.y_std, np.eye(6)[t]])
        W, b = ex64.weights[0]
        clipped.append(np.mean(W @ x + b < 0))
        linear = x                                      # the same layers without the ReLUs: a different answer
        for W, b in ex64.weights:
            linear = W @ linear + b
        assert np.abs(linear - z_np).max() > 1e-3 * scale
    assert 0.1 < np.mean(clipped) < 0.9


@pytest.mark.parametrize("name", SHIPPED)
def test_from_checkpoint_equals_from_model_bit_for_bit(name):
    ckpt = read_model(MODELS / name / "best.pt")
    a, b = ExportedAIS.from_checkpoint(ckpt), ExportedAIS.from_model(AISModel.from_checkpoint(ckpt))
    assert a.horizon == b.horizon and len(a.weights) == len(b.weights) == len(ckpt["config"]["hidden"]) + 1
    pairs = [(x, y) for (wa, ba), (wb, bb) in zip(a.weights, b.weights) for x, y in ((wa, wb), (ba, bb))]
    pairs += [(getattr(a, k), getattr(b, k)) for k in ("y_mean", "y_std", "A", "B", "C")]
    for x, y in pairs:
        assert x.dtype == y.dtype == np.float64 and x.shape == y.shape and np.array_equal(x, y)


def test_from_checkpoint_refuses_what_is_not_a_model(tmp_path):
    with pytest.raises(FileFormatError, match="not an AIS model"):
        ExportedAIS.from_checkpoint({"config": {"horizon": 7}, "state_dict": {}})
    torch.save({"config": {"horizon": 7}, "state_dict": {"A": torch.eye(2)}}, tmp_path / "best.pt")
    with pytest.raises(FileFormatError, match="best.pt"):
        AISMPC.from_checkpoint(tmp_path, demonstration="pybullet-open-loop")


def test_a_model_of_the_whole_tie_plans_every_move_of_it(tmp_path):
    """from_checkpoint picks the stage whose end is the model's T moves: MuJoCo's open-loop tie has its lift in
    4 moves and the whole tie in 15; a model of neither is refused naming both."""
    for T, stage_ends in ((15, {1: 4, 2: 15}), (4, {1: 4})):
        m = AISModel(ModelConfig(horizon=T, latent=8, hidden=[16]))
        torch.save({"config": asdict(m.config), "state_dict": m.state_dict(),
                    "dataset": {"demonstration": "mujoco-open-loop"}}, tmp_path / "best.pt")
        mpc = AISMPC.from_checkpoint(tmp_path, horizon=7)
        assert mpc.stage_ends == stage_ends and mpc.u_bar.shape == (T, 8) and mpc.backend == "mujoco"
    m = AISModel(ModelConfig(horizon=9, latent=8, hidden=[16]))
    torch.save({"config": asdict(m.config), "state_dict": m.state_dict(),
                "dataset": {"demonstration": "mujoco-open-loop"}}, tmp_path / "best.pt")
    with pytest.raises(ConfigError, match="its 9 moves end none of mujoco-open-loop's stages"):
        AISMPC.from_checkpoint(tmp_path)


# --- a trained model's QP: OSQP reaches the optimum ----------------------------------------------------------

def _shipped_mpc(du, u_max=0.3, solver="osqp", **kw):
    return AISMPC.from_checkpoint(MODELS / "7step", horizon=7, du=du, u_max=u_max, solver=solver, **kw)


def _states(ais, n, seed=0):
    """Observations near the training data: y_mean plus 0.1 y_std of noise (no dataset ships)."""
    rng = np.random.default_rng(seed)
    return [ais.y_mean + 0.1 * ais.y_std * rng.standard_normal(len(ais.y_mean)) for _ in range(n)]


def _least_squares(ais, u_bar, z1, t, H, du, u_max):
    """The summed predicted cost of the m planned moves as |M v + c|^2 over v = (u - u_bar) / du and its
    bounds, rolled from z1 through A, B directly (not LatentQP's condensed form)."""
    k = u_bar.shape[1]
    m = min(H, len(u_bar) - t)
    w, V = np.linalg.eigh(ais.C)
    Lt = (V * np.sqrt(np.clip(w, 0, None))).T                 # C = Lt^T Lt

    def roll(U):
        z, out = z1, []
        for u in U:
            z = ais.A @ z + ais.B @ u
            out.append(Lt @ z)
        return np.concatenate(out)
    ub = u_bar[t:t + m]
    c = roll(ub)
    M = np.column_stack([roll(ub + du * e.reshape(m, k)) - c for e in np.eye(m * k)])
    flat = ub.reshape(-1)
    lo, hi = np.maximum(-1, (-u_max - flat) / du), np.minimum(1, (u_max - flat) / du)
    return M, c, lo, hi, ub


def test_osqp_reaches_an_interior_optimum_of_a_trained_model():
    mpc = _shipped_mpc(du=5.0, u_max=100.0)                 # a box wide enough that no bound is active
    for y in _states(mpc.ais, 2):
        for t in (0, 3, 6):
            z1 = mpc.ais.encode(y, t)
            P, q, lo, hi, m, ub = mpc.qp.problem(z1, t)
            f = slice(0, m * mpc.qp.k)
            v_star = np.linalg.solve(P[f, f], -q[f])          # the unconstrained minimiser ...
            assert np.all(lo[f] < v_star) and np.all(v_star < hi[f])   # ... lies inside the box
            best = mpc.qp.predicted_costs(z1, (ub[f] + mpc.du * v_star).reshape(m, -1)).sum()
            U, info = mpc.qp.solve(z1, t)
            got = mpc.qp.predicted_costs(z1, U).sum()
            assert info.success and got - best <= 1e-3 * best, (t, got, best)


def test_osqp_equals_bounded_least_squares_on_a_trained_model():
    from scipy.optimize import lsq_linear
    mpc = _shipped_mpc(du=0.1)                               # the case: mostly interior, some bounds active
    qp = mpc.qp
    for y in _states(mpc.ais, 2, seed=1):
        for t in (0, 3, 6):
            z1 = mpc.ais.encode(y, t)
            M, c, lo, hi, ub = _least_squares(mpc.ais, mpc.u_bar, z1, t, qp.H, mpc.du, mpc.u_max)
            r = lsq_linear(M, -c, bounds=(lo, hi), method="bvls", tol=1e-15, lsq_solver="exact")
            assert 0 < np.sum(r.active_mask != 0) < len(lo)   # neither interior nor a vertex
            best = qp.predicted_costs(z1, ub + mpc.du * r.x.reshape(ub.shape)).sum()
            # the same cost two ways, equal to rounding of the terms it cancels (the cost at u_bar, sum c^2): a few
            # 1e-9 of it with the shipped models (2.4e-9 with the 7-step model of December 17); a wrong M or c is
            # off by far more
            assert abs(best - np.sum((M @ r.x + c) ** 2)) < 1e-8 * max(best, np.sum(c ** 2))
            U, info = qp.solve(z1, t)
            got = qp.predicted_costs(z1, U).sum()
            assert info.success and info.status == "solved" and abs(got - best) <= 1e-3 * best, (t, got, best)


def test_refine_box_qp_ends_at_a_kkt_point():
    rng = np.random.default_rng(7)
    for n in (1, 5, 20):
        A = rng.normal(size=(n, n))
        P, q = A @ A.T + 1e-3 * np.eye(n), rng.normal(size=n) * 5
        lo, hi = -np.ones(n), np.ones(n)
        lo[0] = hi[0] = 0.3                                  # a fixed entry
        v, steps, why = refine_box_qp(P, q, lo, hi, np.zeros(n))
        assert why == "" and v[0] == 0.3 and np.all(v >= lo) and np.all(v <= hi)
        g = P @ v + q
        free = (v > lo) & (v < hi)
        assert np.all(np.abs(g[free]) < 1e-9) and np.all(g[(v == lo) & ~free & (lo < hi)] >= -1e-9)
        assert np.all(g[(v == hi) & (lo < hi)] <= 1e-9)
    _, _, why = refine_box_qp(-np.eye(2), np.ones(2), -np.ones(2), np.ones(2), np.zeros(2))
    assert "not positive definite" in why


# --- solvers as strategies -----------------------------------------------------------------------------------

def test_make_solver_names_the_known_solvers():
    with pytest.raises(ValueError, match="solver = 'cplex'.*known: 'osqp', 'casadi-osqp', 'ipopt'.*qpsolvers"):
        make_solver("cplex", {1: np.eye(2)}, 2)
    assert set(SOLVERS) == {"osqp", "casadi-osqp", "ipopt"}
    assert make_solver("qpsolvers", {1: np.eye(2)}, 2).name == "qpsolvers:osqp"


@pytest.mark.slow
def test_the_default_solver_imports_neither_qpsolvers_nor_the_ais_package():
    """CasADi condenses the QP (the controller's one source) once; solving needs neither qpsolvers nor lacectl.ais."""
    code = f"""
import sys
from types import SimpleNamespace
from lacectl.controllers.mpc import AISMPC
mpc = AISMPC.from_checkpoint({str(MODELS / "7step")!r}, horizon=7, du=0.1)
for t in range(7):
    mpc.act(SimpleNamespace(y=mpc.ais.y_mean), t)
assert all(s.success for s in mpc.log), mpc.log
print(sorted(m for m in ("casadi", "qpsolvers", "lacectl.ais") if m in sys.modules))
"""
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip().splitlines()[-1] == "['casadi']"


def test_controllers_import_no_layer_above_them():
    forbidden = ("lacectl.ais", "lacectl.run", "lacectl.search", "lacectl.envs")
    for path in (ROOT / "lacectl" / "controllers").glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):        # lazy imports inside functions too
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = "lacectl.controllers".rsplit(".", node.level - 1)[0] if node.level else ""
                mod = ".".join(x for x in (base, node.module or "") if x)
                names = [mod] + [f"{mod}.{a.name}" for a in node.names]
            else:
                continue
            bad = [n for n in names if any(n == f or n.startswith(f + ".") for f in forbidden)]
            assert not bad, f"{path.name}:{node.lineno} imports {bad}"


# --- the policy: one LatentQP, its task, pickling -------------------------------------------------------------

def test_aismpc_knows_its_task_and_backend():
    mpc = AISMPC.from_checkpoint(MODELS / "7step" / "best.pt", horizon=3)
    assert mpc.stage_ends == {1: 7} and mpc.backend == "mujoco" and mpc.name == "ais-mpc-H3"   # shipped: MuJoCo's
    assert Task.for_policy(mpc).stage_ends == {1: 7} and len(mpc) == 7
    plain = AISMPC(linear_ais(), np.zeros((5, 2)), horizon=3)
    assert plain.stage_ends == {1: 5} and plain.backend == ""
    with pytest.raises(ValueError, match="stage_ends"):
        AISMPC(linear_ais(), np.zeros((5, 2)), horizon=3, stage_ends={1: 4})


@pytest.mark.slow
def test_evaluate_runs_aismpc_without_being_told_the_stages():
    import lacectl
    if "mujoco" not in lacectl.available_backends():
        pytest.skip("MuJoCo is not installed")
    from lacectl.run.evaluation import evaluate
    mpc = AISMPC.from_checkpoint(MODELS / "7step", horizon=7)
    r = evaluate(mpc, lacectl.load_condition_set("heldout")[:1], executor="serial")
    assert r.backend == "mujoco" and set(r.episodes[0].success) == {1} and r.episodes[0].moves == 7
    assert len(mpc.log) == 7 and all(s.success and s.used == "mpc" for s in mpc.log)


def test_aismpc_builds_its_qp_once_and_a_pickled_copy_rebuilds_only_the_solver(monkeypatch):
    built = []
    real = mpc_module.make_solver
    monkeypatch.setattr(mpc_module, "make_solver", lambda *a, **k: built.append(a[0]) or real(*a, **k))
    mpc = AISMPC(linear_ais(n=8, k=8), np.zeros((5, 8)), horizon=3, du=0.05)
    qp, solver = mpc.qp, mpc.qp.qp_solver
    obs = SimpleNamespace(y=np.ones(8))
    first = mpc.act(obs, 0)[0].array
    mpc.act(obs, 1)
    assert mpc.qp is qp and mpc.qp.qp_solver is solver and built == ["osqp"]
    copy = pickle.loads(pickle.dumps(mpc))
    assert copy.qp._qp_solver is None and built == ["osqp"]        # nothing rebuilt or revalidated yet
    assert np.array_equal(copy.act(obs, 0)[0].array, first) and built == ["osqp", "osqp"]
    copy.act(obs, 1)
    assert built == ["osqp", "osqp"]


# --- a policy returns its step info ---------------------------------------------------------------------------

def test_act_returns_the_move_and_the_solve_info():
    mpc = AISMPC(linear_ais(n=8, k=8), np.zeros((5, 8)), horizon=3, du=0.05)
    move, info = mpc.act(SimpleNamespace(y=np.ones(8)), 0)
    assert move.array.shape == (2, 4) and info == asdict(mpc.log[0]) and info["used"] == "mpc"
    assert not hasattr(mpc, "step_info")              # nothing left on the policy for rollout to read back


@pytest.mark.slow
def test_rollout_keeps_what_act_returns_with_each_move_and_a_bare_move_works_too(system, demo, tmp_path):
    """act may return (move, info): rollout keeps each move's info (Trajectory.policy_info, and in the file); a
    policy returning just its Move (the shipped ones but AIS-MPC, and users') gets None, in the same episode."""
    inner, task = demo.policy(1), demo.task(1)

    class Talks:
        def reset(self, obs, system):
            inner.reset(obs, system)

        def act(self, obs, t, system):
            return inner.act(obs, t, system), {"t": t, "contacts": obs.contacts}

    talks, plain = rollout(system, Talks(), task=task), rollout(system, inner, task=task)
    assert talks.succeeded and not talks.failures
    assert talks.policy_info == [{"t": t, "contacts": o.contacts} for t, o in enumerate(talks.observations[:-1])]
    assert plain.policy_info == [None] * 4 and np.array_equal(talks.y, plain.y)
    assert Trajectory.load(talks.save(tmp_path / "talks")).policy_info == talks.policy_info
