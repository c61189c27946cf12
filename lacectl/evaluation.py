"""evaluate(): a policy over a set of initial conditions, with results as data (thesis 3.5).

Per condition: success per stage, the demonstration cost of the final state,
simulated and wall time, and why it failed where it did. The same results
come back whichever executor and worker count ran them.
"""
from __future__ import annotations

import csv
import json
import re
import time
from dataclasses import asdict, dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np

from .conditions import InitialCondition, load_condition_set
from .cost import DemonstrationCost
from .demonstration import Demonstration
from .executors import Episode, make_executor

POLICY_ALIASES = ("open-loop", "closed-loop")


@dataclass
class EpisodeResult:
    index: int
    condition: str
    success: dict            # {stage: bool}
    failure: str
    final_cost: float | None
    total_cost: float | None     # summed over the cost's horizon (eq. 4.1); see episode_costs
    sim_time: float
    wall_time: float
    moves: int
    max_contacts: int
    worker: str
    step_costs: list | None = None   # c_t for t = 0..horizon - 1

    @property
    def succeeded(self) -> bool:
        return bool(self.success) and all(self.success.values()) and not self.failure

    def outcome(self) -> tuple:
        """What the physics decided (not who ran it or how long it took)."""
        return (self.index, self.condition, tuple(sorted(self.success.items())), self.failure,
                self.final_cost, self.total_cost, self.sim_time, self.moves, self.max_contacts)


@dataclass
class Results:
    policy: str
    kind: str
    stage: str
    conditions: str
    backend: str
    executor: str
    workers: int
    wall_time: float
    episodes: list = field(default_factory=list)
    trajectories: dict = field(default_factory=dict, repr=False)   # index -> Trajectory, if kept

    @property
    def n(self) -> int:
        return len(self.episodes)

    def successes(self, stage: int | None = None) -> int:
        """Episodes that passed `stage`'s check (default: every stage they were checked for)."""
        if stage is None:
            return sum(e.succeeded for e in self.episodes)
        return sum(bool(e.success.get(stage)) for e in self.episodes)

    def failures(self) -> dict[str, int]:
        """How often each kind of failure occurred (move numbers and measured values left out)."""
        counts: dict[str, int] = {}
        for e in self.episodes:
            if e.failure:
                why = e.failure.split(": ", 1)[-1] if e.failure.startswith("stage") else e.failure
                why = re.sub(r"-?\d+(\.\d+)?", "#", why)
                counts[why] = counts.get(why, 0) + 1
        return dict(sorted(counts.items(), key=lambda kv: -kv[1]))

    def outcomes(self) -> list[tuple]:
        return [e.outcome() for e in self.episodes]

    def summary(self) -> dict:
        costs = [e.final_cost for e in self.episodes if e.final_cost is not None]
        return {"policy": self.policy, "kind": self.kind, "stage": self.stage, "conditions": self.conditions,
                "backend": self.backend, "episodes": self.n, "successes": self.successes(),
                "failures": self.failures(),
                "mean_final_cost": float(np.mean(costs)) if costs else None,
                "executor": self.executor, "workers": self.workers, "wall_time_s": round(self.wall_time, 3),
                "episodes_per_s": round(self.n / self.wall_time, 4) if self.wall_time else None,
                "sim_time_s": round(sum(e.sim_time for e in self.episodes), 3)}

    def to_json(self, path) -> None:
        data = {"summary": self.summary(), "episodes": [_jsonable(asdict(e)) for e in self.episodes]}
        Path(path).write_text(json.dumps(data, indent=1))

    def to_csv(self, path) -> None:
        stages = sorted({s for e in self.episodes for s in e.success})
        with open(path, "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["index", "condition", *[f"stage{s}" for s in stages], "final_cost", "sim_time_s",
                        "wall_time_s", "moves", "max_contacts", "worker", "failure"])
            for e in self.episodes:
                w.writerow([e.index, e.condition, *[int(bool(e.success.get(s))) for s in stages],
                            "" if e.final_cost is None else f"{e.final_cost:.6g}", f"{e.sim_time:.4f}",
                            f"{e.wall_time:.4f}", e.moves, e.max_contacts, e.worker, e.failure])

    @classmethod
    def from_json(cls, path) -> "Results":
        data = json.loads(Path(path).read_text())
        s = data["summary"]
        eps = [EpisodeResult(**{**e, "success": {int(k): v for k, v in e["success"].items()}})
               for e in data["episodes"]]
        return cls(s["policy"], s["kind"], s["stage"], s["conditions"], s["backend"], s["executor"],
                   s["workers"], s["wall_time_s"], eps)


def _jsonable(d: dict) -> dict:
    d = dict(d)
    d["success"] = {str(k): bool(v) for k, v in d["success"].items()}
    return d


def resolve_policy(policy, backend: str = "pybullet") -> Demonstration:
    """'open-loop' / 'closed-loop' (the backend's demonstrations), a built-in name or YAML file, or a Demonstration."""
    if isinstance(policy, Demonstration):
        return policy
    if isinstance(policy, str):
        return Demonstration.load(f"{backend}-{policy}" if policy in POLICY_ALIASES else policy)
    raise TypeError(f"policy = {policy!r}: expected a Demonstration, 'open-loop', 'closed-loop' or a file "
                    f"(a bare policy goes through evaluate(..., stage_ends=...))")


