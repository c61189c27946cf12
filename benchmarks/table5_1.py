"""Thesis Table 5.1 and Figs. 5-3 / 5-4 for our simulator: AIS-MPC against the open-loop baseline.

On the 100 held-out conditions (never used to train): the open-loop demonstration, and AIS-MPC
with each trained model at the horizon it was trained for (a 1-step model plans 1 move, a 7-step
model 7). Everything comes from what the repository holds: the demonstration, horizon and dataset
fingerprint from the model checkpoints, the cost from benchmarks/results/mpc/dataset_cost.npz (the
dataset's demonstration cost, eq. 5.1: the successful runs of the sparse demonstration from the
nominal condition and 30 sampled ones; `lacectl cost --demonstration open-loop-sparse7 --samples 30
--seed 20210603` rebuilds it bitwise). Writes per-configuration results (JSON, CSV) and
table5_1.json into benchmarks/results/mpc/ (or --out), and the cost-over-time figure.
Past the lift (issue 26 item 4): models trained on a dataset around the whole tie (`lacectl dataset --stage 2`)
plan every move of it, and are judged on both stages; --cost is then that dataset's cost, --out another folder.
Usage: python benchmarks/table5_1.py [--models DIR ...] [--cost FILE] [--conditions heldout] [--workers N]
       [--out DIR]
"""
import argparse
import json
import os
from pathlib import Path

import numpy as np

from lacectl import AISMPC, Demonstration
from lacectl.files import read_model
from lacectl.plots import plot_cost_trajectories
from lacectl.run.evaluation import Results, evaluate
from lacectl.run.executors import ProcessExecutor
from lacectl.run.progress import Progress
from lacectl.task.cost import DemonstrationCost

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "benchmarks" / "results"
OUT = RESULTS / "mpc"
MODELS = [RESULTS / "ais" / "models" / m for m in ("1step", "1step-action", "7step", "7step-action")]
THESIS = {"open-loop": 44, "1-step": 50, "1-step+action": 55, "7-step": 91, "7-step+action": 98}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--models", nargs="+", default=[str(m) for m in MODELS])
    ap.add_argument("--cost", default=str(OUT / "dataset_cost.npz"))
    ap.add_argument("--conditions", default="heldout")
    ap.add_argument("--workers", type=int, default=None)
    ap.add_argument("--out", default=str(OUT))
    ap.add_argument("--u-max", type=float, default=0.3, help="the MPC's input bound |u| <= u_max (the thesis's 0.3; a "
                    "demonstration move past it makes every plan through that move infeasible: the demonstration's "
                    "move is played)")
    ap.add_argument("--reuse-baseline", action="store_true", help="read the open-loop row from OUT/open-loop.json "
                    "where an earlier run wrote it, instead of running it again")
    args = ap.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    cost = DemonstrationCost.load(args.cost)
    ckpts = {m: read_model(Path(m) / "best.pt" if Path(m).is_dir() else m) for m in args.models}
    datasets = {json.dumps(c["dataset"], sort_keys=True) for c in ckpts.values()}
    if len(datasets) != 1:
        raise SystemExit(f"the models were trained on different datasets: {sorted(datasets)}")
    dataset = next(iter(ckpts.values()))["dataset"]
    demo = Demonstration.load(dataset["demonstration"])
    if cost.horizon != dataset["horizon"] + 1:
        raise SystemExit(f"{args.cost}: horizon {cost.horizon}, the models' dataset has {dataset['horizon']} moves")
    rows, results = [], {}
    with ProcessExecutor(workers=args.workers, backend=demo.backend) as pool:
        configs = [("open-loop", demo, None)]
        for m, ckpt in ckpts.items():
            tc = ckpt["train_config"]
            label = f"{tc['steps']}-step" + ("+action" if "action" in tc["augment"] else "")
            label += f"-seed{tc['seed']}" if tc.get("seed") else ""     # a model retrained from another seed
            label += f"-umax{args.u_max:g}" if args.u_max != 0.3 else ""
            configs.append((label, AISMPC.from_checkpoint(m, horizon=tc["steps"], demonstration=demo.name,
                                                          u_max=args.u_max), m))
        stage = max(configs[1][1].stage_ends)        # the stage the models plan (AISMPC.from_checkpoint chose it)
        for label, policy, path in configs:
            res_path = out / f"{label}.json"
            print(f"== {label}" + (f" ({path}, horizon {policy.horizon})" if path else ""), flush=True)
            if path is None and args.reuse_baseline and res_path.exists():
                res = Results.from_json(res_path)
                if res.conditions != args.conditions:
                    raise SystemExit(f"{res_path}: ran on {res.conditions}, not {args.conditions}")
                print(f"   read {res_path}", flush=True)
            else:
                res = evaluate(policy, args.conditions, stage=stage, executor=pool, cost=cost,
                               keep_trajectories=True, progress=Progress(), name=label)
                res.to_json(res_path)
                res.to_csv(res_path.with_suffix(".csv"))
            infos = [i for t in (res.trajectories or {}).values() for i in t.policy_info if i]
            failed = sum(not i["success"] for i in infos)
            solve = [i["solve_time"] for i in infos if i["success"]]
            rows.append({"policy": label, "successes": res.successes(), "episodes": res.n,
                         "lifts": res.successes(1),
                         "thesis": THESIS.get(label.split("-seed")[0]) if stage == 1 else None,
                         "max_grip_force_N": res.summary()["max_grip_force_N"],
                         "max_joint_excess_rad": res.summary()["max_joint_excess_rad"],
                         "unsound": res.summary()["unsound"],
                         "mean_total_cost": float(np.mean([e.total_cost for e in res.episodes])),
                         "failed_solves": failed, "solves": len(infos),
                         "median_solve_ms": float(np.median(solve) * 1e3) if solve else None,
                         "model": path and os.path.relpath(path, ROOT)})
            results[label] = res
            print(f"   {label}: {res.successes()}/{res.n}" + (f", {failed} failed solves of {len(infos)}, median "
                  f"solve {rows[-1]['median_solve_ms']:.3f} ms" if path else ""), flush=True)
    (out / "table5_1.json").write_text(json.dumps({"dataset": dataset, "cost": os.path.relpath(args.cost, ROOT),
                                                   "conditions": args.conditions, "rows": rows}, indent=1))
    best = max((r for r in rows if r["model"]), key=lambda r: r["successes"])["policy"]
    plot_cost_trajectories({"open-loop baseline": results["open-loop"], f"AIS-MPC ({best})": results[best]},
                           out / "cost_over_time.png", f"demonstration cost over time, {args.conditions} conditions")
    print("\n| policy | successes | lifts | worst force | worst joint excess | unsound runs | thesis |\n"
          "|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['policy']} | {r['successes']} / {r['episodes']} | {r['lifts']} | {r['max_grip_force_N']:.0f} N | "
              f"{r['max_joint_excess_rad']:.3f} rad | {r['unsound']} | {r['thesis'] or '-'} |")
    print(f"wrote {out}/table5_1.json and cost_over_time.png")


if __name__ == "__main__":
    main()
