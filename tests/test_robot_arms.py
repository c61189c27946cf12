"""Arms in the simulator (issue 29, `scene.robot.kind: iiwa`): two iiwa 14 arms carry the grippers on PyBullet,
MuJoCo and Drake, their setpoints tracked by the differential IK (the real OSQP) and the engine's joint servos; a
move they cannot follow ends as a MoveError naming the arm; the commanded joints come out as CSV."""
import csv
import re

import numpy as np
import pytest

from lacectl.cli import main
from lacectl.errors import ConfigError, MoveError
from lacectl.run.rollout import rollout, run_demonstration
from lacectl.sim.backends import make_system
from lacectl.sim.inputs import Move
from lacectl.sim.scene import SceneConfig
from lacectl.task.task import Task

# a short settle: the arms' tests are about the arms, not the laces' rest
SHORT = {"sim": {"rest_settle_time": 0.3, "settle_time": 0.1}}
ARM_BACKENDS = ["pybullet", "mujoco", "drake"]


def arm_scene(**robot):
    return SceneConfig.from_dict({**SHORT, "robot": {"kind": "iiwa", **robot}})


def test_robot_is_a_scene_section_a_floating_scene_writes_as_before():
    scene = SceneConfig.from_dict({"robot": "iiwa"})
    assert scene.robot.kind == "iiwa" and "robot: iiwa" not in SceneConfig().to_yaml()
    assert "robot" not in SceneConfig().to_dict()                   # every stored fingerprint stands
    assert SceneConfig.from_dict(scene.to_dict()).robot == scene.robot
    with pytest.raises(ConfigError, match=r"scene.robot.kind = 'ur5': expected one of 'floating', 'iiwa'"):
        SceneConfig.from_dict({"robot": "ur5"})
    with pytest.raises(ConfigError, match=r"scene.robot.ik_period = 0.007: must be a whole number of control updates"):
        make_system("mujoco", arm_scene(ik_period=0.007))


def test_a_start_out_of_reach_is_refused_naming_the_arm():
    scene = SceneConfig.from_dict({**SHORT, "robot": "iiwa", "gripper": {"left_position": [0.0, -1.5, 0.5]}})
    with pytest.raises(ConfigError, match=r"scene.gripper.left_position = .*the left arm \(iiwa14\) cannot reach it"):
        make_system("mujoco", scene)


@pytest.mark.slow
@pytest.mark.parametrize("backend", ARM_BACKENDS)
def test_the_arms_hold_the_grippers_at_their_start_and_carry_them_through_a_move(backend):
    if backend == "drake":
        pytest.importorskip("pydrake")
    scene = arm_scene()
    with make_system(backend, scene) as system:
        g = scene.gripper
        pos = system.observe().gripper_positions
        assert pos == pytest.approx(np.array([g.left_position, g.right_position]), abs=1e-3)
        res = system.move(Move(np.array([[0.0, 0.03, 0.04, 0.0], [0.0, -0.03, 0.04, 0.0]]), "up and in"))
        assert res.settled and res.arm_error is None, res.reason
        goal = np.array([g.left_position, g.right_position]) + [[0, 0.03, 0.04], [0, -0.03, 0.04]]
        obs = system.observe()
        assert obs.gripper_positions == pytest.approx(goal, abs=2e-3)        # the arms' servos, not a PID
        # the grippers keep the scene's orientation, as the floating ones do
        assert obs.gripper_rotations[0][:, 1] == pytest.approx(system.arms.gripper_poses()[0][:3, 1], abs=5e-3)


