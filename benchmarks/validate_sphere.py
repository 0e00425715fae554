"""Curved-interface validation: a tense sphere of type 1 inside type 0, exact path against label path.

Usage:
    python benchmarks/validate_sphere.py OUT/ [--n 2048] [--radius 4] [--sigma 1 0] [--steps 20000]
                                             [--snapshots 15000 17500 20000] [--n-boot 1000]

Simulates (resumable: each sigma is a :class:`hitgeom.sim.Simulation` directory with checkpoints
in ``OUT/sim_sigma-S/``, and every snapshot state is kept as ``OUT/states/sigma-S_step-K.npz``;
a state present is never recomputed) a sphere of type 1 of radius ``--radius`` l0 (the
round(4/3 pi r^3) cells nearest the box centre of a Poisson start) inside type 0, with the
calibration's dynamics (v0 = 0.1, D_r = 1, dt = 0.01, kinetic engine; ``sim/calibration.toml``).
Each snapshot is measured twice:

- exact path: ``Tissue.from_tessellation`` on the periodic tessellation;
- label path: ``data.rasterize`` (12 voxels per l0, z spacing 2x, spacing in l0) after a periodic
  shift that puts the sphere's centre at the box centre (``--shift quarter`` shifts a quarter box
  in z instead, as ``benchmarks/validate_estimate.py`` does for bilayers: that cuts the sphere
  with the image border), then ``measure.from_labels`` with types indexed by label = i + 1;

signature by signature (``hitgeom.measure.bootstrap.signature_samples``; labels smoothed as
hitgeom does by default, ``--smoothing``), heterotypic facet by facet (pairs of labels i + 1,
j + 1 against exact pairs i, j), and with ``hitgeom.estimate.estimate`` on both paths, with all
eight signatures and without the two facet signatures (the label path against the calibration
seen through its resolution, or with ``--label-calibration exact --smoothing 0`` against the exact
calibration plus the bundled label systematics). Two checks tell
the causes apart: a flat calibration bilayer voxelised with its normal along z, along x and at 45
degrees to the grid (``controls.csv``: grid orientation), and the sphere's Laplace pressure,
volumes, shape indices and second-layer interface cells on the exact path (``curvature.csv``:
the physics of a curved interface).

Writes ``signatures.csv`` (one row per snapshot and path), ``estimates.csv`` (with the pulls of
each signature at the best fit), ``facet_match.csv`` (counts and areas of the facet match per
snapshot), ``facets.csv`` (the pair-by-pair match of the last snapshot of each sigma),
``controls.csv``, ``curvature.csv`` and ``summary.json`` (coverage at sigma > 0, "below
detection" at sigma = 0, why an interval misses, notes) into OUT, and prints the tables.
Measured results: docs/validation.md, "Curved interface".
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from hitgeom.calibrate.runner import stored_states
from hitgeom.measure.labels import SMOOTHING

SIGNATURES = ("s_boundary", "s_bulk", "nematic_order", "elongation", "registry", "delta_z",
              "facet_fraction_below_min", "facet_mean_observable_area_l0")


def sphere_types(points, box, radius):
    """Type 1 for the round(4/3 pi r^3 N / V) points nearest the box centre, type 0 elsewhere."""
    n = len(points)
    k = int(round(4.0 / 3.0 * np.pi * radius**3 * n / np.prod(box)))
    d = points - np.asarray(box) / 2
    types = np.zeros(n, dtype=np.int64)
    types[np.argsort((d**2).sum(axis=1), kind="stable")[:k]] = 1
    return types


def state_path(out, sigma, step):
    return Path(out) / "states" / f"sigma-{sigma:.4f}_step-{step}.npz"


def simulate(out, *, n, s0, sigma, radius, steps, snapshots, seed, progress=True):
    """Run (or resume) one sphere simulation; returns the paths of its snapshot states."""
    from hitgeom.sim import SimParams, Simulation

    out = Path(out)
    paths = [state_path(out, sigma, k) for k in snapshots]
    if all(p.exists() for p in paths):
        return paths
    params = SimParams(n=n, s0=s0, sigma=sigma, v0=0.1, Dr=1.0, dt=0.01, seed=seed, steps=steps,
                       initial="random", types="random", log_every=500, trajectory_every=0,
                       checkpoint_every=500, kinetic=True)
    sim_dir = out / f"sim_sigma-{sigma:.4f}"
    if (sim_dir / "checkpoint.npz").exists():
        sim = Simulation(params, sim_dir, resume=True, progress=progress)
    else:
        sim = Simulation(params, sim_dir, progress=progress)
        # the sphere replaces the random halves before the first step; the checkpoint keeps the
        # types, so a resumed run goes on with them
        sim.state = replace(sim.state, types=sphere_types(sim.state.positions, sim.state.box, radius))
        sim._checkpoint()
    paths[0].parent.mkdir(parents=True, exist_ok=True)
    for target, path in zip(snapshots, paths):
        if path.exists():
            continue
        if sim.state.step > target:  # resumed past a snapshot that was never saved
            raise RuntimeError(f"{sim_dir} is at step {sim.state.step}, past the unsaved snapshot {target}; "
                               "delete the directory to rerun it")
        t0 = time.perf_counter()
        st = sim.run(until=target)
        print(f"sigma = {sigma:g}: step {st.step} ({time.perf_counter() - t0:.0f} s)", flush=True)
        tmp = path.with_suffix(".tmp.npz")
        np.savez_compressed(tmp, positions=st.positions, types=st.types, box=st.box, step=st.step,
                            sigma=sigma, s0=s0, radius=radius, seed=seed)
        tmp.replace(path)
    return paths


def load_state(path):
    with np.load(path) as d:
        return d["positions"], d["types"].astype(int), d["box"]


def centre_shift(points, types, box):
    """The periodic shift that moves the circular mean of the type-1 cells to the box centre."""
    ang = 2 * np.pi * points[types == 1] / box
    mean = np.arctan2(np.sin(ang).mean(axis=0), np.cos(ang).mean(axis=0)) / (2 * np.pi) * box
    return np.mod(box / 2 - mean + box / 2, box) - box / 2


def tilt45(points, types, box):
    """The same periodic state rotated by 45 degrees about x: the supercell spanned by (0, L, L)
    and (0, -L, L) holds two copies and is the box (Lx, sqrt(2) L, sqrt(2) L) in the rotated
    frame, so a bilayer's interfaces (normal z) end up with normal (0, -1, 1) / sqrt(2)."""
    L = box[1]
    if not np.isclose(box[1], box[2]):
        raise ValueError("tilt45 needs a box with Ly = Lz")
    q = np.vstack([points, points + [0.0, L, 0.0]])
    c = np.sqrt(0.5)
    y, z = c * q[:, 1] - c * q[:, 2], c * q[:, 1] + c * q[:, 2]
    nb = np.array([box[0], np.sqrt(2) * L, np.sqrt(2) * L])
    return np.mod(np.stack([q[:, 0], y, z], axis=1), nb), np.concatenate([types, types]), nb


