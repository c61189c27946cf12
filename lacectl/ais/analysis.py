"""Predicted against true cost (thesis Fig. 5-5): is the AIS model's cost a good guide for planning?"""
from __future__ import annotations

import numpy as np

from lacectl.run.evaluation import run_jobs
from lacectl.run.executors import Job
from lacectl.task.task import Task
from lacectl.controllers.policies import OpenLoopPolicy


def predicted_vs_true(mpc, condition, cost, executor, n: int = 100, seed: int = 0) -> dict:
    """From one condition: n random move sequences within the MPC's bounds, and the sequence the MPC plans at t = 0.

    For each: the model's predicted summed cost over the T moves (rolled from sigma(y_0, 0)) and the
    simulator's true summed cost (eq. 5.1, t = 1..T). Returns arrays "predicted", "true" (n,) and
    "mpc_predicted", "mpc_true".
    """
    qp = mpc.qp
    T = len(mpc)
    rng = np.random.default_rng(seed)
    seqs = [np.clip(mpc.u_bar + rng.uniform(-mpc.du, mpc.du, mpc.u_bar.shape), -mpc.u_max, mpc.u_max)
            for _ in range(n)]
    episode = lambda i, s: Job(i, OpenLoopPolicy(s.reshape(T, 2, 4)), condition, Task({1: T}))
    trajs: dict = {}
    results = run_jobs(executor, [episode(i, s) for i, s in enumerate(seqs)], cost, None, trajs)
    z1 = mpc.ais.encode(trajs[0].observations[0].y, 0)      # every sequence starts from the same y_0
    plan, info = qp.solve(z1, 0)
    if plan is None:
        raise RuntimeError(f"the MPC's QP failed at t = 0: {info.status}")
    seqs.append(plan)
    results += run_jobs(executor, [episode(n, plan)], cost)
    true = np.array([sum(r.step_costs[1:T + 1]) for r in results])
    pred = np.array([qp.predicted_costs(z1, s).sum() for s in seqs])
    return {"predicted": pred[:-1], "true": true[:-1], "mpc_predicted": float(pred[-1]),
            "mpc_true": float(true[-1]), "success": np.array([r.succeeded for r in results])[:-1],
            "mpc_success": bool(results[-1].succeeded)}
