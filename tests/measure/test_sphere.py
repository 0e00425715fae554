"""A tense sphere measured on the exact tessellation and on its rasterisation.

The state (``tests/data/sphere_1024.npz``, provenance in ``tests/data/README.md``) is a sphere of
133 type-1 cells (radius 3.17 l0) inside type 0, N = 1024, s0 = 5.5, sigma = 1, after 20000
steps of the calibration's dynamics. It is rasterised at 12 voxels per l0 with z spacing 2x, as
``benchmarks/validate_estimate.py`` and ``benchmarks/validate_sphere.py`` do, once with the sphere
in the middle of the stack and once shifted a quarter box in z, so that the stack's z faces cut
through the sphere (as an aggregate partly outside the image would be).

Measured on this state (labels - exact, on the cells both paths count): s_boundary -0.045 to
-0.048, s_bulk -0.006 to -0.010, nematic order < 0.01, elongation -0.006 to -0.007, registry
+0.005 (centred) and -0.012 (cut), Delta z +0.001 / +0.008; the mean observable facet area
-0.32 to -0.38 l0^2 (flat, grid-aligned bilayers: -0.01 to -0.04): where facets are tilted to
the voxel grid, staircases at triple lines make contacts of ~0.07 l0^2 between cells whose exact
facet is ~0.007 l0^2 or absent, just above a_min. That is voxelisation, not a defect: the
calibration seen through the label path (flat bilayers viewed at the sphere's mixture of
orientations) shows the same bias, which is how an estimate takes it into account.
"""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from hitgeom import data, measure
from hitgeom.geometry import tessellate
from hitgeom.measure import signatures as sig
from hitgeom.measure.bootstrap import signature_samples

STATE = Path(__file__).parents[1] / "data" / "sphere_1024.npz"

#: |labels - exact| allowed per signature. The label path's cell surfaces are ~0.8 % low where
#: facets are tilted to the voxel grid (staircases at their edges), hence the s_boundary bound;
#: s_bulk compares different cells (the label path leaves out the cells on the stack's faces);
#: registry 0.025 fails a partner rule that lets a cell whose largest contact is excluded
#: stand in its next neighbour (-0.048 on the cut sphere).
TOLERANCE = {"s_boundary": 0.08, "s_bulk": 0.04, "nematic_order": 0.02, "elongation": 0.015,
             "registry": 0.025, "delta_z": 0.015}
#: the same on the cells both paths count (s_bulk then compares the same cells)
TOLERANCE_SAME_CELLS = {**TOLERANCE, "s_bulk": 0.02}


@pytest.fixture(scope="module", params=["centred", "cut"])
def paths(request):
    with np.load(STATE) as d:
        pts, types, box = d["positions"], d["types"].astype(int), d["box"]
    exact = measure.Tissue.from_tessellation(tessellate(pts, box), types)
    if request.param == "centred":
        ang = 2 * np.pi * pts[types == 1] / box
        centre = np.arctan2(np.sin(ang).mean(axis=0), np.cos(ang).mean(axis=0)) / (2 * np.pi) * box
        shift = box / 2 - centre
    else:
        shift = np.array([0.0, 0.0, 0.25]) * box
    labels, spacing = data.rasterize(np.mod(pts + shift, box), box, voxels_per_l0=12, z_factor=2)
    tmap = pd.Series(np.array(["A", "B"])[types], index=np.arange(1, len(pts) + 1))
    lab = measure.from_labels(labels, spacing, types=tmap, unit="l0", smoothing=0)
    return request.param, exact, lab


def test_the_sphere_is_a_sphere(paths):
    name, exact, lab = paths
    counts = signature_samples(exact, n_boot=0)[2]
    assert counts["n_interface_cells"] > 200
    if name == "cut":  # the stack's faces cut through the sphere
        flags = sig.interface_cells(lab)
        het, _, fi, fj = sig._heterotypic(lab)
        assert flags["excluded"].to_numpy()[np.concatenate([fi[het], fj[het]])].sum() > 20


def test_signatures_agree(paths):
    """The estimator's inputs, signature by signature, on both paths."""
    name, exact, lab = paths
    ve = signature_samples(exact, n_boot=0)[0]
    vl = signature_samples(lab, n_boot=0)[0]
    for k, tol in TOLERANCE.items():
        assert abs(vl[k] - ve[k]) < tol, f"{name}: {k} labels {vl[k]:.4f} exact {ve[k]:.4f}"


def _by_label(table, exact):
    t = table.set_index("label")
    if exact:
        t.index = t.index + 1
    return t


