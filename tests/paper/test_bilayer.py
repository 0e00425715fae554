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


def _legend(ax):
    return [t.get_text() for t in ax.get_legend().get_texts()]


def test_curves_figure_draws_the_calibration_means():
    from hitgeom.paper import figures

    curves = paper.steady_state_curves()
    fig = figures.curves_figure(curves, ["s_boundary", "s_bulk"])
    assert [ax.get_title() for ax in fig.axes] == ["s_boundary", "s_bulk"]
    for ax in fig.axes:
        assert ax.get_xscale() == "log" and ax.get_xlabel() == "sigma + 0.01"
        part = curves[curves["signature"] == ax.get_title()]
        s0s = np.sort(part["s0"].unique())
        assert [c.get_label() for c in ax.containers] == [f"s0 = {s0:g}" for s0 in s0s]
        for c, s0 in zip(ax.containers, s0s):  # one error-bar line per s0: the grid means
            g = part[part["s0"] == s0].sort_values("sigma")
            line = c.lines[0]
            np.testing.assert_allclose(np.asarray(line.get_xdata(), float), g["sigma"] + 0.01)
            np.testing.assert_allclose(np.asarray(line.get_ydata(), float), g["mean"])
    assert _legend(fig.axes[0]) == [f"s0 = {s0:g}" for s0 in np.sort(curves["s0"].unique())]


def test_distribution_figures_draw_the_cells_of_each_sigma(geometry):
    from hitgeom.paper import figures

    cells, facets = geometry.cells, geometry.facets
    fig = figures.rose_figure(cells, 5.5, [0.0, 1.2])
    for ax, sg in zip(fig.axes, (0.0, 1.2)):
        th = cells.loc[np.isclose(cells["sigma"], sg), "theta_deg"].to_numpy()
        assert ax.get_title() == f"sigma = {sg:g} (n = {len(th)})"
        edges = np.linspace(0.0, 90.0, 10)
        p, _ = np.histogram(th, edges)
        np.testing.assert_allclose([b.get_height() for b in ax.patches], p / p.sum())
        np.testing.assert_allclose(ax.get_lines()[0].get_ydata(), paper.sin_theta_reference(edges))  # isotropic
    fig = figures.facet_area_figure(facets, 5.5, [0.0, 1.2])
    ax = fig.axes[0]
    assert ax.get_xlabel() == "heterotypic facet area a (l0^2)" and ax.get_ylabel() == "P(a)"
    assert ax.get_yscale() == "log" and _legend(ax) == ["sigma = 0", "sigma = 1.2"]
    for fn, label in ((figures.height_figure, "height (l0)"), (figures.registry_pdf_figure, "registry R")):
        ax = fn(cells, 5.5, [0.0, 1.2]).axes[0]
        assert ax.get_xlabel() == label and ax.get_ylabel() == "pdf" and _legend(ax) == ["sigma = 0", "sigma = 1.2"]
        assert ax.get_title() == "interface cells, s0 = 5.5"
        column = "height" if label.startswith("height") else "registry"
        for patch, sg in zip(ax.patches, (0.0, 1.2)):  # a density: the step outline integrates to 1
            x, y = patch.get_xy().T
            assert np.sum(np.diff(x) * y[:-1]) == pytest.approx(1.0, rel=1e-9)
        assert len(ax.patches) == 2 and column in cells


def test_registry_heatmap_shows_the_registry_map():
    from hitgeom.paper import figures

    rmap = paper.registry_map()
    fig = figures.registry_heatmap(rmap)
    ax = fig.axes[0]
    np.testing.assert_allclose(np.asarray(ax.images[0].get_array()), rmap.to_numpy(float))
    assert [t.get_text() for t in ax.get_xticklabels()] == [f"{v:g}" for v in rmap.columns.to_numpy(float)]
    assert [t.get_text() for t in ax.get_yticklabels()] == [f"{v:g}" for v in rmap.index.to_numpy(float)]
    assert ax.get_xlabel() == "sigma" and ax.get_ylabel() == "s0" and fig.axes[1].get_ylabel() == "<R>"


def test_figures_are_saved(tmp_path, geometry, saved_figures):
    from hitgeom.paper import figures

    fig = figures.registry_heatmap(paper.registry_map(), path=tmp_path / "map.png")
    assert saved_figures == {"map.png": fig} and (tmp_path / "map.png").exists()
