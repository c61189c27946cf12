"""Stage-1 success of the open-loop demonstration on a condition set (default: the benchmark's 100).

Serial, one system built once. Prints the count and writes
benchmarks/results/stage1_<demonstration>_<set>.json with per-condition results.
Usage: python benchmarks/stage1_benchmark.py [--conditions benchmark] [--demonstration NAME]
"""
import argparse
import collections
import json
import time
from pathlib import Path

import lacectl
from lacectl.demonstration import Demonstration

ap = argparse.ArgumentParser()
ap.add_argument("--conditions", default="benchmark")
ap.add_argument("--demonstration", default="pybullet-open-loop")
ap.add_argument("--backend", default="pybullet")
args = ap.parse_args()

demo = Demonstration.load(args.demonstration)
conds = lacectl.load_condition_set(args.conditions)
system = lacectl.make_system(args.backend)
rows, t0 = [], time.perf_counter()
for k, ic in enumerate(conds):
    t = time.perf_counter()
    traj = lacectl.run_demonstration(system, demo, ic, stage=1)
    rows.append({"condition": k, "success": traj.success[1], "failure": traj.failure,
                 "sim_time": sum(traj.sim_time), "wall_time": time.perf_counter() - t})
    done = sum(r["success"] for r in rows)
    print(f"\r{k + 1}/{len(conds)} episodes, {done} successes", end="", flush=True)
wall = time.perf_counter() - t0
n_ok = sum(r["success"] for r in rows)
reasons = collections.Counter(r["failure"].split(":")[1].strip() if r["failure"] else "success" for r in rows)
print(f"\n{args.demonstration} stage 1 on {args.conditions}: {n_ok}/{len(rows)} successes, "
      f"{wall:.0f} s wall ({wall / len(rows):.2f} s per episode)")
for why, n in reasons.most_common():
    print(f"  {n:3d}  {why}")
out = Path(__file__).parent / "results" / f"stage1_{args.demonstration}_{Path(args.conditions).stem}.json"
out.parent.mkdir(exist_ok=True)
out.write_text(json.dumps({"demonstration": args.demonstration, "conditions": args.conditions,
                           "backend": args.backend, "successes": n_ok, "episodes": len(rows),
                           "wall_time_s": wall, "failure_reasons": dict(reasons), "episodes_detail": rows},
                          indent=1))
print(f"wrote {out}")
