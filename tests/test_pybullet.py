"""What is particular to the PyBullet backend (the shared behaviour is in tests/conformance/)."""
import numpy as np
import pytest

import lacectl
from lacectl import Move, SceneConfig
from lacectl.sim.lace_geometry import joint_angles


@pytest.mark.parametrize("field, value, timestep, message", [
    ("kd", 5000.0, 0.001, r"scene.controller.kd = 5000.0: .* kd \* backend.pybullet.timestep / 1.1 kg = 4.55 must "
                          r"stay below 2"),
    # the original's rotational damping, and the default one at 2.5 ms
    ("kd_rot", 10.0, 0.001, r"scene.controller.kd_rot = 10.0: .* = 14.4 must stay below 2"),
    ("kd_rot", 1.0, 0.0025, r"scene.controller.kd_rot = 1.0: .* = 3.61 must stay below 2; .* \(at most 0.00125 s, "
                            r"4 steps a control update\)"),
])
def test_explicit_damping_past_its_stability_limit_is_a_config_error(field, value, timestep, message):
    scene = SceneConfig(backend={"pybullet": {"timestep": timestep}})
    setattr(scene.controller, field, value)
    with pytest.raises(lacectl.ConfigError, match=message):
        lacectl.make_system("pybullet", scene)


@pytest.mark.slow
def test_damping_just_inside_its_limit_runs_a_move():
    scene = SceneConfig(backend={"pybullet": {"timestep": 0.00125}})  # kd_rot dt / I = 1.81: inside, and it settles
    with lacectl.make_system("pybullet", scene) as s:
        res = s.move(Move.from_arms([0, 0, 0.05, 0], [0, 0, 0.05, 0]))
    assert res.settled and not res.diverged


@pytest.mark.slow
def test_engine_extras_reach_bullet():
    scene = SceneConfig(backend={"pybullet": {"contactBreakingThreshold": 0.02}})
    with lacectl.make_system("pybullet", scene) as s:
        params = s.client.getPhysicsEngineParameters()
        assert s.dt == scene.sim.timestep == params["fixedTimeStep"] == 0.001
        assert params["numSolverIterations"] == scene.sim.solver_iterations == 50
        assert params["numNonContactInnerIterations"] == 1          # Bullet's own


@pytest.mark.slow
def test_pybullets_own_step_and_iterations_win_over_the_scenes():
    """backend.pybullet.timestep / numSolverIterations, where given, are PyBullet's step and iterations (the scene's
    sim values stay Drake's and MuJoCo's); None, the default, is the scene's sim.timestep and sim.solver_iterations."""
    scene = SceneConfig(backend={"pybullet": {"timestep": 0.00125, "numSolverIterations": 20}})
    scene.sim.timestep, scene.sim.solver_iterations = 0.0005, 30
    with lacectl.make_system("pybullet", scene) as s:
        params = s.client.getPhysicsEngineParameters()
        assert s.dt == 0.00125 and params["fixedTimeStep"] == 0.00125 and params["numSolverIterations"] == 20
        assert s.info.timestep == 0.00125
    scene.backend = {}
    with lacectl.make_system("pybullet", scene) as s:
        params = s.client.getPhysicsEngineParameters()
        assert s.dt == 0.0005 and params["fixedTimeStep"] == 0.0005 and params["numSolverIterations"] == 30


@pytest.mark.slow
def test_the_settings_and_their_defaults_are_declared_in_one_dataclass():
    """PyBulletSettings: Bullet's own default (None, not passed) for all but the 5 mm contact-breaking threshold,
    the step and the iterations the scene's; a whole number given as 4.0 reaches Bullet as the int it takes."""
    from lacectl_pybullet.system import PyBulletSettings
    assert PyBulletSettings().parameters() == {"contactBreakingThreshold": 0.005}
    defaults = {"fixedTimeStep": 0.001, "numSolverIterations": 50, "contactBreakingThreshold": 0.005}
    scene = SceneConfig(backend={"pybullet": {"numNonContactInnerIterations": 4.0, "contactERP": 0.3}})
    with lacectl.make_system("pybullet", scene) as s:
        assert s.engine.parameters() == {**defaults, "contactERP": 0.3, "numNonContactInnerIterations": 4}
        assert s.client.getPhysicsEngineParameters()["numNonContactInnerIterations"] == 4
        assert s.info.extras == s.engine.parameters()


@pytest.mark.parametrize("settings, message", [
    # sub-steps (the base class would not know of them) and Bullet's name for the step: not settings
    ({"numSubSteps": 2}, r"scene.backend.pybullet: 'numSubSteps' is unknown; known: \['allowedCcdPenetration', "),
    ({"fixedTimeStep": 0.002}, "scene.backend.pybullet: 'fixedTimeStep' is unknown"),
    ({"contactERP": 2}, "scene.backend.pybullet.contactERP = 2: must be <= 1.0"),
    ({"enableConeFriction": 2}, "scene.backend.pybullet.enableConeFriction = 2: expected one of 0, 1"),
    ({"numNonContactInnerIterations": 2.5}, "scene.backend.pybullet.numNonContactInnerIterations = 2.5: expected an "
                                            "integer"),
    ({"contactBreakingThreshold": 0}, "scene.backend.pybullet.contactBreakingThreshold = 0: must be > 0"),
    ([1], r"scene.backend.pybullet = \[1\]: expected a mapping"),
])
def test_bad_engine_settings_are_refused_before_a_client_is_built(settings, message):
    with pytest.raises(lacectl.ConfigError, match=message):
        lacectl.make_system("pybullet", SceneConfig(backend={"pybullet": settings}))


