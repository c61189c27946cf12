"""Files people share are data, never code: a hostile file of every kind lacectl reads is refused
with a clear error, and nothing in it runs or allocates what it declares.

Each pickle payload writes a marker file when unpickled; each test first shows that the unsafe
loader would run it (so the file really is hostile and the test can fail), then that lacectl's
loader refuses it and the marker was not created.
"""
import io
import os
import pickle
import tracemalloc
import zipfile

import numpy as np
import pytest
import torch
import yaml

from lacectl.errors import CheckpointError, DatasetError, FileFormatError, LacectlError


class Payload:
    """Unpickling this runs os.system('touch MARKER')."""

    def __init__(self, marker):
        self.marker = str(marker)

    def __reduce__(self):
        return os.system, (f"touch {self.marker}",)


@pytest.fixture
def marker(tmp_path):
    return tmp_path / "MARKER"


def _hostile(unsafe_load, marker):
    """The unsafe loader runs the payload (the control): the marker appears; it is removed again."""
    assert not marker.exists()
    try:
        unsafe_load()
    except Exception:
        pass
    assert marker.exists(), "the hostile file does not run its payload: the test proves nothing"
    marker.unlink()


def _refused(load, marker, error=LacectlError, match=""):
    with pytest.raises(error, match=match):
        load()
    assert not marker.exists(), "the payload ran"


# --- model files and training checkpoints (torch) ---------------------------------------------------------

def _model_file(path, marker):
    from lacectl.ais.model import AISModel, ModelConfig
    m = AISModel(ModelConfig(obs_dim=3, act_dim=2, horizon=2, latent=2, hidden=[4]))
    torch.save({**m.checkpoint(), "train_config": Payload(marker), "dataset": {}, "split": {}}, path)
    return path


def test_a_model_file_that_would_run_code(tmp_path, marker):
    from lacectl.ais.model import AISModel
    from lacectl.ais.training import load_trained
    path = _model_file(tmp_path / "best.pt", marker)
    _hostile(lambda: torch.load(path, weights_only=False), marker)
    msg = r"best.pt: saved in a format that loads only by running Python code from the file \(.*system"
    _refused(lambda: AISModel.load(path), marker, FileFormatError, msg)
    _refused(lambda: load_trained(tmp_path), marker, FileFormatError, "python -m lacectl.ais.convert")


def test_the_mpc_reads_models_with_the_same_loader(tmp_path, marker):
    from lacectl.controllers.mpc import AISMPC
    _model_file(tmp_path / "best.pt", marker)
    _refused(lambda: AISMPC.from_checkpoint(tmp_path, demonstration="pybullet-open-loop"), marker, FileFormatError,
             "loads only by running Python code")


def test_a_training_checkpoint_that_would_run_code(tmp_path, marker):
    from lacectl.ais.model import ModelConfig
    from lacectl.ais.training import TrainConfig, Trainer
    from test_errors import _tiny_dataset
    torch.save({"fingerprint": Payload(marker)}, tmp_path / "last.pt")
    _hostile(lambda: torch.load(tmp_path / "last.pt", weights_only=False), marker)
    trainer = Trainer(_tiny_dataset(E=20), tmp_path, TrainConfig(epochs=1),
                      ModelConfig(obs_dim=3, act_dim=2, horizon=2, latent=2, hidden=[4]))
    _refused(lambda: trainer.fit(resume=True, progress=None), marker, CheckpointError,
             r"training checkpoint .*last.pt: saved in a format that loads only by running Python code")


