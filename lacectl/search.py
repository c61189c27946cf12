"""CMA-ES direct policy search over motion primitives (thesis chapter 4), resumable.

pycma owns the ask/tell loop; we own evaluation, checkpoints and the record.
`CMASearch` is the generic, checkpointed loop over any objective of a batch of
vectors; `CMAPolicySearch` makes the objective "run each candidate policy from
the generation's initial conditions and sum its demonstration cost", through
the same `evaluate` machinery and executors as the benchmark, blind to which
policy kind it optimizes.

Same seed, same history: every random draw comes from the seed. The
candidates come from pycma's generator (numpy's global one, seeded and
checkpointed with the rest); the generation's initial conditions from
numpy.random.default_rng([seed, generation]), shared by every candidate of the
generation (common random numbers). A checkpoint is written after every
generation; a run killed at any point and resumed ends exactly where the
uninterrupted run ends.

The checkpoint (lacectl.search_checkpoint: plain data, never a pickle, replayed
into pycma's state bit for bit) and the record (lacectl.search_log: history.json,
history.csv, the convergence plot) live in modules of their own; this one is the loop.
"""
from __future__ import annotations

import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from lacectl.controllers.demonstration import resolve_demonstration
from lacectl.controllers.policies import OpenLoopPolicy
from lacectl.errors import CheckpointError, ConfigError
from lacectl.run.evaluation import recorded_backends, run_jobs
from lacectl.run.branches import branch_for
from lacectl.run.executors import Job, executor_for
from lacectl.search_checkpoint import CHECKPOINT, Checkpoint
from lacectl.search_log import Generation, history_rows, plot_convergence, recorded_backend, write_history
from lacectl.sim.gripper_control import move_updates
from lacectl.sim.scene import SceneConfig
from lacectl.task.conditions import resolve_conditions, sample_conditions
from lacectl.task.randomization import Randomization, variations
from lacectl.task.cost import DemonstrationCost, ThrowCost

__all__ = ["CHECKPOINT", "CMAPolicySearch", "CMASearch", "Generation", "SearchConfig", "recorded_backend"]


@dataclass
class SearchConfig:
    sigma0: float = 0.02
    popsize: int = 20
    elitist: bool = True
    seed: int = 0
    generations: int | None = 10
    max_evaluations: int | None = None     # objective evaluations (candidates x samples for a policy search)
    max_wall_time: float | None = None     # s, counted over all sessions of a resumed run
    cma_options: dict = field(default_factory=dict)

    def validate(self) -> None:
        if not (np.isfinite(self.sigma0) and self.sigma0 > 0):
            raise ConfigError(f"sigma0 = {self.sigma0!r}: must be positive")
        if int(self.popsize) != self.popsize or self.popsize < 2:
            raise ConfigError(f"popsize = {self.popsize!r}: must be an integer >= 2")
        for name in ("generations", "max_evaluations"):
            v = getattr(self, name)
            if v is not None and (int(v) != v or v < 1):
                raise ConfigError(f"{name} = {v!r}: must be a positive integer or None")
        if self.max_wall_time is not None and not self.max_wall_time > 0:
            raise ConfigError(f"max_wall_time = {self.max_wall_time!r}: must be positive or None")


