"""Where a control update's wall time goes, per backend, all backends in the same run (one core, best of three).

The full open-loop demonstration and its 1 s hold (reset included), with timers on the system's methods: the
engine's step (PyBullet's stepSimulation, MuJoCo's mj_step, Drake's AdvanceTo), contact and force reads, the
gripper controller (the spatial PID or the engine's servo targets), the setpoint interpolation, the divergence,
settle and limit checks, observation building, and everything else (the control flow, the policy, reset, the
knot check). A timer counts its method's own time, not that of timed methods it calls; each adds about a
microsecond, which lands in "everything else". MuJoCo's Python share is also read without timers, from its own
step timer, and mj_step is split by MuJoCo's own timers (constraint solver, collision, ...). Beside every rate:
the ratio to a fixed pure-engine loop of the same engine measured in the same run (yardstick.py), so that figures
from different days compare. Prints the tables and writes
benchmarks/results/sim_profile.json and sim_profile.md.
Usage: python benchmarks/sim_profile.py [--backend drake mujoco pybullet] [--repeats 3]
"""
import argparse
import json
import os
import time
from collections import defaultdict
from pathlib import Path

import lacectl
from lacectl.controllers.demonstration import Demonstration
from lacectl.sim.gripper_control import SetpointGenerator

from yardstick import host_load, yardstick

ap = argparse.ArgumentParser()
ap.add_argument("--backend", nargs="+", default=sorted(lacectl.available_backends()))
ap.add_argument("--repeats", type=int, default=3)
args = ap.parse_args()
if hasattr(os, "sched_setaffinity"):
    os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})   # one core

ROWS = ["engine step", "contact and force reads", "gripper controller", "setpoint interpolation",
        "divergence, settle and limit checks", "observation building", "everything else"]
# per row, the system's methods timed for it (those a backend lacks are skipped)
METHODS = {"contact and force reads": ["contacts", "gripper_lace_forces", "gripper_lace_contacts", "penetration",
                                       "_take_peaks"],
           "gripper controller": ["apply_setpoints", "_apply_pid", "_controls"],
           "divergence, settle and limit checks": ["divergence_screen", "divergence", "lace_defect", "joint_excess",
                                                   "settled", "gripper_speeds_squared", "_first_to_judge"],
           "observation building": ["observe"]}


# MuJoCo's own timers that split mj_step (their durations, as a share of mjTIMER_STEP's)
MUJOCO_STAGES = {"constraint solver": "mjTIMER_CONSTRAINT", "collision": "mjTIMER_POS_COLLISION",
                 "kinematics": "mjTIMER_POS_KINEMATICS", "inertia": "mjTIMER_POS_INERTIA",
                 "constraint assembly": "mjTIMER_POS_MAKE", "velocity": "mjTIMER_VELOCITY",
                 "actuation": "mjTIMER_ACTUATION", "integration": "mjTIMER_ADVANCE"}


class Timers:
    """Self time per row: a timed call's time less that of the timed calls inside it."""

    def __init__(self):
        self.total, self.stack = defaultdict(float), []

    def wrap(self, row, fn):
        def timed(*a, **kw):
            self.stack.append(0.0)
            t = time.perf_counter()
            try:
                return fn(*a, **kw)
            finally:
                elapsed = time.perf_counter() - t
                inner = self.stack.pop()
                self.total[row] += elapsed - inner
                if self.stack:
                    self.stack[-1] += elapsed
        return timed


def instrument(system, timers):
    """Timers on the system's methods and the engine's step; returns what undoes the module-level ones."""
    undo = []

    def patch(owner, name, row):
        original = getattr(owner, name)
        setattr(owner, name, timers.wrap(row, original))
        undo.append((owner, name, original))

    for row, names in METHODS.items():
        for name in names:
            if hasattr(system, name):
                setattr(system, name, timers.wrap(row, getattr(system, name)))
    patch(SetpointGenerator, "update", "setpoint interpolation")
    backend = system.info.backend
    if backend == "pybullet":
        import pybullet
        patch(pybullet, "stepSimulation", "engine step")
        system.advance = timers.wrap("gripper controller", system.advance)   # the PID, every physics step
    elif backend == "mujoco":
        import mujoco
        patch(mujoco, "mj_step", "engine step")
    else:
        system.advance = timers.wrap("engine step", system.advance)          # AdvanceTo; the PID is _apply_pid
    return undo


