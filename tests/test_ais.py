"""The AIS model and its training: shapes, PSD cost, the n-step loss by hand, a known linear system, resumes."""
import numpy as np
import pytest
import torch

from lacectl.ais.dataset import AISDataset, generate_dataset
from lacectl.errors import CheckpointError, DatasetError
from lacectl.ais.model import AISModel, ModelConfig, nstep_losses
from lacectl.ais.training import TrainConfig, Trainer, load_trained, nstep_errors
from lacectl.task.cost import DemonstrationCost
from lacectl.run.executors import SerialExecutor
from lacectl.run.journal import read_journal

TINY = ModelConfig(obs_dim=4, act_dim=2, horizon=3, latent=4, hidden=[8])


def test_shapes_identity_start_and_psd_cost():
    torch.manual_seed(0)
    m = AISModel(TINY)
    z = m.encode(torch.randn(5, 4), 2)
    assert z.shape == (5, 4) and m.step(z, torch.randn(5, 2)).shape == (5, 4)
    assert torch.equal(m.A, torch.eye(4))
    with torch.no_grad():
        m.L.copy_(torch.randn(4, 4) * 3)
    assert torch.linalg.eigvalsh(m.C).min() >= -1e-5
    assert (m.cost(torch.randn(100, 4)) >= 0).all()
    assert AISModel().encoder[0].in_features == 183 + 8 and AISModel().C.shape == (100, 100)   # Appendix A
    with pytest.raises(ValueError, match="t: expected time steps 0..3"):
        m.encode(torch.randn(5, 4), 4)
    with pytest.raises(ValueError, match="latent = 0"):
        AISModel(ModelConfig(latent=0))


def test_nstep_loss_equals_a_hand_computation():
    torch.manual_seed(1)
    m = AISModel(TINY)
    with torch.no_grad():
        m.A.add_(0.1 * torch.randn(4, 4))
        m.B.copy_(torch.randn(4, 2))
    y, u, c = torch.randn(2, 3, 4), torch.randn(2, 2, 2), torch.rand(2, 3)
    t0 = torch.tensor([0, 1])
    lc, ld, _, _ = nstep_losses(m, y, u, c, t0, 2)
    W1, b1 = m.encoder[0].weight.detach().numpy(), m.encoder[0].bias.detach().numpy()
    W2, b2 = m.encoder[2].weight.detach().numpy(), m.encoder[2].bias.detach().numpy()
    A, B, L = m.A.detach().numpy(), m.B.detach().numpy(), m.L.detach().numpy()

    def sigma(yv, t):
        x = np.concatenate([yv, np.eye(4)[t]])
        return W2 @ np.maximum(W1 @ x + b1, 0) + b2
    cost_terms, dyn_terms = [], []
    for k in range(2):
        z = sigma(y[k, 0].numpy(), int(t0[k]))
        for i in range(2):
            cost_terms.append((c[k, i].item() - z @ L @ L.T @ z) ** 2)
            z = A @ z + B @ u[k, i].numpy()
            dyn_terms.append(np.sum((z - sigma(y[k, i + 1].numpy(), int(t0[k]) + i + 1)) ** 2))
    assert lc.item() == pytest.approx(np.mean(cost_terms), rel=1e-5)
    assert ld.item() == pytest.approx(np.mean(dyn_terms), rel=1e-5)


def linear_dataset(episodes=240, T=3, seed=0):
    """x' = A x + B u, y = x, c = x^T Q x: a system the model class contains exactly."""
    rng = np.random.default_rng(seed)
    A = np.eye(4) + 0.1 * rng.standard_normal((4, 4))
    B = rng.standard_normal((4, 2))
    Q = np.diag([1.0, 0.5, 0.2, 0.1])
    x = np.zeros((episodes, T + 1, 4))
    x[:, 0] = rng.standard_normal((episodes, 4))
    u = rng.standard_normal((episodes, T, 2))
    for t in range(T):
        x[:, t + 1] = x[:, t] @ A.T + u[:, t] @ B.T
    c = np.einsum("eti,ij,etj->et", x, Q, x)
    return AISDataset(x, u, c, np.ones(episodes, bool), np.zeros((1, T + 1, 4)),
                      {"format": "lacectl-ais-dataset-1", "demonstration": "linear", "seed": seed,
                       "episodes": episodes, "horizon": T})


