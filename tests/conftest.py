from collections.abc import Iterator

import pytest
from hypothesis import HealthCheck, settings
from hypothesis.database import DirectoryBasedExampleDatabase

# Random grasps are a few dozen numbers each; CI machines are shared and slow.
_QUIET = [HealthCheck.too_slow, HealthCheck.large_base_example, HealthCheck.data_too_large]
# make test: every run draws the same cases (each test's from a hash of its source), so the suite's
# verdict is the same on every machine and every run; a case that fails is failed by every run.
settings.register_profile("graspopt", deadline=None, suppress_health_check=_QUIET, derandomize=True)
# make fuzz (tests/fuzz.py): new cases on every pass, failures kept in .hypothesis/ and replayed
# first by the next pass; a find becomes a regression case as an @example of its test.
settings.register_profile(
    "fuzz",
    deadline=None,
    suppress_health_check=_QUIET,
    derandomize=False,
    database=DirectoryBasedExampleDatabase(".hypothesis/fuzz"),
    print_blob=True,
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
