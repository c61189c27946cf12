"""How long `knot_invariants` takes a call, on the 55-point whole lace of the hand-built first throw and on the
same lace resampled to about 200 points: best of three runs of 50 calls each, the host's load beside them.
Writes benchmarks/results/knot_speed.json. Usage: python benchmarks/knot_speed.py
"""
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

from lacectl.task import knots as K

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))   # the hand-built curves live there
import knot_curves as kc  # noqa: E402

OUT = Path(__file__).resolve().parent / "results" / "knot_speed.json"
CALLS, REPEATS = 50, 3


def per_call(curve) -> float:
    """Best of REPEATS runs of CALLS calls (different projection seeds), seconds a call."""
    K.knot_invariants(curve)
    best = np.inf
    for _ in range(REPEATS):
        t0 = time.perf_counter()
        for s in range(CALLS):
            K.knot_invariants(curve, seed=s)
        best = min(best, (time.perf_counter() - t0) / CALLS)
    return best


def main():
    left, right = kc.two_laces(1.0)
    lace = K.whole_lace(left, right)
    length = np.linalg.norm(np.diff(lace, axis=0), axis=1).sum()
    fine = K.resample(lace, length / 199)
    load = os.getloadavg()[0]
    result = {"load_1min": round(load, 2), "calls": CALLS, "repeats": REPEATS,
              "ms_per_call": {str(len(c)): round(per_call(c) * 1e3, 3) for c in (lace, fine)}}
    print("knot_invariants per call: " + ", ".join(f"{n} points {t:.2f} ms" for n, t in result["ms_per_call"].items())
          + f" (best of {REPEATS} x {CALLS} calls; host load {load:.2f} before)")
    OUT.write_text(json.dumps(result, indent=1) + "\n")
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
