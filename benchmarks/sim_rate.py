"""Simulator speed on one core, every backend in the same run (thesis section 2.4 analog).

Per backend: the real-time factor over stage 1 and over the full 15-move
demonstration (and its 1 s hold), beside the thesis's Drake simulator at 0.33 to 0.46x, the wall time of one
stage-1 episode including reset, and, over
the full demonstration, contacts and simulator rate per 5 ms control update
(thesis Fig. 2-3). Beside each rate, its ratio to the engine's yardstick (a fixed pure-engine loop, yardstick.py)
measured in the same run, and the host load before and after: figures from different days compare by those ratios.
Prints the figures and writes benchmarks/results/sim_rate.json,
contacts_<backend>.csv (every 5th update), contacts.png and rate_vs_contacts.png.
A run of a subset of the installed backends writes sim_rate_<backends>.json only, leaving the record of all three and
its figures as they are; --plot-only redraws the figures from sim_rate.json and the contact CSVs.
Usage: python benchmarks/sim_rate.py [--backend drake mujoco pybullet] [--episodes 5] [--plot-only] [--out FILE]
"""
import argparse
import json
import os
import platform
import time
from pathlib import Path

import numpy as np

import lacectl
from lacectl.controllers.demonstration import Demonstration
from lacectl.plots import pyplot, save

from yardstick import host_load, yardstick

ap = argparse.ArgumentParser()
ap.add_argument("--backend", nargs="+", default=sorted(lacectl.available_backends()))
ap.add_argument("--episodes", type=int, default=5)
ap.add_argument("--plot-only", action="store_true", help="redraw the figures from the stored results")
ap.add_argument("--out", help="write the record here instead, and nothing else (for a run on another engine version)")
args = ap.parse_args()
OUT = Path(__file__).parent / "results"
EVERY = 5       # the contact series is stored (and plotted) every 5th control update
if hasattr(os, "sched_setaffinity"):
    os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})   # one core


def measure(backend: str) -> dict:
    demo = Demonstration.load(f"{backend}-open-loop")
    stick = yardstick(backend)
    t = time.perf_counter()
    system = lacectl.make_system(backend)
    out = {"version": system.info.version, "timestep": system.info.timestep, "build_s": time.perf_counter() - t}
    for key, stage in (("stage1", 1), ("full_demo", "all")):
        best = None
        for _ in range(3):      # best of three: the machine's other work only ever slows a run down
            traj = lacectl.run_demonstration(system, demo, stage=stage)
            sim, wall = sum(traj.sim_time), sum(traj.wall_time)
            if best is None or wall < best["wall_s"]:
                best = {"sim_s": sim, "wall_s": wall, "real_time_factor": sim / wall,
                        "success": {str(k): v for k, v in traj.success.items()}}
        out[key] = best
    walls = []
    for ic in lacectl.load_condition_set("benchmark")[: args.episodes]:
        t = time.perf_counter()
        lacectl.run_demonstration(system, demo, ic, stage=1)
        walls.append(time.perf_counter() - t)
    out["stage1_episode_wall_s"] = {"mean": float(np.mean(walls)), "max": max(walls), "episodes": len(walls)}
    series = []
    lacectl.run_demonstration(system, demo, stage="all",
                              callback=lambda s: series.append((s.sim_time(), s.contacts(), time.perf_counter())))
    a = np.array(series)
    dt_sim, dt_wall = np.diff(a[:, 0]), np.diff(a[:, 2])
    keep = dt_sim > 0                                  # not across move boundaries
    rate, contacts = dt_sim[keep] / dt_wall[keep], a[1:, 1][keep]
    by = {int(c): float(np.median(rate[contacts == c])) for c in np.unique(contacts) if (contacts == c).sum() >= 20}
    out["contacts"] = {"max": int(a[:, 1].max()), "mean": float(a[:, 1].mean()),
                       "median_rate_by_contacts": by}
    out["series"] = a[:, :2]               # sim time, contacts: plotted, and saved every 5th update

    system.close()
    out["yardstick"] = stick
    for key in ("stage1", "full_demo"):
        out[key]["over_yardstick"] = out[key]["real_time_factor"] / stick["real_time_factor"]
    return out


