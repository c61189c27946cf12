import pytest

import lacectl
from lacectl.controllers.demonstration import Demonstration


@pytest.fixture(scope="session")
def system():
    """One PyBullet shoe for the whole session: reset() between tests is the point."""
    s = lacectl.make_system("pybullet")
    yield s
    s.close()


@pytest.fixture(scope="session")
def demo():
    return Demonstration.load("pybullet-open-loop")


@pytest.fixture(scope="session")
def stage1():
    """The MuJoCo stage-1 demonstration (about 0.2 s), with the poses between moves kept (for replays and files)."""
    s = lacectl.make_system("mujoco")
    traj = lacectl.run_demonstration(s, stage=1, pose_every=0.1)
    s.close()
    return traj