def tissues(points, types, box, *, voxels=12.0, z_factor=2.0, shift=np.zeros(3), smoothing=0):
    """(exact tissue, label tissue, spacing): the periodic tessellation, and its rasterisation
    after a periodic ``shift``, measured as a label volume with types indexed by label = i + 1."""
    import pandas as pd

    from hitgeom import data, measure
    from hitgeom.geometry import tessellate

    exact = measure.Tissue.from_tessellation(tessellate(points, box), types)
    pts = np.mod(points + shift, box)
    labels, spacing = data.rasterize(pts, box, voxels_per_l0=voxels, z_factor=z_factor)
    tmap = pd.Series(np.array(["A", "B"])[types], index=np.arange(1, len(pts) + 1))
    lab = measure.from_labels(labels, spacing, types=tmap, unit="l0", smoothing=smoothing, progress=False)
    return exact, lab, spacing


def signatures_of(tissue):
    from hitgeom.measure.bootstrap import signature_samples

    values, _, counts = signature_samples(tissue, n_boot=0)
    return {**{k: float(values[k]) for k in SIGNATURES}, **counts, "l0": tissue.l0}


def match_facets(exact, lab, a_min=None):
    """Heterotypic facets of both paths matched by cell pair (label i + 1 = exact cell i), over
    the pairs of cells that the label path keeps (neither cell flagged): one row per pair present
    in either path with its areas in units of each path's l0 (0 where a path has no facet) and
    the pair's area-weighted |n_z| in the exact tessellation."""
    import pandas as pd

    from hitgeom.measure import signatures as sig

    a_min = sig.A_MIN if a_min is None else a_min
    fl = sig.heterotypic_facets(lab, a_min=a_min)
    excl = pd.Series(sig.interface_cells(lab)["excluded"].to_numpy(), index=lab.cells["label"].to_numpy())
    fe = sig.heterotypic_facets(exact, a_min=a_min)
    keep = ~(excl.loc[fe.i.to_numpy() + 1].to_numpy() | excl.loc[fe.j.to_numpy() + 1].to_numpy())
    fe = fe[keep]
    nz = exact.facets.assign(w=lambda d: d.area * d.nz.abs()).groupby(["i", "j"]).agg(w=("w", "sum"), a=("area", "sum"))
    ge = fe.groupby(["i", "j"]).agg(area_exact=("area_l0", "sum"))
    gl = (fl.assign(i=fl.i - 1, j=fl.j - 1).groupby(["i", "j"]).agg(area_labels=("area_l0", "sum")))
    m = ge.join(gl, how="outer").fillna(0.0)
    nzj = nz.reindex(m.index)
    m["exact_nz"] = (nzj.w / nzj.a).to_numpy()
    m["exact_facet"] = nzj.a.notna().to_numpy() & (nzj.a.fillna(0) > 0).to_numpy()
    m = m.reset_index()
    m["observable_exact"] = m.area_exact >= a_min
    m["observable_labels"] = m.area_labels >= a_min
    return m


