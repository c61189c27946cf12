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
