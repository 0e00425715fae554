"""DP_max versus N, and the sorting run's DP(t)."""

import numpy as np
import pandas as pd
import pytest

from hitgeom import measure
from hitgeom.geometry import tessellate
from hitgeom.paper.demixing import (SORTING_DEFAULTS, dp_max, dp_scaling, read_sorting_config, self_diffusion_time,
                                   sorting_campaign, sorting_run, sorting_table)


def test_dp_max_grows_towards_one_and_matches_measure():
    t = dp_max(sizes=(64, 512), seeds=(0,))
    assert t["dp"].is_monotonic_increasing and (t["dp"] < 1).all() and (t["dp"] > 0.2).all()
    assert (t["interface_fraction"].diff().dropna() < 0).all()
    # the same number through hitgeom.measure's tissue path
    from hitgeom.sim.initial import assign_types, random_points

    rng = np.random.default_rng([512, 0])
    p, box = random_points(512, rng)
    types = assign_types(p, box, "slab", rng)
    tissue = measure.Tissue.from_tessellation(tessellate(p, box), types)
    assert measure.demixing(tissue)["demixing"].mean() == pytest.approx(t["dp"].iloc[1], rel=1e-12)


def test_dp_scaling_tells_the_two_forms_apart():
    n = np.array([64, 216, 512, 1000, 4096], float)
    synthetic = pd.DataFrame({"n": n, "dp": 1.0 - 2.5 * n ** (-1 / 3)})
    fit = dp_scaling(synthetic).set_index("x")
    assert fit.loc["N^(-1/3)", "r2"] == pytest.approx(1.0)
    assert fit.loc["N^(-1/3)", "slope"] == pytest.approx(-2.5) and fit.loc["N^(-1/3)", "intercept"] == pytest.approx(1.0)
    assert fit.loc["N^(1/3)", "r2"] < 0.95


def test_self_diffusion_time_of_a_linear_msd():
    log = pd.DataFrame({"time": np.linspace(0, 100, 11), "msd": 6 * 0.002 * np.linspace(0, 100, 11)})
    assert self_diffusion_time(log) == pytest.approx(1 / (6 * 0.002))


@pytest.mark.slow
def test_a_short_sorting_run_starts_mixed(tmp_path):
    log = sorting_run(0.5, n=64, steps=200, log_every=50, run_dir=tmp_path / "run")
    assert abs(log["demixing"].iloc[0]) < 0.25
    assert {"t_over_tau", "tau_s", "sigma"} <= set(log.columns) and len(log) == 5


def test_sorting_campaign_advances_in_chunks_and_resumes_bit_for_bit(tmp_path):
    kw = {"sigma": (0.1, 1.0), "n": 64, "steps": 200, "log_every": 50, "chunk": 100, "n_workers": 1}
    with pytest.raises(FileNotFoundError):
        sorting_campaign(tmp_path / "c", max_wall_s=0.0, **kw)  # no budget: nothing run
    t = sorting_campaign(tmp_path / "c", **kw)
    assert sorted(t["sigma"].unique()) == [0.1, 1.0]
    assert (t.groupby("sigma")["step"].max() == 200).all()
    assert np.isfinite(t["tau_pooled"]).all() and (t["t_over_tau"] >= 0).all()
    # in chunks of 100 steps, through checkpoints, it is the same run as one call to the end
    straight = sorting_run(1.0, n=64, steps=200, log_every=50, run_dir=tmp_path / "straight")
    chunked = sorting_table(tmp_path / "c").query("sigma == 1.0").reset_index(drop=True)
    assert chunked["demixing"].to_numpy() == pytest.approx(straight["demixing"].to_numpy(), abs=1e-12)
    assert chunked["msd"].to_numpy() == pytest.approx(straight["msd"].to_numpy(), abs=1e-12)


def test_the_sorting_campaign_file_is_the_papers(tmp_path):
    from pathlib import Path

    cfg = read_sorting_config(Path(__file__).parents[2] / "sim" / "sorting.toml")
    assert cfg["sigma"] == [0.001, 0.003, 0.01, 0.032] and cfg["n"] == 512 and cfg["s0"] == 5.5
    assert set(cfg) == set(SORTING_DEFAULTS)
    bad = tmp_path / "bad.toml"
    bad.write_text("[sorting]\nsigmas = [0.1]\n")
    with pytest.raises(ValueError, match="unknown"):
        read_sorting_config(bad)


def test_domain_structure_tells_one_slab_from_two():
    """One slab per type: one domain each and the interface area of two rough planes; the same
    points split into four alternating layers: two domains of each type and twice the area."""
    from hitgeom.paper.demixing import domain_structure
    from hitgeom.sim.initial import random_points

    p, box = random_points(1728, np.random.default_rng(0))  # layers 3 spacings thick below
    one = domain_structure(p, (p[:, 2] >= box[2] / 2).astype(int), box)
    assert (one["domains_0"], one["domains_1"], one["largest_0"], one["largest_1"]) == (1, 1, 1.0, 1.0)
    # Voronoi facets of Poisson points are rough: ~1.47 times the planes' area (measured)
    assert 1.2 < one["interface_area_over_flat"] < 1.8
    layers = (np.floor(p[:, 2] / (box[2] / 4)).astype(int) % 2)
    two = domain_structure(p, layers, box)
    assert (two["domains_0"], two["domains_1"]) == (2, 2)
    assert two["largest_0"] == pytest.approx(0.5, abs=0.1)
    assert two["interface_area"] == pytest.approx(2 * one["interface_area"], rel=0.15)
    assert two["dp"] < one["dp"]
    # the mean of DP_i agrees with the simulation's observable
    from hitgeom.sim.observables import demixing

    assert one["dp"] == pytest.approx(demixing(tessellate(p, box), (p[:, 2] >= box[2] / 2).astype(int)).mean())
