"""Robust to the engine and the shoe (issue 26 item 5): policies searched on MuJoCo, judged on every engine.

Policies: MuJoCo's closed-loop demonstration and the final means of benchmarks/tie_search.py's stage-2 searches
(stage2-throw: searched at the scene's own physics; stage2-throw-randomized: every search episode under the
shipped 'default' randomization of physics, shoe and camera; stage2-margin-sound: the throw cost with a margin,
unsound episodes failed, 16 conditions a candidate, non-elitist). Each is judged on full ties from the held-out
conditions no search saw:
- mujoco: MuJoCo at the scene's physics (the engine it trained on; tie_search's own judgement of the policy,
  benchmarks/results/tie_search_mujoco/<policy>-heldout.json, where it made one: the same run);
- mujoco-randomized: MuJoCo, condition i under the 'default' randomization's draw from (seed 0, 0, i);
- pybullet: PyBullet, all 100;
- drake: Drake, the first --drake-conditions (40 by default; Drake is the slowest engine).
Each judgement is cached in benchmarks/results/transfer/<policy>-<judge>.json and journaled as it runs (an
interrupted one resumes where it stopped; with --first N or another --drake-conditions, -first<N> is added
to the name), with the sha1 of the policy's file: a judgement of another version of it is made again. table.md
and summary.json gather them, the run on more conditions where there are two.
Usage: python benchmarks/transfer.py [--policies demonstration stage2-throw stage2-throw-randomized
       stage2-margin-sound] [--judges mujoco mujoco-randomized pybullet drake] [--workers 2] [--drake-conditions 40]
       [--first 100] [--scene FILE --tag NAME]   (judges at a scene's settings: their files and columns <judge>-NAME)
"""
import argparse
import json
import os
import re
import shutil
import time
from pathlib import Path

from lacectl import Demonstration, SceneConfig
from lacectl.run.evaluation import evaluate, journal_paths
from lacectl.run.executors import ProcessExecutor
from lacectl.task.conditions import load_condition_set

from judged import policy_file, stamp, still_valid

RESULTS = Path(__file__).parent / "results"
OUT = RESULTS / "transfer"
TIE_SEARCH = RESULTS / "tie_search_mujoco"
POLICIES = {"demonstration": "mujoco-closed-loop",
            "stage2-throw": TIE_SEARCH / "stage2-throw" / "mean.yaml",
            "stage2-throw-randomized": TIE_SEARCH / "stage2-throw-randomized" / "mean.yaml",
            "stage2-margin-sound": TIE_SEARCH / "stage2-margin-sound" / "mean.yaml"}
DRAKE_CONDITIONS = 40      # Drake, the slowest engine, judges the first 40 held-out conditions (issue 26 item 7)
JUDGES = {"mujoco": ("mujoco", None), "mujoco-randomized": ("mujoco", "default"), "pybullet": ("pybullet", None),
          "drake": ("drake", None)}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--policies", nargs="+", choices=list(POLICIES), default=list(POLICIES))
    ap.add_argument("--judges", nargs="+", choices=list(JUDGES), default=list(JUDGES))
    ap.add_argument("--workers", type=int, default=None)
    ap.add_argument("--drake-conditions", type=int, default=DRAKE_CONDITIONS)
    ap.add_argument("--first", type=int, default=100, help="judge on the first N held-out conditions (a quick look)")
    ap.add_argument("--scene", type=Path, help="judge at this scene's settings (e.g. an engine step), with --tag")
    ap.add_argument("--tag", help="the scene's name in the files and the table's columns: <judge>-TAG")
    args = ap.parse_args()
    if bool(args.scene) != bool(args.tag):
        ap.error("--scene and --tag go together")
    scene = SceneConfig.from_yaml(args.scene) if args.scene else None
    tag = f"-{args.tag}" if args.tag else ""
    OUT.mkdir(parents=True, exist_ok=True)
    heldout = load_condition_set("heldout")[:args.first]
    for judge in args.judges:
        backend, randomization = JUDGES[judge]
        conds = heldout[:args.drake_conditions] if backend == "drake" else heldout
        with ProcessExecutor(workers=args.workers, backend=backend, scene=scene) as pool:
            for name in args.policies:
                full = DRAKE_CONDITIONS if backend == "drake" else 100
                path = OUT / f"{name}-{judge}{tag}{'' if len(conds) == full else f'-first{len(conds)}'}.json"
                source = policy_file(POLICIES[name])
                if still_valid(path, source):
                    continue
                judged = TIE_SEARCH / f"{name}-heldout.json"
                if judge == "mujoco" and not tag and args.first == 100 and judged.exists():  # tie_search's own run
                    shutil.copyfile(judged, path)
                    stamp(path, source)
                    continue
                demo = Demonstration.load(str(POLICIES[name]))
                stem = path.with_suffix("")
                t = time.perf_counter()
                # the policy itself, not its demonstration: a MuJoCo policy judged on another engine, as it is
                res = evaluate(demo.policy("all"), conds, task=demo.task("all"), stage="all", backend=backend,
                               executor=pool, cost=None, name=name, randomization=randomization, seed=0,
                               journal=stem, resume=journal_paths(stem)[0].exists())
                res.conditions = "heldout" if len(conds) == 100 else f"heldout[:{len(conds)}]"
                res.to_json(path)
                stamp(path, source)
                journal_paths(stem)[0].unlink()
                print(f"{name} on {judge}: {res.successes()} / {res.n} full ties in {time.perf_counter() - t:.0f} s "
                      f"(load {os.getloadavg()[0]:.1f})", flush=True)
    write_table()


def write_table():
    rows = {}
    for path in sorted(OUT.glob("*.json")):
        if path.name == "summary.json":
            continue
        s = json.loads(path.read_text())["summary"]
        name, judge = next((n, path.stem[len(n) + 1:]) for n in sorted(POLICIES, key=len, reverse=True)
                           if path.stem.startswith(n + "-"))
        judge = re.sub(r"-first\d+$", "", judge)       # a quick look on the first N; the fuller run wins
        if s["episodes"] <= rows.get(name, {}).get(judge, {}).get("episodes", 0):
            continue
        rows.setdefault(name, {})[judge] = {k: s[k] for k in ("successes", "episodes", "conditions", "wall_time_s",
                                                              "max_grip_force_N", "max_joint_excess_rad",
                                                              "failures")}
    (OUT / "summary.json").write_text(json.dumps(rows, indent=1))
    columns = list(JUDGES) + sorted({j for r in rows.values() for j in r} - set(JUDGES))   # then the tagged ones
    lines = ["Full ties on held-out conditions no search saw; every policy searched (or derived) on MuJoCo. "
             "mujoco-randomized: the 'default' randomization (physics, shoe, camera), seed 0. Cell: ties, worst "
             "gripper-lace force, worst lace joint excess.", "",
             "| policy | " + " | ".join(columns) + " |", "|---|" + "---|" * len(columns)]
    for name in POLICIES:
        cells = []
        for judge in columns:
            r = rows.get(name, {}).get(judge)
            cells.append("-" if r is None else f"{r['successes']} / {r['episodes']} ({r['max_grip_force_N']:.0f} N, "
                                               f"{r['max_joint_excess_rad']:.2f} rad)")
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    (OUT / "table.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
