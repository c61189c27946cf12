"""Demonstrations as data: a YAML list of moves, each tagged with its stage.

Stage 1 is "lift both laces"; stage 2 finishes the tie. How many moves a stage
has is the file's business: splitting a long move into several is an edit of
the data, never of the code. `kind` says how a move reads: `open-loop`
(per arm [dx, dy, dz, dw]) or `closed-loop` (per arm {lace, p, offset, dw}).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from lacectl.errors import ConfigError, FileFormatError, LacectlError
from lacectl.files import read_yaml, shipped, shipped_names, yaml_text
from lacectl.controllers.policies import ClosedLoopPolicy, OpenLoopPolicy, ParametricPolicy
from lacectl.sim.backends import agreed_backend
from lacectl.task.task import STAGES, Task

KINDS = {"open-loop": OpenLoopPolicy, "closed-loop": ClosedLoopPolicy}
ALIASES = ("open-loop", "closed-loop", "open-loop-sparse7")   # a backend's own: "<backend>-open-loop", ...
# moves a demonstration may have: the shipped ones have 7 to 15, and 1000 at the default 8 s limit are over two hours
# of sim time an episode; a file's moves are counted before any is read (50 000 took 206 s to read with PyYAML's
# loader, 23 s with libyaml's, on a loaded two-core machine)
MAX_MOVES = 1000


def _check_length(n: int, what: str) -> None:
    if n > MAX_MOVES:
        raise ConfigError(f"{what}: {n} moves; at most {MAX_MOVES} (lacectl.controllers.demonstration.MAX_MOVES)")


def _named(name: str) -> Path:
    return shipped("demonstrations", name)


def builtin_demonstrations() -> list[str]:
    return shipped_names("demonstrations")


def _is_number(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def _check_moves(kind: str, moves) -> None:
    """A FileFormatError naming the first move (and its field) a demonstration file holds wrongly: each move a
    mapping with a stage and, per arm, [dx, dy, dz, dw] (open-loop) or {lace, p, offset: [x, y, z], dw} (closed)."""
    if not isinstance(moves, list) or not moves:
        raise FileFormatError(f"moves = {moves!r}: expected a list of moves")
    for i, m in enumerate(moves):
        where = f"moves[{i}]" + (f" ({m['name']!r})" if isinstance(m, dict) and "name" in m else "")
        if not isinstance(m, dict):
            raise FileFormatError(f"{where} = {m!r}: expected a mapping with stage, left and right")
        for key in ("stage", "left", "right"):
            if key not in m:
                raise FileFormatError(f"{where}: no {key!r} (a move has stage, left and right)")
        if isinstance(m["stage"], bool) or not isinstance(m["stage"], int):
            raise FileFormatError(f"{where}.stage = {m['stage']!r}: expected an integer")
        for arm in ("left", "right"):
            e = m[arm]
            if kind == "open-loop" and not (isinstance(e, list) and len(e) == 4 and all(map(_is_number, e))):
                raise FileFormatError(f"{where}.{arm} = {e!r}: expected 4 numbers [dx, dy, dz, dw]")
            if kind == "closed-loop":
                if not (isinstance(e, dict) and isinstance(e.get("lace"), str) and _is_number(e.get("p"))
                        and _is_number(e.get("dw", 0.0)) and isinstance(e.get("offset"), list)
                        and len(e["offset"]) == 3 and all(map(_is_number, e["offset"]))):
                    raise FileFormatError(f"{where}.{arm} = {e!r}: expected {{lace: left or right, p: a number, "
                                          f"offset: [x, y, z], dw: a number (optional)}}")


def _parse_policy(kind: str, moves: list[dict]) -> ParametricPolicy:
    names = [m.get("name", f"move {i}") for i, m in enumerate(moves)]
    if kind == "open-loop":
        return OpenLoopPolicy(np.array([[m["left"], m["right"]] for m in moves], dtype=float), names)
    if kind == "closed-loop":
        arms = [[m[a] for a in ("left", "right")] for m in moves]
        params = [[[*e["offset"], e.get("dw", 0.0), e["p"]] for e in pair] for pair in arms]
        return ClosedLoopPolicy(np.array(params, dtype=float), [[e["lace"] for e in pair] for pair in arms], names)
    raise ConfigError(f"kind = {kind!r}: expected one of {sorted(KINDS)}")


@dataclass
class Demonstration:
    """A named policy whose moves are tagged with stages."""
    name: str
    full_policy: ParametricPolicy
    stages: list[int]        # stage of each move, non-decreasing
    backend: str = ""
    description: str = ""

    def __post_init__(self):
        n = len(self.full_policy)
        _check_length(n, f"demonstration {self.name!r}")
        if n != len(self.stages):
            raise ConfigError(f"demonstration {self.name!r}: {n} moves but {len(self.stages)} stages")
        for i, (a, b) in enumerate(zip(self.stages, self.stages[1:])):
            if b < a:
                raise ConfigError(f"demonstration {self.name!r}: move {i + 1} has stage {b} after stage {a}")
        for s in self.stages:
            if s not in STAGES:
                raise ConfigError(f"demonstration {self.name!r}: unknown stage {s!r}; known {sorted(STAGES)}")

    @property
    def kind(self) -> str:
        return self.full_policy.kind

    @classmethod
    def load(cls, name_or_path: str = "pybullet-open-loop") -> "Demonstration":
        """A built-in demonstration by name, or a YAML file."""
        path = Path(name_or_path)
        if not path.suffix:
            path = _named(name_or_path)
        if not path.exists():
            raise FileFormatError(f"demonstration {name_or_path!r}: no such file or built-in; "
                                    f"built-ins: {builtin_demonstrations()}")
        data = read_yaml(path, "demonstration")
        if isinstance(data.get("moves"), list):
            _check_length(len(data["moves"]), f"demonstration {path}")      # before any of them is read
        try:
            _check_moves(data.get("kind", "open-loop"), data.get("moves"))
            policy = _parse_policy(data.get("kind", "open-loop"), data["moves"])
            stages = [int(m["stage"]) for m in data["moves"]]
        except LacectlError as e:       # a move or parameter out of range: the value is named
            raise type(e)(f"demonstration {path}: {e}") from e
        except (KeyError, TypeError, AttributeError, ValueError) as e:
            raise FileFormatError(f"demonstration {path}: not a demonstration (needs moves with left, right, "
                                  f"stage): {type(e).__name__}: {e}") from e
        return cls(data.get("name", path.stem), policy, stages, data.get("backend", ""),
                   data.get("description", ""))

    def save(self, path) -> None:
        moves = []
        for i, stage in enumerate(self.stages):
            left, right = self.full_policy.arm_entries(i)
            moves.append({"name": self.full_policy.move_names[i], "stage": stage, "left": left, "right": right})
        data = {"name": self.name, "kind": self.kind, "backend": self.backend,
                "description": self.description, "moves": moves}
        Path(path).write_text(yaml_text(data, sort_keys=False, default_flow_style=None, width=120))

    def with_policy(self, policy: ParametricPolicy, name: str | None = None,
                    description: str | None = None) -> "Demonstration":
        """Another policy (e.g. an optimized one) of this length or of its first stages, with their stage tags."""
        return Demonstration(name or self.name, policy, self.stages[:len(policy)], self.backend,
                             self.description if description is None else description)

    def stage_ends(self, stage: int | str = "all") -> dict[int, int]:
        """{stage: number of moves when it ends} for every stage up to `stage`."""
        last = max(self.stages) if stage == "all" else int(stage)
        if last not in self.stages:
            raise ConfigError(f"stage = {stage!r}: this demonstration has stages {sorted(set(self.stages))}")
        return {s: max(i + 1 for i, t in enumerate(self.stages) if t == s)
                for s in sorted(set(self.stages)) if s <= last}

    def task(self, stage: int | str = "all", cost=None) -> Task:
        """The task its moves up to `stage` run in: each stage judged where it ends."""
        return Task(self.stage_ends(stage), cost=cost)

    def policy(self, stage: int | str = "all") -> ParametricPolicy:
        """The moves up to the end of `stage`."""
        return self.full_policy.truncated(max(self.stage_ends(stage).values()))


def resolve_demonstration(policy, backend: str | None = None, **recorded) -> tuple[Demonstration, str]:
    """The demonstration `policy` names, and the backend to run it on.

    policy: 'open-loop' / 'closed-loop' (the backend's own), a built-in name or YAML file, or a
    Demonstration. backend: the one asked for, else the one the demonstration (or `recorded`, e.g.
    executor='mujoco') records, else the default; a demonstration recorded on another backend than
    the one asked for is a BackendMismatchError.
    """
    if isinstance(policy, str):
        policy = Demonstration.load(f"{agreed_backend(backend, **recorded)}-{policy}" if policy in ALIASES
                                    else policy)
    if not isinstance(policy, Demonstration):
        raise TypeError(f"policy = {policy!r}: expected a Demonstration, 'open-loop', 'closed-loop' or a file")
    return policy, agreed_backend(backend, demonstration=policy.backend, **recorded)
