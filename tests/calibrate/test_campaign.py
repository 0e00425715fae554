"""Campaign files: the grid, the per-run seeds and parameters, and clear refusals."""

import pytest

from hitgeom.calibrate import Campaign


def _toml(tmp_path, text):
    p = tmp_path / "c.toml"
    p.write_text(text)
    return p


BASE = """
[campaign]
seed = 7
replicates = 2
s0 = [5.6, 5.4]
sigma = [1.0, 0.0]
[protocol]
equilibrate_steps = 100
snapshots = 3
snapshot_every = 40
[simulation]
n = 64
"""


def test_runs_cover_the_grid_replicates_last_with_stable_seeds(tmp_path):
    c = Campaign.from_toml(_toml(tmp_path, BASE))
    runs = c.runs()
    assert len(runs) == 8 and c.s0 == (5.4, 5.6) and c.sigma == (0.0, 1.0)
    assert [r.replicate for r in runs] == [0] * 4 + [1] * 4  # a partial sweep covers the grid first
    assert len({r.params.seed for r in runs}) == 8
    r = runs[0]
    assert r.params.steps == 220 and r.params.initial == "bilayer" and r.params.n == 64
    assert r.snapshot_steps == [140, 180, 220]
    assert all(s % r.params.checkpoint_every == 0 for s in r.snapshot_steps)
    # adding grid points leaves the seeds of the existing runs alone
    wider = Campaign.from_toml(_toml(tmp_path, BASE.replace("sigma = [1.0, 0.0]", "sigma = [1.0, 0.0, 3.0]")))
    old = {x.run_id: x.params.seed for x in runs}
    assert all(old[x.run_id] == x.params.seed for x in wider.runs() if x.run_id in old)
    assert Campaign.from_dict(c.to_dict()).runs() == runs


@pytest.mark.parametrize("n", [1, 2, 5, 40, 65, 130])
def test_later_replicates_spread_over_the_grid(n):
    from hitgeom.calibrate.campaign import spread_order

    order = spread_order(n)
    assert sorted(order) == list(range(n))
    if n >= 40:  # any prefix of a fifth of the grid touches every fifth of it
        first = order[: n // 5]
        assert {k * 5 // n for k in first} == set(range(5))
        assert order[:2] != [0, 1]


@pytest.mark.parametrize("change,message", [
    ("sigma = [1.0, 0.0]", "[simulation] may not set"),
    ("snapshots = 3", "unknown [protocol]"),
    ("seed = 7", "unknown [campaign]"),
])
def test_bad_campaigns_are_refused_with_the_reason(tmp_path, change, message):
    bad = {"[simulation] may not set": BASE + "sigma = 2.0\n",
           "unknown [protocol]": BASE.replace("snapshots = 3", "snapshots = 3\nwarmup = 5"),
           "unknown [campaign]": BASE.replace("seed = 7", "seed = 7\ngrid = 3")}[message]
    with pytest.raises(ValueError, match=message.replace("[", r"\[")):
        Campaign.from_toml(_toml(tmp_path, bad))


def test_grid_values_are_checked_before_any_run(tmp_path):
    with pytest.raises(ValueError, match="sigma must be >= 0"):
        Campaign.from_toml(_toml(tmp_path, BASE.replace("sigma = [1.0, 0.0]", "sigma = [1.0, -1.0]")))
    with pytest.raises(ValueError, match="not a 3D shape index"):
        Campaign.from_toml(_toml(tmp_path, BASE.replace("s0 = [5.6, 5.4]", "s0 = [5.6, 2.0]")))
    with pytest.raises(ValueError, match="needs a list s0"):
        Campaign.from_toml(_toml(tmp_path, BASE.replace("s0 = [5.6, 5.4]\n", "")))
    with pytest.raises(FileNotFoundError, match="no such campaign file"):
        Campaign.from_toml(tmp_path / "missing.toml")


def test_tensions_above_dt_sigma_step_finer_over_the_same_model_times(tmp_path):
    """dt_sigma = 1: sigma = 1 keeps the step, sigma = 2.5 takes dt / 3 and three times the steps
    of every stage (same model times, checkpoints on the snapshots), with the seeds unchanged."""
    text = BASE.replace("sigma = [1.0, 0.0]", "sigma = [1.0, 0.0, 2.5]").replace(
        "snapshot_every = 40", "snapshot_every = 40\nmax_steps = 300\ndt_sigma = 1.0")
    c = Campaign.from_toml(_toml(tmp_path, text))
    plain = Campaign.from_toml(_toml(tmp_path, BASE.replace("sigma = [1.0, 0.0]", "sigma = [1.0, 0.0, 2.5]")
                                     .replace("snapshot_every = 40", "snapshot_every = 40\nmax_steps = 300")))
    assert [c.time_step_divisor(s) for s in (0.0, 1.0, 1.01, 2.0, 2.5)] == [1, 1, 2, 2, 3]
    for fine, coarse in zip(c.runs(), plain.runs()):
        m = 3 if fine.sigma == 2.5 else 1
        assert fine.run_id == coarse.run_id and fine.params.seed == coarse.params.seed
        assert fine.params.dt == coarse.params.dt / m
        assert fine.snapshot_steps == [m * s for s in coarse.snapshot_steps]
        assert fine.max_steps == m * coarse.max_steps and fine.params.steps == m * coarse.params.steps
        assert all(s % fine.params.checkpoint_every == 0 for s in fine.snapshot_steps)
        times = [s * fine.params.dt for s in fine.snapshot_steps]
        assert times == pytest.approx([s * coarse.params.dt for s in coarse.snapshot_steps], rel=1e-12)
        if m == 1:
            assert fine == coarse
    assert Campaign.from_dict(c.to_dict()).runs() == c.runs()
    with pytest.raises(ValueError, match="dt_sigma must be a positive number"):
        Campaign.from_toml(_toml(tmp_path, BASE.replace("snapshot_every = 40", "snapshot_every = 40\ndt_sigma = 0")))


def test_a_table_directory_takes_dt_sigma_only_at_or_above_its_tensions(tmp_path):
    """A campaign.json written without dt_sigma (grid up to sigma = 1) resumes with dt_sigma = 1
    and tensions beyond it (no stored run's protocol changes), not with dt_sigma = 0.5."""
    from hitgeom.calibrate.sweep import _check_campaign

    out = tmp_path / "table"
    _check_campaign(Campaign.from_toml(_toml(tmp_path, BASE)), out)
    wider = BASE.replace("sigma = [1.0, 0.0]", "sigma = [1.0, 0.0, 4.0]")
    with pytest.raises(ValueError, match="dt_sigma be given at or above"):
        _check_campaign(Campaign.from_toml(_toml(tmp_path, wider.replace(
            "snapshot_every = 40", "snapshot_every = 40\ndt_sigma = 0.5"))), out)
    _check_campaign(Campaign.from_toml(_toml(tmp_path, wider.replace(
        "snapshot_every = 40", "snapshot_every = 40\ndt_sigma = 1.0"))), out)
    with pytest.raises(ValueError, match=r"another \[protocol\]"):  # and from then on it stays
        _check_campaign(Campaign.from_toml(_toml(tmp_path, wider.replace(
            "snapshot_every = 40", "snapshot_every = 40\ndt_sigma = 2.0"))), out)
