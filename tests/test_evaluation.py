"""evaluate(): the same results from every executor, workers reused, and no result lost to a dead worker."""
import json
import os
import sys
from pathlib import Path

import pytest

from lacectl import LacectlError, Demonstration
from lacectl.run.evaluation import Results, evaluate
from lacectl.task.conditions import resolve_conditions
from lacectl.run.executors import ProcessExecutor, SerialExecutor, make_executor
from lacectl.task.task import Task

N = 3   # the first three benchmark conditions: open loop fails all three, closed loop passes all


class DiesOnce:
    """Kills the worker process it runs in, the first time any worker runs it (a real crash, not a mock)."""

    def __init__(self, policy, marker):
        self.policy, self.marker = policy, str(marker)

    def __len__(self):
        return len(self.policy)

    def reset(self, obs, system):
        if not os.path.exists(self.marker):
            Path(self.marker).write_text("died")
            os._exit(3)

    def act(self, obs, t, system):
        return self.policy.act(obs, t, system)


class AlwaysDies(DiesOnce):
    def reset(self, obs, system):
        os._exit(4)


@pytest.fixture(scope="module")
def closed():
    return Demonstration.load("pybullet-closed-loop")


@pytest.fixture(scope="module")
def serial_results(system, closed):
    return evaluate(closed, N, executor=SerialExecutor(system=system))


@pytest.mark.slow
def test_serial_results(serial_results, system, demo):
    r = serial_results
    assert r.n == N and r.successes() == N and r.executor == "serial"
    assert all(e.final_cost is not None and e.final_cost >= 0 and e.sim_time > 0 for e in r.episodes)
    ol = evaluate(demo, N, executor=SerialExecutor(system=system))
    assert ol.successes() == 0
    assert ol.failures() == {"left gripper does not touch the left lace": 2,
                             "right gripper does not touch the right lace": 1}


@pytest.mark.slow
def test_process_pool_gives_identical_results_and_reuses_workers(serial_results, closed, tmp_path):
    with ProcessExecutor(workers=2, backend="pybullet") as pool:
        r = evaluate(closed, N, executor=pool)
    assert r.outcomes() == serial_results.outcomes() and r.workers == 2
    pids = {}
    for e in r.episodes:
        pid, count = e.worker.split("/")
        pids.setdefault(pid, []).append(int(count))
    assert len(pids) == 2 and sorted(c for cs in pids.values() for c in cs) == [1, 1, 2]  # built once, reused
    r.to_json(tmp_path / "r.json")
    r.to_csv(tmp_path / "r.csv")
    assert Results.from_json(tmp_path / "r.json").outcomes() == r.outcomes()
    assert len((tmp_path / "r.csv").read_text().splitlines()) == N + 1


@pytest.mark.slow
def test_a_killed_worker_loses_no_results(serial_results, closed, tmp_path):
    pol = closed.policy(1)
    ends = closed.stage_ends(1)
    with ProcessExecutor(workers=2, backend="pybullet") as ex:
        r = evaluate(DiesOnce(pol, tmp_path / "died"), N, executor=ex, task=Task(ends))
        assert (tmp_path / "died").exists()
        assert r.outcomes() == serial_results.outcomes()          # the dead worker's episode was retried
        dead = evaluate(AlwaysDies(pol, ""), 1, executor=ex, task=Task(ends))
        assert "worker died (exit code 4) 2 times" in dead.episodes[0].failure
        assert not dead.episodes[0].succeeded
        again = evaluate(pol, 1, executor=ex, task=Task(ends))    # the pool still works afterwards
        assert again.outcomes() == serial_results.outcomes()[:1]


@pytest.mark.parametrize("executor", ["process", pytest.param("ray", marks=pytest.mark.slow)])
def test_a_worker_dying_with_its_next_job_sent_ahead_loses_neither(executor, tmp_path):
    """Six MuJoCo lifts on 2 workers: each holds its next job while it runs one (PREFETCH); the worker that dies
    takes both its jobs with it, and both come back, each result the serial executor's."""
    from lacectl.run.executors import PREFETCH
    assert PREFETCH >= 2
    if executor == "ray":
        ray = pytest.importorskip("ray")
        ray.cloudpickle.register_pickle_by_value(sys.modules[__name__])
    demo = Demonstration.load("mujoco-open-loop")
    pol, task = demo.policy(1), Task(demo.stage_ends(1))
    serial = evaluate(pol, 6, executor=SerialExecutor(backend="mujoco"), task=task)
    with make_executor(executor, workers=2, backend="mujoco") as ex:
        r = evaluate(DiesOnce(pol, tmp_path / "died"), 6, executor=ex, task=task)
    if executor == "ray":
        ray.shutdown()
    assert (tmp_path / "died").exists()
    assert r.outcomes() == serial.outcomes() and [e.index for e in r.episodes] == list(range(6))
    assert [e.final_cost for e in r.episodes] == [e.final_cost for e in serial.episodes]


