"""The hitgeom dock widget, headless: measure and estimate in a thread worker, cells coloured
by a per-cell column, the estimate's statement and figure shown."""

import numpy as np
import pandas as pd
import pytest

pytest.importorskip("napari.components")

import scene  # noqa: E402  (tests/napari/scene.py: the scene the docs' screenshot shows)

from hitgeom.napari import lookup_image  # noqa: E402


def _expected(labels, table, column):
    values = pd.Series(table[column].to_numpy(float), index=table["label"].to_numpy())
    lab = np.asarray(labels)
    return values.reindex(lab.ravel()).to_numpy(np.float32).reshape(lab.shape)


def test_lookup_image_maps_every_voxel_to_its_label_value():
    lab = np.array([[[0, 3, 3], [7, 7, 2 ** 40 % 5]]], dtype=np.int64)
    out = lookup_image(lab, [3, 7, 1], [0.5, -1.0, 2.0])
    np.testing.assert_array_equal(out, np.array([[[np.nan, 0.5, 0.5], [-1.0, -1.0, 2.0]]], np.float32))
    sparse = np.array([[[0, 2 ** 40, 5]]], dtype=np.int64)  # no table sized by the largest label
    np.testing.assert_array_equal(lookup_image(sparse, [2 ** 40, 5], [1.0, 2.0]),
                                  np.array([[[np.nan, 1.0, 2.0]]], np.float32))


@pytest.fixture(scope="module")
def ran(qapp):
    from napari.components import ViewerModel

    viewer = ViewerModel()
    labels = scene.open_example(viewer)
    w = scene.run_widget(viewer, labels, column="shape_index")
    yield viewer, labels, w
    viewer.layers.clear()


def test_widget_colours_cells_by_the_chosen_column(ran):
    viewer, labels, w = ran
    assert w.progress.value == w.progress.max
    layer = w.colour_layer
    assert layer in viewer.layers and layer.name == "hitgeom: shape_index"
    np.testing.assert_allclose(layer.scale, labels.scale)
    lab = np.asarray(labels.data)
    np.testing.assert_array_equal(layer.data, _expected(lab, w.table, "shape_index"))
    z, y, x = 24, 48, 48
    row = w.table.set_index("label").loc[lab[z, y, x]]
    assert layer.data[z, y, x] == np.float32(row["shape_index"])
    assert np.isnan(layer.data[lab == 0]).all() if (lab == 0).any() else True
    w.column.value = "elongation"  # another column: the same layer, new values
    assert w.colour_layer is layer and layer.name == "hitgeom: elongation"
    np.testing.assert_array_equal(layer.data, _expected(lab, w.table, "elongation"))
    assert np.isfinite(layer.data).any() and np.isnan(layer.data).any()  # bulk cells have no orientation
    assert {"shape_index", "nematic", "registry", "height_l0", "volume", "flagged"} <= set(w.column.choices)


def test_widget_shows_the_estimate_and_puts_the_table_on_the_labels(ran):
    _, labels, w = ran
    assert w.result is not None and w.error is None
    assert w.result.statement in w.headline.value and "sigma = " in w.headline.value
    assert f"{w.result.n_interface_cells} interface cells" in w.headline.value
    assert w.figure is not None and len(w.figure.axes) >= len(w.result.signatures) + 1
    feats = labels.features
    np.testing.assert_array_equal(feats["index"], w.table["label"])
    assert "shape_index" in feats.columns


def test_widget_with_a_type_image_layer_gives_the_same_cells(ran, qapp):
    from napari.components import ViewerModel

    _, _, ref = ran
    viewer = ViewerModel()
    labels, type_image = viewer.open_sample("hitgeom", "example_stack")
    w = scene.run_widget(viewer, labels, type_layer=type_image, column="volume")
    assert w.result is not None
    assert w.result.n_interface_cells == ref.result.n_interface_cells
    np.testing.assert_allclose(w.result.sigma["median"], ref.result.sigma["median"], rtol=0.05)
    np.testing.assert_array_equal(w.colour_layer.data, _expected(labels.data, w.table, "volume"))
    viewer.layers.clear()


def test_widget_says_what_is_missing(viewer):
    from hitgeom.napari._widget import HitgeomWidget

    w = HitgeomWidget(viewer)
    assert w.run() is None and "open a label stack" in w.error
    scene.open_example(viewer)
    w.labels.reset_choices()
    w.labels.value = viewer.layers[0]
    assert w.run() is None and "cell types" in w.error
    w.spacing.value = "1 2"
    assert w.run() is None and "three positive numbers" in w.error
    masks = viewer.add_labels(np.ones((4, 5, 6), np.uint16), metadata={"spacing_recorded": False})
    w.labels.reset_choices()
    w.labels.value = masks  # a Cellpose mask: no spacing in the file, none guessed
    assert w.spacing.value == "" and "no voxel spacing" in w.status.value
    assert w.run() is None and "spacing is unknown" in w.error


def test_screenshot_of_the_scene(tmp_path, qapp):
    """The docs' screenshot (needs a display with OpenGL: runs under Xvfb)."""
    import os

    if os.environ.get("QT_QPA_PLATFORM") == "offscreen" or not os.environ.get("DISPLAY"):
        pytest.skip("no display: the screenshot needs a napari canvas (xvfb-run -a python tests/napari/scene.py)")
    path = scene.screenshot(tmp_path / "napari.png")
    from skimage.io import imread

    img = imread(path)
    assert img.ndim == 3 and img.shape[0] > 400