def test_a_lace_longer_than_a_bullet_multibody_is_a_config_error():
    scene = SceneConfig()
    scene.lace.link_lengths = tuple([0.021] * 65)
    with pytest.raises(lacectl.ConfigError, match="65 links per lace; PyBullet's multibody holds at most 64"):
        lacectl.make_system("pybullet", scene)


def test_a_timestep_that_does_not_divide_the_control_update_is_a_config_error():
    scene = SceneConfig(backend={"pybullet": {"timestep": 0.002}})  # 5 ms updates as 4 ms: setpoints 20 % slow
    with pytest.raises(lacectl.ConfigError, match="scene.backend.pybullet.timestep = 0.002: controller.update_period "
                                                  "0.005"):
        lacectl.make_system("pybullet", scene)
    scene = SceneConfig(backend={"pybullet": {"timestep": None}})
    scene.sim.timestep = 0.002
    with pytest.raises(lacectl.ConfigError, match="scene.backend.pybullet.timestep = 0.002"):
        lacectl.make_system("pybullet", scene)


@pytest.mark.slow
def test_joint_angles_from_link_frames_are_bullets_joint_positions_a_step_behind():
    """Bullet's link frames lag its joint positions q by one step, at q - qdot dt: the divergence
    check's screen on q relies on it."""
    lag, error = [], []

    def compare(s):
        for lace, body in zip(("left", "right"), s.laces):
            q, qdot = np.array([j[:2] for j in s.client.getJointStates(body, s._lace_joints)]).T
            angles = joint_angles(s.lace_links(lace)[1]).ravel()
            lag.append(np.abs(qdot).max() * s.dt)
            error.append(np.abs(angles - (q - qdot * s.dt)).max())
    with lacectl.make_system("pybullet") as s:
        s.reset(lacectl.load_condition_set("benchmark")[2])
        s.move(Move.from_arms([0.05, 0.05, 0, 0], [-0.05, -0.05, 0, 0]), callback=compare)
    assert max(lag) > 1e-3 and max(error) < 1e-5


def test_the_divergence_screen_on_joint_positions_passes_only_sound_laces():
    with lacectl.make_system("pybullet") as s:
        assert s._laces_clearly_sound() and s.divergence() == ""
        s.client.resetJointState(s.laces[1], 6, 1.45, 5.0)    # 1.45 + 5 rad/s * 1 ms: 0.045 inside the 1.5 rad break
        assert s._laces_clearly_sound() and s.divergence() == ""
        s.client.resetJointState(s.laces[1], 6, 1.485, 10.0)  # within 0.01 of it: the full check decides, and passes
        assert not s._laces_clearly_sound() and s.divergence() == ""
        s.client.resetJointState(s.laces[1], 6, 1.6)
        assert not s._laces_clearly_sound()
        assert s.divergence() == "right lace broke its joint limit: a joint at 1.60 rad, limit 1.0 rad"


def test_a_joint_far_past_its_limit_is_a_lace_defect():
    with lacectl.make_system("pybullet") as s:
        assert s.lace_defect() == ""
        s.client.resetJointState(s.laces[1], 6, 1.4)          # x joint of link 4: 0.4 past, inside the margin
        assert s.lace_defect() == ""
        s.client.resetJointState(s.laces[1], 6, 1.6)
        assert s.lace_defect() == "right lace broke its joint limit: a joint at 1.60 rad, limit 1.0 rad"


@pytest.mark.slow
def test_a_branch_point_lasts_until_the_next_reset():
    """reset() builds a new Bullet client once the world has run, so older states are gone."""
    with lacectl.make_system("pybullet") as s:
        s.move(Move.from_arms([0.0, 0.02, 0, 0], [0.0, -0.02, 0, 0]))
        saved = s.save_state()
        client = s.client
        s.reset()
        assert s.client is not client
        with pytest.raises(ValueError, match="saved before the last reset"):
            s.restore_state(saved)


def test_the_divergence_screen_passes_only_what_divergence_finds_sound():
    """The per-update screen, from joint states alone: '' at rest, where divergence() finds nothing too; a lace
    joint spinning at 200 rad/s (its tip at about 20 m/s, the speed limit) goes to divergence(), which names it."""
    with lacectl.make_system("pybullet") as s:
        assert s.divergence_screen(0.005) == "" == s.divergence()
        s.client.resetJointState(s.laces[0], 4, targetValue=0.2, targetVelocity=200.0)
        reason = s.divergence_screen(0.005)
        assert reason == s.divergence() and reason.startswith("left lace diverged: link speed")
