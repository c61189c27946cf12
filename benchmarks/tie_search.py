"""CMA-ES past the lift (issue 26 items 2, 3, 7): searches of the tie, each judged on the 100 held-out conditions.

Searches, each at the same budget (--generations x --popsize candidates x --samples fresh conditions), seed 0,
the closed-loop demonstration as the start, a failed tie adding --penalty to the fitness:
- stage2-cost: stage 2's moves alone from the lift's branch points, eq. 4.1 (the shipped stage-2 references);
- stage2-throw: the same with the topological throw cost (ThrowCost: linking integral, distance to the shoe);
- whole-cost: every move of the tie at once, from reset, eq. 4.1;
- whole-throw: the same with the throw cost;
- stage2-throw-randomized: stage2-throw with every episode's physics, shoe and camera drawn from the shipped
  'default' randomization (lacectl.task.randomization), for the transfer to other engines (benchmarks/transfer.py);
- stage2-margin-sound: stage2-throw asking a margin of 0.2 past the check (ThrowCost(0.2)), an unsound episode
  (past 100 N or 0.05 rad) counted as failed, plain non-elitist selection and 16 conditions per candidate: the
  remedies for the stall the first two throw searches showed (a 0-fitness elite of generation 0 never beaten).
Each search's final mean (mean.yaml) and the demonstration itself are judged on the held-out set: full ties,
lifts, worst force and joint excess, wall time. Resumable: each search checkpoints in its folder, each judged
result is kept; rerun to continue. Writes benchmarks/results/tie_search_<backend>/ (per search its folder,
<name>-heldout.json, table.md, summary.json); from another --policy than closed-loop, tie_search_<backend>_<policy>/;
in another --scene (a shipped scene's name or a file), with _scene-<its name> added.
Usage: python benchmarks/tie_search.py [--backend mujoco] [--policy closed-loop] [--scene pinch] [--generations 10]
       [--popsize 10] [--samples 4] [--penalty 1] [--workers 2] [--only stage2-cost ...]
"""
import argparse
import json
import os
import time
from pathlib import Path

from lacectl.run.evaluation import Results, evaluate
from lacectl.run.executors import ProcessExecutor
from lacectl.search import CHECKPOINT, CMAPolicySearch, SearchConfig
from lacectl.sim.scene import SceneConfig

from judged import policy_file, stamp, still_valid

SEARCHES = {"stage2-cost": dict(stage=2, only_stage=True, cost="default"),
            "stage2-throw": dict(stage=2, only_stage=True, cost="throw"),
            "whole-cost": dict(stage="all", only_stage=False, cost="default"),
            "whole-throw": dict(stage="all", only_stage=False, cost="throw"),
            "stage2-throw-randomized": dict(stage=2, only_stage=True, cost="throw", randomization="default"),
            "stage2-margin-sound": dict(stage=2, only_stage=True, cost="throw:0.2", require_sound=True,
                                        samples=16, elitist=False)}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--backend", default="mujoco")
    ap.add_argument("--policy", default="closed-loop")
    ap.add_argument("--generations", type=int, default=10)
    ap.add_argument("--popsize", type=int, default=10)
    ap.add_argument("--samples", type=int, default=4)
    ap.add_argument("--sigma0", type=float, default=0.01)
    ap.add_argument("--penalty", type=float, default=1.0)
    ap.add_argument("--workers", type=int, default=None)
    ap.add_argument("--conditions", default="heldout")
    ap.add_argument("--only", nargs="+", choices=sorted(SEARCHES), default=list(SEARCHES))
    ap.add_argument("--scene", default=None, help="a shipped scene (pinch) or a scene file (default: the built-in "
                    "scene); the results go to their own folder")
    args = ap.parse_args()
    name = f"tie_search_{args.backend}" + ("" if args.policy == "closed-loop" else f"_{args.policy}")
    if args.scene:
        name += f"_scene-{Path(args.scene).stem}"
    out = Path(__file__).parent / "results" / name
    out.mkdir(parents=True, exist_ok=True)
    summary_path = out / "summary.json"
    summary = json.loads(summary_path.read_text()) if summary_path.exists() else {"runs": {}}
    summary["budget"] = {k: getattr(args, k) for k in ("backend", "policy", "generations", "popsize", "samples",
                                                       "sigma0", "penalty", "conditions", "scene")}
    scene = SceneConfig.load(args.scene) if args.scene else None
    with ProcessExecutor(workers=args.workers, backend=args.backend, scene=scene) as pool:
        summary["runs"]["demonstration"] = judge(out, "demonstration", args.policy, pool, args.conditions,
                                                 args.backend)
        for name in args.only:
            folder = out / name
            spec = dict(SEARCHES[name])
            samples, elitist = spec.pop("samples", args.samples), spec.pop("elitist", True)
            cfg = SearchConfig(sigma0=args.sigma0, popsize=args.popsize, generations=args.generations, seed=0,
                               elitist=elitist)
            search = CMAPolicySearch(args.policy, samples=samples, failure_penalty=args.penalty, executor=pool,
                                     config=cfg, out=folder, **spec)
            resume = (folder / CHECKPOINT).exists()
            print(f"== {name}: {search.x0.size} parameters, {args.generations} generations x {args.popsize} x "
                  f"{samples}{' (resuming)' if resume else ''}", flush=True)
            search.run(resume=resume, progress=lambda line: print("  " + line, flush=True))
            h = search.history
            row = judge(out, name, str(folder / "mean.yaml"), pool, args.conditions, args.backend)
            row.update({"parameters": int(search.x0.size), "episodes": h[-1].evaluations,
                        "skipped_conditions": sum(g.skipped for g in h),
                        "search_wall_s": round(sum(g.generation_s for g in h), 1),
                        "optimizer_share": round(sum(g.optimizer_s for g in h) / sum(g.generation_s for g in h), 6)})
            summary["runs"][name] = row
            summary_path.write_text(json.dumps(summary, indent=1))
        for name, r in summary["runs"].items():      # every row's judgement read again, columns added since included
            policy = args.policy if name == "demonstration" else str(out / name / "mean.yaml")
            if (out / f"{name}-{args.conditions}.json").exists():
                r.update(judge(out, name, policy, pool, args.conditions, args.backend))
    summary_path.write_text(json.dumps(summary, indent=1))
    table = render(summary)
    (out / "table.md").write_text(table)
    print(table)


