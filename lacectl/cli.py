"""The lacectl command line: `lacectl demo`, ..."""
from __future__ import annotations

import argparse
import dataclasses
import errno
import json
import signal
import sys
import threading
import time
from contextlib import contextmanager

from pathlib import Path

import numpy as np

from lacectl import make_system
from lacectl.ais.dataset import DATASET_DEMONSTRATION, AISDataset, generate_dataset
from lacectl.controllers.demonstration import resolve_demonstration
from lacectl.controllers.mpc import AISMPC
from lacectl.errors import ConfigError, LacectlError
from lacectl.plots import plot_compare, plot_cost_trajectories
from lacectl.replay import export_replay
from lacectl.run.evaluation import (Results, build_demonstration_cost, evaluate, journal_paths, remove_journal,
                                    results_name)
from lacectl.run.executors import make_executor
from lacectl.run.feasibility import check_feasibility, demonstration_moves, write_joint_trajectory
from lacectl.run.journal import Interrupted, RunLock, interrupted
from lacectl.run.progress import Progress
from lacectl.run.rollout import rollout
from lacectl.run.tables import benchmark_table, thesis_row
from lacectl.run.trajectory import Trajectory
from lacectl.search import CMAPolicySearch, SearchConfig, recorded_backend
from lacectl.sim.backends import agreed_backend, backend_entry, backends_line
from lacectl.sim.frames import FrameRecorder
from lacectl.sim.inputs import InitialCondition
from lacectl.sim.arm_drive import JointLog
from lacectl.sim.scene import ROBOTS, SceneConfig
from lacectl.task.conditions import resolve_conditions, sample_conditions
from lacectl.task.cost import DemonstrationCost
from lacectl.task.knots import FIRST_THROW_LINK
from lacectl.task.randomization import Randomization, shipped_randomizations
from lacectl.task.success import FIRST_THROW_REACH, tie_numbers
from lacectl.task.task import STAGES, Task
from lacectl.text import console_text


def _stage(text):
    if text == "all":
        return text
    if text.isdigit() and int(text) in STAGES:
        return int(text)
    raise argparse.ArgumentTypeError(f"stage {text!r}: expected one of {sorted(STAGES)} or 'all'")


def _count(lo: int):
    """An argparse type: an integer >= lo (a count, or an index for lo = 0), refused before anything runs."""
    def parse(text):
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r}: expected an integer >= {lo}") from None
        if value < lo:
            raise argparse.ArgumentTypeError(f"{value}: expected an integer >= {lo}")
        return value
    return parse


