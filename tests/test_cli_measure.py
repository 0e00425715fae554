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


def _ovule_types(tmp_path):
    import h5py

    with h5py.File(data.path("plantseg_sample_ovule.h5")) as f:
        labels = np.unique(f["label"][:])
    labels = labels[labels > 0]
    p = tmp_path / "ovule_types.csv"
    pd.DataFrame({"label": labels, "type": np.where(np.arange(len(labels)) % 2, "inner", "outer")}).to_csv(p, index=False)
    return p


def test_a_stack_with_nothing_to_estimate_says_why(tmp_path, capsys):
    """The bundled PlantSeg ovule: every cell touches the image border or background. estimate
    says so in one line (exit 2); measure's figure says so instead of drawing empty axes."""
    stack, types = data.path("plantseg_sample_ovule.h5"), _ovule_types(tmp_path)
    assert main(["estimate", str(stack), "--types", str(types), "-o", str(tmp_path / "e"), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err
    assert "0 of 47 cells are whole and unflagged" in err and "touch the image border" in err
    assert main(["measure", str(stack), "--types", str(types), "-o", str(tmp_path / "m"), "--no-progress",
                 "--n-boot", "10"]) == 0
    meta = json.loads((tmp_path / "m" / "signatures.json").read_text())["_meta"]
    assert meta["exclusions"]["interface"] == 0 and meta["exclusions"]["cut"] == 47
    assert any("no interface cell" in w for w in meta["warnings"])

    from hitgeom import measure
    from hitgeom.measure.figure import signature_figure
    from hitgeom.measure.io import read_labels

    lab, sp = read_labels(stack)
    t = measure.from_labels(lab, sp, types=str(types))
    fig = signature_figure(measure.orientation(t), measure.heterotypic_facets(t), measure.registry(t),
                           measure.heights(t), reason=measure.exclusions(t)["reason"])
    drawn = [txt.get_text() for ax in fig.axes for txt in ax.texts]
    assert len(fig.axes) == 1 and any("No interface cell" in d and "47 touch the image border" in d for d in drawn)


def test_quality_flags_reach_cells_csv_and_keep_flagged_keeps_them(tmp_path, capsys):
    """Merged cells are flagged in cells.csv with their reason and left out of the counts;
    --keep-flagged keeps them in."""
    from hitgeom.calibrate import default_table_path

    with np.load(default_table_path() / "work" / "s0-5.500_sigma-1.2000_r0" / "snapshot_3.npz") as d:
        pts, types, box = d["positions"], d["types"], d["box"]
    labels, spacing, cells = data.rasterize_view(pts, box, voxels_per_l0=8, z_factor=2,
                                                 centre=box / 2 + [0, 0, box[2] / 4])
    tmap = {i + 1: "AB"[types[c]] for i, c in enumerate(cells)}
    merged, rec = data.merge_cells(labels, 0.03, types=tmap, seed=2)
    np.savez(tmp_path / "m.npz", labels=merged, spacing=spacing * 7.3)
    pd.DataFrame({"label": list(tmap), "type": list(tmap.values())}).to_csv(tmp_path / "t.csv", index=False)
    runs = {}
    for extra in ([], ["--keep-flagged"]):
        out = tmp_path / ("keep" if extra else "drop")
        assert main(["measure", str(tmp_path / "m.npz"), "--types", str(tmp_path / "t.csv"), "-o", str(out),
                     "--n-boot", "10", "--no-figure", "--no-progress", *extra]) == 0
        runs[bool(extra)] = (pd.read_csv(out / "cells.csv"), json.loads((out / "signatures.json").read_text()))
    cells, sig = runs[False]
    inside = cells[~cells["cut"]]
    survivors = set(rec["label"]) & set(inside["label"])
    assert survivors and inside.set_index("label").loc[sorted(survivors), "flag_merged"].mean() > 0.9
    assert inside["flag_reason"].fillna("").str.startswith("merged").sum() >= len(survivors) * 0.9
    assert sig["_meta"]["quality"]["counts"]["merged"] >= len(survivors) * 0.9
    kept_cells, kept = runs[True]
    assert not kept_cells["flagged"].any() and kept_cells["flag_merged"].sum() == cells["flag_merged"].sum()
    assert kept["_meta"]["n_interface_cells"] + kept["_meta"]["n_bulk_cells"] > \
        sig["_meta"]["n_interface_cells"] + sig["_meta"]["n_bulk_cells"]


def test_outputs_are_strict_json_with_schema_and_hold_one_run(tmp_path, capsys):
    """signatures.json is strict JSON (no bare NaN) and says what wrote it; a rerun into the same
    directory leaves none of the earlier run's files behind; an unwritable output is refused
    before the work."""
    from hitgeom import __version__

    stack, types, _ = _stack(tmp_path)
    out = tmp_path / "out"
    assert main(["measure", str(stack), "--types", str(types), "-o", str(out), "--n-boot", "20", "--no-progress"]) == 0
    assert (out / "signatures.png").exists()

    def refuse(name):
        raise ValueError(f"bare {name} in strict JSON")

    sig = json.loads((out / "signatures.json").read_text(), parse_constant=refuse)
    assert sig["schema"] == "hitgeom.signatures/1" and sig["hitgeom_version"] == __version__
    assert main(["measure", str(stack), "--types", str(types), "-o", str(out), "--n-boot", "20", "--no-progress",
                 "--no-figure", "--overwrite"]) == 0
    assert not (out / "signatures.png").exists() and (out / "cells.csv").exists()
    capsys.readouterr()
    (tmp_path / "file").write_text("")
    assert main(["measure", str(stack), "--types", str(types), "-o", str(tmp_path / "file")]) == 2
    assert "not a directory" in capsys.readouterr().err
