"""A stage-2 search generation from branch points against the same generation from reset (issue 26 item 2).

One CMA-ES generation over stage 2's moves alone (the lift kept as the demonstration has it): --popsize
candidates x --samples conditions, on --workers worker processes. From reset, every episode runs the lift
again; from branch points, each condition's lift runs once and every candidate continues from its saved state.
The two are timed interleaved (--rounds times each, best kept), in one process pool, and their fitnesses
compared (bitwise the same on MuJoCo). Prints the figures with the host's load and writes
benchmarks/results/branch_points_<backend>_<policy>.json.
Usage: python benchmarks/branch_points.py [--backend mujoco] [--policy closed-loop] [--popsize 10]
       [--samples 4] [--workers 2] [--rounds 3]
"""
import argparse
import json
import os
import platform
import time
from pathlib import Path

import numpy as np

from lacectl.run.executors import ProcessExecutor
from lacectl.search import CMAPolicySearch, SearchConfig

OUT = Path(__file__).parent / "results"


def generation(pool, args, branch_points):
    search = CMAPolicySearch(args.policy, stage=2, only_stage=True, branch_points=branch_points,
                             samples=args.samples, executor=pool, failure_penalty=1.0,
                             config=SearchConfig(popsize=args.popsize, generations=1, seed=args.seed))
    t = time.perf_counter()
    search.run(progress=None)
    g = search.history[0]
    return time.perf_counter() - t, g, search.checkpoint.told[0]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--backend", default="mujoco")
    ap.add_argument("--policy", default="closed-loop")
    ap.add_argument("--popsize", type=int, default=10)
    ap.add_argument("--samples", type=int, default=4)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    load = os.getloadavg()
    times = {"from reset": [], "from branch points": []}
    fitness, record = {}, {}
    with ProcessExecutor(workers=args.workers, backend=args.backend) as pool:
        generation(pool, args, True)          # warm up: workers started, rest shapes found
        for r in range(args.rounds):
            for name, bp in (("from reset", False), ("from branch points", True)):
                wall, g, f = generation(pool, args, bp)
                times[name].append(wall)
                fitness[name], record[name] = f, g
                print(f"round {r}: {name}: {wall:.1f} s, {g.evaluations / wall:.2f} episodes/s, "
                      f"{g.skipped} conditions' lift failed", flush=True)
    episodes = args.popsize * args.samples
    best = {k: min(v) for k, v in times.items()}
    same = bool(np.array_equal(fitness["from reset"], fitness["from branch points"]))
    gap = float(np.abs(fitness["from reset"] - fitness["from branch points"]).max())
    result = {
        "backend": args.backend, "policy": args.policy, "popsize": args.popsize, "samples": args.samples,
        "workers": args.workers, "rounds": args.rounds, "episodes_per_generation": episodes,
        "load_before": [round(x, 2) for x in load], "load_after": [round(x, 2) for x in os.getloadavg()],
        "host": platform.node(),
        "wall_s": {k: [round(x, 2) for x in v] for k, v in times.items()},
        "best_wall_s": {k: round(v, 2) for k, v in best.items()},
        "episodes_per_s": {k: round(episodes / v, 3) for k, v in best.items()},
        "speed_up": round(best["from reset"] / best["from branch points"], 3),
        "same_fitness": same, "largest_fitness_gap": gap,
        "skipped_conditions": record["from branch points"].skipped,
        "optimizer_share": {k: round(g.optimizer_s / g.generation_s, 6) for k, g in record.items()}}
    name = f"branch_points_{args.backend}_{args.policy}.json"
    (OUT / name).write_text(json.dumps(result, indent=1))
    print(f"\n{args.backend}, {args.policy}, stage 2 alone, {args.popsize} x {args.samples} episodes a generation, "
          f"{args.workers} workers, best of {args.rounds} (load {load[0]:.2f} before, {os.getloadavg()[0]:.2f} after)")
    print("| from | wall time | episodes/s |\n|---|---|---|")
    for k in times:
        print(f"| {k} | {best[k]:.1f} s | {episodes / best[k]:.2f} |")
    agree = "bitwise the same" if same else f"differs by up to {gap:.3g}"
    print(f"speed-up {result['speed_up']:.2f}x; fitness {agree}")
    print(f"wrote {OUT / name}")


if __name__ == "__main__":
    main()
