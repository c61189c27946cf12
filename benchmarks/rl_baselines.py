"""Model-free RL beside the thesis's methods: PPO and SAC (Stable-Baselines3) on stage 1, judged on the 100
held-out conditions on MuJoCo and on PyBullet, like the open-loop demonstration, CMA-ES and AIS-MPC.

Training: `lacectl/Shoe-v0` on MuJoCo, residual actions (`action_mode="residual"`: +-1 is +-5 cm around each
entry of the demonstration's 4 moves), the env's reward (minus the demonstration cost, as CMA-ES's objective),
observations normalized by VecNormalize (its running mean and variance are part of the policy), one env and one
torch thread a run, fresh random conditions every episode (never the held-out ones). Episode budget
`--episodes`, capped by `--max-minutes` of training wall time; both are recorded with what was spent. Every
`--checkpoint-every` episodes the run saves out/<algo>/checkpoint.zip (SB3), vecnormalize.pkl, SAC's replay
buffer and state.json: rerun the same command to resume after a kill (a resumed run is not bitwise an
uninterrupted one: the env generator restarts from a seed derived from the episode count). Every
`--eval-every` episodes the deterministic policy is scored on 20 validation conditions (sample:20:20240620,
disjoint from the held-out set): the learning curve.
Then each trained policy (its deterministic actor exported as lacectl.envs.AgentPolicy, out/<algo>/policy.npz)
and the baselines (open-loop demonstration; CMA-ES open-loop n = 4 mean from benchmarks/results/search) are
evaluated on the held-out set on both backends, cached as out/<name>-heldout-<backend>.json.
Writes out/rl_baselines.json and out/learning_curves.png; prints the table.

SB3 .zip checkpoints hold pickles: resume only from your own. policy.npz is plain arrays (lacectl.files).
Usage: python benchmarks/rl_baselines.py [--algo ppo sac] [--episodes 20000] [--max-minutes 40] [--seed 0]
       [--phase train|evaluate|all] [--workers 2] [--envs 1]
"""
from __future__ import annotations

import argparse
import csv
import json
import subprocess
import time
from pathlib import Path

import numpy as np

from judged import policy_file, stamp, still_valid

ROOT = Path(__file__).resolve().parent.parent
OUT = ROOT / "benchmarks" / "results" / "rl"
VALIDATION = "sample:20:20240620"
CMAES = ROOT / "benchmarks" / "results" / "search" / "open-loop-n4" / "mean.yaml"
STEPS_PER_EPISODE = 4
REWARD_FLOOR = -100.0        # a blown-up state's -1e6 would swamp the critics; counted in the JSON


def hyperparameters(algo: str, envs: int = 1) -> dict:
    """PPO collects n_steps per sub-env; SAC keeps one gradient step per transition whatever the sub-envs."""
    if algo == "ppo":
        return {"n_steps": 256, "batch_size": 64, "n_epochs": 10, "learning_rate": 3e-4, "gamma": 0.99,
                "gae_lambda": 0.95, "clip_range": 0.2, "ent_coef": 0.0,
                "policy_kwargs": {"net_arch": [64, 64], "log_std_init": -1.0}}
    if algo == "sac":
        return {"buffer_size": 100_000, "learning_starts": 400, "batch_size": 256, "learning_rate": 3e-4,
                "gamma": 0.99, "tau": 0.005, "train_freq": 4, "gradient_steps": 4 * envs,
                "policy_kwargs": {"net_arch": [256, 256]}}
    raise SystemExit(f"--algo {algo!r}: expected ppo or sac")


def git_state() -> dict:
    def run(*cmd):
        try:
            return subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=30).stdout.strip()
        except (OSError, subprocess.SubprocessError):
            return ""
    sim = run("git", "status", "--porcelain", "--", "lacectl/sim", "backends", "lacectl/task", "lacectl/run",
              "lacectl/data")
    return {"commit": run("git", "rev-parse", "HEAD"), "uncommitted_sim_changes": bool(sim),
            "uncommitted_paths": sim.splitlines(),
            "sim_diff_sha1": run("bash", "-c", "git diff -- lacectl/sim backends lacectl/task lacectl/run "
                                               "lacectl/data | sha1sum | cut -c1-12") if sim else ""}


