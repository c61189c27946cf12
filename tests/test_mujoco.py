"""What is particular to the MuJoCo backend (the shared behaviour is in tests/conformance/)."""
import mujoco
import numpy as np
import pytest

import lacectl
from lacectl import ConfigError, Move, SceneConfig
from lacectl.run.rollout import rollout
from lacectl.task.task import Task


def test_the_model_is_built_from_the_scene():
    scene = SceneConfig()
    scene.lace.link_lengths = tuple([0.05] * 30)
    scene.backend = {"mujoco": {"cone": "elliptic", "timestep": 0.0025}}
    with lacectl.make_system("mujoco", scene) as s:
        m = s.model
        assert m.opt.timestep == 0.0025 and m.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
        assert m.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
        # per lace: 29 links with two hinges each; per gripper: 3 slides, 3 hinges, 2 fingers
        assert m.nv == 2 * 29 * 2 + 2 * 8
        assert s.lace_links("left")[0].shape == (30, 3)
        assert s.info.extras["cone"] == "elliptic"
        obs = s.observe()
        assert obs.keypoints.shape == (55, 3)


def test_adjacent_links_never_collide_but_others_do():
    with lacectl.make_system("mujoco") as s:
        m = s.model
        b = s._lace_bodies[0]
        assert m.body_parentid[b[2]] == b[1]     # parent filter: a chain of bodies
        assert not (m.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_FILTERPARENT)
        g = [m.body_geomadr[i] for i in b]
        assert all(m.geom_contype[g[i]] & m.geom_conaffinity[g[j]] for i in range(1, 5) for j in range(1, 5))
        # left and right laces collide with each other
        gr = m.body_geomadr[s._lace_bodies[1][3]]
        assert m.geom_contype[g[3]] & m.geom_conaffinity[gr]


@pytest.mark.parametrize("settings, message", [
    ({"friction_model": "x"}, r"scene.backend.mujoco: 'friction_model' is unknown; known: \['armature', 'condim', "),
    ({"timestep": 0.02}, r"scene.backend.mujoco.timestep = 0.02: must be <= 0.01"),
    ({"timestep": 0}, r"scene.backend.mujoco.timestep = 0: must be > 0"),
    ({"timestep": 0.003}, "whole number of timesteps"),
    ({"solref": [0.004, 1.0]}, "time constant must be >= 2 x timestep"),
    ({"limit_solref": [0.005, 1.0]}, r"scene.backend.mujoco.limit_solref = \[0.005, 1.0\]: the time constant must be "
                                     r">= 2 x timestep = 0.01"),
    ({"jacobian": "banded"}, "scene.backend.mujoco.jacobian = 'banded': expected one of 'dense', 'sparse', 'auto'"),
    ({"solref": [0.02]}, r"scene.backend.mujoco.solref = \[0.02\]: expected 2 numbers, got 1"),
    # refused by the one reader, naming key and value, where MuJoCo's XML parser or compiler took them before
    ({"cone": "round"}, "scene.backend.mujoco.cone = 'round': expected one of 'pyramidal', 'elliptic'"),
    ({"integrator": "euler"}, "scene.backend.mujoco.integrator = 'euler': expected one of 'Euler', 'RK4', "),
    ({"condim": 2}, "scene.backend.mujoco.condim = 2: expected one of 1, 3, 4, 6"),
    ({"impratio": -1.0}, r"scene.backend.mujoco.impratio = -1.0: must be > 0"),
    ({"finger_kp": float("inf")}, "scene.backend.mujoco.finger_kp = inf: must be finite"),
    ("fast", "scene.backend.mujoco = 'fast': expected a mapping"),
])
def test_bad_engine_settings_are_named(settings, message):
    with pytest.raises(ConfigError, match=message):
        lacectl.make_system("mujoco", SceneConfig(backend={"mujoco": settings}))


