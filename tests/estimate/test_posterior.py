"""The inversion recovers known tensions from a calibration made of known curves: intervals
that cover the truth at their nominal rate, 'below detection' at sigma = 0, clear refusals."""

import numpy as np
import pytest

from hitgeom.estimate import CalibrationModel, infer, to_u

from . import synthetic as syn


@pytest.fixture(scope="module")
def model():
    return CalibrationModel.from_table(syn.table(), syn.NAMES)


def test_interpolated_surfaces_pass_through_the_grid_points_and_stay_smooth(model):
    for i in (0, 20, 40):  # fine s0 rows on grid points 5.3, 5.5, 5.7
        s0 = model.s0[i]
        for sigma in syn.SIGMA:
            j = np.argmin(np.abs(model.u - to_u(sigma)))
            if abs(model.u[j] - to_u(sigma)) < 1e-9:
                want = syn.curves(s0, sigma)
                got = model.mean[i, j]
                np.testing.assert_allclose(got, [want[k] for k in syn.NAMES], atol=1e-12)
    # between grid points the interpolant follows the smooth truth closely
    truth = syn.curves(model.s0[:, None], model.sigma[None, :])
    err = np.abs(model.mean[..., 1] - truth["a"]).max()
    assert err < 0.02  # 0.4 of the single-snapshot spread of "a"


@pytest.mark.slow
@pytest.mark.parametrize("s0,sigma", [(5.45, 0.05), (5.45, 0.5), (5.65, 1.5), (5.55, 3.0)])
def test_intervals_cover_the_truth_at_their_nominal_rate(model, s0, sigma):
    rng = np.random.default_rng(int(sigma * 1000 + s0 * 10))
    inside95 = inside68 = s0_inside = 0
    errs = []
    trials = 120
    for _ in range(trials):
        m, cov = syn.draw(rng, s0, sigma, 250)
        r = infer(model, m, cov, 250)
        lo, hi = r.sigma["ci95"]
        inside95 += lo <= sigma <= hi
        inside68 += r.sigma["ci68"][0] <= sigma <= r.sigma["ci68"][1]
        errs.append(abs(r.sigma["median"] - sigma) / sigma)
        s0_inside += r.s0["ci95"][0] <= s0 <= r.s0["ci95"][1]
    assert inside95 / trials >= 0.90
    assert 0.55 <= inside68 / trials <= 0.85
    assert s0_inside / trials >= 0.88
    if sigma >= 0.3:
        assert np.median(errs) < 0.3


def test_no_tension_is_reported_below_detection_and_a_large_one_is_not(model):
    rng = np.random.default_rng(11)
    below = [infer(model, *syn.draw(rng, 5.5, 0.0, 250), 250).sigma["below_detection"] for _ in range(40)]
    assert np.mean(below) >= 0.9
    r = infer(model, *syn.draw(rng, 5.5, 2.4, 250), 250)
    assert not r.sigma["below_detection"]
    assert "below detection" not in r.statement
    r0 = infer(model, *syn.draw(np.random.default_rng(1), 5.5, 0.0, 250), 250)
    assert r0.sigma["below_detection"]
    assert r0.statement.startswith("below detection: sigma <")
    assert r0.sigma["upper95"] < 0.1


