"""The layers of docs/architecture.md, enforced: no module imports a layer above its own, the core
never imports a physics engine, and a backend imports only lacectl.sim (and lacectl.errors)."""
import ast
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
# bottom up; a module may import its own layer and those below it
LAYERS = {"errors": 0, "files": 0, "text": 0, "sim": 1, "task": 2, "controllers": 3, "run": 4, "plots": 4,
          "replay": 4, "ais": 5, "search": 5, "envs": 5, "cli": 6, "__init__": 6}
ENGINES = {"pybullet", "pybullet_utils", "mujoco", "pydrake", "lacectl_pybullet", "lacectl_mujoco"}


def _imports(path: Path) -> set[str]:
    """Every module `path` imports, at the top or inside a function, as absolute dotted names."""
    tree = ast.parse(path.read_text())
    package = ".".join(path.relative_to(ROOT).with_suffix("").parts[:-1])
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                out.add(".".join(base + ([node.module] if node.module else [])))
            else:
                out.add(node.module)
    return out


def _layer(dotted: str) -> int | None:
    parts = dotted.split(".")
    return LAYERS.get(parts[1]) if parts[0] == "lacectl" and len(parts) > 1 else None


CORE = sorted(p for p in (ROOT / "lacectl").rglob("*.py"))


def test_every_core_module_has_a_layer():
    for path in CORE:
        top = path.relative_to(ROOT / "lacectl").with_suffix("").parts[0]
        assert top in LAYERS, f"{path.relative_to(ROOT)}: put it in a layer (tests/test_architecture.py, docs/architecture.md)"


@pytest.mark.parametrize("path", CORE, ids=lambda p: str(p.relative_to(ROOT)))
def test_no_import_runs_up_a_layer_or_into_an_engine(path):
    own = LAYERS[path.relative_to(ROOT / "lacectl").with_suffix("").parts[0]]
    for name in _imports(path):
        assert name.split(".")[0] not in ENGINES, f"{path.relative_to(ROOT)} imports the engine {name}"
        layer = _layer(name)
        if layer is not None and name != "lacectl":
            assert layer <= own, f"{path.relative_to(ROOT)} (layer {own}) imports {name} (layer {layer})"
        if name == "lacectl":
            assert own == LAYERS["cli"], f"{path.relative_to(ROOT)} imports the package's public face"


@pytest.mark.parametrize("path", sorted((ROOT / "backends").rglob("*.py")), ids=lambda p: str(p.relative_to(ROOT)))
def test_backends_import_only_the_sim_layer(path):
    for name in _imports(path):
        if name.startswith("lacectl.") or name == "lacectl":
            assert name.split(".")[1] in ("sim", "errors"), f"{path.relative_to(ROOT)} imports {name}"


def test_importing_the_core_loads_no_engine():
    code = ("import sys, lacectl, lacectl.cli, lacectl.search, lacectl.ais.training, lacectl.run.evaluation;"
            "print(sorted(m for m in sys.modules if m.split('.')[0] in %r))" % (ENGINES,))
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_the_checker_sees_a_violation(tmp_path):
    """The layer test can fail: a sim module importing the run layer is caught."""
    bad = ROOT / "lacectl" / "sim" / "_probe_violation.py"
    bad.write_text("def f():\n    from lacectl.run.rollout import rollout\n")
    try:
        with pytest.raises(AssertionError, match="imports lacectl.run.rollout"):
            test_no_import_runs_up_a_layer_or_into_an_engine(bad)
    finally:
        bad.unlink()