def _positive(text):
    """An argparse type: a finite number > 0 (seconds, step sizes)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected a positive number") from None
    if not (np.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"{text}: expected a positive number")
    return value


def _known_backend(name) -> None:
    """An unknown --backend is an UnknownBackendError before anything is built or written."""
    if name is not None:
        backend_entry(name)


def _condition(args):
    """Condition --condition of the --conditions set (default: benchmark), or a ConfigError naming the valid range."""
    name = args.conditions or "benchmark"
    _, conds = resolve_conditions(name)
    if not 0 <= args.condition < len(conds):
        raise ConfigError(f"--condition {args.condition}: the {name} set has conditions 0 to {len(conds) - 1}")
    return conds[args.condition]


def _scene(args):
    """--scene's file (default: the built-in scene), carried by --robot's arms where the command has that option."""
    scene = SceneConfig.load(args.scene) if args.scene else SceneConfig()
    kind = getattr(args, "robot_kind", None)
    if kind is not None and kind != scene.robot.kind:
        scene = dataclasses.replace(scene, robot=dataclasses.replace(scene.robot, kind=kind))
    return scene


def _executor(args, backend: str):
    """The run's executor, decided once here from its options (--executor, --workers, --address, --scene) and
    opened as a context manager: the library functions it is passed to leave it open."""
    return make_executor(args.executor, args.workers, backend, _scene(args) if hasattr(args, "scene") else None,
                         args.address)


def _system_and_demonstration(args):
    """The demonstration and the backend it runs on (--backend, else the one it records), then the system."""
    _known_backend(args.backend)
    demo, backend = resolve_demonstration(args.demonstration or "open-loop", args.backend)
    return make_system(backend, _scene(args)), demo


def cmd_demo(args) -> int:
    t0 = time.perf_counter()
    if args.conditions is not None and args.condition is None:
        raise ConfigError(f"--conditions {args.conditions}: names a set; pick one of its conditions with "
                          f"--condition N (without both, the demonstration runs from the nominal condition)")
    system, demo = _system_and_demonstration(args)
    ic = InitialCondition.nominal() if args.condition is None else _condition(args)
    print(f"built the {system.info.backend} shoe in {time.perf_counter() - t0:.2f} s; "
          f"demonstration {demo.name!r}, initial condition {ic.label!r}")
    recorder = None
    if args.render:
        recorder = FrameRecorder(args.render, every=args.frame_every)
    joints = JointLog(system) if args.export_joints else None
    ends = demo.stage_ends(args.stage)
    policy = demo.policy(args.stage)

    class Narrated:
        def reset(self, obs, system):
            policy.reset(obs, system)

        def act(self, obs, t, system):
            if joints is not None:
                joints.move = t
            move = policy.act(obs, t, system)
            if t:
                _print_move_result(obs)
            print(f"move {t:2d} [stage {demo.stages[t]}] {console_text(move.name)}: "
                  f"left {_fmt(move.array[0])} right {_fmt(move.array[1])}", flush=True)
            return move

    hooks = [h for h in (recorder, joints) if h is not None]
    callback = None if not hooks else hooks[0] if len(hooks) == 1 else (lambda sys_: [h(sys_) for h in hooks])
    traj = rollout(system, Narrated(), ic, task=Task(ends), callback=callback,
                   pose_every=REPLAY_POSE_EVERY if args.save else None)
    if traj.moves:
        _print_move_result(traj.observations[-1])
    wall = time.perf_counter() - t0
    sim = sum(traj.sim_time)
    for stage, ok in traj.success.items():
        print(f"stage {stage} ({STAGES[stage].name}): {'SUCCESS' if ok else 'failed'}")
    if 2 in traj.success:
        n = tie_numbers(system, traj.observations[-1])
        print(f"  the laces' linking integral {n['linking']:+.2f} (a first throw needs |Lk| >= {FIRST_THROW_LINK}), "
              f"crossing {n['crossing_from_shoe_top_m']:.2f} m from the shoe top (at most {FIRST_THROW_REACH}); "
              f"the whole lace closed: {n['whole_lace']} (det {n['determinant']}, v2 {n['v2']}, v3 {n['v3']}); "
              f"axis-projection wrap (diagnostic): {'yes' if n['axis_wrap'] else 'no'}")
    if traj.failure:
        print(f"failure: {console_text(traj.failure)}")
    if traj.moves:
        f, x = int(np.argmax(traj.max_grip_force)), int(np.argmax(traj.max_joint_excess))
        print(f"largest gripper-lace normal force {traj.max_grip_force[f]:.0f} N (move {f}); lace joints at most "
              f"{traj.max_joint_excess[x]:.3f} rad past their limit (move {x})")
    print(f"{len(traj.moves)} moves, {sim:.1f} s simulated in {wall:.1f} s wall "
          f"({sim / max(wall, 1e-9):.1f}x real time)")
    if recorder is not None:
        recorder.capture(system)
        gif = recorder.write_gif()
        print(f"wrote {len(recorder.paths)} frames and {gif}")
    if joints is not None:
        print(joints.write(args.export_joints))
    if args.save:
        saved = traj.save(args.save)
        print(f"wrote {saved} (replay it: lacectl replay {saved} --html replay.html)")
    system.close()
    return 0      # it ran: the verdicts above are the result (a failed stage is not a failed command)


def cmd_feasibility(args) -> int:
    """Whether two arms can follow a demonstration's setpoints; a closed-loop one's moves come from a rollout."""
    _known_backend(args.backend)
    demo, backend = resolve_demonstration(args.demonstration or "open-loop", args.backend)
    ic = None if args.condition is None else _condition(args)
    moves, source = demonstration_moves(demo, args.stage, backend, _scene(args), ic)
    print(f"{console_text(demo.name)}: {source}; checking {args.robot} arms, {args.stride} control update(s) a step",
          flush=True)
    report = check_feasibility(_scene(args), moves, robot=args.robot, policy=demo.name, stride=args.stride)
    print(report.table())
    if args.out:
        Path(args.out).write_text(json.dumps(report.to_dict(), indent=1))
        print(f"wrote {args.out}")
    if args.export_joints:
        write_joint_trajectory(report, args.export_joints)
        print(f"wrote the arms' joint trajectory ({len(report.times)} steps, {report.times[-1]:.2f} s) to "
              f"{args.export_joints}{'' if report.feasible else '; NOT feasible throughout: do not replay it'}")
    return 0


def cmd_cost(args) -> int:
    conds = [InitialCondition.nominal()] + sample_conditions(args.samples, args.seed, "cost")
    demo, backend = resolve_demonstration(args.demonstration or "closed-loop", args.backend)
    out = Path(args.out)
    stem = out.with_suffix("") if out.suffix == ".npz" else out      # its journal: <stem>.episodes.jsonl
    with RunLock(stem.with_name(stem.name + ".lock"), f"--out {out}"), _resumable("--resume"), \
            _executor(args, backend) as ex:
        cost = build_demonstration_cost(demo, conds, args.stage, executor=ex, progress=Progress("demonstration runs"),
                                        journal=stem, resume=args.resume)
        written = cost.save(args.out)                 # with ".npz" added where --out lacks it
        remove_journal(stem)                          # the cost file holds what the runs were kept for
    print(f"wrote {written}: {cost.references.shape[0]} reference trajectories of "
          f"{cost.horizon} observations")
    return 0


REPLAY_POSE_EVERY = 0.05       # sim seconds between the poses a saved trajectory keeps for its replay

def cmd_benchmark(args) -> int:
    _known_backend(args.backend)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    _, backend = resolve_demonstration(args.policy[0], args.backend)
    set_name, _ = resolve_conditions(args.conditions)
    randomization = Randomization.resolve(args.randomize)
    randomized = None if randomization is None else (randomization.name, args.randomize_seed)
    with RunLock(out / ".lock", f"--out {out}"), _resumable("--resume"), _executor(args, backend) as ex:
        for spec in args.policy:
            demo, _ = resolve_demonstration(spec, backend)
            print(f"{demo.name} ({demo.kind}, {len(demo.policy(args.stage))} moves), stage {args.stage}, "
                  f"conditions {args.conditions}, {ex.name} executor with {ex.workers} workers", flush=True)
            stem = out / results_name(demo.name, args.stage, set_name, randomized)   # episodes: <stem>.episodes.jsonl
            res = evaluate(demo, args.conditions, stage=args.stage, executor=ex, keep_trajectories=args.keep,
                           pose_every=REPLAY_POSE_EVERY if args.keep else None, progress=Progress(), journal=stem,
                           resume=args.resume, randomization=randomization, seed=args.randomize_seed)
            res.to_json(stem.with_suffix(".json"))
            res.to_csv(stem.with_suffix(".csv"))
            rows.append((res, thesis_row(demo, res, args.stage)))
            print(f"  wrote {stem}.json and .csv", flush=True)
            if args.keep:          # written as the episodes finished
                print(f"  wrote {len(res.trajectories)} trajectories to {journal_paths(stem)[1]}/ "
                      f"(lacectl replay FILE --html OUT.html)", flush=True)
    table = benchmark_table(rows, backend, args.stage, args.conditions)
    (out / "table.md").write_text(table + "\n")
    print("\n" + table)
    return 0


def cmd_replay(args) -> int:
    traj = Trajectory.load(args.file)
    out = Path(args.html) if args.html else Path(args.file).with_suffix(".html")
    written = export_replay(traj, out, title=args.title, progress=Progress("tracks", ""))
    poses = traj.frames or traj.links
    verdicts = ", ".join(f"stage {s} {'SUCCESS' if ok else 'failed'}" for s, ok in traj.success.items()) or "no stage"
    print(f"wrote {written}: {len(traj.moves)} moves, {len(poses)} poses over {poses[-1].time - poses[0].time:.2f} s "
          f"({console_text(traj.meta.get('backend', '?'))}, {console_text(traj.meta.get('condition', '?'))}; "
          f"{verdicts}); open it in any browser")
    return 0


def cmd_search(args) -> int:
    config = SearchConfig(sigma0=args.sigma0, popsize=args.popsize, elitist=not args.no_elitist, seed=args.seed,
                          generations=args.generations, max_evaluations=args.max_evaluations,
                          max_wall_time=args.max_wall_time)
    _, backend = resolve_demonstration(args.policy, args.backend or (recorded_backend(args.out) if args.resume
                                                                     else None))
    with _executor(args, backend) as ex:
        search = CMAPolicySearch(args.policy, stage=args.stage, samples=args.samples,
                                 conditions=args.fixed_conditions, failure_penalty=args.penalty, executor=ex,
                                 config=config, out=args.out, only_stage=args.only_stage, cost=_search_cost(args.cost),
                                 branch_points=not args.from_reset, randomization=args.randomize,
                                 require_sound=args.require_sound)
        _search(search, args)
    out = Path(args.out)
    print(f"wrote {out / 'best.yaml'}, {out / 'mean.yaml'}, {out / 'history.csv'}, {out / 'convergence.png'}\n"
          f"judge it on the benchmark: lacectl benchmark --policy {out / 'best.yaml'} {out / 'mean.yaml'}")
    return 0


def _search_cost(cost: str):
    """--cost: 'default' (the shipped eq. 4.1 cost), 'throw' or 'throw:MARGIN' (the topological ThrowCost) or a
    cost file."""
    return cost if cost in ("default", "throw") or cost.startswith("throw:") else DemonstrationCost.load(cost)


def _search(search, args) -> None:
    """Run `search` with a progress bar over its generations."""
    print(f"CMA-ES on {search.demo.name} ({search.policy.kind}, {search.policy.vector.size} parameters), "
          f"stage {args.stage}, {args.samples if args.fixed_conditions is None else args.fixed_conditions} "
          f"conditions per candidate, population {args.popsize}, {search.executor.name} executor with "
          f"{search.executor.workers} workers; checkpoints in {args.out}", flush=True)
    bar = Progress("generations", "best fitness", stream=sys.stdout)

    def report(line):
        if line.startswith("stopped"):
            bar.close()
        else:
            bar(len(search.history), search.config.generations, search.best_f)
        bar.write(line)
    search.run(resume=args.resume, progress=report)


def cmd_dataset(args) -> int:
    _, backend = resolve_demonstration(args.demonstration or DATASET_DEMONSTRATION, args.backend)
    with _resumable(""), _executor(args, backend) as ex:               # the same command again resumes
        d = generate_dataset(args.out, args.demonstration, stage=args.stage, episodes=args.episodes, seed=args.seed,
                             action_range=args.action_range, cost_samples=args.cost_samples, executor=ex,
                             progress=Progress())
    print(f"wrote {args.out}: {d.episodes} episodes of {d.horizon} moves ({int(d.success.sum())} successful, "
          f"{int(d.usable.sum())} usable), {d.references.shape[0]} cost references")
    return 0


def cmd_train(args) -> int:
    from lacectl.ais.model import ModelConfig              # torch: loaded only for the commands that train
    from lacectl.ais.training import TrainConfig, Trainer, nstep_errors
    augment = [a for a in args.augment.split(",") if a] if args.augment else []
    config = TrainConfig(steps=args.steps, augment=augment, epochs=args.epochs, patience=args.patience,
                         lr=args.lr, batch_size=args.batch_size, seed=args.seed, device=args.device)
    config.validate()                             # the arguments, before the dataset is read
    data = AISDataset.load(args.data)
    mc = ModelConfig(horizon=data.horizon, latent=args.latent, hidden=[args.width] * args.depth)
    trainer = Trainer(data, args.out, config, mc)
    print(f"training a {trainer.n}-step AIS model (latent {mc.latent}, {args.depth} x {args.width} ReLU) on "
          f"{len(trainer.split['train'])} episodes ({len(trainer.train_w[0])} windows), validating on "
          f"{len(trainer.split['val'])}, on {trainer.device}; augment: {augment or 'none'}", flush=True)
    bar = Progress("epochs", "best validation loss", stream=sys.stdout, fmt="{:.4g}")

    def report(line):              # the trainer reports every 10th epoch, and when it stops
        if line.startswith("done"):
            bar.close()
        else:
            bar(len(trainer.history), config.epochs, trainer.best_val)
        bar.write(line)
    model = trainer.fit(resume=args.resume, progress=report)
    e = nstep_errors(model, data, trainer.split["test"])
    print("test n-step cost error: " + ", ".join(f"n={n}: {c:.3g}" for n, c in zip(e["n"], e["cost"])))
    return 0


def cmd_plot(args) -> int:
    if args.figure == "costs":
        res = {Path(r).stem: Results.from_json(r) for r in args.results}
        plot_cost_trajectories(res, args.out)
        print(f"wrote {args.out}")
        return 0
    if args.figure == "compare":
        if len(args.files) != 2:
            raise ConfigError(f"plot compare: expected two benchmark result JSON files, got {len(args.files)}"
                              f"{': ' + ', '.join(args.files) if args.files else ''}")
        a, b = (Results.from_json(f) for f in args.files)
        labels = [a.policy, b.policy] if a.policy != b.policy else [Path(f).stem for f in args.files]
        plot_compare(a, b, args.out, labels=labels)
        print(f"A = {labels[0]}: {a.successes()} / {a.n}; B = {labels[1]}: {b.successes()} / {b.n}; wrote {args.out}")
        return 0
    if args.figure == "predicted":
        from lacectl.ais.figures import predicted_figure   # torch, as below
        cond = _condition(args)                       # the arguments first, before any file is read
        data = AISDataset.load(args.data)
        mpc = AISMPC.from_checkpoint(args.models[0], horizon=data.horizon, demonstration=data.meta["demonstration"])
        with _executor(args, agreed_backend(dataset=data.meta.get("backend", ""))) as ex:
            d, corr = predicted_figure(mpc, Path(args.models[0]).name, cond, data.cost, ex, args.n, args.seed,
                                       args.out)
        print(f"{args.n} sequences: correlation of predicted and true cost {corr:.3f}; the MPC's plan: predicted "
              f"{d['mpc_predicted']:.4g}, true {d['mpc_true']:.4g} (random: true median {np.median(d['true']):.4g}, "
              f"min {np.min(d['true']):.4g}); wrote {args.out}")
        return 0
    from lacectl.ais.figures import nstep_figure
    for label, e in nstep_figure(args.models, AISDataset.load(args.data), args.out).items():
        print(label + ": " + ", ".join(f"n={n}: {c:.3g}" for n, c in zip(e["n"], e["cost"])))
    print(f"wrote {args.out}")
    return 0


def _fmt(a):
    return "(" + ", ".join(f"{v:+.3f}" for v in a) + ")"


def _print_move_result(obs):
    p = obs.gripper_positions
    print(f"         -> t = {obs.time:5.2f} s, grippers at {_fmt(p[0])} {_fmt(p[1])}, "
          f"{obs.contacts} contacts", flush=True)


class _Help(argparse.HelpFormatter):
    """Help that shows each option's default where it has one and its text does not already say it."""

    def _get_help_string(self, action):
        text = action.help or ""
        shown = action.default is not None and action.default is not False and action.default != argparse.SUPPRESS
        if action.option_strings and shown and "default" not in text:
            d = " ".join(map(str, action.default)) if isinstance(action.default, list) else action.default
            text += f" (default: {d})"
        return text


