"""Restoring forces: Hookean and cusp-like minima of exact lattices, read the paper's way."""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from hitgeom import data
from hitgeom.geometry import tessellate
from hitgeom.paper.restoring import (epsilon_scaling, fire_trace, grown_states, restoring_forces, restoring_sweep,
                                     scaling_exponents, sweep_states)
from hitgeom.sim.minimize import minimize
from hitgeom.sim.energy import energy_and_forces

EPS = np.geomspace(1e-6, 1e-2, 5)


def _prisms():
    p, box = data.hexagonal_prisms((3, 2, 4))
    return p, (p[:, 2] >= box[2] / 2).astype(int), box, float(tessellate(p, box).shape_indices.mean())


def test_prisms_without_tension_are_hookean():
    p, t, box, s_lattice = _prisms()
    fr = restoring_forces(p, t, box, s0=s_lattice, sigma=0.0, n_cells=2, epsilons=EPS)
    sc = epsilon_scaling(fr)
    assert (sc["kind"] == "hookean").all()
    assert sc["slope"].to_numpy() == pytest.approx(1.0, abs=0.05)


def test_prisms_with_tension_are_cusp_like_with_a_force_linear_in_sigma():
    """A parallel push opens new heterotypic facets with areas linear in epsilon (the paper's
    hexagonal-prism argument): the restoring force is constant, and proportional to sigma."""
    p, t, box, s_lattice = _prisms()
    f = {}
    for sigma in (0.5, 1.0):
        fr = restoring_forces(p, t, box, s0=s_lattice, sigma=sigma, cells=[29], epsilons=EPS, seed=1)
        sc = epsilon_scaling(fr).iloc[0]
        assert sc["kind"] == "cusp" and abs(sc["slope"]) < 0.05
        f[sigma] = sc["force_small"]
    assert f[1.0] == pytest.approx(2.0 * f[0.5], rel=1e-3)


def test_stiffness_equals_the_energy_curvature():
    p, box = data.bcc(3)
    t = (p[:, 2] >= box[2] / 2).astype(int)
    d = np.array([0.6, 0.8, 0.0])  # in the (001) interface plane
    fr = restoring_forces(p, t, box, s0=5.3147, sigma=0.3, cells=[27], directions=[d], epsilons=[1e-4])
    e = []
    for s in (-1.0, 0.0, 1.0):
        q = p.copy()
        q[27] += s * 1e-4 * d
        e.append(energy_and_forces(q, t, box, s0=5.3147, sigma=0.3)[0])
    k_energy = (e[0] + e[2] - 2 * e[1]) / 1e-8
    assert fr["force"].iloc[0] / 1e-4 == pytest.approx(k_energy, rel=1e-3)


def test_epsilon_scaling_on_synthetic_forces():
    e = np.geomspace(1e-6, 1e-2, 9)
    rows = [pd.DataFrame({"cell": 0, "epsilon": e, "force": 3.0 * e}),
            pd.DataFrame({"cell": 1, "epsilon": e, "force": 0.2 + 0 * e}),
            pd.DataFrame({"cell": 2, "epsilon": e, "force": -0.1 + 0 * e})]
    sc = epsilon_scaling(pd.concat(rows)).set_index("cell")
    assert sc.loc[0, "kind"] == "hookean" and sc.loc[0, "stiffness"] == pytest.approx(3.0)
    assert sc.loc[1, "kind"] == "cusp" and sc.loc[1, "force_small"] == pytest.approx(0.2)
    assert sc.loc[2, "kind"] == "unstable"
    assert sc.loc[0, "slope_small"] == pytest.approx(1.0) and sc.loc[1, "slope_large"] == pytest.approx(0.0)


