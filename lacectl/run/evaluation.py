"""evaluate(): a policy over a set of initial conditions, with results as data (thesis 3.5).

Per condition: success per stage, the demonstration cost of the final state,
simulated and wall time, and why it failed where it did. The same results
come back whichever executor and worker count ran them.
"""
from __future__ import annotations

import csv
import hashlib
import json
import os
import re
import time
from contextlib import nullcontext
from urllib.parse import quote
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from lacectl.controllers.demonstration import Demonstration, resolve_demonstration
from lacectl.errors import FileFormatError
from lacectl.files import read_json, require_keys
from lacectl.run.executors import Job, executor_for
from lacectl.run.journal import Journal, interrupted
from lacectl.run.trajectory import Trajectory
from lacectl.sim.backends import agreed_backend
from lacectl.task.conditions import resolve_conditions
from lacectl.sim.scene import SceneConfig
from lacectl.task.cost import DIVERGED_COST, DemonstrationCost
from lacectl.task.randomization import Randomization, variations
from lacectl.task.success import SOUND_EXCESS, SOUND_FORCE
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
    variation: dict | None = None           # the episode's randomization draw (Variation.summary; None: none)

    @property
    def succeeded(self) -> bool:
        return bool(self.success) and all(self.success.values()) and not self.failure

    @property
    def sound(self) -> bool:
        """Whether the run stayed physically sound: at most SOUND_FORCE on a lace and SOUND_EXCESS past a joint
        limit (an engine that measures neither counts as sound)."""
        return (self.max_grip_force or 0.0) <= SOUND_FORCE and (self.max_joint_excess or 0.0) <= SOUND_EXCESS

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
    randomization: dict | None = None     # its ranges and seed, where the episodes were randomized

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
                "max_joint_excess_rad": _worst(e.max_joint_excess for e in self.episodes),
                "unsound": sum(not e.sound for e in self.episodes),
                **({} if self.randomization is None else {"randomization": self.randomization})}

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
        eps = [_episode(e, path, "results") for e in data["episodes"]]
        return cls(s["policy"], s["kind"], s["stage"], s["conditions"], s["backend"], s["executor"],
                   s["workers"], s["wall_time_s"], eps, randomization=s.get("randomization"))


def _worst(values):
    """The largest of the measured values (None where none was measured, as in results from before)."""
    values = [v for v in values if v is not None]
    return max(values) if values else None


def _jsonable(d: dict) -> dict:
    d = dict(d)
    d["success"] = {str(k): bool(v) for k, v in d["success"].items()}
    return d


def _episode(d, path, what: str) -> EpisodeResult:
    """An EpisodeResult from its JSON form (_jsonable's), or a FileFormatError naming the file."""
    try:
        return EpisodeResult(**{"total_cost": None, **d,        # results from before total costs were kept
                                "success": {int(k): v for k, v in d["success"].items()}})
    except (TypeError, KeyError, ValueError, AttributeError) as e:
        raise FileFormatError(f"{what} {path}: not lacectl evaluation results ({type(e).__name__}: {e})") from e


def results_name(policy: str, stage, conditions: str, randomized: tuple | None = None) -> str:
    """The file name (no suffix) of a policy's results: '<policy>-stage<S>-<set>', one name per run, and
    '-randomized-<name>-<seed>' after it for a randomized run (`randomized`: its randomization's name and seed).

    The set, from the label resolve_conditions gives it: 'benchmark' / 'heldout' as they are, 'benchmark[:N]'
    as 'benchmarkN', 'sample-SEED[:N]' (from 'sample:N:SEED') as 'sample-N-SEED', anything else (a file's stem)
    as 'file-<stem>'. Characters other than letters, digits, '-' and '_' are %-escaped, here and in the
    policy's name (a name from a file never makes a path), so two different runs never share a name."""
    label = str(conditions)
    m = re.fullmatch(r"benchmark\[:(\d+)\]", label) or re.fullmatch(r"sample-(-?\d+)\[:(\d+)\]", label)
    if label in ("benchmark", "heldout"):
        name = label
    elif m and m.re.pattern.startswith("benchmark"):
        name = f"benchmark{m[1]}"
    elif m:
        name = f"sample-{m[2]}-{m[1]}"
    else:
        name = f"file-{label}"
    suffix = "" if randomized is None else f"-randomized-{_safe(randomized[0])}-{_safe(randomized[1])}"
    return f"{_safe(policy)}-stage{_safe(stage)}-{_safe(name)}{suffix}"


