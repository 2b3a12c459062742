from collections.abc import Iterator

import pytest
from hypothesis import HealthCheck, settings

# Random grasps are a few dozen numbers each; CI machines are shared and slow.
settings.register_profile(
    "graspopt",
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.large_base_example, HealthCheck.data_too_large],
    derandomize=False,
)
settings.load_profile("graspopt")


@pytest.fixture(scope="module")
def server() -> Iterator[str]:
    """A real ``graspopt serve`` on a free loopback port, one per test module."""
    from tests import servers

    proc, url = servers.start()
    yield url
    proc.terminate()
    proc.wait(timeout=10)
