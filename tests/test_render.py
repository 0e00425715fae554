"""Off-screen rendering of a tissue (pyvista): a picture with cells and rods, clear errors."""

import numpy as np

from hitgeom.cli import main


def _bilayer(tmp_path):
    from hitgeom.sim import SimParams, initial_state

    start = initial_state(SimParams(n=64), seed=2)
    pts, types, box = start.positions, start.types, start.box
    np.savez(tmp_path / "t.npz", positions=pts, types=types, box=box)
    return tmp_path / "t.npz"


def test_render_writes_a_picture_of_the_interface_cells(tmp_path):
    import pyvista  # noqa: F401  (a test extra)
    from PIL import Image

    src = _bilayer(tmp_path)
    assert main(["render", str(src), "-o", str(tmp_path / "r.png")]) == 0
    img = np.asarray(Image.open(tmp_path / "r.png").convert("RGB")).astype(float)
    assert img.shape[0] >= 600 and img.std() > 10  # not blank
    red = (img[..., 0] > 150) & (img[..., 1] < 80) & (img[..., 2] < 100)
    assert red.sum() > 50  # the rods
    assert main(["render", str(src), "-o", str(tmp_path / "x.png"), "--type", "5"]) == 2
