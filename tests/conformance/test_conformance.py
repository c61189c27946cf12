"""What every ShoeSystem backend must do, with its real physics and short rollouts.

Parametrized over `lacectl.available_backends()`; see docs/writing-a-backend.md.
"""
import numpy as np
import pytest

import lacectl
from lacectl import Move, SceneConfig, load_condition_set
from lacectl.sim.lace_geometry import KEYPOINT_SPACING
from lacectl.errors import MoveError
from lacectl.run.rollout import rollout
from lacectl.sim.system import ShoeSystem, SystemInfo
from lacectl.task.task import Task


def arc_spacing(keypoints):
    return np.linalg.norm(np.diff(keypoints, axis=0), axis=1)


def test_registered_and_describes_itself(system, backend):
    assert isinstance(system, ShoeSystem)
    info = system.info
    assert isinstance(info, SystemInfo) and info.backend == backend
    assert info.version and 0 < info.timestep <= 0.01


def test_observation_layout(system):
    obs = system.reset()
    assert obs.y.shape == (183,) and obs.keypoints.shape == (55, 3)
    assert obs.gripper_positions.shape == (2, 3) and obs.gripper_rotations.shape == (2, 3, 3)
    assert obs.widths.shape == (2,) and obs.targets.shape == (2, 4)
    np.testing.assert_allclose(obs.y[:165], obs.keypoints.reshape(-1))
    for arm, at in ((0, 165), (1, 174)):
        np.testing.assert_allclose(obs.y[at:at + 3], obs.gripper_positions[arm])
        np.testing.assert_allclose(obs.y[at + 3:at + 9], np.r_[obs.gripper_rotations[arm][:, 0],
                                                             obs.gripper_rotations[arm][:, 1]])
        R = obs.gripper_rotations[arm]
        np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-6)
    # keypoints run left tip (y < 0, low) -> shoe -> right tip (y > 0, low)
    assert obs.keypoints[0, 1] < -0.1 and obs.keypoints[-1, 1] > 0.1
    assert obs.keypoints[0, 2] < -0.5 and obs.keypoints[27, 2] == pytest.approx(0.6, abs=1e-3)
    # the grippers start where the scene puts them, at its start width and roll
    g = SceneConfig().gripper
    np.testing.assert_allclose(obs.gripper_positions, [g.left_position, g.right_position], atol=2e-3)
    np.testing.assert_allclose(obs.widths, g.start_width, atol=1e-3)
    assert obs.gripper_rotations[0][1, 1] == pytest.approx(np.cos(g.left_rpy[0]), abs=0.01)
    assert obs.time == 0.0 and obs.contacts >= 0


def lace_points(system):
    return np.concatenate([system.lace_links(lace)[0] for lace in ("left", "right")])


def test_every_start_is_at_rest(system):
    """Nominal and perturbed: every lace link slower than 1 mm/s at t = 0, and still so after 3 s with the
    grippers holding."""
    for ic in (None, load_condition_set("benchmark")[7]):
        system.reset(ic)
        before = lace_points(system)
        system.hold(0.05)
        assert np.linalg.norm(lace_points(system) - before, axis=1).max() / 0.05 < 1e-3
        system.hold(2.95)
        assert np.linalg.norm(lace_points(system) - before, axis=1).max() < 1e-3


def test_the_old_hanging_start_swings(backend):
    """rest_settle_time 0 is the start before the rest: hung straight, it swings at about 0.1 m/s."""
    scene = SceneConfig.from_dict({"sim": {"rest_settle_time": 0.0, "settle_time": 0.5}})
    with lacectl.make_system(backend, scene) as s:
        before = lace_points(s)
        s.hold(0.05)
        assert np.linalg.norm(lace_points(s) - before, axis=1).max() / 0.05 > 0.03


def test_the_rest_is_found_the_same_by_every_build(system, backend):
    from lacectl.sim import system as base
    cached = system._rest
    base._REST_CACHE.clear()
    with lacectl.make_system(backend) as fresh:
        for a, b in zip(cached, fresh._rest):
            assert np.array_equal(a.directions, b.directions) and np.array_equal(a.bounds, b.bounds)


def test_a_perturbed_lace_hangs_in_the_rest_shape_from_its_moved_anchor(system):
    """An initial condition moves and turns the anchor link; the links after it keep their rest directions
    (the first joint takes up the turn), within the joint limits."""
    system.reset()
    rest = [system.lace_links(lace)[1][1:, :, 2] for lace in ("left", "right")]
    system.reset(load_condition_set("benchmark")[2])
    assert system.joint_excess() < 0.05
    for lace, r in zip(("left", "right"), rest):
        dirs = system.lace_links(lace)[1][1:, :, 2]
        angle = np.arccos(np.clip(np.einsum("ij,ij->i", dirs, r), -1, 1))
        assert np.median(angle) < 0.05         # most links point as at rest