def make_env(seed: int, log: list | None = None):
    import gymnasium
    from gymnasium.wrappers import TransformReward
    from stable_baselines3.common.monitor import Monitor
    import lacectl.envs  # noqa: F401
    env = gymnasium.make("lacectl/Shoe-v0", backend="mujoco", stage=1, action_mode="residual")
    env = Monitor(TransformReward(env, lambda r: max(r, REWARD_FLOOR)), info_keywords=("is_success",))
    env.reset(seed=seed)
    return env


class Curve:
    """Per training episode (return, success) and validation points, appended to CSVs that survive a resume."""

    def __init__(self, folder: Path):
        self.episodes_csv, self.validation_csv = folder / "episodes.csv", folder / "validation.csv"
        self.episodes = self._read(self.episodes_csv)
        self.validation = self._read(self.validation_csv)

    @staticmethod
    def _read(path):
        if not path.exists():
            return []
        with open(path) as f:
            return [{k: float(v) for k, v in row.items()} for row in csv.DictReader(f)]

    @staticmethod
    def _append(path, row):
        new = not path.exists()
        with open(path, "a", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(row))
            if new:
                w.writeheader()
            w.writerow(row)

    def episode(self, row):
        self.episodes.append(row)
        self._append(self.episodes_csv, row)

    def point(self, row):
        self.validation.append(row)
        self._append(self.validation_csv, row)


def validate(model, venv, env, conditions) -> dict:
    """Deterministic policy on the validation conditions, through the env (MuJoCo)."""
    from lacectl.envs import AgentPolicy
    policy = AgentPolicy.from_sb3(model, env, obs_rms=venv.obs_rms, clip_obs=venv.clip_obs, epsilon=venv.epsilon)
    succ, costs = 0, []
    for c in conditions:
        obs, _ = env.reset(options={"condition": c})
        done = False
        while not done:
            obs, r, done, _, info = env.step(policy.action(obs))
        succ += bool(info["is_success"])
        costs.append(-r)
    return {"successes": succ, "n": len(conditions), "mean_final_cost": float(np.mean(costs))}