STAGE_HELP = ", ".join(f"{k} ({v.name})" for k, v in STAGES.items()) + " or all (every stage)"
SCENE_HELP = ("a shipped scene (pinch: fingers that squeeze with 10 N, for pinch grasps) or a scene YAML file "
              "(default: the built-in scene)")
ROBOT_HELP = ("what carries the grippers: floating (the thesis's floating grippers) or iiwa (two KUKA iiwa 14 arms, "
              "docs/arms.md; on every engine) (default: the scene's, floating)")
RANDOMIZE_HELP = (f"randomize each episode's physics, shoe and camera within the ranges of a shipped "
                  f"randomization ({', '.join(shipped_randomizations())}) or a YAML file of ranges")


def _executor_options(p):
    p.add_argument("--executor", default="process", choices=["serial", "process", "ray"],
                   help="where episodes run: serial (this process), process (worker processes) or ray")
    p.add_argument("--workers", type=_count(1), default=None,
                   help="worker processes or Ray actors (default: all cores)")
    p.add_argument("--address", default=None, help="a running Ray cluster's address (with --executor ray)")


CONDITIONS_HELP = ("condition set: benchmark, heldout, a YAML file (lacectl.write_condition_set writes one), "
                   "N (the first N of the benchmark) or sample:N:SEED (N fresh draws from SEED)")


