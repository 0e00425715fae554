"""The activity systematic: paired variant runs give the shifts and their covariance, the
estimate reads it along the tension axis, and with it the intervals cover tissues whose
activity is not the table's."""

import json

import numpy as np
import pandas as pd
import pytest
from scipy.stats import multivariate_normal

from hitgeom import data
from hitgeom.calibrate.activity import activity_systematics, paired_shifts
from hitgeom.estimate import CalibrationModel, infer, to_u
from hitgeom.estimate.posterior import SHRINK, log_likelihood, signature_variance
from hitgeom.estimate.systematics import activity_covariance

from . import synthetic as syn

# an activity reads like a tension shifted by this much in u (the measured variants: twice the
# activity reads much lower, half of it hardly differs)
VARIANT_DU = {"double": -0.6, "persistent": -0.3, "half": 0.05, "flighty": 0.05}


@pytest.fixture(scope="module")
def model():
    return CalibrationModel.from_table(syn.table(), syn.NAMES)


def _means(s0, u):
    m = syn.curves(s0, 10.0**u - 0.01)
    return np.array([m[k] for k in syn.NAMES])


def _shift(s0, sigma, du):
    u = to_u(sigma)
    return _means(s0, u + du) - _means(s0, u)


def _write_campaign(root, values, v0=0.1, Dr=1.0, settled=True):
    """A campaign directory with one run per (s0, sigma): runs.csv and snapshots.csv."""
    runs, snaps = [], []
    for (s0, sigma), vals in values.items():
        rid = f"s0-{s0}_sigma-{sigma}_r0"
        runs.append({"run_id": rid, "s0": s0, "sigma": sigma, "replicate": 0, "settled": settled,
                     "params": json.dumps({"v0": v0, "Dr": Dr})})
        for k, noise in enumerate((-1.0, 1.0, 0.0)):
            snaps.append({"run_id": rid, "snapshot": k, "in_window": True,
                          **{n: v + 1e-3 * noise for n, v in vals.items()}})
        snaps.append({"run_id": rid, "snapshot": 3, "in_window": False, **{n: 99.0 for n in vals}})
    root.mkdir(parents=True)
    pd.DataFrame(runs).to_csv(root / "runs.csv", index=False)
    pd.DataFrame(snaps).to_csv(root / "snapshots.csv", index=False)


def test_paired_runs_give_the_shifts_and_their_covariance(tmp_path):
    names = ("registry", "delta_z")
    base = {(5.5, 0.6): {"registry": 0.98, "delta_z": 0.05}, (5.5, 0.1): {"registry": 0.8, "delta_z": 0.07}}
    _write_campaign(tmp_path / "steady", base)
    shifts = {"v0-0.2": (-0.03, 0.01), "v0-0.05": (0.004, 0.002), "Dr-4": (0.001, -0.001)}
    for name, (dr, dz) in shifts.items():
        vals = {(5.5, 0.6): {"registry": 0.98 + dr, "delta_z": 0.05 + dz}}
        _write_campaign(tmp_path / "activity" / name, vals, v0=0.2)
    _write_campaign(tmp_path / "activity" / "unsettled", {(5.5, 0.6): {"registry": 0.5, "delta_z": 0.5}},
                    settled=False)
    got = paired_shifts(tmp_path / "steady", tmp_path / "activity", names)
    assert set(got.variant) == set(shifts)  # the unsettled variant run is left out
    assert set(got.sigma) == {0.6}  # only points with a partner
    wide = got.pivot_table(index="variant", columns="signature", values="shift")
    for name, (dr, dz) in shifts.items():  # window means: the out-of-window snapshot is not averaged
        assert wide.loc[name, "registry"] == pytest.approx(dr, abs=1e-12)
        assert wide.loc[name, "delta_z"] == pytest.approx(dz, abs=1e-12)
    doc = activity_systematics(got, min_variants=3)
    assert doc["signatures"] == list(names)
    (point,) = doc["points"]
    d = np.array([shifts[k] for k in sorted(shifts)])
    np.testing.assert_allclose(point["covariance"], d.T @ d / 3, atol=1e-15)
    assert point["n_variants"] == 3
    assert activity_systematics(got, min_variants=4)["points"] == []


