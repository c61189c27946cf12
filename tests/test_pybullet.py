"""The PyBullet shoe, with real physics and short rollouts."""
import numpy as np
import pytest

import lacectl
from lacectl import Move, SceneConfig, load_condition_set
from lacectl.lace_geometry import KEYPOINT_SPACING
from lacectl.rollout import rollout
from lacectl.system import ShoeSystem


def arc_spacing(keypoints, lo=0, hi=None):
    return np.linalg.norm(np.diff(keypoints[lo:hi], axis=0), axis=1)


def test_observation_layout(system):
    obs = system.reset()
    assert isinstance(system, ShoeSystem)
    assert obs.y.shape == (183,) and obs.keypoints.shape == (55, 3)
    np.testing.assert_allclose(obs.y[165:168], obs.gripper_positions[0])
    np.testing.assert_allclose(obs.y[168:174], np.r_[obs.gripper_rotations[0][:, 0],
                                                    obs.gripper_rotations[0][:, 1]])
    # keypoints run left tip (y < 0, low) -> shoe -> right tip (y > 0, low)
    assert obs.keypoints[0, 1] < -0.1 and obs.keypoints[-1, 1] > 0.1
    assert obs.keypoints[0, 2] < -0.5 and obs.keypoints[27, 2] == pytest.approx(0.6, abs=1e-3)
    np.testing.assert_allclose(obs.widths, SceneConfig().gripper.start_width, atol=1e-3)
    assert obs.time == 0.0


def test_keypoints_are_5cm_apart_along_the_lace(system):
    obs = system.reset()
    d = arc_spacing(obs.keypoints)
    # straight stretches are exactly 5 cm; across a bend a chord is a little shorter
    assert np.all(d <= KEYPOINT_SPACING + 1e-6)
    assert np.median(d) == pytest.approx(KEYPOINT_SPACING, abs=1e-6)
    assert np.all(d > 0.045)


def test_point_on_lace(system):
    system.reset()
    f0 = system.point_on_lace("left", 0.0)
    np.testing.assert_allclose(f0.position, [0, -0.06, 0.6], atol=1e-6)
    np.testing.assert_allclose(f0.rotation[:, 2], [0, -1, 0], atol=1e-6)  # runs outwards
    tip = system.point_on_lace("right", 1.3)
    assert tip.position[2] < -0.5
    with pytest.raises(ValueError, match="s = 1.5"):
        system.point_on_lace("left", 1.5)
    with pytest.raises(ValueError, match="lace = 'middle'"):
        system.point_on_lace("middle", 0.1)


def test_gripper_tracks_a_commanded_displacement(system):
    system.reset()
    start = system.observe().gripper_positions
    res = system.move(Move.from_arms([0.0, -0.05, 0.08, 0.02], [0.03, 0.02, -0.04, 0.0]))
    assert res.settled and not res.diverged
    obs = system.observe()
    moved = obs.gripper_positions - start
    np.testing.assert_allclose(moved, [[0, -0.05, 0.08], [0.03, 0.02, -0.04]], atol=0.002)
    np.testing.assert_allclose(obs.widths, [0.03, 0.01], atol=0.002)
    # 8 cm at 0.06 m/s on the leading axis: the setpoint's speed limit shows in the duration
    assert 0.08 / 0.06 < res.duration < 0.08 / 0.06 + 1.0
    # the rotation is held
    np.testing.assert_allclose(obs.gripper_rotations, system.reset().gripper_rotations, atol=0.01)


def test_lace_length_kept_while_grippers_push_it(system, demo):
    traj = rollout(system, demo.policy(1), load_condition_set("benchmark")[0], stage_ends=demo.stage_ends(1))
    assert max(traj.contacts) > 0          # the grippers did touch the laces
    for obs in traj.observations:
        d = arc_spacing(obs.keypoints)
        assert np.all(d <= KEYPOINT_SPACING + 1e-4)
    assert system.lace_defect() == ""