@pytest.mark.slow
def test_a_move_the_arms_cannot_follow_ends_the_episode_with_a_move_error_naming_the_arm():
    scene = arm_scene()
    with make_system("mujoco", scene) as system:
        res = system.move(Move(np.array([[0.3, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0]]), "too far along x"))
        assert not res.settled and isinstance(res.arm_error, MoveError)
        assert str(res.arm_error).startswith("move 'too far along x': left arm: joint limit (joint 4)")
        assert res.duration < 4.0                   # it stopped where the arm lost the gripper, not at the time limit

        class Policy:
            def reset(self, obs, system):
                pass

            def act(self, obs, t, system):       # up, clear of the laces, then the grippers towards each other
                return (Move(np.array([[0.0, 0.0, 0.3, 0.0], [0.0, 0.0, 0.3, 0.0]]), "up") if t == 0 else
                        Move(np.array([[0.0, 0.25, 0.0, 0.0], [0.0, -0.25, 0.0, 0.0]]), "into each other"))
        traj = rollout(system, Policy(), task=Task({1: 2}))
        assert len(traj.failures) == 1 and re.fullmatch(r"move 1: the arms cannot follow it: move 'into each other': "
                                                        r"(left|right) arm: collision \(gripper .*", traj.failures[0])


@pytest.mark.slow
@pytest.mark.parametrize("backend", ["mujoco", "drake"])
def test_a_branch_point_with_arms_continues_bitwise_the_same_every_time(backend):
    if backend == "drake":
        pytest.importorskip("pydrake")
    with make_system(backend, arm_scene()) as system:
        system.move(Move(np.array([[0.0, 0.0, 0.02, 0.0], [0.0, 0.0, 0.02, 0.0]]), "up"))
        state = system.save_state()
        runs = []
        for _ in range(2):
            system.restore_state(state)
            system.move(Move(np.array([[0.02, 0.02, 0.0, 0.0], [0.0, -0.02, 0.0, 0.0]]), "on"))
            runs.append((system.observe().y, system.arms.q.copy()))
        assert np.array_equal(runs[0][0], runs[1][0]) and np.array_equal(runs[0][1], runs[1][1])


@pytest.mark.slow
def test_demo_exports_the_arms_commanded_joints_at_the_control_rate(tmp_path, capsys):
    scene = tmp_path / "scene.yaml"
    arm_scene().to_yaml(scene)
    out = tmp_path / "joints.csv"
    assert main(["demo", "--backend", "mujoco", "--scene", str(scene), "--stage", "1", "--export-joints",
                 str(out)]) == 0
    printed = capsys.readouterr().out
    assert f"to {out}" in printed and "stage 1 (lift both laces): SUCCESS" in printed
    rows = list(csv.DictReader(out.open()))
    assert list(rows[0])[:5] == ["time_s", "move", "feasible", "left_q1", "left_q2"]
    times = np.array([float(r["time_s"]) for r in rows])
    assert np.diff(times) == pytest.approx(0.005, abs=1e-6)
    assert {r["move"] for r in rows} == {"0", "1", "2", "3"} and {r["feasible"] for r in rows} == {"1"}
    q = np.array([[float(r[f"left_q{i}"]) for i in range(1, 8)] for r in rows])
    qd = np.array([[float(r[f"left_qd{i}"]) for i in range(1, 8)] for r in rows])
    moves = np.array([int(r["move"]) for r in rows])
    within = moves[1:] == moves[:-1]        # within a move, the positions are the rates integrated
    assert np.abs(np.diff(q, axis=0) - 0.005 * qd[1:])[within].max() < 1e-5
    # and no row asks a joint for more than its speed limit (KUKA's: 85 deg/s at the slowest)
    assert np.abs(np.diff(q, axis=0)).max() < np.radians(85) * 0.005
    assert main(["demo", "--backend", "mujoco", "--stage", "1", "--export-joints", str(out)]) == 2
    assert "lacectl: error: --export-joints: the scene has no arms" in capsys.readouterr().err


@pytest.mark.slow
def test_a_gripper_pressing_a_lace_past_the_robots_force_limit_stops_the_move():
    with make_system("mujoco", arm_scene(max_contact_force=2.0)) as system:
        traj = run_demonstration(system, "mujoco-closed-loop", stage=1)
    assert not traj.success[1] and traj.max_grip_force[-1] > 2.0
    assert re.fullmatch(r"move \d: the arms cannot follow it: move '[a-z ]+': (left|right) arm: contact force \d+ N "
                        r"on the (left|right) lace, past robot.max_contact_force 2 N \(where a robot's collision "
                        r"detection stops it\)", traj.failures[0]), traj.failures[0]
