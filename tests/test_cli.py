import re
import subprocess
import sys

import pytest
from PIL import Image

from lacectl.cli import main
from lacectl.run.evaluation import Results


@pytest.mark.slow
def test_demo_stage1_prints_moves_and_success(capsys):
    assert main(["demo", "--stage", "1"]) == 0
    out = capsys.readouterr().out
    assert "move  3 [stage 1] lift the lace" in out
    assert "stage 1 (lift both laces): SUCCESS" in out
    assert "move  4" not in out


def test_demo_on_mujoco_is_one_name_away(capsys):
    assert main(["demo", "--backend", "mujoco", "--stage", "1"]) == 0
    out = capsys.readouterr().out
    assert "mujoco" in out and "stage 1 (lift both laces): SUCCESS" in out


@pytest.mark.slow
def test_the_full_demo_prints_the_tie_verdict_with_its_numbers(capsys):
    """The full demonstration prints each stage's verdict with the numbers its check measured."""
    assert main(["demo", "--backend", "mujoco"]) == 0
    out = capsys.readouterr().out
    assert "stage 1 (lift both laces): SUCCESS" in out and re.search(r"stage 2 \(first throw\): (SUCCESS|failed)", out)
    assert re.search(r"the laces' linking integral [+-]\d\.\d\d", out)
    assert re.search(r"the whole lace closed: \w+ \(det \d+, v2 -?\d+, v3 -?\d+\)", out)
    assert re.search(r"largest gripper-lace normal force \d+ N \(move \d+\); lace joints at most \d\.\d{3} rad", out)


@pytest.mark.slow
def test_demo_renders_frames_and_gif(tmp_path, capsys):
    folder = tmp_path / "frames"
    assert main(["demo", "--stage", "1", "--render", str(folder), "--frame-every", "2.0"]) == 0
    pngs = sorted(folder.glob("frame_*.png"))
    assert len(pngs) >= 5
    assert Image.open(pngs[0]).size == (640, 480)
    gif = Image.open(folder / "demo.gif")
    assert gif.n_frames == len(pngs)


def test_bad_arguments_are_clear_errors(capsys):
    assert main(["demo", "--backend", "gazebo"]) == 2
    err = capsys.readouterr().err
    assert "unknown backend 'gazebo'" in err and "pybullet" in err
    assert main(["demo", "--condition", "100"]) == 2
    assert "conditions 0 to 99" in capsys.readouterr().err


def test_console_script_is_installed():
    out = subprocess.run([sys.executable, "-m", "lacectl.cli", "demo", "--help"],
                         capture_output=True, text=True)
    assert out.returncode == 0 and "--render" in out.stdout


@pytest.mark.slow
def test_cost_command_builds_a_loadable_cost(tmp_path, capsys):
    from lacectl.task.cost import DemonstrationCost
    out = tmp_path / "cost.npz"
    assert main(["cost", "--samples", "2", "--seed", "1", "--out", str(out), "--executor", "serial"]) == 0
    cost = DemonstrationCost.load(out)
    assert cost.horizon == 5 and 1 <= cost.references.shape[0] <= 3
    assert cost.meta["conditions"][0] == "nominal"
    assert cost.meta["demonstration"] == "pybullet-closed-loop"
    # a reference run costs nothing at every step
    assert all(cost(cost.references[0, t], t) == 0.0 for t in range(5))


@pytest.mark.slow
def test_benchmark_command_writes_results_and_the_table(tmp_path, capsys):
    from lacectl.run.evaluation import Results
    out = tmp_path / "bench"
    assert main(["benchmark", "--conditions", "2", "--workers", "2", "--out", str(out)]) == 0
    table = capsys.readouterr().out
    # the thesis's Drake figures stand only beside the whole benchmark set at stage 1, not 2 conditions
    assert "| open-loop | pybullet-open-loop | 0 / 2 | - |" in table
    assert "| closed-loop | pybullet-closed-loop | 2 / 2 | - |" in table and "Thesis (Drake)" in table
    res = Results.from_json(out / "pybullet-closed-loop-stage1-benchmark2.json")
    assert res.successes() == 2 and res.workers == 2
    assert (out / "pybullet-open-loop-stage1-benchmark2.csv").read_text().count("does not touch") == 2
    assert "| closed-loop | pybullet-closed-loop | 2 / 2 |" in (out / "table.md").read_text()


