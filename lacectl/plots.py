"""Figures, written as PNG files: n-step errors (thesis Fig. 5-2), and what later issues add."""
from __future__ import annotations

from pathlib import Path


def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def plot_nstep(errors: dict, path, title: str = "") -> Path:
    """errors: {label: {"n": [...], "cost": [...], "latent": [...]}} (from ais.training.nstep_errors)."""
    plt = _plt()
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 3.8))
    for label, e in errors.items():
        a.plot(e["n"], e["cost"], marker="o", label=label)
        b.plot(e["n"], e["latent"], marker="o", label=label)
    for ax, what in ((a, "cost error (eq. 5.10)"), (b, "latent error (eq. 5.11)")):
        ax.set_xlabel("n (moves predicted from sigma(y_1))")
        ax.set_ylabel(f"n-step {what}")
        ax.set_yscale("log")
        ax.grid(alpha=0.3)
        ax.legend()
    a.set_title(title or "n-step errors on the test episodes")
    b.set_title("each model in its own latent space")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)
