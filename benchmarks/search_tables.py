"""Thesis Tables 4.1 and 4.2 at a budget this machine affords, judged on the 100 benchmark conditions.

Table 4.1: open loop, stage 1, n = 1, 4, 8, 16 initial conditions per candidate.
Table 4.2: open and closed loop, baseline against optimized, n = 4.
Every search gets the same episode budget (--episodes) and population; its result
(the CMA mean at the end, clipped to the bounds) is evaluated on the benchmark
set, never on the search's own samples. Resumable: each search checkpoints in
benchmarks/results/search/<name>/ and each judged result is kept; rerun the
script to continue after a kill.
Runs on MuJoCo by default (the search workhorse: about 10x PyBullet's episode rate); --backend pybullet
or drake runs the same tables on another engine (into results/search-<backend>/).
Usage: python benchmarks/search_tables.py [--episodes 400] [--popsize 10] [--workers 2] [--backend mujoco]
"""
import argparse
import json
import time
from pathlib import Path

from lacectl.run.evaluation import evaluate
from lacectl.run.executors import ProcessExecutor
from lacectl.search import CHECKPOINT, CMAPolicySearch, SearchConfig

from judged import policy_file, stamp, still_valid

OUT = Path(__file__).parent / "results" / "search"
THESIS_4_1 = {1: 92, 4: 91, 8: 98, 16: 100}
THESIS_4_2 = {"open-loop": (46, 91), "closed-loop": (90, 99)}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--episodes", type=int, default=400)
    ap.add_argument("--popsize", type=int, default=10)
    ap.add_argument("--sigma0", type=float, default=0.02)
    ap.add_argument("--workers", type=int, default=None)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--backend", default="mujoco")
    args = ap.parse_args()
    global OUT
    if args.backend != "mujoco":
        OUT = OUT.with_name(f"search-{args.backend}")
    OUT.mkdir(parents=True, exist_ok=True)
    runs = [("open-loop", 1), ("open-loop", 4), ("open-loop", 8), ("closed-loop", 4), ("open-loop", 16)]
    summary = {"budget": {"episodes_per_search": args.episodes, "popsize": args.popsize,
                          "sigma0": args.sigma0, "seed": args.seed, "stage": 1,
                          "backend": args.backend, "start": "at rest"}, "runs": {}}
    with ProcessExecutor(workers=args.workers, backend=args.backend) as pool:
        for kind in ("open-loop", "closed-loop"):
            summary["runs"][f"{kind}-baseline"] = judge(kind, kind, pool)
        for kind, n in runs:
            name = f"{kind}-n{n}"
            gens = -(-args.episodes // (args.popsize * n))
            cfg = SearchConfig(sigma0=args.sigma0, popsize=args.popsize, seed=args.seed, generations=gens)
            t = time.perf_counter()
            search = CMAPolicySearch(kind, samples=n, executor=pool, config=cfg, out=OUT / name)
            resume = (OUT / name / CHECKPOINT).exists()
            print(f"== {name}: {gens} generations x {args.popsize} candidates x {n} conditions"
                  f"{' (resuming)' if resume else ''}", flush=True)
            search.run(resume=resume, progress=lambda line: print("  " + line, flush=True))
            h = search.history
            row = judge(name, str(OUT / name / "mean.yaml"), pool)
            row.update({"samples": n, "generations": len(h), "episodes": h[-1].evaluations,
                        "search_wall_s": round(sum(g.generation_s for g in h), 1),
                        "optimizer_share": round(sum(g.optimizer_s for g in h) / sum(g.generation_s for g in h), 6),
                        "final_sigma": h[-1].sigma, "this_session_s": round(time.perf_counter() - t, 1)})
            summary["runs"][name] = row
            write(summary)
    write(summary)
    print_tables(summary)


def judge(name, policy, pool):
    """Benchmark successes of a policy, cached in OUT/<name>-benchmark.json (judged again for another version of
    the policy's file: judged.py)."""
    path = OUT / f"{name}-benchmark.json"
    source = policy_file(policy, pool.backend)
    if not still_valid(path, source):
        res = evaluate(policy, "benchmark", stage=1, executor=pool)
        res.to_json(path)
        stamp(path, source)
    s = json.loads(path.read_text())["summary"]
    print(f"  {name}: {s['successes']}/{s['episodes']} on the benchmark, mean final cost "
          f"{s['mean_final_cost']:.4g}", flush=True)
    return {"benchmark_successes": s["successes"], "benchmark_mean_final_cost": s["mean_final_cost"]}


def write(summary):
    (OUT / "tables.json").write_text(json.dumps(summary, indent=1))


def print_tables(summary):
    r = summary["runs"]
    print("\nTable 4.1 analog (open loop, stage 1, successes on the 100 benchmark conditions)")
    print("| n per candidate | generations | episodes | successes | thesis (1000 iterations) |\n|---|---|---|---|---|")
    for n in (1, 4, 8, 16):
        x = r.get(f"open-loop-n{n}")
        if x:
            print(f"| {n} | {x['generations']} | {x['episodes']} | {x['benchmark_successes']} | {THESIS_4_1[n]} |")
    print("\nTable 4.2 analog (n = 4)\n| parameterization | baseline | optimized | thesis |\n|---|---|---|---|")
    for kind in ("open-loop", "closed-loop"):
        b, o = r.get(f"{kind}-baseline"), r.get(f"{kind}-n4")
        if b and o:
            print(f"| {kind} | {b['benchmark_successes']} | {o['benchmark_successes']} | "
                  f"{THESIS_4_2[kind][0]} -> {THESIS_4_2[kind][1]} |")


if __name__ == "__main__":
    main()
