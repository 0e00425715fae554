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


# ---------------------------------------------------------------------------- factories
@pytest.fixture
def make_bilayer():
    """``make_bilayer(n, seed, **params)``: the initial :class:`~hitgeom.sim.State` of a run of
    ``SimParams(n=n, **params)`` (by default a maximally segregated bilayer of Poisson points,
    two flat interfaces), the state :class:`~hitgeom.sim.Simulation` starts from with that seed."""
    from hitgeom.sim import SimParams, initial_state

    def make(n: int = 64, seed: int = 0, **params):
        return initial_state(SimParams(n=n, **params), seed=seed)

    return make


@pytest.fixture
def make_tissue(make_bilayer):
    """``make_tissue(n, seed, **params)``: the exact :class:`~hitgeom.measure.Tissue` of
    ``make_bilayer(n, seed, **params)`` (types "A" below, "B" above)."""
    from hitgeom.geometry import tessellate
    from hitgeom.measure import Tissue

    def make(n: int = 216, seed: int = 0, **params):
        s = make_bilayer(n, seed, **params)
        return Tissue.from_tessellation(tessellate(s.positions, s.box), s.types)

    return make


@pytest.fixture
def saved_figures(monkeypatch):
    """Every matplotlib figure saved while the test runs, by the file name it was saved under
    (a temporary name of an atomic write, ``.NAME.tmp-PID``, counts as NAME): figure tests
    check what is drawn on the axes, not that a file was written."""
    import re
    from pathlib import Path

    from matplotlib.figure import Figure

    saved = {}
    original = Figure.savefig

    def savefig(self, fname, *args, **kwargs):
        name = Path(fname).name if isinstance(fname, (str, Path)) else str(fname)
        saved[re.sub(r"^\.(.+)\.tmp-\d+$", r"\1", name)] = self
        return original(self, fname, *args, **kwargs)

    monkeypatch.setattr(Figure, "savefig", savefig)
    return saved


# ---------------------------------------------------------------------------- markers
#: the tests of hitgeom's numba kernels (geometry engines, dynamics, label smoothing): the
#: subset :mod:`tests.test_boundscheck` reruns with numba's bounds checking on
KERNEL_TESTS = ("tests/geometry/", "tests/sim/test_dynamics.py", "tests/measure/test_labels.py")


def pytest_collection_modifyitems(config, items):
    root = config.rootpath
    for item in items:
        rel = item.path.relative_to(root).as_posix() if item.path.is_relative_to(root) else ""
        if rel.startswith(KERNEL_TESTS):
            item.add_marker(pytest.mark.kernels)
