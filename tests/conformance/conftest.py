"""The conformance suite runs against every registered backend: a new backend passes it to count."""
import pytest

import lacectl
from lacectl.conformance import BackendUnderTest

BACKENDS = sorted(lacectl.available_backends())


@pytest.fixture(scope="session", params=BACKENDS)
def backend(request):
    return request.param


@pytest.fixture(scope="session")
def subject(backend):
    """One shoe per backend for the whole session: reset() between checks is the point."""
    b = BackendUnderTest(backend)
    yield b
    b.close()
