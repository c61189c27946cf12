"""Demonstrations as data: a YAML list of moves, each tagged with its stage.

Stage 1 is "lift both laces"; stage 2 finishes the tie. How many moves a stage
has is the file's business: splitting a long move into several is an edit of
the data, never of the code.
"""
from __future__ import annotations

from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import yaml

from .primitives import Move, OpenLoopPolicy

STAGE_NAMES = {1: "lift both laces", 2: "tie"}


def _named(name: str) -> Path:
    return Path(str(resources.files("lacectl") / "data" / "demonstrations" / f"{name}.yaml"))


def builtin_demonstrations() -> list[str]:
    folder = _named("x").parent
    return sorted(p.stem for p in folder.glob("*.yaml"))


@dataclass
class Demonstration:
    name: str
    moves: list[Move]
    stages: list[int]        # stage of each move, non-decreasing
    backend: str = ""
    description: str = ""

    def __post_init__(self):
        if len(self.moves) != len(self.stages):
            raise ValueError(f"demonstration {self.name!r}: {len(self.moves)} moves but {len(self.stages)} stages")
        for i, (a, b) in enumerate(zip(self.stages, self.stages[1:])):
            if b < a:
                raise ValueError(f"demonstration {self.name!r}: move {i + 1} has stage {b} after stage {a}")
        for s in self.stages:
            if s not in STAGE_NAMES:
                raise ValueError(f"demonstration {self.name!r}: unknown stage {s!r}; known {sorted(STAGE_NAMES)}")

    @classmethod
    def load(cls, name_or_path: str = "pybullet-open-loop") -> "Demonstration":
        """A built-in demonstration by name, or a YAML file."""
        path = Path(name_or_path)
        if not path.suffix:
            path = _named(name_or_path)
        if not path.is_file():
            raise FileNotFoundError(f"demonstration {name_or_path!r}: no such file or built-in; "
                                    f"built-ins: {builtin_demonstrations()}")
        try:
            data = yaml.safe_load(path.read_text())
            moves = [Move.from_arms(m["left"], m["right"], m.get("name", f"move {i}"))
                     for i, m in enumerate(data["moves"])]
            stages = [int(m["stage"]) for m in data["moves"]]
        except (yaml.YAMLError, KeyError, TypeError) as e:
            raise ValueError(f"{path}: not a demonstration (needs moves with left, right, stage): {e}") from e
        return cls(data.get("name", path.stem), moves, stages, data.get("backend", ""),
                   data.get("description", ""))

    def stage_ends(self, stage: int | str = "all") -> dict[int, int]:
        """{stage: number of moves when it ends} for every stage up to `stage`."""
        last = max(self.stages) if stage == "all" else int(stage)
        if last not in self.stages:
            raise ValueError(f"stage = {stage!r}: this demonstration has stages {sorted(set(self.stages))}")
        return {s: max(i + 1 for i, t in enumerate(self.stages) if t == s)
                for s in sorted(set(self.stages)) if s <= last}

    def policy(self, stage: int | str = "all") -> OpenLoopPolicy:
        n = max(self.stage_ends(stage).values())
        return OpenLoopPolicy(self.moves[:n])