def test_a_tension_beyond_the_table_is_bounded_from_below_only(model):
    """The synthetic curves go on beyond the table's sigma = 4: a tissue at sigma = 8 reads at or
    above the range, with a lower bound that holds; where the data do not exclude the top of the
    table the intervals say their upper end is the table's; a resolved tension says neither."""
    rng = np.random.default_rng(8)
    high = [infer(model, *syn.draw(rng, 5.5, 8.0, 250), 250) for _ in range(30)]
    tops = [r for r in high if r.verdict == "above_range"]
    assert len(tops) >= 20
    for r in tops:
        assert r.sigma["upper_open"] and r.sigma["delta_chi2_top"] < 3.841
        assert r.sigma["lower95"] < 8.0 and r.sigma["lower95"] > 0.3
        assert r.statement.startswith(f"at or above the calibrated range: sigma > {r.sigma['lower95']:.3g} at 95 %")
        assert "sigma = 4" in r.statement
        assert r.to_dict()["verdict"] == "above_range"
    mid = infer(model, *syn.draw(np.random.default_rng(2), 5.5, 0.3, 2000), 2000)
    assert mid.verdict == "estimate" and not mid.sigma["upper_open"] and not mid.sigma["above_range"]
    assert mid.sigma["delta_chi2_top"] > 3.841 and "largest tension" not in mid.statement
    assert mid.sigma["lower95"] < 0.3 < mid.sigma["upper95"]
    wide = [infer(model, *syn.draw(rng, 5.5, 3.0, 60), 60) for _ in range(30)]
    open_estimates = [r for r in wide if r.verdict == "estimate" and r.sigma["upper_open"]]
    assert open_estimates
    assert all("do not exclude the table's largest tension (4)" in r.statement for r in open_estimates)
    zero = infer(model, *syn.draw(np.random.default_rng(1), 5.5, 0.0, 250), 250)
    assert zero.verdict == "below_detection" and not zero.sigma["above_range"]
    assert not zero.sigma["upper_open"] and "either" not in zero.statement
    # five cells: consistent with no tension and with the table's top alike, and it says both
    vague = [infer(model, *syn.draw(rng, 5.5, 0.0, 5), 5) for _ in range(20)]
    both = [r for r in vague if r.verdict == "below_detection" and r.sigma["upper_open"]]
    assert both and all(r.statement.endswith("do not exclude the table's largest tension, 4, either)")
                        for r in both)


def test_s0_is_estimated_from_the_data_or_taken_as_given(model):
    rng = np.random.default_rng(5)
    m, cov = syn.draw(rng, 5.62, 1.0, 250)
    free = infer(model, m, cov, 250)
    assert free.s0["ci95"][0] <= 5.62 <= free.s0["ci95"][1] and not free.s0["given"]
    fixed = infer(model, m, cov, 250, s0=5.62)
    assert fixed.s0 == {"map": 5.62, "median": 5.62, "ci68": [5.62, 5.62], "ci95": [5.62, 5.62], "given": True}
    assert fixed.sigma["ci95"][1] - fixed.sigma["ci95"][0] <= free.sigma["ci95"][1] - free.sigma["ci95"][0] + 1e-9
    with pytest.raises(ValueError, match="outside the calibrated range"):
        infer(model, m, cov, 250, s0=6.0)


def test_fewer_cells_give_wider_intervals_and_warnings(model):
    rng = np.random.default_rng(2)
    m, cov = syn.draw(rng, 5.5, 0.6, 250)
    wide = infer(model, m, cov * 5, 50)
    tight = infer(model, m, cov, 250)
    w = lambda r: np.log(r.sigma["ci95"][1] + 0.01) - np.log(r.sigma["ci95"][0] + 0.01)  # noqa: E731
    assert w(wide) > w(tight)
    assert any("only 50 interface cells" in x for x in wide.warnings)


def test_inconsistent_signatures_and_an_alien_bulk_are_flagged(model):
    m = np.array([5.5, 0.55, 0.1, 0.12])  # 'a' says high tension, 'b' and 'c' none
    r = infer(model, m, np.diag([0.02, 0.01, 0.01, 0.002]) ** 2, 250)
    assert not r.consistency["consistent"]
    assert any("disagree" in x for x in r.warnings)
    alien = np.array([6.3, 0.3, 0.3, 0.12])
    r = infer(model, alien, np.diag([0.02, 0.05, 0.04, 0.01]) ** 2, 250)
    assert any("s_bulk = 6.300 lies outside" in x for x in r.warnings)


def test_the_record_has_the_stable_entry_points(model):
    m, cov = syn.draw(np.random.default_rng(3), 5.5, 1.2, 250)
    d = infer(model, m, cov, 250).to_dict()
    assert isinstance(d["sigma"]["map"], float) and len(d["sigma"]["ci68"]) == 2 and len(d["sigma"]["ci95"]) == 2
    assert isinstance(d["s0"]["map"], float)
    assert set(d["signatures"]) == set(syn.NAMES)
    assert d["sigma"]["ci95"][0] <= d["sigma"]["ci68"][0] <= d["sigma"]["median"] <= d["sigma"]["ci68"][1] <= d["sigma"]["ci95"][1]


