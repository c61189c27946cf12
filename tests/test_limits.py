"""No hang and no runaway from a value lacectl accepts (issue 31, item 3).

Every numeric scene setting has a range; the physics steps a scene implies are checked when a system is built,
before the engine is asked for anything; demonstrations, condition sets and laces have a size limit, and an
engine's own limit is a ConfigError naming the setting on every backend. Each refusal here comes at once: the
values refused would otherwise hang the run (or, unchecked, run for hours).
"""
import dataclasses
import typing
from pathlib import Path

import pytest
import yaml

import lacectl
from lacectl import ConfigError, SceneConfig
from lacectl.controllers.demonstration import Demonstration
from lacectl.errors import FileFormatError
from lacectl.task import conditions

ROOT = Path(__file__).resolve().parents[1]


def test_every_numeric_setting_has_a_range_with_both_ends():
    for section in dataclasses.fields(SceneConfig):
        if section.name == "backend":
            continue
        cls = typing.get_type_hints(SceneConfig)[section.name]
        for f in dataclasses.fields(cls):
            if typing.get_type_hints(cls)[f.name] is bool or f.metadata.get("choices"):
                continue        # a flag, or one of a list of names
            assert f.metadata.get("lo") is not None and f.metadata.get("hi") is not None, f"{section.name}.{f.name}"


def _scene_files():
    return sorted(ROOT.glob("benchmarks/results/**/scene.yaml"))


def test_every_stored_scene_still_validates():
    assert len(_scene_files()) >= 3
    for path in _scene_files():
        SceneConfig.from_yaml(path)


@pytest.mark.parametrize("data, message", [
    ({"sim": {"timestep": 1e-12}}, "scene.sim.timestep = 1e-12: must be >= 0.0001"),
    ({"sim": {"rest_settle_time": 1e9}}, "scene.sim.rest_settle_time = 1000000000.0: must be <= 60"),
    ({"sim": {"settle_time": 1e9}}, "scene.sim.settle_time = 1000000000.0: must be <= 60"),
    ({"controller": {"move_time_limit": 1e9}}, "scene.controller.move_time_limit = 1000000000.0: must be <= 60"),
    ({"controller": {"update_period": 10.0}}, "scene.controller.update_period = 10.0: must be <= 0.1"),
    ({"lace": {"link_lengths": [0.05] * 100_000}}, "scene.lace.link_lengths: 100000 links per lace; at most 128"),
])
def test_a_setting_that_would_hang_a_run_is_out_of_range(data, message):
    with pytest.raises(ConfigError) as e:
        SceneConfig.from_dict(data)
    assert message in str(e.value)


def test_the_steps_a_scene_implies_are_checked_before_anything_is_built():
    """Each setting within its range, together they make a 60 s move of 600 000 steps at 0.1 ms."""
    scene = SceneConfig.from_dict({"sim": {"timestep": 0.0001}, "controller": {"move_time_limit": 60.0}})
    with pytest.raises(ConfigError, match=r"scene.controller.move_time_limit = 60.0 s at scene.backend.drake."
                                          r"timestep = 0.0001 s: 600000 physics steps, more than the 200000"):
        lacectl.make_system("drake", scene)


@pytest.mark.parametrize("backend", ["mujoco", "drake", "pybullet"])
def test_an_engine_timestep_the_scene_does_not_hold_is_checked_too(backend):
    """backend.<engine>.timestep is the engine's own; 1e-7 s divides the 5 ms update (50 000 steps), and the
    3 s rest settle would be 30 million steps."""
    pytest.importorskip(backend if backend == "mujoco" else "pydrake")
    scene = SceneConfig.from_dict({"backend": {backend: {"timestep": 1e-7}}})
    with pytest.raises(ConfigError, match=rf"scene.sim.rest_settle_time = 3.0 s at scene.backend.{backend}.timestep "
                                          rf"= 1e-07 s: 30000000 physics steps"):
        lacectl.make_system(backend, scene)


def test_hold_refuses_a_run_past_the_step_budget():
    with lacectl.make_system("pybullet", SceneConfig.from_dict({"sim": {"rest_settle_time": 0.0,
                                                                        "settle_time": 0.0}})) as s:
        with pytest.raises(ConfigError, match=r"hold: seconds = 1000000000.0 s at scene.backend.pybullet.timestep = "
                                              r"0.001 s: 1000000000000 physics steps"):
            s.hold(1e9)


# --- engines' own limits, on every backend -------------------------------------------------------------------

def _links(n):
    scene = SceneConfig()
    scene.lace.link_lengths = tuple([0.021] * n)
    return scene