def facet_stats(m):
    """Counts and areas of the facet match: observable on both paths, only on the label path
    ('spurious': below a_min or no facet at all in the exact tessellation), only exact ('lost')."""
    both = m[m.observable_exact & m.observable_labels]
    spur = m[~m.observable_exact & m.observable_labels]
    lost = m[m.observable_exact & ~m.observable_labels]
    return {"observable_both": int(len(both)),
            "observable_both_area_ratio_median": float((both.area_labels / both.area_exact).median()),
            "observable_both_area_exact": float(both.area_exact.sum()),
            "observable_both_area_labels": float(both.area_labels.sum()),
            "spurious_observable": int(len(spur)), "spurious_mean_area_labels": float(spur.area_labels.mean()),
            "spurious_mean_area_exact": float(spur.area_exact.mean()),
            "spurious_without_exact_facet": int((~spur.exact_facet).sum()),
            "lost_observable": int(len(lost)),
            "pairs_exact": int((m.area_exact > 0).sum()), "pairs_labels": int((m.area_labels > 0).sum())}


def curvature(exact, types):
    """Diagnostics of the sphere on the exact path: fitted radius, mean volumes (the Laplace
    pressure compresses the inner cells), interface cells per type, and heights from the fitted
    sphere next to heights from the local planes (their spread per type, the Delta z of each)."""
    from hitgeom.measure import signatures as sig

    box = exact.box
    pos = exact.positions
    het, sign, fi, fj = sig._heterotypic(exact)
    f = exact.facets[het]
    fc = f[["x", "y", "z"]].to_numpy(float)
    centre0 = box / 2 - centre_shift(pos, types, box)
    rel = exact.delta(np.broadcast_to(centre0, fc.shape), fc)
    # algebraic sphere fit, area weighted: |p|^2 = 2 c.p + (R^2 - |c|^2)
    w = np.sqrt(f["area"].to_numpy(float))
    A = np.hstack([2 * rel, np.ones((len(rel), 1))]) * w[:, None]
    sol, *_ = np.linalg.lstsq(A, (rel**2).sum(axis=1) * w, rcond=None)
    c = sol[:3]
    R = float(np.sqrt(sol[3] + c @ c))
    centre = centre0 + c
    flags = sig.interface_cells(exact)
    inter = flags["interface"].to_numpy()
    cells_rel = exact.delta(np.broadcast_to(centre, pos.shape), pos)
    r = np.linalg.norm(cells_rel, axis=1)
    h_plane = sig.heights(exact)
    out = {"radius_fit": R, "facet_rms_from_sphere": float(np.sqrt(np.average(
        (np.linalg.norm(rel - c, axis=1) - R) ** 2, weights=f["area"].to_numpy(float))))}
    v = exact.cells["volume"].to_numpy(float)
    s = sig.shape_index(exact)["shape_index"].to_numpy()
    el = sig.orientation(exact).set_index("label")["elongation"]
    for t in (0, 1):
        m = inter & (types == t)
        out[f"n_interface_type{t}"] = int(m.sum())
        out[f"volume_interface_type{t}"] = float(v[m].mean())
        out[f"volume_bulk_type{t}"] = float(v[~inter & (types == t)].mean())
        out[f"shape_index_interface_type{t}"] = float(s[m].mean())
        out[f"elongation_interface_type{t}"] = float(el.loc[np.flatnonzero(m)].mean())
        out[f"delta_z_plane_type{t}"] = float(h_plane["height"].to_numpy()[types[inter] == t].std())
        out[f"delta_z_sphere_type{t}"] = float(r[m].std())
        out[f"mean_radius_interface_type{t}"] = float(r[m].mean())
    out["delta_z_plane"] = 0.5 * (out["delta_z_plane_type0"] + out["delta_z_plane_type1"])
    out["delta_z_sphere"] = 0.5 * (out["delta_z_sphere_type0"] + out["delta_z_sphere_type1"])
    # interface cells whose every heterotypic facet is below a_min: on the convex side, cells of
    # the second layer reach the sphere between those of the first (none in flat bilayers)
    f = sig.heterotypic_facets(exact)
    top = np.zeros(len(pos))
    np.maximum.at(top, f["i"].to_numpy(), f["area_l0"].to_numpy())
    np.maximum.at(top, f["j"].to_numpy(), f["area_l0"].to_numpy())
    weak = inter & (top < sig.A_MIN)
    out["n_interface_weak_type0"] = int((weak & (types == 0)).sum())
    out["n_interface_weak_type1"] = int((weak & (types == 1)).sum())
    h = h_plane.set_index("label")["height"]
    strong = np.flatnonzero(inter & ~weak)
    hs = h.loc[strong]
    out["delta_z_plane_without_weak"] = float(np.mean([hs[types[strong] == t].std() for t in (0, 1)]))
    reg = sig.registry(exact).set_index("label")["registry"]
    out["registry_all"] = float(reg.mean())
    out["registry_without_weak"] = float(reg.loc[reg.index.intersection(strong)].mean())
    # Laplace pressure: p = -dE/dV = -2 kv (V - 1) for kv = 1, inside bulk minus outside bulk
    out["laplace_dp"] = 2.0 * (out["volume_bulk_type0"] - out["volume_bulk_type1"])
    out["laplace_tension"] = out["laplace_dp"] * R / 2.0  # gamma = dp R / 2 (Young-Laplace)
    for t in (0, 1):
        m = ~inter & (types == t)
        out[f"shape_index_bulk_type{t}"] = float(s[m].mean())
    return out


