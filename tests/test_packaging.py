"""What a non-editable install ships: every data file under lacectl/data, and every backend package."""
import fnmatch
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def test_package_data_covers_every_data_file():
    conf = tomllib.loads((ROOT / "pyproject.toml").read_text())
    patterns = conf["tool"]["setuptools"]["package-data"]["lacectl"]
    files = {p for p in (ROOT / "lacectl" / "data").rglob("*") if p.is_file()}
    shipped = {p for pat in patterns for p in (ROOT / "lacectl").glob(pat)}   # setuptools' glob: * stops at /
    assert files and sorted(map(str, files - shipped)) == []


def test_every_registered_backend_is_packaged():
    conf = tomllib.loads((ROOT / "pyproject.toml").read_text())
    backends = conf["project"]["entry-points"]["lacectl.backends"]
    include = conf["tool"]["setuptools"]["packages"]["find"]["include"]
    for name, target in backends.items():
        package = target.split(":")[0].split(".")[0]
        assert (ROOT / "backends" / package / "__init__.py").is_file(), name
        assert any(fnmatch.fnmatch(package, pat) for pat in include), name