def train(algo: str, args) -> dict:
    import torch
    import stable_baselines3 as sb3
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecNormalize
    from lacectl.envs import AgentPolicy
    from lacectl.task.conditions import resolve_conditions
    torch.set_num_threads(args.threads)
    folder = OUT / algo
    folder.mkdir(parents=True, exist_ok=True)
    state_path = folder / "state.json"
    state = json.loads(state_path.read_text()) if state_path.exists() else {
        "algo": algo, "seed": args.seed, "episodes": 0, "timesteps": 0, "train_wall_s": 0.0, "validation_s": 0.0,
        "floored_rewards": 0, "diverged_episodes": 0, "hyperparameters": hyperparameters(algo, args.envs),
        "envs": args.envs, "sessions": []}
    if state["episodes"] >= args.episodes:
        print(f"== {algo}: done ({state['episodes']} episodes)", flush=True)
        return state
    resume = (folder / "checkpoint.zip").exists()
    env_seed = args.seed * 1_000_003 + state["episodes"]          # a resumed run draws new conditions
    fns = [lambda i=i: make_env(env_seed + 7919 * i) for i in range(args.envs)]
    raw = SubprocVecEnv(fns) if args.envs > 1 else DummyVecEnv(fns)
    cls = getattr(sb3, algo.upper())
    if resume:
        venv = VecNormalize.load(str(folder / "vecnormalize.pkl"), raw)
        model = cls.load(folder / "checkpoint.zip", env=venv, device="cpu")
        if algo == "sac" and (folder / "replay_buffer.pkl").exists():
            model.load_replay_buffer(folder / "replay_buffer.pkl")
    else:
        venv = VecNormalize(raw, norm_obs=True, norm_reward=False, clip_obs=10.0)
        model = cls("MlpPolicy", venv, seed=args.seed, device="cpu", verbose=0, **hyperparameters(algo, args.envs))
    venv.training = True
    curve = Curve(folder)
    val_env = make_env(0).unwrapped
    _, val_conds = resolve_conditions(VALIDATION)
    session = {"started": time.strftime("%Y-%m-%d %H:%M:%S"), "resumed_at_episode": state["episodes"],
               **git_state()}
    state["sessions"].append(session)
    t_session = time.perf_counter()

    class Log(BaseCallback):
        def _on_step(self) -> bool:
            for info, done in zip(self.locals["infos"], self.locals["dones"]):
                if done and "episode" in info:
                    state["episodes"] += 1
                    state["diverged_episodes"] += int(bool(info.get("diverged")))
                    curve.episode({"episode": state["episodes"], "timesteps": self.num_timesteps,
                                   "return": float(info["episode"]["r"]),
                                   "success": float(bool(info.get("is_success"))),
                                   "wall_s": round(state["train_wall_s"] + time.perf_counter() - t_chunk, 2)})
            for r in np.atleast_1d(self.locals.get("rewards", [])):
                state["floored_rewards"] += int(r <= REWARD_FLOOR)
            return True

    def point():
        t = time.perf_counter()
        v = validate(model, venv, val_env, val_conds)
        state["validation_s"] += time.perf_counter() - t
        curve.point({"episode": state["episodes"], "successes": v["successes"], "n": v["n"],
                     "mean_final_cost": round(v["mean_final_cost"], 5),
                     "train_wall_s": round(state["train_wall_s"], 1)})
        print(f"  {algo}: {state['episodes']} episodes, {state['train_wall_s'] / 60:.1f} min: validation "
              f"{v['successes']}/{v['n']}, mean final cost {v['mean_final_cost']:.3f}; last 200 training episodes "
              f"{np.mean([e['success'] for e in curve.episodes[-200:]] or [0]):.2f} successes", flush=True)

    if not curve.validation:
        point()
    chunk = args.checkpoint_every * STEPS_PER_EPISODE
    if algo == "ppo":
        n = model.n_steps * args.envs
        chunk = max(n, chunk // n * n)
    print(f"== {algo}: {'resuming at' if resume else 'from'} {state['episodes']} episodes, budget {args.episodes} "
          f"episodes or {args.max_minutes} min", flush=True)
    while state["episodes"] < args.episodes and state["train_wall_s"] < args.max_minutes * 60:
        t_chunk = time.perf_counter()
        model.learn(total_timesteps=chunk, reset_num_timesteps=False, callback=Log())
        state["train_wall_s"] += time.perf_counter() - t_chunk
        state["timesteps"] = int(model.num_timesteps)
        model.save(folder / "checkpoint.zip")
        venv.save(str(folder / "vecnormalize.pkl"))
        if algo == "sac":
            model.save_replay_buffer(folder / "replay_buffer.pkl")
        if state["episodes"] >= state.setdefault("next_validation", args.eval_every):
            point()
            state["next_validation"] = (state["episodes"] // args.eval_every + 1) * args.eval_every
        state["episodes_per_s"] = round(state["episodes"] / state["train_wall_s"], 3)
        state_path.write_text(json.dumps(state, indent=1))
    if curve.validation[-1]["episode"] != state["episodes"]:
        point()
    policy = AgentPolicy.from_sb3(model, val_env, obs_rms=venv.obs_rms, clip_obs=venv.clip_obs,
                                  epsilon=venv.epsilon, name=f"{algo}-residual")
    policy.meta.update({"episodes": state["episodes"], "seed": args.seed})
    policy.save(folder / "policy.npz")
    session["wall_s"] = round(time.perf_counter() - t_session, 1)
    state["episodes_per_s"] = round(state["episodes"] / max(state["train_wall_s"], 1e-9), 3)
    state_path.write_text(json.dumps(state, indent=1))
    venv.close()
    val_env.close()
    print(f"== {algo}: {state['episodes']} episodes in {state['train_wall_s'] / 60:.1f} min "
          f"({state['episodes_per_s']} episodes/s)", flush=True)
    return state


def heldout(name, make_policy, backend, pool_for, conditions, source) -> dict:
    """Successes of a policy on the 100 held-out conditions on `backend`, cached in
    OUT/<name>-heldout-<backend>.json with the sha1 of the policy's file (`source`): a cache of another version of
    that file is evaluated again, not reused (the CMA-ES row once kept the runs of a policy searched again since)."""
    from lacectl.run.evaluation import Results, evaluate
    label = "heldout" if conditions == "heldout" else "".join(c if c.isalnum() else "_" for c in conditions)
    path = OUT / f"{name}-{label}-{backend}.json"
    if not still_valid(path, source):
        policy, task = make_policy()
        res = evaluate(policy, conditions, stage=1, task=task, backend=backend, executor=pool_for(backend),
                       name=name)
        res.to_json(path)
        data = json.loads(path.read_text())
        data["provenance"] = {"evaluated": time.strftime("%Y-%m-%d %H:%M:%S"), **git_state()}
        path.write_text(json.dumps(data, indent=1))
        stamp(path, source)
    data = json.loads(path.read_text())
    s = data["summary"]
    res = Results.from_json(path)
    sound = sum(e.succeeded and e.sound for e in res.episodes)     # lifted within 100 N and 0.05 rad past a limit
    print(f"  {name} on {backend}: {s['successes']}/{s['episodes']} on {label} ({sound} of them sound), mean final "
          f"cost {s['mean_final_cost']:.4g}, {s['wall_time_s']:.0f} s", flush=True)
    return {"successes": s["successes"], "sound_successes": sound, "episodes": s["episodes"],
            "mean_final_cost": s["mean_final_cost"], "max_grip_force_N": s.get("max_grip_force_N"),
            "eval_wall_s": s["wall_time_s"], "failures": s["failures"], "provenance": data.get("provenance")}


def evaluate_all(algos, args) -> dict:
    from lacectl import Demonstration
    from lacectl.envs import AgentPolicy
    from lacectl.run.executors import ProcessExecutor
    pools = {}

    def pool_for(backend):
        if backend not in pools:
            pools[backend] = ProcessExecutor(workers=args.workers, backend=backend)
        return pools[backend]

    def demo_policy(name):
        def make():
            d = Demonstration.load(name)
            return d.policy(1), d.task(1)
        return make

    rows = {}
    try:
        for backend in ("mujoco", "pybullet"):
            rows.setdefault("open-loop", {})[backend] = heldout(
                "open-loop", demo_policy(f"{backend}-open-loop"), backend, pool_for, args.conditions,
                policy_file("open-loop", backend))
            if CMAES.exists():
                rows.setdefault("cmaes-open-loop-n4", {})[backend] = heldout(
                    "cmaes-open-loop-n4", demo_policy(str(CMAES)), backend, pool_for, args.conditions, CMAES)
            for algo in algos:
                path = OUT / algo / "policy.npz"
                if path.exists():
                    def make(path=path):
                        p = AgentPolicy.load(path)
                        return p, p.task()
                    rows.setdefault(algo, {})[backend] = heldout(algo, make, backend, pool_for, args.conditions, path)
    finally:
        for p in pools.values():
            p.close()
    return rows


def plot(algos, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4))
    colors = {"ppo": "tab:blue", "sac": "tab:orange"}
    for algo in algos:
        c = Curve(OUT / algo)
        if not c.episodes:
            continue
        ep = np.array([e["episode"] for e in c.episodes])
        succ = np.array([e["success"] for e in c.episodes])
        ret = np.array([e["return"] for e in c.episodes])
        w = min(200, len(ep))
        k = np.ones(w) / w
        ax1.plot(ep[w - 1:], np.convolve(succ, k, "valid"), color=colors.get(algo), label=f"{algo.upper()} training "
                 f"(stochastic, mean of {w})")
        if c.validation:
            ax1.plot([v["episode"] for v in c.validation], [v["successes"] / v["n"] for v in c.validation], "o--",
                     color=colors.get(algo), label=f"{algo.upper()} deterministic, 20 validation conditions")
        ax2.plot(ep[w - 1:], np.convolve(ret, k, "valid"), color=colors.get(algo), label=algo.upper())
    for name, label, style in (("open-loop", "open-loop demonstration", ":"),
                               ("cmaes-open-loop-n4", "CMA-ES n = 4", "-.")):
        f = OUT / f"{name}-heldout-mujoco.json"
        if f.exists():
            s = json.loads(f.read_text())["summary"]
            ax1.axhline(s["successes"] / s["episodes"], color="grey", ls=style, lw=1,
                        label=f"{label}, held-out MuJoCo ({s['successes']}/{s['episodes']})")
    ax1.set(xlabel="training episodes (MuJoCo, stage 1)", ylabel="success rate", ylim=(-0.02, 1.02),
            title="Stage-1 success while training")
    ax2.set(xlabel="training episodes", ylabel="episode return (minus summed cost)", title="Return (mean of 200)")
    ax1.legend(fontsize=7, loc="lower right")
    ax2.legend(fontsize=8)
    for ax in (ax1, ax2):
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main():
    global OUT
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--algo", nargs="+", default=["ppo", "sac"], choices=["ppo", "sac"])
    ap.add_argument("--episodes", type=int, default=20_000)
    ap.add_argument("--max-minutes", type=float, default=40.0, help="training wall time cap per algorithm")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--checkpoint-every", type=int, default=256, help="episodes")
    ap.add_argument("--eval-every", type=int, default=1000, help="episodes")
    ap.add_argument("--envs", type=int, default=1, help="sub-envs (SubprocVecEnv) per run")
    ap.add_argument("--threads", type=int, default=1, help="torch threads")
    ap.add_argument("--workers", type=int, default=2, help="held-out evaluation workers")
    ap.add_argument("--phase", choices=["train", "evaluate", "all"], default="all")
    ap.add_argument("--conditions", default="heldout", help="the evaluation set (default the 100 held-out)")
    ap.add_argument("--out", type=Path, default=OUT, help="results folder (default benchmarks/results/rl)")
    args = ap.parse_args()
    OUT = args.out
    OUT.mkdir(parents=True, exist_ok=True)
    if args.phase in ("train", "all"):
        for algo in args.algo:
            train(algo, args)
    if args.phase == "train":
        return
    algos = [a for a in ("ppo", "sac") if (OUT / a / "state.json").exists()]
    rows = evaluate_all(algos, args)
    plot(algos, OUT / "learning_curves.png")
    summary = {"stage": 1, "conditions": args.conditions, "training_backend": "mujoco",
               "action_mode": "residual, range 0.05 m", "validation": VALIDATION,
               "reward_floor": REWARD_FLOOR, "evaluated": time.strftime("%Y-%m-%d %H:%M:%S"), **git_state(),
               "training": {a: json.loads((OUT / a / "state.json").read_text()) for a in algos},
               "heldout": rows}
    (OUT / "rl_baselines.json").write_text(json.dumps(summary, indent=1))
    print("\n| method | episodes spent | training wall time | held-out MuJoCo (sound) | held-out PyBullet (sound) |")
    print("|---|---|---|---|---|")
    search = ROOT / "benchmarks" / "results" / "search" / "tables.json"
    tables = json.loads(search.read_text()) if search.exists() else {}
    cma = tables.get("runs", {}).get("open-loop-n4", {})
    searched_on = tables.get("budget", {}).get("backend", "pybullet")      # tables before Dec 17 ran on PyBullet
    for name, r in rows.items():
        tr = summary["training"].get(name)
        spent = f"{tr['episodes']}" if tr else (f"{cma['episodes']} ({searched_on})" if name.startswith("cmaes") and cma
                                                else "-")
        wall = (f"{tr['train_wall_s'] / 60:.1f} min" if tr else
                f"{cma['search_wall_s'] / 60:.1f} min" if name.startswith("cmaes") and cma else "-")
        cells = [f"{r[b]['successes']} ({r[b]['sound_successes']})" if b in r else "-" for b in ("mujoco", "pybullet")]
        print(f"| {name} | {spent} | {wall} | {cells[0]} | {cells[1]} |")


if __name__ == "__main__":
    main()
