"""Bad input gives a clear lacectl error naming the bad value or file, never a raw traceback.

One test per case: the CLI through lacectl.cli.main (the message on stderr, exit status 2), the
Python API otherwise. Every test asserts the specific fragment of the message, so each can fail.
"""
import json
import zipfile

import numpy as np
import pytest
import torch

from lacectl.cli import main
from lacectl.errors import (CheckpointError, ConfigError, DatasetError, FileFormatError, LacectlError, MoveError,
                            UnknownBackendError, WorkerError)


def _cli_error(capsys, argv) -> str:
    """Run the CLI; it must refuse with status 2 and a `lacectl: error:` line. Returns stderr."""
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("lacectl: error: ") and "Traceback" not in err, err
    return err


def _usage_error(capsys, argv) -> str:
    """Run the CLI; argparse must refuse the argument (exit 2) before anything runs. Returns stderr."""
    with pytest.raises(SystemExit) as e:
        main(argv)
    assert e.value.code == 2
    return capsys.readouterr().err


def _search(path, tmp_path):
    """`lacectl search` with a fixed condition set: the set is read before any episode runs."""
    return ["search", "--fixed-conditions", str(path), "--executor", "serial", "--out", str(tmp_path / "search")]


# --- condition sets -----------------------------------------------------------------------------------

@pytest.mark.parametrize("text, message", [
    ("name: cut\nconditions:\n  - [[0.01, 0.0, 0.0, 0.0, 0.0, 0.0], [0.0, 0.0,",          # truncated
     "malformed YAML at line 3"),
    ("name: none\nconditions: []\n", "'conditions' is empty"),
    ("", "an empty file"),
], ids=["truncated", "empty set", "empty file"])
def test_a_bad_fixed_conditions_file_names_the_file_and_what_is_wrong(tmp_path, capsys, text, message):
    path = tmp_path / "conditions.yaml"
    path.write_text(text)
    err = _cli_error(capsys, _search(path, tmp_path))
    assert f"condition set {path}: {message}" in err


def test_conditions_pointing_at_a_folder(tmp_path, capsys):
    err = _cli_error(capsys, ["plot", "predicted", "--conditions", str(tmp_path)])
    assert f"condition set '{tmp_path}': is a folder, expected a file; named sets: ('benchmark', 'heldout')" in err


def test_a_condition_of_the_wrong_shape_names_the_file_and_the_condition(tmp_path):
    from lacectl.task.conditions import load_condition_set
    path = tmp_path / "short.yaml"
    path.write_text("name: short\nconditions:\n  - [[0, 0, 0, 0, 0, 0], [0, 0, 0]]\n")
    with pytest.raises(ConfigError, match=r"short.yaml: initial condition 'short-0'"):
        load_condition_set(str(path))


# --- demonstrations --------------------------------------------------------------------------------------

_MOVE = "{name: up, stage: 1, left: [0, 0, 0.01, 0], right: [0, 0, 0.01, 0]}"


@pytest.mark.parametrize("moves, message", [
    (f"[{_MOVE}, {{name: b, stage: 1, left: [0, 0, abc, 0], right: [0, 0, 0, 0]}}]",
     "moves[1] ('b').left = [0, 0, 'abc', 0]: expected 4 numbers [dx, dy, dz, dw]"),
    ("[{name: a, stage: 1, left: [0, 0, 0.01], right: [0, 0, 0, 0]}]",
     "moves[0] ('a').left = [0, 0, 0.01]: expected 4"),
    ("[{name: a, left: [0, 0, 0, 0], right: [0, 0, 0, 0]}]", "moves[0] ('a'): no 'stage'"),
    ("[{name: a, stage: one, left: [0, 0, 0, 0], right: [0, 0, 0, 0]}]",
     "moves[0] ('a').stage = 'one': expected an integer"),
    ("3", "moves = 3: expected a list of moves"),
], ids=["not a number", "three numbers", "no stage", "stage not a number", "not a list"])
def test_a_bad_move_in_a_demonstration_names_the_file_the_move_and_the_field(tmp_path, moves, message):
    from lacectl.controllers.demonstration import Demonstration
    path = tmp_path / "demo.yaml"
    path.write_text(f"kind: open-loop\nmoves: {moves}\n")
    with pytest.raises(FileFormatError) as e:
        Demonstration.load(str(path))
    assert f"demonstration {path}: {message}" in str(e.value)


