import math

import numpy as np
import pytest

from lacectl import ConfigError, SceneConfig


def test_defaults_follow_the_original():
    s = SceneConfig()
    assert len(s.lace.link_lengths) == 19
    assert s.lace.length == pytest.approx(1.30)
    assert s.lace.radius == 0.01 and s.lace.link_mass == 0.02 and s.lace.joint_damping == 0.001
    assert s.shoe.radius == 0.09 and s.shoe.center[2] + s.shoe.radius == pytest.approx(0.59)


def test_yaml_round_trip(tmp_path):
    s = SceneConfig()
    s.lace.link_lengths = (0.05,) * 30
    s.sim.solver_iterations = 20
    s.backend = {"pybullet": {"enableConeFriction": 1}}
    path = tmp_path / "scene.yaml"
    s.to_yaml(path)
    back = SceneConfig.from_yaml(path)
    assert back == s
    assert back.to_yaml() == s.to_yaml()


@pytest.mark.parametrize("data, message", [
    ({"lace": {"radius": -0.01}}, "scene.lace.radius = -0.01: must be > 0"),
    ({"lace": {"link_lengths": [0.05, 0.0]}}, "scene.lace.link_lengths[1] = 0.0: must be > 0"),
    ({"lace": {"link_lengths": [0.05, 0.019]}},
     "scene.lace.link_lengths[1] = 0.019: must exceed the lace's diameter 0.02"),
    ({"lace": {"joint_limit": 4.0}}, "scene.lace.joint_limit = 4.0: must be <= 3.14"),
    ({"shoe": {"center": [0, 0]}}, "scene.shoe.center = [0, 0]: expected 3 numbers, got 2"),
    ({"sim": {"timestep": math.nan}}, "scene.sim.timestep = nan: must be finite"),
    ({"sim": {"solver_iterations": 2.5}}, "scene.sim.solver_iterations = 2.5: expected an integer"),
    ({"sim": {"max_joint_excess": 0}}, "scene.sim.max_joint_excess = 0: must be > 0"),
    ({"controller": {"kp": "high"}}, "scene.controller.kp = 'high': expected a number"),
    ({"sim": {"timestep": [0.001]}}, "scene.sim.timestep = [0.001]: expected a number"),    # as written, not (0.001,)
    ({"controller": {"gravity_compensation": 1}}, "expected true or false"),
    ({"lace": {"radiu": 0.01}}, "scene.lace: 'radiu' is unknown; known: ['anchor_y', 'anchor_z', "),
    ({"lace": 0.01}, "scene.lace = 0.01: expected a mapping"),
    ({"shoe": {"center": "middle"}}, "scene.shoe.center = 'middle': expected a list of 3 numbers"),
    ({"laces": {}}, "scene: unknown section 'laces'"),
    ({"gripper": {"start_width": 0.2}}, "scene.gripper.start_width = 0.2: must be <= max_width"),
])
def test_invalid_values_are_named(data, message):
    with pytest.raises(ConfigError) as e:
        SceneConfig.from_dict(data)
    assert message in str(e.value)


def test_malformed_yaml_is_a_file_format_error(tmp_path):
    from lacectl.errors import FileFormatError
    path = tmp_path / "bad.yaml"
    path.write_text("lace: {radius: [0.01\n")
    with pytest.raises(FileFormatError, match="bad.yaml: malformed YAML at line 2"):
        SceneConfig.from_yaml(path)


def test_numbers_written_with_an_exponent_are_numbers(tmp_path):
    """YAML 1.1 (PyYAML's) reads 5e-4 and 1.0e4 as strings; lacectl reads them as the numbers they are."""
    path = tmp_path / "scene.yaml"
    path.write_text("sim: {timestep: 5e-4}\ncontroller: {kp: 1.0e4, update_period: 5E-3, kd: +2e2}\n")
    s = SceneConfig.from_yaml(path)
    assert s.sim.timestep == 0.0005 and s.controller.kp == 10000.0 and s.controller.update_period == 0.005
    assert s.controller.kd == 200.0