def test_an_old_format_model_converts_once_asked_and_then_loads_safely(tmp_path):
    """A checkpoint with numpy values (what only the unsafe loader reads) is refused with the command;
    the command rewrites it as tensors and plain numbers, bit for bit, and the result loads."""
    from lacectl.ais import convert
    from lacectl.ais.model import AISModel, ModelConfig
    m = AISModel(ModelConfig(obs_dim=3, act_dim=2, horizon=2, latent=2, hidden=[4]))
    sd = {k: v.numpy() for k, v in m.state_dict().items()}          # numpy arrays: the old, pickled kind
    old = {"config": m.checkpoint()["config"], "state_dict": sd, "val_loss": np.float64(0.25)}
    torch.save(old, tmp_path / "old.pt")
    with pytest.raises(FileFormatError, match=rf"python -m lacectl.ais.convert {tmp_path / 'old.pt'} NEW.pt"):
        AISModel.load(tmp_path / "old.pt")
    assert convert.main([str(tmp_path / "old.pt"), str(tmp_path / "new.pt")]) == 0
    new = AISModel.load(tmp_path / "new.pt")
    for k, v in m.state_dict().items():
        assert torch.equal(new.state_dict()[k], v), k
    from lacectl.files import read_model
    assert type(read_model(tmp_path / "new.pt")["val_loss"]) is float


def test_convert_refuses_an_object_it_cannot_make_plain(tmp_path, capsys):
    from lacectl.ais import convert
    torch.save({"config": {}, "thing": {1, 2}}, tmp_path / "old.pt")
    assert convert.main([str(tmp_path / "old.pt"), str(tmp_path / "new.pt")]) == 2
    assert "['thing']: a builtins.set" in capsys.readouterr().err and not (tmp_path / "new.pt").exists()


def test_the_shipped_models_load_with_the_weights_only_loader():
    from pathlib import Path

    from lacectl.ais.model import AISModel
    models = sorted((Path(__file__).resolve().parents[1] / "benchmarks/results/ais/models").glob("*/best.pt"))
    assert len(models) == 5
    for p in models:
        torch.load(p, map_location="cpu", weights_only=True)
        AISModel.load(p)


# --- .npz files: datasets, costs, search checkpoints -----------------------------------------------------

def _object_npz(path, marker, **plain):
    """An .npz whose member 'meta' is an object array that unpickles the payload."""
    np.savez(path, meta=np.array([Payload(marker)], dtype=object), **plain)
    return path


def _huge_npz(path, member="y", compressed=False):
    """An .npz whose member declares 10**12 float64s (8 TB) in a header followed by 64 bytes."""
    buf = io.BytesIO()
    np.lib.format.write_array_header_1_0(buf, {"descr": "<f8", "fortran_order": False, "shape": (10 ** 12,)})
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED if compressed else zipfile.ZIP_STORED) as z:
        z.writestr(f"{member}.npy", buf.getvalue() + bytes(64))
    return path


def _small_allocation(load, error, match):
    """`load` fails with `error` having allocated next to nothing (not the 8 TB the header declares)."""
    tracemalloc.start()
    try:
        with pytest.raises(error, match=match):
            load()
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 20 * 2 ** 20, f"{peak} bytes allocated"


def test_a_dataset_with_an_object_array(tmp_path, marker):
    from lacectl.ais.dataset import AISDataset
    path = _object_npz(tmp_path / "data.npz", marker, y=np.zeros(3))
    _hostile(lambda: np.load(path, allow_pickle=True)["meta"], marker)
    _refused(lambda: AISDataset.load(path), marker, DatasetError,
             r"dataset .*data.npz: member 'meta' holds Python objects \(dtype object\)")


@pytest.mark.parametrize("compressed", [False, True])
def test_a_dataset_declaring_a_huge_array(tmp_path, compressed):
    from lacectl.ais.dataset import AISDataset
    path = _huge_npz(tmp_path / "data.npz", compressed=compressed)
    _small_allocation(lambda: AISDataset.load(path), DatasetError,
                      r"data.npz: member 'y' declares shape \(1000000000000,\) of float64 \(8000000000000 bytes\), "
                      r"but holds 64 bytes")


def test_a_zip_member_claiming_more_than_deflate_can_hold(tmp_path):
    """A member whose directory entry claims 10 GB uncompressed from a few bytes (a zip bomb's claim)."""
    from lacectl.task.cost import DemonstrationCost
    path = tmp_path / "cost.npz"
    np.savez_compressed(path, references=np.zeros((1, 2, 3)), meta=np.array("{}"))
    raw = bytearray(path.read_bytes())
    with zipfile.ZipFile(path) as z:
        info = z.getinfo("references.npy")
    # the central directory's uncompressed size of the first member, at offset 24 of its entry
    cd = raw.index(b"PK\x01\x02")
    raw[cd + 24: cd + 28] = (10 ** 10 % 2 ** 32 | 2 ** 31).to_bytes(4, "little")
    path.write_bytes(bytes(raw))
    _small_allocation(lambda: DemonstrationCost.load(path), FileFormatError,
                      rf"member 'references' declares \d+ bytes from {info.compress_size} stored")


