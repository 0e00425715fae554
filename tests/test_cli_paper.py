"""``hitgeom paper RESULT``: tables and figures written, bad names refused."""

import json

import numpy as np
import pandas as pd
import pytest

from hitgeom.cli import main


def test_prisms_and_nine_cell(tmp_path, capsys):
    assert main(["paper", "prisms", "-o", str(tmp_path), "--quick"]) == 0
    out = json.loads(capsys.readouterr().out)
    counts = pd.read_csv(out["counts"])
    assert counts.set_index(["direction", "epsilon"])["new_facets"].to_dict() == {
        ("parallel", 1e-3): 8, ("parallel", 1e-2): 8, ("perpendicular", 1e-3): 6, ("perpendicular", 1e-2): 6}
    assert main(["paper", "nine-cell", "-o", str(tmp_path)]) == 0
    t = pd.read_csv(tmp_path / "nine_cell.csv")
    small = t[(t["epsilon"] == t["epsilon"].min()) & (t["gamma0"] == 1.0)]
    # the cusp: E - 3 gamma0 ~ gamma0 (sqrt 2 - 1) epsilon at small epsilon
    assert (small["change"] / (small["gamma0"] * small["epsilon"])).to_numpy() == pytest.approx(2**0.5 - 1, rel=1e-3)


def test_bilayer_and_dp_max_quick(tmp_path, capsys, saved_figures):
    from hitgeom import paper

    assert main(["paper", "bilayer", "-o", str(tmp_path), "--quick", "--no-progress"]) == 0
    assert main(["paper", "dp-max", "-o", str(tmp_path), "--quick", "--no-progress"]) == 0
    fit = pd.read_csv(tmp_path / "dp_max_fit.csv").set_index("x")
    assert fit.loc["N^(-1/3)", "r2"] > fit.loc["N^(1/3)", "r2"]
    assert {"shape_index.png", "rose.png", "facet_areas.png", "heights.png", "registry_pdf.png", "curves.png",
            "registry_map.png", "dp_max.png"} <= set(saved_figures)
    assert all((tmp_path / f).exists() for f in saved_figures)
    # the rose plots: one panel per quick sigma (the grid's nearest to 0, 0.3, 2), each over that
    # sigma's interface cells
    cells = pd.read_csv(tmp_path / "bilayer_cells.csv")
    sigmas = sorted(cells["sigma"].unique())
    assert len(sigmas) == 3 and sigmas[:2] == [0.0, 0.3]
    rose = saved_figures["rose.png"]
    assert [ax.get_title() for ax in rose.axes] == [
        f"sigma = {sg:g} (n = {(cells['sigma'] == sg).sum()})" for sg in sigmas]
    # the registry map is the calibration's mean registry over (s0, sigma)
    img = saved_figures["registry_map.png"].axes[0].images[0]
    np.testing.assert_allclose(np.asarray(img.get_array()), paper.registry_map().to_numpy(float))
    # DP_max: the measured means against N^(1/3) and N^(-1/3), each with its fitted line
    t = pd.read_csv(tmp_path / "dp_max.csv")
    m = t.groupby("n")["dp"].mean()
    dp = saved_figures["dp_max.png"]
    for ax, name, x in zip(dp.axes, ("N^(1/3)", "N^(-1/3)"), (m.index ** (1 / 3), m.index ** (-1 / 3))):
        assert ax.get_xlabel() == name and ax.get_ylabel() == "DP_max"
        points, line = ax.get_lines()
        np.testing.assert_allclose(points.get_xdata(), x)
        np.testing.assert_allclose(points.get_ydata(), m.to_numpy())
        row = fit.loc[name]
        np.testing.assert_allclose(line.get_ydata(), row["slope"] * line.get_xdata() + row["intercept"])
        assert line.get_label() == f"line, r2 = {row['r2']:.4f}"


@pytest.mark.slow
def test_restoring_quick(tmp_path):
    assert main(["paper", "restoring", "-o", str(tmp_path), "--quick", "--no-progress"]) == 0
    m = pd.read_csv(tmp_path / "restoring_minimisations.csv")
    assert len(m) == 1 and {"converged", "max_force"} <= set(m.columns)
    assert len(pd.read_csv(tmp_path / "restoring_scaling.csv")) == 3


def test_unknown_result_is_refused(tmp_path, capsys):
    assert main(["paper", "figure-9", "-o", str(tmp_path)]) == 2
    assert "invalid choice" in capsys.readouterr().err


