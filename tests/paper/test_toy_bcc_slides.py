"""The BCC toy's layer and block slides: exact geometry at the lattice positions, the symmetry of
E(R), the kink at R = 1, the relaxed variants and the ground states."""

import numpy as np
import pytest

from hitgeom.geometry import tessellate
from hitgeom.paper.toy import bcc, bcc_slides, one_sided_slopes

A = bcc.A_CUBIC
HEX, SQ = bcc.HEXAGON_AREA, bcc.SQUARE_AREA


def _slid(construction, r):
    st = bcc_slides.bcc_slide_setup(construction)
    p = st.points.copy()
    p[st.sliders, 0] -= r * st.l0
    return st, tessellate(p, st.box)


def test_setup_marks_the_first_upper_layer_or_the_upper_half():
    lay = bcc_slides.bcc_slide_setup("layer")
    blk = bcc_slides.bcc_slide_setup("block")
    assert len(lay.points) == 48 and len(lay.sliders) == 8 and lay.n_slip == 1
    np.testing.assert_allclose(lay.points[lay.sliders, 2], 0.5 * A)
    np.testing.assert_allclose(lay.points[lay.across, 2], 0.0, atol=1e-12)
    assert set(lay.types[lay.sliders]) == {1} and set(lay.types[lay.across]) == {0}
    assert len(blk.sliders) == 24 and (blk.types[blk.sliders] == 1).all() and blk.n_slip == 2
    np.testing.assert_allclose(np.unique(blk.points[blk.across, 2]), [0.0, 2.0 * A], atol=1e-12)
    assert isinstance(lay, bcc.SlideSetup) and (lay.construction, blk.construction) == ("layer", "block")
    np.testing.assert_array_equal(lay.face, lay.sliders)
    np.testing.assert_array_equal(blk.face, lay.face)  # the block's first layer faces the interface
    with pytest.raises(ValueError, match="construction"):
        bcc_slides.bcc_slide_setup("string")


@pytest.mark.parametrize("construction", ["layer", "block"])
@pytest.mark.parametrize("r", [0.0, 2.0])
def test_at_R0_and_its_period_R2_the_slide_is_the_exact_bcc_crystal(construction, r):
    """Every cell the truncated octahedron (volume 1, s = 5.314740); the tensed areas are whole
    numbers of its hexagons and squares."""
    st, t = _slid(construction, r)
    np.testing.assert_allclose(t.volumes, 1.0, rtol=1e-12)
    np.testing.assert_allclose(t.areas, bcc.BCC_SHAPE_INDEX, rtol=1e-12)
    scan = bcc_slides.bcc_slide_scan(0.0, [r], construction=construction, tension="strip").iloc[0]
    inter = bcc_slides.bcc_slide_scan(0.0, [r], construction=construction, tension="interface").iloc[0]
    if construction == "layer":  # 4 hexagons down per sliding cell; plus its square two layers down
        strip, interface = 8 * 4 * HEX, 8 * (4 * HEX + SQ)
    else:  # two interfaces: 8 x 4 hexagons and 8 squares (to the layers two away) across each
        strip, interface = 2 * (32 * HEX + 8 * SQ), 2 * (32 * HEX + 16 * SQ)
    np.testing.assert_allclose([scan["shared_area"], inter["shared_area"]], [strip, interface], rtol=1e-12)
    np.testing.assert_allclose(scan["shape_energy"], 48 * (bcc.BCC_SHAPE_INDEX - bcc.S0) ** 2, rtol=1e-9)
    assert abs(scan["registry_measured"]) < 1e-12 and scan["registry"] == 0.0


def test_at_R1_the_sliding_layer_is_square_prisms():
    """Straight above the layer below, each sliding cell is the prism a x a x a/2: volume 1,
    area 4 a^2 (s = 4 2^(2/3)), its whole bottom face a^2 shared with the cell below."""
    st, t = _slid("layer", 1.0)
    sl = st.sliders
    np.testing.assert_allclose(t.volumes[sl], 1.0, rtol=1e-12)
    np.testing.assert_allclose(t.areas[sl], bcc_slides.PRISM_AREA, rtol=1e-12)
    np.testing.assert_allclose(bcc_slides.PRISM_AREA, 4 * 2 ** (2 / 3), rtol=1e-15)
    np.testing.assert_allclose(t.volumes.sum(), st.box.prod(), rtol=1e-12)
    row = bcc_slides.bcc_slide_scan(0.0, [1.0]).iloc[0]
    np.testing.assert_allclose(row["shared_area"], 8 * bcc_slides.PRISM_FACE, rtol=1e-12)
    np.testing.assert_allclose(row["slider_shape_energy"], 8 * (bcc_slides.PRISM_AREA - bcc.S0) ** 2, rtol=1e-12)
    assert row["registry"] == 1.0 and abs(row["registry_measured"] - 1.0) < 1e-12