def test_signatures_agree_cell_by_cell(paths):
    """On the cells both paths count as interface (or bulk) cells."""
    name, exact, lab = paths
    fe, fl = _by_label(sig.interface_cells(exact), True), _by_label(sig.interface_cells(lab), False)
    inter = fl.index[fl["interface"] & fe["interface"].reindex(fl.index, fill_value=False)]
    bulk = fl.index[fl["bulk"] & fe["bulk"].reindex(fl.index, fill_value=False)]
    assert len(inter) > 150
    got = {}
    se, sl = _by_label(sig.shape_index(exact), True), _by_label(sig.shape_index(lab), False)
    got["s_boundary"] = (sl.loc[inter, "shape_index"].mean(), se.loc[inter, "shape_index"].mean())
    got["s_bulk"] = (sl.loc[bulk, "shape_index"].mean(), se.loc[bulk, "shape_index"].mean())
    oe, ol = _by_label(sig.orientation(exact), True), _by_label(sig.orientation(lab), False)
    got["nematic_order"] = (ol.loc[inter, "nematic"].mean(), oe.loc[inter, "nematic"].mean())
    got["elongation"] = (ol.loc[inter, "elongation"].mean(), oe.loc[inter, "elongation"].mean())
    re, rl = _by_label(sig.registry(exact), True), _by_label(sig.registry(lab), False)
    common = rl.index.intersection(re.index)
    assert len(common) > 0.85 * len(inter)
    got["registry"] = (rl.loc[common, "registry"].mean(), re.loc[common, "registry"].mean())
    he, hl = _by_label(sig.heights(exact), True), _by_label(sig.heights(lab), False)

    def spread(h, scale):
        h = h.loc[inter]
        return np.mean([h.loc[h["type"] == t, "height"].std(ddof=0) for t in ("A", "B")]) / scale

    got["delta_z"] = (spread(hl, lab.l0), spread(he, exact.l0))
    for k, tol in TOLERANCE_SAME_CELLS.items():
        a, b = got[k]
        assert abs(a - b) < tol, f"{name}: {k} on the same cells: labels {a:.4f} exact {b:.4f}"


def test_registry_partner_is_never_a_stand_in(paths):
    """A cell whose largest heterotypic contact is with an excluded cell has no registry row
    (its next neighbour, standing in, would give a registry near 0)."""
    name, exact, lab = paths
    r = sig.registry(lab)
    flags = _by_label(sig.interface_cells(lab), False)
    assert not flags.loc[r["partner"], "excluded"].any()
    assert not flags.loc[r["label"], "excluded"].any()
    # every row's partner is the cell's largest heterotypic contact, flagged or not
    het, _, fi, fj = sig._heterotypic(lab)
    f = lab.facets[het]
    both = pd.concat([pd.DataFrame({"c": f["i"], "o": f["j"], "a": f["area"]}),
                      pd.DataFrame({"c": f["j"], "o": f["i"], "a": f["area"]})])
    top = both.sort_values("a", ascending=False).drop_duplicates("c").set_index("c")
    largest = top["o"]
    np.testing.assert_allclose(r["shared_area"], top.loc[r["label"], "a"], rtol=1e-12)  # ties aside, the partner
    if name == "cut":
        n_lost = int((~flags.loc[largest.index, "excluded"].to_numpy()
                      & flags.loc[largest.to_numpy(), "excluded"].to_numpy()).sum())
        assert n_lost > 5  # the case the fix is about occurs here


def test_tilted_views_of_flat_tissue_predict_the_spheres_facet_bias():
    """The mean observable facet area of the sphere reads 0.3-0.5 l0^2 low on the label path.
    A flat calibration bilayer viewed at the sphere's mixture of orientations (the matched
    calibration of ``hitgeom.calibrate.label_path``) reads low by about as much; seen with its
    interface in a grid plane alone, it does not."""
    from hitgeom.calibrate import default_table_path
    from hitgeom.calibrate import label_path as lp
    from hitgeom.calibrate.runner import measure_state
    from hitgeom.estimate.estimate import interface_normal_vectors

    with np.load(STATE) as d:
        pts, types, box = d["positions"], d["types"].astype(int), d["box"]
    exact = measure.Tissue.from_tessellation(tessellate(pts, box), types)
    ang = 2 * np.pi * pts[types == 1] / box
    centre = np.arctan2(np.sin(ang).mean(axis=0), np.cos(ang).mean(axis=0)) / (2 * np.pi) * box
    labels, spacing = data.rasterize(np.mod(pts + box / 2 - centre, box), box, voxels_per_l0=12, z_factor=2)
    tmap = pd.Series(np.array(["A", "B"])[types], index=np.arange(1, len(pts) + 1))
    lab = measure.from_labels(labels, spacing, types=tmap, unit="l0", quality=False)
    k = "facet_mean_observable_area_l0"
    bias = signature_samples(lab, n_boot=0)[0][k] - signature_samples(exact, n_boot=0)[0][k]
    res = lp.Resolution.of(lab).rounded()
    w = lp.orientation_weights(interface_normal_vectors(lab), res)
    assert w["z"] < 0.2  # a sphere faces every way
    with np.load(default_table_path() / "work" / "s0-5.500_sigma-0.9000_r0" / "snapshot_3.npz") as d:
        flat = d["positions"], d["types"], d["box"]
    truth = measure_state(*flat)[k]
    views = {o: lp.measure_rasterised(*flat, res, o)[k] - truth for o in res.orientations}
    predicted = sum(w[o] * views[o] for o in views)
    assert bias < -0.25 and views["z"] > -0.15
    assert abs(predicted - bias) < 0.15, f"sphere {bias:.3f}, tilted flat views {predicted:.3f}"