def test_a_closed_loop_move_without_its_lace_names_the_field(tmp_path):
    from lacectl.controllers.demonstration import Demonstration
    path = tmp_path / "demo.yaml"
    path.write_text("kind: closed-loop\nmoves:\n- {name: a, stage: 1, left: {p: 0.1, offset: [0, 0, 0]}, "
                    "right: {lace: right, p: 0.1, offset: [0, 0, 0]}}\n")
    with pytest.raises(FileFormatError, match=r"demo.yaml: moves\[0\] \('a'\).left = \{'p': 0.1, 'offset': "
                                              r"\[0, 0, 0\]\}: expected \{lace: left or right"):
        Demonstration.load(str(path))


# --- scenes ----------------------------------------------------------------------------------------------

def test_scene_pointing_at_a_folder(tmp_path, capsys):
    err = _cli_error(capsys, ["demo", "--scene", str(tmp_path)])
    assert f"scene {tmp_path}: is a folder, expected a file" in err


def test_malformed_scene_yaml(tmp_path, capsys):
    path = tmp_path / "scene.yaml"
    path.write_text("lace:\n  radius: [0.01\nsim: {}\n")
    err = _cli_error(capsys, ["demo", "--scene", str(path)])
    assert f"scene {path}: malformed YAML at line" in err


def test_a_bad_scene_value_names_the_file_and_the_field(tmp_path):
    from lacectl import SceneConfig
    path = tmp_path / "scene.yaml"
    path.write_text("lace: {radius: -1}\n")
    with pytest.raises(ConfigError, match=r"scene .*scene.yaml: scene.lace.radius = -1"):
        SceneConfig.from_yaml(path)


def test_an_unknown_pybullet_key_is_named():
    import lacectl
    from lacectl import SceneConfig
    with pytest.raises(ConfigError, match=r"scene.backend.pybullet: 'foo'"):
        lacectl.make_system("pybullet", SceneConfig.from_dict({"backend": {"pybullet": {"foo": 1}}}))


def test_a_mujoco_solref_that_is_not_numbers_is_named():
    import lacectl
    from lacectl import SceneConfig
    with pytest.raises(ConfigError, match=r"scene.backend.mujoco.solref = 'fast': expected a list of 2 numbers"):
        lacectl.make_system("mujoco", SceneConfig.from_dict({"backend": {"mujoco": {"solref": "fast"}}}))


def _trajectory_with_scene(path, scene: dict):
    """A trajectory file of no moves (one observation, one pose) whose header records `scene`."""
    from lacectl.run.records import LacePoses
    from lacectl.run.trajectory import Trajectory
    from lacectl.sim.system import Observation
    rot = np.broadcast_to(np.eye(3), (2, 3, 3)).copy()
    obs = Observation(np.zeros((55, 3)), np.zeros((2, 3)), rot, np.zeros(2), np.zeros((2, 4)), 0, 0.0)
    pose = LacePoses(0.0, np.zeros((2, 19, 3)), np.broadcast_to(np.eye(3), (2, 19, 3, 3)).copy(), np.zeros((2, 3)),
                     rot, np.zeros(2), 0)
    return Trajectory(observations=[obs], links=[pose], meta={"backend": "pybullet", "scene": scene}).save(path)


@pytest.mark.parametrize("scene, fragment", [
    ({"sim": {"timestep": "fast"}}, "scene.sim.timestep = 'fast': expected a number"),
    ({"lace": {"link_lengths": [0.021] * 19}}, "scene.lace.link_lengths: two laces of 0.399 m"),
    ({"sim": {"timestep": 1e-12}}, "scene.sim.timestep = 1e-12: must be >= 0.0001"),
], ids=["not a number", "lace too short", "out of range"])
def test_a_bad_scene_embedded_in_a_trajectory_names_the_file_and_the_field(tmp_path, scene, fragment):
    from lacectl.run.trajectory import Trajectory
    path = _trajectory_with_scene(tmp_path / "episode", scene)
    with pytest.raises(FileFormatError) as e:
        Trajectory.load(path)
    assert f"trajectory {path}: its scene (header meta.scene): {fragment}" in str(e.value)


# --- datasets and costs ----------------------------------------------------------------------------------

def _tiny_dataset(E=4, T=2, obs=3):
    from lacectl.ais.dataset import FORMAT, AISDataset
    rng = np.random.default_rng(0)
    return AISDataset(rng.standard_normal((E, T + 1, obs)), rng.standard_normal((E, T, 2)), rng.random((E, T + 1)),
                      np.ones(E, bool), rng.standard_normal((1, T + 1, obs)),
                      {"format": FORMAT, "demonstration": "tiny", "seed": 0, "episodes": E, "horizon": T})


def _cost(tmp_path):
    from lacectl.task.cost import DemonstrationCost
    return DemonstrationCost(np.zeros((2, 3, 4)), {"backend": "pybullet"}).save(tmp_path / "cost.npz")


