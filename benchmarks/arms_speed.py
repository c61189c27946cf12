"""What the arms cost in simulation speed (issue 29 item 4): the stage-1 lift of the open-loop demonstration from the
nominal condition with floating grippers and with two iiwa arms (scene.robot.kind: iiwa), alternated on one core,
best of --repeats each, per backend; and of the arms' wall time, the share their differential IK takes.
Prints the figures and writes benchmarks/results/arms/speed.{json,md}.
Usage: python benchmarks/arms_speed.py [--backend mujoco pybullet drake] [--repeats 3]
"""
import argparse
import json
import os
import time
from pathlib import Path

import lacectl
from lacectl.controllers.demonstration import Demonstration
from lacectl.sim.arm_drive import ArmDrive
from lacectl.sim.scene import SceneConfig

from yardstick import host_load

ap = argparse.ArgumentParser()
ap.add_argument("--backend", nargs="+", default=["mujoco", "pybullet", "drake"])
ap.add_argument("--repeats", type=int, default=3)
args = ap.parse_args()
OUT = Path(__file__).parent / "results" / "arms"
if hasattr(os, "sched_setaffinity"):
    os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})   # one core

ik_time = [0.0]
_step_ik = ArmDrive._step_ik


def timed_step_ik(self, points):
    t = time.perf_counter()
    _step_ik(self, points)
    ik_time[0] += time.perf_counter() - t


ArmDrive._step_ik = timed_step_ik


def lift(system, demo) -> dict:
    ik_time[0] = 0.0
    t = time.perf_counter()
    traj = lacectl.run_demonstration(system, demo, stage=1)
    wall = time.perf_counter() - t
    return {"wall_s": wall, "sim_s": sum(traj.sim_time), "real_time_factor": sum(traj.sim_time) / wall,
            "ik_s": ik_time[0], "lifted": bool(traj.success[1])}


record = {"load_before": host_load(), "date": time.strftime("%Y-%m-%d %H:%M"), "backends": {}}
for backend in args.backend:
    demo = Demonstration.load(f"{backend}-open-loop")
    systems = {kind: lacectl.make_system(backend, SceneConfig.from_dict({"robot": kind}))
               for kind in ("floating", "iiwa")}
    runs = {kind: [] for kind in systems}
    for _ in range(args.repeats):           # alternated, so a change in the host's load reaches both
        for kind, system in systems.items():
            runs[kind].append(lift(system, demo))
    best = {kind: min(r, key=lambda x: x["wall_s"]) for kind, r in runs.items()}
    row = {kind: {**b, "walls_s": [round(x["wall_s"], 3) for x in runs[kind]]} for kind, b in best.items()}
    row["arms_cost"] = best["iiwa"]["wall_s"] / best["floating"]["wall_s"]
    row["ik_share"] = best["iiwa"]["ik_s"] / best["iiwa"]["wall_s"]
    record["backends"][backend] = row
    for s in systems.values():
        s.close()
    print(f"{backend}: floating {best['floating']['real_time_factor']:.1f}x real time, arms "
          f"{best['iiwa']['real_time_factor']:.1f}x: the arms cost {row['arms_cost']:.2f}x, their IK "
          f"{100 * row['ik_share']:.0f} % of the arms' wall time", flush=True)
record["load_after"] = host_load()
OUT.mkdir(parents=True, exist_ok=True)
(OUT / "speed.json").write_text(json.dumps(record, indent=1))
lines = [f"The stage-1 lift of each backend's open-loop demonstration from the nominal condition, one core, best of "
         f"{args.repeats} alternated runs (`python benchmarks/arms_speed.py`, {record['date']}; host load "
         f"{record['load_before']} before, {record['load_after']} after).", "",
         "| backend | floating grippers | two iiwa arms | the arms cost | the IK's share of the arms' time |",
         "|---|---|---|---|---|"]
for backend, row in record["backends"].items():
    f, a = row["floating"], row["iiwa"]
    lines.append(f"| {backend} | {f['real_time_factor']:.1f}x real time ({f['wall_s']:.2f} s) | "
                 f"{a['real_time_factor']:.1f}x ({a['wall_s']:.2f} s) | {row['arms_cost']:.1f}x | "
                 f"{100 * row['ik_share']:.0f} % |")
(OUT / "speed.md").write_text("\n".join(lines) + "\n")
print("\n".join(lines))
