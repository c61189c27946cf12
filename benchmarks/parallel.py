"""Wall time of N stage-1 episodes on 1 and 2 workers, process pool and Ray, in one run (thesis Table 2.5 analog).

Each configuration's time includes starting its workers and building their
systems (Ray's own start-up, ray.init, is timed apart). Checks that every
configuration returns identical results, then prints the table and writes
benchmarks/results/parallel_<backend>.json.
Usage: python benchmarks/parallel.py [--episodes 100] [--policy open-loop] [--workers 1 2]
"""
import argparse
import json
import platform
import time
from pathlib import Path

from lacectl.run.evaluation import evaluate
from lacectl.run.executors import ProcessExecutor, RayExecutor, default_workers


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--episodes", type=int, default=100)
    ap.add_argument("--policy", default="open-loop")
    ap.add_argument("--backend", default="pybullet")
    ap.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--no-ray", action="store_true")
    args = ap.parse_args()

    rows, outcomes = [], {}
    ray_init = None
    kinds = ["process"] + ([] if args.no_ray else ["ray"])
    for kind in kinds:
        if kind == "ray":
            import ray
            t = time.perf_counter()
            ray.init(num_cpus=max(args.workers), include_dashboard=False, logging_level="ERROR",
                     log_to_driver=False)
            ray_init = time.perf_counter() - t
        for w in args.workers:
            t = time.perf_counter()
            ex = (ProcessExecutor if kind == "process" else RayExecutor)(workers=w, backend=args.backend)
            try:
                res = evaluate(args.policy, args.episodes, stage=1, executor=ex, backend=args.backend)
            finally:
                ex.close()
            wall = time.perf_counter() - t
            outcomes[(kind, w)] = res.outcomes()
            rows.append({"executor": kind, "workers": w, "wall_time_s": round(wall, 2),
                         "episodes_per_s": round(res.n / wall, 3), "successes": res.successes(),
                         "sim_time_s": round(sum(e.sim_time for e in res.episodes), 1)})
            print(f"{kind:8s} {w} workers: {wall:7.1f} s, {res.n / wall:.2f} episodes/s, "
                  f"{res.successes()}/{res.n} successes", flush=True)
    base = {r["executor"]: r["wall_time_s"] for r in rows if r["workers"] == min(args.workers)}
    for r in rows:
        r["speedup_vs_1_worker"] = round(base[r["executor"]] / r["wall_time_s"], 3)
    identical = len({tuple(o) for o in outcomes.values()}) == 1
    by = {(r["executor"], r["workers"]): r["wall_time_s"] for r in rows}
    top = max(args.workers)
    summary = {
        "episodes": args.episodes, "policy": args.policy, "backend": args.backend,
        "machine": f"{platform.processor() or platform.machine()}, {default_workers()} cores",
        "results_identical_across_configurations": identical,
        "ray_init_s": None if ray_init is None else round(ray_init, 2),
        "process_speedup_at_max_workers": round(by[("process", min(args.workers))] / by[("process", top)], 3),
        "ray_over_process_at_max_workers": (None if args.no_ray
                                            else round(by[("ray", top)] / by[("process", top)], 3)),
        "rows": rows,
    }
    print("\n| executor | workers | wall time [s] | episodes/s | speed-up |\n|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['executor']} | {r['workers']} | {r['wall_time_s']:.1f} | {r['episodes_per_s']:.2f} | "
              f"{r['speedup_vs_1_worker']:.2f}x |")
    print(f"\nidentical results in every configuration: {identical}; ray.init took {summary['ray_init_s']} s; "
          f"ray / process at {top} workers: {summary['ray_over_process_at_max_workers']}")
    out = Path(__file__).parent / "results" / f"parallel_{args.backend}.json"
    out.parent.mkdir(exist_ok=True)
    out.write_text(json.dumps(summary, indent=1))
    print(f"wrote {out}")
    if not identical:
        raise SystemExit("results differ between configurations")


if __name__ == "__main__":
    main()
