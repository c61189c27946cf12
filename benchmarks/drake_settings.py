"""Drake's engine settings, the thesis's own among them: stage 1 from nominal on one core, per setting.

Rows: the backend's default (the SAP solver, lagged friction approximation, 1 ms), SAP's own approximation,
the thesis's 0.5 ms, 2.5 ms (the next step that divides the 5 ms update), and the thesis's settings (0.5 ms,
the TAMSI solver of its era, penetration allowance 0.1 mm). Per row: the stage-1
verdict, the failure if any, sim and wall time. Writes benchmarks/results/drake_settings.json.
    python benchmarks/drake_settings.py
"""
from __future__ import annotations

import json
import os
import time
from importlib.metadata import version
from pathlib import Path

import lacectl
from lacectl import SceneConfig

ROWS = {
    "default: lagged, 1 ms": {},
    "SAP's own approximation, 1 ms": {"discrete_contact_approximation": "sap"},
    "lagged, 0.5 ms (the thesis's step)": {"timestep": 0.0005},
    "lagged, 2.5 ms": {"timestep": 0.0025},
    "thesis: TAMSI, 0.5 ms, penetration allowance 0.1 mm": {"timestep": 0.0005,
                                                           "discrete_contact_approximation": "tamsi",
                                                           "penetration_allowance": 0.0001},
}


def run(settings: dict) -> dict:
    t = time.perf_counter()
    try:
        with lacectl.make_system("drake", SceneConfig(backend={"drake": settings})) as system:
            build = time.perf_counter() - t
            traj = lacectl.run_demonstration(system, "drake-open-loop", stage=1)
    except Exception as e:         # a setting the engine refuses outright is a result too
        return {"settings": settings, "error": f"{type(e).__name__}: {str(e).splitlines()[0]}"}
    sim, wall = sum(traj.sim_time), sum(traj.wall_time)
    return {"settings": settings, "build_s": build, "success": traj.success.get(1, False), "failure": traj.failure,
            "sim_s": sim, "wall_s": wall, "real_time_factor": sim / wall if wall else 0.0,
            "max_grip_force": max(traj.max_grip_force, default=0.0),
            "max_joint_excess": max(traj.max_joint_excess, default=0.0)}


def main():
    if hasattr(os, "sched_setaffinity"):
        # one core (the last: sim_rate.py takes the first)
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[-1]})
    out = {}
    for name, settings in ROWS.items():
        out[name] = row = run(settings)
        print(f"{name}: " + (row["error"] if "error" in row else
              f"stage 1 {'lifts both laces' if row['success'] else 'fails: ' + row['failure']}, "
              f"{row['sim_s']:.1f} s simulated in {row['wall_s']:.1f} s ({row['real_time_factor']:.2f}x real time)"),
              flush=True)
    path = Path(__file__).parent / "results" / "drake_settings.json"
    path.write_text(json.dumps({"drake": version("drake"), "rows": out}, indent=1) + "\n")
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