def test_a_kink_off_the_minimum_is_hookean_below_its_distance_and_flat_above():
    e = np.geomspace(1e-6, 1e-2, 9)
    delta = 1e-4  # f = k eps up to the kink, then its constant
    sc = epsilon_scaling(pd.DataFrame({"cell": 0, "epsilon": e, "force": np.minimum(e, delta)})).iloc[0]
    assert sc["slope_small"] == pytest.approx(1.0) and sc["slope_large"] == pytest.approx(0.0)


def test_sweep_states_take_the_nearest_grid_sigma():
    st = sweep_states((0.16, 0.24, 0.32), n_states=3)
    assert st.groupby("sigma")["grid_sigma"].first().to_dict() == {0.16: 0.2, 0.24: 0.2, 0.32: 0.3}
    assert (st.groupby("sigma").size() == 3).all() and st["state"].is_unique
    # the grid point's 4 snapshots are dealt out in turn: 0.16 gets 0-2, 0.24 gets 3, 0 and 1
    by = st.groupby("sigma")["snapshot"].apply(list).to_dict()
    assert by[0.16] == [0, 1, 2] and by[0.24] == [3, 0, 1] and by[0.32] == [0, 1, 2]
    control = sweep_states((0.16, 0.32), n_states=2, start_sigma=0.3)
    assert (control["grid_sigma"] == 0.3).all() and control["state"].is_unique


def test_restoring_sweep_writes_each_state_and_resumes(tmp_path):
    kw = {"sigma": (0.3,), "n_states": 2, "max_iter": 3, "n_cells": 2, "epsilons": EPS[::2], "n_workers": 1}
    with pytest.raises(FileNotFoundError):
        restoring_sweep(tmp_path, max_wall_s=0.0, **kw)  # no budget: nothing done yet
    res = restoring_sweep(tmp_path, **{**kw, "n_states": 1})
    first = tmp_path / "states" / f"{res['minimisations']['state'].iloc[0]}.json"
    stamp = first.stat().st_mtime_ns
    res = restoring_sweep(tmp_path, **kw)  # resumes: the done state is skipped
    assert first.stat().st_mtime_ns == stamp and len(res["minimisations"]) == 2
    s = res["summary"].iloc[0]
    assert s["n_states"] == 2 and s["n_cells"] == 4 and s["n_cusp"] + s["n_hookean"] + s["n_unstable"] == 4
    assert s["fraction_converged"] == 0.0  # 3 FIRE steps do not reach 1e-4
    assert {"exponent", "kind", "mean_force_small"} <= set(res["exponents"].columns)
    assert len(res["forces"]) == 4 * len(EPS[::2])


def test_scaling_exponents_of_synthetic_cusps_and_springs():
    e = np.geomspace(1e-6, 1e-2, 5)
    forces = pd.concat([pd.DataFrame({"sigma": 0.2, "state": "a", "cell": c, "epsilon": e, "force": f})
                        for c, f in ((0, 0.05 + 0 * e), (1, 0.07 + 0 * e), (2, 2.0 * e))], ignore_index=True)
    sc = epsilon_scaling(forces, by=("sigma", "state", "cell"))
    ex = scaling_exponents(forces, sc).set_index("kind")
    assert ex.loc["cusp", "exponent"] == pytest.approx(0.0, abs=1e-9) and ex.loc["cusp", "n_cells"] == 2
    assert ex.loc["cusp", "mean_force_small"] == pytest.approx(0.06)
    assert ex.loc["hookean", "exponent"] == pytest.approx(1.0)
    assert 0.0 < ex.loc["all", "exponent"] < 0.1
    # the two peaks of the paper's force distribution: above and below the noise floor 1e-4
    assert ex.loc["above_floor", "n_cells"] == 2 and ex.loc["below_floor", "n_cells"] == 1
    assert ex.loc["below_floor", "exponent"] == pytest.approx(1.0)


