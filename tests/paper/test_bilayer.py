"""The paper's bilayer tables, checked against the calibration table they come from."""

import numpy as np
import pandas as pd
import pytest

from hitgeom import paper
from hitgeom.calibrate.table import CalibrationTable, default_table_path


@pytest.fixture(scope="module")
def geometry():
    return paper.bilayer_geometry(s0=5.5, sigma=[0.0, 1.2], max_snapshots=1)


def test_per_cell_tables_reproduce_the_calibration_snapshots(geometry):
    """Means over the per-cell rows equal the scalar signatures stored for the same snapshot."""
    snaps = CalibrationTable.load(default_table_path()).snapshots
    for (run_id, k), cells in geometry.cells.groupby(["run_id", "snapshot"]):
        row = snaps[(snaps["run_id"] == run_id) & (snaps["snapshot"] == k)].iloc[0]
        assert len(cells) == row["n_interface_cells"]
        assert cells["shape_index"].mean() == pytest.approx(row["s_boundary"], rel=1e-9)
        assert cells["nematic"].mean() == pytest.approx(row["nematic_order"], rel=1e-9, abs=1e-12)
        assert cells["theta_deg"].mean() == pytest.approx(row["mean_theta_deg"], rel=1e-9)
        assert cells["registry"].mean() == pytest.approx(row["registry"], rel=1e-9)
        facets = geometry.facets[(geometry.facets["run_id"] == run_id) & (geometry.facets["snapshot"] == k)]
        assert len(facets) == row["n_heterotypic_facets"]
        assert (~facets["observable"]).mean() == pytest.approx(row["facet_fraction_below_min"], rel=1e-9)


def test_tension_registers_and_flattens(geometry):
    c = geometry.cells
    r = c.groupby("sigma")["registry"].mean()
    h = c.groupby(["sigma", "type"])["height"].std().groupby("sigma").mean()  # Delta z per type
    assert r[1.2] > r[0.0] + 0.3
    assert h[1.2] < 0.5 * h[0.0]


def test_selection_and_missing_snapshots(tmp_path):
    files = paper.snapshot_files(s0=5.5, sigma=0.3)
    assert set(files["sigma"]) == {0.3} and set(files["s0"]) == {5.5}
    table = CalibrationTable.load(default_table_path())
    table.save(tmp_path)  # a copy of the table without its work/ snapshots
    with pytest.raises(FileNotFoundError, match="no stored snapshots"):
        paper.snapshot_files(tmp_path)


def test_registry_onset_on_a_synthetic_map():
    agg = pd.DataFrame({"s0": [5.3] * 3 + [5.6] * 3, "sigma": [0.0, 1.0, 3.0] * 2,
                        "registry_mean": [0.3, 0.5, 0.95, 0.3, 0.92, 0.97],
                        "registry_std": 0.0, "registry_sem": 0.0})

    class T:
        aggregate = agg

    onset = paper.registry_onset(T(), level=0.9).set_index("s0")["sigma_onset"]
    assert onset[5.3] == 3.0 and onset[5.6] == 1.0
    assert paper.registry_map(T()).loc[5.6, 1.0] == 0.92


def test_sin_theta_reference_is_the_isotropic_distribution():
    edges = np.linspace(0, 90, 10)
    p = paper.sin_theta_reference(edges)
    assert p.sum() == pytest.approx(1.0)
    rng = np.random.default_rng(1)
    v = rng.normal(size=(200000, 3))
    theta = np.degrees(np.arccos(np.abs(v[:, 2]) / np.linalg.norm(v, axis=1)))
    hist, _ = np.histogram(theta, edges)
    np.testing.assert_allclose(hist / len(theta), p, atol=3e-3)


def test_figures_draw(tmp_path, geometry):
    from hitgeom.paper import figures

    curves = paper.steady_state_curves()
    figures.curves_figure(curves, path=tmp_path / "s.png")
    figures.rose_figure(geometry.cells, 5.5, [0.0, 1.2], path=tmp_path / "rose.png")
    figures.facet_area_figure(geometry.facets, 5.5, [0.0, 1.2], path=tmp_path / "pa.png")
    figures.height_figure(geometry.cells, 5.5, [0.0, 1.2], path=tmp_path / "h.png")
    figures.registry_pdf_figure(geometry.cells, 5.5, [0.0, 1.2], path=tmp_path / "r.png")
    figures.registry_heatmap(paper.registry_map(), path=tmp_path / "map.png")
    assert all((tmp_path / f).stat().st_size > 5000 for f in ("s.png", "rose.png", "pa.png", "h.png", "r.png", "map.png"))
