"""Accuracy of the label-volume path against the exact tessellation (the table in docs/measure.md).

Usage: python benchmarks/accuracy_labels.py [--n 512] [--voxels 12]

Rasterises a periodic Voronoi tissue (nearest seed per voxel), isotropically and with z spacing
3x, measures it with ``hitgeom.measure.from_labels`` and prints the median relative errors of
volumes, surfaces and contact areas (> 0.05 l0^2) of the cells that do not touch the image box,
and the nematic-order baseline of isotropic Poisson cells at a flat interface.
"""

from __future__ import annotations

import argparse
from collections import defaultdict

import numpy as np


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=512)
    ap.add_argument("--voxels", type=float, default=12.0)
    args = ap.parse_args(argv)

    from hitgeom import data, measure
    from hitgeom.geometry import tessellate
    from hitgeom.measure import Tissue

    points, box = data.random_points(args.n, seed=5)
    codes = (points[:, 2] >= box[2] / 2).astype(int)
    exact = tessellate(points, box)
    ref = defaultdict(float)
    for (i, j), a in zip(exact.facet_pairs, exact.facet_areas):
        ref[(i + 1, j + 1)] += a
    print("| | volumes | surfaces | contacts | heterotypic contacts |")
    print("|---|---|---|---|---|")
    for zf in (1.0, 3.0):
        labels, spacing = data.rasterize(points, box, voxels_per_l0=args.voxels, z_factor=zf)
        t = measure.from_labels(labels, spacing, types={i + 1: "AB"[c] for i, c in enumerate(codes)}, smoothing=0)
        ok = ~(t.cells["cut"] | t.cells["background"]).to_numpy()
        idx = t.cells["label"].to_numpy()[ok] - 1
        dv = np.abs(t.cells["volume"].to_numpy()[ok] / exact.volumes[idx] - 1)
        ds = np.abs(t.cells["area"].to_numpy()[ok] / exact.areas[idx] - 1)
        flagged = dict(zip(t.cells["label"], ~ok))
        rel, het = [], []
        for i, j, a in zip(t.facets["i"], t.facets["j"], t.facets["area"]):
            if not flagged[i] and not flagged[j] and ref.get((i, j), 0) > 0.05:
                rel.append(abs(a / ref[(i, j)] - 1))
                het.append(codes[i - 1] != codes[j - 1])
        rel, het = np.array(rel), np.array(het)
        print(f"| z spacing {zf:g}x | {100 * np.median(dv):.2f} % | {100 * np.median(ds):.2f} % | "
              f"{100 * np.median(rel):.1f} % | {100 * np.median(rel[het]):.1f} % |")
    print()
    for seed in (4, 5, 6):
        p, b = data.random_points(4096, seed=seed)
        tis = Tissue.from_tessellation(tessellate(p, b), (p[:, 2] >= b[2] / 2).astype(int))
        o = measure.orientation(tis)
        cz = np.abs(o["axis_z"].to_numpy())
        print(f"Poisson cells, N = 4096, seed {seed}: S_n = {o['nematic'].mean():.3f} (local normals), "
              f"{np.mean(1.5 * cz**2 - 0.5):.3f} (exact plane normal)")


if __name__ == "__main__":
    main()
