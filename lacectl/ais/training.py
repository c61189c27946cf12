"""Training the AIS model on n-step losses (thesis 5.5, Appendix A), resumable and seeded.

Windows of n moves are cut from the training episodes at every start time
(n = T: the whole episode). Adam at 1e-4 with ReduceLROnPlateau, batch 32,
lambda = 100 on the dynamics loss, validation every epoch, early stopping; the
best model is kept (best.pt) beside a per-epoch checkpoint (last.pt) that a
killed run resumes from, and the curves go to curves.csv / curves.png.

Augmentations, each a switch:
- action: N(0, 0.001 m) noise on the moves the model sees (the labels are the
  simulator's, for the moves actually executed);
- translation: the whole scene (every keypoint and both grippers) is shifted by
  one U(+-0.05 m) vector per window. The cost label is kept: we define the cost
  of a translated scene against references translated with it, i.e. the cost
  measures the laces and grippers relative to each other, which is what the
  augmentation is for.
"""
from __future__ import annotations

import csv
import json
import re
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import torch

from lacectl.errors import CheckpointError, ConfigError, FileFormatError
from lacectl.ais.dataset import AISDataset
from lacectl.ais.model import AISModel, ModelConfig, check_plain, model_from_file, nstep_losses
from lacectl.files import read_model, require_keys
from lacectl.sim.spec import POSITION_ENTRIES
from lacectl.plots import pyplot, save


@dataclass
class TrainConfig:
    steps: int = 7                  # n in the n-step loss; clipped to the episodes' T
    augment: list = field(default_factory=list)   # any of "action", "translation"
    action_noise: float = 0.001
    translation: float = 0.05
    dynamics_weight: float = 100.0  # lambda
    lr: float = 1e-4
    batch_size: int = 32
    epochs: int = 300
    patience: int = 40              # epochs without a better validation loss before stopping
    split_seed: int = 0
    seed: int = 0
    device: str = "auto"            # "auto": CUDA where present, else CPU

    def validate(self):
        bad = set(self.augment) - {"action", "translation"}
        if bad:
            raise ConfigError(f"augment = {sorted(bad)}: known augmentations are 'action' and 'translation'")
        for k in ("steps", "batch_size", "epochs", "patience"):
            v = getattr(self, k)
            if int(v) != v or v < 1:
                raise ConfigError(f"{k} = {v!r}: must be a positive integer")
        if not self.lr > 0:
            raise ConfigError(f"lr = {self.lr!r}: must be positive")
        if not (isinstance(self.device, str) and re.fullmatch(r"auto|cpu|mps|cuda(:\d+)?", self.device)):
            raise ConfigError(f"device = {self.device!r}: expected auto, cpu, cuda, cuda:N or mps")


def dataset_fingerprint(data: AISDataset) -> dict:
    """The dataset's identity, as plain values (a checkpoint holds no numpy objects)."""
    plain = lambda v: v.item() if isinstance(v, np.generic) else v
    return {k: plain(data.meta.get(k)) for k in ("demonstration", "seed", "episodes", "horizon", "action_range",
                                                 "backend")}


TRAINED_KEYS = ("config", "state_dict", "train_config", "dataset", "split")     # best.pt, as Trainer writes it
LAST_KEYS = ("fingerprint", "model", "opt", "sched", "history", "best_val", "best_epoch", "gen", "torch")   # last.pt


def load_trained(path, data: AISDataset | None = None) -> tuple[AISModel, dict]:
    """A trained model (a folder's best.pt, or the file) and its checkpoint; refuses a different dataset."""
    path = Path(path)
    path = path / "best.pt" if path.is_dir() else path
    if not path.is_file():
        raise FileFormatError(f"model {path}: no such checkpoint")
    ckpt = require_keys(read_model(path), TRAINED_KEYS, path, "trained model")
    model = model_from_file(ckpt, path, "trained model")
    if data is not None and ckpt.get("dataset") != dataset_fingerprint(data):
        raise ConfigError(f"model {path} was trained on dataset {ckpt.get('dataset')}, "
                         f"not on this one {dataset_fingerprint(data)}")
    return model, ckpt


def windows(data: AISDataset, episodes: np.ndarray, n: int):
    """Every window of n moves in the given episodes: tensors y (W, n+1, obs), u (W, n, 8), c (W, n+1), t0 (W,)."""
    T = data.horizon
    if not 1 <= n <= T:
        raise ConfigError(f"n = {n}: the episodes have {T} moves")
    ys, us, cs, ts = [], [], [], []
    for s in range(T - n + 1):
        ys.append(data.y[episodes, s:s + n + 1])
        us.append(data.u[episodes, s:s + n])
        cs.append(data.c[episodes, s:s + n + 1])
        ts.append(np.full(len(episodes), s))
    f = lambda a: torch.as_tensor(np.concatenate(a), dtype=torch.float32)
    return f(ys), f(us), f(cs), torch.as_tensor(np.concatenate(ts), dtype=torch.long)


