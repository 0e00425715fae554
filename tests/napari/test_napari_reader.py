"""hitgeom's napari readers: label stacks (through hitgeom.measure.io) and measure outputs."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

pytest.importorskip("napari.components")

from hitgeom import data  # noqa: E402
from hitgeom.measure.io import read_labels  # noqa: E402
from hitgeom.napari._reader import get_reader, read_output, read_stack  # noqa: E402

EXAMPLE = data.path("example_stack.ome.tif")
TYPES = data.path("example_types.csv")


def test_import_hitgeom_imports_neither_napari_nor_qt():
    code = ("import sys, hitgeom, hitgeom.napari, hitgeom.measure, hitgeom.estimate, hitgeom.cli; "
            "bad = sorted({m.split('.')[0] for m in sys.modules} & {'napari', 'qtpy', 'PyQt5', 'PyQt6', 'PySide6', "
            "'magicgui', 'vispy'}); print(bad); sys.exit(1 if bad else 0)")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr


def test_manifest_is_valid_and_its_commands_import():
    import importlib

    from npe2 import PluginManifest

    import hitgeom.napari

    mf = PluginManifest.from_file(Path(hitgeom.napari.__file__).parent / "napari.yaml")
    assert mf.name == "hitgeom"
    for cmd in mf.contributions.commands:
        module, name = cmd.python_name.split(":")
        assert callable(getattr(importlib.import_module(module), name))
    assert {r.command for r in mf.contributions.readers} == {"hitgeom.get_reader"}
    assert mf.contributions.readers[0].accepts_directories


def test_stack_reader_gives_labels_with_the_file_spacing_as_scale():
    layers = get_reader(str(EXAMPLE))(str(EXAMPLE))
    assert len(layers) == 1
    arr, meta, kind = layers[0]
    ref, spacing = read_labels(EXAMPLE)
    assert kind == "labels" and meta["name"] == "example_stack"
    np.testing.assert_allclose(meta["scale"], spacing)
    np.testing.assert_array_equal(np.asarray(arr), np.asarray(ref))


def test_cellpose_masks_tif_opens_as_labels_without_scale(tmp_path):
    import tifffile

    masks = (np.arange(4 * 6 * 6).reshape(4, 6, 6) // 9 + 1).astype(np.uint16)
    p = tmp_path / "embryo_cp_masks.tif"
    tifffile.imwrite(p, masks, photometric="minisblack")
    (arr, meta, kind), = read_stack(str(p))
    assert kind == "labels" and "scale" not in meta and meta["metadata"]["spacing_recorded"] is False
    np.testing.assert_array_equal(arr, masks)


def test_get_reader_declines_what_is_not_hitgeoms(tmp_path):
    assert get_reader(str(tmp_path / "a.png")) is None
    assert get_reader(str(tmp_path)) is None  # a folder without cells.csv / cells.ome.tif
    assert get_reader([str(EXAMPLE), str(EXAMPLE)]) is None


@pytest.fixture(scope="module")
def measured(tmp_path_factory):
    from hitgeom.cli import main

    out = tmp_path_factory.mktemp("measured")
    assert main(["measure", str(EXAMPLE), "--types", str(TYPES), "--n-boot", "20", "--no-figure", "--no-progress",
                 "-o", str(out)]) == 0
    return out


def test_measure_output_reader_gives_labels_with_cells_csv_as_features(measured):
    assert get_reader(str(measured)) is read_output
    layers = read_output(str(measured))
    assert [kind for *_, kind in layers] == ["labels"]
    arr, meta, _ = layers[0]
    cells = pd.read_csv(measured / "cells.csv")
    spacing = json.loads((measured / "signatures.json").read_text())["_meta"]["spacing_zyx"]
    np.testing.assert_allclose(meta["scale"], spacing)
    feats = meta["features"]
    np.testing.assert_array_equal(feats["index"], cells["label"])
    np.testing.assert_allclose(feats["volume"], cells["volume"])
    assert arr.shape == read_labels(EXAMPLE)[0].shape


def test_measure_output_reader_opens_cells_ome_tif_channels(measured, tmp_path):
    import shutil

    import tifffile

    out = tmp_path / "out"
    shutil.copytree(measured, out)
    labels, spacing = read_labels(EXAMPLE)
    img = np.stack([np.asarray(labels, np.float32), np.asarray(labels, np.float32) * 2])  # C, Z, Y, X
    tifffile.imwrite(out / "cells.ome.tif", img, ome=True,
                     metadata={"axes": "CZYX", "Channel": {"Name": ["volume", "shape_index"]},
                               "PhysicalSizeZ": spacing[0], "PhysicalSizeY": spacing[1], "PhysicalSizeX": spacing[2]})
    layers = read_output(str(out))
    assert [kind for *_, kind in layers] == ["labels", "image"]
    data_, meta, _ = layers[1]
    assert data_.shape == img.shape and meta["channel_axis"] == 0
    assert meta["name"] == ["volume", "shape_index"]
    np.testing.assert_allclose(meta["scale"], spacing)


def test_measure_output_without_its_stack_is_a_clear_error(measured, tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "cells.csv").write_text((measured / "cells.csv").read_text())
    rec = json.loads((measured / "signatures.json").read_text())
    rec["_meta"]["stack"] = str(tmp_path / "moved.ome.tif")
    (out / "signatures.json").write_text(json.dumps(rec))
    with pytest.raises(ValueError, match="not found"):
        read_output(str(out))


def test_napari_opens_stack_and_output_with_the_plugin(viewer, measured):
    import npe2

    pm = npe2.PluginManager.instance()
    if "hitgeom" not in pm:  # an install whose entry points predate the plugin
        import hitgeom.napari

        pm.register(npe2.PluginManifest.from_file(Path(hitgeom.napari.__file__).parent / "napari.yaml"))
    (layer,) = viewer.open(str(EXAMPLE), plugin="hitgeom")
    assert layer._type_string == "labels"
    np.testing.assert_allclose(layer.scale, read_labels(EXAMPLE)[1])
    (out,) = viewer.open(str(measured), plugin="hitgeom")
    assert "volume" in out.features.columns
    viewer.layers.clear()
    sample = viewer.open_sample("hitgeom", "example_stack")
    assert [ly.name for ly in sample] == ["example_stack", "example_types"]


def test_measure_cell_image_opens_one_layer_per_channel(tmp_path):
    from hitgeom.cli import main

    out = tmp_path / "out"
    try:
        rc = main(["measure", str(EXAMPLE), "--types", str(TYPES), "--cell-image", "--n-boot", "20", "--no-figure",
                   "--no-progress", "-o", str(out)])
    except SystemExit:
        rc = None
    if rc != 0 or not (out / "cells.ome.tif").exists():
        pytest.skip("hitgeom measure has no --cell-image here")
    layers = read_output(str(out))
    assert [kind for *_, kind in layers] == ["labels", "image"]
    img, meta, _ = layers[1]
    assert "nematic" in meta["name"] and img.shape[1:] == layers[0][0].shape
    np.testing.assert_allclose(meta["scale"], read_labels(EXAMPLE)[1])
    labels = np.asarray(layers[0][0])
    cells = pd.read_csv(out / "cells.csv").set_index("label")
    c = meta["name"].index("nematic")
    z, y, x = np.argwhere(np.isfinite(np.asarray(img[c])))[0]
    assert np.isclose(img[c][z, y, x], cells.loc[labels[z, y, x], "nematic"], rtol=1e-6)