NON_FACET = tuple(k for k in SIGNATURES if not k.startswith("facet_"))


def run_estimate(tissue, table, *, labels, n_boot, names=SIGNATURES, label_calibration="matched"):
    """hitgeom.estimate.estimate as a user calls it; a label tissue against the calibration
    seen through its resolution ("matched") or the exact one plus the label systematics."""
    from hitgeom.estimate import estimate

    kw = {"label_calibration": label_calibration} if labels else {}
    res = estimate(tissue, calibration=table, n_boot=n_boot, signatures=names, activity="table", progress=False, **kw)
    sg = res.sigma
    per = res.per_signature.set_index("signature")
    pulls = ((per["value"] - per["calibrated_at_map"]) / per["sd"]).to_dict()
    return {"sigma_median": sg["median"], "ci95_low": sg["ci95"][0], "ci95_high": sg["ci95"][1],
            "ci68_low": sg["ci68"][0], "ci68_high": sg["ci68"][1], "below_detection": bool(sg["below_detection"]),
            "upper95": sg["upper95"], "s0_map": res.s0["map"], "chi2_p": res.consistency["p_value"],
            "scale_factor": res.consistency.get("error_scale_factor"),
            "pulls": json.dumps({k: round(float(v), 2) for k, v in pulls.items()}),
            "own_sigma": json.dumps({k: (None if not np.isfinite(v) else round(float(v), 3))
                                     for k, v in per["sigma_median"].items()}),
            "warnings": " | ".join(res.warnings)}


