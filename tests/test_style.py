"""The house style, checked: ruff clean under pyproject.toml's rules (pyflakes, pycodestyle with lines of at most
120 columns, a McCabe complexity of at most 15), and function-level imports only where they keep a heavy or
optional package from loading with lacectl."""
import ast
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
# what a function may import: engines, solvers, torch and the modules built on it, plotting, the replay's viewer,
# Ray; each loads for a second or more, or is an optional extra
DEFERRED = ("torch", "casadi", "osqp", "qpsolvers", "scipy", "matplotlib", "meshcat", "umsgpack", "ray", "cma",
            "mujoco", "pydrake", "pybullet", "lacectl.ais.model", "lacectl.ais.training", "lacectl.ais.figures",
            "socket")


def test_ruff_is_clean():
    done = subprocess.run([sys.executable, "-m", "ruff", "check", "--no-cache", str(ROOT)], capture_output=True,
                          text=True, cwd=ROOT)
    assert done.returncode == 0, done.stdout[-4000:] + done.stderr[-2000:]


def _function_imports(path: Path):
    for f in ast.walk(ast.parse(path.read_text())):
        if isinstance(f, (ast.FunctionDef, ast.AsyncFunctionDef)):
            for n in ast.walk(f):
                if isinstance(n, ast.ImportFrom):
                    yield n.lineno, n.module
                elif isinstance(n, ast.Import):
                    yield from ((n.lineno, a.name) for a in n.names)


def _light_imports(path: Path) -> list[str]:
    return [f"line {line}: {module}" for line, module in _function_imports(path)
            if not any(module == d or module.startswith(d + ".") for d in DEFERRED)]


@pytest.mark.parametrize("path", sorted([*(ROOT / "lacectl").rglob("*.py"), *(ROOT / "backends").rglob("*.py")]),
                         ids=lambda p: str(p.relative_to(ROOT)))
def test_a_function_imports_only_what_is_heavy_or_optional(path):
    light = _light_imports(path)
    assert not light, f"{path.relative_to(ROOT)}: import these at the top of the module: {light}"


def test_the_import_check_sees_a_light_import_in_a_function(tmp_path):
    bad = tmp_path / "bad.py"
    bad.write_text("def f():\n    from pathlib import Path\n    import torch\n")
    assert _light_imports(bad) == ["line 2: pathlib"]