def test_a_truncated_dataset_npz(tmp_path):
    from lacectl.ais.dataset import AISDataset
    path = tmp_path / "data.npz"
    _tiny_dataset().save(path)
    path.write_bytes(path.read_bytes()[:200])
    with pytest.raises(DatasetError, match=r"dataset .*data.npz: unreadable, not an .npz archive"):
        AISDataset.load(path)


def test_a_dataset_npz_corrupt_inside_a_member(tmp_path):
    """The zip's directory is intact but a member's compressed bytes are not (zlib.error / bad CRC today)."""
    from lacectl.ais.dataset import AISDataset
    path = tmp_path / "data.npz"
    _tiny_dataset(E=50).save(path)
    with zipfile.ZipFile(path) as z:
        info = z.getinfo("y.npy")
    raw = bytearray(path.read_bytes())
    start = info.header_offset + 30 + len(info.filename) + len(info.extra)
    raw[start + info.compress_size // 2: start + info.compress_size // 2 + 64] = b"\xff" * 64
    path.write_bytes(bytes(raw))
    with pytest.raises(DatasetError, match=r"data.npz: member 'y' is unreadable \(truncated or corrupt"):
        AISDataset.load(path)


def test_a_truncated_cost_npz(tmp_path):
    from lacectl.task.cost import DemonstrationCost
    path = _cost(tmp_path)
    path.write_bytes(path.read_bytes()[:-30])
    with pytest.raises(FileFormatError, match=r"cost .*cost.npz: unreadable"):
        DemonstrationCost.load(path)


def test_an_npz_missing_keys_names_them(tmp_path):
    from lacectl.ais.dataset import AISDataset
    from lacectl.task.cost import DemonstrationCost
    np.savez(tmp_path / "refs.npz", references=np.zeros((1, 3, 4)))
    with pytest.raises(FileFormatError, match=r"cost .*refs.npz: missing 'meta' \(it holds \['references'\]\)"):
        DemonstrationCost.load(tmp_path / "refs.npz")
    with pytest.raises(DatasetError, match=r"dataset .*refs.npz: missing 'y', 'u', 'c', 'success', 'meta'"):
        AISDataset.load(tmp_path / "refs.npz")


def test_a_dataset_of_inconsistent_shapes(tmp_path):
    from lacectl.ais.dataset import AISDataset
    d = _tiny_dataset()
    d.u = d.u[:, :1]
    d.save(tmp_path / "data.npz")
    with pytest.raises(DatasetError, match=r"data.npz: inconsistent shapes .*'u': \(4, 1, 2\)"):
        AISDataset.load(tmp_path / "data.npz")


# --- training -------------------------------------------------------------------------------------------

def test_train_refuses_an_unknown_device(tmp_path, capsys):
    err = _cli_error(capsys, ["train", "--device", "tpu", "--data", str(tmp_path / "none.npz")])
    assert "device = 'tpu': expected auto, cpu, cuda, cuda:N or mps" in err


def test_train_refuses_a_cuda_device_that_is_not_there(tmp_path):
    from lacectl.ais.model import ModelConfig
    from lacectl.ais.training import TrainConfig, Trainer
    n = torch.cuda.device_count()
    with pytest.raises(ConfigError, match=rf"device = 'cuda:{n}': no such CUDA device here \({n} found\)"):
        Trainer(_tiny_dataset(E=20), tmp_path, TrainConfig(device=f"cuda:{n}"),
                ModelConfig(obs_dim=3, act_dim=2, horizon=2, latent=2, hidden=[4]))


def test_a_trained_model_missing_keys(tmp_path):
    from lacectl.ais.model import AISModel, ModelConfig
    from lacectl.ais.training import load_trained
    AISModel(ModelConfig(obs_dim=3, act_dim=2, horizon=2, latent=2, hidden=[4])).save(tmp_path / "best.pt")
    with pytest.raises(FileFormatError, match=r"best.pt: missing 'train_config', 'dataset', 'split'"):
        load_trained(tmp_path)


def test_a_training_checkpoint_missing_keys(tmp_path):
    from lacectl.ais.model import ModelConfig
    from lacectl.ais.training import TrainConfig, Trainer
    torch.save({"fingerprint": {}, "model": {}}, tmp_path / "last.pt")
    trainer = Trainer(_tiny_dataset(E=20), tmp_path, TrainConfig(epochs=1),
                      ModelConfig(obs_dim=3, act_dim=2, horizon=2, latent=2, hidden=[4]))
    with pytest.raises(CheckpointError, match=r"training checkpoint .*last.pt: missing 'opt', 'sched', 'history'"):
        trainer.fit(resume=True, progress=None)


def test_a_model_whose_weights_do_not_fit_its_config(tmp_path):
    from lacectl.ais.model import AISModel, ModelConfig
    m = AISModel(ModelConfig(obs_dim=3, act_dim=2, horizon=2, latent=2, hidden=[4]))
    ckpt = m.checkpoint()
    ckpt["config"]["latent"] = 5
    torch.save(ckpt, tmp_path / "m.pt")
    with pytest.raises(FileFormatError, match=r"model .*m.pt: not an AIS model checkpoint .*RuntimeError"):
        AISModel.load(tmp_path / "m.pt")


# --- plots ----------------------------------------------------------------------------------------------

def test_plot_predicted_refuses_a_condition_out_of_range_before_reading_anything(tmp_path, capsys):
    err = _cli_error(capsys, ["plot", "predicted", "--condition", "500", "--data", str(tmp_path / "none.npz")])
    assert "--condition 500: the heldout set has conditions 0 to 99" in err


def test_plot_predicted_refuses_n_0(capsys):
    err = _usage_error(capsys, ["plot", "predicted", "--n", "0"])
    assert "argument --n: 0: expected an integer >= 1" in err


# --- counts and numbers on the command line ------------------------------------------------------------

@pytest.mark.parametrize("argv, fragment", [
    (["dataset", "--episodes", "0"], "argument --episodes: 0: expected an integer >= 1"),
    (["search", "--samples", "0"], "argument --samples: 0: expected an integer >= 1"),
    (["cost", "--samples", "-1"], "argument --samples: -1: expected an integer >= 0"),
    (["search", "--popsize", "1"], "argument --popsize: 1: expected an integer >= 2"),
    (["search", "--generations", "0"], "argument --generations: 0: expected an integer >= 1"),
    (["benchmark", "--workers", "0"], "argument --workers: 0: expected an integer >= 1"),
    (["train", "--epochs", "0"], "argument --epochs: 0: expected an integer >= 1"),
    (["train", "--batch-size", "many"], "argument --batch-size: 'many': expected an integer >= 1"),
    (["demo", "--condition", "-3"], "argument --condition: -3: expected an integer >= 0"),
    (["search", "--sigma0", "0"], "argument --sigma0: 0: expected a positive number"),
    (["search", "--max-wall-time", "nan"], "argument --max-wall-time: nan: expected a positive number"),
])
def test_counts_and_numbers_are_refused_before_anything_runs(capsys, argv, fragment):
    assert fragment in _usage_error(capsys, argv)


# --- demo -----------------------------------------------------------------------------------------------

@pytest.mark.parametrize("every", ["0", "-0.5"])
def test_demo_refuses_a_frame_interval_that_is_not_positive(capsys, tmp_path, every):
    err = _usage_error(capsys, ["demo", "--render", str(tmp_path), "--frame-every", every])
    assert f"argument --frame-every: {every}: expected a positive number" in err


def test_the_frame_recorder_refuses_a_frame_interval_that_is_not_positive(tmp_path):
    from lacectl.sim.frames import FrameRecorder
    with pytest.raises(ConfigError, match=r"every = 0: expected a positive number of sim seconds"):
        FrameRecorder(tmp_path, every=0)
    with pytest.raises(ConfigError, match=r"every = -1.0"):
        FrameRecorder(tmp_path, every=-1.0)


# --- moves and the Gymnasium env -------------------------------------------------------------------------

def test_a_complex_move_is_a_move_error():
    from lacectl.sim.inputs import Move
    with pytest.raises(MoveError, match=r"^move '': complex entries \[1j, .*\]; expected real numbers"):
        Move(np.full(8, 1j))


@pytest.fixture(scope="module")
def env():
    import gymnasium

    import lacectl.envs  # noqa: F401  registers lacectl/Shoe-v0
    e = gymnasium.make("lacectl/Shoe-v0", stage=1)
    yield e
    e.close()


def test_a_wrong_shape_action(env):
    env.reset(seed=0)
    with pytest.raises(MoveError, match=r"action: expected 8 real numbers .*got shape \(7,\)"):
        env.step(np.zeros(7, dtype=np.float32))


@pytest.mark.parametrize("index", [200, -1])
def test_a_condition_index_out_of_range(env, index):
    with pytest.raises(ConfigError, match=rf"options\['condition'\] = {index}: expected an InitialCondition or a "
                                          r"benchmark index 0 to 99"):
        env.reset(options={"condition": index})


# --- cost -----------------------------------------------------------------------------------------------

@pytest.mark.slow
def test_cost_reports_the_file_it_actually_wrote(tmp_path, capsys, monkeypatch):
    from lacectl.run import evaluation
    from lacectl.task.cost import DemonstrationCost
    fake = DemonstrationCost(np.zeros((1, 5, 183)), {"backend": "pybullet"})
    monkeypatch.setattr(evaluation, "build_demonstration_cost", lambda *a, **k: fake)    # no episodes run
    out = tmp_path / "mycost"
    assert main(["cost", "--samples", "0", "--executor", "serial", "--out", str(out)]) == 0
    assert f"wrote {out}.npz: 1 reference trajectories" in capsys.readouterr().out
    assert (tmp_path / "mycost.npz").is_file() and not out.exists()
    assert fake.save(tmp_path / "again.npz") == tmp_path / "again.npz"


# --- backends and workers ---------------------------------------------------------------------------------

def test_benchmark_refuses_an_unknown_backend_before_writing_anything(tmp_path, capsys):
    err = _cli_error(capsys, ["benchmark", "--backend", "nosuch", "--out", str(tmp_path / "bench")])
    assert err.startswith("lacectl: error: unknown backend 'nosuch'; installed backends:") and "pybullet" in err
    assert not (tmp_path / "bench").exists()
    assert issubclass(UnknownBackendError, LacectlError)


def test_an_unreachable_ray_address_is_a_worker_error_at_once():
    pytest.importorskip("ray")
    import time

    from lacectl.run.executors import make_executor
    t = time.perf_counter()
    with pytest.raises(WorkerError, match=r"--address '127.0.0.1:1': cannot connect to a Ray cluster there"):
        make_executor("ray", backend="pybullet", address="127.0.0.1:1")
    assert time.perf_counter() - t < 20


# --- search history ---------------------------------------------------------------------------------------

def test_a_malformed_search_history_names_the_file(tmp_path):
    from lacectl.search import recorded_backend
    (tmp_path / "history.json").write_text('{"fingerprint": {"backend": "pybullet"')
    with pytest.raises(CheckpointError, match=r"search history .*history.json: malformed JSON at line 1"):
        recorded_backend(tmp_path)
    (tmp_path / "history.json").write_text(json.dumps({"fingerprint": {"backend": "mujoco"}}))
    assert recorded_backend(tmp_path) == "mujoco"


# --- what a run scores with, where it runs (issue 30, item 2) -----------------------------------------------

@pytest.mark.parametrize("cost", ["defualt", "", 3.0])
def test_every_entry_point_refuses_an_unknown_cost_the_same_way(cost):
    """evaluate, the search and the env all read `cost` through DemonstrationCost.resolve (the search and the env
    took any string for the default before); the search alone also takes 'throw'."""
    from lacectl.envs.shoe import ShoeEnv
    from lacectl.run.evaluation import evaluate
    from lacectl.search import CMAPolicySearch
    message = rf"cost = {cost!r}: expected 'default', a DemonstrationCost or None"
    for start in (lambda: evaluate("closed-loop", 1, executor="serial", cost=cost),
                  lambda: ShoeEnv(cost=cost)):
        with pytest.raises(ConfigError, match=message.replace("(", r"\(").replace(")", r"\)")):
            start()
    search = rf"cost = {cost!r}: expected 'default', 'throw', 'throw:MARGIN', a DemonstrationCost or None"  # the knot
    with pytest.raises(ConfigError, match=search.replace("(", r"\(").replace(")", r"\)")):
        CMAPolicySearch("open-loop", cost=cost, executor="serial")


@pytest.mark.slow
def test_an_executor_passed_in_stays_open_and_a_bad_name_is_refused(system, monkeypatch):
    """executor_for: the caller's executor is the caller's to close (evaluate leaves it open, to run again on the
    same simulator), one opened by name is closed when the run ends, an error included; a name that is no
    executor is refused naming it. Each close is counted on the real SerialExecutor."""
    from lacectl.run.evaluation import evaluate
    from lacectl.run.executors import SerialExecutor, executor_for
    closed = []
    monkeypatch.setattr(SerialExecutor, "close", lambda self: closed.append(self))
    ex = SerialExecutor(system=system)
    first = evaluate("closed-loop", 1, executor=ex)
    again = evaluate("closed-loop", 1, executor=ex)
    assert again.outcomes() == first.outcomes() and closed == []
    with pytest.raises(ZeroDivisionError):
        with executor_for("serial", "pybullet") as named:
            1 / 0
    assert closed == [named]
    with pytest.raises(ConfigError, match="executor = 'threads'"):
        with executor_for("threads", "pybullet"):
            pass
