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

The checkpoint is plain data, never a pickle: every generation's candidates and
fitnesses, numpy's random state before each ask and tell, pycma's seed, and the
record (checkpoint.npz, read with lacectl.files.read_npz). Resuming rebuilds
pycma's state by replaying those asks and tells from the seed, which gives the
same state bit for bit (each replayed ask is checked against the recorded
candidates), so no code from the file ever runs.
"""
from __future__ import annotations

import csv
import json
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from lacectl.errors import CheckpointError, ConfigError

CHECKPOINT = "checkpoint.npz"
OLD_CHECKPOINT = "checkpoint.pkl"       # lacectl before the plain-data checkpoint: a pickle, never loaded
FORMAT = "lacectl-cma-checkpoint-2"
CHECKPOINT_KEYS = ("meta", "X", "f", "best_x", "rng_key", "rng_pos", "rng_has_gauss", "rng_gauss")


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


@dataclass
class Generation:
    """One generation's record (one row of history.csv)."""
    generation: int
    evaluations: int
    best: float
    median: float
    best_so_far: float
    sigma: float
    evals_per_s: float
    success: float            # fraction of the generation's episodes that succeeded (nan if not a policy search)
    best_success: float       # of the generation's best candidate
    optimizer_s: float        # time in ask/tell
    generation_s: float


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
        self.es = None
        # what the checkpoint replays: per generation the candidates asked and their fitnesses, and
        # numpy's global random state before the ES was made, then before every ask and every tell
        self._asked: list[np.ndarray] = []
        self._told: list[np.ndarray] = []
        self._rng: list[tuple] = []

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
        """Write checkpoint.npz (atomically) and the history; plain arrays and JSON only."""
        if self.out is None:
            return
        import cma
        self.out.mkdir(parents=True, exist_ok=True)
        n, G = self.x0.size, len(self._asked)
        lam = self._asked[0].shape[0] if G else 0
        rows = [dict(vars(g)) for g in self.history]          # flat records: vars is asdict, 20x faster
        meta = {"format": FORMAT, "fingerprint": self.fingerprint, "history": rows,
                "best_f": self.best_f, "elapsed": self.elapsed, "cma": cma.__version__,
                "cma_seed": _plain_seed(self.es.opts["seed"]) if self.es is not None else None}
        states = (self._rng or [np.random.get_state()]) + [np.random.get_state()]
        arrays = {"meta": np.array(json.dumps(meta)),
                  "X": np.array(self._asked, dtype=float).reshape(G, lam, n),
                  "f": np.array(self._told, dtype=float).reshape(G, lam),
                  "best_x": np.asarray(self.best_x, dtype=float),
                  "rng_key": np.array([st[1] for st in states], dtype=np.uint32),
                  "rng_pos": np.array([st[2] for st in states], dtype=np.int64),
                  "rng_has_gauss": np.array([st[3] for st in states], dtype=np.int64),
                  "rng_gauss": np.array([st[4] for st in states], dtype=float)}
        tmp = self.out / (CHECKPOINT + ".tmp")
        with open(tmp, "wb") as fh:
            np.savez(fh, **arrays)
        tmp.replace(self.out / CHECKPOINT)          # atomic: a kill never leaves half a checkpoint
        self._write_history(rows)

    def load(self) -> bool:
        """Continue from the checkpoint in `out`, if there is one; False if there is none.

        pycma's state is rebuilt by replaying the recorded asks and tells from the recorded seed and
        random states (plain data: nothing in the file is run)."""
        if self.out is None:
            return False
        path, old = self.out / CHECKPOINT, self.out / OLD_CHECKPOINT
        if not path.exists():
            if old.exists():
                raise CheckpointError(_old_checkpoint_message(old))
            return False
        from lacectl.files import npz_json, read_npz
        what = "search checkpoint"
        a = read_npz(path, what, CHECKPOINT_KEYS, CheckpointError)
        state = npz_json(a, "meta", path, what, CheckpointError)
        fmt = state.get("format")
        if fmt != FORMAT:
            raise CheckpointError(f"{path}: format {fmt!r}, expected {FORMAT!r}")
        mine, theirs = self.fingerprint, state.get("fingerprint")
        # a resumed run may extend its stopping criteria, nothing else
        stop_keys = {"generations", "max_evaluations", "max_wall_time"}
        strip = (lambda fp: {**fp, "config": {k: v for k, v in fp["config"].items() if k not in stop_keys}})
        try:
            strip(theirs)
        except (TypeError, KeyError, AttributeError) as e:
            raise CheckpointError(f"{path}: its fingerprint is not a search's ({type(e).__name__}: {e})") from e
        if strip(mine) != strip(theirs):
            diff = sorted(k for k in set(strip(mine)) | set(strip(theirs)) if strip(mine).get(k) != strip(theirs).get(k))
            if "config" in diff:
                diff += [f"config.{k}" for k in strip(mine)["config"]
                         if strip(mine)["config"][k] != strip(theirs)["config"].get(k)]
            raise CheckpointError(f"{path}: belongs to a different search (differs in {diff}); "
                                  f"use another --out or delete it")
        try:
            history = [Generation(**g) for g in state["history"]]
            best_f, elapsed, seed = float(state["best_f"]), float(state["elapsed"]), state["cma_seed"]
        except (KeyError, TypeError, ValueError) as e:
            raise CheckpointError(f"{path}: not a search checkpoint's record ({type(e).__name__}: {e})") from e
        G, n = len(history), self.x0.size
        X, f = a["X"], a["f"]
        if not (X.ndim == 3 and X.shape[0] == G and X.shape[2] == n and f.shape == X.shape[:2]
                and a["best_x"].shape == (n,) and a["rng_key"].shape == (2 * G + 2, 624)
                and all(a[k].shape == (2 * G + 2,) for k in ("rng_pos", "rng_has_gauss", "rng_gauss"))):
            raise CheckpointError(f"{path}: inconsistent arrays for {G} generations of {n} parameters "
                                  f"({ {k: a[k].shape for k in CHECKPOINT_KEYS if k != 'meta'} })")
        rng = [("MT19937", a["rng_key"][i].copy(), int(a["rng_pos"][i]), int(a["rng_has_gauss"][i]),
                float(a["rng_gauss"][i])) for i in range(2 * G + 2)]
        try:
            np.random.set_state(rng[0])
            es = self._new_es(seed)
            for g in range(G):
                es.stop()                   # as the loop does before every ask (stop_reason)
                np.random.set_state(rng[1 + 2 * g])
                asked = np.array(es.ask())
                if not np.array_equal(asked, X[g]):
                    import cma
                    raise CheckpointError(f"{path}: replaying generation {g} did not give the recorded candidates "
                                          f"(written with cma {state.get('cma')}, this is cma {cma.__version__}); "
                                          f"resume it with that version, or start again in another --out")
                np.random.set_state(rng[2 + 2 * g])
                es.tell(list(X[g].copy()), f[g].tolist())
            np.random.set_state(rng[-1])
        except CheckpointError:
            raise
        except (ValueError, TypeError) as e:
            raise CheckpointError(f"{path}: cannot be replayed ({type(e).__name__}: {e})") from e
        self.es = es
        self._asked, self._told, self._rng = [x.copy() for x in X], [v.copy() for v in f], rng[:-1]
        self.history = history
        self.best_x, self.best_f, self.elapsed = a["best_x"].copy(), best_f, elapsed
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
        elif self.out is not None and (self.out / CHECKPOINT).exists():
            raise CheckpointError(f"{self.out / CHECKPOINT} exists: resume it, or choose another --out")
        elif self.out is not None and (self.out / OLD_CHECKPOINT).exists():
            raise CheckpointError(_old_checkpoint_message(self.out / OLD_CHECKPOINT))
        if self.es is None:
            np.random.seed(self.config.seed)
            self._asked, self._told, self._rng = [], [], [np.random.get_state()]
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
        self._asked.append(X.copy())
        self._told.append(f.copy())
        self._rng += [rng_ask, rng_tell]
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
                       float(info.get("best_success", np.nan)), t_opt, wall)
        self.history.append(g)
        self.save()
        if progress:
            progress(f"gen {gen:3d} | best {g.best:.5g} | median {g.median:.5g} | best so far {g.best_so_far:.5g} "
                     f"| sigma {g.sigma:.4f} | {g.evals_per_s:.2f} evals/s | success {g.success:.0%} "
                     f"(best candidate {g.best_success:.0%}) | optimizer {g.optimizer_s * 1e3:.1f} ms")
        return g

    @property
    def mean(self) -> np.ndarray:
        return np.array(self.es.mean) if self.es is not None else self.x0.copy()

    # --- the record --------------------------------------------------------------
    def _write_history(self, rows=None) -> None:
        rows = [dict(vars(g)) for g in self.history] if rows is None else rows
        (self.out / "history.json").write_text(json.dumps(
            {"fingerprint": self.fingerprint, "best_fitness": self.best_f, "history": rows}, indent=1))
        with open(self.out / "history.csv", "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(Generation.__dataclass_fields__))
            w.writeheader()
            w.writerows(rows)

    def plot(self, path) -> Path:
        """Best, median and best-so-far fitness and sigma per generation, as a PNG."""
        from lacectl.plots import pyplot, save
        plt = pyplot()
        g = np.array([h.generation for h in self.history])
        fig, (a, b) = plt.subplots(1, 2, figsize=(10, 3.8))
        for key, style in (("median", "-"), ("best", "-"), ("best_so_far", "--")):
            a.plot(g, [getattr(h, key) for h in self.history], style, marker=".", label=key.replace("_", " "))
        a.set_xlabel("generation")
        a.set_ylabel("fitness (lower is better)")
        a.set_yscale("log" if all(h.best > 0 for h in self.history) else "linear")
        a.legend()
        a.set_title("CMA-ES fitness")
        b.plot(g, [h.sigma for h in self.history], marker=".", color="k", label="sigma")
        b.set_xlabel("generation")
        b.set_ylabel("sigma")
        b.set_title("step size" + ("" if np.isnan(self.history[0].success) else " and success"))
        if not np.isnan(self.history[0].success):
            c = b.twinx()
            c.plot(g, [h.success for h in self.history], marker=".", color="tab:green", label="success")
            c.set_ylim(-0.05, 1.05)
            c.set_ylabel("success on the generation's samples", color="tab:green")
        return save(fig, path)


def _plain_seed(seed):
    """pycma's seed as JSON can hold it (it stores the one it drew when asked for a random one)."""
    return seed.item() if isinstance(seed, np.generic) else seed


def _old_checkpoint_message(path) -> str:
    return (f"{path}: a search checkpoint in the old pickle format, which lacectl no longer loads (unpickling "
            f"runs code from the file); its results (best.yaml, mean.yaml, history.json) stay readable. "
            f"Start the search again in another --out, or delete {path.name} to start again here")


def recorded_backend(out) -> str | None:
    """The backend a search in folder `out` ran on, from its history.json (plain JSON); None if none."""
    path = Path(out) / "history.json"
    if not path.is_file():
        return None
    from lacectl.files import read_json
    data = read_json(path, "search history", CheckpointError)
    try:
        return data.get("fingerprint", {}).get("backend")
    except AttributeError as e:
        raise CheckpointError(f"search history {path}: not a search history ({type(e).__name__}: {e})") from e


class CMAPolicySearch(CMASearch):
    """CMA-ES over a demonstration's policy vector, for robustness over initial conditions (thesis 4.2).

    Each generation draws `samples` initial conditions (or uses the fixed `conditions`), runs every
    candidate from each of them, and scores a candidate by its mean summed demonstration cost
    (eq. 4.1) plus `failure_penalty` per failed episode.
    """

    def __init__(self, demonstration="open-loop", *, stage=1, samples: int = 4, conditions=None,
                 failure_penalty: float = 0.0, cost="default", executor="process", workers=None,
                 backend: str | None = None, scene=None, address=None, config: SearchConfig | None = None,
                 out=None):
        from lacectl.controllers.demonstration import resolve_demonstration
        from lacectl.run.evaluation import recorded_backends
        from lacectl.run.executors import make_executor
        from lacectl.task.conditions import resolve_conditions
        from lacectl.task.cost import DemonstrationCost
        self.demo, backend = resolve_demonstration(demonstration, backend, **recorded_backends(executor, cost))
        self.backend = backend
        self.stage = stage
        self.task = self.demo.task(stage)
        self.policy = self.demo.policy(stage)
        if int(samples) != samples or samples < 1:
            raise ConfigError(f"samples = {samples!r}: must be a positive integer")
        self.samples = int(samples)
        self.fixed = resolve_conditions(conditions)[1] if conditions is not None else None
        if not np.isfinite(failure_penalty) or failure_penalty < 0:
            raise ConfigError(f"failure_penalty = {failure_penalty!r}: must be finite and >= 0")
        self.failure_penalty = float(failure_penalty)
        self.cost = DemonstrationCost.shipped(backend, stage) if isinstance(cost, str) else cost
        if self.cost is None:
            raise ConfigError(f"no demonstration cost for backend {backend!r}, stage {stage!r}: "
                             f"build one with `lacectl cost` and pass it as cost=")
        self._owned = isinstance(executor, str)
        self.executor = make_executor(executor, workers, backend, scene, address) if self._owned else executor
        lo, hi = self.policy.bounds
        fp = {"policy": self.demo.name, "kind": self.policy.kind, "stage": str(stage), "samples": self.samples,
              "fixed_conditions": None if self.fixed is None else [c.label for c in self.fixed],
              "failure_penalty": self.failure_penalty, "backend": backend}
        super().__init__(self.policy.vector, lo, hi, self._objective, config, out, fp)

    def conditions_for(self, generation: int):
        """The generation's initial conditions: the same for every candidate (common random numbers)."""
        from lacectl.task.conditions import sample_conditions
        if self.fixed is not None:
            return self.fixed
        return sample_conditions(self.samples, [self.config.seed, generation], f"gen{generation}")

    def _objective(self, generation, X):
        from lacectl.run.evaluation import run_jobs
        from lacectl.run.executors import Job
        conds = self.conditions_for(generation)
        jobs = [Job(i * len(conds) + j, self.policy.with_vector(x), c, self.task)
                for i, x in enumerate(X) for j, c in enumerate(conds)]
        results = run_jobs(self.executor, jobs, self.cost)
        cost = np.array([r.total_cost for r in results]).reshape(len(X), len(conds))
        ok = np.array([r.succeeded for r in results]).reshape(len(X), len(conds))
        f = (cost + self.failure_penalty * ~ok).mean(axis=1)
        return f, {"evaluations": len(jobs), "success": float(ok.mean()),
                   "best_success": float(ok[int(np.argmin(f))].mean())}

    def best_demonstration(self, which: str = "best"):
        """'best' (the best candidate seen) or 'mean' (CMA's mean) as a demonstration of the searched stage."""
        x = self.best_x if which == "best" else np.clip(self.mean, self.lower, self.upper)
        evals = self.history[-1].evaluations if self.history else 0
        return self.demo.with_policy(self.policy.with_vector(x), f"{self.demo.name}-cma-{which}",
                                     f"CMA-ES ({which}) from {self.demo.name}, stage {self.stage}, "
                                     f"{len(self.history)} generations, {evals} episodes, seed {self.config.seed}.")

    def run(self, resume: bool = False, progress=print) -> "CMAPolicySearch":
        try:
            super().run(resume, progress)
        finally:
            if self._owned:
                self.executor.close()
        if self.out is not None and self.history:
            for which in ("best", "mean"):
                self.best_demonstration(which).save(self.out / f"{which}.yaml")
            self.plot(self.out / "convergence.png")
        return self
