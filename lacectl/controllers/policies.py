"""Motion-primitive policies with flat, named, bounded parameter vectors (thesis 3.2, 3.3).

A policy is anything with `reset(observation, system)` and
`act(observation, t, system) -> Move`. The two parameterizations here also
expose `vector`, `names`, `bounds` and `with_vector(v)`, which is all a direct
policy search needs:

- OpenLoopPolicy: per move and arm (dx, dy, dz, dw), a displacement of the
  commanded gripper position and width. 8 numbers a move.
- ClosedLoopPolicy: per move and arm (ox, oy, oz, dw, p): the gripper goes to
  the point p metres along a chosen lace (from its anchor at the shoe), as seen
  at the start of the move, plus the world-frame offset (ox, oy, oz); dw
  changes the width. 10 numbers a move. Which lace each arm tracks is part of
  the policy's structure, not of its vector.
"""
from __future__ import annotations

from typing import Sequence

import numpy as np

from lacectl.errors import PolicyError
from lacectl.sim.inputs import ARMS, MAX_DISPLACEMENT, MAX_WIDTH_CHANGE, Move

LACE_NAMES = ("left", "right")
DEFAULT_LACE_LENGTH = 1.3   # m, the default scene's 12 x 0.05 + 7 x 0.10


class ParametricPolicy:
    """A sequence of moves given by a table params[move, arm, field]."""
    kind = ""
    FIELDS: tuple[str, ...] = ()

    def __init__(self, params, move_names: Sequence[str] | None = None):
        p = np.array(params, dtype=float)
        k = len(self.FIELDS)
        if p.ndim != 3 or p.shape[1:] != (2, k):
            raise PolicyError(f"{self.kind} params: expected shape (moves, 2, {k}), got {np.shape(params)}")
        self.params = p
        self.move_names = list(move_names) if move_names is not None else [f"move {i}" for i in range(len(p))]
        if len(self.move_names) != len(p):
            raise PolicyError(f"{self.kind}: {len(p)} moves but {len(self.move_names)} move names")
        self._check(self.params.reshape(-1))

    # --- the flat vector -----------------------------------------------------------
    def field_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper bound of each field, shape (k,)."""
        raise NotImplementedError

    @property
    def vector(self) -> np.ndarray:
        return self.params.reshape(-1).copy()

    @property
    def names(self) -> list[str]:
        return [f"m{i:02d}.{arm}.{f}" for i in range(len(self)) for arm in ARMS for f in self.FIELDS]

    @property
    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        lo, hi = self.field_bounds()
        n = len(self) * 2
        return np.tile(lo, n), np.tile(hi, n)

    def with_vector(self, vector) -> "ParametricPolicy":
        """The same structure with new numbers; the inverse of `vector`."""
        v = np.asarray(vector, dtype=float)
        if v.shape != (self.params.size,):
            raise PolicyError(f"{self.kind} vector: expected {self.params.size} numbers "
                              f"({len(self)} moves x 2 arms x {len(self.FIELDS)}), got shape {np.shape(vector)}")
        self._check(v)
        new = self._copy_structure()
        new.params = v.reshape(self.params.shape).copy()
        return new

    def _check(self, v: np.ndarray) -> None:
        """v has this policy's size; every entry finite and within its bounds."""
        bad = ~np.isfinite(v)
        if bad.any():
            i = int(np.argmax(bad))
            raise PolicyError(f"{self.kind}: {self.names[i]} is {v[i]}")
        lo, hi = self.bounds
        out = (v < lo) | (v > hi)
        if out.any():
            i = int(np.argmax(out))
            raise PolicyError(f"{self.kind}: {self.names[i]} = {v[i]} outside [{lo[i]}, {hi[i]}]")

    def _copy_structure(self):
        new = object.__new__(type(self))
        new.__dict__.update(self.__dict__)
        return new

    def truncated(self, n: int) -> "ParametricPolicy":
        """The first n moves."""
        new = self._copy_structure()
        new.params = self.params[:n].copy()
        new.move_names = self.move_names[:n]
        return self._truncate_extra(new, n)

    def _truncate_extra(self, new, n):
        return new

    def __len__(self):
        return len(self.params)

    def __eq__(self, other):
        return (type(other) is type(self) and np.array_equal(self.params, other.params)
                and self._structure() == other._structure())

    def _structure(self):
        return ()

    # --- acting --------------------------------------------------------------------
    def reset(self, observation, system=None) -> None:
        pass

    def act(self, observation, t: int, system=None) -> Move:
        raise NotImplementedError

    # --- as data -------------------------------------------------------------------
    def arm_entries(self, i: int) -> tuple[dict, dict]:
        """Move i as one YAML-ready mapping or list per arm."""
        raise NotImplementedError