class Trainer:
    def __init__(self, data: AISDataset, out, config: TrainConfig | None = None,
                 model_config: ModelConfig | None = None):
        self.data, self.out = data, Path(out)
        self.config = config or TrainConfig()
        self.config.validate()
        c = self.config
        self.n = min(c.steps, data.horizon)
        self.split = data.split(seed=c.split_seed)
        if min(len(v) for v in self.split.values()) == 0:
            raise ConfigError(f"split {({k: len(v) for k, v in self.split.items()})}: every part needs episodes")
        self.device = torch.device("cuda" if c.device == "auto" and torch.cuda.is_available()
                                   else ("cpu" if c.device == "auto" else c.device))
        if self.device.type == "cuda" and not (torch.cuda.is_available()
                                                and (self.device.index or 0) < torch.cuda.device_count()):
            raise ConfigError(f"device = {c.device!r}: no such CUDA device here "
                              f"({torch.cuda.device_count()} found); use auto or cpu")
        if self.device.type == "mps" and not torch.backends.mps.is_available():
            raise ConfigError(f"device = {c.device!r}: MPS is not available here; use auto or cpu")
        torch.manual_seed(c.seed)
        mc = model_config or ModelConfig(horizon=data.horizon)
        if mc.horizon != data.horizon:
            raise ConfigError(f"model horizon {mc.horizon} != the dataset's {data.horizon} moves")
        self.model = AISModel(mc)
        self.model.set_normalization(torch.as_tensor(data.y[self.split["train"]], dtype=torch.float32))
        self.model.to(self.device)
        self.opt = torch.optim.Adam(self.model.parameters(), lr=c.lr)
        self.sched = torch.optim.lr_scheduler.ReduceLROnPlateau(self.opt, factor=0.5, patience=20)
        self.train_w = windows(data, self.split["train"], self.n)
        self.val_w = windows(data, self.split["val"], self.n)
        self.history: list[dict] = []
        self.best_val, self.best_epoch = float("inf"), -1
        self.gen = torch.Generator().manual_seed(c.seed)
        self.fingerprint = {"config": asdict(c), "model": asdict(mc), "dataset": dataset_fingerprint(data)}

    # --- one epoch -----------------------------------------------------------------
    def _augment(self, y, u):
        c = self.config
        if "action" in c.augment:
            u = u + c.action_noise * torch.randn(u.shape, generator=self.gen)
        if "translation" in c.augment:
            shift = (torch.rand((len(y), 1, 3), generator=self.gen) * 2 - 1) * c.translation
            y = y.clone()
            idx = torch.as_tensor(POSITION_ENTRIES)
            pos = y[:, :, idx].reshape(len(y), y.shape[1], -1, 3) + shift[:, :, None, :]
            y[:, :, idx] = pos.reshape(len(y), y.shape[1], -1)
        return y, u

    def _loss(self, y, u, c, t0):
        d = self.device
        lc, ld, _, _ = nstep_losses(self.model, y.to(d), u.to(d), c.to(d), t0.to(d), self.n)
        return lc, ld, lc + self.config.dynamics_weight * ld

    def epoch(self) -> dict:
        self.model.train()
        y, u, c, t0 = self.train_w
        order = torch.randperm(len(y), generator=self.gen)
        total = [0.0, 0.0, 0.0]
        for i in range(0, len(y), self.config.batch_size):
            b = order[i:i + self.config.batch_size]
            yb, ub = self._augment(y[b], u[b])
            lc, ld, loss = self._loss(yb, ub, c[b], t0[b])
            self.opt.zero_grad()
            loss.backward()
            self.opt.step()
            for k, v in enumerate((lc, ld, loss)):
                total[k] += v.item() * len(b)
        self.model.eval()
        with torch.no_grad():
            vc, vd, vl = (float(v) for v in self._loss(*self.val_w))
        self.sched.step(vl)
        return {"epoch": len(self.history), "train_cost": total[0] / len(y), "train_dynamics": total[1] / len(y),
                "train_loss": total[2] / len(y), "val_cost": vc, "val_dynamics": vd, "val_loss": vl,
                "lr": self.opt.param_groups[0]["lr"]}

    # --- checkpoints ----------------------------------------------------------------
    def _state(self) -> dict:
        return {"fingerprint": self.fingerprint, "model": self.model.state_dict(), "opt": self.opt.state_dict(),
                "sched": self.sched.state_dict(), "history": self.history, "best_val": self.best_val,
                "best_epoch": self.best_epoch, "gen": self.gen.get_state(), "torch": torch.get_rng_state()}

    def _save_last(self):
        tmp = self.out / "last.pt.tmp"
        state = self._state()
        check_plain(state, "training checkpoint")       # so that resume reads it with the weights-only loader
        torch.save(state, tmp)
        tmp.replace(self.out / "last.pt")

    def resume(self) -> bool:
        path = self.out / "last.pt"
        if not path.exists():
            return False
        s = require_keys(read_model(path, "training checkpoint", CheckpointError), LAST_KEYS, path,
                         "training checkpoint", CheckpointError)
        strip = lambda fp: {**fp, "config": {k: v for k, v in fp["config"].items() if k not in ("epochs", "patience")}}
        try:
            theirs = strip(s["fingerprint"])
        except (TypeError, KeyError, AttributeError) as e:
            raise CheckpointError(f"training checkpoint {path}: its fingerprint is not a training run's "
                                  f"({type(e).__name__}: {e})") from e
        if theirs != strip(self.fingerprint):
            raise ConfigError(f"{path}: a different training run (config, model or dataset differ); "
                             f"use another --out")
        try:
            self.model.load_state_dict(s["model"])
            self.opt.load_state_dict(s["opt"])
            self.sched.load_state_dict(s["sched"])
            self.history, self.best_val, self.best_epoch = list(s["history"]), s["best_val"], s["best_epoch"]
            self.gen.set_state(s["gen"])
            torch.set_rng_state(s["torch"])
        except (RuntimeError, KeyError, ValueError, TypeError, AttributeError, IndexError) as e:
            first = str(e).strip().splitlines()[0] if str(e).strip() else ""
            raise CheckpointError(f"training checkpoint {path}: its state does not fit this run "
                                  f"({type(e).__name__}: {first})") from e
        return True

    def fit(self, resume: bool = False, progress=print) -> AISModel:
        self.out.mkdir(parents=True, exist_ok=True)
        if resume:
            if not self.resume():
                raise FileFormatError(f"resume: no checkpoint {self.out / 'last.pt'}")
        elif (self.out / "last.pt").exists():
            raise CheckpointError(f"{self.out / 'last.pt'} exists: resume it, or choose another --out")
        c = self.config
        while len(self.history) < c.epochs and len(self.history) - 1 - self.best_epoch < c.patience:
            t = time.perf_counter()
            row = self.epoch()
            row["seconds"] = time.perf_counter() - t
            self.history.append(row)
            if row["val_loss"] < self.best_val:
                self.best_val, self.best_epoch = row["val_loss"], row["epoch"]
                self.model.save(self.out / "best.pt", train_config=asdict(c), epoch=row["epoch"],
                                dataset=self.fingerprint["dataset"],
                                val_loss=row["val_loss"], split={k: v.tolist() for k, v in self.split.items()})
            self._save_last()
            if progress and (row["epoch"] % 10 == 0 or row["epoch"] == c.epochs - 1):
                progress(f"epoch {row['epoch']:4d} | train {row['train_loss']:.4g} (cost {row['train_cost']:.3g}, "
                         f"dyn {row['train_dynamics']:.3g}) | val {row['val_loss']:.4g} | best {self.best_val:.4g} "
                         f"@ {self.best_epoch} | lr {row['lr']:.1e} | {row['seconds']:.2f} s")
        self._write_curves()
        if progress:
            progress(f"done after {len(self.history)} epochs; best validation loss {self.best_val:.4g} "
                     f"at epoch {self.best_epoch}; {self.out / 'best.pt'}")
        return AISModel.load(self.out / "best.pt")

    def _write_curves(self):
        keys = list(self.history[0])
        with open(self.out / "curves.csv", "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=keys)
            w.writeheader()
            w.writerows(self.history)
        (self.out / "train.json").write_text(json.dumps({"fingerprint": self.fingerprint,
                                                         "best_epoch": self.best_epoch,
                                                         "best_val": self.best_val}, indent=1))
        plt = pyplot()
        e = [h["epoch"] for h in self.history]
        fig, ax = plt.subplots(1, 2, figsize=(10, 3.6))
        for k, a in (("cost", ax[0]), ("dynamics", ax[1])):
            a.plot(e, [h[f"train_{k}"] for h in self.history], label="train")
            a.plot(e, [h[f"val_{k}"] for h in self.history], label="validation")
            a.axvline(self.best_epoch, color="k", ls=":", label="best")
            a.set_yscale("log")
            a.set_xlabel("epoch")
            a.set_title(f"{self.n}-step {k} loss")
            a.legend()
        save(fig, self.out / "curves.png")


def nstep_errors(model: AISModel, data: AISDataset, episodes: np.ndarray) -> dict[str, list[float]]:
    """Cost and latent n-step losses (eqs. 5.10, 5.11) on `episodes`, for n = 1..T."""
    model.eval()
    out = {"n": [], "cost": [], "latent": []}
    with torch.no_grad():
        for n in range(1, data.horizon + 1):
            y, u, c, t0 = windows(data, episodes, n)
            lc, ld, _, _ = nstep_losses(model, y, u, c, t0, n)
            out["n"].append(n)
            out["cost"].append(float(lc))
            out["latent"].append(float(ld))
    return out