def test_bcc_quick(tmp_path):
    assert main(["paper", "bcc", "-o", str(tmp_path), "--quick", "--no-progress"]) == 0
    g = pd.read_csv(tmp_path / "bcc_ground_state.csv")
    inter = g[g["tension"] == "interface"].sort_values("sigma")
    # the ground state leaves the BCC stacking with tension and registers fully at the largest
    assert inter["registry"].iloc[0] == pytest.approx(0.0) and inter["registry"].iloc[-1] == pytest.approx(1.0)
    assert inter["registry"].is_monotonic_increasing


@pytest.mark.slow
def test_hcp_quick(tmp_path):
    assert main(["paper", "hcp", "-o", str(tmp_path), "--quick", "--no-progress"]) == 0
    g = pd.read_csv(tmp_path / "hcp_ground_state.csv")
    assert g.sort_values("sigma")["registry"].iloc[-1] == pytest.approx(1.0)


def test_a_table_without_snapshots_is_refused_in_one_line(tmp_path, capsys):
    from hitgeom.calibrate.table import CalibrationTable, default_table_path

    CalibrationTable.load(default_table_path()).save(tmp_path / "table")
    assert main(["paper", "bilayer", "-o", str(tmp_path / "out"), "--calibration", str(tmp_path / "table"),
                 "--no-progress"]) == 2
    err = capsys.readouterr().err.strip()
    assert "no stored snapshots" in err and len(err.splitlines()) == 1


def test_sorting_quick_resumes(tmp_path, capsys, saved_figures):
    assert main(["paper", "sorting", "-o", str(tmp_path), "--quick", "--no-progress"]) == 0
    summ = pd.read_csv(tmp_path / "sorting_summary.csv")
    assert sorted(summ["sigma"]) == [0.01, 1.0] and (summ["steps"] == 400).all()
    fig = saved_figures["sorting.png"]
    log = pd.read_csv(tmp_path / "sorting_log.csv")
    top = summ["dp_max"].iloc[0]
    ax = fig.axes[0]  # DP / DP_max against t / tau_s, one line per sigma
    assert ax.get_xlabel() == "t / tau_s" and ax.get_ylabel().startswith(f"DP / DP_max (DP_max = {top:.3f}, N = 64)")
    assert [ln.get_label() for ln in ax.get_lines()] == ["sigma = 0.01", "sigma = 1"]
    for ln, (sigma, g) in zip(ax.get_lines(), log.groupby("sigma")):
        np.testing.assert_allclose(ln.get_xdata(), g["t_over_tau"])
        np.testing.assert_allclose(ln.get_ydata(), g["demixing"] / top)
    assert fig.axes[1].get_ylabel() == "MSD (l0^2)" and fig.axes[1].get_yscale() == "log"
    dom = pd.read_csv(tmp_path / "sorting_domains.csv")  # the two runs' end states, then the flat bilayer
    assert list(dom["step"]) == [400, 400, 0] and dom["sigma"].isna().tolist() == [False, False, True]
    assert (dom[["domains_0", "domains_1"]].iloc[-1] == 1).all()
    stamp = (tmp_path / "runs" / "sigma-1.0000" / "checkpoint.npz").stat().st_mtime_ns
    assert main(["paper", "sorting", "-o", str(tmp_path), "--quick", "--no-progress"]) == 0  # done: nothing rerun
    assert (tmp_path / "runs" / "sigma-1.0000" / "checkpoint.npz").stat().st_mtime_ns == stamp


def test_restoring_sweep_quick(tmp_path, saved_figures):
    assert main(["paper", "restoring", "--sweep", "-o", str(tmp_path), "--quick", "--no-progress"]) == 0
    summ = pd.read_csv(tmp_path / "restoring_sweep_summary.csv")
    assert summ["sigma"].tolist() == [0.16, 0.32] and (summ["n_states"] == 1).all()
    assert {"fraction_converged", "n_cusp", "n_hookean"} <= set(summ.columns)
    assert len(list((tmp_path / "states").glob("*.json"))) == 2
    ax = saved_figures["restoring_sweep.png"].axes[2]  # the fractions of the summary against sigma
    assert ax.get_xlabel() == "sigma" and ax.get_ylabel() == "fraction"
    for ln, col in zip(ax.get_lines(), ("fraction_converged", "fraction_cusp", "fraction_above_floor")):
        np.testing.assert_allclose(ln.get_xdata(), summ["sigma"])
        np.testing.assert_allclose(ln.get_ydata(), summ[col])
    assert [ln.get_label() for ln in ax.get_lines()] == [
        "converged (max|F| <= 0.0001)", "cusp-like cells", "f_R above the noise floor"]