def test_grown_states_resume_and_feed_the_sweep(tmp_path):
    kw = {"sigma": (0.2,), "n": 64, "steps": 200, "seed": 3, "n_workers": 1}
    assert grown_states(tmp_path, n_states=1, max_wall_s=0.0, **kw).empty  # no budget: nothing grown
    one = grown_states(tmp_path, n_states=1, **kw)
    first = Path(one["path"].iloc[0])
    stamp = first.stat().st_mtime_ns
    st = grown_states(tmp_path, n_states=2, **kw)  # the first state is not grown again
    assert first.stat().st_mtime_ns == stamp
    assert st["seed"].tolist() == [3, 4] and st["state"].is_unique and (st["sigma"] == 0.2).all()
    for r in st.itertuples():
        with np.load(r.path) as d:
            assert d["positions"].shape == (64, 3) and int(d["step"]) == 200 and float(d["sigma"]) == 0.2
            assert set(np.unique(d["types"])) == {0, 1}
    assert np.isfinite(st[["energy_prev", "energy_last", "dp_prev", "dp_last", "msd"]].to_numpy()).all()
    with pytest.raises(ValueError, match="other parameters"):  # other growth settings in the same OUT
        grown_states(tmp_path, n_states=1, **{**kw, "steps": 100})
    res = restoring_sweep(tmp_path, states=st, max_iter=3, n_cells=2, epsilons=EPS[::2], n_workers=1)
    m = res["minimisations"].set_index("state")
    assert sorted(m.index) == sorted(st["state"]) and (m["sigma"] == 0.2).all() and (m["grid_sigma"] == 0.2).all()
    for r in st.itertuples():  # each minimisation started from its grown state (3 FIRE steps move it little)
        with np.load(r.path) as g, np.load(tmp_path / "states" / f"{r.state}.npz") as d:
            step = np.abs(d["positions"] - g["positions"])
            assert np.minimum(step, g["box"] - step).max() < 0.05
    assert res["summary"].set_index("sigma").loc[0.2, "n_states"] == 2
    r = res["residuals"]
    assert len(r) == 2 and (r["n"] == 64).all() and (r["share_top"] >= r["share_top5"]).all()
    # a fresh tessellation of the minimised points gives the minimiser's forces (no many-fold vertex here)
    assert r["max_force"].to_numpy() == pytest.approx(m.loc[r["state"], "max_force"].to_numpy(), rel=1e-6)


def test_grown_snapshots_of_one_run(tmp_path):
    st = grown_states(tmp_path, sigma=(0.16, 0.32), n=64, n_states=2, steps=200, spacing=100, n_workers=1)
    assert st.groupby("sigma")["step"].apply(list).to_dict() == {0.16: [100, 200], 0.32: [100, 200]}
    assert (st["seed"] == 0).all() and st["snapshot"].tolist() == [0, 1, 0, 1]
    assert len(list((tmp_path / "grow").iterdir())) == 2  # one run per sigma
    with np.load(st["path"].iloc[0]) as a, np.load(st["path"].iloc[1]) as b:
        assert not np.allclose(a["positions"], b["positions"])
    with pytest.raises(ValueError, match="do not fit"):
        grown_states(tmp_path, sigma=(0.16,), n=64, n_states=3, steps=200, spacing=100)


def test_fire_trace_follows_the_minimisation():
    p, box = data.bcc(3)
    p = p + np.random.default_rng(0).normal(0, 0.02, p.shape)
    t = (p[:, 2] >= box[2] / 2).astype(int)
    tr = fire_trace(p, t, box, s0=5.5, sigma=0.1, max_iter=40, every=10)
    assert tr["iteration"].tolist() == [0, 10, 20, 30, 40]
    assert tr["energy_per_cell"].iloc[-1] < tr["energy_per_cell"].iloc[0] and tr["seconds"].is_monotonic_increasing
    res = minimize(p, t, box, s0=5.5, sigma=0.1, method="fire", ftol=1e-4, max_iter=40)
    assert res.n_evaluations == 41 and res.energy_per_cell <= tr["energy_per_cell"].min() + 1e-12
