"""The search workload: a CMA-ES generation's episodes per second on 2 workers, and where its wall time goes.

CMA-ES over the open-loop demonstration's stage 1 (popsize 10, 4 conditions a generation: 40 episodes each, every
one from reset), on worker processes started once before the first generation. Per generation: its wall time, the
episodes per second, the time in CMA-ES itself (ask, tell, checkpoint), and how much of the workers' time went to
episodes (the sum of the episodes' own wall times over workers x generation time); the rest is dispatch, idle
workers waiting for the generation's last episode, and the optimizer. Prints a table and writes
benchmarks/results/search_rate.json.
Usage: python benchmarks/search_rate.py [--backend mujoco] [--generations 3] [--workers 2]
"""
import argparse
import json
import tempfile
from pathlib import Path

import lacectl.search as search
from lacectl.run.executors import make_executor
from lacectl.search import CMAPolicySearch, SearchConfig

from yardstick import host_load, yardstick

ap = argparse.ArgumentParser()
ap.add_argument("--backend", default="mujoco")
ap.add_argument("--generations", type=int, default=3)
ap.add_argument("--workers", type=int, default=2)
args = ap.parse_args()

episode_walls = []
run_jobs = search.run_jobs


def timed_run_jobs(*a, **kw):
    """The real run_jobs; keeps its episodes' own wall times."""
    results = run_jobs(*a, **kw)
    episode_walls.append(sum(r.wall_time for r in results))
    return results


def main():
    search.run_jobs = timed_run_jobs
    load_before = host_load()
    stick = yardstick(args.backend)
    with make_executor("process", args.workers, args.backend) as ex, tempfile.TemporaryDirectory() as tmp:
        s = CMAPolicySearch("open-loop", stage=1, samples=4, executor=ex, backend=args.backend,
                            config=SearchConfig(popsize=10, generations=args.generations, seed=0), out=Path(tmp) / "s")
        s.run(progress=print)
    rows = []
    for g, walls in zip(s.history, episode_walls):
        rows.append({"generation": g.generation, "wall_s": g.generation_s, "episodes_per_s": g.evals_per_s,
                     "optimizer_s": g.optimizer_s, "episode_share": walls / (args.workers * g.generation_s)})
    print(f"\n{args.backend}, {args.workers} workers, 40 stage-1 episodes a generation from reset; host load "
          f"{load_before} before, {host_load()} after; yardstick {stick['real_time_factor']:.2f}x ({stick['what']})\n")
    print("| generation | wall | episodes/s | in CMA-ES | workers' time in episodes |\n|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['generation']} | {r['wall_s']:.1f} s | {r['episodes_per_s']:.2f} | "
              f"{1000 * r['optimizer_s']:.0f} ms ({100 * r['optimizer_s'] / r['wall_s']:.2f} %) | "
              f"{100 * r['episode_share']:.1f} % |")
    out = Path(__file__).parent / "results" / "search_rate.json"
    out.write_text(json.dumps({"backend": args.backend, "workers": args.workers, "load_before": load_before,
                               "load_after": host_load(), "yardstick": stick, "generations": rows}, indent=1))
    print(f"wrote {out}")

if __name__ == "__main__":      # the workers import this module: only the parent runs it
    main()
