"""The AIS dataset (thesis 5.4): episodes around a demonstration, as one versioned file.

Episode i starts from condition i of sample_conditions(episodes, seed) and runs
the demonstration's moves for the stage plus a uniform perturbation within
`action_range` of every entry, drawn from default_rng([seed, i]). So episode i is
the same however the work is split, and a resumed generation equals an
uninterrupted one. Per episode the file records y_t (T+1, 183), the commanded
moves u_t (T, 8), the demonstration cost c_t (eq. 5.1, T+1) and success. The
cost references travel inside the file, so a dataset is self-contained.
"""
from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from lacectl.controllers.demonstration import resolve_demonstration
from lacectl.errors import ConfigError, DatasetError
from lacectl.files import npz_json, read_npz
from lacectl.task.conditions import sample_conditions
from lacectl.sim.inputs import InitialCondition
from lacectl.sim.spec import ACT_DIM, OBS_DIM
from lacectl.task.cost import DemonstrationCost
from lacectl.run.evaluation import EpisodeLog, build_demonstration_cost, fingerprint, recorded_backends, run_jobs
from lacectl.run.executors import Job, executor_for
from lacectl.run.journal import RunLock

FORMAT = "lacectl-ais-dataset-1"


@dataclass
class AISDataset:
    y: np.ndarray          # (E, T + 1, 183)
    u: np.ndarray          # (E, T, 8)
    c: np.ndarray          # (E, T + 1)
    success: np.ndarray    # (E,) bool
    references: np.ndarray  # (demos, T + 1, 183): the demonstration cost's references
    meta: dict

    @property
    def episodes(self) -> int:
        return len(self.y)

    @property
    def horizon(self) -> int:
        return self.u.shape[1]

    @property
    def usable(self) -> np.ndarray:
        """Episodes whose whole record is finite (a diverged episode is kept in the file, not trained on)."""
        return np.isfinite(self.y).all(axis=(1, 2)) & np.isfinite(self.c).all(axis=1)

    def split(self, fractions=(0.8, 0.1, 0.1), seed: int = 0) -> dict[str, np.ndarray]:
        """Train / validation / test episode indices (usable episodes only), disjoint, from `seed`."""
        if len(fractions) != 3 or not np.isclose(sum(fractions), 1.0) or min(fractions) < 0:
            raise ConfigError(f"fractions = {fractions!r}: expected three non-negative numbers summing to 1")
        idx = np.flatnonzero(self.usable)
        idx = idx[np.random.default_rng(seed).permutation(len(idx))]
        n_val = max(int(round(fractions[1] * len(idx))), int(fractions[1] > 0))
        n_test = max(int(round(fractions[2] * len(idx))), int(fractions[2] > 0))
        n_train = len(idx) - n_val - n_test
        return {"train": np.sort(idx[:n_train]), "val": np.sort(idx[n_train:n_train + n_val]),
                "test": np.sort(idx[n_train + n_val:])}

    def save(self, path) -> None:
        """Write the dataset whole (to a temporary file, fsynced, then renamed): a kill never leaves half a file."""
        path = Path(path)
        tmp = path.with_name(path.name + ".tmp.npz")
        with open(tmp, "wb") as f:
            np.savez_compressed(f, y=self.y, u=self.u, c=self.c, success=self.success,
                                references=self.references, meta=json.dumps(self.meta))
            f.flush()
            os.fsync(f.fileno())
        tmp.replace(path)

    @classmethod
    def load(cls, path, expect: dict | None = None) -> "AISDataset":
        """Load, and check that the metadata entries in `expect` match (e.g. demonstration, horizon)."""
        path = Path(path)
        f = read_npz(path, "dataset", ("y", "u", "c", "success", "references", "meta"), DatasetError)
        meta = npz_json(f, "meta", path, "dataset", DatasetError)
        y, u, c, success, refs = f["y"], f["u"], f["c"], f["success"], f["references"]
        shapes = {k: f[k].shape for k in ("y", "u", "c", "success", "references")}
        E = len(y) if y.ndim else -1
        if not (y.ndim == 3 and u.ndim == 3 and c.shape == y.shape[:2] and u.shape[:2] == (E, y.shape[1] - 1)
                and success.shape == (E,) and refs.ndim == 3 and refs.shape[1:] == y.shape[1:]):
            raise DatasetError(f"dataset {path}: inconsistent shapes {shapes}; expected y (E, T+1, obs), "
                               f"u (E, T, act), c (E, T+1), success (E,), references (demos, T+1, obs)")
        if any(a.dtype.kind not in "biuf" for a in (y, u, c, success, refs)):
            raise DatasetError(f"dataset {path}: non-numeric arrays "
                               f"{ {k: str(f[k].dtype) for k in shapes if f[k].dtype.kind not in 'biuf'} }")
        data = cls(y, u, c, success.astype(bool), refs, meta)
        if meta.get("format") != FORMAT:
            raise DatasetError(f"dataset {path}: format {meta.get('format')!r}, expected {FORMAT!r}")
        for k, v in (expect or {}).items():
            if meta.get(k) != v:
                raise DatasetError(f"dataset {path}: {k} is {meta.get(k)!r}, expected {v!r}")
        return data

    @property
    def cost(self) -> DemonstrationCost:
        """The demonstration cost (eq. 5.1) the labels c were computed with."""
        return DemonstrationCost(self.references, {"backend": self.meta.get("backend", ""),
                                                   **self.meta.get("cost_meta", {})})


