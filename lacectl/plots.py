"""Figures, written as PNG files: n-step errors (thesis Fig. 5-2), cost trajectories (Figs. 5-3/5-4), predicted
against true cost (Fig. 5-5), and two benchmark results compared (`plot_compare`).

Labels and titles name files and policies (a model's file name, a demonstration's name): they go through
lacectl.text.plot_text, so a '$' in one shows as written instead of starting mathtext."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from lacectl.errors import ConfigError
from lacectl.text import plot_text as _t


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
        a.plot(e["n"], e["cost"], marker="o", label=_t(label))
        b.plot(e["n"], e["latent"], marker="o", label=_t(label))
    for ax, what in ((a, "cost error (eq. 5.10)"), (b, "latent error (eq. 5.11)")):
        ax.set_xlabel("n (moves predicted from sigma(y_1))")
        ax.set_ylabel(f"n-step {what}")
        ax.set_yscale("log")
        ax.grid(alpha=0.3)
        ax.legend()
    a.set_title(_t(title) or "n-step errors on the test episodes")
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
        ax.set_title(_t(f"{label}: {res.successes()}/{res.n} succeed"))
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("demonstration cost c_t (eq. 5.1)")
    axes[0][0].plot([], [], color="tab:green", label="success")
    axes[0][0].plot([], [], color="tab:red", label="failure")
    axes[0][0].legend()
    if title:
        fig.suptitle(_t(title))
    return save(fig, path)


def plot_predicted_vs_true(d: dict, path, title: str = "") -> Path:
    """d from ais.analysis.predicted_vs_true: one point per move sequence, the diagonal, and the MPC's pick
    (Fig. 5-5)."""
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
    ax.set_title(_t(title) or "predicted against true cost")
    ax.legend(fontsize=8)
    return save(fig, path)


OUTCOME_COLORS = {"both": "#2ca02c", "only A": "#1f77b4", "only B": "#ff7f0e", "neither": "#d9d9d9"}


def compare_outcomes(a, b) -> list[str]:
    """Per condition, which of two Results succeeded there: 'both', 'only A', 'only B' or 'neither'.
    The two must have run the same conditions (same count and labels), else a ConfigError naming the first
    that differs."""
    if a.n != b.n:
        raise ConfigError(f"compare: {a.policy} ran {a.n} conditions ({a.conditions}) and {b.policy} {b.n} "
                          f"({b.conditions}); a per-condition comparison needs the same conditions")
    out = []
    for ea, eb in zip(a.episodes, b.episodes):
        if ea.condition != eb.condition:
            raise ConfigError(f"compare: episode {ea.index} ran condition {ea.condition!r} for {a.policy} but "
                              f"{eb.condition!r} for {b.policy}; a per-condition comparison needs the same conditions")
        out.append({(True, True): "both", (True, False): "only A", (False, True): "only B",
                    (False, False): "neither"}[(ea.succeeded, eb.succeeded)])
    return out


def plot_compare(a, b, path, labels=None, title: str = "") -> Path:
    """Two benchmark Results side by side: the per-condition outcome grid (who succeeded where), success
    per stage and overall, and the final demonstration cost per condition (A against B)."""
    from matplotlib.patches import Patch
    la, lb = labels or (a.policy, b.policy)
    joint = compare_outcomes(a, b)
    plt = pyplot()
    fig, (g, s, c) = plt.subplots(1, 3, figsize=(15, 4.8), gridspec_kw={"width_ratios": [1.05, 1, 1.1]})
    # the outcome grid: one cell per condition, row-major
    n = len(joint)
    cols = int(np.ceil(np.sqrt(n))) if n else 1
    rows = int(np.ceil(n / cols)) if n else 1
    kinds = list(OUTCOME_COLORS)
    grid = np.full((rows, cols), np.nan)
    for i, k in enumerate(joint):
        grid[i // cols, i % cols] = kinds.index(k)
    from matplotlib.colors import ListedColormap
    g.imshow(grid, cmap=ListedColormap(list(OUTCOME_COLORS.values())), vmin=-0.5, vmax=len(kinds) - 0.5)
    for i in range(n):
        g.text(i % cols, i // cols, str(i), ha="center", va="center", fontsize=6 if n > 50 else 8, color="#222")
    g.set_xticks([])
    g.set_yticks([])
    counts = {k: joint.count(k) for k in kinds}
    names = {"both": "both succeed", "only A": "only A succeeds", "only B": "only B succeeds", "neither": "neither"}
    g.legend(handles=[Patch(color=OUTCOME_COLORS[k], label=f"{names[k]} ({counts[k]})") for k in kinds],
             loc="upper center", bbox_to_anchor=(0.5, -0.02), ncol=2, fontsize=8, frameon=False)
    g.set_title(_t(f"per condition ({a.conditions}, {n}; cell = condition index)"))
    # success per stage and overall
    stages = sorted({st for r in (a, b) for e in r.episodes for st in e.success})
    groups = [f"stage {st}" for st in stages] + (["all stages"] if len(stages) != 1 else [])
    va = [a.successes(st) for st in stages] + ([a.successes()] if len(stages) != 1 else [])
    vb = [b.successes(st) for st in stages] + ([b.successes()] if len(stages) != 1 else [])
    x = np.arange(len(groups))
    for off, vals, lab, col in ((-0.2, va, "A", OUTCOME_COLORS["only A"]), (0.2, vb, "B", OUTCOME_COLORS["only B"])):
        bars = s.bar(x + off, vals, 0.4, label=lab, color=col)
        s.bar_label(bars, labels=[f"{v}/{n}" for v in vals], fontsize=8)
    s.set_xticks(x, groups)
    s.set_ylim(0, max(n, 1) * 1.3)
    s.set_ylabel("successes")
    s.set_title("success")
    s.legend(fontsize=8, loc="upper center", ncol=2)
    s.grid(axis="y", alpha=0.3)
    # the final demonstration cost per condition, A against B
    ca = np.array([np.nan if e.final_cost is None else e.final_cost for e in a.episodes], dtype=float)
    cb = np.array([np.nan if e.final_cost is None else e.final_cost for e in b.episodes], dtype=float)
    ok = np.isfinite(ca) & np.isfinite(cb) & (ca > 0) & (cb > 0)
    if ok.any():
        for k in kinds:
            m = ok & (np.array(joint) == k)
            if m.any():
                c.scatter(ca[m], cb[m], s=18, color=OUTCOME_COLORS[k], edgecolor="#555", linewidth=0.4,
                          label=names[k])
        lo, hi = min(ca[ok].min(), cb[ok].min()), max(ca[ok].max(), cb[ok].max())
        c.plot([lo, hi], [lo, hi], "k--", lw=1, label="equal cost")
        c.set_xscale("log")
        c.set_yscale("log")
        better = int(np.sum(ca[ok] < cb[ok]))
        c.set_title(f"final cost per condition (A lower in {better} of {int(ok.sum())})")
        c.legend(fontsize=7)
        c.grid(alpha=0.3)
    else:
        c.text(0.5, 0.5, "no final costs recorded in both files", ha="center", va="center", transform=c.transAxes)
        c.set_xticks([])
        c.set_yticks([])
        c.set_title("final cost per condition")
    c.set_xlabel(_t(f"A = {la}: final demonstration cost"))
    c.set_ylabel(_t(f"B = {lb}: final demonstration cost"))
    fig.suptitle(_t(title or f"A = {la} ({a.successes()}/{n}) against B = {lb} ({b.successes()}/{n}), backend "
                    f"{a.backend}" + ("" if a.backend == b.backend else f" / {b.backend}") + f", stage {a.stage}"))
    return save(fig, path)
