"""Initial conditions: the thesis's perturbation of each lace (section 3.4).

Per lace, a translation U(-0.02, 0.02) m in x, y, z and a rotation
U(-0.2, 0.2) rad in roll, pitch, yaw of the lace's welded anchor link about
its inner end (where it meets the connector). The hanging part turns with it
and then settles under gravity, so each lace hangs in a new place relative to
the grippers (see docs/scene-model.md). The fixed benchmark and held-out sets
ship as data files in lacectl/data/conditions/.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from lacectl.errors import ConfigError, FileFormatError
from lacectl.files import read_yaml, require_keys, shipped, yaml_text
from lacectl.sim.inputs import InitialCondition

TRANSLATION_RANGE = 0.02
ROTATION_RANGE = 0.2
NAMED_SETS = ("benchmark", "heldout")
SET_SEEDS = {"benchmark": 20210601, "heldout": 20210602}
# conditions a set may hold: a thousand times the benchmark's 100 (and 250 times the default dataset's 400 episodes);
# 10^5 conditions are 10 MB of draws, and at a few seconds an episode days of runs
MAX_CONDITIONS = 100_000


def sample_conditions(n: int, seed: int, label: str = "sample") -> list[InitialCondition]:
    """n conditions drawn independently per lace from the thesis's ranges, from `seed`."""
    if int(n) != n or n < 0:
        raise ConfigError(f"n = {n!r}: expected a non-negative integer")
    if n > MAX_CONDITIONS:
        raise ConfigError(f"n = {n!r}: at most {MAX_CONDITIONS} conditions (lacectl.task.conditions.MAX_CONDITIONS)")
    rng = np.random.default_rng(seed)
    hi = np.array([TRANSLATION_RANGE] * 3 + [ROTATION_RANGE] * 3)
    draws = rng.uniform(-hi, hi, size=(int(n), 2, 6))
    return [InitialCondition(d, f"{label}-{seed}-{i}") for i, d in enumerate(draws)]


def _set_path(name: str) -> Path:
    return shipped("conditions", name)


def load_condition_set(name_or_path: str) -> list[InitialCondition]:
    """The named set ('benchmark', 'heldout') or a YAML file of the same format."""
    path = _set_path(name_or_path) if name_or_path in NAMED_SETS else Path(name_or_path)
    if not path.is_file():
        why = "is a folder, expected a file" if path.is_dir() else "no such set or file"
        raise FileFormatError(f"condition set {name_or_path!r}: {why}; named sets: {NAMED_SETS}")
    data = require_keys(read_yaml(path, "condition set"), ("name", "conditions"), path, "condition set")
    rows = data["conditions"]
    if not isinstance(rows, list):
        raise FileFormatError(f"condition set {path}: 'conditions' is a {type(rows).__name__}, expected a list "
                              f"of [left, right] rows of dx dy dz roll pitch yaw")
    if not rows:
        raise FileFormatError(f"condition set {path}: 'conditions' is empty; expected at least one condition")
    if len(rows) > MAX_CONDITIONS:
        raise FileFormatError(f"condition set {path}: {len(rows)} conditions; at most {MAX_CONDITIONS} "
                              f"(lacectl.task.conditions.MAX_CONDITIONS)")
    try:
        return [InitialCondition(r, f"{data['name']}-{i}") for i, r in enumerate(rows)]
    except ConfigError as e:
        raise ConfigError(f"condition set {path}: {e}") from e


def resolve_conditions(conditions) -> tuple[str, list[InitialCondition]]:
    """A condition set and its label, from any of the ways people name one:

    'benchmark' / 'heldout' (the shipped sets), a YAML file, 'N' (the first N of the benchmark),
    'sample:N:SEED' (N fresh draws from the thesis's ranges), or a list of InitialConditions
    (labelled by what its conditions' labels share, e.g. 'sample-7' for sample_conditions(n, 7)).
    """
    if isinstance(conditions, (list, tuple)):
        conds = list(conditions)
        if not conds:
            raise ConfigError("conditions: an empty list; expected at least one InitialCondition")
        bad = [c for c in conds if not isinstance(c, InitialCondition)]
        if bad:
            raise ConfigError(f"conditions: {bad[0]!r} is not an InitialCondition")
        return _common_label(conds), conds
    text = str(conditions)
    if text.isdigit():
        bench = load_condition_set("benchmark")
        n = int(text)
        if not 1 <= n <= len(bench):
            raise ConfigError(f"conditions = {conditions!r}: a number means the first N of the benchmark set, "
                              f"1 to {len(bench)}; for other sets use 'sample:N:SEED' or write_condition_set")
        return f"benchmark[:{n}]", bench[:n]
    if text.startswith("sample:"):
        parts = text.split(":")
        if len(parts) != 3 or not parts[1].isdigit() or not parts[2].lstrip("-").isdigit() or int(parts[1]) < 1:
            raise ConfigError(f"conditions = {conditions!r}: expected 'sample:N:SEED' with N >= 1 and an integer seed")
        n, seed = int(parts[1]), int(parts[2])
        if n > MAX_CONDITIONS:
            raise ConfigError(f"conditions = {conditions!r}: {n} draws; at most {MAX_CONDITIONS} conditions "
                              f"(lacectl.task.conditions.MAX_CONDITIONS)")
        return f"sample-{seed}[:{n}]", sample_conditions(n, seed)
    return Path(text).stem, load_condition_set(text)


def _common_label(conds) -> str:
    """What the labels share before their last '-index', or 'N conditions'."""
    stems = {c.label.rsplit("-", 1)[0] if "-" in c.label else c.label for c in conds}
    return stems.pop() if len(stems) == 1 and "" not in stems else f"{len(conds)} conditions"


def write_condition_set(path, name: str, seed: int, n: int = 100) -> Path:
    """Draw n conditions from `seed` and write them as a condition set file (the shipped sets' format)."""
    conds = sample_conditions(n, seed, name)
    data = {"name": name, "seed": seed, "format": "per lace [left, right]: dx dy dz roll pitch yaw",
            "conditions": [np.round(c.offsets, 6).tolist() for c in conds]}
    Path(path).write_text(yaml_text(data, sort_keys=False, default_flow_style=None))
    return Path(path)


if __name__ == "__main__":  # regenerate the shipped sets: python -m lacectl.conditions
    for name, seed in SET_SEEDS.items():
        write_condition_set(_set_path(name), name, seed)