def judge(out, name, policy, pool, conditions, backend):
    """Full ties of a policy on the condition set, cached in <name>-<conditions>.json (judged again for another
    version of the policy's file: judged.py)."""
    path = out / f"{name}-{conditions}.json"
    source = policy_file(policy, backend)
    if not still_valid(path, source):
        t = time.perf_counter()
        res = evaluate(policy, conditions, stage="all", executor=pool)
        res.to_json(path)
        stamp(path, source)
        print(f"  judged {name} on {conditions} in {time.perf_counter() - t:.0f} s (load {os.getloadavg()[0]:.1f})",
              flush=True)
    data = json.loads(path.read_text())
    s, eps = data["summary"], data["episodes"]
    return {"full_ties": s["successes"], "episodes_judged": s["episodes"],
            "lifts": sum(bool(e["success"].get("1")) for e in eps),
            "first_throws": sum(bool(e["success"].get("2")) for e in eps),
            "max_grip_force_N": s["max_grip_force_N"], "max_joint_excess_rad": s["max_joint_excess_rad"],
            "unsound": sum(not e.sound for e in Results.from_json(path).episodes),
            "judge_wall_s": s["wall_time_s"], "failures": s["failures"]}


def render(summary):
    b = summary["budget"]
    scene = f" in the {b['scene']} scene" if b.get("scene") else ""
    lines = [f"CMA-ES past the lift on {b['backend']}{scene}, from the {b['policy']} demonstration; each search "
             f"{b['generations']} generations x {b['popsize']} candidates x {b['samples']} fresh conditions, sigma0 "
             f"{b['sigma0']}, penalty {b['penalty']} per failed tie, seed 0. Judged: the search's final mean, on the "
             f"{b['conditions']} set (100 conditions no search saw). stage2-margin-sound differs as its docstring "
             f"says: 16 conditions per candidate, non-elitist, margin 0.2, unsound episodes failed.", "",
             "Full ties: every stage the policy has (a stage search's mean has the stages up to the one searched, "
             "so beside a demonstration with more stages compare its first throws).", "",
             "| policy | parameters searched | episodes spent | search wall time | full ties | lifts | first throws "
             "| worst force | worst joint excess | unsound runs |", "|---|---|---|---|---|---|---|---|---|---|"]
    for name, r in summary["runs"].items():
        spent = f"{r['episodes']}" + (f" ({r['skipped_conditions']} conditions skipped)" if r.get("skipped_conditions")
                                      else "") if "episodes" in r else "-"
        wall = f"{r['search_wall_s'] / 60:.1f} min" if "search_wall_s" in r else "-"
        lines.append(f"| {name} | {r.get('parameters', '-')} | {spent} | {wall} | {r['full_ties']} / "
                     f"{r['episodes_judged']} | {r['lifts']} | {r['first_throws']} | {r['max_grip_force_N']:.0f} N | "
                     f"{r['max_joint_excess_rad']:.3f} rad | {r.get('unsound', '-')} |")
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    main()
