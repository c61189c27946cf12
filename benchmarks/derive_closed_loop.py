"""Re-derive a backend's closed-loop demonstration from its open-loop one, from the nominal start.

Stage 1 tracks, per move and arm, the lace point nearest the gripper's commanded position
(ClosedLoopPolicy.from_open_loop's rule); stage 2 tracks each arm's own lace at p = 0.05 m, the end
of its anchor link, so the throw is placed relative to where the anchors are. Writes
lacectl/data/demonstrations/BACKEND-closed-loop.yaml (or --out).

    python benchmarks/derive_closed_loop.py drake
"""
from __future__ import annotations

import argparse
from pathlib import Path

import lacectl
from lacectl.controllers.demonstration import Demonstration
from lacectl.controllers.policies import ClosedLoopPolicy

DATA = Path(lacectl.__file__).parent / "data" / "demonstrations"
STAGE2_POINT = 0.05      # m along each lace: the end of its welded anchor link

DESCRIPTION = ("The open-loop demonstration ({backend}-open-loop) re-expressed relative to the laces from the nominal "
               "start on {backend} (benchmarks/derive_closed_loop.py): stage 1 (moves 0-3) tracks, per move and arm, "
               "the "
               "lace point nearest the gripper's commanded position; stage 2 tracks each arm's own lace at p = 0.05 m "
               "(the "
               "end of the lace's first link, welded to the shoe, so the twist is placed relative to where the anchors "
               "are; the nearest-point rule would track the part of the lace hanging over the fingers, which slides). "
               "Per "
               "move and arm, the gripper goes to the point p metres along `lace` (from its anchor, as seen when the "
               "move "
               "starts) plus `offset` (world frame, m), and changes its width by dw. From the nominal condition it "
               "commands the same targets as the open-loop demonstration.")


def derive(backend: str) -> Demonstration:
    demo = Demonstration.load(f"{backend}-open-loop")
    points = [None if stage == 1 else (("left", STAGE2_POINT), ("right", STAGE2_POINT)) for stage in demo.stages]
    with lacectl.make_system(backend) as system:
        policy = ClosedLoopPolicy.from_open_loop(system, demo.full_policy, points=points)
    return Demonstration(f"{backend}-closed-loop", policy, demo.stages, backend, DESCRIPTION.format(backend=backend))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("backend")
    ap.add_argument("--out", help="where to write it (default: the built-in demonstrations folder)")
    args = ap.parse_args(argv)
    out = Path(args.out) if args.out else DATA / f"{args.backend}-closed-loop.yaml"
    derive(args.backend).save(out)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
