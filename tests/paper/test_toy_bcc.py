"""The BCC toy: a string of truncated octahedra sliding past the string below."""

import dataclasses

import numpy as np
import pandas as pd
import pytest

from hitgeom.paper.toy import bcc
from hitgeom.paper.toy._registry_scan import classify_minima


@pytest.fixture(scope="module")
def rigid():
    return bcc.bcc_string_scan(0.0, np.linspace(0.0, 1.0, 21))


def test_setup_is_unit_volume_bcc_with_strings_of_nearest_neighbours():
    st = bcc.bcc_string_setup((2, 2, 3))
    assert len(st.points) == 48 and np.isclose(st.box.prod(), 48.0)
    assert len(st.sliders) == len(st.across) == 2
    assert set(st.types[st.sliders]) == {1} and set(st.types[st.across]) == {0}
    assert st.types.sum() == 24
    np.testing.assert_allclose(st.l0, 2 ** (1 / 3) / np.sqrt(2))
    # the string is its own face (the cells whose registry is read); it slides along x
    assert isinstance(st, bcc.SlideSetup) and st.construction == "string" and st.n_slip == 1
    np.testing.assert_array_equal(st.face, st.sliders)
    np.testing.assert_array_equal(st.axis, [1.0, 0.0, 0.0])
    with pytest.raises(dataclasses.FrozenInstanceError):
        st.l0 = 1.0
    with pytest.raises(ValueError):
        bcc.bcc_string_setup((2, 2, 2))


def test_bcc_position_is_the_exact_truncated_octahedron(rigid):
    r0 = rigid.iloc[0]
    s0 = bcc.S0
    assert r0["registry"] == 0.0 and abs(r0["registry_measured"]) < 1e-12
    np.testing.assert_allclose(r0["shape_energy"], 48 * (bcc.BCC_SHAPE_INDEX - s0) ** 2, rtol=1e-6)
    # each sliding cell shares one hexagon with each of its two neighbours in the string below
    np.testing.assert_allclose(r0["shared_area"], 2 * 2 * bcc.HEXAGON_AREA, rtol=1e-12)
    inter = bcc.bcc_string_scan(0.0, [0.0], tension="interface").iloc[0]
    # plus the hexagons with the two neighbouring rows and the square with the layer below
    np.testing.assert_allclose(inter["shared_area"], 2 * (4 * bcc.HEXAGON_AREA + bcc.SQUARE_AREA),
                               rtol=1e-12)
    np.testing.assert_allclose(bcc.HEXAGON_AREA, 1.5 * np.sqrt(3) * (2 ** (1 / 3) / (2 * np.sqrt(2))) ** 2)


def test_energy_is_shape_plus_sigma_area_and_registry_is_the_imposed_slide():
    sc = bcc.bcc_string_scan(2.5, [0.0, 0.3, 0.8])
    np.testing.assert_allclose(sc["energy"], sc["shape_energy"] + 2.5 * sc["shared_area"], rtol=1e-12)
    np.testing.assert_allclose(sc["interfacial_energy"], 2.5 * sc["shared_area"], rtol=1e-12)
    np.testing.assert_allclose(sc["registry_measured"], sc["registry"], atol=1e-9)
    assert (sc["string_shape_energy"] <= sc["shape_energy"] + 1e-15).all()


def test_rigid_scan_is_even_about_both_lattice_positions_and_periodic():
    r = np.array([0.3, -0.3, 1.7, 2.3, 0.9, 1.1])
    sc = bcc.bcc_string_scan(1.0, r, tension="interface")
    e, a = sc["energy"].to_numpy(), sc["shared_area"].to_numpy()
    for i, j in [(0, 1), (0, 2), (0, 3), (4, 5)]:
        np.testing.assert_allclose(e[i], e[j], rtol=1e-9)
        np.testing.assert_allclose(a[i], a[j], rtol=1e-9)
    np.testing.assert_allclose(sc["registry"], [0.3, 0.3, 0.3, 0.3, 0.9, 0.9], atol=1e-12)


def test_strip_area_grows_and_interface_area_shrinks_with_registry(rigid):
    inter = bcc.bcc_string_scan(0.0, [0.0, 1.0], tension="interface")["shared_area"].to_numpy()
    assert rigid["shared_area"].iloc[-1] > rigid["shared_area"].iloc[0] + 0.1
    assert inter[1] < inter[0] - 0.5
    # the shape energy is minimal at the BCC position
    assert rigid["shape_energy"].idxmin() == 0


