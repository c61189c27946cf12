"""An interrupted run keeps what finished (issue 31): the episode journal, --resume to the uninterrupted results,
one line on SIGINT/SIGTERM, a journal that survives SIGKILL, and one process per --out at a time.

The benchmark here is a real PyBullet one, made short: the closed-loop demonstration's first move alone (a short
episode), from the first three benchmark conditions. Processes are real, and signalled once the journal
shows a finished episode (polled; the deadline only guards against a hang)."""
import json
import os
import signal
import subprocess
import sys
import time
from importlib import resources

import pytest
import yaml

from lacectl.cli import main
from lacectl.errors import CheckpointError, FileFormatError
from lacectl.run.evaluation import Results, evaluate, results_name
from lacectl.run.executors import SerialExecutor
from lacectl.run.journal import Journal, read_journal
from lacectl.task.conditions import resolve_conditions

N = 3
STEM = "one-move-stage1-benchmark3"


@pytest.fixture(scope="module")
def one_move(tmp_path_factory):
    """The closed-loop demonstration's first move, as a demonstration file."""
    d = yaml.safe_load((resources.files("lacectl") / "data" / "demonstrations" / "pybullet-closed-loop.yaml")
                       .read_text())
    d["moves"], d["name"] = d["moves"][:1], "one-move"
    path = tmp_path_factory.mktemp("policy") / "one-move.yaml"
    path.write_text(yaml.safe_dump(d))
    return path


@pytest.fixture(scope="module")
def uninterrupted(system, one_move):
    return evaluate(str(one_move), N, executor=SerialExecutor(system=system))


def _args(one_move, out, *extra, executor="serial"):
    return ["benchmark", "--policy", str(one_move), "--conditions", str(N), "--executor", executor,
            "--out", str(out), *extra]


