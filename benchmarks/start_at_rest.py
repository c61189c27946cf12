"""How still the start is, at rest and with the old hanging start, on every backend.

Per backend and start, from the nominal condition: the fastest lace link at t = 0 (over the first 50 ms),
how far the 55 keypoints move in the first 3 s with the grippers holding their start, the fastest link at
t = 30 s, and the build time (with the rest's search); and the same first two over benchmark conditions 0-9
(the largest). Writes benchmarks/results/start_at_rest.json.
Usage: python benchmarks/start_at_rest.py [--backends pybullet mujoco]
"""
import argparse
import json
import time
from pathlib import Path

import numpy as np

import lacectl
from lacectl import SceneConfig

OUT = Path(__file__).resolve().parent / "results" / "start_at_rest.json"


def lace_points(system):
    return np.concatenate([system.lace_links(lace)[0] for lace in ("left", "right")])


def fastest_link(system, window=0.05):
    before = lace_points(system)
    system.hold(window)
    return float(np.linalg.norm(lace_points(system) - before, axis=1).max() / window)


def still(system, ic=None):
    """(fastest link at t = 0, keypoint motion over the first 3 s) from `ic`."""
    system.reset(ic)
    k0 = system.observe().keypoints
    speed = fastest_link(system)
    system.hold(2.95)
    return speed, float(np.linalg.norm(system.observe().keypoints - k0, axis=1).max())


def measure(backend, start):
    scene = SceneConfig.from_dict({"sim": start})
    from lacectl.sim import system as base
    base._REST_CACHE.clear()            # time the rest's search, not the cache
    t0 = time.perf_counter()
    with lacectl.make_system(backend, scene) as s:
        build = time.perf_counter() - t0
        speed0 = fastest_link(s)
        s.reset()
        k0 = s.observe().keypoints
        s.hold(3.0)
        moved = float(np.linalg.norm(s.observe().keypoints - k0, axis=1).max())
        s.hold(27.0)
        speed30 = fastest_link(s)
        perturbed = [still(s, ic) for ic in lacectl.load_condition_set("benchmark")[:10]]
    return {**{f"{k}_s": v for k, v in start.items()}, "build_s": round(build, 3),
            "fastest_link_at_t0_m_per_s": speed0, "keypoint_motion_first_3s_m": moved,
            "fastest_link_at_30s_m_per_s": speed30,
            "benchmark_0_9_fastest_link_at_t0_m_per_s": max(p[0] for p in perturbed),
            "benchmark_0_9_keypoint_motion_first_3s_m": max(p[1] for p in perturbed)}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--backends", nargs="+", default=lacectl.available_backends())
    args = ap.parse_args()
    rows = []
    for backend in args.backends:
        sim = SceneConfig().sim
        for name, start in (("at rest", {"rest_settle_time": sim.rest_settle_time, "settle_time": sim.settle_time}),
                            ("hanging", {"rest_settle_time": 0.0, "settle_time": 0.5})):
            row = {"backend": backend, "start": name, **measure(backend, start)}
            rows.append(row)
            print(f"{backend:9s} {row['start']:8s} fastest link at t = 0 {row['fastest_link_at_t0_m_per_s']:.2e} m/s, "
                  f"keypoints move {1000 * row['keypoint_motion_first_3s_m']:.3f} mm in 3 s, fastest link at 30 s "
                  f"{row['fastest_link_at_30s_m_per_s']:.2e} m/s; built in {row['build_s']:.2f} s; benchmark 0-9: "
                  f"{row['benchmark_0_9_fastest_link_at_t0_m_per_s']:.2e} m/s, "
                  f"{1000 * row['benchmark_0_9_keypoint_motion_first_3s_m']:.3f} mm", flush=True)
    OUT.write_text(json.dumps({"grippers": "holding their start, touching nothing", "rows": rows}, indent=1))
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
