"""Model-free readings on tissues whose answer is known exactly."""

import numpy as np
import pytest

from hitgeom import data, measure
from hitgeom.geometry import tessellate
from hitgeom.measure import Tissue


def test_flat_interface_is_flat():
    """Cubes split by a plane z = const: every heterotypic facet lies in the interface plane."""
    points, box = data.simple_cubic((6, 6, 6))
    t = Tissue.from_tessellation(tessellate(points, box), ((points[:, 2] + 0.25) % box[2] >= box[2] / 2).astype(int))
    f = measure.interface_flatness(t)
    assert len(f) == 2 * 36  # two interfaces of 6 x 6 facets
    np.testing.assert_allclose(f["projected_area"], f["area"], rtol=1e-12)
    s = measure.summary(t, n_boot=50)
    assert s["interface_flatness"]["value"] == pytest.approx(1.0, abs=1e-12)


def test_staircase_interface_reads_its_tilt():
    """Cubes split by the 45-degree plane x + z = const: the contact is a staircase of x and z
    faces in equal numbers, whose smooth surface has normal (1, 0, 1) / sqrt(2), so the
    projected area of each unit face is 1 / sqrt(2)."""
    n = 8
    points, box = data.simple_cubic((n, n, n))
    c = points[:, 0] + points[:, 2]
    types = ((c + 0.3) % box[0] >= box[0] / 2).astype(int)  # two parallel staircases, periodic
    t = Tissue.from_tessellation(tessellate(points, box), types)
    f = measure.interface_flatness(t)
    assert len(f) > 0
    assert f["projected_area"].sum() / f["area"].sum() == pytest.approx(1 / np.sqrt(2), abs=0.01)


def test_folded_interface_is_less_flat_than_a_flat_one():
    """Random cells: a plane split is flatter than a split along a corrugated surface."""
    points, box = data.random_points(1024, seed=3)
    tess = tessellate(points, box)
    flat = Tissue.from_tessellation(tess, (points[:, 2] >= box[2] / 2).astype(int))
    wave = box[2] / 4 * np.sin(2 * np.pi * points[:, 0] / box[0] * 2)
    folded = Tissue.from_tessellation(tess, ((points[:, 2] + wave) % box[2] >= box[2] / 2).astype(int))
    a = measure.summary(flat, n_boot=100)["interface_flatness"]
    b = measure.summary(folded, n_boot=100)["interface_flatness"]
    assert a["ci_low"] > b["ci_high"]
    assert 0.5 < b["value"] < a["value"] < 1.0


def test_readings_table_has_every_reading_with_its_direction():
    points, box = data.random_points(512, seed=1)
    t = Tissue.from_tessellation(tessellate(points, box), (points[:, 2] >= box[2] / 2).astype(int))
    s = measure.summary(t, n_boot=100)
    r = measure.model_free_readings(s)
    assert list(r["reading"]) == list(measure.MODEL_FREE_READINGS)
    assert dict(zip(r["reading"], r["with_tension"])) == {k: v[1] for k, v in measure.MODEL_FREE_READINGS.items()}
    assert set(r["with_tension"]) == {"rises", "falls"}
    assert (r["ci_low"] <= r["value"]).all() and (r["value"] <= r["ci_high"]).all()
    ex = r.set_index("reading").loc["shape_index_excess", "value"]
    assert ex == pytest.approx(s["s_boundary"]["value"] - s["s_bulk"]["value"], abs=1e-12)
    with pytest.raises(KeyError, match="summary"):
        measure.model_free_readings({"registry": s["registry"]})