def test_keypoints_are_5cm_apart_along_the_lace(system):
    d = arc_spacing(system.reset().keypoints)
    # straight stretches are exactly 5 cm; across a bend a chord is a little shorter
    assert np.all(d <= KEYPOINT_SPACING + 1e-6)
    assert np.median(d) == pytest.approx(KEYPOINT_SPACING, abs=1e-6)
    assert np.all(d > 0.045)


def test_point_on_lace(system):
    system.reset()
    f0 = system.point_on_lace("left", 0.0)
    np.testing.assert_allclose(f0.position, [0, -0.06, 0.6], atol=1e-6)
    np.testing.assert_allclose(f0.rotation[:, 2], [0, -1, 0], atol=1e-6)  # runs outwards
    assert system.point_on_lace("right", 1.3).position[2] < -0.5
    with pytest.raises(ValueError, match="s = 1.5"):
        system.point_on_lace("left", 1.5)
    with pytest.raises(ValueError, match="lace = 'middle'"):
        system.point_on_lace("middle", 0.1)


def test_gripper_tracks_a_commanded_displacement(system):
    start = system.reset().gripper_positions
    res = system.move(Move.from_arms([0.0, -0.05, 0.08, 0.02], [0.03, 0.02, -0.04, 0.0]))
    assert res.settled and not res.diverged and res.wall_time > 0
    obs = system.observe()
    np.testing.assert_allclose(obs.gripper_positions - start, [[0, -0.05, 0.08], [0.03, 0.02, -0.04]], atol=0.002)
    np.testing.assert_allclose(obs.widths, [0.03, 0.01], atol=0.002)
    np.testing.assert_allclose(obs.targets[:, 3], [0.03, 0.01])
    # 8 cm at 0.06 m/s on the leading axis: the setpoint's speed limit shows in the duration
    assert 0.08 / 0.06 < res.duration < 0.08 / 0.06 + 1.0
    assert obs.time == pytest.approx(res.duration)
    # the rotation is held
    np.testing.assert_allclose(obs.gripper_rotations, system.reset().gripper_rotations, atol=0.01)


def test_lace_length_and_joint_limits_kept_while_grippers_push_it(system, demo):
    traj = rollout(system, demo.policy(1), load_condition_set("benchmark")[0], task=Task(demo.stage_ends(1)))
    assert max(traj.max_contacts) > 0          # the grippers did touch the laces
    for obs in traj.observations:
        assert np.all(arc_spacing(obs.keypoints) <= KEYPOINT_SPACING + 1e-4)
    assert system.lace_defect() == ""
    for lace in ("left", "right"):
        assert system.joint_bend(lace) < system.scene.lace.joint_limit + 0.05
    assert 0.0 <= max(traj.max_joint_excess) < 0.05         # sampled at every control update of every move


def test_stage1_succeeds_from_nominal(system, demo):
    traj = rollout(system, demo.policy(1), None, task=Task(demo.stage_ends(1)))
    assert traj.success == {1: True}, traj.failure
    assert all(traj.settled)
    assert traj.observations[-1].gripper_positions[:, 2].min() > 0.6
    assert system.gripper_lace_contacts().tolist() == [[True, False], [False, True]]
    assert 0.0 <= system.penetration() < system.scene.lace.radius     # touching, not passing through
    force = system.gripper_lace_forces()
    assert force.shape == (2, 2) and force[0, 1] == force[1, 0] == 0.0
    # each gripper carries its lace: the contact holds up at least the lace's lifted links
    lifted_weight = 5 * system.scene.lace.link_mass * 9.81
    assert force[0, 0] > lifted_weight and force[1, 1] > lifted_weight
    assert 0 < max(traj.max_grip_force) < 1000.0


def test_stage1_as_seven_sparse_moves_also_lifts_both_laces(system, backend):
    traj = lacectl.run_demonstration(system, f"{backend}-open-loop-sparse7", stage=1)
    assert len(traj.moves) == 7 and traj.success == {1: True}, traj.failure


