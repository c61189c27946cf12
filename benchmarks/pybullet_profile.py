"""Where a PyBullet step's time goes, on one core, during the full 12-move demonstration.

Two runs of the open-loop demonstration at the default scene:
- Bullet's own profiler (STATE_LOGGING_PROFILE_TIMINGS) over a window of the run
  (by default 12 to 14 s of sim time, with about the run's mean number of contacts):
  time per step in collision detection, constraint setup, solver iterations and the
  multibody integration, and what is left to Python;
- Bullet's solver analytics over the whole run: the iterations each island used and
  the squared residual it left, which says whether the solver converged.
Prints the figures and writes benchmarks/results/pybullet_profile.json.
Usage: python benchmarks/pybullet_profile.py [--window 12 14]
"""
import argparse
import collections
import json
import os
import tempfile
import time
from pathlib import Path

import numpy as np
import pybullet as pb

import lacectl
from lacectl.controllers.demonstration import Demonstration

# Bullet's profile zones (their names carry a call counter, stripped), the coarse phases first
PHASES = [("collision detection", "performDiscreteCollisionDetection"),
          ("  AABB update", "updateAabbs"),
          ("  narrow phase", "dispatchAllCollisionPairs"),
          ("constraint setup", "solveGroupCacheFriendlySetup"),
          ("  contact and friction rows", "setupMultiBodyContactConstraint"),
          ("solver iterations", "solveGroupCacheFriendlyIterations"),
          ("multibody velocities", "btMultiBody stepVelocities"),
          ("multibody positions", "btMultiBody stepPositions")]

ap = argparse.ArgumentParser()
ap.add_argument("--window", nargs=2, type=float, default=[12.0, 14.0], metavar=("START", "END"))
args = ap.parse_args()
if hasattr(os, "sched_setaffinity"):
    os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})   # one core


def zone_totals(path):
    """Inclusive microseconds and call counts per zone of a Bullet profile trace."""
    total, calls, open_at = collections.Counter(), collections.Counter(), {}
    with open(path) as f:
        for line in f:
            if not line.startswith('{"cat"'):
                continue
            e = json.loads(line.rstrip().rstrip(","))
            if e["ph"] == "B":
                open_at[e["name"]] = e["ts"]
            elif e["ph"] == "E" and e["name"] in open_at:
                name = e["name"].rstrip("0123456789")
                total[name] += e["ts"] - open_at.pop(e["name"])
                calls[name] += 1
    return total, calls


def profile_window(system, demo, start, end):
    cid = system.client._client
    trace = Path(tempfile.mkdtemp()) / "timings.json"
    state = {"log": None, "contacts": [], "wall": [], "sim": []}

    def callback(s):
        t = s.sim_time()
        if state["log"] is None and start <= t < end:
            state["log"] = pb.startStateLogging(pb.STATE_LOGGING_PROFILE_TIMINGS, str(trace), physicsClientId=cid)
        if isinstance(state["log"], int) and state["log"] >= 0:
            state["contacts"].append(s.contacts())
            state["wall"].append(time.perf_counter())
            state["sim"].append(t)
            if t >= end:
                pb.stopStateLogging(state["log"], physicsClientId=cid)
                state["log"] = -1

    lacectl.run_demonstration(system, demo, stage="all", callback=callback)
    files = list(trace.parent.glob("timings.json*"))   # Bullet appends the thread number
    total, calls = zone_totals(files[0])
    for f in files:
        f.unlink()
    steps = calls["internalSingleStepSimulation"]
    wall_per_step = 1e6 * (state["wall"][-1] - state["wall"][0]) / steps
    per_step = {label: total[zone] / steps for label, zone in PHASES}
    per_step["whole step (stepSimulation)"] = total["internalSingleStepSimulation"] / steps
    # the rest of the wall time, which here also pays for the profiler's own logging
    per_step["Python, the API, the profiler"] = wall_per_step - per_step["whole step (stepSimulation)"]
    return {"window_s": [start, end], "steps": steps, "mean_contacts": float(np.mean(state["contacts"])),
            "wall_us_per_step_profiled": wall_per_step, "us_per_step": per_step,
            "contact_rows_per_step": calls["setupMultiBodyContactConstraint"] / steps,
            "islands_per_step": calls["solveGroup"] / steps,
            "iterations_per_island": calls["solveSingleIteration"] / max(calls["solveGroup"], 1)}


def solver_analytics(system, demo):
    """Bullet reports per island the iterations used and the residual left, as stepSimulation's
    return value, which the backend discards: read it by wrapping the call for this run only."""
    cid = system.client._client
    pb.setPhysicsEngineParameter(reportSolverAnalytics=1, physicsClientId=cid)
    islands, step = [], pb.stepSimulation

    def recording_step(*a, **k):
        out = step(*a, **k)
        islands.extend(out or ())
        return out
    pb.stepSimulation = recording_step
    try:
        lacectl.run_demonstration(system, demo, stage="all")
    finally:
        pb.stepSimulation = step
        pb.setPhysicsEngineParameter(reportSolverAnalytics=0, physicsClientId=cid)
    its = np.array([i["numIterationsUsed"] for i in islands])
    res = np.array([i["remainingResidual"] for i in islands])
    limit = system.engine.numSolverIterations
    return {"islands": len(islands), "iteration_limit": limit,
            "share_at_iteration_limit": float(np.mean(its >= limit)),
            "iterations_mean": float(its.mean()),
            "residual_at_limit_percentiles": {str(p): float(np.percentile(res[its >= limit], p)) for p in (10, 50, 90)}}


def main():
    demo = Demonstration.load("pybullet-open-loop")
    with lacectl.make_system("pybullet") as system:
        timed = lacectl.run_demonstration(system, demo, stage="all")
        out = {"full_demo_real_time_factor": sum(timed.sim_time) / sum(timed.wall_time),
               "profile": profile_window(system, demo, *args.window),
               "solver": solver_analytics(system, demo)}
    p, s = out["profile"], out["solver"]
    print(f"full demo {out['full_demo_real_time_factor']:.2f}x real time (unprofiled run)")
    print(f"profiled window {p['window_s'][0]:g} to {p['window_s'][1]:g} s: {p['steps']} steps, "
          f"{p['mean_contacts']:.1f} contacts, {p['contact_rows_per_step']:.0f} contact and friction rows a step, "
          f"{p['islands_per_step']:.1f} islands, {p['iterations_per_island']:.0f} iterations an island")
    whole = p["wall_us_per_step_profiled"]
    for label, us in p["us_per_step"].items():
        print(f"  {label:30s} {us:7.1f} us a step ({100 * us / whole:4.1f} %)")
    print(f"solver over the full demo: {100 * s['share_at_iteration_limit']:.0f} % of {s['islands']} islands stopped "
          f"at the {s['iteration_limit']}-iteration limit; their squared residual, 10/50/90 %: "
          + ", ".join(f"{v:.2g}" for v in s["residual_at_limit_percentiles"].values()))
    path = Path(__file__).parent / "results" / "pybullet_profile.json"
    path.write_text(json.dumps(out, indent=1))
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
