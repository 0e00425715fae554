"""napari tests run headless: Qt's offscreen platform, no OpenGL. The viewer is napari's
``ViewerModel`` (layers, no canvas), which is what the readers and the widget talk to; the
screenshot for the docs (``scene.py``) needs a real canvas and runs under a display (Xvfb)."""

import os

import pytest

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
os.environ.setdefault("MPLBACKEND", "Agg")


@pytest.fixture(scope="session")
def qapp():
    pytest.importorskip("napari.components")  # a bare ``napari`` could be this folder
    from qtpy.QtWidgets import QApplication

    return QApplication.instance() or QApplication([])


@pytest.fixture
def viewer(qapp):
    from napari.components import ViewerModel

    v = ViewerModel()
    yield v
    v.layers.clear()