def test_a_partial_table_uses_its_complete_s0_rows_and_says_so():
    t = syn.table()
    t.aggregate = t.aggregate[~((t.aggregate.s0 == 5.7) & (t.aggregate.sigma > 1.0))]
    m = CalibrationModel.from_table(t, syn.NAMES)
    assert m.dropped_s0 == (5.7,) and m.s0[-1] == pytest.approx(5.6)
    r = infer(m, *syn.draw(np.random.default_rng(0), 5.5, 0.6, 250), 250)
    assert any("s0 rows 5.7" in w for w in r.warnings)
    assert any("no grid point with replicate runs" in w for w in r.warnings)  # no snapshots: no run-to-run spread
    # no complete row: 5.3 lacks sigma = 0, every other row lacks sigma = 0.3
    a = syn.table()
    g = a.aggregate
    a.aggregate = g[~((g.s0 == 5.3) & (g.sigma == 0.0)) & ~((g.s0 != 5.3) & (g.sigma == 0.3))]
    with pytest.raises(ValueError, match="no s0 row with runs at every sigma"):
        CalibrationModel.from_table(a, syn.NAMES)


def test_a_bound_below_the_smallest_calibrated_tension_is_below_detection(model):
    """An upper bound under the table's first positive sigma (0.03) cannot be told from none,
    whatever the likelihood-ratio test says."""
    rng = np.random.default_rng(4)
    rejected_zero = 0
    for _ in range(5):
        r = infer(model, *syn.draw(rng, 5.5, 0.004, 2000), 2000)  # many cells: a sharp posterior near 0
        assert r.sigma["upper95"] < 0.03 and r.sigma["below_detection"]
        rejected_zero += r.sigma["delta_chi2_sigma0"] > 3.841  # the ratio test alone would detect
    assert rejected_zero >= 1
    r = infer(model, *syn.draw(rng, 5.5, 0.3, 2000), 2000)
    assert r.sigma["upper95"] > 0.03 and not r.sigma["below_detection"]


def test_interpolation_error_counts_a_bend_along_s0():
    """Curves linear in s0 interpolate exactly across rows; a row that bends away (as the
    signatures do across the rigidity transition) raises that signature's interpolation error
    and only that one."""
    t = syn.table()
    base = CalibrationModel.from_table(t, syn.NAMES).interp_sd
    bent = syn.table()
    row = bent.aggregate["s0"] == 5.4
    bent.aggregate.loc[row, "b_mean"] += 0.05
    m = CalibrationModel.from_table(bent, syn.NAMES)
    k = syn.NAMES.index("b")
    assert m.interp_sd[k] > base[k] + 0.01
    others = [j for j in range(len(syn.NAMES)) if j != k]
    np.testing.assert_allclose(m.interp_sd[others], base[others])


def test_the_verdict_says_estimate_below_detection_or_unlike_model(model):
    """Signatures drawn from the model itself give a tension (or "below detection" at sigma = 0)
    and practically never "unlike_model" (p < 1e-3 in 1 of 1000 by construction); signatures
    that contradict each other get "unlike_model", and the headline quotes no tension."""
    from hitgeom.estimate import UNLIKE_MODEL_P

    rng = np.random.default_rng(11)
    verdicts = [infer(model, *syn.draw(rng, 5.5, sg, 250), 250).verdict for sg in (0.0, 1.2) for _ in range(15)]
    assert verdicts[:15].count("below_detection") >= 13 and verdicts[15:].count("estimate") >= 14
    assert "unlike_model" not in verdicts
    m = np.array([5.5, 0.55, 0.1, 0.12])  # 'a' says high tension, 'b' and 'c' none
    r = infer(model, m, np.diag([0.02, 0.01, 0.01, 0.002]) ** 2, 250)
    assert r.consistency["p_value"] < UNLIKE_MODEL_P
    assert r.verdict == "unlike_model" and r.to_dict()["verdict"] == "unlike_model"
    assert r.statement.startswith("unlike the calibrated model") and "sigma =" not in r.statement.split("(")[0]