@pytest.mark.parametrize("backend, n, message", [
    ("pybullet", 65, "scene.lace.link_lengths: 65 links per lace; PyBullet's multibody holds at most 64"),
    ("mujoco", 129, "scene.lace.link_lengths: 129 links per lace; at most 128"),
    ("drake", 129, "scene.lace.link_lengths: 129 links per lace; at most 128"),
])
def test_too_many_links_is_refused_before_the_engine_is_asked(backend, n, message):
    with pytest.raises(ConfigError, match=message):
        lacectl.make_system(backend, _links(n))


def test_pybullets_limit_is_bullets_own():
    """A lace of n links is one multibody of 2 (n - 1) links; Bullet silently keeps the first 127 of more."""
    import pybullet as pb
    from lacectl_pybullet.system import PyBulletShoeSystem
    n = PyBulletShoeSystem.max_links_per_lace
    c = pb.connect(pb.DIRECT)
    try:
        for links, kept in ((2 * (n - 1), 2 * (n - 1)), (2 * n, 127)):
            body = pb.createMultiBody(0, -1, -1, [0, 0, 0], [0, 0, 0, 1], linkMasses=[0.01] * links,
                                      linkCollisionShapeIndices=[-1] * links, linkVisualShapeIndices=[-1] * links,
                                      linkPositions=[[0, 0, 0.05]] * links, linkOrientations=[[0, 0, 0, 1]] * links,
                                      linkInertialFramePositions=[[0, 0, 0]] * links,
                                      linkInertialFrameOrientations=[[0, 0, 0, 1]] * links,
                                      linkParentIndices=list(range(links)), linkJointTypes=[pb.JOINT_REVOLUTE] * links,
                                      linkJointAxis=[[1, 0, 0]] * links, physicsClientId=c)
            assert pb.getNumJoints(body, physicsClientId=c) == kept
    finally:
        pb.disconnect(c)


def test_mujocos_limit_is_its_xml_parsers_nesting_depth():
    """MuJoCo's XML parser nests elements at most 500 deep; each lace link is a body inside the one before."""
    mujoco = pytest.importorskip("mujoco")
    from lacectl_mujoco.system import MuJoCoShoeSystem, engine_settings, scene_xml
    n = MuJoCoShoeSystem.max_links_per_lace
    for links, ok in ((n, True), (n + 1, False)):
        scene = SceneConfig()
        scene.lace.link_lengths = tuple([0.021] * links)      # past the scene's own limit: scene_xml does not check
        try:
            mujoco.MjSpec.from_string(scene_xml(scene, engine_settings(scene)))
            parsed = True
        except ValueError as e:
            assert "nesting is too deep" in str(e)
            parsed = False
        assert parsed is ok, links


# --- sizes of demonstrations and condition sets ------------------------------------------------------------

def test_a_demonstration_of_too_many_moves_names_the_file(tmp_path):
    move = {"name": "up", "stage": 1, "left": [0.0, 0.0, 0.01, 0.0], "right": [0.0, 0.0, 0.01, 0.0]}
    path = tmp_path / "long.yaml"
    path.write_text(yaml.safe_dump({"name": "long", "kind": "open-loop", "moves": [move] * 1001}))
    with pytest.raises(ConfigError, match=r"demonstration .*long.yaml: 1001 moves; at most 1000"):
        Demonstration.load(str(path))


@pytest.mark.parametrize("spec", ["sample:100001:1", "sample:10000000000:1"])
def test_a_sampled_set_too_large_is_refused_before_it_is_drawn(spec):
    with pytest.raises(ConfigError, match=r"conditions = 'sample:\d+:1': .* at most 100000 conditions"):
        conditions.resolve_conditions(spec)


def test_sample_conditions_refuses_too_many():
    with pytest.raises(ConfigError, match=r"n = 10000000000: at most 100000 conditions"):
        conditions.sample_conditions(10 ** 10, 1)


def test_a_condition_file_past_the_limit_names_the_file(tmp_path, monkeypatch):
    """The limit is MAX_CONDITIONS (10^5: a file that size takes a while to write); lowered here to 3."""
    monkeypatch.setattr(conditions, "MAX_CONDITIONS", 3)
    path = conditions.write_condition_set(tmp_path / "four.yaml", "four", 1, n=3)
    data = yaml.safe_load(path.read_text())
    data["conditions"].append(data["conditions"][0])
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(FileFormatError, match=r"condition set .*four.yaml: 4 conditions; at most 3"):
        conditions.load_condition_set(str(path))
