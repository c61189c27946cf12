"""Branch points: an episode's fixed first moves run once per initial condition, later episodes continue from there.

A search over one stage of the tie runs every candidate through the same earlier stages from the same
conditions. A job with a `Branch` says so: its first `branch.moves` moves are the same in every job with the
same key. The worker that runs the first such job saves the system's state after them
(`ShoeSystem.save_state`) with the trajectory so far; every later job of that key restores it and plays only
its own moves. Every continuation starts from a restore, the first one included, so each is bitwise the
same whichever job made the branch point. On MuJoCo (whose saved state is a copy of its whole data) it is
bitwise the episode run from reset, as it was on Drake in one check (benchmark-0, 6 moves, 2 candidates); on
PyBullet it can differ by about 1e-4 m, since Bullet's contact cache is not saved (in that check it did not).

An episode whose first moves end it (a diverged simulation) or fail a stage judged within them stops there
when `branch.stop_if_failed`: the later stages are not run, and the trajectory says why.
"""
from __future__ import annotations

import copy
import hashlib
import weakref
from collections import OrderedDict
from dataclasses import dataclass

import numpy as np

from lacectl.errors import ConfigError
from lacectl.run.rollout import EpisodeLoop, play
from lacectl.run.trajectory import Trajectory

SAVED_PER_WORKER = 32      # branch points a worker keeps (least recently used dropped first)


@dataclass(frozen=True)
class Branch:
    """Where a job may start from a saved state: after its policy's first `moves` moves, run from its
    condition; every job with the same `key` runs those moves identically."""
    key: str
    moves: int
    stop_if_failed: bool = True


def branch_for(policy, moves: int, condition, task, variation=None) -> Branch:
    """The branch point after the first `moves` moves of a parametric `policy` from `condition` (None: the
    nominal start) in `task`, under `variation` (lacectl.task.randomization; None: none): its key is a digest
    of the moves' numbers and structure, the condition, the variation and the stages the task judges within
    those moves."""
    if not hasattr(policy, "truncated"):
        raise ConfigError(f"branch points need a parametric policy (its first moves fixed numbers), not "
                          f"{type(policy).__name__}")
    if not 1 <= moves < len(policy):
        raise ConfigError(f"branch after {moves!r} moves: expected 1 to {len(policy) - 1} (the policy has "
                          f"{len(policy)} moves)")
    first = policy.truncated(moves)
    h = hashlib.sha256()
    for part in (first.kind, repr(first._structure()), repr(sorted((s, e) for s, e in task.stage_ends.items()
                                                                    if e <= moves)),
                 "nominal" if condition is None else condition.label, "" if variation is None else variation.key):
        h.update(part.encode())
    h.update(np.ascontiguousarray(first.params, dtype=float).tobytes())
    if condition is not None:
        h.update(np.ascontiguousarray(condition.offsets, dtype=float).tobytes())
    return Branch(h.hexdigest()[:24], int(moves))


def prefix_failed(traj: Trajectory, moves: int) -> bool:
    """Whether the episode ended, or a stage judged, within its first `moves` moves failed."""
    return len(traj.records) < moves or bool(traj.failures)


class BranchPoints:
    """A worker's branch points, by key: the saved state (None where the first moves failed), the
    trajectory up to it and (weakly) the system it was saved on, the only one it restores to. `made` and
    `reused` count how jobs were served."""

    def __init__(self, size: int = SAVED_PER_WORKER):
        self.size = int(size)
        self._saved: OrderedDict[str, tuple] = OrderedDict()
        self.made = self.reused = 0

    def rollout(self, system, job) -> tuple[Trajectory, str]:
        """Job's episode from its branch point (made here if this worker holds none that still restores);
        returns the trajectory and 'made' or 'reused'."""
        b = job.branch
        entry, how = self._saved.get(b.key), "reused"
        if entry is not None and entry[0] is not None and entry[2]() is not system:   # saved on another system
            entry = None
        if entry is not None and entry[0] is not None:
            try:
                system.restore_state(entry[0])
            except ValueError:      # e.g. PyBullet's states last until its next reset
                entry = None
        if entry is None:
            entry, how = self._make(system, job), "made"
        self._saved[b.key] = entry
        self._saved.move_to_end(b.key)
        while len(self._saved) > self.size:
            self._saved.popitem(last=False)
        if how == "made":
            self.made += 1
        else:
            self.reused += 1
        state, prefix, _ = entry
        loop = EpisodeLoop(system, job.task, variation=job.variation)
        loop.trajectory = copy.deepcopy(prefix)
        loop.ended = False
        if state is None:
            loop.finish()
            return loop.trajectory, how
        return play(loop, job.policy, loop.trajectory.observations[-1]), how

    def _make(self, system, job) -> tuple:
        b = job.branch
        loop = EpisodeLoop(system, job.task, variation=job.variation)
        obs = loop.start(job.condition)
        job.policy.reset(*loop.seen(obs))
        traj = play(loop, job.policy, obs, until=b.moves)
        if loop.ended or (b.stop_if_failed and prefix_failed(traj, b.moves)):
            return None, copy.deepcopy(traj), weakref.ref(system)
        state = system.save_state()
        system.restore_state(state)     # the first continuation starts from a restore, as every later one
        return state, copy.deepcopy(traj), weakref.ref(system)
