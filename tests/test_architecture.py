"""The layers of docs/architecture.md, enforced: no module imports a layer above its own, no modules import
each other in a circle (lazy imports inside functions included), the core never imports a physics engine, and a
backend imports only lacectl.sim (and lacectl.errors)."""
import ast
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
# bottom up; a module may import its own layer and those below it
LAYERS = {"errors": 0, "files": 0, "text": 0, "sim": 1, "task": 2, "controllers": 3, "run": 4, "plots": 4,
          "replay": 4, "ais": 5, "search": 5, "search_checkpoint": 5, "search_log": 5, "envs": 5, "conformance": 5,
          "cli": 6, "__init__": 6}
ENGINES = {"pybullet", "pybullet_utils", "mujoco", "pydrake", "lacectl_pybullet", "lacectl_mujoco", "lacectl_drake"}


def _imports(path: Path, root: Path = ROOT, modules=frozenset()) -> set[str]:
    """Every module `path` (under `root`) imports, at the top or inside a function, as absolute dotted names;
    `from a import b` is a.b where that is one of `modules`, else a."""
    tree = ast.parse(path.read_text())
    package = ".".join(path.relative_to(root).with_suffix("").parts[:-1])
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module
            out |= {f"{mod}.{a.name}" if f"{mod}.{a.name}" in modules else mod for a in node.names}
    return out


def _layer(dotted: str) -> int | None:
    parts = dotted.split(".")
    return LAYERS.get(parts[1]) if parts[0] == "lacectl" and len(parts) > 1 else None


CORE = sorted(p for p in (ROOT / "lacectl").rglob("*.py"))


def test_every_core_module_has_a_layer():
    for path in CORE:
        top = path.relative_to(ROOT / "lacectl").with_suffix("").parts[0]
        assert top in LAYERS, (f"{path.relative_to(ROOT)}: put it in a layer (tests/test_architecture.py, "
                               f"docs/architecture.md)")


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


@pytest.mark.slow
def test_importing_the_core_loads_no_engine():
    code = ("import sys, lacectl, lacectl.cli, lacectl.search, lacectl.ais.training, lacectl.run.evaluation, "
            "lacectl.conformance;"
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


def _modules(*packages: Path) -> dict[str, tuple[Path, Path]]:
    """Every module of the package folders `packages`, by dotted name (a package by its own name): its file and
    the folder the name is relative to."""
    out = {}
    for package in packages:
        for path in sorted(package.rglob("*.py")):
            parts = path.relative_to(package.parent).with_suffix("").parts
            out[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = (path, package.parent)
    return out


def _graph(*packages: Path) -> dict[str, set[str]]:
    """Which of the modules of `packages` each imports, at the top or inside a function."""
    modules = _modules(*packages)
    return {name: {m for m in _imports(path, root, modules) if m in modules and m != name}
            for name, (path, root) in modules.items()}


def _circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Each set of modules that import each other round a circle (strongly connected, more than one), sorted."""
    index, low, stack, out = {}, {}, [], []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            group = []
            while not group or group[-1] != v:
                group.append(stack.pop())
            if len(group) > 1:
                out.append(sorted(group))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return sorted(out)


def test_no_modules_import_each_other_in_a_circle():
    packages = [ROOT / "lacectl", *(p.parent for p in (ROOT / "backends").glob("*/__init__.py"))]
    circles = _circles(_graph(*packages))
    assert not circles, f"modules that import each other in a circle: {circles}"


def test_the_circle_check_sees_a_lazy_circle(tmp_path):
    """It can fail: a circle closed by an import inside a function, and one through `from package import module`."""
    pkg = tmp_path / "pkg"
    (pkg / "sub").mkdir(parents=True)
    for name, text in {"__init__.py": "", "a.py": "from pkg.b import f\n", "b.py": "def f():\n    import pkg.a\n",
                       "c.py": "from pkg import sub\n", "sub/__init__.py": "", "sub/d.py": "from .. import c\n",
                       "e.py": "from pkg.sub import d\n"}.items():
        (pkg / name).write_text(text)
    assert _circles(_graph(pkg)) == [["pkg.a", "pkg.b"]]
    (pkg / "sub" / "__init__.py").write_text("from . import d\n")       # c -> sub -> sub.d -> c
    assert _circles(_graph(pkg)) == [["pkg.a", "pkg.b"], ["pkg.c", "pkg.sub", "pkg.sub.d"]]
