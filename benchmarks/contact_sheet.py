"""A contact sheet: the final frame of the full demonstration from the first N benchmark conditions,
each labelled with every check's verdict and its numbers, to see that the verdicts match the picture.

Per run: each stage the demonstration has (1 both laces lifted, 2 the first throw: the laces' linking integral Lk
and how far from the shoe top they cross, 3 the bow's loops, ...), the whole lace's knot invariants when closed,
and the old axis-projection wrap as a diagnostic. Writes docs/images/contact_sheet_<backend>.png and
benchmarks/results/contact_sheet_<backend>.json; with --policy, contact_sheet_<policy>.{png,json}.
Usage: python benchmarks/contact_sheet.py [--backend pybullet] [--conditions 12] [--policy open-loop]
       [--scene pinch] [--target-z 0.6] [--distance 0.85]
"""
import argparse
import json
from pathlib import Path

import numpy as np

import lacectl
from lacectl.controllers.demonstration import resolve_demonstration
from lacectl.plots import pyplot, save
from lacectl.sim.scene import SceneConfig
from lacectl.task.success import tie_numbers
from lacectl.task.task import STAGES

ROOT = Path(__file__).resolve().parent.parent
# looking down onto the shoe top from the front-left, where the laces cross
CAMERA = {"target": [0.0, 0.0, 0.6], "distance": 0.85, "yaw": 50.0, "pitch": -35.0}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--backend", default="pybullet")
    ap.add_argument("--policy", default=None, help="default: open-loop, written as contact_sheet_<backend>")
    ap.add_argument("--conditions", type=int, default=12)
    ap.add_argument("--scene", default=None, help="a shipped scene or a scene YAML file (default: the built-in)")
    ap.add_argument("--target-z", type=float, default=CAMERA["target"][2], help="m, the height the camera looks at")
    ap.add_argument("--distance", type=float, default=CAMERA["distance"], help="m from that point")
    args = ap.parse_args()
    camera = {**CAMERA, "target": [0.0, 0.0, args.target_z], "distance": args.distance}
    demo, backend = resolve_demonstration(args.policy or "open-loop", args.backend)
    name = backend if args.policy is None else demo.name
    conds = lacectl.load_condition_set("benchmark")[: args.conditions]
    rows, images = [], []
    with lacectl.make_system(backend, SceneConfig.load(args.scene) if args.scene else None) as system:
        for ic in conds:
            traj = lacectl.rollout(system, demo.policy("all"), ic, task=demo.task("all"))
            n = tie_numbers(system, traj.observations[-1])
            rows.append({"condition": ic.label, "success": {str(k): v for k, v in traj.success.items()},
                         "failure": traj.failure, "moves": len(traj.moves), **n})
            images.append(system.render(480, 360, camera=camera))
            print(f"{ic.label}: stage 1 {traj.success.get(1)}, first throw {traj.success.get(2)}, Lk "
                  f"{n['linking']:+.3f}, "
                  f"{n['crossing_from_shoe_top_m']:.2f} m from the top, {n['whole_lace']}, axis wrap {n['axis_wrap']}"
                  f"{'  (' + traj.failure[:70] + ')' if traj.failure else ''}", flush=True)
    plt = pyplot()
    cols = 4
    fig, axes = plt.subplots(-(-len(rows) // cols), cols, figsize=(4.2 * cols, 3.9 * -(-len(rows) // cols)),
                             squeeze=False)
    for ax, row, img in zip(axes.flat, rows, images):
        ax.imshow(img)
        ax.set_xticks([])
        ax.set_yticks([])
        verdicts = [(STAGES[int(k)].name, v) for k, v in sorted(row["success"].items(), key=lambda kv: int(kv[0]))]
        diverged = "diverged" in row["failure"]
        ax.set_title(f"{row['condition']}: " + ", ".join(f"{n} {'YES' if v else 'no'}" for n, v in verdicts)
                     + f"{' (diverged)' if diverged else ''}\n"
                     f"Lk {row['linking']:+.3f}, crossing {row['crossing_from_shoe_top_m']:.2f} m from top\n"
                     f"closed: {row['whole_lace']}; axis wrap {'yes' if row['axis_wrap'] else 'no'}",
                     fontsize=8 if len(verdicts) > 2 else 9,
                     color="darkgreen" if verdicts and all(v for _, v in verdicts) else "black")
    for ax in list(axes.flat)[len(rows):]:
        ax.axis("off")
    scene = f" in the {args.scene} scene" if args.scene else ""
    fig.suptitle(f"{demo.name} on {backend}{scene}: the final frame of the full demonstration (after its last "
                 f"stage's hold), "
                 f"benchmark conditions 0 to {len(rows) - 1}", fontsize=11)
    fig.tight_layout()
    out = save(fig, ROOT / "docs" / "images" / f"contact_sheet_{name}.png")
    (ROOT / "benchmarks" / "results" / f"contact_sheet_{name}.json").write_text(json.dumps(rows, indent=1))
    print(f"wrote {out}; first throws {sum(bool(r['success'].get('2')) for r in rows)} of {len(rows)}, "
          f"axis wraps {sum(r['axis_wrap'] for r in rows)}, whole-lace knots "
          f"{dict(zip(*np.unique([r['whole_lace'] for r in rows], return_counts=True)))}")


if __name__ == "__main__":
    main()
