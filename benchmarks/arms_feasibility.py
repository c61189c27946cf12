"""Can two iiwa arms execute the shipped demonstrations? The feasibility checker on every one (issue 29, item 3).

Open-loop demonstrations are checked from their moves; a closed-loop one's moves come from a rollout from the
nominal condition on its own backend. Two variants of the open-loop throw probe the one thing that stops it,
the arms meeting at the mutual orbit's half turn: the orbit flown at two heights (the left gripper dz above the
right), so that one arm's wrist passes over the other's.
Usage: python benchmarks/arms_feasibility.py [--only NAME ...] -> benchmarks/results/arms/feasibility.{json,md}
"""
import argparse
import json
import time
from pathlib import Path

from lacectl.controllers.demonstration import Demonstration
from lacectl.run.feasibility import check_feasibility, demonstration_moves
from lacectl.sim.inputs import Move
from lacectl.sim.scene import SceneConfig

OUT = Path(__file__).parent / "results" / "arms"
DEMOS = ["pybullet-open-loop", "mujoco-open-loop", "drake-open-loop", "pybullet-open-loop-sparse7",
         "mujoco-open-loop-sparse7", "drake-open-loop-sparse7", "pybullet-closed-loop", "mujoco-closed-loop",
         "drake-closed-loop"]
HEIGHTS = [0.08, 0.12]          # m between the grippers' orbits, variants of mujoco-open-loop


def moves_of(name):
    demo = Demonstration.load(name)
    moves, source = demonstration_moves(demo, "all", demo.backend, SceneConfig())
    return moves, "its moves" if source.startswith("its moves") else f"a {demo.backend} rollout from nominal"


def two_heights(dz):
    """mujoco-open-loop with the left gripper's orbit dz / 2 higher and the right's dz / 2 lower (moves 5 to 13)."""
    out = []
    for t, m in enumerate(Demonstration.load("mujoco-open-loop").policy("all").moves):
        a = m.array.copy()
        if t in (5, 13):
            s = 1 if t == 5 else -1
            a[0, 2] += s * dz / 2
            a[1, 2] -= s * dz / 2
        out.append(Move(a, m.name))
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--only", nargs="+", default=None)
    ap.add_argument("--stride", type=int, default=4)
    args = ap.parse_args()
    OUT.mkdir(parents=True, exist_ok=True)
    path = OUT / "feasibility.json"
    done = json.loads(path.read_text()) if path.exists() else {}
    jobs = [(d, lambda d=d: moves_of(d)) for d in DEMOS] + [
        (f"mujoco-open-loop, orbits {dz} m apart", lambda dz=dz: (two_heights(dz), "its moves, orbits apart"))
        for dz in HEIGHTS]
    for name, get in jobs:
        if (args.only and name not in args.only) or name in done and not args.only:
            continue
        t0 = time.perf_counter()
        moves, source = get()
        rep = check_feasibility(SceneConfig(), moves, policy=name, stride=args.stride)
        done[name] = dict(rep.to_dict(), source=source, wall_s=round(time.perf_counter() - t0, 1))
        path.write_text(json.dumps(done, indent=1))
        print(rep.table(), flush=True)
    lines = ["Two iiwa 14 arms (lacectl/data/robots/iiwa14.yaml) following each shipped demonstration's setpoints, "
             f"{args.stride} control updates an IK step; a move is feasible when both grippers stay within 5 mm and "
             "0.05 rad of their setpoints (`python benchmarks/arms_feasibility.py`).", "",
             "| demonstration | moves from | feasible | moves that fail (why, first) | joint-limit margin, worst "
             "feasible move | arms' closest approach | an arm's closest approach to itself |",
             "|---|---|---|---|---|---|---|"]
    for name, r in done.items():
        bad = [m for m in r["moves"] if not m["feasible"]]
        ok = [m for m in r["moves"] if m["feasible"]]
        margin = min(min(m["min_limit_margin"]) for m in ok) * 57.29577951308232 if ok else float("nan")
        why = f"{', '.join(str(m['move']) for m in bad)} ({bad[0]['why']})" if bad else "-"
        lines.append(f"| {name} | {r['source']} | {'yes' if r['feasible'] else 'no'} | {why} | {margin:.1f} deg | "
                     f"{min(m['min_arm_distance'] for m in r['moves']) * 1e3:.0f} mm | "
                     f"{min(min(m['min_self_distance']) for m in r['moves']) * 1e3:.0f} mm |")
    (OUT / "feasibility.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
