"""The HCP toy: two hexagonal interfacial layers slid from HCP to stacked registry."""

import numpy as np
import pytest

from hitgeom.paper.toy import hcp


def test_setup_unit_volume_layers_and_buffer():
    st = hcp.hcp_setup((3, 2), n_buffer=48, seed=1)
    assert isinstance(st, hcp.HCPSetup) and st.h == 1.0 and st.l0 == hcp.L0
    assert len(st.points) == 72 and np.isclose(st.box.prod(), 72.0)
    assert len(st.lower) == len(st.upper) == 12
    assert (st.types[st.lower] == 0).all() and (st.types[st.upper] == 1).all()
    z = st.points[:, 2]
    zl, zu = z[st.lower][0], z[st.upper][0]
    np.testing.assert_allclose(zu - zl, 1.0)
    zb = z[st.buffer]
    assert (np.minimum(np.abs(zb - zl), np.abs(zb - zu)) >= 0.5).all()
    np.testing.assert_allclose(np.linalg.norm(hcp.HOLLOW), hcp.L0)
    assert len(hcp.wedge_offsets(4)) == 10


@pytest.fixture(scope="module")
def scan():
    # buffer relaxed once (HCP registry), not per offset: fast and deterministic
    return hcp.hcp_layer_scan(0.1, [0.0, 0.5, 1.0], s0=5.5, relax=False, max_eval=10)


def test_scan_geometry_and_energy_identity(scan):
    np.testing.assert_allclose(scan["registry_measured"], scan["registry"], atol=1e-9)
    np.testing.assert_allclose(scan["energy"], scan["shape_energy"] + 0.1 * scan["shared_area"],
                               rtol=1e-12)
    # stacked layers share one unit hexagon per cell; the HCP position shares more
    np.testing.assert_allclose(scan["shared_area"].iloc[-1], 12.0, rtol=1e-9)
    a = scan["shared_area"].to_numpy()
    assert a[0] > a[1] > a[2]


def test_large_tension_prefers_the_stacked_registry(scan):
    gs = hcp.hcp_ground_state_registry([0.0001, 3.0], s0s=(5.5,), scans=scan)
    assert gs["registry"].iloc[-1] == 1.0
    assert set(gs["s0"]) == {5.5}


@pytest.mark.slow
def test_relaxed_buffer_lowers_the_energy():
    kw = {"s0": 5.4, "max_eval": 60}
    fixed = hcp.hcp_layer_scan(0.0, [0.5], relax=False, **kw)
    relaxed = hcp.hcp_layer_scan(0.0, [0.5], relax="shape", **kw)
    assert relaxed["energy"].iloc[0] <= fixed["energy"].iloc[0] + 1e-12


def test_bad_arguments_are_refused():
    with pytest.raises(ValueError, match="relax"):
        hcp.hcp_layer_scan(0.1, [0.0], relax="partly")
    with pytest.raises(ValueError, match="too thin"):
        hcp.hcp_setup((3, 2), n_buffer=0)