def test_bcc_constructions_quick(tmp_path):
    assert main(["paper", "bcc-constructions", "-o", str(tmp_path), "--quick"]) == 0
    s = pd.read_csv(tmp_path / "bcc_constructions.csv")
    assert list(zip(s["construction"], s["tension"])) == [
        ("string", "strip"), ("string", "interface"), ("string", "all"), ("layer", "strip"), ("layer", "interface"),
        ("block", "strip"), ("block", "all")] and (s["relax"] == "rigid").all()
    k = pd.read_csv(tmp_path / "bcc_constructions_kinks.csv")
    # the rigid string slide is smooth at the straight-across position: slopes vanish like h
    k1 = k[(k["end"] == 1.0) & (k["tension"] == "interface") & (k["construction"] == "string")].sort_values("h")
    assert abs(k1["area_slope"].iloc[0]) < 0.6 * abs(k1["area_slope"].iloc[-1])
    # the layer slide has a kink there: the slope stays finite down to h = 1e-5
    k2 = k[(k["end"] == 1.0) & (k["construction"] == "layer")].sort_values("h")
    assert k2["area_slope"].min() > 15.0
    lay = s.set_index(["construction", "tension"]).loc[("layer", "interface")]
    assert lay["R1_minimum_from_sigma"] == pytest.approx(3.729, abs=2e-3)
    g = pd.read_csv(tmp_path / "bcc_slides_ground_state.csv")
    assert set(g["construction"]) == {"layer", "block"} and (tmp_path / "bcc_slides.png").stat().st_size > 0


def test_restoring_sweep_grown_quick(tmp_path, capsys):
    args = ["paper", "restoring", "--sweep", "--grown", "-o", str(tmp_path), "--quick", "--no-progress"]
    assert main(args + ["--n", "64", "--steps", "100", "--max-iter", "5"]) == 0
    m = pd.read_csv(tmp_path / "restoring_sweep_minimisations.csv")
    assert sorted(m["sigma"]) == [0.16, 0.32] and (m["sigma"] == m["grid_sigma"]).all()
    assert m["state"].str.startswith("sigma-").all() and len(list((tmp_path / "grown").glob("*.npz"))) == 2
    g = pd.read_csv(tmp_path / "restoring_sweep_grown.csv")
    assert sorted(g["state"]) == sorted(m["state"]) and (g["step"] == 100).all() and (g["n"] == 64).all()


@pytest.mark.parametrize("extra, message", [
    (["--grown"], "--grown belongs to 'restoring --sweep'"),
    (["--sweep", "--n", "64"], "--n is for 'restoring --sweep --grown' and 'noise-floor'"),
    (["--sweep", "--grown", "--steps", "0"], "--steps must be at least 1"),
    (["--sweep", "--grown", "--n", "2"], "--n must be at least 8"),
    (["--sweep", "--max-iter", "0"], "--max-iter must be at least 1"),
    (["--sweep", "--grown", "--steps", "100", "--spacing", "60"], "do not fit in 100 steps"),
])
def test_restoring_sweep_bad_options_are_refused(tmp_path, capsys, extra, message):
    assert main(["paper", "restoring", "-o", str(tmp_path), "--no-progress"] + extra) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1


def test_noise_floor_quick(tmp_path, capsys):
    """``hitgeom paper noise-floor --quick``: two grown states descended and minimised at fixed
    topology; the tables say so state by state."""
    assert main(["paper", "noise-floor", "-o", str(tmp_path), "--quick", "--no-progress", "--max-iter", "120"]) == 0
    s = pd.read_csv(tmp_path / "noise_floor_summary.csv")
    assert sorted(s["sigma"]) == [0.16, 0.32] and (s["steps"] == 120).all() and s["done"].all()
    t = pd.read_csv(tmp_path / "noise_floor_traces.csv")
    assert t.groupby("state")["step"].max().eq(120).all()
    r = pd.read_csv(tmp_path / "noise_floor_rounds.csv")
    assert set(r["state"]) == set(s["state"])


@pytest.mark.parametrize("extra, message", [
    (["--states", "2"], "--states is for 'noise-floor'"),
    (["--spacing", "5"], "--spacing is for 'restoring --sweep --grown'"),
])
def test_noise_floor_options_belong_to_it(tmp_path, capsys, extra, message):
    assert main(["paper", "restoring", "-o", str(tmp_path), "--no-progress"] + extra) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1
