import numpy as np
import pytest
from hypothesis import HealthCheck, settings

settings.register_profile(
    "hitgeom", deadline=None, max_examples=25, suppress_health_check=[HealthCheck.too_slow]
)
settings.load_profile("hitgeom")


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


@pytest.fixture(autouse=True, scope="session")
def _private_cache(tmp_path_factory):
    """Label-path calibrations computed by the tests go to a cache of the test session, not the
    user's (the shipped table's precomputed resolutions are read from the package)."""
    import os

    old = os.environ.get("HITGEOM_CACHE")
    os.environ["HITGEOM_CACHE"] = str(tmp_path_factory.mktemp("hitgeom-cache"))
    yield
    if old is None:
        os.environ.pop("HITGEOM_CACHE", None)
    else:
        os.environ["HITGEOM_CACHE"] = old


@pytest.fixture(autouse=True, scope="session")
def _compiled_kernels():
    """A cold numba cache (a fresh install) is compiled once, silently, before the tests: the
    commands' stderr then holds what the commands say, not the one-time compile line."""
    from hitgeom.cli.warmup import ensure_compiled

    ensure_compiled(quiet=True)
