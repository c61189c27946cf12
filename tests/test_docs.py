"""Every docs/*.md page's python code blocks run as written: pasted in order into one script, run as a file
with `python page.py` in a scratch folder, as a reader would; a block marked `<!-- a script of its own: NAME -->`
runs as its own file NAME."""
import re
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow       # every page run as a script: minutes

DOCS = Path(__file__).resolve().parent.parent / "docs"
PAGES = sorted(p for p in DOCS.glob("*.md") if "```python" in p.read_text())
BLOCK = re.compile(r"(?:<!-- a script of its own: ([\w.-]+) -->\n)?```python\n(.*?)```", flags=re.S)


def scripts(page: Path) -> dict:
    """{file name: code}: the page's blocks in order as one script, and each block marked as its own."""
    out, together = {}, []
    for own, code in BLOCK.findall(page.read_text()):
        if own:
            out[own] = code
        else:
            together.append(code)
    if together:
        out[f"{page.stem.replace('-', '_')}.py"] = "\n".join(together)
    return out


def run_script(folder: Path, name: str, code: str):
    (folder / name).write_text(code)
    done = subprocess.run([sys.executable, name], cwd=folder, capture_output=True, text=True, timeout=900)
    assert done.returncode == 0, f"{name} exited {done.returncode}:\n{done.stderr[-3000:]}"


CASES = [(page, name) for page in PAGES for name in scripts(page)]


@pytest.mark.parametrize("page, name", CASES, ids=[f"{p.name}:{n}" for p, n in CASES])
def test_page_runs_as_a_script(page, name, tmp_path):
    run_script(tmp_path, name, scripts(page)[name])


def test_a_block_marked_as_its_own_script_stands_alone():
    own = scripts(DOCS / "tutorial-policies.md")
    assert "parallel.py" in own and 'if __name__ == "__main__":' in own["parallel.py"]
    assert "parallel.py" not in own["tutorial_policies.py"] and "ProcessExecutor" not in own["tutorial_policies.py"]


def test_relative_links_point_at_files():
    """Every relative link in README.md and docs/ names a file that exists."""
    pages = [DOCS.parent / "README.md", *sorted(DOCS.glob("*.md"))]
    broken = []
    for page in pages:
        for target in re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", page.read_text()):
            if "://" not in target and not (page.parent / target).exists():
                broken.append(f"{page.name} -> {target}")
    assert not broken, broken
