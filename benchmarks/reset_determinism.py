"""Does a reset system repeat a freshly built one bitwise? (The ShoeSystem contract.)

Runs the open-loop demonstration from the first N benchmark conditions on one
system, reset between episodes, then each again on a system built for it alone,
and compares every observation and the failure reason. Full demonstrations are
the hard case: their final pulls are where a restored PyBullet world used to
end differently. Prints the counts and writes
benchmarks/results/reset_determinism.json.
Usage: python benchmarks/reset_determinism.py [--backend pybullet] [--stage all] [--conditions 12]
"""
import argparse
import json
import time
from pathlib import Path

import numpy as np

import lacectl

ap = argparse.ArgumentParser()
ap.add_argument("--backend", default="pybullet")
ap.add_argument("--stage", default="all", help="1 or all")
ap.add_argument("--conditions", type=int, default=12)
args = ap.parse_args()
stage = 1 if args.stage == "1" else "all"
conditions = lacectl.load_condition_set("benchmark")[: args.conditions]


def episode(system, ic):
    traj = lacectl.run_demonstration(system, "", ic, stage=stage)
    return traj.y, traj.failure


t0 = time.perf_counter()
with lacectl.make_system(args.backend) as system:
    reused = [episode(system, ic) for ic in conditions]
rows = []
for k, (ic, (y_reused, why_reused)) in enumerate(zip(conditions, reused)):
    with lacectl.make_system(args.backend) as fresh:
        y, why = episode(fresh, ic)
    same = y.shape == y_reused.shape and np.array_equal(y, y_reused) and why == why_reused
    n = min(len(y), len(y_reused))
    gap = float(np.abs(y[:n] - y_reused[:n]).max())
    rows.append({"condition": k, "bitwise_equal": bool(same), "max_difference_m": gap, "failure": why})
    print(f"condition {k:3d}: {'bitwise equal' if same else f'differs, up to {gap:.3g} m'}"
          f"{'' if not why else '  (' + why[:60] + ')'}", flush=True)
equal = sum(r["bitwise_equal"] for r in rows)
print(f"{args.backend}, stage {args.stage}: {equal} of {len(rows)} episodes on a reused system are bitwise those "
      f"of fresh systems ({time.perf_counter() - t0:.0f} s)")
out = Path(__file__).parent / "results" / "reset_determinism.json"
old = json.loads(out.read_text()) if out.exists() else {}
old[f"{args.backend}, stage {args.stage}"] = {"equal": equal, "episodes": len(rows), "rows": rows}
out.write_text(json.dumps(old, indent=1))
print(f"wrote {out}")
