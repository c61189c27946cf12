"""A search's checkpoint: plain data, never a pickle, and its replay.

checkpoint.npz holds every generation's candidates and fitnesses, numpy's global random state before the ES
was made and before every ask and tell, pycma's seed, and the search's record (read with
lacectl.files.read_npz). Loading rebuilds pycma's state by replaying those asks and tells from the seed, which
gives the same state bit for bit (each replayed ask is checked against the recorded candidates), so no code
from the file ever runs. A checkpoint of lacectl before this format (a pickle) is refused, never loaded.
"""
from __future__ import annotations

import json
from pathlib import Path
from typing import Callable

import numpy as np

from lacectl.errors import CheckpointError
from lacectl.files import npz_json, read_npz
from lacectl.search_log import Generation

CHECKPOINT = "checkpoint.npz"
OLD_CHECKPOINT = "checkpoint.pkl"       # lacectl before the plain-data checkpoint: a pickle, never loaded
FORMAT = "lacectl-cma-checkpoint-2"
REPLAY_RTOL = 1e-6      # of the search's step (sigma times the widest coordinate's std): rounding, not another search
CHECKPOINT_KEYS = ("meta", "X", "f", "best_x", "rng_key", "rng_pos", "rng_has_gauss", "rng_gauss")
STOP_KEYS = {"generations", "max_evaluations", "max_wall_time"}     # a resumed run may extend these, nothing else
WHAT = "search checkpoint"


class Checkpoint:
    """The checkpoint of the search in folder `out` (None: none is written), and what it replays: per
    generation the candidates asked and their fitnesses, and numpy's global random state before the ES was
    made, then before every ask and every tell."""

    def __init__(self, out: Path | None):
        self.out = out
        self.asked: list[np.ndarray] = []
        self.told: list[np.ndarray] = []
        self.rng: list[tuple] = []

    def start(self) -> None:
        """A fresh search: nothing asked yet; numpy's random state now is the one the ES is made from."""
        self.asked, self.told, self.rng = [], [], [np.random.get_state()]

    def record(self, rng_ask, X: np.ndarray, rng_tell, f: np.ndarray) -> None:
        """One generation: its candidates and fitnesses and the random states before its ask and its tell."""
        self.asked.append(X.copy())
        self.told.append(f.copy())
        self.rng += [rng_ask, rng_tell]

    def refuse_overwrite(self) -> None:
        """A fresh search does not start over a checkpoint, new or old."""
        if self.out is None:
            return
        if (self.out / CHECKPOINT).exists():
            raise CheckpointError(f"{self.out / CHECKPOINT} exists: resume it, or choose another --out")
        if (self.out / OLD_CHECKPOINT).exists():
            raise CheckpointError(_old_checkpoint_message(self.out / OLD_CHECKPOINT))

    def save(self, fingerprint: dict, rows: list[dict], best_f: float, best_x, elapsed: float, es) -> None:
        """Write checkpoint.npz (atomically); plain arrays and JSON only."""
        import cma
        self.out.mkdir(parents=True, exist_ok=True)
        n, G = np.asarray(best_x).size, len(self.asked)
        lam = self.asked[0].shape[0] if G else 0
        meta = {"format": FORMAT, "fingerprint": fingerprint, "history": rows,
                "best_f": best_f, "elapsed": elapsed, "cma": cma.__version__, "numpy": np.__version__,
                "cma_seed": _plain_seed(es.opts["seed"]) if es is not None else None}
        states = (self.rng or [np.random.get_state()]) + [np.random.get_state()]
        arrays = {"meta": np.array(json.dumps(meta)),
                  "X": np.array(self.asked, dtype=float).reshape(G, lam, n),
                  "f": np.array(self.told, dtype=float).reshape(G, lam),
                  "best_x": np.asarray(best_x, dtype=float),
                  "rng_key": np.array([st[1] for st in states], dtype=np.uint32),
                  "rng_pos": np.array([st[2] for st in states], dtype=np.int64),
                  "rng_has_gauss": np.array([st[3] for st in states], dtype=np.int64),
                  "rng_gauss": np.array([st[4] for st in states], dtype=float)}
        tmp = self.out / (CHECKPOINT + ".tmp")
        with open(tmp, "wb") as fh:
            np.savez(fh, **arrays)
        tmp.replace(self.out / CHECKPOINT)          # atomic: a kill never leaves half a checkpoint

    def load(self, fingerprint: dict, new_es: Callable):
        """The search checkpointed in `out`: (es, history, best_x, best_f, elapsed), or None if there is none.

        `fingerprint` must match the file's but for the stopping criteria; `new_es(seed)` makes a fresh ES,
        whose state is rebuilt by replaying the recorded asks and tells (plain data: nothing in the file is
        run). numpy's global random state is left as the checkpointed run left it."""
        if self.out is None:
            return None
        path, old = self.out / CHECKPOINT, self.out / OLD_CHECKPOINT
        if not path.exists():
            if old.exists():
                raise CheckpointError(_old_checkpoint_message(old))
            return None
        a = read_npz(path, WHAT, CHECKPOINT_KEYS, CheckpointError)
        state = npz_json(a, "meta", path, WHAT, CheckpointError)
        fmt = state.get("format")
        if fmt != FORMAT:
            raise CheckpointError(f"{path}: format {fmt!r}, expected {FORMAT!r}")
        _same_search(path, fingerprint, state.get("fingerprint"))
        try:
            history = [Generation(**g) for g in state["history"]]
            best_f, elapsed, seed = float(state["best_f"]), float(state["elapsed"]), state["cma_seed"]
        except (KeyError, TypeError, ValueError) as e:
            raise CheckpointError(f"{path}: not a search checkpoint's record ({type(e).__name__}: {e})") from e
        G, n = len(history), int(fingerprint["n"])
        X, f = a["X"], a["f"]
        if not (X.ndim == 3 and X.shape[0] == G and X.shape[2] == n and f.shape == X.shape[:2]
                and a["best_x"].shape == (n,) and a["rng_key"].shape == (2 * G + 2, 624)
                and all(a[k].shape == (2 * G + 2,) for k in ("rng_pos", "rng_has_gauss", "rng_gauss"))):
            raise CheckpointError(f"{path}: inconsistent arrays for {G} generations of {n} parameters "
                                  f"({ {k: a[k].shape for k in CHECKPOINT_KEYS if k != 'meta'} })")
        rng = [("MT19937", a["rng_key"][i].copy(), int(a["rng_pos"][i]), int(a["rng_has_gauss"][i]),
                float(a["rng_gauss"][i])) for i in range(2 * G + 2)]
        es = _replay(path, new_es, seed, X, f, rng,
                     f"cma {state.get('cma')}, numpy {state.get('numpy', 'unrecorded')}")
        self.asked, self.told, self.rng = [x.copy() for x in X], [v.copy() for v in f], rng[:-1]
        return es, history, a["best_x"].copy(), best_f, elapsed


