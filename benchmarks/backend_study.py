"""The simulator study for every backend, side by side (thesis section 2.4).

- rate against links per lace at constant total length (thesis Fig. 2-2): the
  welded 5 cm anchor link, then the other 1.25 m in n - 1 equal links; the rate
  of the stationary hanging shoe (3 s of settling) and of stage 1, with its success;
- each backend's main contact parameters against rate and success (thesis
  Tables 2.3 and 2.4): full-demo rate, stage 1 from nominal, and the
  open-loop stage-1 count on the first --conditions benchmark conditions;
- the open-loop stage-1 count on all 100 benchmark conditions (all cores).
Rates are measured on one core, beside the engine's yardstick (yardstick.py: the host's speed that day).
Writes benchmarks/results/backend_study.json, rate_vs_links.png and contact_params.md.
Usage: python benchmarks/backend_study.py [--backend pybullet mujoco] [--conditions 20]
       [--only links params benchmark] [--keys timestep ...]   (--only report: rewrite the figure and table alone)
"""
import argparse
import json
import os
import time
from pathlib import Path

import numpy as np

import lacectl
from lacectl.controllers.demonstration import Demonstration
from lacectl.run.evaluation import evaluate
from lacectl.run.executors import ProcessExecutor
from lacectl.plots import pyplot, save
from yardstick import host_load, yardstick

ap = argparse.ArgumentParser()
ap.add_argument("--backend", nargs="+", default=sorted(lacectl.available_backends()))
ap.add_argument("--conditions", type=int, default=20)
ap.add_argument("--only", nargs="+", default=["links", "params", "benchmark"])
ap.add_argument("--keys", nargs="+", help="with params: run only the rows of these settings (e.g. timestep), "
                "keeping the other rows from the JSON")
