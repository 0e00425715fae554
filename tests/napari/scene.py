"""The napari scene the tests check and the docs show: the bundled example stack opened with
hitgeom's reader, measured and estimated by the hitgeom widget, its cells coloured by a
per-cell column.

``xvfb-run -a python tests/napari/scene.py docs/images/napari.png`` writes the screenshot of
docs/ecosystem.md (a real napari window: it needs a display and OpenGL).
"""

from __future__ import annotations

import sys
import time


def open_example(viewer):
    """The example stack as a Labels layer, read by hitgeom's napari reader."""
    from hitgeom import data
    from hitgeom.napari._reader import get_reader

    path = str(data.path("example_stack.ome.tif"))
    layers = []
    for d, kw, kind in get_reader(path)(path):
        layers.append(getattr(viewer, f"add_{kind}")(d, **kw))
    return layers[0]


def wait(worker, timeout=120.0):
    """Run Qt's event loop until the thread worker has finished (its results delivered)."""
    from qtpy.QtWidgets import QApplication

    app = QApplication.instance()
    done = []
    worker.finished.connect(lambda: done.append(True))
    t0 = time.monotonic()
    while not done:
        if time.monotonic() - t0 > timeout:
            raise TimeoutError(f"the hitgeom worker did not finish in {timeout:g} s")
        app.processEvents()
        time.sleep(0.01)
    for _ in range(5):
        app.processEvents()


def run_widget(viewer, labels, *, types=None, type_layer=None, column="shape_index"):
    """The hitgeom widget on ``labels`` with types from a CSV (``types``) or a type image layer,
    run to the end, cells coloured by ``column``."""
    from hitgeom import data
    from hitgeom.napari._widget import TYPES_IMAGE, HitgeomWidget

    w = HitgeomWidget(viewer)
    w.labels.value = labels
    if type_layer is not None:
        w.types_from.value = TYPES_IMAGE
        w.types_layer.value = type_layer
    else:
        w.types_file.value = str(types or data.path("example_types.csv"))
    worker = w.run()
    assert worker is not None, w.error
    wait(worker)
    if w.error and w.result is None and w.table is None:
        raise RuntimeError(w.error)
    w.column.value = column
    return w


def screenshot(path, *, column="nematic"):
    """A napari window with the widget docked, the xz plane through the stack (the bilayer's
    interfaces run across), cells coloured by ``column``; saved as a PNG at ``path``."""
    import napari
    from skimage.io import imsave

    viewer = napari.Viewer(show=True, title="hitgeom in napari")
    viewer.window.resize(1700, 1000)
    labels = open_example(viewer)
    labels.opacity = 0.35
    w = run_widget(viewer, labels, column=column)
    viewer.window.add_dock_widget(w, name="Interfacial tension (hitgeom)", area="right")
    viewer.dims.order = (1, 0, 2)  # show (z, x): the interfaces run across
    viewer.dims.set_point(1, labels.data.shape[1] // 2 * labels.scale[1])
    viewer.reset_view()
    for _ in range(20):
        napari.qt.get_qapp().processEvents()
        time.sleep(0.05)
    img = viewer.screenshot(canvas_only=False, flash=False)
    imsave(path, img[..., :3], check_contrast=False)  # RGB: the alpha channel is opaque
    viewer.close()
    return path


if __name__ == "__main__":
    print(screenshot(sys.argv[1] if len(sys.argv) > 1 else "napari.png"))
