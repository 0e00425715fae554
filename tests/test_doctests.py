"""The examples in the public docstrings run and give what they show."""

import doctest
import importlib

import pytest

MODULES = ["hitgeom.geometry.voronoi", "hitgeom.geometry.kinetic", "hitgeom.sim.energy", "hitgeom.sim.run",
           "hitgeom.sim.initial", "hitgeom.sim.io", "hitgeom.sim.minimize", "hitgeom.signatures_registry",
           "hitgeom.paper.toy.bcc_slides"]


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    mod = importlib.import_module(name)
    result = doctest.testmod(mod, optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0
    assert result.failed == 0