def test_a_cost_with_an_object_array_or_a_huge_array(tmp_path, marker):
    from lacectl.task.cost import DemonstrationCost
    path = _object_npz(tmp_path / "cost.npz", marker, references=np.zeros((1, 2, 3)))
    _hostile(lambda: np.load(path, allow_pickle=True)["meta"], marker)
    _refused(lambda: DemonstrationCost.load(path), marker, FileFormatError,
             r"cost .*cost.npz: member 'meta' holds Python objects")
    _small_allocation(lambda: DemonstrationCost.load(_huge_npz(tmp_path / "huge.npz", "references")),
                      FileFormatError, r"member 'references' declares shape \(1000000000000,\)")


def _search(out):
    from lacectl.search import CMASearch, SearchConfig
    return CMASearch(np.zeros(3), -np.ones(3), np.ones(3), lambda g, X: (np.sum(X ** 2, axis=1), {}),
                     SearchConfig(popsize=4, generations=2, seed=1), out)


def test_an_old_pickle_search_checkpoint_is_never_loaded(tmp_path, marker):
    path = tmp_path / "checkpoint.pkl"
    path.write_bytes(pickle.dumps({"format": "lacectl-cma-checkpoint-1", "es": Payload(marker)}))
    _hostile(lambda: pickle.loads(path.read_bytes()), marker)
    _refused(lambda: _search(tmp_path).run(resume=True, progress=None), marker, CheckpointError,
             r"checkpoint.pkl: a search checkpoint in the old pickle format, which lacectl no longer loads")
    _refused(lambda: _search(tmp_path).run(progress=None), marker, CheckpointError, "old pickle format")


def test_a_hostile_search_checkpoint_npz(tmp_path, marker):
    _search(tmp_path).run(progress=None)
    path = tmp_path / "checkpoint.npz"
    path.write_bytes(pickle.dumps(Payload(marker)))                       # a pickle under the new name
    _refused(lambda: _search(tmp_path).run(resume=True, progress=None), marker, CheckpointError,
             r"search checkpoint .*checkpoint.npz: unreadable, not an .npz archive")
    _object_npz(path, marker, X=np.zeros((0, 4, 3)))                      # an object member
    _refused(lambda: _search(tmp_path).run(resume=True, progress=None), marker, CheckpointError,
             r"checkpoint.npz: member 'meta' holds Python objects")
    _huge_npz(path, "X")
    _small_allocation(lambda: _search(tmp_path).run(resume=True, progress=None), CheckpointError,
                      r"checkpoint.npz: member 'X' declares shape \(1000000000000,\)")


def test_the_search_checkpoint_is_plain_arrays(tmp_path):
    _search(tmp_path).run(progress=None)
    with np.load(tmp_path / "checkpoint.npz", allow_pickle=False) as f:     # would raise on any object array
        assert {k: f[k].dtype.kind for k in f.files} == {
            "meta": "U", "X": "f", "f": "f", "best_x": "f", "rng_key": "u", "rng_pos": "i", "rng_has_gauss": "i",
            "rng_gauss": "f"}
        assert f["X"].shape == (2, 4, 3) and f["rng_key"].shape == (6, 624)


# --- YAML files: demonstrations, condition sets, scenes ----------------------------------------------------

def _yaml_payload(marker):
    return f'!!python/object/apply:os.system ["touch {marker}"]'


def test_a_demonstration_with_a_python_tag(tmp_path, marker):
    from lacectl.controllers.demonstration import Demonstration
    path = tmp_path / "demo.yaml"
    path.write_text(f"name: evil\nkind: open-loop\nmoves: {_yaml_payload(marker)}\n")
    _hostile(lambda: yaml.unsafe_load(path.read_text()), marker)
    _refused(lambda: Demonstration.load(str(path)), marker, FileFormatError,
             r"demonstration .*demo.yaml: could not determine a constructor for the tag "
             r"'tag:yaml.org,2002:python/object/apply:os.system'")


