"""MuJoCo's solver settings judged on the benchmark set (issue 28, item 2): what each buys in speed, and what it moves.

`mj_step` is about 85 % of a MuJoCo control update now (results.md, the profile); of a step, MuJoCo's own timers
put the constraint solve at about 42 %, collision at 16 %. Each setting here changes one solver lever from the
scene as shipped (Newton, pyramidal cones, tolerance 1e-8, a dense Jacobian) and is judged as the issue asks:
- its speed: the nominal full open-loop demonstration on one core, best of 3, the settings interleaved round by
  round in one process (with the host load and MuJoCo's yardstick beside it);
- its outcomes: the closed-loop demonstration's full tie on the 100 benchmark conditions (tuning set), each
  condition whose verdict moves against the default listed, and the runs past 0.05 rad or 100 N.
Results in benchmarks/results/mujoco_solver/ (<setting>-tie.json cached: rerun to continue; summary.json,
table.md). Usage: python benchmarks/mujoco_solver.py [--settings default tolerance-1e-6 ...] [--workers 2]
"""
import argparse
import json
import os
import time
from pathlib import Path

import mujoco

import lacectl
from lacectl.controllers.demonstration import Demonstration
from lacectl.run.evaluation import Results, evaluate
from lacectl.run.executors import ProcessExecutor
from mujoco_limits import scene_for
from yardstick import host_load, mujoco_yardstick

OUT = Path(__file__).parent / "results" / "mujoco_solver"
SETTINGS = {"default": {}, "tolerance-1e-6": {"tolerance": 1e-6}, "tolerance-1e-4": {"tolerance": 1e-4},
            "elliptic": {"cone": "elliptic"}, "CG": {"solver": "CG"}}


def speed(names, rounds=3) -> dict:
    """Best wall time of the nominal full open-loop demonstration per setting, one core, interleaved."""
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})
    demo = Demonstration.load("mujoco-open-loop")
    systems = {n: lacectl.make_system("mujoco", scene_for(SETTINGS[n])) for n in names}
    best = {n: float("inf") for n in names}
    for _ in range(rounds):
        for n, system in systems.items():
            t = time.perf_counter()
            traj = lacectl.run_demonstration(system, demo, stage="all")
            best[n] = min(best[n], time.perf_counter() - t)
    sim = sum(traj.sim_time)
    for system in systems.values():
        system.close()
    return {n: {"wall_s": w, "x_real_time": sim / w} for n, w in best.items()}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--settings", nargs="+", choices=list(SETTINGS), default=list(SETTINGS))
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    OUT.mkdir(parents=True, exist_ok=True)
    names = ["default"] + [n for n in args.settings if n != "default"]
    ties = {}
    for name in names:
        path = OUT / f"{name}-tie.json"
        if not path.exists():
            with ProcessExecutor(workers=args.workers, backend="mujoco", scene=scene_for(SETTINGS[name])) as pool:
                evaluate("mujoco-closed-loop", "benchmark", stage="all", executor=pool).to_json(path)
        ties[name] = Results.from_json(path)
        print(f"{name}: {ties[name].successes()} / {ties[name].n} full ties", flush=True)
    load = host_load()
    stick = mujoco_yardstick()["real_time_factor"]
    fast = speed(names)
    base = {e.condition: e.success.get(2, False) for e in ties["default"].episodes}
    rows = {}
    for name in names:
        eps = ties[name].episodes
        rows[name] = {"setting": SETTINGS[name], "full_ties": ties[name].successes(), "episodes": len(eps),
                      "unsound": sum(not e.sound for e in eps),
                      "moved": [e.condition for e in eps if e.success.get(2, False) != base[e.condition]],
                      **fast[name], "over_default": fast["default"]["wall_s"] / fast[name]["wall_s"]}
    summary = {"mujoco": mujoco.__version__, "load_before": load, "load_after": host_load(),
               "yardstick_x_real_time": stick, "settings": rows}
    (OUT / "summary.json").write_text(json.dumps(summary, indent=1))
    lines = [f"MuJoCo {mujoco.__version__}, the closed-loop full tie on the 100 benchmark conditions (tuning set) and "
             f"the nominal full open-loop demonstration on one core (best of 3, interleaved); host load {load} "
             f"before, {summary['load_after']} after; yardstick {stick:.1f}x.", "",
             "| setting | full ties | unsound runs | verdicts moved against the default | full demonstration, "
             "x real time | speed over the default |", "|---|---|---|---|---|---|"]
    for name, r in rows.items():
        moved = ", ".join(c.replace("benchmark-", "") for c in r["moved"]) or "none"
        lines.append(f"| {name} {json.dumps(r['setting'])} | {r['full_ties']} / {r['episodes']} | {r['unsound']} | "
                     f"{len(r['moved'])} ({moved}) | {r['x_real_time']:.1f}x | {r['over_default']:.2f}x |")
    (OUT / "table.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
