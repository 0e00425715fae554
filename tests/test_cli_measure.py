"""hitgeom measure on a rasterised tissue: outputs, spacing rules, clean errors."""

import json

import numpy as np
import pandas as pd

from hitgeom import data
from hitgeom.cli import main


def _stack(tmp_path, with_spacing=True, dtype=np.uint16):
    points, box = data.random_points(216, seed=3)
    labels, spacing = data.rasterize(points, box, voxels_per_l0=8)
    kw = {"labels": labels.astype(dtype)}
    if with_spacing:
        kw["spacing"] = spacing
    np.savez(tmp_path / "stack.npz", **kw)
    codes = points[:, 2] >= box[2] / 2
    pd.DataFrame({"label": np.arange(1, 217), "type": np.where(codes, "meso", "ecto")}).to_csv(
        tmp_path / "types.csv", index=False)
    return tmp_path / "stack.npz", tmp_path / "types.csv", spacing


def test_measure_writes_tables_signatures_and_figure(tmp_path, capsys):
    stack, types, _ = _stack(tmp_path)
    out = tmp_path / "out"
    assert main(["measure", str(stack), "--types", str(types), "-o", str(out), "--n-boot", "50", "--no-progress"]) == 0
    names = {p.name for p in out.iterdir()}
    assert {"cells.csv", "facets.csv", "signatures.json", "signatures.png", "registry.csv"} <= names
    sig = json.loads((out / "signatures.json").read_text())
    for key in ("s_boundary", "nematic_order", "registry", "delta_z", "facet_mean_observable_area_l0"):
        assert {"value", "ci_low", "ci_high", "n"} <= set(sig[key])
    assert sig["registry"]["n"] > 10
    cells = pd.read_csv(out / "cells.csv")
    assert len(cells) == 216 and set(cells["type"]) == {"ecto", "meso"}


def test_missing_spacing_is_refused_with_the_fix(tmp_path, capsys):
    stack, types, spacing = _stack(tmp_path, with_spacing=False)
    out = tmp_path / "out"
    assert main(["measure", str(stack), "--types", str(types), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert "--spacing DZ DY DX" in err and len(err.strip().splitlines()) == 1
    assert not out.exists()  # nothing half-written
    args = ["measure", str(stack), "--types", str(types), "-o", str(out), "--n-boot", "10",
            "--no-figure", "--no-progress", "--spacing", *map(str, spacing)]
    assert main(args) == 0


def test_float_image_and_bad_types_exit_2(tmp_path, capsys):
    stack, types, _ = _stack(tmp_path, dtype=np.float32)
    assert main(["measure", str(stack), "--types", str(types), "-o", str(tmp_path / "o")]) == 2
    assert "astype(np.uint32)" in capsys.readouterr().err
    stack, _, _ = _stack(tmp_path)
    (tmp_path / "one.csv").write_text("label,type\n" + "".join(f"{i},A\n" for i in range(1, 217)))
    assert main(["measure", str(stack), "--types", str(tmp_path / "one.csv"), "-o", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "one cell type only" in err and "Traceback" not in err
    assert main(["measure", str(stack), "--types", str(tmp_path / "nope.csv"), "-o", str(tmp_path / "o")]) == 2


def test_measure_a_surface_mesh(tmp_path, capsys):
    """Two unit cubes sharing a face, as one multi-material surface (labels per triangle)."""
    import meshio
    import trimesh

    a = trimesh.creation.box(bounds=[[0, 0, 0], [1, 1, 1]])
    b = trimesh.creation.box(bounds=[[1, 0, 0], [2, 1, 1]])
    ta, tb = a.triangles, b.triangles
    shared_a = np.isclose(ta[:, :, 0], 1).all(axis=1)
    shared_b = np.isclose(tb[:, :, 0], 1).all(axis=1)
    tris = np.concatenate([ta, tb[~shared_b]])
    labs = np.concatenate([np.where(shared_a[:, None], [1, 2], [1, 0]), np.tile([2, 0], ((~shared_b).sum(), 1))])
    mesh = meshio.Mesh(tris.reshape(-1, 3), [("triangle", np.arange(len(tris) * 3).reshape(-1, 3))],
                       cell_data={"BoundaryLabels": [labs]})
    mesh.write(tmp_path / "cubes.vtu")
    (tmp_path / "t.csv").write_text("label,type\n1,A\n2,B\n")
    out = tmp_path / "out"
    assert main(["measure", str(tmp_path / "cubes.vtu"), "--types", str(tmp_path / "t.csv"), "-o", str(out),
                 "--n-boot", "10", "--no-figure"]) == 0
    cells = pd.read_csv(out / "cells.csv")
    np.testing.assert_allclose(cells["volume"], 1.0)
    np.testing.assert_allclose(cells["area"], 6.0)
    facets = pd.read_csv(out / "facets.csv")
    assert len(facets) == 1 and facets["area"].iloc[0] == 1.0 and facets["nx"].iloc[0] == 1.0
    report = json.loads(capsys.readouterr().out)
    assert report["warnings"]  # both cubes touch background: no cell to rest signatures on