def test_the_settings_and_their_defaults_are_declared_in_one_dataclass():
    """MuJoCoSettings holds every setting and its default (those of ENGINE_DEFAULTS before the dataclass); a
    scene's section overrides some, a YAML list becomes the tuple field's value, and null is the scene's step."""
    import dataclasses
    from lacectl_mujoco.system import MuJoCoSettings, engine_settings
    assert dataclasses.asdict(MuJoCoSettings()) == {
        "timestep": 0.005, "integrator": "implicitfast", "cone": "pyramidal", "impratio": 1.0, "solver": "Newton",
        "tolerance": 1e-8, "solref": (0.02, 1.0), "solimp": (0.9, 0.95, 0.001), "margin": 0.0, "condim": 3,
        "armature": 1e-3, "limit_solref": (0.01, 1.0), "limit_solimp": (0.99, 0.999, 0.001), "jacobian": "dense",
        "finger_kp": 4000.0, "finger_kd": 5.0}
    eng = engine_settings(SceneConfig(backend={"mujoco": {"solref": [0.05, 1.0], "timestep": None}}))
    assert eng == MuJoCoSettings(solref=(0.05, 1.0), timestep=0.001)
    assert engine_settings(SceneConfig(backend={"mujoco": None})) == MuJoCoSettings()


def test_mujoco_warnings_are_reported_as_divergence():
    scene = SceneConfig()
    scene.controller.kp, scene.controller.force_limit = 1e10, 1e14
    with lacectl.make_system("mujoco", scene) as s:
        traj = rollout(s, lacectl.OpenLoopPolicy([Move.from_arms([0, 0, 0.05, 0], [0, 0, 0.05, 0])]),
                       None, task=Task({1: 1}))
    assert "MuJoCo warning: bad acceleration" in traj.failure


@pytest.mark.slow
def test_same_policy_runs_on_both_backends_by_name():
    """One name changes the physics: the same closed-loop policy and conditions through evaluate."""
    from lacectl.run.evaluation import evaluate
    out = {b: evaluate("closed-loop", 2, backend=b, executor="serial") for b in ("pybullet", "mujoco")}
    assert all(r.successes() == 2 for r in out.values())
    assert np.isfinite([e.final_cost for e in out["mujoco"].episodes]).all()


def test_a_restored_state_continues_bitwise_as_the_run_that_went_on():
    with lacectl.make_system("mujoco") as s:
        s.reset(lacectl.load_condition_set("benchmark")[1])
        m = Move.from_arms([0.0, 0.05, -0.02, 0], [0.0, -0.05, -0.02, 0])
        s.move(m)
        saved = s.save_state()
        s.move(m)
        went_on = s.observe().y
        s.restore_state(saved)
        s.move(m)
        assert np.array_equal(s.observe().y, went_on)


@pytest.mark.slow
def test_one_scene_file_serves_both_backends(tmp_path):
    scene = SceneConfig(backend={"mujoco": {"solref": [0.05, 1.0]}, "pybullet": {"contactBreakingThreshold": 0.01}})
    scene.lace.friction = 0.7
    scene.to_yaml(tmp_path / "scene.yaml")
    loaded = SceneConfig.from_yaml(tmp_path / "scene.yaml")
    with lacectl.make_system("mujoco", loaded) as s:
        assert s.engine.solref == (0.05, 1.0)
        assert s.model.geom_friction[s.model.geom_bodyid == s._lace_bodies[0][2]][0, 0] == 0.7
    with lacectl.make_system("pybullet", loaded) as s:
        assert s.client.getDynamicsInfo(s.laces[0], 1)[1] == 0.7      # lateral friction


def test_a_joint_far_past_its_limit_is_a_lace_defect():
    with lacectl.make_system("mujoco") as s:
        assert s.lace_defect() == ""
        s.data.qpos[s._lace_qpos[0][6]] = -1.6                # x joint of left link 4
        mujoco.mj_forward(s.model, s.data)
        assert s.lace_defect() == "left lace broke its joint limit: a joint at 1.60 rad, limit 1.0 rad"