class CMASearch:
    """Minimize objective(generation, X) -> (fitness per row of X, info) with CMA-ES, checkpointing to `out`.

    info may carry "success" and "best_success" for the record. `x0` is the initial mean,
    `lower`/`upper` the box pycma keeps the candidates in.
    """

    def __init__(self, x0, lower, upper, objective: Callable, config: SearchConfig | None = None,
                 out: str | Path | None = None, fingerprint: dict | None = None):
        self.config = config or SearchConfig()
        self.config.validate()
        self.x0 = np.asarray(x0, dtype=float)
        self.lower, self.upper = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
        if not (self.x0.shape == self.lower.shape == self.upper.shape and self.x0.ndim == 1):
            raise ConfigError(f"x0 {self.x0.shape}, lower {self.lower.shape}, upper {self.upper.shape}: "
                             f"expected equal 1-D shapes")
        self.objective = objective
        self.out = Path(out) if out is not None else None
        self.fingerprint = {"n": int(self.x0.size), "x0": self.x0.tolist(), "config": asdict(self.config),
                            **(fingerprint or {})}
        self.history: list[Generation] = []
        self.best_x, self.best_f = self.x0.copy(), float("inf")
        self.elapsed = 0.0
        self.steps_run = 0          # generations this object ran itself (not replayed from a checkpoint)
        self.es = None
        self.checkpoint = Checkpoint(self.out)

    # --- state -------------------------------------------------------------------
    def _new_es(self, seed=None):
        import cma
        c = self.config
        opts = {"seed": c.seed + 1, "popsize": c.popsize, "CMA_elitist": c.elitist, "verbose": -9,
                "bounds": [self.lower.tolist(), self.upper.tolist()], "maxiter": 10 ** 9,
                "tolflatfitness": 10 ** 9, **c.cma_options, **({} if seed is None else {"seed": seed})}
        # pycma treats seed 0 as "pick one at random"; +1 keeps seed 0 deterministic
        return cma.CMAEvolutionStrategy(np.clip(self.x0, self.lower, self.upper).tolist(), c.sigma0, opts)

    def save(self) -> None:
        """Write the checkpoint and the history (lacectl.search_checkpoint, lacectl.search_log)."""
        if self.out is None:
            return
        rows = history_rows(self.history)
        self.checkpoint.save(self.fingerprint, rows, self.best_f, self.best_x, self.elapsed, self.es)
        write_history(self.out, self.fingerprint, self.best_f, rows)

    def load(self) -> bool:
        """Continue from the checkpoint in `out`, if there is one; False if there is none."""
        resumed = self.checkpoint.load(self.fingerprint, self._new_es)
        if resumed is None:
            return False
        self.es, self.history, self.best_x, self.best_f, self.elapsed = resumed
        return True

    # --- the loop ------------------------------------------------------------------
    def stop_reason(self) -> str:
        c = self.config
        g = len(self.history)
        if c.generations is not None and g >= c.generations:
            return f"{g} generations"
        evals = self.history[-1].evaluations if self.history else 0
        if c.max_evaluations is not None and evals >= c.max_evaluations:
            return f"{evals} evaluations"
        if c.max_wall_time is not None and self.elapsed >= c.max_wall_time:
            return f"{self.elapsed:.0f} s wall time"
        if self.es is not None and self.es.stop():
            return "pycma: " + ", ".join(f"{k}={v}" for k, v in self.es.stop().items())
        return ""

    def run(self, resume: bool = False, progress: Callable | None = print) -> "CMASearch":
        if resume:
            if not self.load():
                raise CheckpointError(f"resume: no checkpoint in {self.out}")
        else:
            self.checkpoint.refuse_overwrite()
        if self.es is None:
            np.random.seed(self.config.seed)
            self.checkpoint.start()
            self.es = self._new_es()
            self.save()
        while not (why := self.stop_reason()):
            self.step(progress)
        if progress:
            progress(f"stopped after {why}; best fitness {self.best_f:.6g}")
        return self

    def step(self, progress=None) -> Generation:
        t0 = time.perf_counter()
        gen = len(self.history)
        rng_ask = np.random.get_state()
        X = np.array(self.es.ask())
        t_ask = time.perf_counter() - t0
        f, info = self.objective(gen, X)
        f = np.asarray(f, dtype=float)
        if f.shape != (len(X),) or not np.all(np.isfinite(f)):
            raise ConfigError(f"objective returned {f!r}: expected {len(X)} finite numbers")
        t1 = time.perf_counter()
        rng_tell = np.random.get_state()
        self.es.tell(list(X), f.tolist())
        self.checkpoint.record(rng_ask, X, rng_tell, f)
        t_opt = t_ask + time.perf_counter() - t1
        i = int(np.argmin(f))
        if f[i] < self.best_f:
            self.best_f, self.best_x = float(f[i]), X[i].copy()
        wall = time.perf_counter() - t0
        self.elapsed += wall
        n_eval = info.get("evaluations", len(X))
        total = (self.history[-1].evaluations if self.history else 0) + n_eval
        g = Generation(gen, total, float(f[i]), float(np.median(f)), self.best_f, float(self.es.sigma),
                       n_eval / wall if wall > 0 else 0.0, float(info.get("success", np.nan)),
                       float(info.get("best_success", np.nan)), t_opt, wall, int(info.get("skipped", 0)))
        self.history.append(g)
        self.steps_run += 1
        self.save()
        if progress:
            progress(f"gen {gen:3d} | best {g.best:.5g} | median {g.median:.5g} | best so far {g.best_so_far:.5g} "
                     f"| sigma {g.sigma:.4f} | {g.evals_per_s:.2f} evals/s | success {g.success:.0%} "
                     f"(best candidate {g.best_success:.0%}) | optimizer {g.optimizer_s * 1e3:.1f} ms"
                     + (f" | {g.skipped} conditions failed the fixed earlier stages, not searched on"
                        if g.skipped else ""))
        return g

    @property
    def mean(self) -> np.ndarray:
        return np.array(self.es.mean) if self.es is not None else self.x0.copy()