def test_stage1_succeeds_from_nominal(system, demo):
    traj = rollout(system, demo.policy(1), None, stage_ends=demo.stage_ends(1))
    assert traj.success == {1: True}, traj.failure
    assert all(traj.settled)
    final = traj.observations[-1]
    assert final.gripper_positions[:, 2].min() > 0.6


def test_stage1_check_fails_when_the_grippers_miss(system):
    miss = lacectl.OpenLoopPolicy([Move.from_arms([0, 0, 0.1, 0], [0, 0, 0.1, 0])])
    traj = rollout(system, miss, None, stage_ends={1: 1})
    assert traj.success == {1: False}
    assert "does not touch" in traj.failure


def test_reset_gives_bitwise_the_rollout_of_a_fresh_system(system, demo):
    ic = load_condition_set("benchmark")[3]
    policy = demo.policy(1).truncated(3)
    rollout(system, policy, load_condition_set("benchmark")[5])    # dirty it
    again = rollout(system, policy, ic).y
    with lacectl.make_system("pybullet") as fresh:
        first = rollout(fresh, policy, ic).y
    assert np.array_equal(first, again)


def test_save_and_restore_state(system):
    system.reset(load_condition_set("benchmark")[1])
    m = Move.from_arms([0.0, 0.05, -0.02, 0], [0.0, -0.05, -0.02, 0])
    system.move(m)
    saved = system.save_state()
    system.move(m)
    a = system.observe().y
    assert system.observe().contacts > 0       # a state with contacts in it
    system.restore_state(saved)
    system.move(m)
    b = system.observe().y
    system.restore_state(saved)
    system.move(m)
    assert np.array_equal(system.observe().y, b)   # branches from one state agree bitwise
    # and with the run that went on, to within the contact solver's warm start
    assert np.abs(b - a).max() < 1e-3


def test_initial_conditions_move_the_laces(system):
    nominal = system.reset().keypoints
    ic = load_condition_set("benchmark")[2]
    perturbed = system.reset(ic).keypoints
    shift = np.abs(perturbed - nominal)[:, :3].max()
    assert 0.005 < shift < 0.3
    # the anchors moved by the sampled translation
    np.testing.assert_allclose(system.point_on_lace("left", 0.0).position,
                               np.array([0, -0.06, 0.6]) + ic.offsets[0, :3], atol=1e-6)


def test_a_diverging_simulation_is_a_failed_rollout():
    scene = SceneConfig()
    scene.controller.kd = 5000.0      # explicit damping far past its stability limit
    with lacectl.make_system("pybullet", scene) as s:
        move = Move.from_arms([0, 0, 0.05, 0], [0, 0, 0.05, 0])
        traj = rollout(s, lacectl.OpenLoopPolicy([move] * 3), None, stage_ends={1: 3})
    assert "diverged" in traj.failure
    assert traj.success == {1: False}


def test_invalid_move_from_a_policy_ends_the_rollout(system):
    class Bad:
        def reset(self, obs, system):
            pass

        def act(self, obs, t, system):
            return np.full(8, np.nan)
    traj = rollout(system, Bad(), None, n_moves=2)
    assert "invalid move" in traj.failure and traj.moves == []


def test_render_shows_the_scene(system):
    system.reset()
    img = system.render(160, 120)
    assert img.shape == (120, 160, 3) and img.dtype == np.uint8
    # not blank: the shoe (brown) and laces (red, blue) are in the picture
    assert (img.reshape(-1, 3).std(axis=0) > 10).all()
    red = (img[..., 0] > 150) & (img[..., 1] < 90) & (img[..., 2] < 90)
    blue = (img[..., 2] > 150) & (img[..., 0] < 90)
    assert red.sum() > 20 and blue.sum() > 20


def test_stage1_as_seven_sparse_moves_also_lifts_both_laces(system):
    traj = lacectl.run_demonstration(system, "pybullet-open-loop-sparse7", stage=1)
    assert len(traj.moves) == 7 and traj.success == {1: True}, traj.failure
