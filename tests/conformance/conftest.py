"""The conformance suite runs against every registered backend: a new backend passes it to count."""
import pytest

import lacectl
from lacectl.controllers.demonstration import Demonstration

BACKENDS = sorted(lacectl.available_backends())


@pytest.fixture(scope="session", params=BACKENDS)
def backend(request):
    return request.param


@pytest.fixture(scope="session")
def system(backend):
    """One shoe per backend for the whole session: reset() between tests is the point."""
    s = lacectl.make_system(backend)
    yield s
    s.close()


@pytest.fixture(scope="session")
def demo(backend):
    return Demonstration.load(f"{backend}-open-loop")