OUT = Path(__file__).parent / "results"
RESULTS = OUT / "backend_study.json"
CORES = sorted(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else []
LINKS = [7, 13, 19, 26, 39, 52, 60]   # 60: links of 2.1 cm, just over the lace's 2 cm diameter
# (label, engine setting, values); the backend's default is marked in the table
PARAMS = {
    # each row changes one setting from PYBULLET_BASE, the fast step judged on December 22 (docs/results.md), and
    # the last row is the default itself (1 ms, 50 iterations, Bullet's 1 pass)
    "pybullet": [("contact-breaking threshold [m]", "contactBreakingThreshold", [0.001, 0.005, 0.02]),
                 ("contact ERP", "contactERP", [0.05, 0.2, 0.8]),
                 ("solver iterations", "numSolverIterations", [10, 20, 50]),
                 # Bullet's numNonContactInnerIterations: passes over the joint limits and motors in each iteration
                 ("non-contact passes each iteration", "numNonContactInnerIterations", [1, 3, 5]),
                 ("constraint solver (1 SI, 2 MLCP-PGS)", "constraintSolverType", [1, 2]),
                 # the solver stops early once its squared residual falls below this
                 ("solver residual threshold", "solverResidualThreshold", [1e-4, 1e-2]),
                 # 0: two friction rows each clamped on its own (a pyramid) instead of one cone
                 ("friction cone (1 implicit cone, 0 pyramid)", "enableConeFriction", [1, 0]),
                 # kd_rot 1 up to 1.25 ms, then scaled down to keep the explicit PID's kd_rot dt / I at 1.81
                 ("timestep [s] (kd_rot min(1, 0.00125 / timestep))", "timestep",
                  [0.001, 0.00125, 0.005 / 3, 0.0025]),
                 ("the default (1 ms, 50 iterations, 1 pass)", "default", ["1 ms, 50, 1"])],
    "mujoco": [("contact time constant (solref[0]) [s]", "solref",
                [[0.01, 1], [0.02, 1], [0.05, 1], [0.1, 1]]),
               ("contact impedance (solimp)", "solimp", [[0.9, 0.95, 0.001], [0.95, 0.99, 0.001]]),
               ("timestep [s]", "timestep", [0.001, 0.0025, 0.005]),
               ("solver tolerance", "tolerance", [1e-8, 1e-4, 1e-2]),
               ("friction cone, impratio", "cone+impratio",
                [["pyramidal", 1], ["elliptic", 1], ["elliptic", 10]])],
}
PYBULLET_BASE = {"timestep": 0.00125, "numSolverIterations": 20, "numNonContactInnerIterations": 3}
# the value each row marks with * (PyBullet's: only its default row, the other rows being around PYBULLET_BASE)
DEFAULTS = {"pybullet": {"default": "1 ms, 50, 1"},
            "mujoco": {"solref": [0.02, 1], "solimp": [0.9, 0.95, 0.001], "timestep": 0.005, "tolerance": 1e-8,
                       "cone+impratio": ["pyramidal", 1]}}


def one_core():
    if CORES:
        os.sched_setaffinity(0, {CORES[0]})


def all_cores():
    if CORES:
        os.sched_setaffinity(0, set(CORES))


def scene_with(backend, key, value):
    scene = lacectl.SceneConfig()
    if backend == "pybullet":
        if key != "default":
            scene.backend = {backend: {**PYBULLET_BASE, key: value}}
        if key == "timestep":
            scene.controller.kd_rot = min(1.0, 0.00125 / value)
    elif key == "cone+impratio":
        scene.backend = {backend: {"cone": value[0], "impratio": value[1]}}
    else:
        scene.backend = {backend: {key: value}}
    return scene


def links(backend):
    demo = Demonstration.load(f"{backend}-open-loop")
    rows = []
    for n in LINKS:
        scene = lacectl.SceneConfig()
        scene.lace.link_lengths = tuple(lacectl.SceneConfig().lace.link_lengths) if n == 19 else \
            tuple([0.05] + [1.25 / (n - 1)] * (n - 1))
        scene.sim.settle_time = 3.0
        with lacectl.make_system(backend, scene) as s:
            t = time.perf_counter()
            s.reset()
            hanging = 3.0 / (time.perf_counter() - t)
            traj = lacectl.run_demonstration(s, demo, stage=1)
            rate, ok, why = sum(traj.sim_time) / sum(traj.wall_time), traj.success[1], traj.failure
        rows.append({"links": n, "profile": "default 12 x 5 cm + 7 x 10 cm" if n == 19 else "uniform",
                     "hanging_rate": hanging, "stage1_rate": rate, "stage1_success": bool(ok), "failure": why})
        print(f"  {backend} {n:3d} links: hanging {hanging:6.1f}x, stage 1 {rate:6.1f}x, "
              f"success {ok}", flush=True)
    return rows


def params(backend, old=()):
    demo = Demonstration.load(f"{backend}-open-loop")
    conds = lacectl.load_condition_set("benchmark")[: args.conditions]
    rows = []
    for label, key, values in PARAMS[backend]:
        if args.keys and key not in args.keys:
            rows += [x for x in old if x["key"] == key]
            continue
        for v in values:
            with lacectl.make_system(backend, scene_with(backend, key, v)) as s:
                full = lacectl.run_demonstration(s, demo, stage="all")
                rate = sum(full.sim_time) / sum(full.wall_time)
                depth, bend = [], []    # a second, untimed run: the deepest contact and the largest joint angle
                lacectl.run_demonstration(s, demo, stage="all", callback=lambda sy: (
                    depth.append(sy.penetration()), bend.append(max(sy.joint_bend("left"), sy.joint_bend("right")))))
                touching = [x for x in depth if x > 0] or [0.0]
                nominal = lacectl.run_demonstration(s, demo, stage=1)
                episodes = [lacectl.run_demonstration(s, demo, ic, stage=1) for ic in conds]
                ok = sum(e.success[1] for e in episodes)
                diverged = sum("diverged" in (e.failure or "") for e in episodes)
            rows.append({"parameter": label, "key": key, "value": v, "default": v == DEFAULTS[backend].get(key),
                         "full_demo_rate": rate, "max_contacts": max(full.max_contacts),
                         "penetration_median_mm": 1000 * float(np.median(touching)),
                         "penetration_max_mm": 1000 * max(touching),
                         "full_demo_failure": full.failure, "stage1_nominal": bool(nominal.success[1]),
                         "stage1_successes": ok, "stage1_diverged": diverged, "conditions": len(conds),
                         "max_joint_angle": max(bend),
                         "over_limit_fraction": float(np.mean(np.array(bend) > s.scene.lace.joint_limit + 0.05))})
            print(f"  {backend} {label} = {v}: full demo {rate:.1f}x, stage 1 nominal {nominal.success[1]}, "
                  f"{ok}/{len(conds)} benchmark ({diverged} diverged), joint angles up to {max(bend):.2f} rad",
                  flush=True)
    return rows


def full_demo_outcome(failure: str) -> str:
    """', diverged in move 8', ', tie check fails' (stage 2) or ', stage 1 fails' for a full demonstration
    that did not pass; '' if it did."""
    where = failure.split(":")[0]
    if "diverged" in failure:
        return f", diverged in {where}"
    return ", tie check fails" if where == "stage 2" else f", {where} fails" if failure else ""


def benchmark(backend):
    t = time.perf_counter()
    with ProcessExecutor(len(CORES) or None, backend) as pool:
        res = evaluate("open-loop", "benchmark", stage=1, executor=pool)
    return {"successes": res.successes(), "episodes": len(res.episodes), "failures": res.failures(),
            "wall_s": time.perf_counter() - t}


def main():
    global args
    args = ap.parse_args()
    results = json.loads(RESULTS.read_text()) if RESULTS.is_file() else {}
    for b in args.backend:
        r = results.setdefault(b, {})
        if "links" in args.only:
            one_core()
            r["yardstick"] = {**yardstick(b), "load": host_load()}     # the host's speed beside the rates
            print(f"  {b} yardstick {r['yardstick']['real_time_factor']:.2f}x (load {r['yardstick']['load']})",
                  flush=True)
            r["links"] = links(b)
        if "params" in args.only:
            one_core()
            r["params"] = params(b, r.get("params", []))
            moves = len(Demonstration.load(f"{b}-open-loop").full_policy)
            r["params_run"] = f"{time.strftime('%Y-%m-%d')}, start at rest, the demonstration's {moves} moves"
        if "benchmark" in args.only:
            all_cores()
            r["benchmark"] = benchmark(b)
            print(f"  {b} open loop, stage 1, 100 benchmark conditions: {r['benchmark']['successes']} successes "
                  f"({r['benchmark']['wall_s']:.0f} s)", flush=True)
        RESULTS.write_text(json.dumps(results, indent=1))

    plt = pyplot()
    if any("links" in r for r in results.values()):
        fig, ax = plt.subplots(figsize=(6.5, 4))
        for b, r in results.items():
            if "links" in r:
                rows = r["links"]
                ax.plot([x["links"] for x in rows], [x["hanging_rate"] for x in rows], "o-", label=f"{b}, hanging")
                ax.plot([x["links"] for x in rows], [x["stage1_rate"] for x in rows], "s--", label=f"{b}, stage 1")
        ax.set(xlabel="links per lace (1.30 m each)", ylabel="simulator rate [x real time]", yscale="log",
               title="Rate against links per lace (one core)")
        ax.axhline(0.35, color="gray", lw=0.8, ls=":")
        ax.text(LINKS[0], 0.38, "thesis's Drake, 19 links", color="gray", fontsize=8)
        ax.legend(fontsize=8)
        save(fig, OUT / "rate_vs_links.png")
    lines = ["# Contact parameters against rate and success (thesis Tables 2.3, 2.4 analog)", "",
             "Full-demo rate on one core (over the sim time it ran, with where it diverged or which check failed); "
             "stage 1 of the open-loop demonstration from the nominal condition and on the first benchmark conditions; "
             "penetration is the deepest contact at each 5 ms update of the full demonstration (median over the "
             "updates with contact, and max); the joint angle is the largest universal-joint angle of either lace "
             "over the same run (the limit is 1 rad; the share of updates more than 0.05 rad past it). "
             "* marks the backend's default.", ""]
    for b, r in results.items():
        if "params" not in r:
            continue
        lines += [f"## {b}", "", f"Measured {r.get('params_run', 'before the start at rest')}.", "",
                  "| parameter | value | full demo rate | max contacts | penetration median, max "
                  "| joint angle max (updates over the limit) | stage 1 nominal | stage 1 benchmark (diverged) |",
                  "|---|---|---|---|---|---|---|---|"]
        for x in r["params"]:
            bend = (f"{x['max_joint_angle']:.2f} rad ({100 * x['over_limit_fraction']:.0f} %)"
                    if "max_joint_angle" in x else "-")
            value = f"{x['value']:.4g}" if isinstance(x["value"], float) else x["value"]
            lines.append(f"| {x['parameter']} | {value}{' *' if x['default'] else ''} | {x['full_demo_rate']:.1f}x"
                         f"{full_demo_outcome(x.get('full_demo_failure') or '')} "
                         f"| {x['max_contacts']} | {x['penetration_median_mm']:.2f}, {x['penetration_max_mm']:.1f} mm "
                         f"| {bend} | {'yes' if x['stage1_nominal'] else 'no'} "
                         f"| {x['stage1_successes']} / {x['conditions']} ({x.get('stage1_diverged', '-')}) |")
        lines.append("")
    (OUT / "contact_params.md").write_text("\n".join(lines))
    print(f"wrote {RESULTS}, rate_vs_links.png, contact_params.md")


if __name__ == "__main__":   # the process pool re-imports this file in its workers
    main()
