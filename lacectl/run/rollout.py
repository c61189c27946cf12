"""The one episode loop, and rollout(): any policy on any ShoeSystem, one code path for all.

`EpisodeLoop` runs a Task on a system a move at a time: reset to an initial
condition, then per move execute it, observe, stop on a diverged simulation,
and judge the stages that end there. `rollout()` feeds it a policy's moves;
the Gymnasium env (lacectl.envs) feeds it the agent's actions. A diverged
simulation or an invalid move ends the episode as failed, with the reason in
the Trajectory; it never raises into a long run. Every failure is kept, in
order: a run that missed stage 1 and later broke a lace reports both.

A policy is anything with reset(observation, system) and act(observation, t, system) returning the
move (a Move or its numbers; see lacectl.controllers.policies) or, as Gymnasium's step returns its
info, (move, info) with info a dict of plain data about the step: rollout keeps it with the move
(MoveRecord.policy_info, None where act returned the move alone).
"""
from __future__ import annotations

import time

import numpy as np

from lacectl.errors import MoveError, PolicyError
from lacectl.run.perception import sensed
from lacectl.run.records import LacePoses, MoveRecord
from lacectl.run.trajectory import Trajectory
from lacectl.sim.inputs import Move
from lacectl.task.task import Task
from lacectl.controllers.demonstration import Demonstration


class EpisodeLoop:
    """A Task on a system, one move at a time: start(ic), then step(move) until `done`.

    The system must be built for the episode's variation's physics, if any (`Variation.scene`); the loop
    applies its perception (lacectl.run.perception.sensed) to what `seen` hands the policy. Every
    observation's lace link and gripper poses are kept (`Trajectory.links`), enough to redraw the episode;
    with `pose_every` (sim seconds) poses between them too (`Trajectory.frames`), for a smooth replay."""

    def __init__(self, system, task: Task, callback=None, pose_every: float | None = None, variation=None):
        if pose_every is not None and not (np.isfinite(pose_every) and pose_every > 0):
            raise ValueError(f"pose_every = {pose_every!r}: expected a positive number of sim seconds or None")
        self.system, self.task, self.callback, self.pose_every = system, task, callback, pose_every
        self.variation = variation      # lacectl.task.randomization.Variation: what the policy sees (None: exact)
        self.trajectory = Trajectory()
        self.ended = True
        self._next_pose = 0.0

    @property
    def t(self) -> int:
        """Moves done so far."""
        return len(self.trajectory.records)

    @property
    def done(self) -> bool:
        return self.ended or self.t >= self.task.moves

    def start(self, ic=None):
        """Reset the system to initial condition `ic` (None: nominal); returns the first observation."""
        obs = self.system.reset(ic)
        info = self.system.info
        self.trajectory = Trajectory(observations=[obs], meta={
            "backend": info.backend, "engine_version": info.version, "scene": self.system.scene.to_dict(),
            "stage_ends": {str(k): int(v) for k, v in self.task.stage_ends.items()}, "moves_planned": self.task.moves,
            "condition": "nominal" if ic is None else (ic.label or "unnamed"),
            "offsets": None if ic is None else np.asarray(ic.offsets, dtype=float).tolist(),
            **({} if self.variation is None else {"variation": self.variation.summary()})})
        self._keep_poses()
        self.ended = False
        return obs

    def _keep_poses(self, replace: bool = False) -> None:
        poses = LacePoses.of(self.system, self.t)
        traj = self.trajectory
        if replace:
            traj.links[-1] = poses
        else:
            traj.links.append(poses)
        if self.pose_every is not None:
            if replace and traj.frames and traj.frames[-1].time >= poses.time - 1e-12:
                traj.frames[-1] = poses
            else:
                traj.frames.append(poses)
            self._next_pose = poses.time + self.pose_every

    def _on_update(self, system) -> None:
        if self.callback is not None:
            self.callback(system)
        if system.sim_time() >= self._next_pose - 1e-9:
            poses = LacePoses.of(system, self.t)
            self.trajectory.frames.append(poses)
            self._next_pose = max(self._next_pose + self.pose_every, poses.time + 0.5 * self.pose_every)

    def seen(self, observation):
        """(observation, system) as the policy sees them now (lacectl.run.perception)."""
        return sensed(observation, self.system, self.variation, self.t)

    def fail(self, why: str) -> None:
        """End the episode here with reason `why`."""
        self.trajectory.failures.append(why)
        self.finish()

    def step(self, move, info=None):
        """Execute one move (a Move or its (2, 4) / (8,) numbers), keeping `info` (the policy's, plain data) with it
        in its MoveRecord; returns (observation, MoveResult), or (None, None) where the move was invalid and the
        episode ended."""
        if self.done:
            raise RuntimeError("step() after the episode ended: call start()")
        t, traj = self.t, self.trajectory
        try:
            move = move if isinstance(move, Move) else Move(move)
        except MoveError as e:
            self.fail(f"move {t}: invalid move: {e}")
            return None, None
        wall = time.perf_counter()
        res = self.system.move(move, callback=self.callback if self.pose_every is None else self._on_update)
        obs = self.system.observe()
        record = MoveRecord(move=move.vector, name=move.name, policy_info=info, settled=res.settled,
                            max_contacts=res.max_contacts, max_grip_force=res.max_grip_force,
                            max_joint_excess=res.max_joint_excess, sim_time=res.duration,
                            wall_time=time.perf_counter() - wall)
        traj.records.append(record)
        traj.observations.append(obs)
        self._keep_poses()
        if res.diverged:
            self.fail(f"move {t}: simulation diverged: {res.reason}")
            return obs, res
        if res.arm_error is not None:
            self.fail(f"move {t}: the arms cannot follow it: {res.arm_error}")
            return obs, res
        for stage in self.task.ending_after(t + 1):
            settle = self.task.settle(stage)
            if settle > 0:      # the grippers hold still first; the episode's last observation is after it
                held = self.system.hold(settle)
                obs = traj.observations[-1] = self.system.observe()
                self._keep_poses(replace=True)
                record.sim_time += held.duration
                record.max_grip_force = max(record.max_grip_force, held.max_grip_force)
                record.max_joint_excess = max(record.max_joint_excess, held.max_joint_excess)
                if held.diverged:
                    self.fail(f"stage {stage}: simulation diverged while the grippers held: {held.reason}")
                    return obs, held
            ok, why = self.task.judge(stage, self.system, obs)
            traj.success[stage] = ok
            if not ok:
                traj.failures.append(f"stage {stage}: {why}")
        if self.done:
            self.finish()
        return obs, res

    def finish(self):
        """End the episode here: every stage not judged counts as failed, the cost is scored."""
        self.ended = True
        for stage in self.task.stage_ends:
            self.trajectory.success.setdefault(stage, False)
        if self.task.cost is not None:
            self.trajectory.costs = self.task.cost.of_trajectory(self.trajectory)