def build_parser() -> argparse.ArgumentParser:
    backend_help = ("physics backend (default: the one the demonstration, dataset or checkpoint records, else "
                    f"pybullet); installed: {backends_line()}")
    ap = argparse.ArgumentParser(prog="lacectl", description="Robotic shoe tying: simulate, evaluate, optimize.")
    sub = ap.add_subparsers(dest="command", required=True)
    d = sub.add_parser("demo", formatter_class=_Help, help="run the human demonstration and print each move and every "
                                                           "stage's verdict "
                       "(exit status 0 whenever it ran, whatever the verdicts)")
    d.add_argument("--backend", default=None, help=backend_help)
    d.add_argument("--stage", type=_stage, default="all", help=STAGE_HELP)
    d.add_argument("--condition", type=_count(0), default=None, help="index into the condition set (default: nominal)")
    d.add_argument("--conditions", default=None, help="the set --condition picks from (default: benchmark); "
                   + CONDITIONS_HELP)
    d.add_argument("--demonstration", default=None, help="built-in name or YAML file")
    d.add_argument("--scene", default=None, help=SCENE_HELP)
    d.add_argument("--robot", dest="robot_kind", choices=ROBOTS, default=None, help=ROBOT_HELP)
    d.add_argument("--export-joints", default=None, metavar="FILE", help="with arms: write each arm's commanded "
                   "joint positions and rates and the gripper widths at the control rate, as CSV (docs/arms.md)")
    d.add_argument("--render", default=None, metavar="DIR", help="write PNG frames and demo.gif into DIR")
    d.add_argument("--frame-every", type=_positive, default=0.2, help="sim seconds between frames")
    d.add_argument("--save", default=None, metavar="FILE", help="write the episode as a trajectory file "
                   "(.npz; replay it with lacectl replay FILE --html OUT.html)")
    d.set_defaults(func=cmd_demo)
    fe = sub.add_parser("feasibility", formatter_class=_Help, help="can two arms (iiwa) follow a demonstration? per "
                        "move: tracking, joint-limit and speed margins, manipulability, the arms' clearance")
    fe.add_argument("--demonstration", default=None, help="built-in name or YAML file (default: open-loop)")
    fe.add_argument("--backend", default=None, help=backend_help + "; only a closed-loop demonstration runs on it")
    fe.add_argument("--stage", type=_stage, default="all", help=STAGE_HELP)
    fe.add_argument("--condition", type=_count(0), default=None, help="closed loop: the rollout's condition "
                    "(default: nominal)")
    fe.add_argument("--conditions", default=None, help="the set --condition picks from; " + CONDITIONS_HELP)
    fe.add_argument("--scene", default=None, help=SCENE_HELP)
    fe.add_argument("--robot", default="iiwa14", help="a robot in lacectl/data/robots, or its YAML file")
    fe.add_argument("--stride", type=_count(1), default=4, help="control updates per IK step (1: every update)")
    fe.add_argument("--out", default=None, metavar="FILE", help="write the report as JSON")
    fe.add_argument("--export-joints", default=None, metavar="FILE", help="write the arms' joint positions, rates "
                    "and gripper widths, a row per IK step, as CSV (docs/arms.md)")
    fe.set_defaults(func=cmd_feasibility)
    c = sub.add_parser("cost", formatter_class=_Help, help="build the demonstration cost (eq. 4.1) from successful "
                                                           "demonstration runs")
    c.add_argument("--backend", default=None, help=backend_help)
    c.add_argument("--stage", type=_stage, default=1, help=STAGE_HELP)
    c.add_argument("--samples", type=_count(0), default=30, help="sampled initial conditions to run, besides the "
                                                                 "nominal one")
    c.add_argument("--seed", type=int, default=0, help="seed of the sampled conditions")
    c.add_argument("--demonstration", default=None, help="open-loop, closed-loop (default), a built-in name or file")
    c.add_argument("--scene", default=None, help=SCENE_HELP)
    c.add_argument("--out", default="demonstration_cost.npz", help="the cost file to write (.npz)")
    c.add_argument("--resume", action="store_true", help="continue an interrupted run: the runs in its journal "
                   "(OUT without .npz, plus .episodes.jsonl; their trajectories beside it) are not run again")
    _executor_options(c)
    c.set_defaults(func=cmd_cost)
    b = sub.add_parser("benchmark", formatter_class=_Help, help="success of policies over a condition set (thesis "
                                                                "Table 3.1)")
    b.add_argument("--policy", nargs="+", default=["open-loop", "closed-loop"],
                   help="open-loop, closed-loop, a built-in demonstration name or a YAML file (several: one row each)")
    b.add_argument("--stage", type=_stage, default=1, help=STAGE_HELP)
    b.add_argument("--conditions", default="benchmark", help=CONDITIONS_HELP)
    b.add_argument("--backend", default=None, help=backend_help)
    b.add_argument("--scene", default=None, help=SCENE_HELP)
    b.add_argument("--robot", dest="robot_kind", choices=ROBOTS, default=None, help=ROBOT_HELP)
    b.add_argument("--out", default="benchmark-results", help="folder for the JSON, CSV and table files")
    b.add_argument("--keep", action="store_true", help="also write each episode's trajectory (.npz, for lacectl "
                   "replay) into OUT/<policy>-stage<S>-<conditions>-trajectories/")
    b.add_argument("--resume", action="store_true", help="continue an interrupted benchmark: the episodes in its "
                   "journal, OUT/<policy>-stage<S>-<conditions>.episodes.jsonl, are not run again")
    b.add_argument("--randomize", default=None, metavar="NAME|FILE", help=RANDOMIZE_HELP + "; condition i's draw "
                   "from (--randomize-seed, 0, i). Results are named ...-randomized-NAME-SEED")
    b.add_argument("--randomize-seed", type=int, default=0, help="seed of the --randomize draws")
    _executor_options(b)
    b.set_defaults(func=cmd_benchmark)
    r = sub.add_parser("replay", formatter_class=_Help, help="a saved trajectory as a 3-D replay: one self-contained "
                                                             "HTML file (meshcat)")
    r.add_argument("file", help="a trajectory file (lacectl demo --save, lacectl benchmark --keep)")
    r.add_argument("--html", default=None, metavar="OUT", help="the HTML file to write (default: FILE with .html)")
    r.add_argument("--title", default=None, help="the page's title")
    r.set_defaults(func=cmd_replay)
    s = sub.add_parser("search", formatter_class=_Help, help="CMA-ES policy search for robustness over initial "
                                                             "conditions (thesis ch. 4)")
    s.add_argument("--policy", default="open-loop", help="open-loop, closed-loop, a demonstration name or file")
    s.add_argument("--stage", type=_stage, default=1, help=STAGE_HELP)
    s.add_argument("--samples", type=_count(1), default=4, help="initial conditions per candidate, fresh each "
                                                                "generation")
    s.add_argument("--fixed-conditions", default=None, help="a fixed training set instead; " + CONDITIONS_HELP)
    s.add_argument("--generations", type=_count(1), default=10, help="CMA-ES generations to run")
    s.add_argument("--max-evaluations", type=_count(1), default=None, help="stop after this many episodes")
    s.add_argument("--max-wall-time", type=_positive, default=None, help="stop after this many seconds")
    s.add_argument("--popsize", type=_count(2), default=20, help="candidates per generation")
    s.add_argument("--sigma0", type=_positive, default=0.02, help="CMA-ES's initial step size, in the policy's units")
    s.add_argument("--no-elitist", action="store_true", help="plain (mu/mu_w, lambda) selection")
    s.add_argument("--penalty", type=float, default=0.0, help="added to the fitness per failed episode")
    s.add_argument("--cost", default="default", help="the fitness's cost: default: eq. 4.1 against the "
                   "shipped references of the backend and stage; throw: topological, the first throw's linking "
                   "integral and distance to the shoe top; throw:MARGIN: the same asking MARGIN (0 to 1) more than "
                   "the check, |Lk| >= (1 + MARGIN) 0.75 and a crossing within (1 - MARGIN) 0.15 m, so ties that pass "
                   "by a hair still score; or a cost file from `lacectl cost`")
    s.add_argument("--require-sound", action="store_true", help="count an episode past 100 N on a lace or 0.05 rad "
                   "past a lace joint limit as failed (the --penalty applies)")
    s.add_argument("--only-stage", action="store_true", help="search only --stage's own moves, the earlier stages "
                   "kept as the demonstration has them and run once per condition (a branch point) for all its "
                   "candidates; conditions where they fail are reported, not searched on")
    s.add_argument("--from-reset", action="store_true", help="with --only-stage: run every candidate from reset "
                   "instead of from the branch points (the same fitness on MuJoCo, slower)")
    s.add_argument("--randomize", default=None, metavar="NAME|FILE", help=RANDOMIZE_HELP + "; each generation's "
                   "condition j under its own draw, from (--seed, generation + 1, j), the same for every candidate")
    s.add_argument("--seed", type=int, default=0, help="seed of CMA-ES, of the sampled conditions and of the "
                   "--randomize draws")
    s.add_argument("--backend", default=None, help=backend_help)
    s.add_argument("--scene", default=None, help=SCENE_HELP)
    s.add_argument("--out", default="search", help="folder for checkpoint, history, plot and best policy")
    s.add_argument("--resume", action="store_true", help="continue the search checkpointed in --out (its "
                   "checkpoint.npz: plain arrays that replay pycma's state, never a pickle)")
    _executor_options(s)
    s.set_defaults(func=cmd_search)
    ds = sub.add_parser("dataset", formatter_class=_Help, help="AIS dataset: episodes around a demonstration (thesis "
                                                               "5.4)")
    ds.add_argument("--demonstration", default=None,
                    help="an open-loop demonstration (default: BACKEND-open-loop-sparse7)")
    ds.add_argument("--stage", type=_stage, default=1, help=STAGE_HELP)
    ds.add_argument("--episodes", type=_count(1), default=400, help="episodes to run")
    ds.add_argument("--seed", type=int, default=0, help="seed of the conditions and moves drawn")
    ds.add_argument("--action-range", type=float, default=0.01, help="moves drawn within this of the demonstration's "
                                                                     "[m]")
    ds.add_argument("--cost-samples", type=_count(0), default=30, help="sampled conditions for the cost's references")
    ds.add_argument("--backend", default=None, help=backend_help)
    ds.add_argument("--scene", default=None, help=SCENE_HELP)
    ds.add_argument("--out", default="ais-dataset.npz", help="the dataset file; rerun to resume (the "
                    "episodes so far are in OUT.episodes.jsonl)")
    _executor_options(ds)
    ds.set_defaults(func=cmd_dataset)
    tr = sub.add_parser("train", formatter_class=_Help, help="train the AIS model on n-step losses (thesis 5.5, "
                                                             "Appendix A)")
    tr.add_argument("--data", default="ais-dataset.npz", help="the dataset (lacectl dataset writes it)")
    tr.add_argument("--steps", type=_count(1), default=7, help="n of the n-step loss (1: equation error)")
    tr.add_argument("--augment", default="", help="comma-separated: action, translation")
    tr.add_argument("--epochs", type=_count(1), default=300, help="epochs at most")
    tr.add_argument("--patience", type=_count(1), default=40, help="stop after this many epochs without a better "
                    "validation loss")
    tr.add_argument("--lr", type=_positive, default=1e-4, help="Adam's learning rate")
    tr.add_argument("--batch-size", type=_count(1), default=32, help="windows per batch")
    tr.add_argument("--latent", type=_count(1), default=100, help="size of the latent state z")
    tr.add_argument("--width", type=_count(1), default=100, help="units per hidden layer")
    tr.add_argument("--depth", type=_count(1), default=3, help="hidden layers")
    tr.add_argument("--seed", type=int, default=0, help="seed of the split, the initial weights and the batches")
    tr.add_argument("--device", default="auto", help="auto (CUDA where present), cpu, cuda, cuda:N or mps")
    tr.add_argument("--out", default="ais-model", help="folder for checkpoints, curves and the best model")
    tr.add_argument("--resume", action="store_true", help="continue the training checkpointed in --out")
    tr.set_defaults(func=cmd_train)
    pl = sub.add_parser("plot", formatter_class=_Help, help="figures: nstep (thesis Fig. 5-2), costs (Figs. 5-3/5-4), "
                                                            "predicted (Fig. 5-5), "
                        "compare (two benchmark results side by side)")
    pl.add_argument("figure", choices=["nstep", "costs", "predicted", "compare"], help="which figure")
    pl.add_argument("files", nargs="*", help="compare: two benchmark result JSON files (lacectl benchmark writes them)")
    pl.add_argument("--data", default="ais-dataset.npz", help="nstep, predicted: the AIS dataset")
    pl.add_argument("--models", nargs="+", default=["ais-model"], help="model folders or best.pt files")
    pl.add_argument("--results", nargs="+", default=[], help="costs: evaluation JSON files with step costs")
    pl.add_argument("--conditions", default="heldout", help="predicted: " + CONDITIONS_HELP)
    pl.add_argument("--condition", type=_count(0), default=0, help="predicted: which condition")
    pl.add_argument("--n", type=_count(1), default=100, help="predicted: random move sequences")
    pl.add_argument("--seed", type=int, default=0, help="predicted: seed of the random sequences")
    pl.add_argument("--out", default="figure.png", help="the image file to write")
    _executor_options(pl)
    pl.set_defaults(func=cmd_plot)
    return ap


