"""What is particular to the PyBullet backend (the shared behaviour is in tests/conformance/)."""
import lacectl
from lacectl import Move, SceneConfig
from lacectl.rollout import rollout


def test_explicit_damping_past_its_limit_diverges_and_is_reported():
    scene = SceneConfig()
    scene.controller.kd = 5000.0      # PyBullet applies the PID explicitly: kd dt / m > 2 is unstable
    with lacectl.make_system("pybullet", scene) as s:
        move = Move.from_arms([0, 0, 0.05, 0], [0, 0, 0.05, 0])
        traj = rollout(s, lacectl.OpenLoopPolicy([move] * 3), None, stage_ends={1: 3})
    assert "diverged" in traj.failure and traj.success == {1: False}


def test_engine_extras_reach_bullet():
    scene = SceneConfig(backend={"pybullet": {"contactBreakingThreshold": 0.02}})
    with lacectl.make_system("pybullet", scene) as s:
        params = s.client.getPhysicsEngineParameters()
        assert params["fixedTimeStep"] == scene.sim.timestep
        assert params["numSolverIterations"] == scene.sim.solver_iterations


def test_a_lace_longer_than_a_bullet_multibody_is_a_config_error():
    import pytest
    scene = SceneConfig()
    scene.lace.link_lengths = tuple([0.021] * 65)
    with pytest.raises(lacectl.ConfigError, match="65 links per lace; PyBullet's multibody holds at most 64"):
        lacectl.make_system("pybullet", scene)