def test_a_string_that_reads_like_an_exponent_stays_a_string(tmp_path):
    """Quoted in a file, or written by lacectl, a string such as '1e3' comes back a string."""
    from lacectl.controllers.demonstration import Demonstration
    from lacectl.controllers.policies import OpenLoopPolicy
    demo = Demonstration("1e3", OpenLoopPolicy(np.zeros((1, 2, 4)), ["2e5"]), [1], description="5e-4")
    demo.save(tmp_path / "demo.yaml")
    back = Demonstration.load(str(tmp_path / "demo.yaml"))
    assert back.name == "1e3" and back.full_policy.move_names == ["2e5"] and back.description == "5e-4"
    path = tmp_path / "scene.yaml"
    path.write_text("backend: {drake: {discrete_contact_approximation: '1e3'}}\n")
    assert SceneConfig.from_yaml(path).backend["drake"]["discrete_contact_approximation"] == "1e3"


def test_a_lace_too_short_for_its_keypoints_names_the_fields(tmp_path):
    path = tmp_path / "short.yaml"
    path.write_text("lace: {link_lengths: [0.021, 0.021, 0.021, 0.021, 0.021, 0.021, 0.021, 0.021, 0.021, 0.021]}\n")
    with pytest.raises(ConfigError) as e:
        SceneConfig.from_yaml(path)
    assert (f"scene {path}: scene.lace.link_lengths: two laces of 0.210 m and the connector's 0.120 m "
            f"(2 x scene.lace.anchor_y) are 0.540 m, shorter than the 2.700 m the 55 keypoints span") in str(e.value)


def test_one_reader_takes_any_settings_dataclass_with_range_metadata():
    """read_fields (the scene's sections and every backend's engine settings): unknown keys and bad values are
    refused naming the key and the value; a list is a tuple field's value; `float | None` takes None."""
    from dataclasses import dataclass
    from lacectl.sim.scene import backend_settings, choice, number, numbers, read_fields

    @dataclass(frozen=True)
    class Settings:
        step: float | None = number(0.005, 0, 0.01, lo_open=True)
        passes: int = number(1, 1, 10)
        mode: str = choice("fast", ("fast", "exact"))
        gains: tuple = numbers((1.0, 2.0), 2, 0, 100.0)

    assert read_fields(Settings, {"gains": [3, 4], "step": None}, "x") == Settings(step=None, gains=(3, 4))
    for data, message in [({"stepp": 0.001}, "x: 'stepp' is unknown; known: ['gains', 'mode', 'passes', 'step']"),
                          ({"step": 0.02}, "x.step = 0.02: must be <= 0.01"),
                          ({"passes": 1.5}, "x.passes = 1.5: expected an integer"),
                          ({"mode": "slow"}, "x.mode = 'slow': expected one of 'fast', 'exact'"),
                          ({"mode": 1}, "x.mode = 1: expected a string"),
                          ({"gains": [1, 200]}, "x.gains[1] = 200: must be <= 100.0"),
                          ({"gains": "high"}, "x.gains = 'high': expected a list of 2 numbers")]:
        with pytest.raises(ConfigError) as e:
            read_fields(Settings, data, "x")
        assert str(e.value) == message
    scene = SceneConfig(backend={"myengine": {"passes": 20}})
    with pytest.raises(ConfigError, match=r"^scene.backend.myengine.passes = 20: must be <= 10$"):
        backend_settings(scene, "myengine", Settings)
    assert backend_settings(scene, "otherengine", Settings) == Settings()


def _backend_settings_classes():
    from lacectl_pybullet.system import PyBulletSettings
    out = [PyBulletSettings]
    for module, name in (("lacectl_mujoco.system", "MuJoCoSettings"), ("lacectl_drake.system", "DrakeSettings")):
        try:
            out.append(getattr(__import__(module, fromlist=[name]), name))
        except ImportError:       # the engine's extra is not installed
            pass
    return out


@pytest.mark.parametrize("settings", _backend_settings_classes(), ids=lambda c: c.__name__)
def test_every_backend_setting_has_both_ends_or_its_choices(settings):
    """As every scene field: no engine setting the reader accepts is unbounded (issue 31)."""
    import dataclasses
    for f in dataclasses.fields(settings):
        meta = f.metadata
        assert meta.get("choices") or (meta.get("lo") is not None and meta.get("hi") is not None), f.name
