"""Where episodes run: in this process, in a pool of worker processes, or on Ray.

Every executor follows one contract (`Executor`): `run(jobs)` yields
`(job.index, JobOutput)` in completion order, `backend` and `workers` say what
and how many it runs on, `close()` ends its workers. Each worker builds its
ShoeSystem once and runs every job it gets on it; `reset()` makes each episode
bitwise that of a freshly built system (MuJoCo restores its data, PyBullet
builds the scene in a new client once a world has run), so results do not
depend on which worker ran what.

A worker that fails to build its system (a bad scene value, an unknown engine
setting) makes `run` raise that error itself. Worker processes ignore SIGINT
(a Ctrl-C reaches the whole process group): the parent alone is interrupted,
and its close() ends the workers, those mid-episode at once. A worker that dies mid-episode
is replaced and its job retried; a job that kills its worker more than
`max_retries` times comes back as an error, and every other job's result is
kept.
"""
from __future__ import annotations

import multiprocessing as mp
import os
import pickle
import signal
import sys
import time
import traceback
from collections import OrderedDict, deque
from contextlib import contextmanager
from dataclasses import dataclass
from multiprocessing.connection import wait
from typing import Iterator, Protocol

from lacectl.errors import ConfigError, MissingExtraError, WorkerError
from lacectl.sim.scene import SceneConfig
from lacectl.run.branches import Branch, BranchPoints
from lacectl.run.rollout import rollout
from lacectl.sim.backends import make_system


@dataclass
class Job:
    """One episode to run: a policy from an initial condition, in a task."""
    index: int
    policy: object
    condition: object          # InitialCondition, or None for the nominal start
    task: object               # lacectl.task.Task
    pose_every: float | None = None   # sim seconds between the poses a replay draws (None: per move only)
    branch: Branch | None = None      # its first moves are shared with other jobs: run them once (lacectl.run.branches)
    variation: object = None          # lacectl.task.randomization.Variation: its physics, shoe and camera (None: none)

    def __post_init__(self):
        if self.branch is not None and self.pose_every is not None:
            raise ConfigError(f"job {self.index}: pose_every = {self.pose_every!r} with a branch point; an episode "
                              f"continued from one keeps its poses per move only (pose_every None)")


@dataclass
class JobOutput:
    trajectory: object       # Trajectory, or None where the episode raised or killed its worker
    error: str
    worker: str              # who ran it: "pid/episode number on that worker's system"
    wall_time: float
    branch: str = ""         # "made" (ran the shared first moves and saved the state), "reused", "" (no branch)


class Executor(Protocol):
    """What every executor offers (see the module docstring)."""
    name: str
    backend: str
    workers: int

    def run(self, jobs) -> Iterator[tuple[int, JobOutput]]: ...

    def close(self) -> None: ...