@pytest.mark.slow
@pytest.mark.parametrize("cone", ["pyramidal", "elliptic"])
def test_gripper_lace_forces_are_mujocos_own_contact_forces(cone):
    """The vectorized read of the constraint forces gives what mj_contactForce gives, contact by contact."""
    scene = SceneConfig.from_dict({"backend": {"mujoco": {"cone": cone}}})
    seen = []

    def compare(s):
        d, m, wrench, expected = s.data, s.model, np.zeros(6), np.zeros((2, 2))
        for i in range(d.ncon):
            a, b = sorted((s._geom_owner[d.contact.geom1[i]], s._geom_owner[d.contact.geom2[i]]))
            if a in (1, 2) and b in (3, 4):
                mujoco.mj_contactForce(m, d, i, wrench)
                expected[a - 1, b - 3] += wrench[0]
        np.testing.assert_allclose(s.gripper_lace_forces(), expected, rtol=1e-12, atol=1e-12)
        seen.append(expected.max())

    with lacectl.make_system("mujoco", scene) as s:
        lacectl.run_demonstration(s, "mujoco-open-loop", stage=1, callback=compare)
    assert max(seen) > 1.0         # the grippers did press on the laces


LIFT = [Move.from_arms([0.0, 0.05, -0.02, 0], [0.0, -0.05, -0.02, 0]), Move.from_arms([0, 0, 0.08, 0], [0, 0, 0.08, 0])]


def _moves(scene, moves, by_hand, condition=1):
    """Reset to benchmark condition `condition`, run `moves`; each move's result and the final observation y. By hand:
    a callback makes the control flow run every update itself, where without one MuJoCo runs windows of them."""
    with lacectl.make_system("mujoco", scene) as s:
        s.reset(lacectl.load_condition_set("benchmark")[condition])
        results = [s.move(m, callback=(lambda system: None) if by_hand else None) for m in moves]
        return results, s.observe().y, s.sim_time()


def _same_runs(scene, moves):
    (fast, y_fast, t_fast), (slow, y_slow, t_slow) = _moves(scene, moves, False), _moves(scene, moves, True)
    assert np.array_equal(y_fast, y_slow) and t_fast == t_slow
    for a, b in zip(fast, slow):
        assert (a.settled, a.diverged, a.reason, a.duration, a.max_contacts) == (
            b.settled, b.diverged, b.reason, b.duration, b.max_contacts)
        assert a.max_grip_force == pytest.approx(b.max_grip_force, rel=1e-9, abs=1e-9)   # summed in another order
        assert a.max_joint_excess == b.max_joint_excess
    return fast


def test_a_move_run_in_windows_is_bitwise_the_move_run_update_by_update():
    """The lift: the fingers reach the laces and settle; windows of updates in MuJoCo end where the control flow,
    update by update, ends, with the same state, contacts, forces and joint excess."""
    fast = _same_runs(SceneConfig(), LIFT)
    assert all(r.settled for r in fast) and max(r.max_grip_force for r in fast) > 0


def test_a_window_the_screen_would_stop_is_replayed_and_judged_update_by_update():
    """sim.max_speed at 0.05 m/s: the grippers' own travel (0.1 m/s) trips the divergence screen inside a window; the
    run ends at the same update, for the same reason, as update by update."""
    scene = SceneConfig()
    scene.sim.max_speed = 0.05
    fast = _same_runs(scene, LIFT[:1])
    assert fast[0].diverged and "diverged: speed" in fast[0].reason


def test_a_window_whose_contact_sensor_is_full_is_judged_update_by_update(monkeypatch):
    """With one contact point per gripper-lace sensor, every window where a gripper touches a lace at two is replayed
    and judged by the control flow: the same forces and state as update by update."""
    import lacectl_mujoco.system as backend
    monkeypatch.setattr(backend, "PAIR_CONTACTS", 1)
    fast = _same_runs(SceneConfig(), LIFT)
    assert max(r.max_grip_force for r in fast) > 0


def test_a_mujoco_warning_in_a_window_ends_the_run_where_update_by_update_does():
    scene = SceneConfig()
    scene.controller.kp, scene.controller.force_limit = 1e10, 1e14
    fast = _same_runs(scene, LIFT[:1])
    assert fast[0].diverged and "MuJoCo warning" in fast[0].reason
