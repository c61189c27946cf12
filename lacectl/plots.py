"""Figures, written as PNG files: n-step errors (thesis Fig. 5-2), and what later issues add."""
from __future__ import annotations

from pathlib import Path


def pyplot():
    """matplotlib's pyplot on the file-only Agg backend (no display needed)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def save(fig, path) -> Path:
    """Lay out, write as PNG, and free the figure."""
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    pyplot().close(fig)
    return Path(path)


def plot_nstep(errors: dict, path, title: str = "") -> Path:
    """errors: {label: {"n": [...], "cost": [...], "latent": [...]}} (from ais.training.nstep_errors)."""
    plt = pyplot()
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
    return save(fig, path)


def plot_cost_trajectories(results: dict, path, title: str = "") -> Path:
    """results: {label: Results with step costs}: the demonstration cost over time per episode (Figs. 5-3, 5-4)."""
    plt = pyplot()
    fig, axes = plt.subplots(1, len(results), figsize=(5 * len(results), 3.8), sharey=True, squeeze=False)
    for ax, (label, res) in zip(axes[0], results.items()):
        for e in res.episodes:
            if e.step_costs:
                ax.plot(range(len(e.step_costs)), e.step_costs, color="tab:green" if e.succeeded else "tab:red",
                        alpha=0.35, lw=1)
        ax.set_yscale("log")
        ax.set_xlabel("move t")
        ax.set_title(f"{label}: {res.successes()}/{res.n} succeed")
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("demonstration cost c_t (eq. 5.1)")
    axes[0][0].plot([], [], color="tab:green", label="success")
    axes[0][0].plot([], [], color="tab:red", label="failure")
    axes[0][0].legend()
    if title:
        fig.suptitle(title)
    return save(fig, path)


def plot_predicted_vs_true(d: dict, path, title: str = "") -> Path:
    """d from ais.analysis.predicted_vs_true: one point per move sequence, the diagonal, and the MPC's pick (Fig. 5-5)."""
    import numpy as np
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(5.2, 4.6))
    ok = d["success"]
    ax.scatter(d["true"][ok], d["predicted"][ok], s=14, color="tab:green", alpha=0.7, label="random sequence, success")
    ax.scatter(d["true"][~ok], d["predicted"][~ok], s=14, color="tab:red", alpha=0.7, label="random sequence, failure")
    ax.scatter([d["mpc_true"]], [d["mpc_predicted"]], s=120, marker="*", color="k", zorder=3,
               label=f"the MPC's plan ({'success' if d['mpc_success'] else 'failure'})")
    lo = min(np.min(d["true"]), np.min(d["predicted"]), d["mpc_true"], d["mpc_predicted"])
    hi = max(np.max(d["true"]), np.max(d["predicted"]), d["mpc_true"], d["mpc_predicted"])
    ax.plot([lo, hi], [lo, hi], "k--", lw=1, label="predicted = true")
    ax.set_xlabel("true summed cost over the moves (simulator)")
    ax.set_ylabel("AIS-predicted summed cost from t = 0")
    ax.set_title(title or "predicted against true cost")
    ax.legend(fontsize=8)
    return save(fig, path)