def default_workers() -> int:
    """The cores this process may use."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


def _require_backend(backend: str, who: str) -> None:
    """Executors build systems, so they must be told on which backend (the data usually says: agreed_backend)."""
    if not backend:
        raise ConfigError(f"{who}: backend is required (e.g. 'pybullet', 'mujoco')")


def _check_workers(workers):
    if workers is None:
        return default_workers()
    if isinstance(workers, bool) or int(workers) != workers or workers < 1:
        raise ConfigError(f"workers = {workers!r}: expected a positive integer")
    return int(workers)


class VariedSystems:
    """The systems a randomization's draws run on: `base` for a draw that changes only the camera (or for no
    draw), else one built for the draw's physics and shoe (Variation.scene), of which the last `keep` are kept
    (the older ones closed)."""

    def __init__(self, backend: str, base, keep: int = 4):
        self.backend, self.base, self.keep = backend, base, int(keep)
        self.varied: OrderedDict = OrderedDict()     # Variation.physics -> its system

    def __call__(self, variation):
        if variation is None or not variation.changes_physics:
            return self.base
        key = variation.physics
        if key not in self.varied:
            self.varied[key] = make_system(self.backend, variation.scene(self.base.scene))
            while len(self.varied) > self.keep:
                self.varied.popitem(last=False)[1].close()
        self.varied.move_to_end(key)
        return self.varied[key]

    def close(self) -> None:
        """Close the systems built for draws (the base is its owner's)."""
        while self.varied:
            self.varied.popitem()[1].close()


class _EpisodeRunner:
    """A built system and the count of episodes it has run; what every worker holds. A job whose variation
    changes the physics or the shoe runs on a system built for it (VariedSystems: the last 4 kept)."""

    def __init__(self, backend: str, scene: dict | None, system=None):
        self.system = system or make_system(backend, SceneConfig.from_dict(scene) if scene else SceneConfig())
        self.count = 0
        self.branches = BranchPoints()
        self.system_for = VariedSystems(backend, self.system)

    def run(self, job: Job) -> JobOutput:
        self.count += 1
        t0 = time.perf_counter()
        how = ""
        try:
            system = self.system_for(job.variation)
            if job.branch is None:
                traj = rollout(system, job.policy, job.condition, task=job.task, pose_every=job.pose_every,
                               variation=job.variation)
            else:
                traj, how = self.branches.rollout(system, job)
            err = ""
        except Exception:   # a bug in a policy must not end a long run; report it per episode
            traj, err = None, traceback.format_exc(limit=3)
        return JobOutput(traj, err, f"{os.getpid()}/{self.count}", time.perf_counter() - t0, how)


def take_job(queue: deque, mine: set, others: list) -> Job:
    """The job an idle worker runs next, taken from `queue`: the first with no branch point or one this worker
    made (`mine`: keys), else the first whose branch point no other worker made (it makes it), else the first
    (it makes that one again rather than wait). The worker's key is added to `mine`."""
    pick = None
    for i, job in enumerate(queue):
        b = job.branch
        if b is None or b.key in mine:
            pick = i
            break
        if pick is None and not any(b.key in o for o in others):
            pick = i
    job = queue[pick or 0]
    del queue[pick or 0]
    if job.branch is not None:
        mine.add(job.branch.key)
    return job


#: jobs a worker process holds at once: the one it runs and the next, sent ahead so that it does not wait for the
#: parent between episodes (about 1 ms an episode, 1 % of a MuJoCo stage-1 search's worker time). The last jobs of
#: a run go one at a time, so none waits in a busy worker's pipe while another worker is idle
PREFETCH = 2


def send_ahead(queue: deque, held: list, send) -> None:
    """Give the workers jobs from `queue` (`held`: per worker, the deque of jobs it holds, None if not ready;
    `send(k, queue)` sends worker k the next one): every worker one before any gets a second, up to PREFETCH, and
    a second only while more jobs are left than workers, so that a run's last jobs go to whoever is idle."""
    for depth in range(1, PREFETCH + 1):
        for k, jobs in enumerate(held):
            if jobs is not None and len(jobs) < depth and len(queue) > (depth > 1) * len(held):
                send(k, queue)


class _Retries:
    """A lost job (its worker died) is retried up to `max_retries` times, then reported as an error."""

    def __init__(self, max_retries: int):
        self.max_retries, self.attempts = int(max_retries), {}

    def lost(self, job: Job, why: str) -> JobOutput | None:
        """None: run it again; else the error output to report for it."""
        n = self.attempts[job.index] = self.attempts.get(job.index, 0) + 1
        if n > self.max_retries:
            return JobOutput(None, f"worker died ({why}) {n} times on this episode", "", 0.0)
        return None


class SerialExecutor:
    """Jobs one after another in this process, on one system (given, or built on first use)."""
    name = "serial"

    def __init__(self, backend: str = "", scene: SceneConfig | None = None, system=None):
        self.workers = 1
        if system is not None and backend and backend != system.info.backend:
            raise ConfigError(f"backend = {backend!r}, but the system given runs on {system.info.backend!r}")
        if system is None and not backend:
            raise ConfigError("SerialExecutor: give a backend (e.g. 'pybullet', 'mujoco') or a system")
        self.backend = system.info.backend if system is not None else backend
        self.scene = system.scene if system is not None else scene or SceneConfig()   # what its systems are built from
        self._spec = (self.backend, scene.to_dict() if scene else None)
        self._runner = _EpisodeRunner(*self._spec, system=system) if system is not None else None

    def run(self, jobs):
        if self._runner is None:
            self._runner = _EpisodeRunner(*self._spec)
        for job in jobs:
            yield job.index, self._runner.run(job)

    def close(self):
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def _process_main(conn, backend, scene):
    signal.signal(signal.SIGINT, signal.SIG_IGN)      # the parent handles Ctrl-C, and ends this worker
    try:
        runner = _EpisodeRunner(backend, scene)
    except Exception as e:      # sent to the parent, which raises it: no traceback here
        try:
            conn.send(("failed", pickle.dumps(e)))
        except Exception:
            conn.send(("failed", pickle.dumps(WorkerError(f"{type(e).__name__}: {e}"))))
        return
    conn.send("ready")
    while True:
        try:
            job = conn.recv()
        except EOFError:
            return
        if job is None:
            return
        out = runner.run(job)
        try:
            conn.send(out)
        except OSError:           # the parent is gone (killed): nobody to tell
            return


@contextmanager
def _main_module_startable():
    """A spawned worker re-runs the main script from its file; a script piped in (`python - < x.py`) has
    __file__ '<stdin>', which it cannot (CPython 3.11 tries and dies). Hide such a name while a worker starts,
    so it starts as it does for `python -c`: without re-running the script."""
    main = sys.modules.get("__main__")
    path = getattr(main, "__file__", None)
    phantom = path is not None and not os.path.isfile(path)
    if phantom:
        del main.__file__
    try:
        yield
    finally:
        if phantom:
            main.__file__ = path


class _Process:
    def __init__(self, ctx, backend, scene):
        self.conn, child = ctx.Pipe()
        self.process = ctx.Process(target=_process_main, args=(child, backend, scene), daemon=True)
        with _main_module_startable():
            self.process.start()
        child.close()
        self.ready = False
        self.jobs: deque = deque()       # sent and not yet answered, the one running first
        self.branches: set = set()       # the branch points this worker made (lacectl.run.branches)



class ProcessExecutor(SerialExecutor):
    """A pool of worker processes (spawned: no state shared with the parent), kept across runs; each holds its
    next job (PREFETCH) while it runs one."""
    name = "process"

    def __init__(self, workers: int | None = None, backend: str = "", scene: SceneConfig | None = None,
                 max_retries: int = 1):
        _require_backend(backend, "ProcessExecutor")
        self.workers = _check_workers(workers)
        self.backend = backend
        self.scene = scene or SceneConfig()
        self.max_retries = int(max_retries)
        self._spec = (backend, scene.to_dict() if scene else None)
        self._ctx = mp.get_context("spawn")
        self._pool: list[_Process] = []

    def run(self, jobs):
        queue = deque(jobs)
        retries = _Retries(self.max_retries)
        while len(self._pool) < min(self.workers, len(queue)):
            self._pool.append(_Process(self._ctx, *self._spec))
        while queue or any(w.jobs for w in self._pool):
            send_ahead(queue, [w.jobs if w.ready else None for w in self._pool], self._send)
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
                elif isinstance(msg, tuple) and msg[0] == "failed":
                    self.close()
                    raise pickle.loads(msg[1])
                elif msg is not None:
                    yield w.jobs.popleft().index, msg
                else:
                    lost = self._replace(i, queue, retries)
                    if lost is not None:
                        yield lost

    def _send(self, k: int, queue: deque) -> None:
        w = self._pool[k]
        w.jobs.append(take_job(queue, w.branches, [o.branches for o in self._pool if o is not w]))
        w.conn.send(w.jobs[-1])

    def _replace(self, i: int, queue: deque, retries: _Retries):
        """Worker i is gone (or going): a new one in its place; the job it ran retried (None) or reported
        ((index, output)), the jobs sent ahead to it requeued."""
        w = self._pool[i]
        w.process.join(1)
        if w.process.is_alive():
            w.process.terminate()
        code = w.process.exitcode
        if not w.ready:
            self.close()
            raise WorkerError(f"a {self.backend} worker exited (code {code}) before it was ready; a "
                              f"script that starts workers must do so under `if __name__ == '__main__':`")
        self._pool[i] = _Process(self._ctx, *self._spec)
        if not w.jobs:
            return None
        job, *ahead = w.jobs
        queue.extendleft(reversed(ahead))
        out = retries.lost(job, f"exit code {code}")
        if out is None:
            queue.appendleft(job)
            return None
        return job.index, out

    def close(self):
        """End every worker: an idle one when told to, one mid-episode (run was interrupted) at once."""
        for w in self._pool:
            if w.jobs:
                w.process.terminate()
                continue
            try:
                w.conn.send(None)
            except OSError:
                pass
        for w in self._pool:
            w.process.join(5)
            if w.process.is_alive():
                w.process.terminate()
        self._pool = []


class _RayRunner(_EpisodeRunner):
    """A Ray actor's runner: a build error is kept and returned by ready(), not lost in the actor's death."""

    def __init__(self, backend, scene):
        try:
            super().__init__(backend, scene)
            self.error = None
        except Exception as e:
            self.error = e

    def ready(self):
        return self.error


RAY_CONNECT_TIMEOUT = 5.0      # s: Ray itself retries an address nothing answers at for many minutes


def _probe_ray_address(address: str, timeout: float = RAY_CONNECT_TIMEOUT) -> None:
    """A WorkerError at once if nothing accepts a connection at a 'host:port' (or 'ray://host:port')
    address; 'auto', 'local' and what does not parse are left to Ray."""
    import socket
    text = address[len("ray://"):] if address.startswith("ray://") else address
    host, sep, port = text.rpartition(":")
    if address in ("auto", "local") or not sep or not port.isdigit():
        return
    host = host.strip("[]")
    try:
        socket.create_connection((host, int(port)), timeout=timeout).close()
    except OSError as e:
        raise WorkerError(f"--address {address!r}: cannot connect to a Ray cluster there (nothing accepts a "
                          f"connection within {timeout:g} s: {e.strerror or type(e).__name__}); start one with "
                          f"`ray start --head`, or leave --address out for a local Ray") from e


class RayExecutor(SerialExecutor):
    """Ray actors, one system each: a local Ray (address=None) or a running cluster's address."""
    name = "ray"

    def __init__(self, workers: int | None = None, backend: str = "", scene: SceneConfig | None = None,
                 address: str | None = None, max_retries: int = 1):
        try:
            import ray
        except ImportError as e:
            raise MissingExtraError("the Ray executor needs Ray: pip install 'lacectl[ray]'") from e
        _require_backend(backend, "RayExecutor")
        self.ray = ray
        if not ray.is_initialized():
            if address:
                _probe_ray_address(address)
            try:
                if address:
                    ray.init(address=address, logging_level="ERROR")
                else:
                    ray.init(num_cpus=_check_workers(workers), include_dashboard=False, logging_level="ERROR",
                             log_to_driver=False)
            except (ConnectionError, RuntimeError, ValueError) as e:
                raise WorkerError(f"--address {address!r}: cannot connect to a Ray cluster there "
                                  f"({type(e).__name__}: {str(e).splitlines()[0] if str(e) else ''})") from e
        self.workers = _check_workers(workers) if workers or not address else int(ray.cluster_resources()["CPU"])
        self.backend = backend
        self.scene = scene or SceneConfig()
        self.max_retries = int(max_retries)
        self._spec = (backend, scene.to_dict() if scene else None)
        self._actor_class = ray.remote(num_cpus=1)(_RayRunner)
        self._actors = []

    def _new_actor(self):
        actor = self._actor_class.remote(*self._spec)
        error = self.ray.get(actor.ready.remote())
        if error is not None:
            self.close()
            raise error
        return actor

    def run(self, jobs):
        ray = self.ray
        queue = deque(jobs)
        retries = _Retries(self.max_retries)
        while len(self._actors) < min(self.workers, len(queue)):
            self._actors.append(self._new_actor())
        running = {}   # object ref -> (actor slot, actor, job)
        sent = [deque() for _ in self._actors]   # per slot, its actor's jobs in flight, the one it runs first
        made = [set() for _ in self._actors]      # per slot, the branch points its actor made
        while queue or running:
            def send(slot, queue):
                job = take_job(queue, made[slot], [m for i, m in enumerate(made) if i != slot])
                running[self._actors[slot].run.remote(job)] = (slot, self._actors[slot], job)
                sent[slot].append(job)
            send_ahead(queue, sent, send)
            done, _ = ray.wait(list(running), num_returns=1)
            slot, actor, job = running.pop(done[0])
            try:
                out = ray.get(done[0])
            except ray.exceptions.RayActorError as err:
                if actor is not self._actors[slot]:     # another job of an actor already replaced: requeued
                    continue
                self._actors[slot] = self._new_actor()
                made[slot] = set()
                (job, *ahead), sent[slot] = sent[slot], deque()    # it died running its first; the rest never began
                queue.extendleft(reversed(ahead))
                out = retries.lost(job, type(err).__name__)
                if out is None:
                    queue.appendleft(job)
                    continue
            else:
                sent[slot].remove(job)
            yield job.index, out

    def close(self):
        for a in self._actors:
            self.ray.kill(a)
        self._actors = []


EXECUTORS = {"serial": SerialExecutor, "process": ProcessExecutor, "ray": RayExecutor}


def make_executor(name: str, workers: int | None = None, backend: str = "", scene: SceneConfig | None = None,
                  address: str | None = None) -> Executor:
    """An executor by name: 'serial', 'process' (all cores unless `workers`) or 'ray' (at `address`)."""
    _require_backend(backend, "make_executor")
    if address and name != "ray":
        raise ConfigError(f"address = {address!r}: only the Ray executor takes a cluster address; use --executor ray")
    if name == "serial":
        return SerialExecutor(backend, scene)
    if name == "process":
        return ProcessExecutor(workers, backend, scene)
    if name == "ray":
        return RayExecutor(workers, backend, scene, address=address)
    raise ConfigError(f"executor = {name!r}: expected one of {sorted(EXECUTORS)}")


@contextmanager
def executor_for(executor, backend: str):
    """The executor a run uses: an executor object as given (its owner closes it), or, by name ('serial',
    'process', 'ray'), one with the defaults opened for `backend` and closed when the run ends. Workers, scene or
    a cluster address are the executor's to know: make_executor(name, workers, backend, scene, address)."""
    if not isinstance(executor, str):
        yield executor
        return
    with make_executor(executor, backend=backend) as ex:
        yield ex