def rollout(system, policy, ic=None, *, task: Task | None = None, callback=None,
            pose_every: float | None = None, variation=None) -> Trajectory:
    """Run `policy` from initial condition `ic` in `task` (default: the task the policy names, or its
    moves with no stage judged); `callback(system)` is called at every setpoint update; `pose_every`
    (sim seconds) keeps the poses between moves too, for a replay (see EpisodeLoop); `variation` (a
    lacectl.task.randomization.Variation, its physics already in `system`) says what the policy sees."""
    task = Task.for_policy(policy) if task is None else task
    loop = EpisodeLoop(system, task, callback, pose_every, variation)
    obs = loop.start(ic)
    policy.reset(*loop.seen(obs))
    return play(loop, policy, obs)


def play(loop: EpisodeLoop, policy, obs, until: int | None = None) -> Trajectory:
    """Step `policy` in `loop` from observation `obs` until the episode ends, or `until` moves are done."""
    while not loop.done and (until is None or loop.t < until):
        try:
            seen_obs, seen_system = loop.seen(obs)
            move, info = _move_and_info(policy.act(seen_obs, loop.t, seen_system))
        except (MoveError, PolicyError) as e:
            loop.fail(f"move {loop.t}: invalid move: {e}")
            break
        obs, _ = loop.step(move, info)
    return loop.trajectory


def _move_and_info(acted) -> tuple:
    """What a policy's act returned as (move, info): a (move, info dict or None) pair, or the move alone (info
    None). A move is never such a pair: its numbers are not a dict."""
    if isinstance(acted, tuple) and len(acted) == 2 and (acted[1] is None or isinstance(acted[1], dict)):
        return acted
    return acted, None


def run_demonstration(system, demonstration="", ic=None, stage="all", callback=None,
                      pose_every: float | None = None) -> Trajectory:
    """Run a demonstration (default: the backend's open-loop one) through `stage`, judging each stage."""
    demo = (demonstration if isinstance(demonstration, Demonstration)
            else Demonstration.load(demonstration or f"{system.info.backend}-open-loop"))
    return rollout(system, demo.policy(stage), ic, task=demo.task(stage), callback=callback, pose_every=pose_every)
