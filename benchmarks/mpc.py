"""Per-move QP solve time and accuracy of AIS-MPC (eq. 5.13) at H = 7, latent 100, 8 inputs, every solver in one run.

Speed: the built-once OSQP path (lacectl.controllers.qp.OSQPSolver, with its exact active-set finish,
and without it as before: OSQP's own polishing only) against CasADi's conic OSQP, qpsolvers (a new
setup per call) and IPOPT, on the same problems (random latents, every move t of a 7-move task,
du = 0.01). Each solver's pass runs --repeats times (default 3) and the pass with the lowest median
is kept. Accuracy: each solve's objective (the summed predicted cost) above the lowest any solver
reached on that problem, and the largest |u - u_ipopt|.

Tolerance study: the same model at du = 0.1, where the optimum is mostly interior, from observations
y_mean + 0.1 y_std noise (no dataset ships): each solver's objective against the exact
bounded-least-squares optimum (scipy's BVLS on the rolled model, not LatentQP's condensed form), and
how many solves end more than 0.1 % above it. Also the largest change of the planned first move
between the default and OSQP without the finish (the settings Table 5.1 ran with), at du = 0.01 and 0.1.

Uses a trained model (--model, default the shipped 7-step one), or --random for an Appendix-A-sized
model with random weights. Writes benchmarks/results/mpc_speed.json (or --out).
Usage: python benchmarks/mpc.py [--model DIR | --random] [--problems 50] [--states 20] [--repeats 3]
"""
import argparse
import json
import os
import platform
from pathlib import Path

import numpy as np
import torch

from lacectl.controllers.demonstration import Demonstration
from lacectl.controllers.mpc import ExportedAIS, LatentQP
from lacectl.files import read_model
from yardstick import host_load

SHIPPED = Path(__file__).parent / "results" / "ais" / "models" / "7step"
# label: (solver, options); "osqp-unrefined" is the default path as it was before the active-set finish
SOLVERS = {"osqp": ("osqp", {}), "osqp-unrefined": ("osqp", {"refine": False, "polishing": True}),
           "casadi-osqp": ("casadi-osqp", {}), "qpsolvers:osqp": ("qpsolvers:osqp", {}), "ipopt": ("ipopt", {})}


def exact_cost(qp: LatentQP, z1, t) -> float:
    """The optimum's summed predicted cost: |M v + c|^2 over the box, M and c rolled through A and B."""
    from scipy.optimize import lsq_linear
    ais, k = qp.ais, qp.k
    m = min(qp.H, qp.T - t)
    w, V = np.linalg.eigh(ais.C)
    Lt = (V * np.sqrt(np.clip(w, 0, None))).T

    def roll(U):
        z, out = np.asarray(z1, float), []
        for u in U:
            z = ais.A @ z + ais.B @ u
            out.append(Lt @ z)
        return np.concatenate(out)
    ub = qp.u_bar[t:t + m]
    c = roll(ub)
    M = np.column_stack([roll(ub + qp.du * e.reshape(m, k)) - c for e in np.eye(m * k)])
    flat = ub.reshape(-1)
    lo, hi = np.maximum(-1, (-qp.u_max - flat) / qp.du), np.minimum(1, (qp.u_max - flat) / qp.du)
    r = lsq_linear(M, -c, bounds=(lo, hi), method="bvls", tol=1e-15, lsq_solver="exact")
    return float(qp.predicted_costs(z1, ub + qp.du * r.x.reshape(m, k)).sum())