DATASET_DEMONSTRATION = "open-loop-sparse7"     # the backend's stage 1 in 7 sparse moves


def generate_dataset(out, demonstration=None, *, stage=1, episodes: int = 400,
                     seed: int = 0, action_range: float = 0.01, cost: DemonstrationCost | None = None,
                     cost_samples: int = 30, cost_seed: int = 20210603, executor="process",
                     backend: str | None = None, progress=None) -> AISDataset:
    """Generate (or resume) the dataset at `out`, keeping each episode as it finishes.

    The cost's references go to `<out>.partial.npz` first, then each episode, as it finishes, to the journal
    `<out>.episodes.jsonl` (lacectl.run.journal: a line each, fsynced, kept through a kill); the same call again
    continues from them (a journal of other arguments is refused), and a finished dataset is `out` alone. While
    it runs, `<out>.lock` keeps a second generation of the same `out` from starting. Stopped by SIGINT/SIGTERM,
    it raises Interrupted saying what it kept.

    demonstration: an open-loop one, by default the backend's stage 1 in 7 sparse moves. executor: as evaluate's
    (an executor object, or a name opened for this call). backend: default the one the demonstration, executor or
    cost records (and a resumed file must agree)."""
    out = Path(out)
    demo, backend = resolve_demonstration(demonstration or DATASET_DEMONSTRATION, backend,
                                          **recorded_backends(executor, cost))
    policy = demo.policy(stage)
    T = len(policy)
    if int(episodes) != episodes or episodes < 1:
        raise ConfigError(f"episodes = {episodes!r}: must be a positive integer")
    if not 0 <= action_range <= 0.1:
        raise ConfigError(f"action_range = {action_range!r}: expected 0 to 0.1 m")
    if policy.kind != "open-loop":
        raise ConfigError(f"{demo.name}: the AIS model's actions are open-loop moves; got a {policy.kind} policy")
    want = {"format": FORMAT, "demonstration": demo.name, "demonstration_vector": policy.vector.tolist(),
            "stage": str(stage), "horizon": T, "seed": seed, "action_range": action_range, "backend": backend,
            "episodes_requested": int(episodes), "cost_samples": cost_samples, "cost_seed": cost_seed}
    partial, journal = (out.with_name(out.name + s) for s in (".partial.npz", ".episodes.jsonl"))
    with RunLock(out.with_name(out.name + ".lock"), f"dataset {out}"), executor_for(executor, backend) as ex:
        if partial.exists() or out.exists():
            done = AISDataset.load(partial if partial.exists() else out,
                                   {k: v for k, v in want.items() if k != "episodes_requested"})
            cost = done.cost
            if done.episodes >= episodes:
                return done
        else:
            if cost is None:
                conds = [InitialCondition.nominal()] + sample_conditions(cost_samples, cost_seed, "cost")
                cost = build_demonstration_cost(demo, conds, stage, executor=ex, backend=backend)
            if cost.horizon != T + 1:
                raise ConfigError(f"cost horizon {cost.horizon} does not fit {T} moves ({T + 1} observations)")
            done = AISDataset(np.zeros((0, T + 1, OBS_DIM)), np.zeros((0, T, ACT_DIM)), np.zeros((0, T + 1)),
                              np.zeros(0, bool), cost.references, {**want, "cost_meta": cost.meta, "episodes": 0})
            done.save(partial)                        # the references, before any episode runs
        conds = sample_conditions(episodes, seed, "ais")
        lo, hi = policy.bounds
        jobs = []
        for i in range(done.episodes, episodes):
            noise = np.random.default_rng([seed, i]).uniform(-action_range, action_range, policy.vector.size)
            jobs.append(Job(i, policy.with_vector(np.clip(policy.vector + noise, lo, hi)), conds[i],
                            demo.task(stage)))
        start, succeeded = done.episodes, int(done.success.sum())
        run = {"dataset": {k: v for k, v in want.items() if k != "episodes_requested"},
               "references": fingerprint(done.references)}
        with EpisodeLog(journal, run, episodes, resume=True, extra=lambda traj: {"y": traj.y.tolist()}) as log:
            results = run_jobs(ex, jobs, None, progress and (lambda n, _, s, t: progress(
                start + n, episodes, succeeded + s, t)), None, log)
        ys, us, cs = [], [], []
        for e in jobs:
            y = np.full((T + 1, OBS_DIM), np.nan)
            if e.index in log.extras:
                obs = np.array(log.extras[e.index]["y"], dtype=float)
                y[:len(obs)] = obs
            ys.append(y)
            us.append(e.policy.params.reshape(T, ACT_DIM))
            cs.append([cost(y[t], t) if np.isfinite(y[t]).all() else np.nan for t in range(T + 1)])
        done = AISDataset(np.concatenate([done.y, ys]), np.concatenate([done.u, us]),
                          np.concatenate([done.c, cs]),
                          np.concatenate([done.success, [r.succeeded for r in results]]), done.references,
                          {**done.meta, "episodes": episodes, "episodes_requested": int(episodes)})
        done.save(out)
        partial.unlink(missing_ok=True)
        journal.unlink(missing_ok=True)
        return done
