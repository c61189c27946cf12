"""Pinch grasps (issue 27): which lace point a gripper holds, and the shipped scene whose fingers can pinch."""
import dataclasses

import numpy as np
import pytest

import lacectl
from lacectl import Move
from lacectl.errors import ConfigError
from lacectl.sim.scene import SceneConfig
from lacectl.task.grasp import holds, lace_crossings
from lacectl.task.task import Task


def test_a_lace_crossing_the_plane_is_found_where_it_crosses():
    # a straight lace of five 0.1 m links running down from z = 0.25: it crosses z = 0 at s = 0.25
    R = np.tile(np.diag([1.0, -1.0, -1.0]), (5, 1, 1))          # each link's z along world -z
    P = np.array([[0, 0, 0.25 - 0.1 * i] for i in range(5)])
    (s, p), = lace_crossings(P, R, [0.1] * 5, np.zeros(3), np.eye(3))
    assert s == pytest.approx(0.25) and np.allclose(p, 0)
    # seen from a frame 0.12 m lower and turned half round x, the crossing moves to s = 0.37
    Rx = np.diag([1.0, -1.0, -1.0])
    (s, _), = lace_crossings(P, R, [0.1] * 5, np.array([0, 0, -0.12]), Rx)
    assert s == pytest.approx(0.37)
    assert lace_crossings(P, R, [0.1] * 5, np.array([0, 0, 1.0]), np.eye(3)) == []


def test_the_pinch_scene_is_shipped_and_a_wrong_name_is_named():
    pinch = SceneConfig.load("pinch")
    assert pinch.controller.finger_force_limit == 10.0
    assert dataclasses.replace(pinch, controller=SceneConfig().controller) == SceneConfig()   # only that
    with pytest.raises(ConfigError, match=r"'pinchy'.*shipped: \['pinch'\]"):
        SceneConfig.load("pinchy")


@pytest.fixture(scope="module")
def pinched():
    """MuJoCo, the pinch scene: the left gripper straddles the hanging left lace half-way down, and closes."""
    system = lacectl.make_system("mujoco", SceneConfig.load("pinch"))
    system.reset()
    g = system.scene.gripper
    pos, rot, _, _ = system.gripper_state()
    P, R = system.lace_links("left")
    target = P[14] + R[14][:, 2] * 0.05                       # the middle of link 15 (10 cm), about z = -0.2
    goal = target - rot[0][:, 1] * (g.body_size[1] / 2 + 0.6 * g.finger_size[1])
    before = []
    for dl in ([0, 0, 0, 0.05], [goal[0] - pos[0][0], 0, (goal[2] - pos[0][2]) / 2, 0],
               [0, 0, (goal[2] - pos[0][2]) / 2, 0], [0, goal[1] - pos[0][1], 0, 0]):
        system.move(Move.from_arms(dl, [0, 0, 0, 0]))
        before.append(holds(system))
    system.move(Move.from_arms([0, 0, 0, -0.06], [0, 0, 0, 0], "close"))
    yield system, before
    system.close()


def test_an_open_gripper_holds_nothing_and_a_closed_one_holds_the_point_it_closed_on(pinched):
    system, before = pinched
    assert all(h == [[], []] for h in before)                 # open, straddling it: not held
    (left,), right = holds(system)
    assert right == [] and left.lace == "left"
    assert left.s == pytest.approx(0.6 + 2.5 * 0.1, abs=0.03)  # the middle of link 15, within 3 cm
    assert abs(left.x) < 0.012                                 # between the fingers' faces


def test_a_pinched_lace_is_carried_and_let_go(pinched):
    system, _ = pinched
    s0 = holds(system)[0][0].s
    z0 = system.lace_links("left")[0][15, 2]
    res = system.move(Move.from_arms([0, -0.05, 0.2, 0], [0, 0, 0, 0], "carry"))
    assert res.settled and not res.diverged and res.max_grip_force < 100
    (held,), _ = holds(system)
    assert held.lace == "left" and abs(held.s - s0) < 0.03     # carried up 0.2 m, slipping under 3 cm
    assert system.lace_links("left")[0][15, 2] - z0 > 0.15     # the lace went up with it
    system.move(Move.from_arms([0, 0, 0, 0.06], [0, 0, 0, 0], "open"))
    system.move(Move.from_arms([0, -0.1, 0, 0], [0, 0, 0, 0], "back off"))
    assert holds(system) == [[], []]


@pytest.fixture(scope="module")
def mujoco_system():
    system = lacectl.make_system("mujoco")
    yield system
    system.close()


def test_the_pinch_demonstration_lifts_throws_and_holds_both_loops_from_nominal(mujoco_system):
    demo = lacectl.Demonstration.load("mujoco-pinch-closed-loop")
    assert demo.stage_ends() == {1: 7, 2: 18, 3: 19}
    traj = lacectl.run_demonstration(mujoco_system, demo)
    assert traj.success == {1: True, 2: True, 3: True}, traj.failures
    left, right = holds(mujoco_system)
    assert [h.lace for h in left] == ["left"] and [h.lace for h in right] == ["right"]
    assert all(abs(h.s - 0.8) < 0.1 for h in left + right)      # still the points pinched in stage 1
    # no second throw yet: with the loops cut, the first throw's ends closed above the knot are the unknot
    ok, why = Task.judge(4, mujoco_system, mujoco_system.observe())
    assert not ok and why.startswith("no second throw: cutting both loops at their tips leaves det 1"), why
    ok, why = Task.judge(5, mujoco_system, mujoco_system.observe())
    assert not ok and why == "the left and right gripper still pinches a lace: a bow is judged once both let go"
    mujoco_system.move(Move(np.array([[0.0, 0.0, 0.0, 0.04], [0.0, 0.0, 0.0, 0.04]]), "let go"))
    mujoco_system.hold(2.0)
    assert holds(mujoco_system) == [[], []]
    ok, why = Task.judge(5, mujoco_system, mujoco_system.observe())
    assert not ok and why.startswith("no bow: closed as a whole the lace is not the unknot"), why


def test_the_loops_check_fails_before_the_loops_are_made(mujoco_system):
    """After the first throw the laces are pinched but hang out from the grippers, away from the knot: no loop."""
    demo = lacectl.Demonstration.load("mujoco-pinch-closed-loop")
    traj = lacectl.run_demonstration(mujoco_system, demo, stage=2)
    assert traj.success == {1: True, 2: True}
    ok, why = Task.judge(3, mujoco_system, mujoco_system.observe())
    assert not ok and "loop" in why