def timed_pass(qp: LatentQP, problems, repeats: int):
    """Solve every (z1, t) `repeats` times over; the pass with the lowest median: (times, plans, statuses)."""
    for _ in range(3):
        qp.solve(*problems[0])                           # warm-up
    best = None
    for _ in range(repeats):
        times, plans, statuses = [], [], []
        for z, t in problems:
            U, info = qp.solve(z, t)
            times.append(info.solve_time)
            plans.append(U)
            statuses.append(info.status)
        if best is None or np.median(times) < np.median(best[0]):
            best = (times, plans, statuses)
    return best


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--model", default=str(SHIPPED.relative_to(Path.cwd()) if SHIPPED.is_relative_to(Path.cwd())
                                            else SHIPPED), help="a trained model (folder or best.pt)")
    ap.add_argument("--random", action="store_true", help="an Appendix-A-sized model with random weights instead")
    ap.add_argument("--problems", type=int, default=50, help="random latents; each is solved at t = 0..T-1")
    ap.add_argument("--states", type=int, default=20, help="tolerance study: observations, each at t = 0..T-1")
    ap.add_argument("--repeats", type=int, default=3, help="passes per solver; the fastest is kept")
    ap.add_argument("--horizon", type=int, default=7)
    ap.add_argument("--speed-only", action="store_true", help="the solve times alone: no tolerance study and no "
                    "first-move comparison (minutes less)")
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "mpc_speed.json"))
    args = ap.parse_args()
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {0})
    torch.set_num_threads(1)
    demo_ubar = None
    if args.random:
        from lacectl.ais.model import AISModel, ModelConfig
        torch.manual_seed(0)
        model = AISModel(ModelConfig(horizon=args.horizon))
        with torch.no_grad():
            model.A.add_(0.01 * torch.randn(100, 100))
            model.B.copy_(torch.randn(100, 8))
        ais, label = ExportedAIS.from_model(model), "random Appendix-A-sized model"
    else:
        path = Path(args.model)
        ckpt = read_model(path / "best.pt" if path.is_dir() else path)
        ais, label = ExportedAIS.from_checkpoint(ckpt), args.model
        demo = (ckpt.get("dataset") or {}).get("demonstration")
        if demo:
            demo_ubar = Demonstration.load(demo).policy(1).params.reshape(-1, ais.act_dim)
    T = ais.horizon
    load_before = host_load()
    ubar = np.random.default_rng(1).uniform(-0.1, 0.1, (T, ais.act_dim))
    zs = np.random.default_rng(2).normal(size=(args.problems, ais.latent))
    problems = [(z, t) for z in zs for t in range(T)]
    runs = {}
    for s, (solver, opts) in SOLVERS.items():           # each solver in its own loop: no cache sharing
        qp = LatentQP(ais, ubar, args.horizon, solver=solver, solver_options=opts)
        times, plans, statuses = timed_pass(qp, problems, args.repeats)
        failed = [(t, st) for (z, t), U, st in zip(problems, plans, statuses) if U is None]
        if failed:
            raise SystemExit(f"{s} failed at t = {failed[0][0]}: {failed[0][1]}")
        runs[s] = (qp, times, plans)
    cost = {s: np.array([qp.predicted_costs(z, U).sum() for (z, t), U in zip(problems, plans)])
            for s, (qp, _, plans) in runs.items()}
    lowest = np.min(np.vstack(list(cost.values())), axis=0)
    gap = {s: (c - lowest) / lowest for s, c in cost.items()}
    worst = {s: max(float(np.abs(a - b).max()) for a, b in zip(runs[s][2], runs["ipopt"][2])) for s in SOLVERS}
    med = {s: float(np.median(r[1])) for s, r in runs.items()}
    out = {"machine": f"{platform.machine()}, one core", "horizon": args.horizon, "latent": ais.latent,
           "inputs": ais.act_dim, "moves_per_task": T, "solves_per_solver": len(problems), "du": 0.01,
           "repeats": args.repeats, "model": label, "load_before": load_before,
           "solvers": {s: {"median_ms": med[s] * 1e3, "p90_ms": float(np.percentile(runs[s][1], 90)) * 1e3,
                           "ratio_to_osqp": med[s] / med["osqp"], "max_diff_to_ipopt": worst[s],
                           "max_rel_cost_above_lowest": float(gap[s].max()),
                           "solves_above_lowest_by_0.1%": int((gap[s] > 1e-3).sum())}
                       for s in SOLVERS}}
    print(f"{label}, du = 0.01, {len(problems)} solves per solver, best of {args.repeats} passes")
    print("| solver | median [ms] | p90 [ms] | x OSQP | max |u - u_ipopt| | max cost above lowest | > 0.1 % |\n"
          "|---|---|---|---|---|---|---|")
    for s, r in out["solvers"].items():
        print(f"| {s} | {r['median_ms']:.3f} | {r['p90_ms']:.3f} | {r['ratio_to_osqp']:.1f} | "
              f"{r['max_diff_to_ipopt']:.1e} | {r['max_rel_cost_above_lowest']:.1e} | "
              f"{r['solves_above_lowest_by_0.1%']} |")
    if args.speed_only:
        return finish(out, med, Path(args.out))

    # the tolerance study: du = 0.1, observations near the data, against the exact optimum
    sbar = demo_ubar if demo_ubar is not None and demo_ubar.shape == ubar.shape else ubar
    rng = np.random.default_rng(0)
    ys = [ais.y_mean + 0.1 * ais.y_std * rng.standard_normal(len(ais.y_mean)) for _ in range(args.states)]
    study_problems = [(ais.encode(y, t), t) for y in ys for t in range(T)]
    qps = {s: LatentQP(ais, sbar, args.horizon, du=0.1, solver=solver, solver_options=opts)
           for s, (solver, opts) in SOLVERS.items()}
    exact = np.array([exact_cost(qps["osqp"], z, t) for z, t in study_problems])
    study = {}
    for s, qp in qps.items():
        times, plans, statuses = timed_pass(qp, study_problems, args.repeats)
        g = np.array([np.inf if U is None else (qp.predicted_costs(z, U).sum() - e) / e
                      for (z, t), U, e in zip(study_problems, plans, exact)])
        ok = g[np.isfinite(g)]                           # the failed solves are counted apart
        study[s] = {"solves": len(g), "failed": len(g) - len(ok), "above_optimum_by_0.1%": int((ok > 1e-3).sum()),
                    "max_rel_cost_above_optimum": float(ok.max(initial=0)),
                    "median_rel_cost_above_optimum": float(np.median(ok)) if len(ok) else None,
                    "median_ms": float(np.median(times)) * 1e3, "p90_ms": float(np.percentile(times, 90)) * 1e3}
    out["tolerance_study"] = {"du": 0.1, "u_bar": "the model's demonstration" if sbar is not ubar else "random",
                              "observations": f"{args.states} of y_mean + 0.1 y_std N(0, 1), each at t = 0..{T - 1}",
                              "optimum": "scipy lsq_linear BVLS on the rolled model",
                              "median_optimal_cost": float(np.median(exact)), "solvers": study}
    print(f"\ntolerance study: du = 0.1, {len(study_problems)} solves, median optimal cost {np.median(exact):.1e}")
    print("| solver | > 0.1 % above the optimum | failed | max above | median above | median [ms] | p90 [ms] |\n"
          "|---|---|---|---|---|---|---|")
    for s, r in study.items():
        print(f"| {s} | {r['above_optimum_by_0.1%']} of {r['solves'] - r['failed']} | {r['failed']} | "
              f"{r['max_rel_cost_above_optimum']:.1e} | {r['median_rel_cost_above_optimum'] or 0:.1e} | "
              f"{r['median_ms']:.3f} | {r['p90_ms']:.3f} |")

    # how much the planned first move changes against the settings before (Table 5.1 ran with those)
    out["first_move_change"] = {}
    for du in (0.01, 0.1):
        new = LatentQP(ais, sbar, args.horizon, du=du)
        old = LatentQP(ais, sbar, args.horizon, du=du, solver_options=SOLVERS["osqp-unrefined"][1])
        d, c = [], []
        for z, t in study_problems:
            (a, _), (b, _) = new.solve(z, t), old.solve(z, t)
            d.append(float(np.abs(a[0] - b[0]).max()))
            ca, cb = new.predicted_costs(z, a).sum(), old.predicted_costs(z, b).sum()
            c.append((cb - ca) / ca)
        out["first_move_change"][str(du)] = {"max_abs_du": max(d), "median_abs_du": float(np.median(d)),
                                             "max_as_fraction_of_du": max(d) / du,
                                             "max_rel_cost_before_above_now": max(c)}
        print(f"du = {du}: planned first move, default against before: max |change| {max(d):.2e} "
              f"({max(d) / du:.1%} of du), median {np.median(d):.1e}; cost before up to {max(c):.1e} above now")
    finish(out, med, Path(args.out))


def finish(out, med, path):
    out["load_after"] = host_load()
    path.write_text(json.dumps(out, indent=1))
    print(f"target: median <= 0.2 ms with the built-once OSQP path: "
          f"{'met' if med['osqp'] <= 2e-4 else 'NOT met'} ({med['osqp'] * 1e3:.3f} ms); the exact finish "
          f"{med['osqp'] / med['osqp-unrefined'] - 1:+.0%} over OSQP alone (target <= +30 %); load {out['load_before']}"
          f" before, {out['load_after']} after; wrote {path}")


if __name__ == "__main__":
    main()