def test_stage1_check_fails_when_the_grippers_miss(system):
    miss = lacectl.OpenLoopPolicy([Move.from_arms([0, 0, 0.1, 0], [0, 0, 0.1, 0])])
    traj = rollout(system, miss, None, task=Task({1: 1}))
    assert traj.success == {1: False} and "does not touch" in traj.failure
    assert not system.gripper_lace_contacts().any()
    assert system.contacts() == 0 and system.penetration() == 0.0
    assert not system.gripper_lace_forces().any() and max(traj.max_grip_force) == 0.0


def test_reset_gives_bitwise_the_rollout_of_a_fresh_system(system, demo, backend):
    ic = load_condition_set("benchmark")[3]
    policy = demo.policy(1).truncated(3)
    rollout(system, policy, load_condition_set("benchmark")[5])    # dirty it
    again = rollout(system, policy, ic).y
    with lacectl.make_system(backend) as fresh:
        first = rollout(fresh, policy, ic).y
    assert np.array_equal(first, again)


def test_save_and_restore_state(system):
    system.reset(load_condition_set("benchmark")[1])
    m = Move.from_arms([0.0, 0.05, -0.02, 0], [0.0, -0.05, -0.02, 0])
    system.move(m)
    saved, t = system.save_state(), system.sim_time()
    system.move(m)
    went_on = system.observe()
    assert went_on.contacts > 0                 # a state with contacts in it
    system.restore_state(saved)
    assert system.sim_time() == t
    system.move(m)
    b = system.observe().y
    system.restore_state(saved)
    system.move(m)
    assert np.array_equal(system.observe().y, b)   # branches from one state agree bitwise
    # and with the run that went on, to within the contact solver's warm start
    assert np.abs(b - went_on.y).max() < 1e-3


def test_initial_conditions_move_the_laces(system):
    nominal = system.reset().keypoints
    ic = load_condition_set("benchmark")[2]
    perturbed = system.reset(ic).keypoints
    assert 0.005 < np.abs(perturbed - nominal).max() < 0.3
    # the anchors moved by the sampled translation
    np.testing.assert_allclose(system.point_on_lace("left", 0.0).position,
                               np.array([0, -0.06, 0.6]) + ic.offsets[0, :3], atol=1e-6)
    np.testing.assert_allclose(system.point_on_lace("right", 0.0).position,
                               np.array([0, 0.06, 0.6]) + ic.offsets[1, :3], atol=1e-6)


def test_bad_input_is_refused_with_its_value(system):
    system.reset()
    with pytest.raises(MoveError, match="non-finite"):
        system.move(np.full(8, np.nan))
    with pytest.raises(MoveError, match=r"shape \(2, 4\) or \(8,\), got \(3,\)"):
        system.move(np.zeros(3))
    with pytest.raises(MoveError, match="left dz = 0.9"):
        system.move(Move.from_arms([0, 0, 0.9, 0], [0, 0, 0, 0]))
    with pytest.raises(TypeError, match="expected an InitialCondition"):
        system.reset("condition 3")
    assert system.observe().time == 0.0          # nothing ran


def test_a_diverging_simulation_is_a_failed_rollout(backend):
    scene = SceneConfig()
    scene.controller.kp = 1e8               # position gain far past any timestep's stability limit
    scene.controller.force_limit = 1e12
    with lacectl.make_system(backend, scene) as s:
        move = Move.from_arms([0, 0, 0.05, 0], [0, 0, 0.05, 0])
        traj = rollout(s, lacectl.OpenLoopPolicy([move] * 3), None, task=Task({1: 3}))
    assert "diverged" in traj.failure and traj.failure.startswith("move 0")
    assert traj.success == {1: False}


def test_invalid_move_from_a_policy_ends_the_rollout(system):
    class Bad:
        def reset(self, obs, system):
            pass

        def act(self, obs, t, system):
            return np.full(8, np.nan)
    traj = rollout(system, Bad(), None, task=Task(moves=2))
    assert "invalid move" in traj.failure and traj.moves == []


def test_render_shows_the_scene(system):
    system.reset()
    img = system.render(160, 120)
    assert img.shape == (120, 160, 3) and img.dtype == np.uint8
    assert (img.reshape(-1, 3).std(axis=0) > 10).all()
    # the laces (red left, blue right) are in the picture, red on the left as the camera looks
    red = (img[..., 0] > 150) & (img[..., 1] < 90) & (img[..., 2] < 90)
    blue = (img[..., 2] > 150) & (img[..., 0] < 90)
    assert red.sum() > 20 and blue.sum() > 20
    assert np.argwhere(red)[:, 1].mean() < np.argwhere(blue)[:, 1].mean()
