"""Small inputs for the command-line tests: a rasterised tissue with its spacing and types."""

import numpy as np
import pandas as pd
import pytest

from hitgeom import data


def write_stack(d, *, with_spacing=True, background_slab=0, z_factor=1.0):
    """stack.npz (216 cells, 48^3 voxels at 8 per l0, z spacing ``z_factor`` times the in-plane)
    and types.csv in ``d``; returns (stack, types, spacing, labels)."""
    points, box = data.random_points(216, seed=3)
    labels, spacing = data.rasterize(points, box, voxels_per_l0=8, z_factor=z_factor)
    labels = labels.astype(np.uint16)
    if background_slab:
        labels[:, :, :background_slab] = 0
    kw = {"labels": labels}
    if with_spacing:
        kw["spacing"] = spacing
    np.savez(d / "stack.npz", **kw)
    codes = points[:, 2] >= box[2] / 2
    pd.DataFrame({"label": np.arange(1, 217), "type": np.where(codes, "meso", "ecto")}).to_csv(
        d / "types.csv", index=False)
    return d / "stack.npz", d / "types.csv", spacing, labels


@pytest.fixture
def stack(tmp_path):
    return write_stack(tmp_path)


def measure_args(stack, types, out, *extra):
    return ["measure", str(stack), "--types", str(types), "-o", str(out), "--n-boot", "10", "--no-progress", *extra]


def one_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err
    return lines[0]
