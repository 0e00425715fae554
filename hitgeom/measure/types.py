"""Cell types of a segmentation: from a CSV (label,type), a mapping or a type image."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np
import pandas as pd


def read_type_csv(path) -> pd.Series:
    """A ``label,type`` CSV as a Series (index: integer labels, values: type names)."""
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"no such type file: {path}")
    df = pd.read_csv(path)
    cols = {c.lower().strip(): c for c in df.columns}
    if "label" not in cols or "type" not in cols:
        raise ValueError(f"{path} needs the columns 'label' and 'type'; it has {', '.join(map(str, df.columns))}")
    lab = pd.to_numeric(df[cols["label"]], errors="coerce")
    if lab.isna().any() or (lab != np.round(lab)).any():
        raise ValueError(f"{path}: the 'label' column must hold whole numbers")
    if lab.duplicated().any():
        raise ValueError(f"{path}: label {int(lab[lab.duplicated()].iloc[0])} is listed twice")
    return pd.Series(df[cols["type"]].astype(str).to_numpy(), index=lab.astype(np.int64).to_numpy())


def majority_types(labels, type_image, n_labels: int, slab: int = 32, *, lut=None) -> pd.Series:
    """Each label's most frequent value in a type image of the same shape (read slab by slab).

    ``lut`` (sorted label values) renumbers sparse labels to 0 .. n_labels - 1 for the count;
    the result is indexed by the labels themselves either way."""
    if tuple(type_image.shape) != tuple(labels.shape):
        raise ValueError(f"the type image has shape {tuple(type_image.shape)}; the labels {tuple(labels.shape)}")
    values = set()
    for z0 in range(0, labels.shape[0], slab):
        values.update(np.unique(np.asarray(type_image[z0 : z0 + slab])).tolist())
    values = np.array(sorted(values))
    T = len(values)
    votes = np.zeros(n_labels * T)
    for z0 in range(0, labels.shape[0], slab):
        lab = np.asarray(labels[z0 : z0 + slab]).ravel().astype(np.int64)
        if lut is not None:
            lab = np.searchsorted(lut, lab)
        code = np.searchsorted(values, np.asarray(type_image[z0 : z0 + slab]).ravel())
        votes += np.bincount(lab * T + code, minlength=n_labels * T)
    best = votes.reshape(n_labels, T).argmax(axis=1)
    return pd.Series([str(v) for v in values[best]], index=np.arange(n_labels) if lut is None else lut)


def resolve_types(types, labels_present: np.ndarray, *, shape=None) -> np.ndarray:
    """Type names (str) for ``labels_present`` from a mapping, Series, CSV path or an already
    resolved per-label Series; every label needs a type."""
    if isinstance(types, (str, Path)):
        table = read_type_csv(types)
    elif isinstance(types, pd.Series):
        table = types
    elif isinstance(types, Mapping):
        table = pd.Series({int(k): str(v) for k, v in types.items()})
    else:
        raise ValueError(
            "types must be a CSV path (label,type), a mapping {label: type}, a pandas Series or a type image"
        )
    missing = np.setdiff1d(labels_present, table.index.to_numpy())
    if missing.size:
        shown = ", ".join(str(int(v)) for v in missing[:5])
        hint = ("; PlantSeg marks the background with label 1: give --background 1 (background=1)"
                if 1 in missing else "")
        raise ValueError(
            f"{missing.size} label(s) have no type in the type map (e.g. {shown}): add them, or "
            f"set them to background in the segmentation{hint}"
        )
    return table.loc[labels_present].astype(str).to_numpy()
