"""Run-to-run variation: measured from replicated grid points and carried into the model."""

import numpy as np
import pandas as pd
import pytest

from hitgeom.calibrate.table import aggregate, between_run_ratio


def _snapshots(rng, *, runs, snaps, within, between, points=30):
    rows = []
    for p in range(points):
        for r in range(runs):
            offset = between * rng.standard_normal()
            for k in range(snaps):
                rows.append({"run_id": f"p{p}_r{r}", "s0": 5.5, "sigma": float(p), "snapshot": k,
                             "n_interface_cells": 250.0,
                             "x": 1.0 + offset + within * rng.standard_normal()})
    return pd.DataFrame(rows)


def test_the_ratio_recovers_the_between_run_variance():
    rng = np.random.default_rng(3)
    snaps = _snapshots(rng, runs=3, snaps=4, within=0.1, between=0.2, points=200)
    r = between_run_ratio(snaps, ["x"]).iloc[0]
    assert r["points"] == 200
    assert r["ratio"] == pytest.approx(4.0, rel=0.2)
    agg = aggregate(snaps, ["x"])
    assert agg["x_within"].median() == pytest.approx(0.1, rel=0.1)
    assert np.nanmean(agg["x_between"] ** 2) == pytest.approx(0.04, rel=0.35)


def test_no_between_run_variance_and_no_replicates():
    rng = np.random.default_rng(4)
    r = between_run_ratio(_snapshots(rng, runs=2, snaps=4, within=0.1, between=0.0, points=300), ["x"]).iloc[0]
    assert r["ratio"] < 0.15
    single = _snapshots(rng, runs=1, snaps=4, within=0.1, between=0.3)
    r = between_run_ratio(single, ["x"]).iloc[0]
    assert r["points"] == 0 and np.isnan(r["ratio"])
    assert aggregate(single, ["x"])["x_between"].isna().all()


def test_the_model_widens_with_run_to_run_variation():
    """Only the first (s0, sigma) row is replicated: the pooled ratio widens every grid point's
    spread by sqrt(1 + ratio) and the error of its mean accordingly."""
    from hitgeom.calibrate.table import CalibrationTable
    from hitgeom.estimate import CalibrationModel

    rng = np.random.default_rng(5)
    rows = []
    for s0 in (5.4, 5.6):
        for sigma in (0.0, 0.1, 1.0, 4.0):
            runs = 2 if sigma < 0.5 else 1
            for r in range(runs):
                off = 0.3 * rng.standard_normal()
                for k in range(4):
                    rows.append({"run_id": f"{s0}_{sigma}_{r}", "s0": s0, "sigma": sigma, "snapshot": k,
                                 "n_interface_cells": 250.0, "x": sigma + off + 0.1 * rng.standard_normal()})
    snaps = pd.DataFrame(rows)
    agg = aggregate(snaps, ["x"])
    table = CalibrationTable(snapshots=snaps, runs=pd.DataFrame(), aggregate=agg,
                             meta={"format": 1, "signatures": ["x"], "n_runs": 12, "campaign": None})
    model = CalibrationModel.from_table(table, ["x"], n_s0=3, n_u=5)
    lam = between_run_ratio(snaps, ["x"])["ratio"].iloc[0]
    assert model.replicated_points == 4 and model.between_ratio[0] == pytest.approx(lam)
    assert lam > 1.0
    single = agg[agg["n_runs"] == 1]
    ratio_std = model.std[0, -1, 0] / single[single["s0"] == 5.4]["x_within"].iloc[-1]
    assert ratio_std == pytest.approx(np.sqrt(1 + lam), rel=1e-6)
    assert model.sem[0, -1, 0] == pytest.approx(single[single["s0"] == 5.4]["x_within"].iloc[-1]
                                                * np.sqrt(lam + 0.25), rel=1e-6)
    # a table without replicates keeps the snapshot spread and says it cannot do better
    one = snaps[snaps["run_id"].str.endswith("_0")]
    table1 = CalibrationTable(snapshots=one, runs=pd.DataFrame(), aggregate=aggregate(one, ["x"]),
                              meta={"format": 1, "signatures": ["x"], "n_runs": 8, "campaign": None})
    m1 = CalibrationModel.from_table(table1, ["x"], n_s0=3, n_u=5)
    assert m1.between_ratio is None and m1.replicated_points == 0
