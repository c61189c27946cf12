"""Two iiwa arms under the grippers (issue 29): kinematics from pybullet_data's URDF, the differential-IK QP
(the real OSQP), and the feasibility checker on the shipped demonstrations."""
import numpy as np
import pytest

from lacectl.controllers.demonstration import Demonstration
from lacectl.sim.diff_ik import TwoArmDiffIK, rotation_error, segment_distances
from lacectl.errors import ConfigError, FileFormatError
from lacectl.files import read_xml
from lacectl.run.feasibility import check_feasibility, setpoint_path, start_configuration
from lacectl.sim.arm import ArmModel
from lacectl.sim.inputs import Move
from lacectl.sim.scene import SceneConfig


@pytest.fixture(scope="module")
def arm():
    return ArmModel.load("iiwa14")


def test_the_iiwa_stands_1306_mm_tall_at_zero_and_its_jacobian_is_the_derivative(arm):
    origins, _, G = arm.frames(np.zeros(7), np.eye(4))
    assert origins[-1] == pytest.approx([0, 0, 0.36 + 0.42 + 0.40 + 0.126], abs=1e-9)     # the iiwa 14 R820
    assert np.degrees(arm.upper) == pytest.approx([170, 120, 170, 120, 170, 120, 175])
    q = np.random.default_rng(0).uniform(-1, 1, 7)
    G, J, _, _ = arm.jacobian(q, arm.bases["left"])
    for i in range(7):
        dq = np.zeros(7)
        dq[i] = 1e-6
        G2 = arm.frames(q + dq, arm.bases["left"])[2]
        assert (G2[:3, 3] - G[:3, 3]) / 1e-6 == pytest.approx(J[:3, i], abs=1e-5)
        assert rotation_error(G[:3, :3], G2[:3, :3]) / 1e-6 == pytest.approx(J[3:, i], abs=1e-5)


def test_an_unknown_robot_and_a_urdf_with_entities_are_refused(tmp_path):
    with pytest.raises(ConfigError, match="robot = 'ur5'.*known: iiwa14"):
        ArmModel.load("ur5")
    bad = tmp_path / "laughs.urdf"
    bad.write_text('<?xml version="1.0"?><!DOCTYPE r [<!ENTITY a "aaaa">]><robot name="&a;"/>')
    with pytest.raises(FileFormatError, match="entities; refused"):
        read_xml(bad, "URDF")
    bad.write_text("<robot><joint></robot>")
    with pytest.raises(FileFormatError, match="malformed XML"):
        read_xml(bad, "URDF")


def test_segment_distances_match_a_dense_sampling():
    rng = np.random.default_rng(1)
    P0, P1, Q0, Q1 = (rng.normal(size=(20, 3)) for _ in range(4))
    d, pa, pb = segment_distances(P0, P1, Q0, Q1)
    s = np.linspace(0, 1, 401)
    for k in range(20):
        A = P0[k] + np.outer(s, P1[k] - P0[k])
        B = Q0[k] + np.outer(s, Q1[k] - Q0[k])
        brute = np.linalg.norm(A[:, None] - B[None], axis=2).min()
        assert d[k] == pytest.approx(np.linalg.norm(pa[k] - pb[k]))
        assert d[k] <= brute + 1e-12                   # no sampled pair is closer than the closest points ...
        assert brute - d[k] < 0.02                     # ... and the 401-point sampling comes within its spacing
        for p, a, b in ((pa[k], P0[k], P1[k]), (pb[k], Q0[k], Q1[k])):          # each point lies on its segment
            t = np.dot(p - a, b - a) / np.dot(b - a, b - a)
            assert -1e-12 <= t <= 1 + 1e-12 and np.linalg.norm(a + t * (b - a) - p) < 1e-9


def test_the_setpoint_path_is_the_simulators_own(arm):
    """The path the checker replays is where a real PyBullet system's setpoints are after the same moves."""
    import lacectl
    scene = SceneConfig()
    moves = [Move.from_arms([0.02, 0.01, -0.01, 0.0], [-0.01, 0.0, 0.015, 0.005]),
             Move.from_arms([0.0, 0.0, 0.01, -0.002], [0.0, 0.01, 0.0, 0.0])]
    path, index = setpoint_path(scene, moves)
    system = lacectl.make_system("pybullet", scene)
    try:
        system.reset()
        for m in moves:
            system.move(m)
        sim = np.array([sp.current for sp in system.setpoints])
    finally:
        system.close()
    assert path[-1] == pytest.approx(sim, abs=1e-12)
    assert list(np.unique(index)) == [0, 1]


def test_the_start_pose_is_solved_within_the_joint_limits(arm):
    q, err = start_configuration(arm, SceneConfig())
    assert err.max() < 1e-6
    assert np.all(q >= arm.lower + arm.limit_margin - 1e-9) and np.all(q <= arm.upper - arm.limit_margin + 1e-9)


def _ik_from_start(arm):
    scene = SceneConfig()
    q, _ = start_configuration(arm, scene)
    ik = TwoArmDiffIK(arm, 0.02)
    ik.posture_target = q.copy()
    from lacectl.sim.arm_drive import gripper_frames as _frames
    T0 = _frames(scene, np.array([scene.gripper.left_position, scene.gripper.right_position], dtype=float))
    return ik, q, T0


