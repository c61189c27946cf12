"""The demonstration cost (thesis eq. 4.1 / 5.1).

c_t(y) = min over demonstrations d of ||y - ybar_{d,t}||^2, where time
corresponds by move index and the demonstrations are observation sequences of
successful demonstration runs from sampled initial conditions.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np


class DemonstrationCost:
    def __init__(self, references: np.ndarray, meta: dict | None = None):
        refs = np.asarray(references, dtype=float)
        if refs.ndim != 3 or refs.shape[0] == 0:
            raise ValueError(f"references: expected shape (demos, T + 1, dim), got {refs.shape}")
        if not np.all(np.isfinite(refs)):
            raise ValueError("references: non-finite values")
        self.references = refs
        self.meta = dict(meta or {})

    @property
    def horizon(self) -> int:
        return self.references.shape[1]

    @classmethod
    def from_trajectories(cls, trajectories, meta=None) -> "DemonstrationCost":
        """From successful trajectories (failed ones are skipped), all of the same length."""
        good = [t.y for t in trajectories if t.succeeded]
        if not good:
            raise ValueError("no successful trajectory to build a demonstration cost from")
        lengths = {len(y) for y in good}
        if len(lengths) != 1:
            raise ValueError(f"trajectories differ in length: {sorted(lengths)}")
        return cls(np.stack(good), {**(meta or {}), "n_demonstrations": len(good)})

    def __call__(self, y: np.ndarray, t: int) -> float:
        y = np.asarray(y, dtype=float)
        if y.shape != self.references.shape[2:]:
            raise ValueError(f"y: expected shape {self.references.shape[2:]}, got {y.shape}")
        if not 0 <= t < self.horizon:
            raise ValueError(f"t = {t}: cost defined for t in [0, {self.horizon - 1}]")
        return float(np.min(np.sum((self.references[:, t] - y) ** 2, axis=1)))

    def final(self, y: np.ndarray) -> float:
        """The cost of y against the references' final states: comparable across policies of any length."""
        return self(y, self.horizon - 1)

    def of_trajectory(self, traj) -> np.ndarray:
        y = traj.y
        return np.array([self(y[t], t) for t in range(min(len(y), self.horizon))])

    def save(self, path) -> None:
        np.savez_compressed(path, references=self.references, meta=json.dumps(self.meta))

    @classmethod
    def load(cls, path) -> "DemonstrationCost":
        with np.load(Path(path), allow_pickle=False) as f:
            return cls(f["references"], json.loads(str(f["meta"])))


def build_demonstration_cost(demonstration, conditions, stage=1, **evaluate_options) -> DemonstrationCost:
    """Run `demonstration` from each condition (through `evaluate`); keep the successful runs as references."""
    from .evaluation import evaluate
    res = evaluate(demonstration, conditions, stage=stage, cost=None, keep_trajectories=True, **evaluate_options)
    trajs = [res.trajectories[e.index] for e in res.episodes if e.succeeded]
    meta = {"demonstration": res.policy, "stage": str(stage), "backend": res.backend,
            "conditions": [e.condition for e in res.episodes if e.succeeded]}
    return DemonstrationCost.from_trajectories(trajs, meta)
