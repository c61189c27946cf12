"""Strings from files are data wherever lacectl writes them: the escapers of lacectl/text.py, and the writers that
use them (the benchmark's Markdown table, the figures). The replay page is checked in tests/test_replay.py."""
import json
import re

import numpy as np
import pytest

from lacectl.run.evaluation import EpisodeResult, Results
from lacectl.text import html_text, md_cell, md_text, plot_text, script_json

SCRIPT = "</script><script>window.PWNED=1</script>"


def test_json_in_a_script_cannot_close_it_and_reads_back_the_same():
    value = {"name": SCRIPT + " <!-- --> & \u2028\u2029 \"'\\", "n": [1, 2.5, None, True]}
    text = script_json(value)
    assert not re.search("[<>&\u2028\u2029]", text)
    assert json.loads(text) == value


def test_html_text_escapes_markup_and_quotes():
    assert html_text('<img src=x onerror="a()"> & \'') == "&lt;img src=x onerror=&quot;a()&quot;&gt; &amp; &#x27;"


def test_markdown_text_stays_one_literal_line():
    text = md_text("a\nb\r\nc\u2028d <b>bold</b> *em* _u_ [link](http://x) `code` \\ &amp; |Lk|")
    assert text == ("a b c d &lt;b&gt;bold&lt;/b&gt; \\*em\\* \\_u\\_ \\[link\\](http://x) \\`code\\` \\\\ &amp;amp; "
                    "|Lk|")
    assert md_cell("no first throw: |Lk| = 0.1") == "no first throw: \\|Lk\\| = 0.1"
    assert md_cell("a \\| b") == "a \\\\\\| b"        # a backslash before a '|' cannot un-escape it


def _results(policy: str, failure: str) -> Results:
    episodes = [EpisodeResult(0, "nominal", {1: False, 2: False}, failure, None, None, 1.0, 1.0, 4, 0, "w")]
    return Results(policy, "open-loop", "all", "benchmark", "pybullet", "serial", 1, 1.0, episodes)


def test_a_policy_name_or_failure_from_a_file_stays_in_its_table_cell():
    """A demonstration's name and its failure texts, with a newline, a '|' and HTML, make no row, cell or tag."""
    from lacectl.run.tables import benchmark_table
    name = "evil | name\n| injected | row |\n<img src=x onerror=alert(1)>"
    why = "stage 1: left <b>gripper</b>\n| misses | the lace"
    table = benchmark_table([(_results(name, why), None)], "pybullet", "all", "benchmark\n# heading")
    lines = table.splitlines()
    cells = lambda row: re.split(r"(?<!\\)\|", row)[1:-1]      # noqa: E731
    rows = [line for line in lines if line.startswith("|")]
    assert len(rows) == 3 and len(cells(rows[2])) == len(cells(rows[0]))
    assert "<" not in table and not any(line.startswith(("| injected", "#")) for line in lines)
    assert sum("failures by where they happened" in line for line in lines) == 1
    assert [line for line in lines if line.startswith("- ")] == [
        "- stage 1: left &lt;b&gt;gripper&lt;/b&gt; | misses | the lace (1)"]


def test_the_stored_tables_are_written_the_same():
    """Escaping changes nothing a stored benchmark table holds: each table.md the command wrote reads the same
    when written again from its results (the tables a person annotated by hand are left out)."""
    from pathlib import Path
    from lacectl.run.tables import benchmark_table
    checked = 0
    for table in sorted((Path(__file__).resolve().parents[1] / "benchmarks" / "results").glob("*/table.md")):
        head = table.read_text().splitlines()[0]
        m = re.fullmatch(r"Successes out of N \(thesis Table 3\.1 analog\): backend (\w+), stage (\w+), "
                         r"conditions (\S+)", head)
        if not m:
            continue
        backend, stage, conditions = m.groups()
        rows = []
        for line in table.read_text().splitlines():
            if line.startswith("| ") and not line.startswith("| Parameterization"):
                policy, thesis = line.split(" | ")[1], line.split(" | ")[5 if stage == "all" else 3]
                res = Results.from_json(next(table.parent.glob(f"{policy}-stage{stage}-*.json")))
                rows.append((res, None if thesis == "-" else int(thesis.split(" / ")[0])))
        stage = stage if stage == "all" else int(stage)
        assert benchmark_table(rows, backend, stage, conditions) == table.read_text().rstrip("\n"), table
        checked += 1
    assert checked >= 3


def test_a_dollar_in_a_name_is_text_in_a_figure(tmp_path):
    """matplotlib reads text between two '$' as mathtext: a policy name from a file must not fail the figure."""
    from lacectl.plots import plot_compare
    name = r"policy $\notacommand{x}$"
    a, b = _results(name, ""), _results("B", "")
    out = plot_compare(a, b, tmp_path / "c.png")
    assert out.stat().st_size > 10_000
    assert plot_text("$5 and $6") == "\\$5 and \\$6"


def test_every_figure_takes_labels_as_text(tmp_path):
    from lacectl.plots import plot_cost_trajectories, plot_nstep, plot_predicted_vs_true
    label = r"model $\notacommand$.pt"
    plot_nstep({label: {"n": [1, 2], "cost": [0.1, 0.2], "latent": [0.3, 0.4]}}, tmp_path / "n.png", title=label)
    plot_cost_trajectories({label: _results(label, "")}, tmp_path / "c.png", title=label)
    d = {"true": np.array([1.0, 2.0]), "predicted": np.array([1.5, 2.5]), "success": np.array([True, False]),
         "mpc_true": 1.2, "mpc_predicted": 1.1, "mpc_success": True}
    plot_predicted_vs_true(d, tmp_path / "p.png", title=label)


@pytest.mark.slow
def test_a_move_name_from_a_file_cannot_drive_the_terminal(tmp_path, capsys):
    """`lacectl demo` prints each move's name: escape sequences and line breaks in it show as text, not as
    commands to the terminal (a colour, a cleared screen, a line that looks like lacectl's own)."""
    import yaml
    from lacectl.cli import main
    from lacectl.controllers.demonstration import _named
    demo = yaml.safe_load(_named("pybullet-open-loop").read_text())
    demo["moves"][1]["name"] = "go\x1b[2J\x1b]0;pwned\x07\rstage 1 (lift both laces): SUCCESS\nfake"
    path = tmp_path / "hostile.yaml"
    path.write_text(yaml.safe_dump(demo))
    assert main(["demo", "--demonstration", str(path), "--stage", "1"]) == 0
    out = capsys.readouterr().out
    assert "\x1b" not in out and "\x07" not in out and "\r" not in out
    assert "move  1 [stage 1] go\\x1b[2J\\x1b]0;pwned\\x07\\rstage 1 (lift both laces): SUCCESS\\nfake: left" in out
