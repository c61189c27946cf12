"""The one episode loop, and rollout(): any policy on any ShoeSystem, one code path for all.

`EpisodeLoop` runs a Task on a system a move at a time: reset to an initial
condition, then per move execute it, observe, stop on a diverged simulation,
and judge the stages that end there. `rollout()` feeds it a policy's moves;
the Gymnasium env (lacectl.envs) feeds it the agent's actions. A diverged
simulation or an invalid move ends the episode as failed, with the reason in
the Trajectory; it never raises into a long run. Every failure is kept, in
order: a run that missed stage 1 and later broke a lace reports both.

A policy is anything with reset(observation, system) and
act(observation, t, system) -> Move (see lacectl.controllers.policies).
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from lacectl.errors import MoveError, PolicyError
from lacectl.sim.inputs import Move
from lacectl.task.task import Task


@dataclass
class Trajectory:
    """One episode: per move the observation before it, the move, and what happened."""
    observations: list = field(default_factory=list)   # Observation, T + 1 of them
    moves: list = field(default_factory=list)          # (8,) arrays
    settled: list = field(default_factory=list)
    contacts: list = field(default_factory=list)       # most contacts during each move
    grip_force: list = field(default_factory=list)     # N: largest gripper-lace normal force during each move
    joint_excess: list = field(default_factory=list)   # rad: furthest past the joint limit during each move
    sim_time: list = field(default_factory=list)       # sim seconds each move took
    wall_time: list = field(default_factory=list)
    success: dict = field(default_factory=dict)        # {stage: bool}
    failures: list = field(default_factory=list)       # every failure, in order
    costs: np.ndarray | None = None                    # demonstration cost per observation
    policy_info: list = field(default_factory=list)    # per move, the policy's `step_info` if it has one

    @property
    def failure(self) -> str:
        """Every failure of the episode, '; '-separated ('' if none)."""
        return "; ".join(self.failures)

    @property
    def y(self) -> np.ndarray:
        return np.stack([o.y for o in self.observations])

    @property
    def succeeded(self) -> bool:
        return bool(self.success) and all(self.success.values()) and not self.failures


class EpisodeLoop:
    """A Task on a system, one move at a time: start(ic), then step(move) until `done`."""

    def __init__(self, system, task: Task, callback=None):
        self.system, self.task, self.callback = system, task, callback
        self.trajectory = Trajectory()
        self.ended = True

    @property
    def t(self) -> int:
        """Moves done so far."""
        return len(self.trajectory.moves)

    @property
    def done(self) -> bool:
        return self.ended or self.t >= self.task.moves

    def start(self, ic=None):
        """Reset the system to initial condition `ic` (None: nominal); returns the first observation."""
        obs = self.system.reset(ic)
        self.trajectory = Trajectory(observations=[obs])
        self.ended = False
        return obs

    def fail(self, why: str) -> None:
        """End the episode here with reason `why`."""
        self.trajectory.failures.append(why)
        self._finish()

    def step(self, move, info=None):
        """Execute one move (a Move or its (2, 4) / (8,) numbers); returns (observation, MoveResult),
        or (None, None) where the move was invalid and the episode ended."""
        if self.done:
            raise RuntimeError("step() after the episode ended: call start()")
        t, traj = self.t, self.trajectory
        try:
            move = move if isinstance(move, Move) else Move(move)
        except MoveError as e:
            self.fail(f"move {t}: invalid move: {e}")
            return None, None
        wall = time.perf_counter()
        res = self.system.move(move, callback=self.callback)
        obs = self.system.observe()
        traj.moves.append(move.vector)
        traj.policy_info.append(info)
        traj.settled.append(res.settled)
        traj.contacts.append(res.max_contacts)
        traj.grip_force.append(res.max_grip_force)
        traj.joint_excess.append(res.max_joint_excess)
        traj.sim_time.append(res.duration)
        traj.wall_time.append(time.perf_counter() - wall)
        traj.observations.append(obs)
        if res.diverged:
            self.fail(f"move {t}: simulation diverged: {res.reason}")
            return obs, res
        for stage in self.task.ending_after(t + 1):
            settle = self.task.settle(stage)
            if settle > 0:      # the grippers hold still first; the episode's last observation is after it
                held = self.system.hold(settle)
                obs = traj.observations[-1] = self.system.observe()
                traj.sim_time[-1] += held.duration
                traj.grip_force[-1] = max(traj.grip_force[-1], held.max_grip_force)
                traj.joint_excess[-1] = max(traj.joint_excess[-1], held.max_joint_excess)
                if held.diverged:
                    self.fail(f"stage {stage}: simulation diverged while the grippers held: {held.reason}")
                    return obs, held
            ok, why = self.task.judge(stage, self.system, obs)
            traj.success[stage] = ok
            if not ok:
                traj.failures.append(f"stage {stage}: {why}")
        if self.done:
            self._finish()
        return obs, res

    def _finish(self):
        self.ended = True
        for stage in self.task.stage_ends:
            self.trajectory.success.setdefault(stage, False)
        if self.task.cost is not None:
            self.trajectory.costs = self.task.cost.of_trajectory(self.trajectory)


def rollout(system, policy, ic=None, *, task: Task | None = None, callback=None) -> Trajectory:
    """Run `policy` from initial condition `ic` in `task` (default: the task the policy names, or its
    moves with no stage judged); `callback(system)` is called at every setpoint update."""
    task = Task.for_policy(policy) if task is None else task
    loop = EpisodeLoop(system, task, callback)
    obs = loop.start(ic)
    policy.reset(obs, system)
    while not loop.done:
        try:
            move = policy.act(obs, loop.t, system)
        except (MoveError, PolicyError) as e:
            loop.fail(f"move {loop.t}: invalid move: {e}")
            break
        obs, _ = loop.step(move, getattr(policy, "step_info", None))
    return loop.trajectory


def run_demonstration(system, demonstration="", ic=None, stage="all", callback=None) -> Trajectory:
    """Run a demonstration (default: the backend's open-loop one) through `stage`, judging each stage."""
    from lacectl.controllers.demonstration import Demonstration
    demo = (demonstration if isinstance(demonstration, Demonstration)
            else Demonstration.load(demonstration or f"{system.info.backend}-open-loop"))
    return rollout(system, demo.policy(stage), ic, task=demo.task(stage), callback=callback)
