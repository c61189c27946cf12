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
from pathlib import Path

import numpy as np

from lacectl.controllers.demonstration import Demonstration, resolve_demonstration
from lacectl.errors import ConfigError, FileFormatError
from lacectl.files import read_json, require_keys
from lacectl.run.executors import Job, make_executor
from lacectl.sim.backends import agreed_backend
from lacectl.task.conditions import resolve_conditions
from lacectl.task.cost import DIVERGED_COST, DemonstrationCost
from lacectl.task.task import Task

POLICY_ALIASES = ("open-loop", "closed-loop")


@dataclass
class EpisodeResult:
    index: int
    condition: str
    success: dict            # {stage: bool}
    failure: str
    final_cost: float | None
    total_cost: float | None     # summed over the cost's horizon (eq. 4.1); see DemonstrationCost.of_episode
    sim_time: float
    wall_time: float
    moves: int
    max_contacts: int
    worker: str
    step_costs: list | None = None   # c_t for t = 0..horizon - 1
    max_grip_force: float | None = None     # N, the largest gripper-lace normal force (None: not measured)
    max_joint_excess: float | None = None   # rad past the lace joint limit, at worst (None: not measured)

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

    def _failures(self):
        """Every failure of every episode as (where, reason, as counted overall), numbers as '#': where is
        'stage N' or 'during a move'; the reason leaves out where (and which move); overall, a stage failure
        counts by its reason and any other by the whole failure."""
        def norm(text):
            return re.sub(r"-?\d+(\.\d+)?", "#", text)
        for e in self.episodes:
            for failure in filter(None, e.failure.split("; ")):
                head, sep, rest = failure.partition(": ")
                rest = rest if sep else failure
                if head.startswith("stage"):
                    yield head, norm(rest), norm(rest)
                else:
                    yield "during a move", norm(rest), norm(failure)

    def failures(self) -> dict[str, int]:
        """How often each kind of failure occurred (move numbers and measured values left out); an
        episode that failed twice (missed stage 1, then broke a lace) counts under both."""
        counts: dict[str, int] = {}
        for _, _, counted in self._failures():
            counts[counted] = counts.get(counted, 0) + 1
        return dict(sorted(counts.items(), key=lambda kv: -kv[1]))

    def failures_by_stage(self) -> dict[str, dict[str, int]]:
        """The failures grouped by where they happened: {'stage 1': {reason: count}, ..., 'during a move': ...}."""
        out: dict[str, dict[str, int]] = {}
        for where, why, _ in self._failures():
            group = out.setdefault(where, {})
            group[why] = group.get(why, 0) + 1
        return {k: dict(sorted(v.items(), key=lambda kv: -kv[1])) for k, v in sorted(out.items())}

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
                "sim_time_s": round(sum(e.sim_time for e in self.episodes), 3),
                "max_grip_force_N": _worst(e.max_grip_force for e in self.episodes),
                "max_joint_excess_rad": _worst(e.max_joint_excess for e in self.episodes)}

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
        data = read_json(path, "results")
        if not isinstance(data, dict):
            raise FileFormatError(f"results {path}: expected a JSON object with 'summary' and 'episodes'")
        require_keys(data, ("summary", "episodes"), path, "results")
        s = data["summary"]
        try:
            eps = [EpisodeResult(**{"total_cost": None, **e,        # results from before total costs were kept
                                    "success": {int(k): v for k, v in e["success"].items()}})
                   for e in data["episodes"]]
        except (TypeError, KeyError, ValueError, AttributeError) as e:
            raise FileFormatError(f"results {path}: not lacectl evaluation results ({type(e).__name__}: {e})") from e
        return cls(s["policy"], s["kind"], s["stage"], s["conditions"], s["backend"], s["executor"],
                   s["workers"], s["wall_time_s"], eps)


def _worst(values):
    """The largest of the measured values (None where none was measured, as in results from before)."""
    values = [v for v in values if v is not None]
    return max(values) if values else None


def _jsonable(d: dict) -> dict:
    d = dict(d)
    d["success"] = {str(k): bool(v) for k, v in d["success"].items()}
    return d


def recorded_backends(executor, cost) -> dict:
    """The backends an executor object and a DemonstrationCost record ('' where they record none), for
    agreed_backend / resolve_demonstration."""
    return {"executor": getattr(executor, "backend", ""),
            "cost": cost.meta.get("backend", "") if isinstance(cost, DemonstrationCost) else ""}


