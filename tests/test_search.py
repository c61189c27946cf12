"""CMA-ES search: converges on a known optimum, same seed same history, kill-and-resume exact, a real search end
to end."""
import numpy as np
import pytest

from lacectl import Demonstration
from lacectl.errors import CheckpointError
from lacectl.run.executors import ProcessExecutor
from lacectl.search import CMAPolicySearch, CMASearch, SearchConfig

TARGET = np.array([0.3, -0.2, 0.1, 0.0, 0.25])


def sphere(gen, X):
    return np.sum((X - TARGET) ** 2, axis=1), {}


def _search(out=None, objective=sphere, **cfg):
    config = SearchConfig(**{"sigma0": 0.2, "popsize": 8, "generations": 12, "seed": 3, **cfg})
    return CMASearch(np.zeros(5), -np.ones(5), np.ones(5), objective, config, out)


def _record(search):
    return [(g.generation, g.evaluations, g.best, g.median, g.best_so_far, g.sigma) for g in search.history]


def test_converges_on_a_known_optimum():
    s = _search(generations=80).run(progress=None)
    assert s.best_f < 1e-6
    np.testing.assert_allclose(s.best_x, TARGET, atol=2e-3)
    assert s.history[-1].evaluations == 80 * 8


def test_same_seed_same_history_other_seed_other_history():
    a, b, c = (_search(seed=s).run(progress=None) for s in (3, 3, 4))
    assert _record(a) == _record(b) and _record(a) != _record(c)


def test_kill_and_resume_equals_the_uninterrupted_run(tmp_path):
    whole = _search(tmp_path / "whole").run(progress=None)

    def dies_at_gen_5(gen, X):
        if gen == 5:
            raise KeyboardInterrupt("killed")
        return sphere(gen, X)
    with pytest.raises(KeyboardInterrupt):
        _search(tmp_path / "cut", dies_at_gen_5).run(progress=None)
    np.random.seed(12345)                   # whatever happened to the global generator in between
    resumed = _search(tmp_path / "cut").run(resume=True, progress=None)
    assert _record(resumed) == _record(whole)
    assert np.array_equal(resumed.best_x, whole.best_x)
    assert (tmp_path / "cut" / "history.csv").read_text().count("\n") == 13


@pytest.mark.parametrize("elitist", [True, False])
def test_the_plain_data_checkpoint_rebuilds_pycma_bit_for_bit(tmp_path, elitist):
    """No pickle: loading replays the recorded asks and tells from the seed, and every part of pycma's
    state (mean, covariance, step size, paths, archives, counters) equals the uninterrupted run's."""
    import pickle
    whole = _search(generations=5, elitist=elitist).run(progress=None)
    rng_whole = np.random.get_state()
    _search(tmp_path, generations=5, elitist=elitist).run(progress=None)
    np.random.seed(12345)
    resumed = _search(tmp_path, generations=5, elitist=elitist)
    assert resumed.load()
    rng = np.random.get_state()
    assert np.array_equal(rng[1], rng_whole[1]) and rng[2:] == rng_whole[2:]       # numpy's global generator too
    a, b = whole.es, resumed.es
    clocks = {"timer", "logger", "_stopdict"}          # wall-clock timers; the stop dict holds the es itself
    assert set(vars(a)) == set(vars(b))
    for k in sorted(set(vars(a)) - clocks):
        assert pickle.dumps(getattr(a, k)) == pickle.dumps(getattr(b, k)), k
    assert dict(a._stopdict) == dict(b._stopdict) and a._stopdict.lastiter == b._stopdict.lastiter
    assert np.array_equal(a.C, b.C) and np.array_equal(a.mean, b.mean) and a.sigma == b.sigma


def test_a_checkpoint_written_before_the_split_resumes_to_the_same_end(tmp_path):
    """tests/data/search-checkpoint-2.npz: 3 generations of _search(), written by lacectl before the checkpoint
    had a module of its own (format lacectl-cma-checkpoint-2) with another numpy build, whose rounding differs by
    about 4e-16; resumed, it ends where the uninterrupted run ends, to that rounding. Candidates moved by 1e-5 of
    the search's step (sigma 0.2) are another search's and refused."""
    import shutil
    from pathlib import Path
    shutil.copy(Path(__file__).parent / "data" / "search-checkpoint-2.npz", tmp_path / "checkpoint.npz")
    resumed = _search(tmp_path).run(resume=True, progress=None)
    whole = _search().run(progress=None)
    assert len(resumed.history) == 12
    np.testing.assert_allclose(np.array(_record(resumed)), np.array(_record(whole)), rtol=1e-9, atol=0)
    np.testing.assert_allclose(resumed.best_x, whole.best_x, rtol=1e-9, atol=1e-12)
    with np.load(Path(__file__).parent / "data" / "search-checkpoint-2.npz") as a:
        arrays = dict(a)
    arrays["X"][1] += 2e-6
    (tmp_path / "moved").mkdir()
    np.savez(tmp_path / "moved" / "checkpoint.npz", **arrays)
    with pytest.raises(CheckpointError, match=r"replaying generation 1 did not give the recorded candidates \(off by"):
        _search(tmp_path / "moved").run(resume=True, progress=None)


