"""Validated parameters, from TOML and back."""

import pytest

from hitgeom.sim import SimParams


def test_defaults_are_the_papers():
    p = SimParams()
    assert (p.kv, p.v0, p.Dr, p.dt) == (1.0, 0.1, 1.0, 0.01)


@pytest.mark.parametrize("kw,match", [
    ({"n": 1}, "at least 2"), ({"dt": 0.0}, "dt"), ({"dt": 1.0}, "dt"), ({"sigma": -1.0}, "sigma"),
    ({"s0": 12.0}, "shape index"), ({"initial": "foam"}, "initial"), ({"types": "x"}, "types"),
    ({"n": 10.5}, "integer"), ({"v0": float("nan")}, "finite"), ({"checkpoint_every": 0}, "checkpoint_every"),
    ({"interactions": "yes"}, "true or false"),
])
def test_bad_values_refused(kw, match):
    with pytest.raises(ValueError, match=match):
        SimParams(**kw)


def test_toml_round_trip(tmp_path):
    p = SimParams(n=64, s0=5.3, sigma=2.0, seed=7, initial="random", interactions=False)
    f = tmp_path / "c.toml"
    f.write_text(p.to_toml())
    assert SimParams.from_toml(f) == p


def test_unknown_key_names_the_known_ones(tmp_path):
    f = tmp_path / "c.toml"
    f.write_text("[simulation]\nn = 64\nsigmma = 1.0\n")
    with pytest.raises(ValueError, match="unknown parameter.*sigmma.*known:"):
        SimParams.from_toml(f)


def test_bad_toml(tmp_path):
    f = tmp_path / "c.toml"
    f.write_text("[simulation\nn = 64\n")
    with pytest.raises(ValueError, match="not valid TOML"):
        SimParams.from_toml(f)
    with pytest.raises(FileNotFoundError, match="no such config"):
        SimParams.from_toml(tmp_path / "missing.toml")