@pytest.mark.slow
def test_ray_gives_identical_results_and_survives_a_killed_actor(serial_results, closed, tmp_path):
    ray = pytest.importorskip("ray")
    ray.cloudpickle.register_pickle_by_value(sys.modules[__name__])
    with make_executor("ray", workers=2, backend="pybullet") as ex:
        r = evaluate(DiesOnce(closed.policy(1), tmp_path / "died"), N, executor=ex, task=Task(closed.stage_ends(1)))
    ray.shutdown()
    assert (tmp_path / "died").exists()
    assert r.outcomes() == serial_results.outcomes() and r.executor == "ray"


def test_bad_arguments_are_clear_errors(closed):
    with pytest.raises(ValueError, match="conditions = '0'"):
        resolve_conditions("0")
    with pytest.raises(ValueError, match="executor = 'dask'"):
        make_executor("dask", backend="pybullet")
    with pytest.raises(ValueError, match="workers = 0"):
        ProcessExecutor(workers=0, backend="pybullet")
    with pytest.raises(LacectlError, match="built-ins"):
        evaluate("half-hitch", 1)


BAD_SCENE = {"backend": {"pybullet": {"timestep": 0.003}}}   # not a whole number of steps per 5 ms control update


def test_a_worker_that_cannot_build_its_system_raises_that_error(closed):
    from lacectl import SceneConfig
    from lacectl.errors import ConfigError
    with ProcessExecutor(workers=2, backend="pybullet", scene=SceneConfig.from_dict(BAD_SCENE)) as ex:
        with pytest.raises(ConfigError, match=r"scene.backend.pybullet.timestep = 0.003: controller.update_period"):
            evaluate(closed, 2, executor=ex)


def test_a_worker_killed_before_it_was_ready_is_a_clear_error(closed, monkeypatch):
    import signal
    from lacectl.errors import WorkerError
    from lacectl.run import executors

    class KilledAtBirth(executors._Process):
        def __init__(self, *args):
            super().__init__(*args)
            os.kill(self.process.pid, signal.SIGKILL)    # a real process, killed before it reports ready

    monkeypatch.setattr(executors, "_Process", KilledAtBirth)
    with ProcessExecutor(workers=1, backend="pybullet") as ex:
        with pytest.raises(WorkerError, match=r"pybullet worker exited \(code -9\) before it was ready"):
            evaluate(closed, 1, executor=ex)


@pytest.mark.slow
def test_ray_raises_a_worker_build_error_as_itself(closed):
    ray = pytest.importorskip("ray")
    from lacectl import SceneConfig
    from lacectl.errors import ConfigError
    try:
        with pytest.raises(ConfigError, match=r"scene.backend.pybullet.timestep = 0.003"):
            with make_executor("ray", 1, "pybullet", SceneConfig.from_dict(BAD_SCENE)) as ex:
                evaluate(closed, 1, executor=ex)
    finally:
        ray.shutdown()


def test_stored_results_load_including_those_from_before_total_costs_were_kept(tmp_path):
    root = Path(__file__).resolve().parents[1] / "benchmarks" / "results"
    stored = json.loads((root / "table3_1" / "pybullet-open-loop-stage1-benchmark.json").read_text())
    for e in stored["episodes"]:        # as files written before these fields were kept
        for key in ("total_cost", "step_costs", "max_grip_force", "max_joint_excess"):
            e.pop(key)
    (tmp_path / "old.json").write_text(json.dumps(stored))
    old = Results.from_json(tmp_path / "old.json")
    assert old.successes() == 51 and old.n == 100 and old.episodes[0].total_cost is None
    assert old.summary()["max_grip_force_N"] is None
    new = Results.from_json(root / "full_tie_mujoco" / "mujoco-closed-loop-stageall-benchmark.json")
    assert new.successes() == 94 and new.successes(1) == 100 and sum(new.failures_by_stage()["stage 2"].values()) == 6
    assert 0 < new.summary()["max_grip_force_N"] < 100