def test_bad_checkpoints_are_clear_errors(tmp_path):
    _search(tmp_path, generations=2).run(progress=None)
    with pytest.raises(CheckpointError, match="exists: resume it"):
        _search(tmp_path).run(progress=None)
    with pytest.raises(CheckpointError, match=r"different search.*config.sigma0"):
        _search(tmp_path, sigma0=0.5).run(resume=True, progress=None)
    longer = _search(tmp_path, generations=4).run(resume=True, progress=None)   # extending the budget is fine
    assert len(longer.history) == 4
    (tmp_path / "checkpoint.npz").write_bytes(b"not an npz")
    with pytest.raises(CheckpointError, match="checkpoint.npz: unreadable, not an .npz archive"):
        _search(tmp_path).run(resume=True, progress=None)
    with pytest.raises(CheckpointError, match="no checkpoint"):
        _search(tmp_path / "empty").run(resume=True, progress=None)
    with pytest.raises(ValueError, match="sigma0 = -1"):
        _search(sigma0=-1)


@pytest.mark.slow
def test_a_tiny_real_search_runs_end_to_end_through_the_process_pool(tmp_path):
    lines = []
    with ProcessExecutor(workers=2, backend="pybullet") as pool:
        s = CMAPolicySearch("open-loop", samples=1, executor=pool, out=tmp_path,
                            config=SearchConfig(popsize=4, generations=2, seed=1)).run(progress=lines.append)
    assert [g.evaluations for g in s.history] == [4, 8]
    assert all(g.best <= g.median and g.best > 0 for g in s.history)
    assert len(lines) == 3 and "sigma" in lines[0] and "stopped after 2 generations" in lines[-1]
    best = Demonstration.load(str(tmp_path / "best.yaml"))
    assert best.kind == "open-loop" and best.full_policy.vector.shape == (32,)
    assert np.array_equal(best.full_policy.vector, s.best_x)
    assert (tmp_path / "convergence.png").stat().st_size > 10_000
    # resumed with nothing left to run, it keeps the files it wrote (a replay may round the mean differently)
    (tmp_path / "mean.yaml").write_text((tmp_path / "mean.yaml").read_text() + "# judged\n")
    again = CMAPolicySearch("open-loop", samples=1, executor="serial", out=tmp_path,
                            config=SearchConfig(popsize=4, generations=2, seed=1)).run(resume=True, progress=None)
    assert again.steps_run == 0 and (tmp_path / "mean.yaml").read_text().endswith("# judged\n")
    # the conditions are shared by the candidates of a generation and fresh each generation
    assert not np.array_equal(s.conditions_for(0)[0].offsets, s.conditions_for(1)[0].offsets)
    # drawn from the seed: another search with the same seed draws them again, another seed does not
    same, other = (CMAPolicySearch("open-loop", samples=1, executor="serial", config=SearchConfig(seed=k))
                   for k in (1, 2))
    assert np.array_equal(s.conditions_for(1)[0].offsets, same.conditions_for(1)[0].offsets)
    assert not np.array_equal(s.conditions_for(1)[0].offsets, other.conditions_for(1)[0].offsets)


def test_a_generation_runs_its_longest_open_loop_plans_first():
    """longest_first orders jobs by the setpoint plan's control updates (move_updates, the generator's own law:
    within one update of the walked path), open-loop candidates longest first, others after them in order."""
    from lacectl.run.executors import Job
    from lacectl.run.feasibility import setpoint_path
    from lacectl.search import longest_first
    from lacectl.sim.gripper_control import move_updates
    from lacectl.sim.scene import SceneConfig
    scene = SceneConfig()
    demo = Demonstration.load("mujoco-open-loop")
    pol = demo.policy(1)
    walked = np.bincount(setpoint_path(scene, pol.moves)[1])
    assert np.abs(move_updates(pol.params, scene.controller) - walked).max() <= 1
    short, longer = pol.with_vector(0.5 * pol.vector), pol.with_vector(1.5 * pol.vector)
    closed = Demonstration.load("mujoco-closed-loop").policy(1)
    jobs = [Job(i, p, None, demo.task(1)) for i, p in enumerate([short, closed, pol, longer])]
    assert [j.index for j in longest_first(jobs, scene.controller)] == [3, 2, 0, 1]
