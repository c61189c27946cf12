"""An engine setting's speed against the backend's default, interleaved in one run (issue 28, items 3 and 4).

The closed-loop demonstration (stage 1, or the whole tie with `--stage all`) including reset from one benchmark
condition, on the default scene and on the scene file given, alternating, best of `--repeats` each: the ratio
holds on a host whose speed drifts, where two separate runs would not. Prints both, their real-time factors and
the host load, and writes speed.json (speed-stageall.json for the whole tie) beside the scene file.
Usage: python benchmarks/settings_speed.py benchmarks/results/full_tie_pybullet/settings_at_rest/X/scene.yaml
       [--backend pybullet] [--stage 1|all] [--condition 3] [--repeats 3]
"""
import argparse
import json
import time
from pathlib import Path

import lacectl
from lacectl.controllers.demonstration import Demonstration

from yardstick import host_load

ap = argparse.ArgumentParser()
ap.add_argument("scene", type=Path)
ap.add_argument("--backend", default="pybullet")
ap.add_argument("--stage", default="1", choices=["1", "all"])
ap.add_argument("--condition", type=int, default=3, help="benchmark condition (default 3)")
ap.add_argument("--repeats", type=int, default=3)
args = ap.parse_args()
stage = 1 if args.stage == "1" else "all"

load_before = host_load()
demo = Demonstration.load(f"{args.backend}-closed-loop")
ic = lacectl.load_condition_set("benchmark")[args.condition]
systems = {"default": lacectl.make_system(args.backend),
           "setting": lacectl.make_system(args.backend, lacectl.SceneConfig.from_yaml(args.scene))}
walls, rates = {k: [] for k in systems}, {k: [] for k in systems}
for _ in range(args.repeats):
    for k, s in systems.items():
        t = time.perf_counter()
        traj = lacectl.run_demonstration(s, demo, ic, stage=stage)
        walls[k].append(time.perf_counter() - t)
        rates[k].append(sum(traj.sim_time) / walls[k][-1])
name = "stage1_episode_s" if stage == 1 else "full_tie_episode_s"
out = {"backend": args.backend, "scene": str(args.scene), "condition": args.condition, "stage": args.stage,
       "load_before": load_before, "load_after": host_load(), name: walls, "real_time_factor": rates,
       "speed_up": min(walls["default"]) / min(walls["setting"])}
for k, v in walls.items():
    each = ", ".join(f"{x:.2f}" for x in v)
    print(f"{k}: {'stage-1' if stage == 1 else 'full-tie'} episode including reset, best of {args.repeats}: "
          f"{min(v):.2f} s ({each}), {max(rates[k]):.2f}x real time")
print(f"speed-up {out['speed_up']:.2f}x; host load {out['load_before']} before, {out['load_after']} after")
(args.scene.parent / ("speed.json" if stage == 1 else "speed-stageall.json")).write_text(json.dumps(out, indent=1))
