"""Where episodes run: in this process, in a pool of worker processes, or on Ray.

Every executor has `run(episodes) -> iterator of (index, Trajectory | None, error)`,
in completion order. Each worker builds its ShoeSystem once and reuses it for
every episode it gets (reset() restores the built world bitwise, so results
do not depend on which worker ran what). A worker that dies mid-episode is
replaced and its episode retried; an episode that kills its worker more than
`max_retries` times comes back as an error, and every other episode's result
is kept.
"""
from __future__ import annotations

import multiprocessing as mp
import os
import time
import traceback
from collections import deque
from dataclasses import dataclass, field
from multiprocessing.connection import wait

from .scene import SceneConfig


@dataclass
class Episode:
    """One rollout to run: a policy from a condition, checked where its stages end."""
    index: int
    policy: object
    condition: object
    stage_ends: dict
    meta: dict = field(default_factory=dict)


@dataclass
class EpisodeOutput:
    trajectory: object       # Trajectory, or None where the episode raised or killed its worker
    error: str
    worker: str              # who ran it: "pid/episode number on that worker's system"
    wall_time: float


def default_workers() -> int:
    """The cores this process may use."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


def _check_workers(workers):
    if workers is None:
        return default_workers()
    if int(workers) != workers or workers < 1:
        raise ValueError(f"workers = {workers!r}: expected a positive integer")
    return int(workers)


class _EpisodeRunner:
    """A built system and the count of episodes it has run; what every worker holds."""

    def __init__(self, backend: str, scene: dict | None, system=None):
        from .backends import make_system
        self.system = system or make_system(backend, SceneConfig.from_dict(scene) if scene else SceneConfig())
        self.count = 0

    def run(self, episode: Episode) -> EpisodeOutput:
        from .rollout import rollout
        self.count += 1
        t0 = time.perf_counter()
        try:
            traj = rollout(self.system, episode.policy, episode.condition, stage_ends=episode.stage_ends)
            err = ""
        except Exception:   # a bug in a policy must not end a long run; report it per episode
            traj, err = None, traceback.format_exc(limit=3)
        return EpisodeOutput(traj, err, f"{os.getpid()}/{self.count}", time.perf_counter() - t0)


class SerialExecutor:
    """Episodes one after another in this process, on one system (given, or built once)."""
    name = "serial"

    def __init__(self, backend: str = "pybullet", scene: SceneConfig | None = None, system=None):
        self.workers = 1
        self._spec = (backend, scene.to_dict() if scene else None)
        self._runner = _EpisodeRunner(*self._spec, system=system) if system is not None else None

    def run(self, episodes):
        if self._runner is None:
            self._runner = _EpisodeRunner(*self._spec)
        for e in episodes:
            yield e.index, self._runner.run(e)

    def close(self):
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def _process_main(conn, backend, scene):
    runner = _EpisodeRunner(backend, scene)
    conn.send("ready")
    while True:
        try:
            episode = conn.recv()
        except EOFError:
            return
        if episode is None:
            return
        conn.send(runner.run(episode))


class _Process:
    def __init__(self, ctx, backend, scene):
        self.conn, child = ctx.Pipe()
        self.process = ctx.Process(target=_process_main, args=(child, backend, scene), daemon=True)
        self.process.start()
        child.close()
        self.ready = False
        self.episode = None


class ProcessExecutor(SerialExecutor):
    """A pool of worker processes (spawned: no state shared with the parent), kept across runs."""
    name = "process"

    def __init__(self, workers: int | None = None, backend: str = "pybullet", scene: SceneConfig | None = None,
                 max_retries: int = 1):
        self.workers = _check_workers(workers)
        self.max_retries = int(max_retries)
        self._spec = (backend, scene.to_dict() if scene else None)
        self._ctx = mp.get_context("spawn")
        self._pool: list[_Process] = []

    def run(self, episodes):
        queue = deque(episodes)
        attempts: dict[int, int] = {}
        while len(self._pool) < min(self.workers, len(queue)):
            self._pool.append(_Process(self._ctx, *self._spec))
        while queue or any(w.episode is not None for w in self._pool):
            for w in self._pool:
                if w.ready and w.episode is None and queue:
                    w.episode = queue.popleft()
                    w.conn.send(w.episode)
            ready = set(wait([w.conn for w in self._pool] + [w.process.sentinel for w in self._pool]))
            for i, w in enumerate(self._pool):
                if w.conn not in ready and w.process.sentinel not in ready:
                    continue
                try:
                    msg = w.conn.recv() if w.conn.poll() else None
                except (EOFError, OSError):
                    msg = None
                if msg == "ready":
                    w.ready = True
                elif msg is not None:
                    yield w.episode.index, msg
                    w.episode = None
                else:   # the worker is gone (or going): replace it, retry or report its episode
                    w.process.join(1)
                    if w.process.is_alive():
                        w.process.terminate()
                    lost, code = w.episode, w.process.exitcode
                    self._pool[i] = _Process(self._ctx, *self._spec)
                    if lost is None:
                        if not w.ready:
                            raise RuntimeError(f"a worker died while building its system (exit code {code}); workers are "
                                               "spawned, so a script that starts them must do so under "
                                               "`if __name__ == '__main__':`")
                        continue
                    attempts[lost.index] = attempts.get(lost.index, 0) + 1
                    if attempts[lost.index] > self.max_retries:
                        yield lost.index, EpisodeOutput(None, f"worker died (exit code {code}) "
                                                        f"{attempts[lost.index]} times on this episode", "", 0.0)
                    else:
                        queue.appendleft(lost)

    def close(self):
        for w in self._pool:
            try:
                w.conn.send(None)
            except OSError:
                pass
        for w in self._pool:
            w.process.join(5)
            if w.process.is_alive():
                w.process.terminate()
        self._pool = []


class RayExecutor(SerialExecutor):
    """Ray actors, one system each: a local Ray (address=None) or a running cluster's address."""
    name = "ray"

    def __init__(self, workers: int | None = None, backend: str = "pybullet", scene: SceneConfig | None = None,
                 address: str | None = None, max_retries: int = 1):
        try:
            import ray
        except ImportError as e:
            raise ImportError("the Ray executor needs Ray: pip install 'lacectl[ray]'") from e
        self.ray = ray
        if not ray.is_initialized():
            if address:
                ray.init(address=address, logging_level="ERROR")
            else:
                ray.init(num_cpus=_check_workers(workers), include_dashboard=False, logging_level="ERROR",
                         log_to_driver=False)
        self.workers = _check_workers(workers) if workers or not address else int(ray.cluster_resources()["CPU"])
        self.max_retries = int(max_retries)
        self._spec = (backend, scene.to_dict() if scene else None)
        self._actor_class = ray.remote(num_cpus=1)(_EpisodeRunner)
        self._actors = []

    def run(self, episodes):
        ray = self.ray
        queue = deque(episodes)
        attempts: dict[int, int] = {}
        while len(self._actors) < min(self.workers, len(queue)):
            self._actors.append(self._actor_class.remote(*self._spec))
        running = {}   # object ref -> (actor slot, episode)
        idle = list(range(len(self._actors)))
        while queue or running:
            while idle and queue:
                slot, e = idle.pop(), queue.popleft()
                running[self._actors[slot].run.remote(e)] = (slot, e)
            done, _ = ray.wait(list(running), num_returns=1)
            slot, e = running.pop(done[0])
            try:
                out = ray.get(done[0])
            except ray.exceptions.RayActorError as err:
                self._actors[slot] = self._actor_class.remote(*self._spec)
                attempts[e.index] = attempts.get(e.index, 0) + 1
                if attempts[e.index] > self.max_retries:
                    out = EpisodeOutput(None, f"worker died {attempts[e.index]} times on this episode: "
                                              f"{type(err).__name__}", "", 0.0)
                else:
                    queue.appendleft(e)
                    idle.append(slot)
                    continue
            idle.append(slot)
            yield e.index, out

    def close(self):
        for a in self._actors:
            self.ray.kill(a)
        self._actors = []


EXECUTORS = {"serial": SerialExecutor, "process": ProcessExecutor, "ray": RayExecutor}


def make_executor(name: str = "process", workers: int | None = None, backend: str = "pybullet",
                  scene: SceneConfig | None = None, address: str | None = None):
    """An executor by name: 'serial', 'process' (default: all cores) or 'ray'."""
    if name == "serial":
        return SerialExecutor(backend, scene)
    if name == "process":
        return ProcessExecutor(workers, backend, scene)
    if name == "ray":
        return RayExecutor(workers, backend, scene, address=address)
    raise ValueError(f"executor = {name!r}: expected one of {sorted(EXECUTORS)}")