def _safe(text) -> str:
    """`text` as a file name's part: letters, digits, '-' and '_' kept, anything else %XX (one-to-one; no '/'
    and no '.', so no path and no suffix)."""
    return quote(str(text), safe="-_").replace(".", "%2E")


JOURNAL = ".episodes.jsonl"          # <stem>.episodes.jsonl: the episodes as they finish
JOURNAL_FORMAT = "lacectl-episodes-1"


def journal_paths(stem) -> tuple[Path, Path]:
    """The journal of a run whose results are `stem`.json, and the folder its kept trajectories go into."""
    stem = Path(stem)
    return stem.with_name(stem.name + JOURNAL), stem.with_name(stem.name + "-trajectories")


def remove_journal(stem) -> None:
    """Remove the journal of a finished run whose results are elsewhere now (a cost file), and its trajectories."""
    path, folder = journal_paths(stem)
    path.unlink(missing_ok=True)
    for f in folder.glob("episode-*.npz"):
        f.unlink()
    if folder.is_dir() and not any(folder.iterdir()):
        folder.rmdir()


def fingerprint(value) -> str:
    """A short fingerprint of plain data and arrays (what a journal's header compares, not what it stores)."""
    h = hashlib.sha256()

    def feed(v):
        if isinstance(v, np.ndarray):
            h.update(f"array{v.shape}{v.dtype.str}".encode())
            h.update(np.ascontiguousarray(v).tobytes())
        elif isinstance(v, (list, tuple)):
            h.update(f"list{len(v)}".encode())
            for x in v:
                feed(x)
        else:
            h.update(repr(v).encode() + b";")
    feed(value)
    return h.hexdigest()[:16]


class EpisodeLog:
    """Episodes' journal (lacectl.run.journal), as run_jobs keeps it: each EpisodeResult as one line as its episode
    finishes, with `extra(trajectory)` (plain data, e.g. a dataset's observations) where given, and where `folder`
    is given, its trajectory as a file there first (written whole, then renamed). A run that is stopped, even
    killed, keeps every finished episode; resumed, it runs only the others, to the same results. `run` says
    which run it is (a resumed one must match); `total` episodes finish it."""

    def __init__(self, path, run: dict, total: int, *, resume: bool, folder=None, extra=None):
        self.folder = Path(folder) if folder is not None else None
        self.extra = extra
        self.journal = Journal(path, {"format": JOURNAL_FORMAT, **run}, resume=resume,
                               finished=lambda rs: len({r.get("result", {}).get("index") for r in rs}) >= total,
                               what="episode journal")
        self.path = self.journal.path
        self.done: dict[int, EpisodeResult] = {}
        self.files: dict[int, Path] = {}
        self.extras: dict[int, object] = {}
        for r in self.journal.records:
            e = _episode(r.get("result"), self.path, "episode journal")
            self.done[e.index] = e
            if "trajectory" in r and self.folder is not None:
                self.files[e.index] = self.folder / r["trajectory"]
            if "extra" in r:
                self.extras[e.index] = r["extra"]

    def add(self, result: EpisodeResult, trajectory=None) -> None:
        record = {"result": _jsonable(asdict(result))}
        if self.extra is not None and trajectory is not None:
            record["extra"] = self.extras[result.index] = self.extra(trajectory)
        if self.folder is not None and trajectory is not None:
            path = self.folder / f"episode-{result.index:03d}.npz"
            tmp = trajectory.save(path.with_name(path.stem + ".tmp.npz"))
            with open(tmp, "rb") as f:
                os.fsync(f.fileno())
            os.replace(tmp, path)
            record["trajectory"] = path.name
            self.files[result.index] = path
        self.journal.append(record)
        self.done[result.index] = result

    def trajectory(self, index: int):
        """The kept trajectory of a finished episode (None where none was kept)."""
        return Trajectory.load(self.files[index]) if index in self.files else None

    def close(self) -> None:
        self.journal.close()

    def __enter__(self) -> "EpisodeLog":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def recorded_backends(executor, cost) -> dict:
    """The backends an executor object and a DemonstrationCost record ('' where they record none), for
    agreed_backend / resolve_demonstration."""
    return {"executor": getattr(executor, "backend", ""),
            "cost": cost.meta.get("backend", "") if isinstance(cost, DemonstrationCost) else ""}