def profile(backend):
    demo = Demonstration.load(f"{backend}-open-loop")
    system = lacectl.make_system(backend)
    lacectl.run_demonstration(system, demo, stage="all")       # warm: the rest shape is found once per process
    best = None
    for _ in range(args.repeats):
        timers = Timers()
        undo = instrument(system, timers)
        t = time.perf_counter()
        traj = lacectl.run_demonstration(system, demo, stage="all")
        wall = time.perf_counter() - t
        for owner, name, original in undo:
            setattr(owner, name, original)
        for names in METHODS.values():
            for name in names:
                system.__dict__.pop(name, None)
        system.__dict__.pop("advance", None)
        if best is None or wall < best["wall_s"]:
            sim = sum(traj.sim_time) + system.scene.sim.settle_time
            updates = sim / system.scene.controller.update_period
            rows = {r: timers.total[r] for r in ROWS[:-1]}
            rows["everything else"] = wall - sum(rows.values())
            best = {"wall_s": wall, "sim_s": sim, "updates": updates, "real_time_factor": sim / wall,
                    "us_per_update": {r: 1e6 * v / updates for r, v in rows.items()},
                    "share": {r: v / wall for r, v in rows.items()}, "success": traj.success}
    if backend == "mujoco":      # without timers: MuJoCo's own step timer against the wall clock
        import mujoco
        shares = []
        for _ in range(args.repeats):
            for i in range(mujoco.mjtTimer.mjNTIMER):
                system.data.timer[i].duration = 0.0
            t = time.perf_counter()
            lacectl.run_demonstration(system, demo, stage="all")
            wall = time.perf_counter() - t
            step = system.data.timer[mujoco.mjtTimer.mjTIMER_STEP].duration
            inside = {name: system.data.timer[getattr(mujoco.mjtTimer, key)].duration / step
                      for name, key in MUJOCO_STAGES.items()}
            shares.append((wall, 1 - step / wall, inside))
        wall, python, inside = min(shares, key=lambda x: x[0])
        inside["the rest of mj_step"] = 1 - sum(inside.values())
        best["untimed"] = {"wall_s": wall, "python_share": python, "mj_step_stages": inside}
    best["version"], best["timestep"] = system.info.version, system.info.timestep
    system.close()
    return best


results = {"load_before": host_load(), "backends": {}}
for b in args.backend:
    stick = yardstick(b, args.repeats)
    r = profile(b)
    r["yardstick"] = stick
    r["rate_over_yardstick"] = r["real_time_factor"] / stick["real_time_factor"]
    results["backends"][b] = r
    print(f"{b} {r['version']}, {r['timestep']} s step: {r['real_time_factor']:.2f}x real time "
          f"({r['rate_over_yardstick']:.3f} of its yardstick, {stick['real_time_factor']:.1f}x: {stick['what']}); "
          f"{r['success']}", flush=True)
results["load_after"] = host_load()

counts = ", ".join(f"{b}: {r['updates']:.0f} updates" for b, r in results["backends"].items())
lines = [f"Per control update ({counts}), the full open-loop demonstration and its 1 s hold, one core, "
         f"best of {args.repeats}; host load "
         f"{results['load_before']} before, {results['load_after']} after.", "",
         "| | " + " | ".join(results["backends"]) + " |", "|---|" + "---|" * len(results["backends"])]
for row in ROWS:
    lines.append(f"| {row} | " + " | ".join(f"{r['us_per_update'][row]:.1f} us ({100 * r['share'][row]:.0f} %)"
                                             for r in results["backends"].values()) + " |")
lines.append("| **whole update** | " + " | ".join(f"**{1e6 * r['wall_s'] / r['updates']:.1f} us**"
                                                   for r in results["backends"].values()) + " |")
lines.append("| real time factor (over its yardstick) | " + " | ".join(
    f"{r['real_time_factor']:.2f}x ({r['rate_over_yardstick']:.3f})" for r in results["backends"].values()) + " |")
if "mujoco" in results["backends"]:
    u = results["backends"]["mujoco"]["untimed"]
    lines += ["", f"MuJoCo without timers: {u['wall_s']:.2f} s wall, Python (everything but mj_step) "
                  f"{100 * u['python_share']:.1f} % of it. Inside mj_step, by MuJoCo's own timers: "
              + ", ".join(f"{k} {100 * v:.0f} %" for k, v in u["mj_step_stages"].items()) + "."]
table = "\n".join(lines)
print(table)
out = Path(__file__).parent / "results"
(out / "sim_profile.md").write_text(table + "\n")
(out / "sim_profile.json").write_text(json.dumps(results, indent=1, default=str))
print(f"wrote {out / 'sim_profile.json'} and sim_profile.md")
