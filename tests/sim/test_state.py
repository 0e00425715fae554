"""The public seams of the simulator: initial states, npz states, FIRE on any objective."""

import dataclasses

import numpy as np
import pytest

from hitgeom.sim import (SimParams, Simulation, State, VoronoiObjective, dynamics_generator, fire, initial_state,
                         load_state, minimize, save_state, step)


def test_initial_state_is_the_state_a_simulation_starts_from(tmp_path):
    p = SimParams(n=32, steps=3, log_every=1, trajectory_every=0, checkpoint_every=3, seed=4, kinetic=False)
    s = initial_state(p)
    sim = Simulation(p, tmp_path / "run", progress=False)
    for k in ("positions", "images", "polarity", "types", "box"):
        np.testing.assert_array_equal(getattr(s, k), getattr(sim.state, k))
    # and stepping it with the run's dynamics generator follows the run bit for bit
    rng = dynamics_generator(p.seed)
    for _ in range(3):
        s, _ = step(s, p, rng)
    np.testing.assert_array_equal(s.positions, sim.run().positions)


def test_initial_state_of_another_seed_differs_and_polarities_are_unit():
    p = SimParams(n=16, seed=0)
    a, b = initial_state(p), initial_state(p, seed=1)
    assert not np.array_equal(a.positions, b.positions)
    np.testing.assert_allclose(np.linalg.norm(a.polarity, axis=1), 1.0)
    assert a.step == 0 and a.images.dtype == np.int64


def test_the_old_rng_signature_warns_and_gives_the_configuration():
    with pytest.warns(DeprecationWarning, match="initial_configuration"):
        pts, types, box = initial_state(SimParams(n=16), np.random.default_rng(0))
    assert pts.shape == (16, 3) and types.shape == (16,) and box.shape == (3,)


def test_save_and_load_a_full_state_with_extras(tmp_path):
    s = dataclasses.replace(initial_state(SimParams(n=16)), step=7, time=0.07)
    f = save_state(tmp_path / "s.npz", s, note="text", reference=np.ones(3))
    back, extra = load_state(f, with_extra=True)
    for k in ("positions", "images", "polarity", "types", "box"):
        np.testing.assert_array_equal(getattr(back, k), getattr(s, k))
    assert (back.step, back.time) == (7, 0.07)
    assert str(extra["note"]) == "text" and extra["reference"].tolist() == [1.0, 1.0, 1.0]


def test_a_configuration_reads_back_at_rest(tmp_path):
    s = initial_state(SimParams(n=16))
    f = save_state(tmp_path / "c.npz", s, configuration_only=True, compressed=True)
    with np.load(f) as d:
        assert sorted(d.files) == ["box", "positions", "types"]
    back = load_state(f)
    np.testing.assert_array_equal(back.positions, s.positions)
    assert not back.images.any() and not back.polarity.any() and back.step == 0


def test_save_state_refuses_an_extra_that_would_replace_the_state(tmp_path):
    with pytest.raises(ValueError, match="other names"):
        save_state(tmp_path / "s.npz", initial_state(SimParams(n=16)), positions=np.zeros((16, 3)))


def test_load_state_names_what_a_file_lacks(tmp_path):
    np.savez(tmp_path / "x.npz", labels=np.zeros((2, 2, 2)))
    with pytest.raises(ValueError, match="no positions, types, box"):
        load_state(tmp_path / "x.npz")


def test_state_from_configuration():
    s = State.from_configuration([[0.1, 0.2, 0.3]], [1], [1.0, 1.0, 1.0], step=2)
    assert s.positions.shape == (1, 3) and s.images.shape == (1, 3) and s.step == 2


def test_fire_minimises_any_objective_and_keeps_the_shape():
    target = np.array([[1.0, -2.0], [0.5, 3.0]])

    def objective(x):
        d = x - target
        return float((d**2).sum()), -2.0 * d

    res = fire(objective, np.zeros((2, 2)), ftol=1e-10)
    assert res.converged and res.x.shape == (2, 2)
    np.testing.assert_allclose(res.x, target, atol=1e-10)
    short = fire(objective, np.zeros((2, 2)), ftol=1e-10, max_iter=3)
    assert not short.converged and short.n_iterations == 3 and "max_iter" in short.message


def test_fire_on_the_voronoi_objective_is_what_minimize_does():
    s = initial_state(SimParams(n=32, s0=5.5, sigma=0.5, seed=2))
    ref = minimize(s.positions, s.types, s.box, s0=5.5, sigma=0.5, ftol=1e-6, max_iter=300)
    obj = VoronoiObjective(s.types, s.box, s0=5.5, sigma=0.5)
    res = fire(obj, s.positions.ravel(), ftol=1e-6, max_iter=300)
    assert res.message == ref.message and obj.n_evaluations == ref.n_evaluations
    chosen = obj.last if np.abs(obj.last[2]).max() <= 1e-6 else obj.best
    assert chosen[0] == ref.energy
    np.testing.assert_array_equal(chosen[1], ref.points)