def controls(table_dir, s0, sigma, *, voxels, z_factor, smoothing):
    """The voxelisation of a flat calibration bilayer (the table's own snapshot nearest (s0,
    sigma)) with its interface normal along z, along x and tilted by 45 degrees: label minus
    exact for every signature, and the facet match. Tells grid orientation from curvature."""
    table_dir = Path(table_dir)
    runs = sorted((table_dir / "work").glob("s0-*_sigma-*_r0"))
    if not runs:
        return [], None

    def grid(p):
        a = p.name.split("_")
        return float(a[0][3:]), float(a[1][6:])

    run = min(runs, key=lambda p: (abs(grid(p)[0] - s0), abs(np.log((grid(p)[1] + 0.01) / (sigma + 0.01)))))
    snap = stored_states(run)[-1]
    pts, types, box = load_state(snap)
    cases = {"normal z": (pts, types, box, np.array([0.0, 0.0, 0.25]) * box),
             "normal x": (pts[:, [2, 1, 0]], types, box[[2, 1, 0]], np.array([0.25, 0.0, 0.0]) * box[[2, 1, 0]]),
             "normal 45 deg (yz)": (*tilt45(pts, types, box), np.zeros(3))}
    rows = []
    for name, (p, t, b, shift) in cases.items():
        ex, lab, _ = tissues(p, t, b, voxels=voxels, z_factor=z_factor, shift=shift, smoothing=smoothing)
        e, l = signatures_of(ex), signatures_of(lab)
        rows.append({"control": name, "state": str(snap.relative_to(table_dir)),
                     **{f"{k}_exact": e[k] for k in SIGNATURES}, **{f"{k}_labels": l[k] for k in SIGNATURES},
                     **{f"{k}_diff": l[k] - e[k] for k in SIGNATURES}, **facet_stats(match_facets(ex, lab))})
    return rows, str(snap)


