"""The noise-floor study: the paper's steepest descent on grown states, checkpointed and resumed
exactly, then minimised at fixed topology; and its command."""

import numpy as np
import pandas as pd
import pytest

from hitgeom.paper import noise_floor as NF
from hitgeom.sim import VoronoiObjective, energy_and_forces, steepest_descent


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    out = tmp_path_factory.mktemp("floor")
    kw = {"sigma": (0.2,), "n": 64, "n_states": 1, "steps": 200, "chunk": 100, "fixed_iter": 300, "n_workers": 1}
    first = NF.noise_floor_study(out, max_steps=250, **kw)
    again = NF.noise_floor_study(out, max_steps=250, **kw)  # done: nothing is recomputed
    return out, kw, first, again


def test_descent_is_the_papers_steps_and_resumes_exactly(study, tmp_path):
    """The stored end state of 250 steps in chunks of 100 is that of one uninterrupted descent
    from the grown state, and the trace starts at the grown state's own energy and forces."""
    out, kw, first, again = study
    row = first["grown"].iloc[0]
    with np.load(row["path"]) as d:
        x0, types, box = d["positions"], d["types"], d["box"]
    obj = VoronoiObjective(types, box, s0=5.5, sigma=0.2)
    ref = steepest_descent(obj, x0, dt=NF.PAPER_DT, ftol=NF.NOISE_FLOOR, max_iter=250)
    with np.load(out / "descent" / f"{row['state']}.npz") as d:
        d_end = d["positions"] - ref.x
        assert int(d["step"]) == 250
    np.testing.assert_allclose(d_end - box * np.round(d_end / box), 0.0, atol=1e-10)
    tr = first["traces"]
    e0, f0 = energy_and_forces(x0, types, box, s0=5.5, sigma=0.2)
    assert list(tr["step"]) == [0, 100, 200, 250]  # every TRACE_EVERY steps and at each checkpoint
    assert tr["energy_per_cell"].iloc[0] == pytest.approx(e0 / 64, rel=1e-12)
    assert tr["max_force"].iloc[0] == pytest.approx(np.abs(f0).max(), rel=1e-12)
    s = first["summary"].iloc[0]
    assert s["steps"] == 250 and not s["reached_floor"] and s["done"]
    pd.testing.assert_frame_equal(first["summary"], again["summary"])


def test_the_fixed_topology_round_starts_from_the_descents_end(study):
    out, kw, first, _ = study
    s, rounds = first["summary"].iloc[0], first["rounds"]
    assert -1.0 <= s["step_cosine"] <= 1.0 and s["rms_interface"] > 0
    assert np.isnan(s["rms_bulk"])  # N = 64 in a box four cells high: every cell is an interface cell
    assert s["fixed_rounds"] == len(rounds) >= 1
    assert s["fixed_verdict"] in ("minimum of E", "kink: cycle", "kink: blocked", "undecided")
    assert (rounds["max_force_fixed"] > 0).all() and (rounds["violations"] >= 0).all()
    assert s["fixed_max_force"] == pytest.approx(rounds["max_force"].iloc[-1], rel=1e-12)  # E's, at the last round's result


def test_a_longer_descent_continues_from_the_checkpoint(study, tmp_path):
    """Rerun with more steps: the descent goes on from step 250 (the fixed-topology result of the
    shorter one stays, as the state counts as done)."""
    import shutil

    out, kw, first, _ = study
    copy = tmp_path / "copy"
    shutil.copytree(out, copy)
    state = first["grown"]["state"].iloc[0]
    (copy / "descent" / f"{state}_fixed.json").unlink()
    res = NF.noise_floor_study(copy, max_steps=320, **kw)
    assert list(res["traces"]["step"]) == [0, 100, 200, 250, 320]


def test_figure_draws_every_trace(study):
    _, _, first, _ = study
    fig = NF.noise_floor_figure(first["traces"])
    for ax in fig.axes:
        assert len(ax.lines) == 2  # one descent, and the noise floor
        np.testing.assert_allclose(ax.lines[1].get_ydata(), NF.NOISE_FLOOR)
    np.testing.assert_allclose(fig.axes[0].lines[0].get_ydata(), first["traces"]["max_force"].iloc[1:])


def test_descent_end_tells_an_oscillation_from_a_creep():
    """A smooth state far from its minimum creeps (cosine ~ +1); a step much larger than 2 / the
    stiffness overshoots (cosine < 0)."""
    from hitgeom.sim import SimParams, initial_state

    st = initial_state(SimParams(n=64, s0=5.5, sigma=0.2), seed=1)
    creep = NF.descent_end(st.positions, st.types, st.box, s0=5.5, sigma=0.2, dt=1e-5)
    jump = NF.descent_end(st.positions, st.types, st.box, s0=5.5, sigma=0.2, dt=0.5)
    assert creep["step_cosine"] > 0.99 and jump["step_cosine"] < creep["step_cosine"] - 0.5


def test_small_facets_counts_the_vanishing_ones():
    """A BCC solid split into two types (truncated octahedra: no degenerate vertex, so no facet
    of vanishing area); a threshold above every facet area counts them all, the heterotypic
    ones apart."""
    from hitgeom import data
    from hitgeom.geometry import tessellate

    points, box = data.bcc(3)
    types = (points[:, 2] > box[2] / 2).astype(int)
    assert NF.small_facets(points, types, box) == (0, 0)
    t = tessellate(points, box)
    het = types[t.facet_pairs[:, 0]] != types[t.facet_pairs[:, 1]]
    n, h = NF.small_facets(points, types, box, below=10.0)
    assert (n, h) == (len(t.facet_areas), int(het.sum())) and 0 < h < n

