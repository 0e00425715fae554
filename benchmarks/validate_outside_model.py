"""Validation outside the model: `hitgeom estimate` on tissues of another mechanics.

Usage:
    pip install '.[potts]'                                               # the glazier CPM engine
    python benchmarks/validate_outside_model.py generate potts/ [--workers 1]   # Dask, resumable
    python benchmarks/validate_outside_model.py analyse potts/

``generate`` runs a cellular Potts model (:mod:`hitgeom.data.potts`: differential adhesion,
``J_AA = J_BB = J``, ``J_AB = J + delta``, active (Act-CPM) motility, connected cells) as a
periodic bilayer for each heterotypic excess ``delta`` of :data:`DELTAS_J` (in units of J) and
each replicate seed, and writes each final lattice as a finite label stack in micrometres
(OME-TIFF, both interfaces inside the stack, cells cut by its faces) with its types CSV:
``potts/stacks/delta{D}_r{R}.ome.tif``. The lattice is imaged by
``hitgeom.data.potts.IMAGING_PASSES`` passes of the 3x3x3 majority filter first (the CPM's
sub-resolution boundary fluctuations removed, as a microscope and a segmentation would). Runs
already written are skipped.

``analyse`` measures every stack as a user would (``measure.from_labels`` on the file read back,
quality control on), estimates it against the shipped table (matched label calibration), and
reads the model-free readings (:func:`hitgeom.measure.model_free_readings`). It writes
``potts/analysis.csv`` (one row per stack), ``potts/summary.json`` (per signature and per
reading: Spearman rank correlation with delta over all stacks, whether the 95 % intervals of
neighbouring deltas separate; the verdicts) and ``docs/validation_outside_model.png``, and
prints the acceptance checks of the outside-model issue.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import pandas as pd

from hitgeom.calibrate.runner import stored_states

#: heterotypic excess contact energies, in units of the homotypic J
DELTAS_J = (0.0, 0.125, 0.25, 0.5, 1.0, 2.0, 4.0)
#: the CPM's parameters (temperature units); see hitgeom.data.potts.potts_description
PARAMS = dict(J=6.0, temperature=10.0, cells=(6, 6, 10), side=10, lambda_volume=1.0,
              max_activity=20.0, lambda_activity=40.0, steps=2000)
REPLICATES = 3


def stack_name(delta_j: float, rep: int) -> str:
    return f"delta{delta_j:g}_r{rep}"


def _write_run(outdir: str, delta_j: float, rep: int, params: dict) -> str:
    """Run one CPM bilayer and write it as an OME-TIFF label stack (um) and its types CSV."""
    import tifffile

    from hitgeom._atomic import atomic_path
    from hitgeom.data.potts import potts_bilayer

    out = Path(outdir) / "stacks"
    name = stack_name(delta_j, rep)
    seed = 1000 * rep + int(round(100 * delta_j))
    labels, types, spacing = potts_bilayer(delta_j * params["J"], seed=seed, **params)
    dtype = np.uint16 if labels.max() < 2**16 else np.uint32
    with atomic_path(out / f"{name}_types.csv") as ttmp, atomic_path(out / f"{name}.ome.tif") as tmp:
        tifffile.imwrite(tmp, labels.astype(dtype), ome=True, compression="zlib",
                         metadata={"axes": "ZYX", "PhysicalSizeZ": spacing[0], "PhysicalSizeY": spacing[1],
                                   "PhysicalSizeX": spacing[2], "PhysicalSizeZUnit": "µm",
                                   "PhysicalSizeYUnit": "µm", "PhysicalSizeXUnit": "µm"})
        types.reset_index().to_csv(ttmp, index=False)
    return name


def generate(outdir: Path, *, deltas=DELTAS_J, replicates: int = REPLICATES, workers: int | None = None,
             scheduler=None) -> None:
    """Write every (delta, replicate) stack not written yet, on Dask, with a progress bar."""
    from dask.distributed import as_completed
    from tqdm.auto import tqdm

    from hitgeom.calibrate.tasks import dask_client

    (outdir / "stacks").mkdir(parents=True, exist_ok=True)
    (outdir / "params.json").write_text(json.dumps({"deltas_J": list(deltas), "replicates": replicates,
                                                    "params": PARAMS}, indent=1))
    todo = [(d, r) for r in range(replicates) for d in deltas
            if not (outdir / "stacks" / f"{stack_name(d, r)}.ome.tif").exists()]
    todo.sort(key=lambda dr: (dr[1] >= 2, dr[1], dr[0]))  # two replicates of every tension first
    if not todo:
        return
    client, cluster = dask_client(scheduler, workers)
    try:
        futs = [client.submit(_write_run, str(outdir), d, r, PARAMS, key=f"potts-{stack_name(d, r)}", pure=False)
                for d, r in todo]
        with tqdm(total=len(futs), unit="run", desc="CPM bilayers") as bar:
            for fut in as_completed(futs):
                bar.set_postfix_str(fut.result())
                bar.update(1)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    sub = ap.add_subparsers(dest="command", required=True)
    g = sub.add_parser("generate", help="run the CPM sweep (resumable)")
    g.add_argument("outdir", type=Path)
    g.add_argument("--replicates", type=int, default=REPLICATES)
    g.add_argument("--workers", type=int, default=None, help="local Dask workers (default: one per core)")
    g.add_argument("--scheduler", help="a Dask scheduler address")
    a = sub.add_parser("analyse", help="measure, estimate and summarise the sweep")
    a.add_argument("outdir", type=Path)
    a.add_argument("--figure", type=Path, default=Path("docs/validation_outside_model.png"))
    a.add_argument("--model-runs", type=Path, help="output directory of `hitgeom calibrate sim/validation.toml` "
                                                   "(the model's own held-out runs, for the model-free readings)")
    args = ap.parse_args(argv)
    if args.command == "generate":
        generate(args.outdir, replicates=args.replicates, workers=args.workers, scheduler=args.scheduler)
        return 0
    return analyse(args.outdir, figure=args.figure, model_root=args.model_runs)


#: the signatures whose rank correlation with the engine's tension is reported
SIGNATURES = ("s_boundary", "s_bulk", "nematic_order", "elongation", "registry", "delta_z",
              "facet_fraction_below_min", "facet_mean_observable_area_l0", "facet_bimodality", "demixing")


def analyse_stack(stack: Path, types: Path, *, seed: int = 0) -> dict:
    """One stack as a user would measure it: read back from the file, measured with quality
    control, estimated against the shipped table (matched label calibration)."""
    from hitgeom import measure
    from hitgeom.estimate import TooFewCells, estimate
    from hitgeom.measure.io import read_labels

    labels, spacing = read_labels(stack)
    tissue = measure.from_labels(np.asarray(labels), spacing, types=str(types))
    summ = measure.summary(tissue, n_boot=1000, seed=seed)
    row = {"n_interface_cells": summ["_meta"]["n_interface_cells"], "l0_um": tissue.l0}
    for k in SIGNATURES:
        row.update({k: summ[k]["value"], f"{k}_lo": summ[k]["ci_low"], f"{k}_hi": summ[k]["ci_high"]})
    for r in measure.model_free_readings(summ).itertuples():
        row.update({r.reading: r.value, f"{r.reading}_lo": r.ci_low, f"{r.reading}_hi": r.ci_high})
    try:
        res = estimate(tissue, seed=seed, activity="table", progress=True)
    except TooFewCells as exc:
        row.update({"verdict": "too_few_cells", "statement": str(exc)})
        return row
    s = res.sigma
    row.update({"verdict": res.verdict, "statement": res.statement, "sigma_median": s["median"],
                "ci95_low": s["ci95"][0], "ci95_high": s["ci95"][1], "below_detection": s["below_detection"],
                "chi2": res.consistency["chi2"], "dof": res.consistency["dof"], "p_value": res.consistency["p_value"],
                "responses": res.responses(), "warnings": " | ".join(res.warnings)})
    for r in res.per_signature.itertuples():
        row[f"{r.signature}_response"] = r.response
    return row


def model_runs(root: Path, *, snapshots: int = 2) -> pd.DataFrame:
    """The model-free readings on the model's own held-out runs (exact tessellations of the
    last ``snapshots`` snapshots of each run of ``hitgeom calibrate sim/validation.toml``)."""
    from hitgeom import measure
    from hitgeom.geometry import tessellate

    rows = []
    for f in sorted((root / "runs").glob("*.json")):
        run = json.loads(f.read_text())
        for state in stored_states(root / "work" / run["run_id"])[-snapshots:]:
            with np.load(state) as d:
                tissue = measure.Tissue.from_tessellation(tessellate(d["positions"], d["box"]), d["types"].astype(int))
            summ = measure.summary(tissue, n_boot=200)
            row = {"run": run["run_id"], "s0": run["s0"], "sigma": run["sigma"], "snapshot": state.stem}
            for r in measure.model_free_readings(summ).itertuples():
                row.update({r.reading: r.value, f"{r.reading}_lo": r.ci_low, f"{r.reading}_hi": r.ci_high})
            rows.append(row)
    return pd.DataFrame(rows)


def separation(df: pd.DataFrame, col: str, by: str) -> dict:
    """Whether the 95 % intervals of tissues at neighbouring tensions separate: for each pair of
    neighbouring levels of ``by``, the fraction of (tissue, tissue) pairs whose intervals do not
    overlap."""
    levels = sorted(df[by].unique())
    out = {}
    for a, b in zip(levels[:-1], levels[1:]):
        ga, gb = df[df[by] == a], df[df[by] == b]
        sep = [(ra[f"{col}_hi"] < rb[f"{col}_lo"]) or (rb[f"{col}_hi"] < ra[f"{col}_lo"])
               for _, ra in ga.iterrows() for _, rb in gb.iterrows()]
        out[f"{a:g}-{b:g}"] = float(np.mean(sep)) if sep else float("nan")
    return out


def report(df: pd.DataFrame, model: pd.DataFrame | None) -> dict:
    from scipy.stats import spearmanr

    from hitgeom.measure import MODEL_FREE_READINGS

    out = {"stacks": int(len(df)), "verdicts": df.groupby("delta_J").verdict.apply(lambda v: v.value_counts().to_dict())
           .unstack().fillna(0).astype(int).to_dict(orient="index") if len(df) else {}}
    rho = {}
    for col in (*MODEL_FREE_READINGS, *SIGNATURES):
        r = spearmanr(df["delta_J"], df[col], nan_policy="omit")
        med = df.groupby("delta_J")[col].median()
        low = df[df.delta_J <= 1.0]
        rho[col] = {"spearman": float(r.statistic), "p": float(r.pvalue),
                    "spearman_delta_le_1": float(spearmanr(low["delta_J"], low[col], nan_policy="omit").statistic),
                    "spearman_of_medians": float(spearmanr(med.index, med.to_numpy()).statistic),
                    "per_delta_median": {f"{k:g}": float(v) for k, v in df.groupby("delta_J")[col].median().items()},
                    "neighbours_separate": separation(df, col, "delta_J")}
    out["rank_correlation_with_delta"] = rho
    est = df[df.verdict.isin(["estimate", "below_detection"])]
    if len(est) > 2:
        out["estimate_spearman"] = float(spearmanr(est["delta_J"], est["sigma_median"]).statistic)
    tense = df[df.delta_J > 0]
    out["tense_below_detection"] = int((tense.verdict == "below_detection").sum())
    out["strong_model_free"] = [k for k in MODEL_FREE_READINGS if abs(rho[k]["spearman"]) >= 0.9]
    # each reading in the direction tension moves it: +1 is a perfect monotone response
    out["signed_spearman"] = {k: rho[k]["spearman"] * (1 if MODEL_FREE_READINGS[k][1] == "rises" else -1)
                              for k in MODEL_FREE_READINGS}
    if model is not None and len(model):
        out["model_runs"] = {k: {"spearman": float(spearmanr(model["sigma"], model[k]).statistic),
                                 "spearman_sigma_le_0.5": float(spearmanr(model.loc[model.sigma <= 0.5, "sigma"],
                                                                          model.loc[model.sigma <= 0.5, k]).statistic),
                                 "per_sigma_median": {f"{s:g}": float(v)
                                                      for s, v in model.groupby("sigma")[k].median().items()}}
                             for k in MODEL_FREE_READINGS}
    return out


def plot(df: pd.DataFrame, model: pd.DataFrame | None, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from hitgeom.measure import MODEL_FREE_READINGS

    names = list(MODEL_FREE_READINGS)
    fig, axes = plt.subplots(2, len(names), figsize=(4 * len(names), 7), squeeze=False)
    for k, name in enumerate(names):
        ax = axes[0, k]
        x = df["delta_J"] + 0.05 * (df["rep"] - 1)
        ax.errorbar(x, df[name], yerr=[df[name] - df[f"{name}_lo"], df[f"{name}_hi"] - df[name]], fmt="o", ms=4)
        ax.set_xlabel("CPM heterotypic excess delta / J")
        ax.set_title(f"{name} (CPM)", fontsize=10)
        ax = axes[1, k]
        if model is not None and len(model):
            ax.errorbar(model["sigma"] + 0.01, model[name],
                        yerr=[model[name] - model[f"{name}_lo"], model[f"{name}_hi"] - model[name]], fmt="s", ms=3,
                        color="C1")
            ax.set_xscale("log")
        ax.set_xlabel("Voronoi model sigma + 0.01")
        ax.set_title(f"{name} (Voronoi model, held-out runs)", fontsize=10)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100)
    plt.close(fig)


def analyse(outdir: Path, *, figure: Path, model_root: Path | None = None) -> int:
    """Measure and estimate every stack not analysed yet (rows appended to analysis.csv as they
    land), then summarise."""
    meta = json.loads((outdir / "params.json").read_text())
    table = outdir / "analysis.csv"
    done = pd.read_csv(table) if table.exists() else pd.DataFrame(columns=["stack"])
    for rep in range(meta["replicates"]):
        for d in meta["deltas_J"]:
            name = stack_name(d, rep)
            stack = outdir / "stacks" / f"{name}.ome.tif"
            if name in set(done["stack"]) or not stack.exists():
                continue
            row = {"stack": name, "delta_J": d, "rep": rep,
                   **analyse_stack(stack, outdir / "stacks" / f"{name}_types.csv")}
            done = pd.concat([done, pd.DataFrame([row])], ignore_index=True)
            tmp = table.with_suffix(".csv.tmp")
            done.to_csv(tmp, index=False)
            tmp.replace(table)
            print(f"{name}: {row['verdict']}: {row['statement']}", flush=True)
    model = None
    if model_root is not None:
        cache = outdir / "model_runs.csv"
        model = pd.read_csv(cache) if cache.exists() else model_runs(model_root)
        model.to_csv(cache, index=False)
    summary = report(done, model)
    (outdir / "summary.json").write_text(json.dumps(summary, indent=1))
    plot(done, model, figure)
    print(json.dumps({k: summary[k] for k in ("stacks", "verdicts", "tense_below_detection", "strong_model_free")},
                     indent=1))
    for k, v in summary["rank_correlation_with_delta"].items():
        print(f"{k:32s} spearman {v['spearman']:+.2f} (of medians {v['spearman_of_medians']:+.2f}, "
              f"delta <= 1 J {v['spearman_delta_le_1']:+.2f})  "
              f"separate {v['neighbours_separate']}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
