"""rollout(): one episode of any policy on any ShoeSystem, one code path for all.

A policy is anything with reset(observation, system) and
act(observation, t, system) -> Move (see lacectl.policies).
A diverged simulation or an invalid move ends the rollout as failed, with the
reason in the Trajectory; it never raises into a long run.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from .policies import PolicyError
from .primitives import Move, MoveError
from .success import stage1_success, tie_success


def check_stage(system, stage: int, obs) -> tuple[bool, str]:
    if stage == 1:
        return stage1_success(obs, system.gripper_lace_contacts(), system.scene.shoe.center[2]
                              + system.scene.shoe.radius)
    if stage == 2:
        ok = tie_success(obs)
        return ok, "" if ok else "the laces do not wrap each other"
    raise ValueError(f"stage = {stage!r}: no success check")


@dataclass
class Trajectory:
    """One episode: per move the observation before it, the move, and what happened."""
    observations: list = field(default_factory=list)   # Observation, T + 1 of them
    moves: list = field(default_factory=list)          # (8,) arrays
    settled: list = field(default_factory=list)
    contacts: list = field(default_factory=list)       # most contacts during each move
    sim_time: list = field(default_factory=list)       # sim seconds each move took
    wall_time: list = field(default_factory=list)
    success: dict = field(default_factory=dict)        # {stage: bool}
    failure: str = ""
    costs: np.ndarray | None = None                    # demonstration cost per observation
    policy_info: list = field(default_factory=list)    # per move, the policy's `step_info` if it has one

    @property
    def y(self) -> np.ndarray:
        return np.stack([o.y for o in self.observations])

    @property
    def u(self) -> np.ndarray:
        return np.array(self.moves).reshape(-1, 8)

    @property
    def succeeded(self) -> bool:
        return bool(self.success) and all(self.success.values()) and not self.failure


def rollout(system, policy, ic=None, *, stage_ends: dict | None = None, n_moves: int | None = None,
            cost=None, callback=None) -> Trajectory:
    """Run `policy` from initial condition `ic`; check each stage where `stage_ends` says it ends."""
    stage_ends = dict(stage_ends or {})
    if n_moves is None:
        n_moves = max(stage_ends.values()) if stage_ends else len(policy)
    traj = Trajectory()
    obs = system.reset(ic)
    traj.observations.append(obs)
    policy.reset(obs, system)
    for t in range(n_moves):
        try:
            move = policy.act(obs, t, system)
            move = move if isinstance(move, Move) else Move(move)
        except (MoveError, PolicyError) as e:
            traj.failure = f"move {t}: invalid move: {e}"
            break
        wall = time.perf_counter()
        res = system.move(move, callback=callback)
        obs = system.observe()
        traj.moves.append(move.vector)
        traj.policy_info.append(getattr(policy, "step_info", None))
        traj.settled.append(res.settled)
        traj.contacts.append(res.max_contacts)
        traj.sim_time.append(res.duration)
        traj.wall_time.append(time.perf_counter() - wall)
        traj.observations.append(obs)
        if res.diverged:
            traj.failure = f"move {t}: simulation diverged: {res.reason}"
            break
        for stage, end in stage_ends.items():
            if end == t + 1:
                ok, why = check_stage(system, stage, obs)
                traj.success[stage] = ok
                if not ok and not traj.failure:
                    traj.failure = f"stage {stage}: {why}"
    for stage in stage_ends:
        traj.success.setdefault(stage, False)
    if cost is not None:
        traj.costs = cost.of_trajectory(traj)
    return traj


def run_demonstration(system, demonstration="", ic=None, stage="all", callback=None) -> Trajectory:
    """Run a demonstration (default: the backend's open-loop one) through `stage`, checking each stage."""
    from .demonstration import Demonstration
    demo = (demonstration if isinstance(demonstration, Demonstration)
            else Demonstration.load(demonstration or f"{system.info.backend}-open-loop"))
    return rollout(system, demo.policy(stage), ic, stage_ends=demo.stage_ends(stage), callback=callback)