def why_not(row, diffs, syst, control_rows):
    """A sentence on why a 95 % interval misses the truth."""
    pulls = json.loads(row["pulls"])
    big = sorted(((k, v) for k, v in pulls.items() if abs(v) > 2.5), key=lambda kv: -abs(kv[1]))
    text = f"{row['path']} path misses sigma = {row['sigma_true']:g} at step {row['step']}: "
    text += (", ".join(f"{k} pulls {v:+.1f} sd from the best fit" for k, v in big) if big
             else "no single signature pulls")
    if row["path"] == "labels" and diffs is not None:
        bad = [(k, diffs[k], syst.get(k, 0.0)) for k in SIGNATURES
               if syst and abs(diffs[k]) > 3 * syst.get(k, np.inf)]
        if bad:
            text += "; on the same snapshot the label path differs from the exact path by " + ", ".join(
                f"{k} {d:+.3f} (label systematics allow {s:.3f})" for k, d, s in bad)
            tilt = [c for c in control_rows if c["control"].startswith("normal 45")]
            flat = [c for c in control_rows if c["control"] == "normal z"]
            if tilt and flat:
                text += ("; a flat calibration bilayer voxelised with its normal at 45 degrees to the grid shows "
                         + ", ".join(f"{k} {tilt[0][k + '_diff']:+.3f} (normal along z: {flat[0][k + '_diff']:+.3f})"
                                     for k, _, _ in bad)
                         + ": the voxelisation bias depends on the interface's angle to the grid, and the label "
                           "systematics were measured on grid-aligned bilayers only")
    return text