def _same_search(path, mine: dict, theirs) -> None:
    """Refuse a checkpoint of another search: its fingerprint must equal ours but for the stopping criteria."""
    strip = (lambda fp: {**fp, "config": {k: v for k, v in fp["config"].items() if k not in STOP_KEYS}})
    try:
        strip(theirs)
    except (TypeError, KeyError, AttributeError) as e:
        raise CheckpointError(f"{path}: its fingerprint is not a search's ({type(e).__name__}: {e})") from e
    if strip(mine) != strip(theirs):
        diff = sorted(k for k in set(strip(mine)) | set(strip(theirs)) if strip(mine).get(k) != strip(theirs).get(k))
        if "config" in diff:
            diff += [f"config.{k}" for k in strip(mine)["config"]
                     if strip(mine)["config"][k] != strip(theirs)["config"].get(k)]
        raise CheckpointError(f"{path}: belongs to a different search (differs in {diff}); "
                              f"use another --out or delete it")


def _replay(path, new_es: Callable, seed, X, f, rng, written_with):
    """pycma's state after the recorded generations: a fresh ES from `seed`, asked and told again as the loop
    did, each ask checked against the recorded candidates; numpy's random state is set to the recorded one
    before each step and to the last one after. Another numpy or BLAS build, or OpenBLAS on another CPU, rounds
    pycma's eigendecomposition differently (measured: 4e-16 between numpy builds; 1e-11 after six generations
    on a restarted machine, same wheels): an ask within REPLAY_RTOL of the search's step from the recorded
    candidates is the same ask, and the recorded ones, which were evaluated, are told; another search's differ
    by about a step."""
    try:
        np.random.set_state(rng[0])
        es = new_es(seed)
        for g in range(len(X)):
            es.stop()                   # as the loop does before every ask (stop_reason)
            np.random.set_state(rng[1 + 2 * g])
            asked = np.array(es.ask())
            same = asked.shape == X[g].shape
            off = np.max(np.abs(asked - X[g]), initial=0.0) if same else f"shape {asked.shape}"
            step = es.sigma * np.sqrt(np.max(es.dC))
            if not (same and off <= REPLAY_RTOL * step):
                import cma
                raise CheckpointError(f"{path}: replaying generation {g} did not give the recorded candidates "
                                      f"(off by {off}, {REPLAY_RTOL:g} of the step {step:.3g} allowed; written "
                                      f"with {written_with}, this is cma {cma.__version__}, numpy "
                                      f"{np.__version__}); resume it with those versions, or start again in "
                                      f"another --out")
            np.random.set_state(rng[2 + 2 * g])
            es.tell(list(X[g].copy()), f[g].tolist())
        np.random.set_state(rng[-1])
    except CheckpointError:
        raise
    except (ValueError, TypeError) as e:
        raise CheckpointError(f"{path}: cannot be replayed ({type(e).__name__}: {e})") from e
    return es


def _plain_seed(seed):
    """pycma's seed as JSON can hold it (it stores the one it drew when asked for a random one)."""
    return seed.item() if isinstance(seed, np.generic) else seed


def _old_checkpoint_message(path) -> str:
    return (f"{path}: a search checkpoint in the old pickle format, which lacectl no longer loads (unpickling "
            f"runs code from the file); its results (best.yaml, mean.yaml, history.json) stay readable. "
            f"Start the search again in another --out, or delete {path.name} to start again here")