def longest_first(jobs, controller) -> list:
    """The jobs in the order to run them: open-loop candidates with the longest setpoint plan first (its
    control updates, move_updates: 0.75 correlated with an episode's wall time on MuJoCo's stage 1), so that a
    generation's last episodes are its shortest and its workers finish together; the rest as they come."""
    def planned(job):
        p = job.policy
        return float(move_updates(p.params, controller).sum()) if isinstance(p, OpenLoopPolicy) else 0.0
    return sorted(jobs, key=lambda j: -planned(j))


class CMAPolicySearch(CMASearch):
    """CMA-ES over a demonstration's policy vector, for robustness over initial conditions (thesis 4.2).

    Each generation draws `samples` initial conditions (or uses the fixed `conditions`), runs every
    candidate from each of them, and scores a candidate by its mean summed demonstration cost
    (eq. 4.1; or, with cost='throw', the topological ThrowCost of its final state) plus `failure_penalty`
    per failed episode; with `require_sound`, an episode past SOUND_FORCE or SOUND_EXCESS (lacectl.task.success)
    counts as failed too, so the search is steered away from ties the physics only gives by breaking a lace's
    limits. With `only_stage`, only `stage`'s own moves are searched, from branch points
    (lacectl.run.branches) unless `branch_points` is False. With a `randomization` (lacectl.task.randomization:
    a Randomization, a shipped name or a file), each generation's condition j also runs under its own draw of
    the physics, the shoe and the camera, from (seed, generation + 1, j), the same for every candidate.
    """

    def __init__(self, demonstration="open-loop", *, stage=1, samples: int = 4, conditions=None,
                 failure_penalty: float = 0.0, cost="default", executor="process", backend: str | None = None,
                 config: SearchConfig | None = None, out=None, only_stage: bool = False, branch_points: bool = True,
                 randomization=None, require_sound: bool = False):
        self.demo, backend = resolve_demonstration(demonstration, backend, **recorded_backends(executor, cost))
        self.backend = backend
        self.stage = stage
        self.task = self.demo.task(stage)
        self.policy = self.demo.policy(stage)
        self.fixed_moves = self._fixed_moves(stage) if only_stage else 0
        self.branch_points = bool(branch_points) and self.fixed_moves > 0
        if int(samples) != samples or samples < 1:
            raise ConfigError(f"samples = {samples!r}: must be a positive integer")
        self.samples = int(samples)
        self.fixed = resolve_conditions(conditions)[1] if conditions is not None else None
        if not np.isfinite(failure_penalty) or failure_penalty < 0:
            raise ConfigError(f"failure_penalty = {failure_penalty!r}: must be finite and >= 0")
        self.failure_penalty = float(failure_penalty)
        self.require_sound = bool(require_sound)
        self.cost = DemonstrationCost.resolve(cost, backend, max(self.demo.stage_ends(stage)), throw=True)
        if self.cost is None:
            raise ConfigError(f"no demonstration cost for backend {backend!r}, stage {stage!r}: "
                             f"build one with `lacectl cost` and pass it as cost=")
        self.executor = executor          # opened by run() where it is a name
        self.randomization = Randomization.resolve(randomization)
        self.searched = searched = slice(self.fixed_moves * self.policy.vector.size // len(self.policy), None)
        lo, hi = self.policy.bounds
        fp = {"policy": self.demo.name, "kind": self.policy.kind, "stage": str(stage), "samples": self.samples,
              "fixed_conditions": None if self.fixed is None else [c.label for c in self.fixed],
              "failure_penalty": self.failure_penalty, "backend": backend,
              **({"fixed_moves": self.fixed_moves} if self.fixed_moves else {}),
              **({"cost": "throw"} if isinstance(self.cost, ThrowCost) else {}),
              **({"throw_margin": self.cost.margin} if isinstance(self.cost, ThrowCost) and self.cost.margin else {}),
              **({"require_sound": True} if self.require_sound else {}),
              **({"randomization": self.randomization.ranges} if self.randomization is not None else {})}
        super().__init__(self.policy.vector[searched], lo[searched], hi[searched], self._objective, config, out, fp)

    def _fixed_moves(self, stage) -> int:
        """How many moves come before `stage`'s own: the earlier stages, kept as the demonstration has them."""
        if stage == "all":
            raise ConfigError("only_stage with stage 'all': name the stage to search (2 searches the first throw "
                              "from the lift's branch points)")
        ends = self.demo.stage_ends(stage)
        earlier = [end for s, end in ends.items() if s < int(stage)]
        if not earlier:
            raise ConfigError(f"only_stage with stage {stage!r}: no earlier stage to keep fixed; search it whole "
                              f"(only_stage False)")
        return max(earlier)

    def policy_for(self, x):
        """The whole policy (fixed earlier moves, then the searched ones) of a search vector x."""
        v = self.policy.vector
        v[self.searched] = x
        return self.policy.with_vector(v)

    def conditions_for(self, generation: int):
        """The generation's initial conditions: the same for every candidate (common random numbers)."""
        if self.fixed is not None:
            return self.fixed
        return sample_conditions(self.samples, [self.config.seed, generation], f"gen{generation}")

    def variations_for(self, generation: int):
        """The generation's randomization draws, one per condition (None each without a randomization)."""
        return variations(self.randomization, self.config.seed, len(self.conditions_for(generation)), generation + 1)

    def _objective(self, generation, X):
        conds, draws = self.conditions_for(generation), self.variations_for(generation)
        policies = [self.policy_for(x) for x in X]
        branches = [branch_for(policies[0], self.fixed_moves, c, self.task, v) if self.branch_points else None
                    for c, v in zip(conds, draws)]
        # condition-major: a worker runs the candidates of the branch point it made
        jobs = [Job(i * len(conds) + j, p, c, self.task, branch=b, variation=v)
                for j, (c, b, v) in enumerate(zip(conds, branches, draws)) for i, p in enumerate(policies)]
        if not self.branch_points:
            jobs = longest_first(jobs, self._running_on.scene.controller)
        results = sorted(run_jobs(self._running_on, jobs, self.cost), key=lambda r: r.index)
        cost = np.array([r.total_cost for r in results]).reshape(len(X), len(conds))
        ok = np.array([r.succeeded and (r.sound or not self.require_sound)
                       for r in results]).reshape(len(X), len(conds))
        # a condition whose fixed earlier stages failed says nothing of the candidates: reported, not searched on
        searched = np.array([not self._earlier_failed(results[j]) for j in range(len(conds))])
        f = ((cost + self.failure_penalty * ~ok)[:, searched].mean(axis=1) if searched.any()
             else np.zeros(len(X)))
        ok = ok[:, searched] if searched.any() else ok[:, :0]
        return f, {"evaluations": len(jobs), "success": float(ok.mean()) if ok.size else float("nan"),
                   "best_success": float(ok[int(np.argmin(f))].mean()) if ok.size else float("nan"),
                   "skipped": int((~searched).sum())}

    def _earlier_failed(self, result) -> bool:
        """Whether an episode failed within the fixed earlier moves (a stage judged there, or it ended)."""
        return self.fixed_moves > 0 and (result.moves < self.fixed_moves or not all(
            result.success.get(s, False) for s, end in self.task.stage_ends.items() if end <= self.fixed_moves))

    def best_demonstration(self, which: str = "best"):
        """'best' (the best candidate seen) or 'mean' (CMA's mean) as a demonstration of the searched stage."""
        x = self.best_x if which == "best" else np.clip(self.mean, self.lower, self.upper)
        evals = self.history[-1].evaluations if self.history else 0
        return self.demo.with_policy(self.policy_for(x), f"{self.demo.name}-cma-{which}",
                                     f"CMA-ES ({which}) from {self.demo.name}, stage {self.stage}, "
                                     f"{len(self.history)} generations, {evals} episodes, seed {self.config.seed}.")

    def run(self, resume: bool = False, progress=print) -> "CMAPolicySearch":
        with executor_for(self.executor, self.backend) as self._running_on:
            if self.randomization is not None:
                self.randomization.check(getattr(self._running_on, "scene", None) or SceneConfig())
            super().run(resume, progress)
        # a resumed search with nothing left to run keeps what it wrote: its replayed mean can differ from the
        # recorded one in the last digit (another machine's rounding), and the written files are what was judged
        if self.out is not None and self.history and (self.steps_run or not (self.out / "mean.yaml").exists()):
            for which in ("best", "mean"):
                self.best_demonstration(which).save(self.out / f"{which}.yaml")
            plot_convergence(self.history, self.out / "convergence.png")
        return self