def _interruptible(func, args) -> int:
    """Run a command so that SIGINT and SIGTERM end it with one line, not a traceback: what it kept and how to
    continue (Interrupted.kept), exit status 128 + the signal's number (130 for Ctrl-C, 143 for SIGTERM)."""
    if threading.current_thread() is not threading.main_thread():
        return func(args)

    def stop(signum, frame):
        for s in (signal.SIGINT, signal.SIGTERM):       # once: the run now closes its workers and files
            signal.signal(s, signal.SIG_IGN)
        raise Interrupted(signum=signum)
    old = {s: signal.signal(s, stop) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        return func(args)
    except KeyboardInterrupt as e:
        sys.unraisablehook = _after_interrupt
        signum = getattr(e, "signum", signal.SIGINT)
        kept = getattr(e, "kept", "") or (f"what it checkpointed in {args.out} is kept; continue with the same command "
                                          f"and --resume" if getattr(args, "resume", None) is not None else
                                          "nothing was kept")
        print(f"lacectl: interrupted ({signal.Signals(signum).name}): {kept}", file=sys.stderr)
        return 128 + signum
    finally:
        for s, handler in old.items():
            signal.signal(s, handler)


def _after_interrupt(unraisable) -> None:
    """Say nothing of a destructor failing once the run is interrupted: the signal may have landed inside a
    constructor (pybullet's BulletClient.__init__ is one), and the half-built object's __del__ then fails."""


@contextmanager
def _resumable(how: str):
    """An interrupted run's line says how to continue it: the same command with `how` (e.g. '--resume')."""
    try:
        yield
    except Interrupted as e:
        if not e.kept:
            raise
        raise interrupted(e, f"{e.kept}; continue with the same command{' and ' + how if how else ''}") from None


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return _interruptible(args.func, args)
    except LacectlError as e:      # bad input; anything else is a bug and keeps its traceback
        print(f"lacectl: error: {e}", file=sys.stderr)
        return 2
    except OSError as e:           # the operating system refused a file or folder: say which and why
        print(f"lacectl: error: {os_error_text(e)}", file=sys.stderr)
        return 2
    except MemoryError:
        print("lacectl: error: out of memory: the run asks for more memory than this machine has "
              "(fewer conditions, episodes or links?)", file=sys.stderr)
        return 2


OS_ERROR_CAUSES = {errno.EEXIST: "exists and is not a folder", errno.ENOTDIR: "a part of the path is not a folder",
                   errno.EACCES: "permission denied", errno.EPERM: "not permitted here",
                   errno.ENOSPC: "no space left on the device", errno.EROFS: "on a read-only file system"}


def os_error_text(e: OSError) -> str:
    """'<path>: <what>' for an OSError (the path it names, else its own text)."""
    cause = OS_ERROR_CAUSES.get(e.errno, e.strerror or type(e).__name__)
    return f"{e.filename}: {cause}" if e.filename else f"{cause} ({e})"


if __name__ == "__main__":
    sys.exit(main())
