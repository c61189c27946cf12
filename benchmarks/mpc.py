"""Per-move QP solve time of AIS-MPC (eq. 5.13) at H = 7, latent 100, 8 inputs, every solver in one run.

The built-once OSQP path against CasADi's conic OSQP, qpsolvers (a new setup per call) and IPOPT,
on the same problems (random latents, every move t of a 7-move task); the solutions must agree
to 1e-6. Uses a trained model if given (--model), else an Appendix-A-sized model with random
weights. Writes benchmarks/results/mpc_speed.json.
Usage: python benchmarks/mpc.py [--model DIR] [--problems 50]
"""
import argparse
import json
import os
import platform
from pathlib import Path

import numpy as np
import torch

from lacectl.ais.model import AISModel, ModelConfig
from lacectl.controllers.mpc import ExportedAIS, LatentQP

SOLVERS = ("osqp", "casadi-osqp", "qpsolvers:osqp", "ipopt")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--model", default=None)
    ap.add_argument("--problems", type=int, default=50, help="random latents; each is solved at t = 0..T-1")
    ap.add_argument("--horizon", type=int, default=7)
    args = ap.parse_args()
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {0})
    torch.set_num_threads(1)
    if args.model:
        from lacectl.ais.training import load_trained
        model, _ = load_trained(args.model)
    else:
        torch.manual_seed(0)
        model = AISModel(ModelConfig(horizon=args.horizon))
        with torch.no_grad():
            model.A.add_(0.01 * torch.randn(100, 100))
            model.B.copy_(torch.randn(100, 8))
    ais = ExportedAIS.from_model(model)
    T = ais.horizon
    ubar = np.random.default_rng(1).uniform(-0.1, 0.1, (T, 8))
    qps = {s: LatentQP(ais, ubar, args.horizon, solver=s) for s in SOLVERS}
    rng = np.random.default_rng(2)
    zs = rng.normal(size=(args.problems, ais.latent))
    times = {s: [] for s in SOLVERS}
    sols = {s: [] for s in SOLVERS}
    for s, qp in qps.items():                           # each solver in its own loop: no cache sharing
        for _ in range(3):
            qp.solve(zs[0], 0)                           # warm-up
        for z in zs:
            for t in range(T):
                U, info = qp.solve(z, t)
                if not info.success:
                    raise SystemExit(f"{s} failed at t = {t}: {info.status}")
                times[s].append(info.solve_time)
                sols[s].append(U)
    worst = {s: max(float(np.abs(a - b).max()) for a, b in zip(sols[s], sols["ipopt"])) for s in SOLVERS}
    med = {s: float(np.median(v)) for s, v in times.items()}
    out = {"machine": f"{platform.machine()}, one core", "horizon": args.horizon, "latent": ais.latent,
           "inputs": ais.act_dim, "moves_per_task": T, "solves_per_solver": len(times["osqp"]),
           "model": args.model or "random Appendix-A-sized model",
           "solvers": {s: {"median_ms": med[s] * 1e3, "p90_ms": float(np.percentile(times[s], 90)) * 1e3,
                           "ratio_to_osqp": med[s] / med["osqp"], "max_diff_to_ipopt": worst[s]}
                       for s in SOLVERS}}
    print("| solver | median [ms] | p90 [ms] | x built-once OSQP | max |u - u_ipopt| |\n|---|---|---|---|---|")
    for s, r in out["solvers"].items():
        print(f"| {s} | {r['median_ms']:.3f} | {r['p90_ms']:.3f} | {r['ratio_to_osqp']:.1f} | {r['max_diff_to_ipopt']:.1e} |")
    path = Path(__file__).parent / "results" / "mpc_speed.json"
    path.write_text(json.dumps(out, indent=1))
    print(f"target: median <= 0.2 ms with the built-once OSQP path: "
          f"{'met' if med['osqp'] <= 2e-4 else 'NOT met'}; wrote {path}")


if __name__ == "__main__":
    main()
