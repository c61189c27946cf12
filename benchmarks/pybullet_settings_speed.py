"""A PyBullet engine setting's speed against the default, interleaved in one run (issue 28, item 3).

The closed-loop stage-1 episode including reset from one benchmark condition, on the default scene and on the
scene file given, alternating, best of `--repeats` each: the ratio holds on a host whose speed drifts, where two
separate runs would not. Prints both and the host load, and writes speed.json beside the scene file.
Usage: python benchmarks/pybullet_settings_speed.py benchmarks/results/full_tie_pybullet/settings_at_rest/X/scene.yaml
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
ap.add_argument("--condition", type=int, default=3, help="benchmark condition (default 3)")
ap.add_argument("--repeats", type=int, default=3)
args = ap.parse_args()

load_before = host_load()
demo = Demonstration.load("pybullet-closed-loop")
ic = lacectl.load_condition_set("benchmark")[args.condition]
systems = {"default": lacectl.make_system("pybullet"),
           "setting": lacectl.make_system("pybullet", lacectl.SceneConfig.from_yaml(args.scene))}
walls = {k: [] for k in systems}
for _ in range(args.repeats):
    for k, s in systems.items():
        t = time.perf_counter()
        lacectl.run_demonstration(s, demo, ic, stage=1)
        walls[k].append(time.perf_counter() - t)
out = {"scene": str(args.scene), "condition": args.condition, "load_before": load_before, "load_after": host_load(),
       "stage1_episode_s": walls, "speed_up": min(walls["default"]) / min(walls["setting"])}
for k, v in walls.items():
    each = ", ".join(f"{x:.2f}" for x in v)
    print(f"{k}: stage-1 episode including reset, best of {args.repeats}: {min(v):.2f} s ({each})")
print(f"speed-up {out['speed_up']:.2f}x; host load {out['load_before']} before, {out['load_after']} after")
(args.scene.parent / "speed.json").write_text(json.dumps(out, indent=1))
