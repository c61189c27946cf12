"""What every ShoeSystem backend must do, with its real physics and short rollouts: lacectl.conformance's checks,
one test per check and backend (`lacectl.available_backends()`); see docs/writing-a-backend.md. Then the checks
themselves: they run on a backend given by its class, fail where a backend breaks the contract, and say which."""
import pytest

from lacectl.conformance import CHECKS, BackendUnderTest, ConformanceError, check_backend
from lacectl.sim.system import ShoeSystem

pytestmark = pytest.mark.slow       # every check on every engine: minutes


@pytest.mark.parametrize("check", list(CHECKS))
def test_conformance(subject, check):
    assert check_backend(subject, checks=[check]) == [check]


# --- the checks, checked on PyBullet (the fastest build) ------------------------------------------------------------

def test_a_backend_outside_the_registry_runs_the_checks_by_its_class():
    from lacectl_pybullet.system import PyBulletShoeSystem

    class Outside(PyBulletShoeSystem):
        """A backend some other package ships, not registered here."""
    assert check_backend(Outside, checks=["registered_and_describes_itself", "point_on_lace"]) == [
        "registered_and_describes_itself", "point_on_lace"]


def test_a_backend_that_breaks_the_contract_fails_the_check_that_says_so():
    """A place_lace that leaves the anchors where they were fails initial_conditions_move_the_laces, and only it."""
    import numpy as np
    from lacectl_pybullet.system import PyBulletShoeSystem

    class AnchorsStay(PyBulletShoeSystem):
        def place_lace(self, arm, offsets, rest):
            super().place_lace(arm, np.zeros(6), rest)
    with pytest.raises(ConformanceError) as e:
        check_backend(AnchorsStay, checks=["point_on_lace", "initial_conditions_move_the_laces"])
    assert list(e.value.failures) == ["initial_conditions_move_the_laces"]
    assert "initial_conditions_move_the_laces: AssertionError: condition 2 moved the keypoints up to 0" in str(e.value)


def test_a_backend_missing_an_engine_hook_is_refused_naming_it():
    """The contract is abstract: a backend with every method but advance() cannot be built, and the check says why."""
    def stub(*args, **kwargs):
        return None
    Incomplete = type("Incomplete", (ShoeSystem,), dict.fromkeys(ShoeSystem.__abstractmethods__ - {"advance"}, stub))
    assert Incomplete.__abstractmethods__ == {"advance"}
    with pytest.raises(ConformanceError, match=r"registered_and_describes_itself: TypeError: Can't instantiate "
                                               r"abstract class Incomplete .*abstract method '?advance"):
        check_backend(Incomplete, checks=["registered_and_describes_itself"])


def test_the_hooks_are_the_public_contract():
    """One place a newcomer reads: every engine hook and state method is public and documented on ShoeSystem."""
    assert ShoeSystem.__abstractmethods__ == {
        "restore_world", "place_lace", "lace_joint_positions", "scale_lace_velocities", "place_grippers",
        "apply_setpoints", "advance", "gripper_speeds_squared", "divergence", "info", "lace_links",
        "gripper_state", "contacts", "gripper_lace_contacts", "gripper_lace_forces", "penetration", "save_state",
        "restore_state", "render"}
    for name in ShoeSystem.__abstractmethods__ | {"begin_run", "divergence_screen", "close"}:
        assert getattr(ShoeSystem, name).__doc__, name


def test_unknown_checks_and_backends_are_refused_naming_them():
    with pytest.raises(ValueError, match="checks: unknown check 'fly'; known: registered_and_describes_itself, "):
        check_backend("pybullet", checks=["fly"])
    with pytest.raises(Exception, match="unknown backend 'gazebo'"):
        BackendUnderTest("gazebo")
    with pytest.raises(TypeError, match="backend = 3: expected a registered backend's name or a ShoeSystem factory"):
        BackendUnderTest(3)
