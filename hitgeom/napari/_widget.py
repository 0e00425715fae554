"""The hitgeom dock widget: measure a Labels layer, estimate its tension, colour its cells.

Measuring and estimating run in a thread worker (the viewer stays responsive) with a progress
bar; the result is

- an Image layer ``hitgeom: COLUMN`` aligned with the labels, each cell's voxels holding its
  value of the per-cell column chosen in the combo box (shape index, orientation, registry,
  height, volume, quality flags ...; NaN where the column does not apply), re-made when another
  column is chosen;
- the per-cell table as the Labels layer's features (hover a cell to read its row);
- the estimate's one-sentence statement and its figure (calibration curves and the posterior
  of sigma) in the widget.
"""

from __future__ import annotations

import numpy as np
from magicgui.widgets import ComboBox, Container, FileEdit, Label, LineEdit, ProgressBar, PushButton, RadioButtons, SpinBox

from ._table import cell_table, colour_columns, lookup_image

#: progress steps of one run: read, measure, per-cell table, estimate
STEPS = 4
TYPES_CSV, TYPES_IMAGE = "CSV file (label,type)", "type image layer"


def compute(labels, spacing, types, *, smoothing=1, background=0, keep_flagged=False):
    """Measure and estimate (a generator for the thread worker): yields ``(step, message)``
    and returns ``(tissue, table, result, error)``; ``result`` is None and ``error`` the
    reason when no estimate can be made (the measurement is still returned)."""
    from .. import measure
    from ..estimate import estimate

    yield 0, "reading the labels"
    labels = np.asarray(labels)
    if hasattr(types, "shape"):
        types = np.asarray(types)
    yield 1, "measuring cells and contacts"
    tissue = measure.from_labels(labels, spacing, types=types, background=background, smoothing=smoothing,
                                 keep_flagged=keep_flagged)
    yield 2, "per-cell signatures"
    table = cell_table(tissue)
    yield 3, "estimating sigma (a new resolution computes its calibration first: minutes)"
    result, error = None, None
    try:
        result = estimate(tissue, progress=False)
    except ValueError as exc:
        error = str(exc)
    yield 4, "done"
    return tissue, table, result, error


def parse_spacing(text) -> tuple:
    """(dz, dy, dx) from "dz dy dx" (commas allowed)."""
    parts = str(text).replace(",", " ").split()
    try:
        values = tuple(float(v) for v in parts)
    except ValueError:
        values = ()
    if len(values) != 3 or min(values) <= 0:
        raise ValueError(f"spacing must be three positive numbers 'dz dy dx' in micrometres; got {text!r}")
    return values


