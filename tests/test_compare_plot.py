"""`lacectl plot compare A.json B.json`: two benchmark results side by side, from the shipped results."""
import json
from pathlib import Path

from PIL import Image

from lacectl.cli import main
from lacectl.plots import compare_outcomes
from lacectl.run.evaluation import Results

RESULTS = Path(__file__).resolve().parent.parent / "benchmarks" / "results"
OPEN, CLOSED = (RESULTS / "table3_1" / f"pybullet-{k}-stage1-benchmark.json" for k in ("open-loop", "closed-loop"))


def test_the_outcomes_per_condition_add_up():
    a, b = Results.from_json(OPEN), Results.from_json(CLOSED)
    joint = compare_outcomes(a, b)
    assert len(joint) == 100
    assert joint.count("both") + joint.count("only A") == a.successes()
    assert joint.count("both") + joint.count("only B") == b.successes()
    for e, k in zip(a.episodes, joint):
        assert (k in ("both", "only A")) == e.succeeded


def test_the_command_writes_the_figure(tmp_path, capsys):
    out = tmp_path / "compare.png"
    assert main(["plot", "compare", str(OPEN), str(CLOSED), "--out", str(out)]) == 0
    a, b = Results.from_json(OPEN), Results.from_json(CLOSED)
    assert (f"A = pybullet-open-loop: {a.successes()} / 100; B = pybullet-closed-loop: {b.successes()} / 100"
            in capsys.readouterr().out)
    assert Image.open(out).size[0] > 1200


def test_every_stage_of_a_full_tie(tmp_path):
    full = sorted((RESULTS / "full_tie_mujoco").glob("*.json"))
    assert main(["plot", "compare", *map(str, full), "--out", str(tmp_path / "full.png")]) == 0


def test_different_conditions_or_a_wrong_count_are_refused(tmp_path, capsys):
    data = json.loads(OPEN.read_text())
    data["episodes"] = data["episodes"][:50]
    cut = tmp_path / "cut.json"
    cut.write_text(json.dumps(data))
    assert main(["plot", "compare", str(cut), str(CLOSED), "--out", str(tmp_path / "x.png")]) == 2
    assert "ran 50 conditions" in capsys.readouterr().err
    assert main(["plot", "compare", str(OPEN), "--out", str(tmp_path / "x.png")]) == 2
    assert "expected two benchmark result JSON files, got 1" in capsys.readouterr().err
    assert not (tmp_path / "x.png").exists()