def main(argv=None):
    import pandas as pd

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out")
    ap.add_argument("--n", type=int, default=2048)
    ap.add_argument("--s0", type=float, default=5.5)
    ap.add_argument("--radius", type=float, default=4.0)
    ap.add_argument("--sigma", type=float, nargs="+", default=[1.0, 0.0])
    ap.add_argument("--steps", type=int, default=20000)
    ap.add_argument("--snapshots", type=int, nargs="+", default=[15000, 17500, 20000])
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--voxels", type=float, default=12.0)
    ap.add_argument("--z-factor", type=float, default=2.0)
    ap.add_argument("--smoothing", type=int, default=SMOOTHING,
                    help=f"majority-filter passes on the labels (default {SMOOTHING}, as hitgeom's)")
    ap.add_argument("--label-calibration", choices=("matched", "exact"), default="matched",
                    help="the label path against the calibration seen through its resolution (default) or "
                         "the exact one plus the label systematics (needs --smoothing 0)")
    ap.add_argument("--shift", choices=("centre", "quarter", "none"), default="centre",
                    help="periodic shift before rasterising: the sphere to the box centre (default), a quarter "
                         "box in z as validate_estimate.py does for bilayers (cuts the sphere), or none")
    ap.add_argument("--n-boot", type=int, default=1000)
    ap.add_argument("--calibration", default=None)
    ap.add_argument("--simulate-only", action="store_true")
    ap.add_argument("--no-progress", action="store_true")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    states = {}
    for sigma in args.sigma:
        states[sigma] = simulate(out, n=args.n, s0=args.s0, sigma=sigma, radius=args.radius, steps=args.steps,
                                 snapshots=args.snapshots, seed=args.seed, progress=not args.no_progress)
    if args.simulate_only:
        return
    from hitgeom.calibrate.table import default_table_path
    from hitgeom.estimate import load_calibration
    from hitgeom.estimate.systematics import label_systematics

    table_dir = Path(args.calibration) if args.calibration else default_table_path()
    table = load_calibration(table_dir)
    sig_rows, est_rows, facet_rows, curv_rows, facet_tables = [], [], [], [], []
    syst = None
    for sigma, paths in states.items():
        for step, st in zip(args.snapshots, paths):
            pts, types, box = load_state(st)
            shift = {"centre": centre_shift(pts, types, box), "quarter": np.array([0.0, 0.0, 0.25]) * box,
                     "none": np.zeros(3)}[args.shift]
            exact, lab, spacing = tissues(pts, types, box, voxels=args.voxels, z_factor=args.z_factor, shift=shift,
                                          smoothing=args.smoothing)
            syst = label_systematics(spacing)
            key = {"sigma_true": sigma, "step": step}
            for path, tis in (("exact", exact), ("labels", lab)):
                sig_rows.append({**key, "path": path, **signatures_of(tis)})
                for which, names in (("all", SIGNATURES), ("no_facets", NON_FACET)):
                    est_rows.append({**key, "path": path, "signatures": which,
                                     **run_estimate(tis, table, labels=path == "labels", n_boot=args.n_boot,
                                                    names=names, label_calibration=args.label_calibration)})
            m = match_facets(exact, lab)
            facet_rows.append({**key, **facet_stats(m)})
            curv_rows.append({**key, **curvature(exact, types)})
            if step == args.snapshots[-1]:
                facet_tables.append(m.assign(**key))
            print(f"sigma = {sigma:g}, step {step} measured", flush=True)
    ctrl, ctrl_state = controls(table_dir, args.s0, max(args.sigma), voxels=args.voxels, z_factor=args.z_factor,
                                smoothing=args.smoothing)
    sig_df, est_df = pd.DataFrame(sig_rows), pd.DataFrame(est_rows)
    fac_df, curv_df, ctrl_df = pd.DataFrame(facet_rows), pd.DataFrame(curv_rows), pd.DataFrame(ctrl)
    est_df["covers_truth"] = (est_df.ci95_low <= est_df.sigma_true) & (est_df.sigma_true <= est_df.ci95_high)
    # the criterion of benchmarks/validate_estimate.py: coverage for sigma > 0, "below detection" at 0
    est_df["passes"] = np.where(est_df.sigma_true > 0, est_df.covers_truth, est_df.below_detection)
    sig_df.to_csv(out / "signatures.csv", index=False)
    est_df.to_csv(out / "estimates.csv", index=False)
    fac_df.to_csv(out / "facet_match.csv", index=False)
    pd.concat(facet_tables, ignore_index=True).to_csv(out / "facets.csv", index=False)
    curv_df.to_csv(out / "curvature.csv", index=False)
    ctrl_df.to_csv(out / "controls.csv", index=False)

    pd.set_option("display.width", 250)
    pd.set_option("display.max_columns", 40)
    wide = sig_df.set_index(["sigma_true", "step", "path"])[list(SIGNATURES) + ["n_interface_cells", "n_bulk_cells",
                                                                             "n_heterotypic_facets", "l0"]]
    print("\nsignatures, exact and label path on the same snapshot:")
    print(wide.T.round(4).to_string())
    piv = sig_df.pivot_table(index=["sigma_true", "step"], columns="path", values=list(SIGNATURES))
    diff = pd.DataFrame({k: piv[(k, "labels")] - piv[(k, "exact")] for k in SIGNATURES})
    print("\nlabels - exact (label systematics at this z anisotropy: "
          + ", ".join(f"{k} {v:.3f}" for k, v in (syst or {}).items() if k in SIGNATURES) + "):")
    print(diff.T.round(4).to_string())
    print("\nheterotypic facets matched pair by pair (pairs of unflagged label cells):")
    print(fac_df.set_index(["sigma_true", "step"]).T.round(3).to_string())
    print("\ncontrols: a flat calibration bilayer voxelised at three angles to the grid "
          f"({ctrl_state}), labels - exact:")
    if len(ctrl_df):
        cols = [f"{k}_diff" for k in SIGNATURES] + ["observable_both_area_ratio_median", "spurious_observable",
                                                    "observable_both"]
        print(ctrl_df.set_index("control")[cols].T.round(4).to_string())
    print("\ncurvature diagnostics (exact path):")
    print(curv_df.set_index(["sigma_true", "step"]).T.round(4).to_string())
    print("\nestimates:")
    print(est_df[["sigma_true", "step", "path", "signatures", "sigma_median", "ci95_low", "ci95_high", "covers_truth",
                  "below_detection", "passes", "chi2_p", "s0_map"]].to_string(index=False))
    print("\npulls (value - calibrated at best fit) / sd, all signatures:")
    for r in est_df[est_df.signatures == "all"].to_dict("records"):
        print(f"  sigma {r['sigma_true']:g} step {r['step']} {r['path']:6s} {r['pulls']}")
    reasons = []
    diffs = {(r.sigma_true, r.step): r for r in diff.reset_index().itertuples()}
    for r in est_df[(est_df.signatures == "all") & (est_df.sigma_true > 0) & ~est_df.covers_truth].to_dict("records"):
        d = diffs.get((r["sigma_true"], r["step"]))
        reasons.append(why_not(r, None if d is None else {k: getattr(d, k) for k in SIGNATURES}, syst, ctrl))
    # what separates the paths and what separates the sphere from the flat calibration, whether or
    # not the intervals cover
    notes = []
    for (sg, step), d in diff.iterrows():
        bad = [k for k in SIGNATURES if syst and abs(d[k]) > 3 * syst.get(k, np.inf)]
        if bad:
            tilt = ctrl_df[ctrl_df.control.str.startswith("normal 45")] if len(ctrl_df) else ctrl_df
            flat = ctrl_df[ctrl_df.control == "normal z"] if len(ctrl_df) else ctrl_df
            msg = (f"sigma {sg:g} step {step}: labels - exact beyond 3x the label systematics: "
                   + ", ".join(f"{k} {d[k]:+.3f} (systematics {syst[k]:.3f}"
                               + (f"; flat bilayer at 45 deg {tilt.iloc[0][k + '_diff']:+.3f}, along z "
                                  f"{flat.iloc[0][k + '_diff']:+.3f}" if len(tilt) and len(flat) else "") + ")"
                               for k in bad))
            notes.append(msg)
    for r in curv_df[curv_df.sigma_true > 0].to_dict("records"):
        notes.append(
            f"sigma {r['sigma_true']:g} step {r['step']} (exact): Laplace pressure {r['laplace_dp']:.3f} "
            f"(gamma = dp R / 2 = {r['laplace_tension']:.2f} at R = {r['radius_fit']:.2f}): inner cells at volume "
            f"{r['volume_bulk_type1']:.3f} (bulk) / {r['volume_interface_type1']:.3f} (interface), outer "
            f"{r['volume_bulk_type0']:.3f}; shape index of inner interface cells "
            f"{r['shape_index_interface_type1']:.3f}, "
            f"inner bulk {r['shape_index_bulk_type1']:.3f}, elongation of inner interface cells "
            f"{r['elongation_interface_type1']:.3f}; {r['n_interface_weak_type0']} + {r['n_interface_weak_type1']} "
            f"interface cells touch the other type through facets below a_min only (second layer), without them "
            f"Delta z {r['delta_z_plane_without_weak']:.3f} (all {r['delta_z_plane']:.3f}), registry "
            f"{r['registry_without_weak']:.3f} (all {r['registry_all']:.3f})")
    summary = {
        "args": vars(args),
        "coverage95_all_snapshots": {f"{p}/{w}": {f"{s:g}": bool(g[g.sigma_true == s].covers_truth.all())
                                                  for s in args.sigma if s > 0}
                                     for (p, w), g in est_df.groupby(["path", "signatures"])},
        "below_detection_at_sigma0": {f"{p}/{w}": float(g[g.sigma_true == 0].below_detection.mean())
                                      for (p, w), g in est_df.groupby(["path", "signatures"])
                                      if (g.sigma_true == 0).any()},
        "max_abs_label_minus_exact": {k: float(diff[k].abs().max()) for k in SIGNATURES},
        "label_systematics": syst,
        "why_not_covered": reasons,
        "notes": notes,
    }
    print("\n" + json.dumps({k: v for k, v in summary.items() if k != "args"}, indent=2))
    (out / "summary.json").write_text(json.dumps(summary, indent=2, default=float))


if __name__ == "__main__":
    main()
