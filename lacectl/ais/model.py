"""The AIS model (thesis 5.3, Appendix A): encoder sigma(y, t), linear latent dynamics, quadratic latent cost.

    z_t     = sigma(y_t, t)        an MLP of `hidden` ReLU layers (default 3 x 100) to `latent` (100)
    z_{t+1} = A z_t + B u_t        A starts at the identity
    c_t     = z_t^T C z_t          C = L L^T, positive semidefinite by construction

The encoder sees y standardized with the training set's statistics (kept as
buffers, so a checkpoint is self-contained) and the time step one-hot.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass, field

import torch
from torch import nn

from lacectl.errors import ConfigError, FileFormatError
from lacectl.sim.spec import ACT_DIM, OBS_DIM
from lacectl.files import read_model, require_keys


@dataclass
class ModelConfig:
    obs_dim: int = OBS_DIM
    act_dim: int = ACT_DIM
    horizon: int = 7               # T: time steps 0..T are one-hot encoded
    latent: int = 100
    hidden: list = field(default_factory=lambda: [100, 100, 100])

    def validate(self):
        for k in ("obs_dim", "act_dim", "horizon", "latent"):
            v = getattr(self, k)
            if int(v) != v or v < 1:
                raise ConfigError(f"{k} = {v!r}: must be a positive integer")
        if not self.hidden or any(int(h) != h or h < 1 for h in self.hidden):
            raise ConfigError(f"hidden = {self.hidden!r}: expected a non-empty list of positive layer sizes")


class AISModel(nn.Module):
    def __init__(self, config: ModelConfig | None = None):
        super().__init__()
        self.config = config or ModelConfig()
        self.config.validate()
        c = self.config
        layers, width = [], c.obs_dim + c.horizon + 1
        for h in c.hidden:
            layers += [nn.Linear(width, h), nn.ReLU()]
            width = h
        layers.append(nn.Linear(width, c.latent))
        self.encoder = nn.Sequential(*layers)
        self.A = nn.Parameter(torch.eye(c.latent))
        self.B = nn.Parameter(torch.zeros(c.latent, c.act_dim))
        self.L = nn.Parameter(torch.randn(c.latent, c.latent) / c.latent)
        self.register_buffer("y_mean", torch.zeros(c.obs_dim))
        self.register_buffer("y_std", torch.ones(c.obs_dim))

    def set_normalization(self, y: torch.Tensor) -> None:
        """Standardize inputs with these observations' statistics (std floored at 1 mm)."""
        flat = y.reshape(-1, self.config.obs_dim)
        self.y_mean.copy_(flat.mean(0))
        self.y_std.copy_(flat.std(0).clamp_min(1e-3))

    @property
    def C(self) -> torch.Tensor:
        return self.L @ self.L.T

    def encode(self, y: torch.Tensor, t: torch.Tensor | int) -> torch.Tensor:
        """sigma(y, t): y (..., obs_dim), t an int or a tensor of ints broadcastable to y's batch shape."""
        t = torch.as_tensor(t, device=y.device).expand(y.shape[:-1])
        if (t < 0).any() or (t > self.config.horizon).any():
            raise ConfigError(f"t: expected time steps 0..{self.config.horizon}")
        onehot = nn.functional.one_hot(t.long(), self.config.horizon + 1).to(y.dtype)
        return self.encoder(torch.cat([(y - self.y_mean) / self.y_std, onehot], -1))

    def step(self, z: torch.Tensor, u: torch.Tensor) -> torch.Tensor:
        """psi(z, u) = A z + B u."""
        return z @ self.A.T + u @ self.B.T

    def cost(self, z: torch.Tensor) -> torch.Tensor:
        """z^T C z = |L^T z|^2."""
        return ((z @ self.L) ** 2).sum(-1)

    def checkpoint(self) -> dict:
        return {"config": asdict(self.config), "state_dict": self.state_dict()}

    @classmethod
    def from_checkpoint(cls, ckpt: dict) -> "AISModel":
        m = cls(ModelConfig(**ckpt["config"]))
        m.load_state_dict(ckpt["state_dict"])
        return m

    def save(self, path, **extra) -> None:
        """Tensors and plain data only (`extra` too), so the file loads with torch's weights-only loader."""
        data = {**self.checkpoint(), **extra}
        check_plain(data, "model checkpoint")
        torch.save(data, path)

    @classmethod
    def load(cls, path) -> "AISModel":
        """A model file, read with lacectl.files.read_model (torch's weights-only loader)."""
        return model_from_file(read_model(path), path)


def model_from_file(ckpt: dict, path, what: str = "model", error=FileFormatError) -> AISModel:
    """The AISModel in a checkpoint read from `path`; what is missing or does not fit is an error naming it."""
    require_keys(ckpt, ("config", "state_dict"), path, what, error)
    try:
        return AISModel.from_checkpoint(ckpt)
    except ConfigError as e:
        raise error(f"{what} {path}: {e}") from e
    except (TypeError, KeyError, RuntimeError, ValueError, AttributeError) as e:
        first = str(e).strip().splitlines()[0] if str(e).strip() else ""
        raise error(f"{what} {path}: not an AIS model checkpoint this version reads "
                    f"({type(e).__name__}: {first})") from e


PLAIN = (str, int, float, bool, type(None))


def check_plain(obj, where: str) -> None:
    """Refuse anything but tensors, numbers, strings, None and dicts / lists / tuples of them: what
    torch's weights-only loader reads back (a numpy array or an object would need the unsafe one)."""
    stack = [(obj, where)]
    while stack:
        x, at = stack.pop()
        if isinstance(x, torch.Tensor) or type(x) in PLAIN:        # exact: numpy.float64 is a float too
            continue
        if isinstance(x, dict):
            for k, v in x.items():
                if not isinstance(k, (str, int)):
                    raise ConfigError(f"{at}: key {k!r} is a {type(k).__name__}; expected str or int keys")
                stack.append((v, f"{at}[{k!r}]"))
        elif isinstance(x, (list, tuple)):
            stack.extend((v, f"{at}[{i}]") for i, v in enumerate(x))
        else:
            raise ConfigError(f"{at}: a {type(x).__module__}.{type(x).__name__}; a saved checkpoint holds only "
                              f"tensors, numbers, strings, None, lists and dicts (use .tolist() or .item())")


def nstep_losses(model: AISModel, y: torch.Tensor, u: torch.Tensor, c: torch.Tensor, t0: torch.Tensor,
                 n: int) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]:
    """The n-step losses of eqs. 5.5-5.12 on a batch of windows.

    y (B, n + 1, obs), u (B, n, act), c (B, n + 1): each window starts at absolute time t0 (B,).
    Rolls z from sigma(y_1) through psi; the cost loss compares c_i with the predicted cost for
    i = 1..n, the dynamics loss compares the rolled z_{i+1} with sigma(y_{i+1}) for i = 1..n.
    Returns (cost loss, dynamics loss, per-step squared cost error (B, n), per-step latent error (B, n)).
    """
    z = model.encode(y[:, 0], t0)
    cost_err, dyn_err = [], []
    for i in range(n):
        cost_err.append((c[:, i] - model.cost(z)) ** 2)
        z = model.step(z, u[:, i])
        dyn_err.append(((z - model.encode(y[:, i + 1], t0 + i + 1)) ** 2).sum(-1))
    cost_err, dyn_err = torch.stack(cost_err, 1), torch.stack(dyn_err, 1)
    return cost_err.mean(), dyn_err.mean(), cost_err, dyn_err