def test_a_condition_set_with_a_python_tag(tmp_path, marker):
    from lacectl.task.conditions import load_condition_set
    path = tmp_path / "set.yaml"
    path.write_text(f"name: evil\nconditions: {_yaml_payload(marker)}\n")
    _hostile(lambda: yaml.unsafe_load(path.read_text()), marker)
    _refused(lambda: load_condition_set(str(path)), marker, FileFormatError,
             r"condition set .*set.yaml: could not determine a constructor .*a tag that builds a Python object is "
             r"refused")


def test_a_scene_with_a_python_tag(tmp_path, marker):
    from lacectl import SceneConfig
    path = tmp_path / "scene.yaml"
    path.write_text(f"backend:\n  pybullet: {_yaml_payload(marker)}\n")
    _hostile(lambda: yaml.unsafe_load(path.read_text()), marker)
    _refused(lambda: SceneConfig.from_yaml(path), marker, FileFormatError,
             r"scene .*scene.yaml: could not determine a constructor for the tag")


@pytest.mark.slow
def test_yaml_aliases_that_expand_to_billions_of_values(tmp_path):
    """A 'billion laughs': nine levels of ten aliases each, a few hundred bytes that expand to 10**9 values."""
    from lacectl.task.conditions import load_condition_set
    lines = ["name: laughs", "a0: &a0 [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]"]
    lines += [f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * 10)}]" for i in range(1, 9)]
    lines.append("conditions: *a8")
    (tmp_path / "laughs.yaml").write_text("\n".join(lines) + "\n")
    _small_allocation(lambda: load_condition_set(str(tmp_path / "laughs.yaml")), FileFormatError,
                      r"laughs.yaml: expands to more than 1000000 values through its YAML aliases")


def test_a_binary_file_where_yaml_is_expected(tmp_path):
    from lacectl.controllers.demonstration import Demonstration
    (tmp_path / "demo.yaml").write_bytes(b"\x89PNG\r\n\x1a\n" + bytes(100))
    with pytest.raises(FileFormatError, match=r"demo.yaml: a binary file, not UTF-8 text \(byte 0x89 at offset 0\)"):
        Demonstration.load(str(tmp_path / "demo.yaml"))


def test_yaml_is_read_with_libyaml_where_installed_and_reads_as_the_python_loader_does():
    """read_yaml's loader is libyaml's (C) where PyYAML has it; every shipped and stored YAML file reads the same
    with it as with the pure-Python loader (with lacectl's one addition: 5e-4 is a number)."""
    from pathlib import Path

    from lacectl import files
    assert issubclass(files.YamlLoader, yaml.CSafeLoader if yaml.__with_libyaml__ else yaml.SafeLoader)
    root = Path(__file__).resolve().parents[1]
    paths = sorted(root.glob("lacectl/data/**/*.yaml")) + sorted(root.glob("benchmarks/results/**/*.yaml"))
    assert len(paths) >= 20
    for path in paths:
        text = path.read_text()
        assert files.read_yaml(path, "file") == yaml.load(text, Loader=files.PyYamlLoader), path


@pytest.mark.slow
@pytest.mark.parametrize("text, message", [
    ("a: *nope\n", "found undefined alias 'nope'"),
    ("name: cut\nconditions:\n  - [[0.01, 0.0,", "at line 3, column 17: while parsing a flow node: expected the node"),
    ("a: " + "[" * 2000 + "]" * 2000 + "\n", "YAML nested too deeply"),
], ids=["alias", "truncated", "nested"])
def test_a_malformed_yaml_file_gets_pyyamls_own_message(tmp_path, text, message):
    """libyaml's messages are terser (no alias name, a truncated file's end a line late, nesting as a scanner
    error): a malformed file is read again by PyYAML's loader, and the message is the one lacectl always gave."""
    from lacectl.files import read_yaml
    (tmp_path / "bad.yaml").write_text(text)
    with pytest.raises(FileFormatError) as e:
        read_yaml(tmp_path / "bad.yaml", "file")
    assert message in str(e.value)
