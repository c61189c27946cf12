"""The demonstration cost (thesis eq. 4.1 / 5.1).

c_t(y) = min over demonstrations d of ||y - ybar_{d,t}||^2, where time
corresponds by move index and the demonstrations are observation sequences of
successful demonstration runs from sampled initial conditions.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from lacectl.errors import ConfigError, FileFormatError
from lacectl.files import npz_json, read_npz, shipped
from lacectl.sim.scene import SceneConfig
from lacectl.task.success import FIRST_THROW_LINK, FIRST_THROW_REACH, MID, check_first_throw, shoe_top


DIVERGED_COST = 1e6   # the cost of a state that is no longer finite


class DemonstrationCost:
    """c_t(y) against reference observation sequences (demos, T + 1, dim); `meta` says where they came from."""

    def __init__(self, references: np.ndarray, meta: dict | None = None):
        refs = np.asarray(references, dtype=float)
        if refs.ndim != 3 or refs.shape[0] == 0:
            raise ConfigError(f"references: expected shape (demos, T + 1, dim), got {refs.shape}")
        if not np.all(np.isfinite(refs)):
            raise ConfigError("references: non-finite values")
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
            raise ConfigError("no successful trajectory to build a demonstration cost from")
        lengths = {len(y) for y in good}
        if len(lengths) != 1:
            raise ConfigError(f"trajectories differ in length: {sorted(lengths)}")
        return cls(np.stack(good), {**(meta or {}), "n_demonstrations": len(good)})

    def __call__(self, y: np.ndarray, t: int) -> float:
        y = np.asarray(y, dtype=float)
        if y.shape != self.references.shape[2:]:
            raise ConfigError(f"y: expected shape {self.references.shape[2:]}, got {y.shape}")
        if not 0 <= t < self.horizon:
            raise ConfigError(f"t = {t}: cost defined for t in [0, {self.horizon - 1}]")
        return float(np.min(np.sum((self.references[:, t] - y) ** 2, axis=1)))

    def final(self, y: np.ndarray) -> float:
        """The cost of y against the references' final states: comparable across policies of any length."""
        return self(y, self.horizon - 1)

    def of_trajectory(self, traj) -> np.ndarray:
        y = traj.y
        return np.array([self(y[t], t) for t in range(min(len(y), self.horizon))])

    def save(self, path) -> Path:
        """Write the cost as an .npz; returns the path written (".npz" is added where `path` lacks it)."""
        path = Path(path)
        if not path.name.endswith(".npz"):
            path = path.with_name(path.name + ".npz")
        np.savez_compressed(path, references=self.references, meta=json.dumps(self.meta))
        return path

    def of_episode(self, traj) -> tuple[float, float, list]:
        """(final, total, per step) cost of an episode.

        final: the last observation against the references' final states. total: sum over the
        horizon of c_t(y_t), where an episode that ended early (diverged, invalid move) stays at
        its last observation for the remaining steps, so stopping early never pays.
        """
        ys = [o.y for o in traj.observations]
        ys += [ys[-1]] * (self.horizon - len(ys))
        per_step = [self(y, t) if np.all(np.isfinite(y)) else DIVERGED_COST for t, y in enumerate(ys[:self.horizon])]
        final = self.final(ys[-1]) if np.all(np.isfinite(ys[-1])) else DIVERGED_COST
        return (float(min(final, DIVERGED_COST)), float(min(sum(per_step), DIVERGED_COST * self.horizon)),
                [float(c) for c in per_step])

    @classmethod
    def shipped(cls, backend: str, stage) -> "DemonstrationCost | None":
        """The cost shipped for a backend and stage (lacectl/data/costs/), or None if there is none."""
        path = shipped("costs", f"{backend}-stage{stage}", ".npz")
        return cls.load(path) if path.is_file() else None

    @classmethod
    def resolve(cls, cost, backend: str, stage, *, throw: bool = False) -> "DemonstrationCost | ThrowCost | None":
        """What a run scores with, from what its caller gave: 'default' (the shipped one for `backend` and
        `stage`, None where none ships), a DemonstrationCost as is, or None (no cost); with `throw` (a search's
        fitness) also 'throw' or a ThrowCost. Anything else is refused the same way at every entry point
        (evaluate, the search, the env)."""
        if isinstance(cost, cls) or cost is None or (throw and isinstance(cost, ThrowCost)):
            return cost
        if isinstance(cost, str) and cost == "default":
            return cls.shipped(backend, stage)
        if throw and isinstance(cost, str) and cost == "throw":
            return ThrowCost()
        if throw and isinstance(cost, str) and cost.startswith("throw:"):     # 'throw:0.25', with a margin
            try:
                return ThrowCost(float(cost[6:]))
            except ValueError:
                raise ConfigError(f"cost = {cost!r}: expected 'throw:MARGIN', a number 0 <= MARGIN < 1") from None
        also = "'throw', 'throw:MARGIN', " if throw else ""
        raise ConfigError(f"cost = {cost!r}: expected 'default', {also}a DemonstrationCost or None")

    @classmethod
    def load(cls, path) -> "DemonstrationCost":
        """A cost file written by save (lacectl.files.read_npz: plain arrays only)."""
        f = read_npz(path, "cost", ("references", "meta"))
        meta = npz_json(f, "meta", path, "cost")
        try:
            return cls(f["references"], meta)
        except (ValueError, TypeError) as e:          # ConfigError included
            raise FileFormatError(f"cost {path}: {e}") from e


class ThrowCost:
    """A topological cost of the first throw, the distance the thesis wished for ("more topological or
    task-specific", section 4.2): of an episode's final state, how far the laces' |linking integral| falls short
    of a throw, in units of FIRST_THROW_LINK, plus how much farther from the shoe top than FIRST_THROW_REACH they
    come closest, in units of that reach (at most 2). With margin 0 it is 0 exactly where stage 2's check passes;
    a margin m asks for more than the check, |Lk| >= (1 + m) FIRST_THROW_LINK and a crossing within
    (1 - m) FIRST_THROW_REACH, so a search keeps a gradient past the threshold instead of a floor of ties that
    pass by a hair. It knows neither a demonstration nor the moves: only the knot."""
    horizon = 1

    def __init__(self, margin: float = 0.0):
        if not (np.isfinite(margin) and 0.0 <= margin < 1.0):
            raise ConfigError(f"throw margin = {margin!r}: expected 0 <= margin < 1")
        self.margin = float(margin)
        self.meta = {"cost": "throw", **({"margin": self.margin} if self.margin else {})}

    def of_episode(self, traj) -> tuple[float, float, list]:
        """(final, total, per step) as DemonstrationCost.of_episode gives them; here all three the final state's."""
        obs = traj.observations[-1]
        if not np.all(np.isfinite(obs.y)):
            return DIVERGED_COST, DIVERGED_COST, [DIVERGED_COST]
        scene = SceneConfig.from_dict(traj.meta["scene"]) if traj.meta.get("scene") else SceneConfig()
        r = check_first_throw(obs.keypoints, shoe_top(scene), FIRST_THROW_REACH, shoe_index=MID)
        link, reach = FIRST_THROW_LINK * (1 + self.margin), FIRST_THROW_REACH * (1 - self.margin)
        short = max(0.0, link - abs(r.linking)) / FIRST_THROW_LINK
        far = min(2.0, max(0.0, r.distance - reach) / FIRST_THROW_REACH)
        c = float(short + far)
        return c, c, [c]