def _start(*args):
    """`lacectl ARGS` in a process of its own group (as a shell runs a command: Ctrl-C reaches the group)."""
    return subprocess.Popen([sys.executable, "-m", "lacectl.cli", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)


def _wait_for_episode(journal, proc, deadline_s=300):
    """Until `journal` holds a finished episode (the process still running)."""
    end = time.monotonic() + deadline_s
    while time.monotonic() < end:
        if journal.exists() and read_journal(journal)[1]:
            return
        if proc.poll() is not None:
            pytest.fail(f"the run ended (code {proc.returncode}) before an episode finished: {proc.communicate()}")
        time.sleep(0.05)
    proc.kill()
    pytest.fail(f"no episode in {journal} after {deadline_s} s")


def _wait_until_gone(group, deadline_s=60):
    """Until no process of the process group is left (multiprocessing's resource tracker ends just after the run)."""
    end = time.monotonic() + deadline_s
    while time.monotonic() < end:
        try:
            os.killpg(group, 0)
        except ProcessLookupError:
            return
        time.sleep(0.05)
    left = subprocess.run(["ps", "-o", "pid,args", "-g", str(group)], capture_output=True, text=True).stdout
    os.killpg(group, signal.SIGKILL)
    pytest.fail(f"processes of the run still there after {deadline_s} s:\n{left}")


def _kept(journal) -> list[int]:
    return [r["result"]["index"] for r in read_journal(journal)[1]]


def _same_as_uninterrupted(out, uninterrupted, kept, runner_pid):
    """The final results equal the uninterrupted run's but for wall times and workers; `kept` were not rerun."""
    res = Results.from_json(out / f"{STEM}.json")
    assert res.outcomes() == uninterrupted.outcomes()
    uninterrupted.to_json(out / "uninterrupted.json")

    def episodes(path):
        return [{k: v for k, v in e.items() if k not in ("wall_time", "worker")}
                for e in json.loads(path.read_text())["episodes"]]
    assert episodes(out / f"{STEM}.json") == episodes(out / "uninterrupted.json")
    for e in res.episodes:     # a kept episode's worker is the interrupted run's, the others this process's
        assert (e.worker.split("/")[0] == str(runner_pid)) == (e.index not in kept), (e.index, e.worker, kept)


@pytest.mark.slow
def test_ctrl_c_keeps_the_finished_episodes_in_one_line_and_resume_gives_the_uninterrupted_results(
        one_move, uninterrupted, tmp_path, capsys):
    out = tmp_path / "out"
    journal = out / f"{STEM}.episodes.jsonl"
    p = _start(*_args(one_move, out, "--workers", "2", executor="process"))
    _wait_for_episode(journal, p)
    os.killpg(p.pid, signal.SIGINT)            # a terminal's Ctrl-C: the parent and its workers
    _, err = p.communicate(timeout=120)
    kept = _kept(journal)
    assert p.returncode == 130, err
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err
    assert err.splitlines()[-1] == (f"lacectl: interrupted (SIGINT): kept {len(kept)} of {N} episodes in {journal}; "
                                    f"continue with the same command and --resume")
    assert 1 <= len(kept) < N
    _wait_until_gone(p.pid)                     # its worker processes are gone with it
    assert main(_args(one_move, out, "--resume")) == 0
    _same_as_uninterrupted(out, uninterrupted, kept, os.getpid())


@pytest.mark.slow
def test_sigterm_is_one_line_and_a_journal_is_never_clobbered_or_resumed_by_another_run(one_move, tmp_path, capsys):
    out = tmp_path / "out"
    journal = out / f"{STEM}.episodes.jsonl"
    p = _start(*_args(one_move, out))
    _wait_for_episode(journal, p)
    p.send_signal(signal.SIGTERM)
    _, err = p.communicate(timeout=120)
    kept = _kept(journal)
    assert p.returncode == 143, err
    assert err.splitlines()[-1] == (f"lacectl: interrupted (SIGTERM): kept {len(kept)} of {N} episodes in {journal}; "
                                    f"continue with the same command and --resume"), err
    assert "Traceback" not in err
    before = journal.read_bytes()
    capsys.readouterr()
    assert main(_args(one_move, out)) == 2                  # without --resume: refused, the journal untouched
    assert "an unfinished run's journal" in capsys.readouterr().err and journal.read_bytes() == before
    scene = tmp_path / "scene.yaml"
    scene.write_text("sim:\n  settle_time: 0.25\n")
    assert main(_args(one_move, out, "--resume", "--scene", str(scene))) == 2
    err = capsys.readouterr().err
    assert "it belongs to another run (scene_digest: journal" in err and str(journal) in err, err
    assert journal.read_bytes() == before


@pytest.mark.slow
def test_a_killed_run_keeps_its_journal_and_a_second_run_on_the_same_out_is_refused(one_move, uninterrupted, tmp_path):
    out = tmp_path / "out"
    journal = out / f"{STEM}.episodes.jsonl"
    first = _start(*_args(one_move, out, "--keep"))
    _wait_for_episode(journal, first)
    # stopped, alive and holding its lock, while the second starts: the second takes seconds to start, in which the
    # first could finish its 3 episodes (it did, on a fast host), and the test would race
    os.killpg(first.pid, signal.SIGSTOP)
    second = subprocess.run([sys.executable, "-m", "lacectl.cli", *_args(one_move, out, "--keep", "--resume")],
                            capture_output=True, text=True, timeout=300)
    assert second.returncode == 2 and first.poll() is None, second.stderr
    assert f"another lacectl (pid {first.pid}) is writing there now" in second.stderr, second.stderr
    os.killpg(first.pid, signal.SIGKILL)
    first.communicate(timeout=60)
    kept = _kept(journal)
    assert kept and (out / ".lock").exists()                # a killed run's lock file stays: it blocks nobody
    kept_file = out / f"{STEM}-trajectories" / f"episode-{kept[0]:03d}.npz"
    before = kept_file.read_bytes()
    assert main(_args(one_move, out, "--keep", "--resume")) == 0
    _same_as_uninterrupted(out, uninterrupted, kept, os.getpid())
    assert not (out / ".lock").exists()
    assert sorted(p.name for p in (out / f"{STEM}-trajectories").iterdir()) == [f"episode-{i:03d}.npz" for i in
                                                                               range(N)]
    assert kept_file.read_bytes() == before                 # written once, as its episode finished


def test_the_journal_drops_a_torn_last_line_and_refuses_what_is_not_its_own(tmp_path):
    path = tmp_path / "j.jsonl"
    with Journal(path, {"run": 1}, resume=False) as j:
        j.append({"i": 0})
        j.append({"i": 1})
    with open(path, "ab") as f:
        f.write(b'{"i": 2, "y": [1.0, 2')                   # a crash in the middle of a write
    assert read_journal(path)[:2] == ({"run": 1}, [{"i": 0}, {"i": 1}])
    with Journal(path, {"run": 1}, resume=True) as j:
        assert j.records == [{"i": 0}, {"i": 1}]
        j.append({"i": 2})
    assert path.read_text().splitlines()[1:] == ['{"i": 0}', '{"i": 1}', '{"i": 2}']
    with pytest.raises(CheckpointError, match=r"another run \(run: journal 1, now 2\)"):
        Journal(path, {"run": 2}, resume=True)
    with pytest.raises(CheckpointError, match="continue it with --resume"):
        Journal(path, {"run": 1}, resume=False)
    with Journal(path, {"run": 2}, resume=False, finished=lambda records: len(records) == 3):
        pass                                                # a finished run's journal is replaced
    assert read_journal(path)[:2] == ({"run": 2}, [])
    path.write_text('{"run": 1}\nnot json\n{"i": 1}\n')
    with pytest.raises(FileFormatError, match="line 2 is not a JSON object"):
        read_journal(path)


def test_result_names_are_unambiguous_and_the_stored_ones_unchanged():
    specs = ["sample:6:5", "sample:16:5", "sample:6:51", "sample:1:65", "sample:61:5", "3", "13"]
    names = [results_name("p", 1, resolve_conditions(s)[0]) for s in specs]
    assert len(set(names)) == len(specs) and names[0] == "p-stage1-sample-6-5", names
    assert results_name("pybullet-open-loop", 1, "benchmark") == "pybullet-open-loop-stage1-benchmark"
    assert results_name("drake-closed-loop", "all", "benchmark[:40]") == "drake-closed-loop-stageall-benchmark40"
    assert results_name("mujoco-open-loop", 1, "heldout") == "mujoco-open-loop-stage1-heldout"
    odd = results_name("../x y", 1, "my set[:3]")                  # a file's stem, a name from a file
    assert odd == "%2E%2E%2Fx%20y-stage1-file-my%20set%5B%3A3%5D" and "/" not in odd
    assert results_name("p", 1, "benchmark3") != results_name("p", 1, "benchmark[:3]")   # a file benchmark3.yaml


@pytest.mark.slow
def test_an_interrupted_dataset_says_what_it_kept_in_one_line(tmp_path):
    out = tmp_path / "d.npz"
    journal = tmp_path / "d.npz.episodes.jsonl"
    p = _start("dataset", "--episodes", "3", "--cost-samples", "0", "--executor", "serial", "--out", str(out))
    _wait_for_episode(journal, p)
    os.killpg(p.pid, signal.SIGINT)
    _, err = p.communicate(timeout=120)
    kept = _kept(journal)
    assert p.returncode == 130 and "Traceback" not in err, err
    assert err.splitlines()[-1] == (f"lacectl: interrupted (SIGINT): kept {len(kept)} of 3 episodes in {journal}; "
                                    f"continue with the same command"), err
    assert 1 <= len(kept) < 3 and (tmp_path / "d.npz.partial.npz").exists() and not out.exists()


HALF_BUILT = """
import argparse, os, signal
from lacectl.cli import _interruptible

class Client:                       # as pybullet_utils' BulletClient: __del__ reads what __init__ sets last
    def __init__(self):
        os.kill(os.getpid(), signal.SIGINT)     # the signal lands while the object is half built
        self.client = 1
    def __del__(self):
        self.client

def run(args):
    Client()

raise SystemExit(_interruptible(run, argparse.Namespace(out="x")))
"""


def test_a_signal_landing_in_a_constructor_still_ends_in_one_line():
    """A half-built object's destructor failing after the interrupt is the interrupt's doing, not news: the run
    still ends in the one line (CI once printed pybullet's BulletClient.__del__ AttributeError after it)."""
    p = subprocess.run([sys.executable, "-c", HALF_BUILT], capture_output=True, text=True, timeout=120)
    assert p.returncode == 130 and p.stderr == "lacectl: interrupted (SIGINT): nothing was kept\n", p.stderr
