"""Every walkthrough script in cli/ runs, exits 0 and leaves the outputs it shows.

Each script has a check below that reads what it wrote (JSON, CSV, the files of an output set)
and what it printed; a new script needs a check of its own.
"""

import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

SCRIPTS = sorted((Path(__file__).parents[1] / "cli").glob("*.sh"))


def _ordered_interval(rec):
    """sigma's 95 % interval holds its 68 % one, which holds the median (the MAP, a mode, may
    sit at the grid's edge outside the equal-tailed interval)."""
    s = rec["sigma"]
    lo95, hi95 = s["ci95"]
    lo68, hi68 = s["ci68"]
    assert 0 <= lo95 <= lo68 <= s["median"] <= hi68 <= hi95, s
    assert s["map"] >= 0 and s["upper95"] >= s["median"], s
    s0 = rec["s0"]
    assert s0["ci95"][0] <= s0["ci68"][0] <= s0["median"] <= s0["ci68"][1] <= s0["ci95"][1], s0


def check_info(d, out):
    import hitgeom
    from hitgeom import data

    lines = out.splitlines()
    assert lines[0] == f"hitgeom {hitgeom.__version__}"
    assert re.search(r"^numba: \d+ threads, threading layer \w+$", out, re.M), out
    assert re.search(r"^calibration table: \d+ runs, N = \[512\]", out, re.M), out
    for name in data.bundled():
        assert f"  {name}: " in out, name


def check_tessellate(d, out):
    # BCC(3): 54 truncated octahedra of unit volume, s = 5.3147 (docs/paper-comparison.md)
    assert out.splitlines()[0].startswith("<Tessellation of 54 cells")
    assert out.splitlines()[1] == "shape index 5.3147, volumes sum to 54.000000"


def check_simulate(d, out):
    log = pd.read_csv(d / "run" / "log.csv")
    assert log["step"].tolist() == [0, 10, 20, 30, 40]
    assert np.isfinite(log["energy"]).all() and log["energy"].iloc[-1] < log["energy"].iloc[0]
    summ = json.loads((d / "run" / "summary.json").read_text())
    assert summ["final_step"] == 40 and summ["params"]["steps"] == 40
    assert out.count('"step": 40,') == 2  # the run, then the resume that finds it finished
    assert {"checkpoint.npz", "trajectory.gsd", "params.toml"} <= {p.name for p in (d / "run").iterdir()}
    res = json.loads((d / "relaxed" / "result.json").read_text())
    assert sorted(p.name for p in (d / "relaxed").iterdir()) == ["minimized.gsd", "minimized.npz", "result.json"]
    assert res["method"] == "fire" and res["params"]["n"] == 64 and res["params"]["sigma"] == 1.0
    # minimised below the run's last energy; the echo says so exactly when it did not converge
    assert res["energy_per_cell"] < log["energy_per_cell"].iloc[-1]
    assert res["converged"] == (res["max_force"] <= 1e-6)
    assert ("not converged within 200 iterations" in out) == (not res["converged"])
    with np.load(d / "relaxed" / "minimized.npz") as m:
        assert m["positions"].shape == (64, 3)


def check_measure(d, out):
    o = d / "ovule"
    assert {"signatures.json", "signatures.png", "cells.csv", "facets.csv", "heterotypic_facets.csv",
            "orientation.csv", "registry.csv", "heights.csv"} <= {p.name for p in o.iterdir()}
    cells = pd.read_csv(o / "cells.csv")
    types = pd.read_csv(d / "types.csv")
    assert len(cells) == 47 and set(cells["label"]) <= set(types["label"])
    assert set(cells["type"]) == {"inner", "outer"}
    # every cell of the bundled ovule touches the image border: nothing is left to measure
    assert cells["cut"].all() and cells["excluded"].all() and not cells["interface"].any()
    printed = json.loads(out[out.index("{"):out.index("\n}") + 2])
    assert printed["cells"] == 47 and printed["interface_cells"] == 0
    assert all(v is None for v in printed["signatures"].values())
    assert any("47 touch the image border" in w for w in printed["warnings"])
    sig = json.loads((o / "signatures.json").read_text())
    assert sig["schema"] == "hitgeom.signatures/1" and sig["registry"]["n"] == 0


def check_estimate(d, out):
    e = d / "example-estimate"
    assert sorted(p.name for p in e.iterdir()) == ["estimate.json", "estimate.png", "signatures.csv"]
    rec = json.loads((e / "estimate.json").read_text())
    assert rec["verdict"] == "estimate" and rec["sigma"]["below_detection"] is False
    _ordered_interval(rec)
    # the example is a bilayer simulated at sigma = 0.8, s0 = 5.55
    assert rec["sigma"]["ci95"][0] <= 0.8 <= rec["sigma"]["ci95"][1]
    assert rec["s0"]["ci95"][0] <= 5.55 <= rec["s0"]["ci95"][1] and rec["s0"]["given"] is False
    assert f"sigma.map {rec['sigma']['map']} ci95 {rec['sigma']['ci95']} s0.map {rec['s0']['map']}" in out
    table = pd.read_csv(e / "signatures.csv")
    assert set(rec["signatures"]) <= set(table["signature"])
    given = json.loads((d / "example-s0.json").read_text())
    assert sorted(p.name for p in (d / "example-s0").iterdir()) == ["estimate.json", "signatures.csv"]  # --no-figure
    assert given["s0"]["given"] is True and given["s0"]["map"] == 5.55
    _ordered_interval(given)
    assert given["statement"] in out.splitlines()