@pytest.mark.slow
def test_training_on_a_known_linear_system_drives_both_losses_near_zero(tmp_path):
    data = linear_dataset()
    cfg = TrainConfig(steps=3, lr=1e-2, epochs=150, patience=150, dynamics_weight=1.0)
    mc = ModelConfig(obs_dim=4, act_dim=2, horizon=3, latent=8, hidden=[32, 32])
    trainer = Trainer(data, tmp_path, cfg, mc)
    model = trainer.fit(progress=None)
    first = trainer.history[0]
    e = nstep_errors(model, data, trainer.split["test"])
    spread = np.var(data.c)
    assert e["cost"][-1] < 0.02 * spread and e["cost"][-1] < 0.05 * first["val_cost"]
    assert e["latent"][-1] < 0.05 * first["val_dynamics"]
    assert (tmp_path / "curves.png").exists() and (tmp_path / "curves.csv").read_text().count("\n") == 151


@pytest.mark.slow
def test_checkpoints_round_trip_and_training_resumes_exactly(tmp_path):
    data = linear_dataset(episodes=60)
    mc = ModelConfig(obs_dim=4, act_dim=2, horizon=3, latent=4, hidden=[8])
    cfg = lambda epochs: TrainConfig(steps=2, lr=1e-3, epochs=epochs, augment=["action"])
    whole = Trainer(data, tmp_path / "whole", cfg(6), mc)
    whole.fit(progress=None)
    Trainer(data, tmp_path / "cut", cfg(3), mc).fit(progress=None)
    resumed = Trainer(data, tmp_path / "cut", cfg(6), mc)
    resumed.fit(resume=True, progress=None)
    assert [h["val_loss"] for h in resumed.history] == [h["val_loss"] for h in whole.history]
    model, ckpt = load_trained(tmp_path / "whole", data)
    y = torch.as_tensor(data.y[:5, 0], dtype=torch.float32)
    assert ckpt["epoch"] == whole.best_epoch and ckpt["val_loss"] == whole.best_val
    model.save(tmp_path / "again.pt")
    again = AISModel.load(tmp_path / "again.pt")
    for k, v in model.state_dict().items():
        assert torch.equal(v, again.state_dict()[k]), k
    assert torch.equal(model.encode(y, 1), again.encode(y, 1))
    with pytest.raises(CheckpointError, match="resume it"):
        Trainer(data, tmp_path / "whole", cfg(6), mc).fit(progress=None)
    with pytest.raises(ValueError, match="a different training run"):
        Trainer(data, tmp_path / "whole", TrainConfig(steps=1, epochs=6), mc).fit(resume=True, progress=None)
    with pytest.raises(ValueError, match="not on this one"):
        load_trained(tmp_path / "whole", linear_dataset(episodes=61))
    with pytest.raises(ValueError, match="known augmentations"):
        TrainConfig(augment=["rotation"]).validate()


@pytest.mark.slow
def test_resumed_dataset_generation_equals_an_uninterrupted_one(system, tmp_path):
    cost = DemonstrationCost.shipped("pybullet", 1)
    opts = dict(demonstration="pybullet-open-loop", episodes=3, seed=5, cost=cost,
                executor=SerialExecutor(system=system))
    whole = generate_dataset(tmp_path / "whole.npz", **opts)

    def killed(done, *a):
        if done == 2:
            raise KeyboardInterrupt
    with pytest.raises(KeyboardInterrupt, match="kept 2 of 3 episodes"):     # each episode kept as it finished
        generate_dataset(tmp_path / "cut.npz", **opts, progress=killed)
    assert len(read_journal(tmp_path / "cut.npz.episodes.jsonl")[1]) == 2
    resumed = generate_dataset(tmp_path / "cut.npz", **opts)
    for k in ("y", "u", "c", "success", "references"):
        assert np.array_equal(getattr(resumed, k), getattr(whole, k), equal_nan=True), k
    assert whole.y.shape == (3, 5, 183) and whole.u.shape == (3, 4, 8)
    dev = whole.u - AISDataset.load(tmp_path / "whole.npz").u[0]
    assert np.abs(dev).max() <= 0.02 and np.abs(whole.u[0] - whole.u[1]).max() > 0   # within 0.01 of the demo
    assert np.allclose(whole.c[:, 0], [cost(y, 0) for y in whole.y[:, 0]])
    with pytest.raises(DatasetError, match="seed is 5, expected 6"):
        AISDataset.load(tmp_path / "whole.npz", {"seed": 6})
    (tmp_path / "bad.npz").write_bytes(b"junk")
    with pytest.raises(DatasetError, match="unreadable"):
        AISDataset.load(tmp_path / "bad.npz")
