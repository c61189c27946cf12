"""The thesis's chapter-5 figures of trained AIS models, computed and drawn (lacectl.plots draws them):
the n-step cost error of each model on its test episodes (Fig. 5-2) and the model's predicted against the
true cost of random move sequences and of the AIS-MPC's plan (Fig. 5-5)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from lacectl.ais.analysis import predicted_vs_true
from lacectl.ais.training import load_trained, nstep_errors
from lacectl.plots import plot_nstep, plot_predicted_vs_true


def nstep_figure(models, data, out) -> dict[str, dict[str, list[float]]]:
    """Fig. 5-2 to `out`: each of the trained `models` (folders or best.pt files) on its test episodes of
    `data`; the errors by label ('<name>: <steps>-step[, <augmentations>]')."""
    errors = {}
    for m in models:
        model, ckpt = load_trained(m, data)
        test = np.asarray(ckpt["split"]["test"])
        tc = ckpt["train_config"]
        label = f"{Path(m).name}: {tc['steps']}-step" + (f", {'+'.join(tc['augment'])}" if tc["augment"] else "")
        errors[label] = nstep_errors(model, data, test)
    plot_nstep(errors, out)
    return errors


def predicted_figure(mpc, name: str, condition, cost, executor, n: int, seed: int, out) -> tuple[dict, float]:
    """Fig. 5-5 to `out`: the model `name` behind `mpc` predicting `n` random sequences' cost from `condition`
    (and its plan's), against the true `cost` run on `executor`; the points and their correlation."""
    d = predicted_vs_true(mpc, condition, cost, executor, n=n, seed=seed)
    corr = np.corrcoef(d["true"], d["predicted"])[0, 1]
    plot_predicted_vs_true(d, out, f"{name}, {condition.label}: correlation {corr:.2f}")
    return d, corr