@pytest.mark.slow
def test_search_command_checkpoints_resumes_and_its_best_policy_benchmarks(tmp_path, capsys):
    out = tmp_path / "search"
    common = ["search", "--policy", "closed-loop", "--samples", "1", "--popsize", "2", "--workers", "2",
              "--out", str(out)]
    assert main(common + ["--generations", "1"]) == 0
    assert main(common + ["--generations", "1"]) == 2                  # the checkpoint is there: refuse to redo it
    assert "exists: resume it" in capsys.readouterr().err
    assert main(common + ["--generations", "2", "--resume"]) == 0
    text = capsys.readouterr().out
    assert "gen   1 |" in text and "gen   0 |" not in text and "stopped after 2 generations" in text
    assert (out / "history.csv").read_text().count("\n") == 3
    assert main(["benchmark", "--policy", str(out / "best.yaml"), "--conditions", "1", "--executor", "serial",
                 "--out", str(tmp_path / "bench")]) == 0
    assert "pybullet-closed-loop-cma-best" in capsys.readouterr().out


def test_search_only_stage_and_its_cost_reach_the_search(tmp_path, capsys):
    """--only-stage without an earlier stage, and an unreadable --cost file, are clear errors naming them."""
    assert main(["search", "--backend", "mujoco", "--only-stage", "--stage", "1", "--executor", "serial",
                 "--out", str(tmp_path / "s")]) == 2
    assert "only_stage with stage 1: no earlier stage to keep fixed" in capsys.readouterr().err
    assert main(["search", "--backend", "mujoco", "--stage", "2", "--cost", str(tmp_path / "none.npz"),
                 "--executor", "serial", "--out", str(tmp_path / "s")]) == 2
    assert "none.npz" in capsys.readouterr().err
    assert main(["search", "--backend", "mujoco", "--stage", "2", "--only-stage", "--cost", "throw:1.2",
                 "--require-sound", "--executor", "serial", "--out", str(tmp_path / "s")]) == 2
    assert "cost = 'throw:1.2'" in capsys.readouterr().err


def test_randomize_reaches_the_benchmark_and_the_search(tmp_path, capsys):
    """--randomize: a bad name is a clear error listing the shipped ones; a good one runs the draws and names the
    results file after them."""
    for command in (["search", "--backend", "mujoco", "--out", str(tmp_path / "s")], ["benchmark"]):
        assert main(command + ["--randomize", "windy", "--executor", "serial"]) == 2
        assert "randomization 'windy'" in (err := capsys.readouterr().err) and "perception" in err
    assert main(["benchmark", "--policy", "mujoco-closed-loop", "--conditions", "1", "--executor", "serial",
                 "--randomize", "shoe", "--randomize-seed", "2", "--out", str(tmp_path / "b")]) == 0
    saved = Results.from_json(tmp_path / "b" / "mujoco-closed-loop-stage1-benchmark1-randomized-shoe-2.json")
    assert saved.randomization["seed"] == 2 and saved.episodes[0].variation["shoe_radius"] != 1.0


def test_the_thesis_figure_stands_only_beside_its_own_setting():
    from lacectl.run.tables import thesis_row
    from lacectl.controllers.demonstration import Demonstration
    from lacectl.run.evaluation import Results
    demo = Demonstration.load("pybullet-closed-loop")
    res = lambda conds: Results(demo.name, demo.kind, "1", conds, "pybullet", "serial", 1, 0.0)  # noqa: E731
    assert thesis_row(demo, res("benchmark"), 1) == 77
    assert thesis_row(demo, res("heldout"), 1) is None
    assert thesis_row(demo, res("benchmark[:2]"), 1) is None
    assert thesis_row(demo, res("benchmark"), "all") is None
    assert thesis_row(demo.with_policy(demo.full_policy, name="searched"), res("benchmark"), 1) is None


def test_a_reason_with_a_pipe_stays_inside_its_table_cell():
    from lacectl.text import md_cell as _cell
    assert _cell("no first throw: |Lk| = 0.1") == "no first throw: \\|Lk\\| = 0.1"