@pytest.mark.parametrize("construction", ["layer", "block"])
def test_energy_is_even_about_R0_and_R1_with_period_2(construction):
    r = np.array([0.3, -0.3, 1.7, 2.3, 0.85, 1.15])
    sc = bcc_slides.bcc_slide_scan(1.5, r, construction=construction, tension="interface")
    for col in ("energy", "shared_area", "shape_energy"):
        x = sc[col].to_numpy()
        for i, j in [(0, 1), (0, 2), (0, 3), (4, 5)]:
            np.testing.assert_allclose(x[i], x[j], rtol=1e-9)
    np.testing.assert_allclose(sc["registry"], [0.3, 0.3, 0.3, 0.3, 0.85, 0.85], atol=1e-12)
    np.testing.assert_allclose(sc["energy"], sc["shape_energy"] + 1.5 * sc["shared_area"], rtol=1e-12)


def test_the_layer_slide_has_a_kink_at_R1_and_a_smooth_minimum_at_R0():
    """One-sided slopes of the shared area: finite at R = 1 as h -> 0 (converging like h), zero
    like h at R = 0; with the shape energy's slope they put the cusp minimum at R = 1 from
    sigma = 3.73."""
    steps = (1e-2, 1e-3, 1e-4, 1e-5)
    fine = np.concatenate([[0.0, 1.0], steps, 1.0 - np.asarray(steps)])
    k = one_sided_slopes(bcc_slides.bcc_slide_scan(0.0, fine, tension="interface"), steps).set_index(["end", "h"])
    s1 = k.loc[1.0, "area_slope"].to_numpy()
    assert (s1 > 15.0).all()
    d = np.abs(np.diff(s1))
    assert d[-1] < 1e-3 * s1[-1] and (d[1:] < 0.2 * d[:-1]).all()  # converges, first order in h
    np.testing.assert_allclose(s1[-1], 15.697, atol=2e-3)
    s0 = np.abs(k.loc[0.0, "area_slope"].to_numpy())
    np.testing.assert_allclose(s0[1:] / s0[:-1], 0.1, rtol=0.05)  # ~ h: smooth
    shape1 = k.loc[1.0, "shape_slope"].to_numpy()
    np.testing.assert_allclose(-shape1[-1] / s1[-1], 3.7294, atol=1e-3)


def test_relaxed_slide_holds_the_sliders_and_the_mean_of_the_rest():
    st = bcc_slides.bcc_slide_setup("layer")
    rig = bcc_slides.bcc_slide_scan(0.0, [0.0, 0.3], tension="interface")
    rel = bcc_slides.bcc_slide_scan(0.0, [0.0, 0.3], tension="interface", relax="shape", max_eval=400)
    assert (rel["shape_energy"].to_numpy() <= rig["shape_energy"].to_numpy() + 1e-12).all()
    assert rel["shape_energy"].iloc[1] < 0.7 * rig["shape_energy"].iloc[1]
    np.testing.assert_allclose(rel["shape_energy"].iloc[0], rig["shape_energy"].iloc[0], rtol=1e-9)
    assert rel["converged"].all()
    # the cells across the slip plane follow part of the way, so the measured registry lags
    assert 0.0 < rel["registry_measured"].iloc[1] < 0.3 - 0.02
    from hitgeom.paper.toy._registry_scan import relax_constrained

    p = st.points.copy()
    p[st.sliders, 0] -= 0.3 * st.l0
    free = np.ones_like(p, bool)
    free[st.sliders] = False
    a, b = np.zeros(48, bool), st.types == 0
    a[st.sliders] = True
    res = relax_constrained(p, st.box, free, a, b, s0=bcc.S0, sigma=0.0, max_eval=400, hold_mean=(0, 1))
    d = res.points - p
    d -= st.box * np.round(d / st.box)
    np.testing.assert_allclose(d[st.sliders], 0.0, atol=1e-12)
    np.testing.assert_allclose(d[~a, :2].mean(axis=0), 0.0, atol=1e-12)
    assert np.abs(d[~a]).max() > 1e-3


def test_rigid_layer_ground_state_parabolic_branch_then_a_jump_and_the_block_registers_continuously():
    sig = [0.001, 1.0, 1.75, 2.25, 4.0]
    lay = bcc.ground_state_registry(sig, scan=bcc_slides.bcc_slide_scan(0.0, np.linspace(0, 1, 41),
                                                                         tension="interface"))
    r = lay.set_index("sigma")["registry"]
    assert r[0.001] == 0.0 and 0.1 < r[1.0] < 0.4 and r[1.75] < 0.4 and r[2.25] > 0.75 and r[4.0] == 1.0
    assert 1.75 < lay.attrs["sigma_c"] <= 2.25
    blk = bcc.ground_state_registry(np.arange(0.1, 1.31, 0.1), scan=bcc_slides.bcc_slide_scan(
        0.0, np.linspace(0, 1, 41), construction="block", tension="all"))
    rb = blk["registry"].to_numpy()
    assert (np.diff(rb) >= 0).all() and np.abs(np.diff(rb)).max() < 0.2 and rb[-1] == 1.0


def test_bad_arguments_are_refused():
    with pytest.raises(ValueError, match="tension"):
        bcc_slides.bcc_slide_scan(1.0, [0.0], tension="everything")
    with pytest.raises(ValueError, match="relax"):
        bcc_slides.bcc_slide_scan(1.0, [0.0], relax="partly")