class OpenLoopPolicy(ParametricPolicy):
    """Replays fixed displacements, whatever the laces do (thesis 3.2)."""
    kind = "open-loop"
    FIELDS = ("dx", "dy", "dz", "dw")

    def __init__(self, moves: Sequence[Move] | np.ndarray, move_names: Sequence[str] | None = None):
        if len(moves) and isinstance(moves[0], Move):
            move_names = move_names or [m.name or f"move {i}" for i, m in enumerate(moves)]
            moves = np.array([m.array for m in moves])
        super().__init__(np.asarray(moves, dtype=float).reshape(-1, 2, 4), move_names)

    def field_bounds(self):
        d, w = MAX_DISPLACEMENT, MAX_WIDTH_CHANGE
        return np.array([-d, -d, -d, -w]), np.array([d, d, d, w])

    @property
    def moves(self) -> list[Move]:
        return [Move(p, n) for p, n in zip(self.params, self.move_names)]

    def act(self, observation, t, system=None) -> Move:
        return Move(self.params[t], self.move_names[t])

    def arm_entries(self, i):
        return tuple(self.params[i, a].tolist() for a in range(2))


class ClosedLoopPolicy(ParametricPolicy):
    """Gripper targets as offsets from points on the laces, read at each move (thesis 3.3)."""
    kind = "closed-loop"
    FIELDS = ("ox", "oy", "oz", "dw", "p")

    def __init__(self, params, laces: Sequence[Sequence[str]], move_names: Sequence[str] | None = None,
                 lace_length: float = DEFAULT_LACE_LENGTH):
        self.lace_length = float(lace_length)
        self.laces = [tuple(pair) for pair in laces]
        for i, pair in enumerate(self.laces):
            if len(pair) != 2 or any(x not in LACE_NAMES for x in pair):
                raise PolicyError(f"closed-loop move {i}: laces {pair!r}: expected two of {LACE_NAMES}")
        super().__init__(params, move_names)
        if len(self.laces) != len(self.params):
            raise PolicyError(f"closed-loop: {len(self.params)} moves but {len(self.laces)} lace pairs")

    def field_bounds(self):
        d, w = MAX_DISPLACEMENT, MAX_WIDTH_CHANGE
        return np.array([-d, -d, -d, -w, 0.0]), np.array([d, d, d, w, self.lace_length])

    def _truncate_extra(self, new, n):
        new.laces = self.laces[:n]
        return new

    def _structure(self):
        return tuple(self.laces)

    def targets(self, t: int, system) -> np.ndarray:
        """(2, 3): where each gripper is sent by move t, from the laces as they are now."""
        return np.array([system.point_on_lace(self.laces[t][a], self.params[t, a, 4]).position
                         + self.params[t, a, :3] for a in range(2)])

    def act(self, observation, t, system=None) -> Move:
        if system is None:
            raise PolicyError("closed-loop policy: act() needs the system, to find the lace frames")
        d = self.targets(t, system) - observation.targets[:, :3]
        return Move(np.column_stack([d, self.params[t, :, 3]]), self.move_names[t])

    def arm_entries(self, i):
        return tuple({"lace": self.laces[i][a], "p": float(self.params[i, a, 4]),
                      "offset": self.params[i, a, :3].tolist(), "dw": float(self.params[i, a, 3])}
                     for a in range(2))

    @classmethod
    def from_open_loop(cls, system, policy: OpenLoopPolicy, ic=None, p_step: float = 0.01,
                       points=None) -> "ClosedLoopPolicy":
        """Re-express an open-loop policy relative to the laces, as run from `ic`.

        Each arm tracks the lace point (of either lace) nearest its commanded
        position at the start of each move, rounded to `p_step`, or, where
        `points[t]` gives one, that move's ((lace, p) left, (lace, p) right); the
        offset makes the closed-loop policy command exactly the open-loop
        targets from `ic`.
        """
        obs = system.reset(ic)
        length = system.geometry.lace_length
        grid = np.arange(0.0, length + 1e-9, p_step)
        params, laces = [], []
        for t, move in enumerate(policy.moves):
            goal = obs.targets[:, :3] + move.array[:, :3]
            arms, pair = [], []
            for a in range(2):
                if points is not None and points[t] is not None:
                    lace, s = points[t][a]
                else:
                    _, lace, s = min(((np.linalg.norm(system.point_on_lace(lace, s).position - obs.targets[a, :3]),
                                       lace, s) for lace in LACE_NAMES for s in grid))
                off = goal[a] - system.point_on_lace(lace, s).position
                arms.append([*off, move.array[a, 3], round(float(s), 6)])
                pair.append(lace)
            params.append(arms)
            laces.append(pair)
            system.move(move)
            obs = system.observe()
        return cls(np.array(params), laces, policy.move_names, lace_length=length)