class HitgeomWidget(Container):
    """Measure and estimate the interfacial tension of a segmented stack in napari."""

    def __init__(self, napari_viewer):
        super().__init__(labels=False)
        self.viewer = napari_viewer
        self.tissue = self.table = self.result = None
        self.error = None
        self.worker = None
        self.figure = None
        self._canvas = None
        self._labels_layer = None
        self.colour_layer = None

        self.labels = ComboBox(label="labels", choices=self._labels_choices, tooltip="the segmented stack")
        self.types_from = RadioButtons(label="types from", choices=[TYPES_CSV, TYPES_IMAGE], value=TYPES_CSV)
        self.types_file = FileEdit(label="types CSV", mode="r", filter="*.csv")
        self.types_layer = ComboBox(label="type image", choices=self._labels_choices,
                                    tooltip="a Labels layer holding each voxel's type (each cell takes its majority)")
        self.spacing = LineEdit(label="spacing dz dy dx (um)", tooltip="read from the layer's scale")
        self.smoothing = SpinBox(label="smoothing passes", value=1, min=0, max=3)
        self.background = SpinBox(label="background label", value=0, min=0, max=2**31 - 1)
        self.run_button = PushButton(text="Measure and estimate")
        self.progress = ProgressBar(label="progress", min=0, max=STEPS, value=0)
        self.status = Label(label="", value="")
        self.column = ComboBox(label="colour cells by", choices=self._column_choices,
                               tooltip="a per-cell column of the measurement")
        self.headline = Label(label="", value="")
        rows = [self.labels, self.types_from, self.types_file, self.types_layer, self.spacing, self.smoothing,
                self.background, self.run_button, self.progress, self.status, self.column, self.headline]
        for w in rows:
            self.append(w)
        for w in (self.status, self.headline):
            w.native.setWordWrap(True)
        self.types_layer.visible = False
        self.native.setMaximumWidth(660)  # a dock beside the canvas, not over it

        self.labels.changed.connect(self._on_labels)
        self.types_from.changed.connect(self._on_types_from)
        self.run_button.clicked.connect(self.run)
        self.column.changed.connect(self.colour)
        for ev in (napari_viewer.layers.events.inserted, napari_viewer.layers.events.removed):
            ev.connect(self._reset_layer_choices)
        self._reset_layer_choices()
        self._on_labels(self.labels.value)

    # -- choices ------------------------------------------------------------------------------
    def _reset_layer_choices(self, _event=None):
        self.labels.reset_choices()
        self.types_layer.reset_choices()

    def _column_choices(self, _widget=None):
        return [] if self.table is None else colour_columns(self.table)

    def _labels_choices(self, _widget=None):
        import napari

        return [(layer.name, layer) for layer in self.viewer.layers if isinstance(layer, napari.layers.Labels)]

    def _on_labels(self, layer):
        if layer is None:
            return
        if layer.metadata.get("spacing_recorded") is False:  # hitgeom's reader found none in the file
            self.spacing.value = ""
            self.status.value = "the file records no voxel spacing: enter dz dy dx in micrometres"
        elif layer.ndim >= 3:
            self.spacing.value = " ".join(f"{v:.10g}" for v in layer.scale[-3:])
        if self.types_layer.value is layer:  # a different layer for the types, if there is one
            others = [c for c in self._labels_choices() if c[1] is not layer]
            if others:
                self.types_layer.value = others[0][1]

    def _on_types_from(self, value):
        self.types_file.visible = value == TYPES_CSV
        self.types_layer.visible = value == TYPES_IMAGE

    # -- running ------------------------------------------------------------------------------
    def _inputs(self):
        layer = self.labels.value
        if layer is None:
            raise ValueError("open a label stack first (a Labels layer)")
        if not str(self.spacing.value).strip():
            raise ValueError("the voxel spacing is unknown (the file records none): enter dz dy dx in micrometres")
        spacing = parse_spacing(self.spacing.value)
        if self.types_from.value == TYPES_IMAGE:
            tl = self.types_layer.value
            if tl is None or tl is layer:
                raise ValueError("choose a type image: a Labels layer other than the labels")
            if tuple(tl.data.shape) != tuple(layer.data.shape):
                raise ValueError(f"the type image has shape {tuple(tl.data.shape)}; the labels "
                                 f"{tuple(layer.data.shape)}")
            types = tl.data
        else:
            path = self.types_file.value
            if not path or not str(path).strip() or str(path) == "." or not path.is_file():
                raise ValueError("choose the cell types: a CSV with columns label,type (or a type image layer)")
            types = str(path)
        return layer, spacing, types

    def run(self, _=None):
        """Start measuring and estimating in a thread worker (returns it; None on bad input)."""
        from napari.qt.threading import create_worker

        try:
            layer, spacing, types = self._inputs()
        except ValueError as exc:
            self._fail(str(exc))
            return None
        self._labels_layer = layer
        self.error = None
        self.result = None
        self.run_button.enabled = False
        self.progress.value = 0
        self.headline.value = ""
        self.worker = create_worker(compute, layer.data, spacing, types, smoothing=int(self.smoothing.value),
                                    background=int(self.background.value), _start_thread=False)
        self.worker.yielded.connect(self._on_progress)
        self.worker.returned.connect(self._on_done)
        self.worker.errored.connect(lambda exc: self._fail(str(exc)))
        self.worker.finished.connect(lambda: setattr(self.run_button, "enabled", True))
        self.worker.start()
        return self.worker

    def _on_progress(self, step):
        k, message = step
        self.progress.value = k
        self.status.value = message

    def _fail(self, message):
        self.error = message
        self.status.value = f"error: {message}"
        self.run_button.enabled = True

    def _on_done(self, out):
        self.tissue, self.table, self.result, error = out
        layer = self._labels_layer
        layer.features = self.table.assign(index=self.table["label"].astype(np.int64))
        previous = self.column.value
        with self.column.changed.blocked():
            self.column.reset_choices()
            if previous in self.column.choices:
                self.column.value = previous
        self.colour(self.column.value)
        if self.result is not None:
            r = self.result
            self.headline.value = (f"{r.statement}\n{r.n_interface_cells} interface cells; verdict: {r.verdict}"
                                   + (f"; {len(r.warnings)} warning(s): " + " | ".join(r.warnings)
                                      if r.warnings else ""))
            self.show_figure()
        else:
            self.error = error
            self.headline.value = f"no estimate: {error}"
        self.status.value = f"measured {len(self.table)} cells"

    # -- showing ------------------------------------------------------------------------------
    def colour(self, column=None):
        """Show (or update) the Image layer ``hitgeom: COLUMN``: each cell's voxels hold its value."""
        column = column or self.column.value
        if self.table is None or not column or column not in self.table.columns:
            return None
        layer = self._labels_layer
        values = self.table[column].to_numpy(float)
        image = lookup_image(layer.data, self.table["label"].to_numpy(), values)
        finite = values[np.isfinite(values)]
        lo, hi = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 1.0)
        if hi <= lo:
            hi = lo + 1.0
        # the colour scale spans the 2nd-98th percentile: a few cut or flagged cells do not wash it out
        clim = tuple(float(v) for v in np.percentile(finite, [2, 98])) if finite.size > 10 else (lo, hi)
        if clim[1] <= clim[0]:
            clim = (lo, hi)
        out = self.colour_layer
        if out is not None and out in self.viewer.layers and out.data.shape == image.shape:
            out.data = image
            out.name = f"hitgeom: {column}"
        else:
            out = self.viewer.add_image(image, name=f"hitgeom: {column}", scale=layer.scale,
                                        translate=layer.translate, colormap="viridis", blending="translucent")
            self.colour_layer = out
        out.contrast_limits_range = (lo, hi)
        out.contrast_limits = clim
        out.metadata["column"] = column
        out.metadata["label_layer"] = layer.name
        return out

    def show_figure(self):
        """The estimate's figure (calibration curves, posterior of sigma) in a matplotlib canvas."""
        import matplotlib.pyplot as plt
        from matplotlib.backends.backend_qtagg import FigureCanvasQTAgg

        fig = self.result.figure()
        plt.close(fig)  # keep it out of pyplot's windows: it lives in the widget
        if self._canvas is not None:
            self.native.layout().removeWidget(self._canvas)
            self._canvas.deleteLater()
        self.figure = fig
        self._canvas = FigureCanvasQTAgg(fig)
        self._canvas.setMinimumSize(600, 460)
        self.native.layout().addWidget(self._canvas)
        self._canvas.draw()