def measure_all() -> dict:
    """Every backend asked for, in this run: their figures, printed as they come."""
    results = {"machine": platform.processor() or platform.machine(), "one_core": True, "load_before": host_load(),
               "backends": {}}
    for b in args.backend:
        results["backends"][b] = r = measure(b)
        print(f"{b} {r['version']}, timestep {r['timestep']} s, one core; yardstick "
              f"{r['yardstick']['real_time_factor']:.2f}x ({r['yardstick']['what']})")
        print(f"  stage 1:   {r['stage1']['sim_s']:.1f} s sim in {r['stage1']['wall_s']:.2f} s wall "
              f"= {r['stage1']['real_time_factor']:.1f}x real time ({r['stage1']['over_yardstick']:.3f} of the "
              f"yardstick)")
        print(f"  full demo: {r['full_demo']['sim_s']:.1f} s sim in {r['full_demo']['wall_s']:.2f} s wall "
              f"= {r['full_demo']['real_time_factor']:.1f}x real time ({r['full_demo']['over_yardstick']:.3f} of the "
              f"yardstick), success {r['full_demo']['success']}")
        print(f"  one stage-1 episode incl. reset: {r['stage1_episode_wall_s']['mean']:.2f} s mean, "
              f"{r['stage1_episode_wall_s']['max']:.2f} s max over {args.episodes}")
        print(f"  contacts over the full demo: max {r['contacts']['max']}, mean {r['contacts']['mean']:.1f}",
              flush=True)
    results["load_after"] = host_load()
    print(f"host load {results['load_before']} before, {results['load_after']} after")
    B = results["backends"]
    if {"pybullet", "mujoco"} <= set(B):
        ratio = B["mujoco"]["full_demo"]["real_time_factor"] / B["pybullet"]["full_demo"]["real_time_factor"]
        results["mujoco_over_pybullet_full_demo"] = ratio
        print(f"MuJoCo / PyBullet, full demo: {ratio:.1f}x (targets: MuJoCo >= 60x, PyBullet >= 2x, Drake >= 1x)")
    THESIS = (0.33, 0.46)       # the thesis's Drake simulator, x real time
    results["thesis_real_time_factor"] = THESIS
    for b, r in B.items():
        print(f"{b} over the thesis's simulator ({THESIS[0]} to {THESIS[1]}x): full demo "
              f"{r['full_demo']['real_time_factor'] / THESIS[1]:.1f}x to "
              f"{r['full_demo']['real_time_factor'] / THESIS[0]:.1f}x")

    return results


def plot() -> None:
    """contacts.png and rate_vs_contacts.png from sim_rate.json and contacts_<backend>.csv."""
    backends = json.loads((OUT / "sim_rate.json").read_text())["backends"]
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 3))
    for b in backends:
        series = np.loadtxt(OUT / f"contacts_{b}.csv", delimiter=",", skiprows=1)
        ax.plot(series[:, 0], series[:, 1], lw=1, label=b)
    ax.set(xlabel="sim time [s]", ylabel="contacts", title="Contacts during the full demonstration")
    ax.legend()
    save(fig, OUT / "contacts.png")
    fig, ax = plt.subplots(figsize=(6, 4))
    for b, r in backends.items():
        by = r["contacts"]["median_rate_by_contacts"]
        ax.plot([int(c) for c in by], list(by.values()), "o-", label=b)
    ax.set(xlabel="contacts", ylabel="simulator rate [x real time]", yscale="log",
           title="Rate against contacts over a full demonstration (one core)")
    ax.legend()
    save(fig, OUT / "rate_vs_contacts.png")
    print(f"wrote {OUT / 'contacts.png'} and rate_vs_contacts.png")


def main() -> None:
    results = measure_all()
    B = results["backends"]
    everything = set(B) == set(lacectl.available_backends()) and not args.out
    OUT.mkdir(exist_ok=True)
    path = Path(args.out) if args.out else OUT / (
        "sim_rate.json" if everything else f"sim_rate_{'_'.join(sorted(B))}.json")
    if everything:
        for b, r in B.items():
            np.savetxt(OUT / f"contacts_{b}.csv", r["series"][::EVERY], fmt=["%.3f", "%d"], delimiter=",",
                       header="sim_time_s,contacts", comments="")
    path.write_text(json.dumps(
        {**results, "backends": {b: {k: v for k, v in r.items() if k != "series"} for b, r in B.items()}}, indent=1))
    print(f"wrote {path}")
    if everything:
        plot()


if __name__ == "__main__":
    plot() if args.plot_only else main()
