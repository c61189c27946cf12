"""The shoe-tying task: its stages, where each ends, how each is judged, and the cost.

In the spirit of dm_control's Physics / Task / Environment split: a ShoeSystem is
the physics, a Task says what counts as doing well in it, and one episode loop
(lacectl.run.episode) drives the two for `rollout()` and the Gymnasium env alike.

A stage is judged once, after the move where it ends (and, where it asks, after
the grippers have held still a while). Its check sees the system and the
observation then and answers (success, why not). A new stage or check is one
entry in STAGES.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from lacectl.errors import ConfigError
from lacectl.task.cost import DIVERGED_COST, DemonstrationCost
from lacectl.task.success import bow_tied, first_throw, laces_lifted, loops_formed, second_throw


@dataclass(frozen=True)
class StageSpec:
    """A stage of the tie: its name, its check(system, observation) -> (success, why not), and how long
    the grippers hold still before it is judged (0: judged as the stage's last move ends)."""
    name: str
    check: Callable
    settle: float = 0.0


STAGES = {1: StageSpec("lift both laces", laces_lifted),
          2: StageSpec("first throw", first_throw, settle=1.0),
          3: StageSpec("loops formed", loops_formed, settle=0.5),
          4: StageSpec("second throw", second_throw, settle=0.5),
          5: StageSpec("bow", bow_tied, settle=2.0)}


class Task:
    """Which stages are judged after which move, for how many moves an episode runs, and its cost.

    stage_ends: {stage: number of moves done when it is judged}, e.g. {1: 4, 2: 12}.
    moves: how many moves an episode runs (default: until the last stage ends).
    cost: the demonstration cost (eq. 4.1) of the observations, or None.
    """

    def __init__(self, stage_ends: dict | None = None, *, moves: int | None = None,
                 cost: DemonstrationCost | None = None):
        ends = dict(stage_ends or {})
        for stage, end in ends.items():
            if stage not in STAGES:
                raise ConfigError(f"stage {stage!r}: no such stage; known {sorted(STAGES)}")
            if not (isinstance(end, (int, np.integer)) and end >= 1):
                raise ConfigError(f"stage {stage} ends after {end!r} moves: expected a positive integer")
        if moves is None:
            if not ends:
                raise ConfigError("a task needs stage_ends or a number of moves")
            moves = max(ends.values())
        if not (isinstance(moves, (int, np.integer)) and moves >= max(ends.values(), default=1)):
            raise ConfigError(f"moves = {moves!r}: expected a positive integer, at least the last stage's end")
        if cost is not None and not isinstance(cost, DemonstrationCost):
            raise ConfigError(f"cost = {cost!r}: expected a DemonstrationCost or None")
        self.stage_ends, self.moves, self.cost = ends, int(moves), cost

    @classmethod
    def for_policy(cls, policy, cost: DemonstrationCost | None = None) -> "Task":
        """The task a policy says it runs in (its `stage_ends`), else its moves with no stage judged."""
        ends = getattr(policy, "stage_ends", None)
        if callable(ends):
            ends = None
        if ends:
            return cls(ends, cost=cost)
        try:
            return cls(moves=len(policy), cost=cost)
        except TypeError:
            raise ConfigError(f"policy {type(policy).__name__}: it has no length and no stage_ends; "
                              f"pass task=Task({{stage: moves}})") from None

    def without_cost(self) -> "Task":
        """The same stages and length, no cost: what a worker needs to run an episode."""
        return Task(self.stage_ends, moves=self.moves)

    def ending_after(self, moves_done: int) -> list[int]:
        """The stages judged once `moves_done` moves have run."""
        return [s for s, end in self.stage_ends.items() if end == moves_done]

    @staticmethod
    def settle(stage: int) -> float:
        """Seconds the grippers hold still before `stage` is judged."""
        return STAGES[stage].settle

    @staticmethod
    def judge(stage: int, system, observation) -> tuple[bool, str]:
        """Stage `stage`'s check on the system as it is now: (success, why not)."""
        if stage not in STAGES:
            raise ConfigError(f"stage = {stage!r}: no success check; known {sorted(STAGES)}")
        return STAGES[stage].check(system, observation)

    def reward(self, y: np.ndarray, t: int) -> float:
        """Minus the demonstration cost of y after t moves (the final states' past the horizon); 0 without
        a cost, -DIVERGED_COST where y is not finite."""
        if not np.all(np.isfinite(y)):
            return -DIVERGED_COST
        if self.cost is None:
            return 0.0
        return -(self.cost(y, t) if t < self.cost.horizon else self.cost.final(y))

    def __repr__(self):
        return f"Task({self.stage_ends}, moves={self.moves}, cost={'yes' if self.cost is not None else None})"