def test_a_reachable_line_is_followed_and_one_beyond_reach_is_named(arm):
    ik, q, T = _ik_from_start(arm)
    for k in range(50):                       # 5 cm up at 5 cm/s, with the feed-forward velocity
        T[:, 2, 3] += 0.001
        v = np.zeros((2, 6))
        v[:, 2] = 0.05
        q, rep = ik.step(q, T, v)
    assert rep.position_error.max() < 1e-3 and rep.solved
    T[0, 1, 3] -= 0.5                          # the left target behind the left arm's own base
    for k in range(100):
        q, rep = ik.step(q, T)
    assert rep.position_error[0] > 0.05        # it cannot get there ...
    assert rep.position_error[1] < 1e-3        # ... and the right arm is not dragged along
    assert np.all(q >= arm.lower - 1e-9) and np.all(q <= arm.upper + 1e-9)


def test_the_arms_driven_into_each_other_stop_at_the_clearance(arm):
    ik, q, T = _ik_from_start(arm)
    T[0, 1, 3], T[1, 1, 3] = 0.02, -0.02       # each gripper asked past the other's
    binding = set()
    for k in range(300):
        q, rep = ik.step(q, T)
        binding.add(rep.binding)
        assert rep.arm_distance > ik.clearance - 0.01
    assert "collision" in binding
    assert rep.position_error.min() > 0.05


def test_a_gripper_driven_onto_its_own_shoulder_stops_at_the_clearance(arm):
    """Self-collision: the left gripper asked to its own arm's shoulder folds the arm until a pair of its own
    capsules not joined by a joint reaches the clearance, and the QP says so; the right arm is untouched."""
    ik, q, T = _ik_from_start(arm)
    T[0, :3, 3] = arm.frames(q[0], arm.bases["left"])[0][1] + [0.0, 0.0, 0.05]
    binding, closest = set(), []
    for k in range(400):
        q, rep = ik.step(q, T)
        binding.add(rep.binding)
        closest.append(rep.self_distance[0])
    assert "self-collision" in binding
    assert min(closest) > ik.clearance - 1e-6 and min(closest) < ik.clearance + 1e-3
    assert rep.position_error[0] > 0.1 and rep.position_error[1] < 1e-3
    assert rep.self_distance[1] > ik.clearance


@pytest.mark.slow
def test_the_shipped_lift_is_feasible_for_the_arms_and_the_throw_is_not():
    """Stage 1 of the open-loop demonstration: every move followed within 5 mm; the throw's mutual orbit makes each
    gripper pass through the other arm's wrist, and the checker says so."""
    demo = Demonstration.load("mujoco-open-loop")
    moves = demo.policy("all").moves
    rep = check_feasibility(SceneConfig(), moves, stride=8)
    lift = [m for m in rep.moves if m.move < 5]
    assert all(m.feasible for m in lift), [m.why for m in lift if not m.feasible]
    assert rep.start["feasible"]
    half_turn = rep.moves[9]
    assert not half_turn.feasible and "collision" in half_turn.why
    assert not rep.feasible
    assert rep.joints.shape[1:] == (2, 7)
    assert "NOT feasible" in rep.table()


def test_the_cli_checks_a_closed_loop_lift_from_a_mujoco_rollout(tmp_path, capsys):
    import json

    from lacectl.cli import main
    out, joints = tmp_path / "report.json", tmp_path / "joints.csv"
    assert main(["feasibility", "--demonstration", "mujoco-closed-loop", "--stage", "1", "--stride", "8",
                 "--out", str(out), "--export-joints", str(joints)]) == 0
    printed = capsys.readouterr().out
    assert "a mujoco rollout from 'nominal' (4 moves)" in printed and "| move | name |" in printed
    report = json.loads(out.read_text())
    assert report["feasible"] and len(report["moves"]) == 4 and report["robot"] == "iiwa14"
    rows = np.loadtxt(joints, delimiter=",", skiprows=1)
    head = joints.read_text().splitlines()[0].split(",")
    assert head[:5] == ["time_s", "move", "feasible", "left_q1", "left_q2"] and head[-1] == "right_width_m"
    assert rows.shape[1] == 3 + 2 * 14 + 2 and np.all(rows[:, 2] == 1) and np.all(np.diff(rows[:, 0]) > 0)
    q, qd, dt = rows[:, 3:10], rows[:, 10:17], rows[1, 0] - rows[0, 0]
    # the rates integrate to the positions, to the file's six decimals (each value rounded by up to 5e-7)
    assert np.diff(q, axis=0) == pytest.approx(qd[1:] * dt, abs=2e-6)
    assert main(["feasibility", "--robot", "ur5", "--stage", "1"]) == 2
    assert "robot = 'ur5'" in capsys.readouterr().err


def test_the_shipped_open_loop_lift_is_feasible():
    rep = check_feasibility(SceneConfig(), Demonstration.load("pybullet-open-loop").policy(1).moves, stride=8)
    assert rep.feasible, rep.table()
    assert min(min(m.min_limit_margin) for m in rep.moves) > np.radians(5)
    assert min(m.min_arm_distance for m in rep.moves) > 0.2
