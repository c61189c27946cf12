"""Can a gripper pinch a lace and carry it (issue 27 item 1: a bow needs real grasps, not hooks)?

From the still shoe, the left gripper opens to 6 cm, straddles the left lace at the middle of the link that hangs
nearest each of --heights (z = -0.25, 0.2, 0 and -0.45 m: links 15, 9, 12 and 17 of 19), closes, carries it up
0.5 m and 0.1 m away from the shoe, swings it 0.2 m to either side and brings it down 0.2 m, then opens and backs
off. After every move: lacectl.task.grasp.holds (which lace point the fingers pinch), the largest gripper-lace
force, the lace joints' largest excess over their limits. Per backend, scene and height: whether the lace was held
after the close and through every carrying move, how far the pinch slid along the lace (the largest change of the
held arc length from the close), whether the open let it go, and the sim rate; per backend and scene, the heights
held through and the worst slip. A contact sheet of some moves' last frames per backend and scene, at the first
height. Prints the table and writes benchmarks/results/grasp/{grasp.json, table.md, <backend>-<scene>.png}.
Usage: python benchmarks/grasp.py [--backend mujoco pybullet drake] [--scene built-in pinch FILE ...] [--heights ...]
"""
import argparse
import json
import time
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import lacectl
from lacectl import Move
from lacectl.sim.scene import SceneConfig
from lacectl.task.grasp import holds

from yardstick import host_load

OUT = Path(__file__).parent / "results" / "grasp"
VERDICT = {(True, True): "held", (False, True): "slipped out", (False, False): "not pinched"}
CARRY = ("up 1", "up 2", "swing +x", "swing -x", "down")


def scene_of(name: str) -> SceneConfig:
    """'built-in', a shipped scene's name, or a scene file (as benchmarks/scenes/tall-fingers.yaml)."""
    return SceneConfig() if name == "built-in" else SceneConfig.load(name)


def label(name: str) -> str:
    return Path(name).stem if name.endswith(".yaml") else name


def pinch_and_carry(backend: str, scene_name: str, height: float) -> dict:
    system = lacectl.make_system(backend, scene_of(scene_name))
    system.reset()
    g = system.scene.gripper
    pos, rot, _, _ = system.gripper_state()
    P, R = system.lace_links("left")
    middles = P + R[:, :, 2] * (0.5 * np.array(system.scene.lace.link_lengths))[:, None]
    target = middles[int(np.argmin(np.abs(middles[:, 2] - height)))]      # the middle of the link nearest it
    gap = rot[0][:, 1] * (g.body_size[1] / 2 + 0.6 * g.finger_size[1])     # 60 % along the fingers
    goal = target - gap
    dz = goal[2] - pos[0][2]
    k = int(np.ceil(abs(dz) / 0.4))             # a move goes at most 0.5 m
    moves = [("open", [0, 0, 0, 0.05]), ("over", [goal[0] - pos[0][0], 0, 0, 0])]
    moves += [(f"lower {i + 1}", [0, 0, dz / k, 0]) for i in range(k)]
    moves += [("in", [0, goal[1] - pos[0][1], 0, 0]), ("close", [0, 0, 0, -0.06]),
             ("up 1", [0, -0.05, 0.25, 0]), ("up 2", [0, -0.05, 0.25, 0]), ("swing +x", [0.2, 0, 0, 0]),
             ("swing -x", [-0.4, 0, 0, 0]), ("down", [0.2, -0.1, -0.2, 0]), ("release", [0, 0, 0, 0.06]),
             ("back off", [0, -0.1, 0, 0])]
    rows, frames, wall, sim = [], [], 0.0, 0.0
    camera = None
    for name, left in moves:
        res = system.move(Move.from_arms(left, [0, 0, 0, 0], name))
        wall, sim = wall + res.wall_time, sim + res.duration
        held = [h for h in holds(system)[0] if h.lace == "left"]
        rows.append({"move": name, "settled": res.settled, "diverged": res.diverged, "reason": res.reason,
                     "force_N": res.max_grip_force, "joint_excess_rad": res.max_joint_excess,
                     "held_s": [round(h.s, 4) for h in held], "held_y": [round(h.y, 4) for h in held]})
        if camera is None or name in ("close", "up 2", "swing -x", "release"):
            centre = system.gripper_state()[0][0]
            camera = dict(target=[float(v) for v in centre], distance=0.6, yaw=50, pitch=-20)
            frames.append((name, system.render(320, 240, camera=camera)))
        if res.diverged:
            break
    system.close()
    by = {r["move"]: r for r in rows}
    grasped = by.get("close", {}).get("held_s", [])
    s0 = grasped[0] if grasped else None
    carried = [by[m]["held_s"] for m in CARRY if m in by]
    held_through = bool(grasped) and len(carried) == len(CARRY) and all(carried)
    slip = max((abs(s[0] - s0) for s in carried if s), default=None) if s0 is not None else None
    return {"backend": backend, "scene": label(scene_name), "held_after_close": bool(grasped),
            "held_through": held_through,
            "slip_mm": None if slip is None else round(1e3 * slip, 1),
            "released": not by.get("back off", {"held_s": [1]})["held_s"],
            "max_force_N": round(max(r["force_N"] for r in rows), 1),
            "max_joint_excess_rad": round(max(r["joint_excess_rad"] for r in rows), 4),
            "diverged": any(r["diverged"] for r in rows), "sim_s": round(sim, 2), "wall_s": round(wall, 2),
            "real_time_factor": round(sim / wall, 2), "moves": rows}, frames


