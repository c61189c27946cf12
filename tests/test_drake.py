"""What is particular to the Drake backend (the shared behaviour is in tests/conformance/)."""
import numpy as np
import pytest

pytest.importorskip("pydrake", reason="the Drake backend needs the extra lacectl[drake]")

import lacectl  # noqa: E402
from lacectl import ConfigError, SceneConfig  # noqa: E402


@pytest.fixture(scope="module")
def system():
    s = lacectl.make_system("drake")
    yield s
    s.close()


def test_the_plant_is_built_from_the_scene():
    scene = SceneConfig()
    scene.lace.link_lengths = tuple([0.05] * 30)
    scene.sim.rest_settle_time, scene.sim.settle_time = 0.0, 0.0
    scene.backend = {"drake": {"timestep": 0.0005, "penetration_allowance": 0.0001}}
    with lacectl.make_system("drake", scene) as s:
        plant = s.plant
        assert plant.time_step() == 0.0005 and s.info.timestep == 0.0005
        assert plant.get_discrete_contact_approximation().name == "kLagged"
        # per lace: the anchor's locked floating joint (7 q) and two revolutes per later link;
        # per gripper: a floating body (7 q) and two fingers
        assert plant.num_positions() == 2 * (7 + 2 * 29) + 2 * (7 + 2)
        assert all(j.is_locked(s.plant_context) for j in s._anchor_joints)
        assert s.lace_links("left")[0].shape == (30, 3)
        assert s.info.extras["penetration_allowance"] == 0.0001
        limits = s._lace_joints[0][0]
        assert limits.position_lower_limits()[0] == -1.0 and limits.position_upper_limits()[0] == 1.0


@pytest.mark.slow
def test_neighbouring_links_never_collide_but_others_do(system):
    inspector = system.scene_graph.model_inspector()
    left, right = system._lace_geoms
    assert inspector.CollisionFiltered(left[3], left[4]) and inspector.CollisionFiltered(left[0], left[1])
    assert not inspector.CollisionFiltered(left[3], left[5])
    assert not inspector.CollisionFiltered(left[6], right[6])        # lace against lace
    fingers = system._gripper_geoms[0]
    assert inspector.CollisionFiltered(fingers[1], fingers[3])       # a gripper's two fingers
    assert not inspector.CollisionFiltered(fingers[1], left[8])


def test_laces_touching_the_shoe_with_the_anchors_locked_run():
    """The shoe sits on a welded body, not the world body: Drake 1.51 crashes (SIGSEGV) on a contact with world
    geometry once a joint is locked. A 0.14 m shoe has both hanging laces lying against it from the start."""
    scene = SceneConfig.from_dict({"shoe": {"radius": 0.14}, "sim": {"rest_settle_time": 0.0, "settle_time": 0.0}})
    with lacectl.make_system("drake", scene) as s:
        inspector = s.scene_graph.model_inspector()
        query = s.scene_graph.get_query_output_port().Eval(s.sg_context)
        touching = {inspector.GetName(p.id_A) for p in query.ComputePointPairPenetration()}
        assert touching == {"shoe"}
        assert not s.hold(0.2).diverged
        assert s.contacts() > 0 and not s.gripper_lace_contacts().any()      # lace on shoe, nothing else
        assert s.lace_defect() == "" and 0 < s.penetration() < s.scene.lace.radius
        np.testing.assert_allclose(s.point_on_lace("left", 0.0).position, [0, -0.06, 0.6], atol=1e-12)


@pytest.mark.parametrize("settings, message", [
    ({"solver": "x"}, r"scene.backend.drake: 'solver' is unknown; known: \['discrete_contact_approximation', "),
    ({"timestep": 0.02}, r"scene.backend.drake.timestep = 0.02: must be <= 0.01"),
    ({"timestep": 0.003}, "whole number of timesteps"),
    ({"discrete_contact_approximation": "pgs"}, "scene.backend.drake.discrete_contact_approximation = 'pgs': "
                                                "expected one of 'sap', 'tamsi', 'similar', 'lagged'"),
    ({"penetration_allowance": -1}, "scene.backend.drake.penetration_allowance = -1: must be > 0"),
    ({"sap_near_rigid_threshold": -0.5}, "scene.backend.drake.sap_near_rigid_threshold = -0.5: must be >= 0"),
    ({"stiction_tolerance": "low"}, "scene.backend.drake.stiction_tolerance = 'low': expected a number"),
    ({"finger_kd": 0}, "scene.backend.drake.finger_kd = 0: must be > 0"),
    ("fast", "scene.backend.drake = 'fast': expected a mapping"),
])
def test_bad_engine_settings_are_named(settings, message):
    with pytest.raises(ConfigError, match=message):
        lacectl.make_system("drake", SceneConfig(backend={"drake": settings}))


def test_the_settings_and_their_defaults_are_declared_in_one_dataclass():
    """DrakeSettings holds every setting and its default (those of ENGINE_DEFAULTS before the dataclass); a null
    timestep, or none given, is the scene's sim.timestep."""
    import dataclasses
    from lacectl_drake.system import DrakeSettings, engine_settings
    assert dataclasses.asdict(DrakeSettings()) == {
        "timestep": None, "discrete_contact_approximation": "lagged", "penetration_allowance": 0.001,
        "stiction_tolerance": 0.001, "sap_near_rigid_threshold": 1.0, "finger_kp": 4000.0, "finger_kd": 5.0}
    scene = SceneConfig.from_dict({"sim": {"timestep": 0.0005}, "backend": {"drake": {"finger_kd": 4}}})
    assert engine_settings(scene) == DrakeSettings(timestep=0.0005, finger_kd=4)


def test_an_explicit_pid_past_its_damping_limit_is_refused():
    scene = SceneConfig()
    scene.controller.kd_rot = 10.0
    with pytest.raises(ConfigError, match=r"kd_rot = 10.0: Drake applies the gripper PID explicitly, and kd_rot \* "
                                          r"backend.drake.timestep / 0.00133 kg m\^2 = 7.53 must stay below 2"):
        lacectl.make_system("drake", scene)
