"""Simulator speed on one core (thesis section 2.4 analog).

Measures the real-time factor over stage 1 and over the full 12-move
demonstration, the wall time of one stage-1 episode including reset, and the
contacts over time during the full demonstration. Prints the figures and writes
benchmarks/results/sim_rate_<backend>.json and contacts_<backend>.png.
Usage: python benchmarks/sim_rate.py [--backend pybullet] [--episodes 5]
"""
import argparse
import json
import os
import platform
import time
from pathlib import Path

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import lacectl  # noqa: E402
from lacectl.demonstration import Demonstration  # noqa: E402

ap = argparse.ArgumentParser()
ap.add_argument("--backend", default="pybullet")
ap.add_argument("--episodes", type=int, default=5)
args = ap.parse_args()
if hasattr(os, "sched_setaffinity"):
    os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})   # one core

demo = Demonstration.load(f"{args.backend}-open-loop")
t = time.perf_counter()
system = lacectl.make_system(args.backend)
build = time.perf_counter() - t
results = {"backend": args.backend, "machine": platform.processor() or platform.machine(),
           "timestep": system.info.timestep, "build_s": build}


def rtf(stage):
    traj = lacectl.run_demonstration(system, demo, stage=stage)
    sim, wall = sum(traj.sim_time), sum(traj.wall_time)
    return {"sim_s": sim, "wall_s": wall, "real_time_factor": sim / wall, "success": traj.success}


results["stage1"] = rtf(1)
results["full_demo"] = rtf("all")

conds = lacectl.load_condition_set("benchmark")[: args.episodes]
walls = []
for ic in conds:
    t = time.perf_counter()
    lacectl.run_demonstration(system, demo, ic, stage=1)
    walls.append(time.perf_counter() - t)
results["stage1_episode_wall_s"] = {"mean": sum(walls) / len(walls), "max": max(walls), "episodes": len(walls)}

series = []
lacectl.run_demonstration(system, demo, stage="all", callback=lambda s: series.append((s.sim_time(), s.contacts())))
results["contacts"] = {"max": max(c for _, c in series),
                       "mean": sum(c for _, c in series) / len(series)}

out = Path(__file__).parent / "results"
out.mkdir(exist_ok=True)
(out / f"sim_rate_{args.backend}.json").write_text(json.dumps(results, indent=1, default=str))
fig, ax = plt.subplots(figsize=(7, 3))
ax.plot([t for t, _ in series], [c for _, c in series], lw=1)
ax.set(xlabel="sim time [s]", ylabel="contacts", title=f"Contacts during the full demonstration ({args.backend})")
fig.tight_layout()
fig.savefig(out / f"contacts_{args.backend}.png", dpi=120)

print(f"backend {args.backend}, timestep {results['timestep']} s, one core")
print(f"  stage 1:   {results['stage1']['sim_s']:.1f} s sim in {results['stage1']['wall_s']:.2f} s wall "
      f"= {results['stage1']['real_time_factor']:.1f}x real time")
print(f"  full demo: {results['full_demo']['sim_s']:.1f} s sim in {results['full_demo']['wall_s']:.2f} s wall "
      f"= {results['full_demo']['real_time_factor']:.1f}x real time (target >= 3.5x)")
print(f"  one stage-1 episode incl. reset: {results['stage1_episode_wall_s']['mean']:.2f} s mean, "
      f"{results['stage1_episode_wall_s']['max']:.2f} s max over {len(walls)} (target <= 3 s)")
print(f"  contacts over the full demo: max {results['contacts']['max']}, mean {results['contacts']['mean']:.1f}")
print(f"wrote {out / f'sim_rate_{args.backend}.json'} and contacts_{args.backend}.png")