def evaluate(policy, conditions="benchmark", *, stage=1, task: Task | None = None, executor="process",
             backend: str | None = None, cost="default", keep_trajectories: bool = False,
             pose_every: float | None = None, progress=None, name: str | None = None, journal=None,
             resume: bool = False, randomization=None, seed: int = 0) -> Results:
    """Run `policy` from every condition and collect the results.

    policy: a Demonstration, 'open-loop' / 'closed-loop', a demonstration file (run through `stage`),
    or any policy object (in `task`, default the task it names: e.g. AISMPC knows its stages).
    conditions: anything resolve_conditions takes ('benchmark', 'heldout', a file, 'N', 'sample:N:SEED',
    a list). executor: an executor object (make_executor: its workers, scene and cluster address; kept open, for
    many evaluations), or 'serial', 'process' (default, all cores) or 'ray' with their defaults, opened for this
    call. backend: default the one the policy, executor or cost records.
    cost: 'default' (the shipped one, if any), a DemonstrationCost, or None.
    keep_trajectories: keep each episode's Trajectory (Results.trajectories), with the poses between moves every
    `pose_every` sim seconds where given (for a replay). progress(done, total, successes, elapsed_s) is called
    per episode.
    journal: a results stem (journal_paths): each episode is written to `<stem>.episodes.jsonl` as it finishes
    (its trajectory, if kept, to `<stem>-trajectories/`), so an interrupted evaluation keeps what finished;
    `resume` continues that journal's evaluation (refused where it was another), running only the episodes it
    lacks. Without `resume`, the journal of an unfinished evaluation is refused, a finished one's replaced.
    randomization: None, a Randomization, a shipped name ('default', 'physics', 'shoe', 'perception') or a
    file (lacectl.task.randomization): condition i's episode runs under the draw from (seed, 0, i).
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
    cost = DemonstrationCost.resolve(cost, backend, stage)
    randomization = Randomization.resolve(randomization)
    draws = variations(randomization, seed, len(conds))
    jobs = [Job(i, pol, c, task.without_cost(), pose_every if keep_trajectories else None, variation=v)
            for i, (c, v) in enumerate(zip(conds, draws))]
    t0 = time.perf_counter()
    trajectories = {} if keep_trajectories else None
    log = None
    with executor_for(executor, backend) as ex:
        if randomization is not None:
            randomization.check(getattr(ex, "scene", None) or SceneConfig())
        if journal is not None:
            path, folder = journal_paths(journal)
            run = {"policy": name or label, "kind": kind,
                   "policy_digest": fingerprint(getattr(pol, "vector", type(pol).__name__)),
                   "stage": str(stage), "stage_ends": fingerprint(list(task.stage_ends)), "conditions": set_name,
                   "conditions_digest": fingerprint([c.offsets for c in conds]), "backend": backend,
                   "scene_digest": fingerprint(getattr(getattr(ex, "scene", None), "to_yaml", lambda: None)()),
                   "cost_digest": fingerprint(None if cost is None else cost.references),
                   "trajectories": [keep_trajectories, pose_every if keep_trajectories else None],
                   **({} if randomization is None else {"randomization": fingerprint([randomization.ranges, seed])})}
            log = EpisodeLog(path, run, len(jobs), resume=resume, folder=folder if keep_trajectories else None)
        with log or nullcontext():
            results = run_jobs(ex, jobs, cost, progress, trajectories, log)
    return Results(name or label, kind, str(stage), set_name, backend, ex.name, ex.workers,
                   time.perf_counter() - t0, results, trajectories or {},
                   None if randomization is None else {"name": randomization.name, **randomization.ranges,
                                                       "seed": int(seed)})


def run_jobs(executor, jobs: list[Job], cost=None, progress=None,
             trajectories: dict | None = None, journal: EpisodeLog | None = None) -> list[EpisodeResult]:
    """Run any batch of jobs (each its own policy, condition and task) on an executor, results in job order;
    `cost` scores each episode, `trajectories` (a dict) collects them by job index. With a `journal`, each result
    is written to it as it comes, and the jobs it already holds are not run again (their results come from it);
    stopped by SIGINT/SIGTERM, it raises Interrupted saying how many it kept, and where."""
    t0 = time.perf_counter()
    out: dict[int, EpisodeResult] = {}
    by_index = {j.index: j for j in jobs}
    for j in jobs if journal is not None else ():
        if j.index in journal.done:
            out[j.index] = journal.done[j.index]
            if trajectories is not None and j.index in journal.files:
                trajectories[j.index] = journal.trajectory(j.index)
    todo = [j for j in jobs if j.index not in out]
    try:
        for index, o in executor.run(todo) if todo else ():
            out[index] = _result(by_index[index], o, cost)
            if journal is not None:
                journal.add(out[index], o.trajectory)
            if trajectories is not None and o.trajectory is not None:
                trajectories[index] = o.trajectory
            if progress:
                progress(len(out), len(jobs), sum(r.succeeded for r in out.values()), time.perf_counter() - t0)
    except KeyboardInterrupt as e:
        if journal is None:
            raise
        raise interrupted(e, f"kept {len(out)} of {len(jobs)} episodes in {journal.path}") from None
    return [out[j.index] for j in jobs]


def _result(job: Job, o, cost) -> EpisodeResult:
    label = job.condition.label if job.condition is not None else "nominal"
    drawn = None if job.variation is None else job.variation.summary()
    traj = o.trajectory
    if traj is None:
        worst = None if cost is None else DIVERGED_COST
        return EpisodeResult(job.index, label, {s: False for s in job.task.stage_ends}, o.error or "no result",
                             worst, None if cost is None else DIVERGED_COST * cost.horizon, 0.0, o.wall_time, 0, 0,
                             o.worker)
    final, total, steps = cost.of_episode(traj) if cost is not None else (None, None, None)
    return EpisodeResult(job.index, label, dict(traj.success), traj.failure, final, total,
                         float(sum(traj.sim_time)), o.wall_time, len(traj.moves),
                         int(max(traj.max_contacts, default=0)), o.worker, steps,
                         float(max(traj.max_grip_force, default=0.0)), float(max(traj.max_joint_excess, default=0.0)),
                         drawn)


def build_demonstration_cost(demonstration, conditions, stage=1, **evaluate_options) -> DemonstrationCost:
    """Run `demonstration` from each condition (through `evaluate`); keep the successful runs as references."""
    res = evaluate(demonstration, conditions, stage=stage, cost=None, keep_trajectories=True, **evaluate_options)
    trajs = [res.trajectories[e.index] for e in res.episodes if e.succeeded]
    meta = {"demonstration": res.policy, "stage": str(stage), "backend": res.backend,
            "conditions": [e.condition for e in res.episodes if e.succeeded]}
    return DemonstrationCost.from_trajectories(trajs, meta)