def check_calibrate(d, out):
    t = d / "table"
    assert '"pending": 6' in out and '"runs": 6' in out
    runs = sorted(p.name for p in (t / "runs").iterdir())
    assert len(runs) == 6 and "s0-5.500_sigma-0.5000_r0.json" in runs  # the removed result was redone
    agg = pd.read_csv(t / "aggregate.csv")
    assert sorted(zip(agg["s0"], agg["sigma"])) == [(s0, sg) for s0 in (5.5, 5.7) for sg in (0.0, 0.5, 2.0)]
    assert (agg["n_runs"] == 1).all() and (agg["n_snapshots"] == 3).all()
    snaps = pd.read_csv(t / "snapshots.csv")
    assert len(snaps) == 18
    g = snaps[(snaps["s0"] == 5.5) & (snaps["sigma"] == 2.0)]["registry"]
    assert agg.set_index(["s0", "sigma"]).loc[(5.5, 2.0), "registry_mean"] == pytest.approx(g.mean())
    rec = json.loads((d / "est" / "estimate.json").read_text())
    assert rec["input"]["kind"] == "tessellation" and rec["calibration"]
    # a snapshot of the sigma = 2 runs, the table's largest tension: it reads at or above the
    # table's range, bounded from below above the next tension, 0.5, and not from above
    assert rec["verdict"] == "above_range" and rec["sigma"]["upper_open"]
    assert rec["statement"].startswith("at or above the calibrated range") and "sigma = 2" in rec["statement"]
    _ordered_interval(rec)
    assert rec["sigma"]["ci95"][0] > 0.5 and rec["sigma"]["lower95"] > 0.5


def check_paper(d, out):
    p = d / "paper"
    counts = pd.read_csv(p / "prisms" / "prism_counts.csv")
    assert counts.groupby("direction")["new_facets"].unique().map(list).to_dict() == {
        "parallel": [8], "perpendicular": [6]}
    assert (p / "nine-cell" / "nine_cell.csv").exists() and (p / "nine-cell" / "nine_cell.png").exists()
    sc = pd.read_csv(p / "bcc" / "bcc_sigma_c.csv").set_index("tension")["sigma_c"]
    assert np.isnan(sc["strip"]) and sc["interface"] == pytest.approx(1.75)
    rs = pd.read_csv(p / "restoring-sweep" / "restoring_sweep_summary.csv")
    assert rs["sigma"].tolist() == [0.16, 0.32] and (rs["n_states"] == 1).all()
    assert ((rs["n_cusp"] + rs["n_hookean"] + rs["n_unstable"]) == rs["n_cells"]).all()
    so = pd.read_csv(p / "sorting" / "sorting_summary.csv").set_index("sigma")
    assert list(so.index) == [0.01, 1.0] and (so["steps"] == 400).all()
    assert so.loc[1.0, "dp_final"] > so.loc[0.01, "dp_final"]  # the higher tension sorts faster
    fit = pd.read_csv(p / "dp-max" / "dp_max_fit.csv").set_index("x")
    assert fit.loc["N^(-1/3)", "r2"] > fit.loc["N^(1/3)", "r2"]
    b = p / "bilayer"
    assert {"bilayer_curves.csv", "bilayer_cells.csv", "bilayer_facets.csv", "registry_onset.csv", "shape_index.png",
            "rose.png", "facet_areas.png", "heights.png", "registry_pdf.png", "registry_map.png"} <= {
        f.name for f in b.iterdir()}
    onset = pd.read_csv(b / "registry_onset.csv").set_index("s0")["sigma_onset"]
    # from the shipped calibration table (docs/paper-comparison.md)
    assert onset.to_dict() == {5.3: 2.4, 5.4: 0.9, 5.5: 0.3, 5.6: 0.2, 5.7: 0.2}
    for csv in ("prism_counts.csv", "bcc_sigma_c.csv", "restoring_sweep_summary.csv", "sorting_summary.csv",
                "dp_max_fit.csv"):
        first = next((p.rglob(csv))).read_text().splitlines()[0]
        assert first in out.splitlines(), csv  # the script shows each table it cats


CHECKS = {"01_info.sh": check_info, "02_tessellate.sh": check_tessellate, "03_simulate.sh": check_simulate,
          "04_measure.sh": check_measure, "05_estimate.sh": check_estimate, "06_calibrate.sh": check_calibrate,
          "07_paper.sh": check_paper}


def test_every_walkthrough_has_a_check():
    assert SCRIPTS
    assert sorted(s.name for s in SCRIPTS) == sorted(CHECKS)


#: walkthroughs over 10 s whose commands the quick subset checks elsewhere (test_sweep.py,
#: test_cli_paper.py, test_cli_estimate.py, test_cli_sim.py): run in the full suite only
SLOW = {"03_simulate.sh", "05_estimate.sh", "06_calibrate.sh", "07_paper.sh"}


@pytest.mark.parametrize("script", [pytest.param(s, marks=pytest.mark.slow) if s.name in SLOW else s
                                    for s in SCRIPTS], ids=[s.name for s in SCRIPTS])
def test_walkthrough_runs_and_writes_what_it_shows(script, tmp_path):
    env = dict(os.environ)
    # the scripts call `python` and `hitgeom`: take them from this interpreter's environment
    env["PATH"] = os.pathsep.join([str(Path(sys.executable).parent), env.get("PATH", "")])
    assert shutil.which("hitgeom", path=env["PATH"]), "install the package: the hitgeom command is missing"
    out = subprocess.run(["bash", str(script)], capture_output=True, text=True, cwd=tmp_path, env=env)
    assert out.returncode == 0, out.stderr
    CHECKS[script.name](tmp_path, out.stdout)
