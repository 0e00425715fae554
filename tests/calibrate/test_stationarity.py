"""The steady-state protocol: the window drift test, extensions of runs that still drift, runs
that never settle kept out of the averages."""

import json

import numpy as np
import pytest

import hitgeom.calibrate.runner as runner
from hitgeom.calibrate import CalibrationTable, Campaign, run_calibration
from hitgeom.calibrate.stationarity import trend_test, window_drift
from hitgeom.calibrate.table import aggregate

PROTOCOL = {"equilibrate_steps": 20, "snapshots": 10, "snapshot_every": 5, "extend_snapshots": 4,
            "max_steps": 100, "keep_states": 3}
CAMP = {"campaign": {"name": "steady", "seed": 5, "replicates": 1, "s0": [5.5], "sigma": [0.0, 1.0]},
        "protocol": PROTOCOL, "simulation": {"n": 32, "kinetic": True}}


def _ar1(rng, n, phi, burn=200):
    x = np.zeros(n + burn)
    e = rng.normal(size=n + burn)
    for i in range(1, n + burn):
        x[i] = phi * x[i - 1] + e[i]
    return x[burn:]


def test_the_trend_test_holds_its_level_on_correlated_stationary_windows_and_finds_a_trend():
    rng = np.random.default_rng(1)
    for phi in (0.0, 0.6):
        p = np.array([trend_test(_ar1(rng, 20, phi))["p"] for _ in range(3000)])
        assert np.mean(p < 0.01) < 0.03  # nominal 0.01; batch means absorb the correlation
    strong = [trend_test(np.linspace(0, 8, 20) + rng.normal(size=20))["p"] for _ in range(500)]
    assert np.mean(np.array(strong) < 0.01) > 0.9
    t = trend_test(np.arange(20.0) * 0.5 + np.tile([0.1, -0.1], 10))
    assert t["change"] == pytest.approx(10.0, rel=0.05)  # fitted change over the window: 20 x 0.5
    assert trend_test(np.full(20, 3.0)) == {"t": 0.0, "p": 1.0, "change": 0.0, "n": 20}
    assert np.isnan(trend_test([1.0, 2.0, np.nan])["p"])
    out = window_drift([{"a": v, "b": 1.0} for v in np.linspace(0, 50, 20) + rng.normal(size=20)], ["a", "b"])
    assert out["drifting"] == ["a"] and not out["settled"]


def _fake_measure(drifting_sigma):
    """measure_state that counts its calls: every signature alternates about a constant (no
    trend in any batch of two), except a steady linear trend in registry at ``drifting_sigma``."""
    calls = {"n": 0}
    rng = np.random.default_rng(0)

    def fake(positions, types, box):
        calls["n"] += 1
        row = {k: (-1.0) ** calls["n"] for k in runner.SIGNATURES}
        row.update({"n_cells": 32, "n_interface_cells": 10, "n_bulk_cells": 10, "n_heterotypic_facets": 5,
                    "mean_shape_index": 5.5})
        if fake.sigma == drifting_sigma:
            row["registry"] = 100.0 * calls["n"] + float(rng.normal())
        return row

    return fake


def test_a_drifting_run_is_extended_to_max_steps_reported_and_kept_out_of_the_averages(tmp_path, monkeypatch):
    camp = Campaign.from_dict(CAMP)
    results = {}
    for spec in camp.runs():
        fake = _fake_measure(drifting_sigma=1.0)
        fake.sigma = spec.sigma
        monkeypatch.setattr(runner, "measure_state", lambda p, t, b, f=fake: f(p, t, b))
        results[spec.sigma] = run_calibration(spec, tmp_path)
    calm, drift = results[0.0], results[1.0]
    # the stationary run settles in its first window (10 snapshots, 20 + 10 * 5 steps)
    assert calm["settled"] and calm["drifting"] == [] and calm["steps"] == 70
    assert calm["window"] == [25, 70] and all(r["in_window"] for r in calm["snapshots"])
    # the drifting one moves its window by 4 snapshots until max_steps = 100, then stops unsettled
    assert not drift["settled"] and drift["drifting"] == ["registry"] and drift["steps"] == 90
    assert [r["step"] for r in drift["snapshots"]] == list(range(25, 91, 5))
    assert drift["window"] == [45, 90]
    assert sum(r["in_window"] for r in drift["snapshots"]) == 10
    assert drift["stationarity"]["registry"]["p"] < 0.01
    # three states kept per run, evenly over the final window (snapshots 4 .. 13)
    kept = sorted(int(f.stem.split("_")[1]) for f in (tmp_path / "work" / drift["run_id"]).glob("snapshot_*.npz"))
    assert kept == [4, 8, 13]
    # the table keeps the unsettled run on record; its drifting signature stays out of the
    # averages, its other signatures (over its final window) enter
    table = CalibrationTable.from_results(list(results.values()), camp)
    assert table.meta["unsettled"] == [drift["run_id"]]
    assert table.runs.set_index("sigma").loc[1.0, "settled"] == False  # noqa: E712
    agg = table.aggregate.set_index("sigma")
    assert np.isnan(agg.loc[1.0, "registry_mean"]) and agg.loc[1.0, "n_snapshots"] == 10
    rows = table.snapshots[(table.snapshots.sigma == 1.0) & table.snapshots.in_window]
    assert agg.loc[1.0, "s_bulk_mean"] == pytest.approx(rows["s_bulk"].mean())
    calm_rows = table.snapshots[table.snapshots.sigma == 0.0]
    assert agg.loc[0.0, "registry_mean"] == pytest.approx(calm_rows["registry"].mean())
    # the stored result holds the tests as the run computed them
    stored = json.loads((tmp_path / "runs" / f"{drift['run_id']}.json").read_text())
    assert stored["stationarity"]["registry"] == drift["stationarity"]["registry"]


def test_window_rows_only_enter_the_aggregate_and_a_drifting_signature_not_at_all():
    import pandas as pd

    rows = [{"run_id": run, "s0": 5.5, "sigma": 0.0, "snapshot": k, "n_interface_cells": 10,
             "in_window": k >= 2, "drifting": "registry" if run == "b" else "",
             **{s: float(k) + (10.0 if run == "b" else 0.0) for s in runner.SIGNATURES}}
            for run in ("a", "b") for k in range(6)]
    agg = aggregate(pd.DataFrame(rows))
    assert agg["n_snapshots"].iloc[0] == 8
    assert agg["registry_mean"].iloc[0] == pytest.approx(3.5)  # run a's window only
    assert agg["s_bulk_mean"].iloc[0] == pytest.approx(8.5)  # both runs' windows


def test_protocols_that_cannot_work_are_refused():
    with pytest.raises(ValueError, match="max_steps"):
        Campaign.from_dict({**CAMP, "protocol": {**PROTOCOL, "max_steps": 30}})
    with pytest.raises(ValueError, match="at least 10 snapshots"):
        Campaign.from_dict({**CAMP, "protocol": {**PROTOCOL, "snapshots": 8}})
    with pytest.raises(ValueError, match="keep_states"):
        Campaign.from_dict({**CAMP, "protocol": {**PROTOCOL, "keep_states": 11}})
    with pytest.raises(ValueError, match="unknown \\[protocol\\]"):
        Campaign.from_dict({**CAMP, "protocol": {**PROTOCOL, "settle": 1}})
