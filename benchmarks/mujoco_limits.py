"""Why MuJoCo's laces pass their joint limits, and what fixes it (issue 26 item 6), on the benchmark set.

The closed-loop demonstration's MuJoCo ties that break a lace joint limit do it in the throw's last moves: the
lace's tip links whip round at 20+ m/s, past the 1 rad limits, and the speed screen ends the run as diverged.
The lace's own link inertia at its tip is about 1.7e-5 kg m^2 (a 20 g, 5 cm link about its end), against the
hinges' armature of 1e-4: at MuJoCo's 5 ms step the tip hinges are the lightest, least damped part of the chain.
Each setting here changes one of the levers the issue names (the hinge armature, the limits' damping, the
timestep with limits as stiff as it allows) and runs the same things at it, on the 100 benchmark conditions
(tuning; the held-out set judges afterwards):
- the closed-loop demonstration's full tie (lifts, full ties, unsound runs: past 0.05 rad or 100 N, diverged);
- the open-loop demonstration's stage 1 (71 lifts at armature 1e-4, 65 at 1e-3);
and times them (wall time per full tie, the share of the defaults' rate), with MuJoCo's yardstick (a fixed
pure-engine loop, benchmarks/yardstick.py) and the host load beside them. Each setting's results are cached in
benchmarks/results/mujoco_limits/<setting>-<run>.json (rerun to continue); table.md and summary.json gather
them. Usage: python benchmarks/mujoco_limits.py [--settings armature-1e-4 armature-1e-3 ...] [--workers 1]
"""
import argparse
import json
import os
from pathlib import Path

from lacectl.run.evaluation import Results, evaluate
from lacectl.run.executors import ProcessExecutor
from lacectl.sim.scene import SceneConfig
from yardstick import host_load, mujoco_yardstick

OUT = Path(__file__).parent / "results" / "mujoco_limits"
# Each setting is explicit: "armature-1e-4" was the default until December 17, 2026, and the others change one
# lever from it; armature 1e-3 is the default since (so "armature-1e-3" is the scene as shipped).
BASE = "armature-1e-4"
SETTINGS = {BASE: {"armature": 1e-4}, "armature-3e-4": {"armature": 3e-4}, "armature-1e-3": {"armature": 1e-3},
            "armature-3e-3": {"armature": 3e-3}, "limit-damping-2": {"armature": 1e-4, "limit_solref": [0.01, 2.0]},
            "timestep-2.5ms": {"armature": 1e-4, "timestep": 0.0025, "limit_solref": [0.005, 1.0]}}
RUNS = {"tie": ("mujoco-closed-loop", "all"), "lift": ("mujoco-open-loop", 1)}


def scene_for(setting: dict) -> SceneConfig:
    d = SceneConfig().to_dict()
    d.setdefault("backend", {})["mujoco"] = dict(setting)
    return SceneConfig.from_dict(d)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--settings", nargs="+", choices=list(SETTINGS), default=list(SETTINGS))
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--conditions", default="benchmark")
    args = ap.parse_args()
    OUT.mkdir(parents=True, exist_ok=True)
    summary_path = OUT / "summary.json"
    summary = json.loads(summary_path.read_text()) if summary_path.exists() else {"settings": {}}
    for name in args.settings:
        for run, (policy, stage) in RUNS.items():
            path = OUT / f"{name}-{run}-{args.conditions}.json"
            if path.exists():
                continue
            with ProcessExecutor(workers=args.workers, backend="mujoco", scene=scene_for(SETTINGS[name])) as pool:
                res = evaluate(policy, args.conditions, stage=stage, executor=pool)
            res.to_json(path)
            print(f"{name} {run}: {res.successes()} / {res.n} in {res.wall_time:.0f} s (load {host_load()})",
                  flush=True)
        summary["settings"][name] = row(name, args.conditions, SETTINGS[name])
        summary_path.write_text(json.dumps(summary, indent=1))
    summary["yardstick"] = {"mujoco_x_real_time": round(mujoco_yardstick()["real_time_factor"], 1),
                            "load": host_load()}
    summary_path.write_text(json.dumps(summary, indent=1))
    table = render(summary, args.conditions)
    (OUT / "table.md").write_text(table)
    print(table)


def row(name, conditions, setting) -> dict:
    paths = [OUT / f"{name}-{run}-{conditions}.json" for run in RUNS]
    tie, lift = (json.loads(p.read_text()) for p in paths)
    eps = tie["episodes"]
    return {"setting": setting, "full_ties": tie["summary"]["successes"], "episodes": len(eps),
            "lifts_closed_loop": sum(bool(e["success"].get("1")) for e in eps),
            "lifts_open_loop": lift["summary"]["successes"],
            "unsound": sum(not e.sound for e in Results.from_json(paths[0]).episodes),
            "diverged": sum("diverged" in e["failure"] for e in eps),
            "max_joint_excess_rad": tie["summary"]["max_joint_excess_rad"],
            "max_grip_force_N": tie["summary"]["max_grip_force_N"],
            "tie_wall_s": tie["summary"]["wall_time_s"] / len(eps), "load_during": os.getloadavg()[0],
            "tie_x_real_time": tie["summary"]["sim_time_s"] / tie["summary"]["wall_time_s"],
            "tie_outcomes": {e["condition"]: bool(e["success"].get("2")) and not e["failure"] for e in eps}}


def render(summary, conditions) -> str:
    s = summary["settings"]
    base = s.get(BASE)
    lines = [f"MuJoCo's lace joint limits: each setting on the {len(next(iter(s.values()))['tie_outcomes'])} "
             f"{conditions} conditions (tuning set). Yardstick {summary['yardstick']['mujoco_x_real_time']}x real "
             f"time at load {summary['yardstick']['load']}.", "",
             "| setting | full ties (closed loop) | unsound runs | diverged | worst joint excess | worst force "
             f"| stage-1 lifts, open loop | full tie, x real time | full ties changed vs {BASE} |",
             "|---|---|---|---|---|---|---|---|---|"]
    for name, r in s.items():
        changed = "-" if base is None or name == BASE else str(sum(
            r["tie_outcomes"][c] != v for c, v in base["tie_outcomes"].items()))
        label = name + (" (the default until Dec 17)" if name == BASE else " (the default)" if
                        SETTINGS.get(name) == {"armature": 1e-3} else "")
        lines.append(f"| {label} | {r['full_ties']} / {r['episodes']} | {r['unsound']} | {r['diverged']} | "
                     f"{r['max_joint_excess_rad']:.3f} rad | {r['max_grip_force_N']:.0f} N | {r['lifts_open_loop']} | "
                     f"{r['tie_x_real_time']:.1f}x | {changed} |")
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    main()
