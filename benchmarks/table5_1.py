"""Thesis Table 5.1 and Figs. 5-3 / 5-4 for our simulator: AIS-MPC against the open-loop baseline.

On the 100 held-out conditions (never used to train): the open-loop demonstration, and AIS-MPC
with each trained model at the horizon it was trained for (a 1-step model plans 1 move, a 7-step
model 7). Costs are the dataset's demonstration cost. Writes per-configuration results (JSON, CSV)
and table5_1.json into benchmarks/results/mpc/, and the cost-over-time figure.
Usage: python benchmarks/table5_1.py --data DATASET --models DIR [DIR ...] [--conditions heldout]
"""
import argparse
import json
from pathlib import Path

import numpy as np

from lacectl import AISMPC, Demonstration
from lacectl.ais.dataset import AISDataset
from lacectl.ais.training import load_trained
from lacectl.run.evaluation import evaluate
from lacectl.run.executors import ProcessExecutor
from lacectl.plots import plot_cost_trajectories
from lacectl.run.progress import Progress

OUT = Path(__file__).parent / "results" / "mpc"
THESIS = {"open-loop": 44, "1-step": 50, "1-step+action": 55, "7-step": 91, "7-step+action": 98}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--data", required=True)
    ap.add_argument("--models", nargs="+", required=True)
    ap.add_argument("--conditions", default="heldout")
    ap.add_argument("--workers", type=int, default=None)
    args = ap.parse_args()
    OUT.mkdir(parents=True, exist_ok=True)
    data = AISDataset.load(args.data)
    demo = Demonstration.load(data.meta["demonstration"])
    T = data.horizon
    rows, results = [], {}
    with ProcessExecutor(workers=args.workers) as pool:
        configs = [("open-loop", demo, None)]
        for m in args.models:
            _, ckpt = load_trained(m, data)
            tc = ckpt["train_config"]
            label = f"{tc['steps']}-step" + ("+action" if "action" in tc["augment"] else "")
            configs.append((label, AISMPC.from_checkpoint(m, horizon=tc["steps"], demonstration=demo.name), m))
        for label, policy, path in configs:
            res_path = OUT / f"{label}.json"
            print(f"== {label}" + (f" ({path}, horizon {policy.horizon})" if path else ""), flush=True)
            kw = {} if path is None else {"stage_ends": {1: T}}
            res = evaluate(policy, args.conditions, executor=pool, cost=data.cost, keep_trajectories=True,
                           progress=Progress(), name=label, **kw)
            res.to_json(res_path)
            res.to_csv(res_path.with_suffix(".csv"))
            infos = [i for t in res.trajectories.values() for i in t.policy_info if i]
            failed = sum(not i["success"] for i in infos)
            solve = [i["solve_time"] for i in infos if i["success"]]
            rows.append({"policy": label, "successes": res.successes(), "episodes": res.n,
                         "thesis": THESIS.get(label), "mean_total_cost": float(np.mean([e.total_cost for e in res.episodes])),
                         "failed_solves": failed, "solves": len(infos),
                         "median_solve_ms": float(np.median(solve) * 1e3) if solve else None, "model": path})
            results[label] = res
            print(f"   {label}: {res.successes()}/{res.n}" + (f", {failed} failed solves of {len(infos)}, median "
                  f"solve {rows[-1]['median_solve_ms']:.3f} ms" if path else ""), flush=True)
    (OUT / "table5_1.json").write_text(json.dumps({"dataset": args.data, "conditions": args.conditions,
                                                   "rows": rows}, indent=1))
    best = max((r for r in rows if r["model"]), key=lambda r: r["successes"])["policy"]
    plot_cost_trajectories({"open-loop baseline": results["open-loop"], f"AIS-MPC ({best})": results[best]},
                           OUT / "cost_over_time.png", f"demonstration cost over time, {args.conditions} conditions")
    print("\n| policy | successes | thesis |\n|---|---|---|")
    for r in rows:
        print(f"| {r['policy']} | {r['successes']} / {r['episodes']} | {r['thesis']} |")
    print(f"wrote {OUT}/table5_1.json and cost_over_time.png")


if __name__ == "__main__":
    main()
