"""The documentation site: `mkdocs build --strict` from docs/ (docs/site/mkdocs.yml), with the API reference from
the docstrings; it fails on a broken link, a missing page, or a docstring that does not render."""
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
pytest.importorskip("mkdocstrings", reason="the docs extra is not installed (it is part of the test extra)")


def build(config: Path, site: Path):
    return subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "-f", str(config), "-d", str(site)],
                          capture_output=True, text=True, env={**__import__("os").environ, "NO_MKDOCS_2_WARNING": "1"})


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    out = tmp_path_factory.mktemp("site")
    r = build(ROOT / "docs" / "site" / "mkdocs.yml", out)
    assert r.returncode == 0, r.stdout + r.stderr
    return out


@pytest.mark.slow
def test_every_page_is_built(site):
    for page in sorted((ROOT / "docs").glob("*.md")):
        built = site / ("index.html" if page.stem == "index" else f"{page.stem}/index.html")
        assert built.is_file(), f"{page.name} is not in the site"
    assert not (site / "site").exists()                   # the config folder is not a page


def test_the_api_reference_renders_the_public_face_and_each_backend(site):
    api = (site / "api" / "index.html").read_text()
    for name in ("make_system", "run_demonstration", "Trajectory", "SceneConfig", "AISMPC", "ShoeSystem",
                 "PyBulletShoeSystem", "MuJoCoShoeSystem", "export_replay"):
        assert f'id="{name}' in api or f'id="lacectl.{name}' in api or name in api, name
    assert "Run a demonstration" in api              # a docstring's text, rendered


def test_files_elsewhere_in_the_repository_are_carried_into_the_site(site):
    results = (site / "results" / "index.html").read_text()
    assert "repo/benchmarks/results/contacts.png" in results
    assert (site / "repo" / "benchmarks" / "results" / "contacts.png").is_file()
    assert (site / "images" / "replay_stage1.png").is_file()


def _copy(tmp_path) -> Path:
    """The docs in a scratch repository (the code linked in), to break them without touching the real ones."""
    for name in ("lacectl", "backends", "benchmarks"):
        (tmp_path / name).symlink_to(ROOT / name)
    shutil.copytree(ROOT / "docs", tmp_path / "docs", ignore=shutil.ignore_patterns("__pycache__"))
    return tmp_path / "docs"


@pytest.mark.slow
@pytest.mark.parametrize("breakage, message", [
    ("[gone](no-such-page.md)", "no-such-page.md"),
    ("![gone](../benchmarks/results/no-such-figure.png)", "no-such-figure.png"),
    ("::: lacectl.no_such_thing", "lacectl.no_such_thing"),
])
def test_a_broken_link_or_reference_fails_the_build(tmp_path, breakage, message):
    docs = _copy(tmp_path)
    (docs / "index.md").write_text((docs / "index.md").read_text() + f"\n{breakage}\n")
    r = build(docs / "site" / "mkdocs.yml", tmp_path / "site")
    assert r.returncode != 0 and message in r.stdout + r.stderr, r.stdout + r.stderr


@pytest.mark.slow
def test_a_missing_page_fails_the_build(tmp_path):
    docs = _copy(tmp_path)
    (docs / "knots.md").unlink()
    r = build(docs / "site" / "mkdocs.yml", tmp_path / "site")
    assert r.returncode != 0 and "knots.md" in r.stdout + r.stderr


@pytest.mark.slow
def test_a_docstring_that_does_not_render_fails_the_build(tmp_path):
    docs = _copy(tmp_path)
    (tmp_path / "probe_docstring.py").write_text(
        'def f(x):\n    """Probe.\n\n    Args:\n        y: a parameter f does not have.\n    """\n')
    (docs / "api.md").write_text((docs / "api.md").read_text() + "\n::: probe_docstring.f\n")
    r = build(docs / "site" / "mkdocs.yml", tmp_path / "site")
    assert r.returncode != 0 and "probe_docstring" in r.stdout + r.stderr, r.stdout + r.stderr