def resolve_conditions(conditions) -> tuple[str, list[InitialCondition]]:
    """'benchmark' / 'heldout' / a YAML file / N (the first N of the benchmark) / a list."""
    if isinstance(conditions, (list, tuple)):
        return f"{len(conditions)} conditions", list(conditions)
    text = str(conditions)
    if text.isdigit():
        bench = load_condition_set("benchmark")
        n = int(text)
        if not 1 <= n <= len(bench):
            raise ValueError(f"conditions = {conditions!r}: a number means the first N of the benchmark set, "
                             f"1 to {len(bench)}; for more write a set with lacectl.conditions.write_condition_set")
        return f"benchmark[:{n}]", bench[:n]
    return Path(text).stem, load_condition_set(text)


def default_cost(backend: str, stage) -> DemonstrationCost | None:
    """The shipped demonstration cost for a backend and stage, if there is one."""
    path = Path(str(resources.files("lacectl") / "data" / "costs" / f"{backend}-stage{stage}.npz"))
    return DemonstrationCost.load(path) if path.is_file() else None


def evaluate(policy, conditions="benchmark", *, stage=1, executor="process", workers=None,
             backend: str = "pybullet", scene=None, address=None, stage_ends: dict | None = None,
             cost="default", keep_trajectories: bool = False, progress=None, name: str | None = None) -> Results:
    """Run `policy` from every condition and collect the results.

    policy: a Demonstration, 'open-loop' / 'closed-loop', a demonstration file, or a bare policy with
    `stage_ends` ({stage: moves}). executor: 'serial', 'process' (default, all cores), 'ray', or an
    executor object (kept open, for many evaluations). cost: 'default' (the shipped one, if any),
    a DemonstrationCost, or None. progress(done, total, successes, elapsed_s) is called per episode.
    """
    if stage_ends is None:
        demo = resolve_policy(policy, backend)
        stage_ends, pol, label, kind = demo.stage_ends(stage), demo.policy(stage), demo.name, demo.kind
    else:
        pol, label, kind = policy, type(policy).__name__, getattr(policy, "kind", "")
    set_name, conds = resolve_conditions(conditions)
    if isinstance(cost, str):
        if cost != "default":
            raise ValueError(f"cost = {cost!r}: expected 'default', a DemonstrationCost or None")
        cost = default_cost(backend, stage)
    episodes = [Episode(i, pol, c, dict(stage_ends)) for i, c in enumerate(conds)]
    owned = isinstance(executor, str)
    ex = make_executor(executor, workers, backend, scene, address) if owned else executor
    t0 = time.perf_counter()
    trajectories = {} if keep_trajectories else None
    try:
        results = run_episodes(ex, episodes, cost, progress, trajectories)
    finally:
        if owned:
            ex.close()
    return Results(name or label, kind, str(stage), set_name, backend, ex.name, ex.workers,
                   time.perf_counter() - t0, results, trajectories or {})


def run_episodes(executor, episodes: list[Episode], cost=None, progress=None,
                 trajectories: dict | None = None) -> list[EpisodeResult]:
    """Run any batch of episodes (each its own policy and condition) on an executor, results in episode order."""
    t0 = time.perf_counter()
    out: dict[int, EpisodeResult] = {}
    by_index = {e.index: e for e in episodes}
    for index, o in executor.run(episodes):
        out[index] = _result(by_index[index], o, cost)
        if trajectories is not None and o.trajectory is not None:
            trajectories[index] = o.trajectory
        if progress:
            progress(len(out), len(episodes), sum(r.succeeded for r in out.values()), time.perf_counter() - t0)
    return [out[e.index] for e in episodes]


DIVERGED_COST = 1e6   # the cost of a state that is no longer finite


def episode_costs(traj, cost) -> tuple[float, float, list]:
    """(final, total, per step) demonstration cost of a trajectory.

    final: the last observation against the references' final states. total: sum over the
    cost's horizon of c_t(y_t), where an episode that ended early (diverged, invalid move)
    stays at its last observation for the remaining steps, so stopping early never pays.
    """
    ys = [o.y for o in traj.observations]
    ys += [ys[-1]] * (cost.horizon - len(ys))
    per_step = [cost(y, t) if np.all(np.isfinite(y)) else DIVERGED_COST for t, y in enumerate(ys[:cost.horizon])]
    final = cost.final(ys[-1]) if np.all(np.isfinite(ys[-1])) else DIVERGED_COST
    return (float(min(final, DIVERGED_COST)), float(min(sum(per_step), DIVERGED_COST * cost.horizon)),
            [float(c) for c in per_step])


def _result(episode: Episode, o, cost) -> EpisodeResult:
    label = episode.condition.label if episode.condition is not None else "nominal"
    traj = o.trajectory
    if traj is None:
        worst = None if cost is None else DIVERGED_COST
        return EpisodeResult(episode.index, label, {s: False for s in episode.stage_ends}, o.error or "no result",
                             worst, None if cost is None else DIVERGED_COST * cost.horizon, 0.0, o.wall_time, 0, 0,
                             o.worker)
    final, total, steps = episode_costs(traj, cost) if cost is not None else (None, None, None)
    return EpisodeResult(episode.index, label, dict(traj.success), traj.failure, final, total,
                         float(sum(traj.sim_time)), o.wall_time, len(traj.moves),
                         int(max(traj.contacts, default=0)), o.worker, steps)
