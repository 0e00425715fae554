"""The paper's definitions beside ours: the vertex tensor of the paper's code on exact cells, and
the per-state tables against the measure functions they are made of."""

import numpy as np
import pandas as pd
import pytest

from hitgeom import data, measure
from hitgeom.geometry import tessellate
from hitgeom.paper import definitions as D


def test_vertex_moments_of_exact_cells():
    """Unit cubes: 8 corners at (+-1/2)^3, J = 1/4 on the diagonal. Unit prisms on a unit
    hexagon: corners at radius s (s^2 = 2 / (3 sqrt 3)) and z = +-1/2, J = diag(s^2 / 2, s^2 / 2,
    1/4), so the long axis (smallest moment) is along z. The lattice cells' generators are their
    centroids, so both origins agree."""
    points, box = data.simple_cubic(3)
    np.testing.assert_allclose(D.vertex_moments(tessellate(points, box)), np.tile(np.eye(3) / 4, (27, 1, 1)),
                               atol=1e-12)
    points, box = data.hexagonal_prisms((4, 2, 4))
    tess = tessellate(points, box)
    s2 = 2.0 / (3.0 * np.sqrt(3.0))
    want = np.tile(np.diag([s2 / 2, s2 / 2, 0.25]), (len(points), 1, 1))
    np.testing.assert_allclose(D.vertex_moments(tess), want, atol=1e-12)
    np.testing.assert_allclose(D.vertex_moments(tess, about="centroid"), want, atol=1e-12)
    with pytest.raises(ValueError, match="about"):
        D.vertex_moments(tess, about="origin")


def test_vertex_moments_of_random_cells_cell_by_cell():
    """Poisson cells: J of a few cells rebuilt face by face from the facet polygons (each face's
    vertices, relative to the generator by the minimum image), as the paper's code loops."""
    points, box = data.random_points(64, seed=3)
    tess = tessellate(points, box)
    j = D.vertex_moments(tess)
    pairs, zero = tess.facet_pairs, tess.facet_zero_area
    for k in (0, 17, 42):
        r = []
        for f in np.flatnonzero(((pairs[:, 0] == k) | (pairs[:, 1] == k)) & ~zero & (pairs[:, 0] != pairs[:, 1])):
            d = tess.facet_polygon(f) - tess.points[k]
            r.append(d - box * np.round(d / box))
        r = np.concatenate(r)
        np.testing.assert_allclose(j[k], r.T @ r / len(r), atol=1e-12)
        assert len(r) == 3 * len(np.unique(np.round(r, 9), axis=0))  # three faces meet at every vertex


@pytest.fixture(scope="module")
def state():
    from hitgeom.sim import SimParams, initial_state

    st = initial_state(SimParams(n=216, s0=5.5, sigma=1.0), seed=2)  # flat Poisson bilayer
    return st.positions, st.types, st.box


def test_state_tables_are_the_measure_functions(state):
    pos, types, box = state
    cells, pairs = D.state_tables(pos, types, box)
    t = measure.Tissue.from_tessellation(tessellate(pos, box), types)
    o = measure.orientation(t)
    np.testing.assert_allclose(cells["theta_long"], o["theta_deg"])
    np.testing.assert_allclose(cells["theta_short"], measure.orientation(t, axis="short")["theta_deg"])
    np.testing.assert_allclose(cells["height_paper"], measure.heights_paper(t)["height_l0"])
    np.testing.assert_allclose(cells["height_local"], measure.heights(t)["height_l0"])
    reg = measure.registry_paper(t).set_index("label")["registry"]
    np.testing.assert_allclose(cells["registry_paper"], reg.reindex(cells["label"]).to_numpy())
    np.testing.assert_allclose(pairs["registry_paper"], measure.registry_paper(t, partner="all")["registry"])
    assert (cells["max_het_area"] > 0).all() and (cells["het_area"] >= cells["max_het_area"] - 1e-12).all()
    stats = D.state_statistics(cells.assign(state=0, source="x", run_id="r", s0=5.5, sigma=1.0, dt=0.01, snapshot=0,
                                            time=0.0),
                               pairs.assign(state=0))
    row = stats.iloc[0]
    assert row["delta_z_paper"] == pytest.approx(measure.delta_z_paper(t))
    assert row["registry_paper_all"] == pytest.approx(pairs["registry_paper"].mean())
    assert row["delta_z_paper"] == pytest.approx(np.mean([row["delta_z_paper_A"], row["delta_z_paper_B"]]))


def test_orientation_command_on_a_short_run(tmp_path):
    """``python -m hitgeom.paper.definitions orientation RUN -o OUT`` on a run of its own (no
    calibration sigmas): the tables and the rose plots are written."""
    from hitgeom.sim import SimParams, Simulation

    run = tmp_path / "run"
    Simulation(SimParams(n=64, s0=5.5, sigma=1.0, steps=20, trajectory_every=10, log_every=10,
                         checkpoint_every=10), run, progress=False).run()
    out = tmp_path / "out"
    assert D.main(["orientation", str(run), "--sigma", "--t-min", "0", "-o", str(out)]) == 0
    table = pd.read_csv(out / "orientation.csv")
    assert set(table["axis"]) == set(D.AXES) | {"theta_vertex_z"}
    assert set(table["time"]) == {0.0, 0.1, 0.2}  # frames at steps 0, 10, 20 (dt = 0.01)
    cells = pd.read_csv(out / "orientation_cells.csv.gz")
    fig = D.orientation_figure(cells)  # what the command drew: one row per axis, one column per (sigma, dt)
    assert len(fig.axes) == len(D.AXES)
    for ax, axis in zip(fig.axes, D.AXES):
        heights = [b.get_height() for b in ax.patches]
        assert len(heights) == 9 and sum(heights) == pytest.approx(1.0)
        th = np.radians(cells[axis].to_numpy())
        assert ax.get_title().endswith(f"S_n = {np.mean(1.5 * np.cos(th) ** 2 - 0.5):.2f}")
