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
