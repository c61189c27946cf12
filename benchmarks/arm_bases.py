"""Where to put the two iiwa arms' bases (issue 29): a grid search over the left base's position.

With the gripper held in the scene's orientation, each arm's wrist centre (joint 6) sits a fixed 0.162 m behind
its gripper's centre, along the fingers. The arm reaches a wrist point with its elbow (joint 4) within its
120 - 2 degrees and short of straight if the point lies 0.45 to 0.78 m from the shoulder (0.36 m above the base;
upper arm 0.42 m, forearm 0.40 m). Over every shipped open-loop demonstration's setpoints (left arm; the right
is its half turn about z), each candidate base gets the margin min(nearest - 0.45, 0.78 - farthest); the best
is lacectl/data/robots/iiwa14.yaml's. Then `lacectl feasibility` checks the whole IK with every limit.
Usage: python benchmarks/arm_bases.py -> benchmarks/results/arms/bases.json
"""
import json
from pathlib import Path

import numpy as np

from lacectl.controllers.demonstration import Demonstration
from lacectl.run.feasibility import setpoint_path
from lacectl.sim.arm import ArmModel
from lacectl.sim.lace_geometry import rpy_matrix
from lacectl.sim.scene import SceneConfig

NEAR, FAR = 0.45, 0.78
DEMOS = ["pybullet-open-loop", "mujoco-open-loop", "drake-open-loop"]


def main():
    scene, arm = SceneConfig(), ArmModel.load()
    fingers = rpy_matrix(scene.gripper.left_rpy)[:, 1]
    behind = arm.gripper_offset + arm.flange_offset + float(np.linalg.norm(arm.joints[6].origin[:3, 3]))
    wrists = np.concatenate([setpoint_path(scene, Demonstration.load(d).policy("all").moves)[0][:, 0, :3]
                             for d in DEMOS]) - behind * fingers
    rows = []
    for x in np.arange(-0.6, 0.601, 0.05):
        for y in np.arange(-1.0, -0.199, 0.025):
            for z in np.arange(-0.2, 1.201, 0.025):
                r = np.linalg.norm(wrists - [x, y, z + 0.36], axis=1)
                rows.append((min(r.min() - NEAR, FAR - r.max()), x, y, z, r.min(), r.max()))
    rows.sort(reverse=True)
    beside = max((r for r in rows if abs(r[1]) < 1e-9), key=lambda r: r[0])   # bases either side of the shoe
    out = {"wrist_behind_gripper_m": behind, "reach_band_m": [NEAR, FAR], "demonstrations": DEMOS,
           "best": [dict(zip(("margin", "x", "y", "z", "nearest", "farthest"), map(float, r))) for r in rows[:5]],
           "best_beside_the_shoe_x0": dict(zip(("margin", "x", "y", "z", "nearest", "farthest"), map(float, beside)))}
    path = Path(__file__).parent / "results" / "arms" / "bases.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(out, indent=1))
    b = out["best"][0]
    print(f"best left base ({b['x']:.2f}, {b['y']:.3f}, {b['z']:.3f}): wrists {b['nearest']:.3f} to "
          f"{b['farthest']:.3f} m from the shoulder, margin {b['margin'] * 1e3:.0f} mm")
    b = out["best_beside_the_shoe_x0"]
    print(f"best with the base beside the shoe (x = 0): ({b['y']:.3f}, {b['z']:.3f}), margin {b['margin'] * 1e3:.0f} "
          f"mm (negative: some setpoint out of the band)")
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
