"""Initial conditions: the thesis's perturbation of each lace (section 3.4).

Per lace, a translation U(-0.02, 0.02) m in x, y, z and a rotation
U(-0.2, 0.2) rad in roll, pitch, yaw of the lace's welded anchor link about
its inner end (where it meets the connector). The hanging part turns with it
and then settles under gravity, so each lace hangs in a new place relative to
the grippers (see docs/scene-model.md). The fixed benchmark and held-out sets
ship as data files in lacectl/data/conditions/.
"""
from __future__ import annotations

from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np
import yaml

TRANSLATION_RANGE = 0.02
ROTATION_RANGE = 0.2
NAMED_SETS = ("benchmark", "heldout")
SET_SEEDS = {"benchmark": 20210601, "heldout": 20210602}


@dataclass(frozen=True)
class InitialCondition:
    """`offsets` (2, 6): per lace (left, right) dx, dy, dz [m] and roll, pitch, yaw [rad]."""
    offsets: np.ndarray
    label: str = ""

    def __post_init__(self):
        a = np.asarray(self.offsets, dtype=float)
        if a.shape != (2, 6):
            raise ValueError(f"initial condition {self.label!r}: expected shape (2, 6), got {a.shape}")
        if not np.all(np.isfinite(a)):
            raise ValueError(f"initial condition {self.label!r}: non-finite offsets {a.tolist()}")
        a.setflags(write=False)
        object.__setattr__(self, "offsets", a)

    @classmethod
    def nominal(cls) -> "InitialCondition":
        return cls(np.zeros((2, 6)), "nominal")


def sample_conditions(n: int, seed: int, label: str = "sample") -> list[InitialCondition]:
    """n conditions drawn independently per lace from the thesis's ranges, from `seed`."""
    if int(n) != n or n < 0:
        raise ValueError(f"n = {n!r}: expected a non-negative integer")
    rng = np.random.default_rng(seed)
    hi = np.array([TRANSLATION_RANGE] * 3 + [ROTATION_RANGE] * 3)
    draws = rng.uniform(-hi, hi, size=(int(n), 2, 6))
    return [InitialCondition(d, f"{label}-{seed}-{i}") for i, d in enumerate(draws)]


def _set_path(name: str) -> Path:
    return Path(str(resources.files("lacectl") / "data" / "conditions" / f"{name}.yaml"))


def load_condition_set(name_or_path: str) -> list[InitialCondition]:
    """The named set ('benchmark', 'heldout') or a YAML file of the same format."""
    path = _set_path(name_or_path) if name_or_path in NAMED_SETS else Path(name_or_path)
    if not path.is_file():
        raise FileNotFoundError(f"condition set {name_or_path!r}: no such set or file; "
                                f"named sets: {NAMED_SETS}")
    data = yaml.safe_load(path.read_text())
    try:
        rows = data["conditions"]
        return [InitialCondition(np.array(r, dtype=float), f"{data['name']}-{i}")
                for i, r in enumerate(rows)]
    except (KeyError, TypeError) as e:
        raise ValueError(f"{path}: not a condition set (needs 'name' and 'conditions'): {e}") from e


def write_condition_set(path: Path, name: str, seed: int, n: int = 100) -> None:
    conds = sample_conditions(n, seed, name)
    data = {"name": name, "seed": seed, "format": "per lace [left, right]: dx dy dz roll pitch yaw",
            "conditions": [np.round(c.offsets, 6).tolist() for c in conds]}
    Path(path).write_text(yaml.safe_dump(data, sort_keys=False, default_flow_style=None))


if __name__ == "__main__":  # regenerate the shipped sets: python -m lacectl.conditions
    for name, seed in SET_SEEDS.items():
        write_condition_set(_set_path(name), name, seed)
