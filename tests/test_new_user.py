"""What a new user trips over, each fixed and held: backends that are not installed, operating-system errors at the
command line's edge, options that were silently ignored or undocumented, and a script piped into `python -`."""
import argparse
import os
import subprocess
import sys

import pytest

import lacectl
from lacectl.cli import build_parser, main
from lacectl.errors import MissingExtraError
from lacectl.sim.backends import available_backends, backend_entry, registered_backends


@pytest.fixture
def engineless_backend(tmp_path, monkeypatch):
    """A real installed distribution (metadata on sys.path) registering backend 'fakeengine', whose extra needs a
    package that is not installed: as lacectl's MuJoCo and Drake backends are in a base install."""
    info = tmp_path / "lacectl_fakeengine-1.0.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: lacectl-fakeengine\nVersion: 1.0\n"
                                   "Provides-Extra: engine\n"
                                   'Requires-Dist: no-such-engine-package>=1; extra == "engine"\n')
    (info / "entry_points.txt").write_text("[lacectl.backends]\nfakeengine = lacectl_fakeengine:System [engine]\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    return "fakeengine"


def test_a_backend_without_its_engine_is_listed_as_not_installed_with_its_extra(engineless_backend, capsys):
    assert engineless_backend in registered_backends() and engineless_backend not in available_backends()
    assert "pybullet" in available_backends()
    with pytest.raises(MissingExtraError, match=r"backend 'fakeengine' is not installed: "
                                                r"pip install 'lacectl-fakeengine\[engine\]'"):
        backend_entry(engineless_backend)
    assert main(["demo", "--backend", engineless_backend, "--stage", "1"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("lacectl: error: backend 'fakeengine' is not installed: pip install") and "Trace" not in err
    assert main(["demo", "--backend", "gazebo"]) == 2
    assert "not installed: fakeengine (pip install 'lacectl-fakeengine[engine]')" in capsys.readouterr().err
    helptext = build_parser()._subparsers._group_actions[0].choices["demo"].format_help()
    assert "not installed: fakeengine" in " ".join(helptext.split())


def test_the_shipped_backends_declare_their_extras():
    eps = registered_backends()
    assert eps["mujoco"].extras == ["mujoco"] and eps["drake"].extras == ["drake"] and eps["pybullet"].extras == []


def test_an_out_that_is_a_file_is_a_clear_error(tmp_path, capsys):
    taken = tmp_path / "results"
    taken.write_text("not a folder")
    assert main(["benchmark", "--policy", "closed-loop", "--conditions", "1", "--out", str(taken)]) == 2
    err = capsys.readouterr().err
    assert err.strip() == f"lacectl: error: {taken}: exists and is not a folder"


@pytest.mark.skipif(not os.path.isdir("/sys/kernel"), reason="needs Linux's /sys, where even root may not write")
def test_a_folder_without_write_permission_is_a_clear_error(capsys):
    assert main(["benchmark", "--policy", "closed-loop", "--conditions", "1", "--out", "/sys/lacectl-out"]) == 2
    assert capsys.readouterr().err.startswith("lacectl: error: /sys/lacectl-out: ")


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="needs /dev/full, a device that is always full")
def test_a_full_disk_is_a_clear_error(tmp_path, capsys):
    full = tmp_path / "episode.npz"
    full.symlink_to("/dev/full")
    assert main(["demo", "--backend", "mujoco", "--stage", "1", "--save", str(full)]) == 2
    err = capsys.readouterr().err
    assert err.strip() == f"lacectl: error: {full}: no space left on the device"


def test_conditions_without_a_condition_is_refused_not_ignored(capsys):
    assert main(["demo", "--conditions", "heldout"]) == 2
    err = capsys.readouterr().err
    assert "--conditions heldout" in err and "--condition N" in err


def _subcommands():
    return build_parser()._subparsers._group_actions[0].choices


@pytest.mark.parametrize("command", sorted(_subcommands()))
def test_every_option_says_what_it_does_and_its_default(command, monkeypatch):
    monkeypatch.setenv("COLUMNS", "1000")            # one line an option: no wrapping inside a default
    sub = _subcommands()[command]
    text = sub.format_help()
    for action in sub._actions:
        if isinstance(action, argparse._HelpAction):
            continue
        assert action.help, f"lacectl {command} {action.option_strings or action.dest}: no help text"
        if action.option_strings and action.default not in (None, False) and action.default is not argparse.SUPPRESS:
            shown = " ".join(map(str, action.default)) if isinstance(action.default, list) else str(action.default)
            assert f"(default: {shown})" in text or "default:" in action.help, (command, action.dest)


def test_stage_help_names_every_stage():
    text = " ".join(_subcommands()["benchmark"].format_help().split())
    for k, spec in lacectl.task.task.STAGES.items():
        assert f"{k} ({spec.name})" in text


@pytest.mark.slow
def test_a_script_piped_into_python_starts_workers(tmp_path):
    """`python - < script.py` (or a tutorial pasted into a pipe): its spawned workers start, as for a file."""
    code = ("from lacectl.run.evaluation import evaluate\n"
            "from lacectl.run.executors import ProcessExecutor\n"
            "with ProcessExecutor(workers=1, backend='mujoco') as pool:\n"
            "    r = evaluate('mujoco-closed-loop', 1, stage=1, executor=pool)\n"
            "print('lifted', r.successes(), 'of', r.n)\n")
    done = subprocess.run([sys.executable, "-"], input=code, cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    assert "lifted 1 of 1" in done.stdout


def test_a_script_that_starts_workers_without_the_guard_is_told_so(tmp_path):
    script = tmp_path / "unguarded.py"
    script.write_text("from lacectl.run.evaluation import evaluate\n"
                      "evaluate('mujoco-closed-loop', 1, stage=1, backend='mujoco')\n")
    done = subprocess.run([sys.executable, str(script)], cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert done.returncode != 0 and "if __name__ == '__main__':" in done.stderr.splitlines()[-1]