def test_classify_minima_on_synthetic_curves():
    x = np.linspace(-1.0, 1.0, 41)
    parab = pd.DataFrame({"registry": x, "energy": 3.0 * (x - 0.013) ** 2, "sigma": 1.0})
    cusp = pd.DataFrame({"registry": x, "energy": 0.7 * np.abs(x) + 0.2 * x ** 2, "sigma": 2.0})
    m = classify_minima(pd.concat([parab, cusp]), mirror=())
    assert list(m["kind"]) == ["parabolic", "cusp"]
    np.testing.assert_allclose(m["stiffness"].iloc[0], 6.0, rtol=1e-6)  # d2E/dx2
    np.testing.assert_allclose(m["restoring_force"].iloc[1], 0.7, rtol=0.05)
    assert np.isnan(m["restoring_force"].iloc[0]) and np.isnan(m["stiffness"].iloc[1])
    assert m["is_global"].all()
    # at the mirror ends: a parabola at x = 0, a one-sided |1 - x| at x = 1
    xh = x[20:]
    half = pd.DataFrame({"registry": xh, "energy": np.minimum(2 * xh ** 2, 0.3 + 0.7 * (1 - xh)),
                         "sigma": 1.0})
    m2 = classify_minima(half, mirror=(0.0, 1.0))
    assert list(m2["registry"]) == [0.0, 1.0] and list(m2["kind"]) == ["parabolic", "cusp"]
    np.testing.assert_allclose(m2["stiffness"].iloc[0], 4.0, rtol=1e-6)
    np.testing.assert_allclose(m2["restoring_force"].iloc[1], 0.7, rtol=1e-6)
    assert list(m2["is_global"]) == [True, False]
    assert classify_minima(half, mirror=()).empty  # without the symmetry the ends are not minima
    two = pd.DataFrame({"registry": x, "energy": np.minimum((x + 0.5) ** 2, 0.1 + np.abs(x - 0.6)),
                        "sigma": 0.0})
    m3 = classify_minima(two, mirror=())
    assert list(m3["kind"]) == ["parabolic", "cusp"] and list(m3["is_global"]) == [True, False]


def test_ground_state_registry_rigid_interface_jumps():
    gs = bcc.ground_state_registry([0.001, 0.5, 1.0, 3.0, 4.0], tension="interface",
                                   registry=np.linspace(0, 1, 21))
    assert gs["registry"].iloc[0] == 0.0  # shape preference wins at low tension
    assert gs["registry"].iloc[-1] == 1.0  # registered at high tension
    assert np.isfinite(gs.attrs["sigma_c"]) and 1.0 < gs.attrs["sigma_c"] <= 3.0
    # the strip tension alone never registers the string (its area grows with R)
    gs2 = bcc.ground_state_registry([0.5, 4.0], registry=np.linspace(0, 1, 11))
    assert (gs2["registry"] == 0.0).all() and np.isnan(gs2.attrs["sigma_c"])


@pytest.mark.slow
def test_relaxed_energy_never_exceeds_the_rigid_one():
    r = [0.0, 0.4, 0.9]
    rig = bcc.bcc_string_scan(1.0, r, tension="interface")
    full = bcc.bcc_string_scan(1.0, r, tension="interface", relax="full", max_eval=150)
    shape = bcc.bcc_string_scan(1.0, r, tension="interface", relax="shape", max_eval=150)
    assert (full["energy"].to_numpy() <= rig["energy"].to_numpy() + 1e-12).all()
    assert (shape["shape_energy"].to_numpy() <= rig["shape_energy"].to_numpy() + 1e-12).all()
    # the BCC lattice is already relaxed
    np.testing.assert_allclose(shape["shape_energy"].iloc[0], rig["shape_energy"].iloc[0], rtol=1e-9)


def test_bad_arguments_are_refused():
    with pytest.raises(ValueError, match="tension"):
        bcc.bcc_string_scan(1.0, [0.0], tension="everything")
    with pytest.raises(ValueError, match="relax"):
        bcc.bcc_string_scan(1.0, [0.0], relax="partly")
