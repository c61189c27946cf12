"""A search's record, kept out of the loop (as pycma's CMADataLogger is): one `Generation` per generation,
written as history.json and history.csv after every generation, the convergence plot, and the backend a
search folder ran on (read back from its history.json, plain JSON)."""
from __future__ import annotations

import csv
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from lacectl.errors import CheckpointError
from lacectl.files import read_json
from lacectl.plots import pyplot, save

HISTORY = "history.json"


@dataclass
class Generation:
    """One generation's record (one row of history.csv)."""
    generation: int
    evaluations: int
    best: float
    median: float
    best_so_far: float
    sigma: float
    evals_per_s: float
    success: float            # fraction of the generation's episodes that succeeded (nan if not a policy search)
    best_success: float       # of the generation's best candidate
    optimizer_s: float        # time in ask/tell
    generation_s: float
    skipped: int = 0          # conditions not searched on: the fixed earlier stages failed there (only_stage)


def history_rows(history: list[Generation]) -> list[dict]:
    """The generations as flat records (vars is asdict, 20x faster), as the history and the checkpoint hold them."""
    return [dict(vars(g)) for g in history]


def write_history(out: Path, fingerprint: dict, best_f: float, rows: list[dict]) -> None:
    """history.json (the search's fingerprint, its best fitness and every generation) and history.csv in `out`."""
    (out / HISTORY).write_text(json.dumps({"fingerprint": fingerprint, "best_fitness": best_f, "history": rows},
                                          indent=1))
    with open(out / "history.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(Generation.__dataclass_fields__))
        w.writeheader()
        w.writerows(rows)


def plot_convergence(history: list[Generation], path) -> Path:
    """Best, median and best-so-far fitness and sigma per generation, as a PNG."""
    plt = pyplot()
    g = np.array([h.generation for h in history])
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 3.8))
    for key, style in (("median", "-"), ("best", "-"), ("best_so_far", "--")):
        a.plot(g, [getattr(h, key) for h in history], style, marker=".", label=key.replace("_", " "))
    a.set_xlabel("generation")
    a.set_ylabel("fitness (lower is better)")
    a.set_yscale("log" if all(h.best > 0 for h in history) else "linear")
    a.legend()
    a.set_title("CMA-ES fitness")
    b.plot(g, [h.sigma for h in history], marker=".", color="k", label="sigma")
    b.set_xlabel("generation")
    b.set_ylabel("sigma")
    b.set_title("step size" + ("" if np.isnan(history[0].success) else " and success"))
    if not np.isnan(history[0].success):
        c = b.twinx()
        c.plot(g, [h.success for h in history], marker=".", color="tab:green", label="success")
        c.set_ylim(-0.05, 1.05)
        c.set_ylabel("success on the generation's samples", color="tab:green")
    return save(fig, path)


def recorded_backend(out) -> str | None:
    """The backend a search in folder `out` ran on, from its history.json (plain JSON); None if none."""
    path = Path(out) / HISTORY
    if not path.is_file():
        return None
    data = read_json(path, "search history", CheckpointError)
    try:
        return data.get("fingerprint", {}).get("backend")
    except AttributeError as e:
        raise CheckpointError(f"search history {path}: not a search history ({type(e).__name__}: {e})") from e