def contact_sheet(path: Path, title: str, frames) -> None:
    fig, axes = plt.subplots(1, len(frames), figsize=(3.2 * len(frames), 2.8))
    for ax, (name, img) in zip(np.atleast_1d(axes), frames):
        ax.imshow(img)
        ax.set_title(name, fontsize=9)
        ax.axis("off")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--backend", nargs="+", default=["mujoco", "pybullet", "drake"])
    ap.add_argument("--scene", nargs="+", default=["built-in", "pinch", str(Path(__file__).parent / "scenes" /
                                                                          "tall-fingers.yaml")])
    ap.add_argument("--heights", type=float, nargs="+", default=[-0.25, 0.2, 0.0, -0.45],
                    help="m: where the pinch straddles the hanging lace")
    args = ap.parse_args()
    OUT.mkdir(parents=True, exist_ok=True)
    path = OUT / "grasp.json"
    record = json.loads(path.read_text()) if path.exists() else {"runs": {}}
    record.update(date=time.strftime("%Y-%m-%d %H:%M"), load_before=host_load(), heights=args.heights)
    for backend in args.backend:
        for scene in args.scene:
            for i, height in enumerate(args.heights):
                run, frames = pinch_and_carry(backend, scene, height)
                record["runs"][f"{backend}/{label(scene)}/{height:g}"] = run
                verdict, name = VERDICT[run["held_through"], run["held_after_close"]], label(scene)
                if i == 0:
                    title = f"{backend}, {name} scene, z = {height:g} m: {verdict}"
                    contact_sheet(OUT / f"{backend}-{name}.png", title, frames)
                print(f"{backend:8s} {name:12s} z {height:5.2f}: {verdict:12s} slip {run['slip_mm']} mm, released "
                      f"{run['released']}, force {run['max_force_N']} N, excess {run['max_joint_excess_rad']} rad, "
                      f"{run['real_time_factor']}x", flush=True)
    record["load_after"] = host_load()
    path.write_text(json.dumps(record, indent=1))
    lines = [f"`python benchmarks/grasp.py` ({record['date']}, host load {record['load_before']} before, "
             f"{record['load_after']} after): the left gripper pinches the hanging left lace at each height, carries "
             "it through five moves and lets it go.", "",
             "| backend | scene | pinched | held through the carry | slip along the lace (each height) | let go "
             "| worst force | worst joint excess | sim rate |", "|---|---|---|---|---|---|---|---|---|"]
    groups = {}
    for run in record["runs"].values():
        groups.setdefault((run["backend"], run["scene"]), []).append(run)
    for (backend, scene), runs in groups.items():
        n = len(runs)
        slips = ", ".join("-" if r["slip_mm"] is None else f"{r['slip_mm']:.0f}" for r in runs)
        lines.append(f"| {backend} | {scene} | {sum(r['held_after_close'] for r in runs)} / {n} | "
                     f"{sum(r['held_through'] for r in runs)} / {n} | {slips} mm | "
                     f"{sum(r['released'] for r in runs)} / {n} | {max(r['max_force_N'] for r in runs):.0f} N | "
                     f"{max(r['max_joint_excess_rad'] for r in runs):.3f} rad | "
                     f"{min(r['real_time_factor'] for r in runs):.1f}x |")
    (OUT / "table.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