def test_each_signature_says_how_it_departs_from_no_tension(model):
    """Against known curves at s0 = 5.5: 'a' rises with tension from 0.074 to 0.55, 'b' from 0.1 to
    0.62 and 'c' falls from 0.156 to 0.087. A high 'a' responds as tension would, 'b' far above any
    tension's value is beyond the model, 'c' above its no-tension value goes the way no tension
    moves it, and s_bulk at its value departs not at all; the headline names them."""
    m = np.array([5.5, 0.5, 1.5, 0.25])
    r = infer(model, m, np.diag([0.02, 0.01, 0.01, 0.002]) ** 2, 250, s0=5.5)
    per = r.per_signature.set_index("signature")
    assert per.loc["a", "calibrated_no_tension"] == pytest.approx(syn.curves(5.5, 0.0)["a"], abs=1e-6)
    assert dict(per["response"]) == {"s_bulk": "none", "a": "as_tension", "b": "beyond_model",
                                     "c": "against_tension"}
    assert per.loc["c", "departure_z"] > 2 and per.loc["b", "departure_z"] > 2
    assert r.verdict == "unlike_model"
    assert "a +" in r.statement and "b +" in r.statement and "c +" in r.statement
    assert "s_bulk" not in r.statement.split("p =")[1]
    text = r.report()
    assert "sigma: MAP" not in text and "beyond_model" in text  # no tension quoted for an unlike tissue
    # a tissue drawn at a tension: every departing signature departs as tension would
    rng = np.random.default_rng(3)
    r = infer(model, *syn.draw(rng, 5.5, 1.2, 250), 250, s0=5.5)
    assert set(r.per_signature["response"]) <= {"as_tension", "none"}
    assert "sigma: MAP" in r.report()


def test_too_few_cells_is_a_verdict_with_a_record():
    from hitgeom import data, measure
    from hitgeom.estimate import MIN_INTERFACE_CELLS, TooFewCells, estimate
    from hitgeom.geometry import tessellate

    points, box = data.random_points(12, seed=2)
    tissue = measure.Tissue.from_tessellation(tessellate(points, box), (points[:, 2] > box[2] / 2).astype(int))
    with pytest.raises(TooFewCells, match="too few interface cells") as info:
        estimate(tissue, n_boot=100)
    rec = info.value.to_dict()
    assert rec["verdict"] == "too_few_cells" and rec["sigma"] is None
    assert rec["n_interface_cells"] < MIN_INTERFACE_CELLS == rec["needed_interface_cells"]
    assert set(rec["model_free"]) == set(measure.MODEL_FREE_READINGS)


def test_a_tense_interface_is_never_below_detection(model):
    """A tissue whose calibrated signatures read no tension while two model-free readings show
    the interface tense (above every untensed tissue of the calibration) is unlike the model;
    one such reading is not enough."""
    import dataclasses

    rng = np.random.default_rng(5)
    r = infer(model, *syn.draw(rng, 5.5, 0.0, 250), 250)
    assert r.verdict == "below_detection"
    one = dataclasses.replace(r, tense_readings=(("interface_flatness", 0.97, 0.95, 0.60),))
    assert one.verdict == "below_detection"
    two = dataclasses.replace(r, tense_readings=(("interface_flatness", 0.97, 0.95, 0.60),
                                                 ("registry", 0.8, 0.75, 0.36)))
    assert two.verdict == "unlike_model"
    assert "below detection" not in two.statement and "tense by the model-free readings" in two.statement
    assert two.to_dict()["tense_readings"][1]["reading"] == "registry"