def test_run_to_run_noise_is_taken_off_the_shifts(tmp_path):
    names = ("registry", "delta_z")
    _write_campaign(tmp_path / "steady", {(5.5, 0.6): {"registry": 0.98, "delta_z": 0.05}})
    for name, (dr, dz) in {"big": (-0.03, 0.0005), "small": (0.004, -0.0004)}.items():
        _write_campaign(tmp_path / "activity" / name, {(5.5, 0.6): {"registry": 0.98 + dr, "delta_z": 0.05 + dz}})
    shifts = paired_shifts(tmp_path / "steady", tmp_path / "activity", names)
    w = 1e-6  # the snapshots' variance in every run's window (noise -1e-3, +1e-3, 0)
    assert np.allclose(shifts.within_var, w)
    ratio = {"registry": 2.0, "delta_z": 200.0}  # noise: 2 * ratio * w = 4e-6 and 4e-4 (sd 0.002, 0.02)
    (p,) = activity_systematics(shifts, between_ratio=ratio)["points"]
    kept = np.array([[-np.sqrt(0.03**2 - 4e-6), 0.0], [np.sqrt(0.004**2 - 4e-6), 0.0]])  # delta_z is all noise
    np.testing.assert_allclose(p["covariance"], kept.T @ kept / 2, rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(p["noise_sd"], [0.002, 0.02])
    C = np.asarray(p["covariance"])
    assert np.all(np.linalg.eigvalsh(C) >= -1e-15) and np.all(np.diag(C) <= np.asarray(p["raw_sd"]) ** 2)


def test_the_covariance_is_interpolated_in_u_and_held_beyond(tmp_path, monkeypatch):
    A = np.array([[4.0, 1.0], [1.0, 2.0]])
    B = np.array([[1.0, 0.0], [0.0, 9.0]])
    doc = {"signatures": ["registry", "delta_z"],
           "points": [{"s0": 5.5, "sigma": 0.1, "covariance": A.tolist()},
                      {"s0": 5.5, "sigma": 2.4, "covariance": B.tolist()}]}
    f = tmp_path / "activity_systematics.json"
    f.write_text(json.dumps(doc))
    monkeypatch.setattr(data, "path", lambda name: f)
    u = np.array([to_u(0.0), to_u(0.1), 0.5 * (to_u(0.1) + to_u(2.4)), to_u(2.4), to_u(4.0)])
    C = activity_covariance(("delta_z", "s_bulk", "registry"), u)
    assert C.shape == (5, 3, 3)
    order = [1, 0]  # file order -> (delta_z, registry)
    for j, want in ((0, A), (1, A), (2, 0.5 * (A + B)), (3, B), (4, B)):
        np.testing.assert_allclose(C[j][np.ix_([0, 2], [0, 2])], want[np.ix_(order, order)])
        assert not C[j][1].any() and not C[j][:, 1].any()  # a signature the file lacks: no term
    f.write_text(json.dumps({**doc, "points": []}))
    assert activity_covariance(("registry",), u) is None


def test_the_shared_covariance_enters_the_gaussian_as_it_is(model):
    rng = np.random.default_rng(5)
    m, cov = syn.draw(rng, 5.5, 0.6, 250)
    cov = cov + 0.3 * np.sqrt(np.outer(np.diag(cov), np.diag(cov)))  # correlated bootstrap
    d = _shift(5.5, 0.6, -0.5)
    shared = np.broadcast_to(np.outer(d, d), (len(model.u), 4, 4))
    logl, _ = log_likelihood(model, m, cov, 250, shared=shared)
    i, j = 20, 150
    var = signature_variance(model, np.diag(cov).copy(), 250)[i, j]
    sd = np.sqrt(np.diag(cov))
    R = (1 - SHRINK) * cov / np.outer(sd, sd) + SHRINK * np.eye(4)
    full = np.sqrt(np.outer(var, var)) * R + np.outer(d, d)
    want = multivariate_normal(model.mean[i, j], full).logpdf(m) + 2.0 * np.log(2 * np.pi)
    assert logl[i, j] == pytest.approx(want, rel=1e-10)


def test_with_the_activity_term_intervals_cover_tissues_of_another_activity(model):
    rng = np.random.default_rng(7)
    s0, sigma = 5.5, 0.6
    shifts = np.array([_shift(s0, sigma, du) for du in VARIANT_DU.values()])
    C = shifts.T @ shifts / len(shifts)
    shared = np.broadcast_to(C, (len(model.u), 4, 4))
    cover = {"table": [], "unknown": []}
    for trial in range(48):
        d = shifts[trial % len(shifts)]
        m, cov = syn.draw(rng, s0, sigma, 250)
        for mode, act in (("table", None), ("unknown", shared)):
            lo, hi = infer(model, m + d, cov, 250, activity=act).sigma["ci95"]
            cover[mode].append(lo <= sigma <= hi)
    assert np.mean(cover["unknown"]) >= 0.9
    assert np.mean(cover["table"]) <= 0.8  # the test can fail: without the term, twice the activity is missed


def test_an_unknown_activity_option_is_refused():
    from hitgeom.estimate import estimate

    with pytest.raises(ValueError, match="activity must be 'unknown' or 'table'"):
        estimate(None, activity="high")