def evaluate(policy, conditions="benchmark", *, stage=1, task: Task | None = None, executor="process",
             workers=None, backend: str | None = None, scene=None, address=None, cost="default",
             keep_trajectories: bool = False, frame_every: float | None = None, progress=None,
             name: str | None = None) -> Results:
    """Run `policy` from every condition and collect the results.

    policy: a Demonstration, 'open-loop' / 'closed-loop', a demonstration file (run through `stage`),
    or any policy object (in `task`, default the task it names: e.g. AISMPC knows its stages).
    conditions: anything resolve_conditions takes ('benchmark', 'heldout', a file, 'N', 'sample:N:SEED',
    a list). executor: 'serial', 'process' (default, all cores), 'ray', or an executor object (kept
    open, for many evaluations). backend: default the one the policy, executor or cost records.
    cost: 'default' (the shipped one, if any), a DemonstrationCost, or None.
    keep_trajectories: keep each episode's Trajectory (Results.trajectories), with the poses between moves every
    `frame_every` sim seconds where given (for a replay). progress(done, total, successes, elapsed_s) is called
    per episode.
    """
    recorded = recorded_backends(executor, cost)
    if isinstance(policy, (Demonstration, str)):
        demo, backend = resolve_demonstration(policy, backend, **recorded)
        task = task or demo.task(stage)
        pol, label, kind = demo.policy(stage), demo.name, demo.kind
    else:
        pol, label, kind = policy, getattr(policy, "name", type(policy).__name__), getattr(policy, "kind", "")
        task = task or Task.for_policy(policy)
        backend = agreed_backend(backend, policy=getattr(policy, "backend", ""), **recorded)
    set_name, conds = resolve_conditions(conditions)
    if isinstance(cost, str):
        if cost != "default":
            raise ConfigError(f"cost = {cost!r}: expected 'default', a DemonstrationCost or None")
        cost = DemonstrationCost.shipped(backend, stage)
    jobs = [Job(i, pol, c, task.without_cost(), frame_every if keep_trajectories else None)
            for i, c in enumerate(conds)]
    owned = isinstance(executor, str)
    ex = make_executor(executor, workers, backend, scene, address) if owned else executor
    t0 = time.perf_counter()
    trajectories = {} if keep_trajectories else None
    try:
        results = run_jobs(ex, jobs, cost, progress, trajectories)
    finally:
        if owned:
            ex.close()
    return Results(name or label, kind, str(stage), set_name, backend, ex.name, ex.workers,
                   time.perf_counter() - t0, results, trajectories or {})


def run_jobs(executor, jobs: list[Job], cost=None, progress=None,
             trajectories: dict | None = None) -> list[EpisodeResult]:
    """Run any batch of jobs (each its own policy, condition and task) on an executor, results in job order;
    `cost` scores each episode, `trajectories` (a dict) collects them by job index."""
    t0 = time.perf_counter()
    out: dict[int, EpisodeResult] = {}
    by_index = {j.index: j for j in jobs}
    for index, o in executor.run(jobs):
        out[index] = _result(by_index[index], o, cost)
        if trajectories is not None and o.trajectory is not None:
            trajectories[index] = o.trajectory
        if progress:
            progress(len(out), len(jobs), sum(r.succeeded for r in out.values()), time.perf_counter() - t0)
    return [out[j.index] for j in jobs]


def _result(job: Job, o, cost) -> EpisodeResult:
    label = job.condition.label if job.condition is not None else "nominal"
    traj = o.trajectory
    if traj is None:
        worst = None if cost is None else DIVERGED_COST
        return EpisodeResult(job.index, label, {s: False for s in job.task.stage_ends}, o.error or "no result",
                             worst, None if cost is None else DIVERGED_COST * cost.horizon, 0.0, o.wall_time, 0, 0,
                             o.worker)
    final, total, steps = cost.of_episode(traj) if cost is not None else (None, None, None)
    return EpisodeResult(job.index, label, dict(traj.success), traj.failure, final, total,
                         float(sum(traj.sim_time)), o.wall_time, len(traj.moves),
                         int(max(traj.contacts, default=0)), o.worker, steps,
                         float(max(traj.grip_force, default=0.0)), float(max(traj.joint_excess, default=0.0)))


def build_demonstration_cost(demonstration, conditions, stage=1, **evaluate_options) -> DemonstrationCost:
    """Run `demonstration` from each condition (through `evaluate`); keep the successful runs as references."""
    res = evaluate(demonstration, conditions, stage=stage, cost=None, keep_trajectories=True, **evaluate_options)
    trajs = [res.trajectories[e.index] for e in res.episodes if e.succeeded]
    meta = {"demonstration": res.policy, "stage": str(stage), "backend": res.backend,
            "conditions": [e.condition for e in res.episodes if e.succeeded]}
    return DemonstrationCost.from_trajectories(trajs, meta)