def test_untensed_readings_of_the_shipped_table_and_the_tense_test(tmp_path):
    """The shipped table's sigma = 0 readings (model_free_sigma0.json) are what its snapshots give,
    and a reading counts as tense only beyond their largest value by 3 sd."""
    import json
    import shutil

    import pandas as pd

    from hitgeom.calibrate.no_tension import FILE, no_tension_readings
    from hitgeom.calibrate.table import default_table_path
    from hitgeom.estimate.estimate import _tense_readings

    src = default_table_path()
    for d in src.glob("work/*_sigma-0.0000_r*"):
        shutil.copytree(d, tmp_path / "work" / d.name)
    fresh = no_tension_readings(tmp_path)
    assert (tmp_path / FILE).exists()
    shipped = json.loads((src / FILE).read_text())["readings"]
    for k, v in shipped.items():
        assert fresh[k]["mean"] == pytest.approx(v["mean"], abs=1e-9) and fresh[k]["n"] == v["n"] >= 20
    assert 0.5 < shipped["interface_flatness"]["mean"] < 0.65  # an untensed bilayer mixes: a rough contact
    lim = shipped["interface_flatness"]["max"] + 3 * shipped["interface_flatness"]["sd"]
    dz = shipped["delta_z"]["min"] - 3 * shipped["delta_z"]["sd"]  # delta_z falls with tension
    mf = pd.DataFrame({"reading": ["interface_flatness", "registry", "delta_z"], "value": [0.97, 0.2, 0.05],
                       "ci_low": [lim + 0.01, 0.1, 0.04], "ci_high": [0.99, 0.3, dz - 0.01],
                       "with_tension": ["rises", "rises", "falls"]})
    assert [t[0] for t in _tense_readings(mf, src)] == ["interface_flatness", "delta_z"]
    mf.loc[0, "ci_low"] = lim - 0.01
    mf.loc[2, "ci_high"] = dz + 0.01
    assert _tense_readings(mf, src) == ()


def test_a_grid_point_where_every_run_drifted_is_interpolated_with_its_error():
    """A signature with no settled value at a grid point is filled from its neighbours (never
    extrapolated), its standard error widened by the leave-one-out interpolation error, and the
    estimate says so; a corner point cannot be filled."""
    full = CalibrationModel.from_table(syn.table(), syn.NAMES)
    t = syn.table()
    g = t.aggregate
    hole = (g.s0 == 5.5) & (g.sigma == 0.6)
    for col in ("a_mean", "a_std", "a_sem"):
        g.loc[hole, col] = np.nan
    m = CalibrationModel.from_table(t, syn.NAMES)
    assert m.filled_points == (("a", 5.5, 0.6),)
    i, j = np.argmin(abs(m.s0 - 5.5)), np.argmin(abs(m.u - to_u(0.6)))
    k = syn.NAMES.index("a")
    truth = syn.curves(5.5, 0.6)["a"]
    err = m.sem[i, j, k] - full.sem[i, j, k]
    assert err > 0  # wider than where the point was measured
    assert abs(m.mean[i, j, k] - truth) < 3 * m.sem[i, j, k]
    assert abs(m.mean[i, j, k] - truth) > 1e-4  # really interpolated, not the truth put back
    # the other signatures and the other points are untouched
    np.testing.assert_array_equal(m.mean[..., 0], full.mean[..., 0])
    r = infer(m, *syn.draw(np.random.default_rng(0), 5.5, 0.6, 250), 250)
    assert any("no settled value of a at s0 = 5.5, sigma = 0.6" in w for w in r.warnings)
    assert r.to_dict()["calibration"]["filled_points"] == [{"signature": "a", "s0": 5.5, "sigma": 0.6}]
    # at the end of its row it is filled along s0
    e = syn.table()
    g = e.aggregate
    g.loc[(g.s0 == 5.5) & (g.sigma == 4.0), "b_mean"] = np.nan
    assert CalibrationModel.from_table(e, syn.NAMES).filled_points == (("b", 5.5, 4.0),)
    # a corner has neither neighbour on both sides
    c = syn.table()
    g = c.aggregate
    g.loc[(g.s0 == 5.3) & (g.sigma == 0.0), "c_mean"] = np.nan
    with pytest.raises(ValueError, match="no settled value of c at s0 = 5.3, sigma = 0"):
        CalibrationModel.from_table(c, syn.NAMES)
