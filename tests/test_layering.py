"""The import graph of hitgeom goes one way: geometry <- sim <- measure <- calibrate <- estimate
<- paper / cli / napari (measure, besides, never imports sim), and no package reaches into
another's private modules.

Every import statement of every module is read with ``ast`` (those inside functions too, and
those under ``if TYPE_CHECKING``), resolved to the hitgeom module it names, and checked against
the layer of the importing module: a module of layer k imports only modules of layers <= k.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import hitgeom

ROOT = Path(hitgeom.__file__).parent

#: layer of each top-level part of hitgeom; the shared helpers and the signature registry sit
#: below everything, the applications (paper, cli, napari) on top
LAYERS = {
    "_atomic": 0, "_json": 0, "_toml": 0, "_version": 0, "signatures_registry": 0,
    "geometry": 1, "data": 1, "render": 1,
    "sim": 2,
    "measure": 3,
    "calibrate": 4,
    "estimate": 5,
    "paper": 6, "cli": 6, "napari": 6, "__main__": 6,
    # a module may sit above its package (the longest prefix decides): the Potts tissues smooth
    # their boundaries with measure's filter, so nothing below measure may import them
    "data.potts": 3,
    # the paper's toy models are the paper's constructions on top of the model (sim) and the
    # geometry; see test_the_toy_models_build_on_the_model_alone
    "paper.toy": 6,
}
#: the package itself: its __init__ may import only the bottom layer (it must stay cheap)
PACKAGE_LAYER = 0


def _modules():
    for path in sorted(ROOT.rglob("*.py")):
        rel = path.relative_to(ROOT).with_suffix("")
        parts = list(rel.parts)
        is_pkg = parts[-1] == "__init__"
        if is_pkg:
            parts = parts[:-1]
        yield path, tuple(parts), is_pkg


def _is_module(parts) -> bool:
    p = ROOT.joinpath(*parts)
    return p.with_suffix(".py").exists() or (p / "__init__.py").exists()


def _imports(path: Path, parts: tuple, is_pkg: bool):
    """(line, imported hitgeom module as a tuple of parts, imported names) of every import."""
    tree = ast.parse(path.read_text(), filename=str(path))
    package = parts if is_pkg else parts[:-1]
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name == "hitgeom" or alias.name.startswith("hitgeom."):
                    yield node.lineno, tuple(alias.name.split(".")[1:]), ()
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - (node.level - 1)] if node.level > 1 else package
                if node.level - 1 > len(package):
                    raise AssertionError(f"{path}:{node.lineno}: relative import above the package")
                target = base + (tuple(node.module.split(".")) if node.module else ())
            elif node.module and (node.module == "hitgeom" or node.module.startswith("hitgeom.")):
                target = tuple(node.module.split(".")[1:])
            else:
                continue
            names = tuple(a.name for a in node.names)
            # ``from .. import data`` imports the module hitgeom.data
            subs = [target + (n,) for n in names if n != "*" and _is_module(target + (n,))]
            if subs:
                for s in subs:
                    yield node.lineno, s, ()
                rest = tuple(n for n in names if not _is_module(target + (n,)))
                if rest:
                    yield node.lineno, target, rest
            else:
                yield node.lineno, target, names


def _layer(parts: tuple) -> int:
    if not parts:
        return PACKAGE_LAYER
    for k in range(len(parts), 0, -1):
        key = ".".join(parts[:k])
        if key in LAYERS:
            return LAYERS[key]
    raise AssertionError(f"hitgeom.{parts[0]} has no layer: add it to LAYERS in {__file__}")


def _name(parts: tuple) -> str:
    return ".".join(("hitgeom",) + parts)


MODULES = list(_modules())


def test_every_module_is_seen_and_has_a_layer():
    assert len(MODULES) > 50
    for _, parts, _ in MODULES:
        _layer(parts)


def test_imports_go_down_the_layers():
    """geometry, data <- sim <- measure <- calibrate <- estimate <- paper / cli / napari; the
    registry of signatures and the shared helpers below all of them."""
    bad = []
    for path, parts, is_pkg in MODULES:
        mine = _layer(parts)
        for line, target, _ in _imports(path, parts, is_pkg):
            if target and _layer(target) > mine:
                bad.append(f"{path.relative_to(ROOT.parent)}:{line}: {_name(parts)} (layer {mine}) imports "
                           f"{_name(target)} (layer {_layer(target)})")
    assert not bad, "imports against the layering:\n" + "\n".join(bad)


def test_measure_depends_on_nothing_above_it_nor_on_the_simulator():
    """measure reads the Tessellation it is given and never imports sim (docs/architecture.md):
    measuring a stack does not pull in the simulator."""
    for path, parts, is_pkg in MODULES:
        if parts[:1] == ("measure",):
            for line, target, _ in _imports(path, parts, is_pkg):
                assert target[:1] != ("sim",), f"{path}:{line} imports {_name(target)}"
                assert _layer(target) <= LAYERS["measure"], f"{path}:{line} imports {_name(target)}"


def test_the_toy_models_build_on_the_model_alone():
    """hitgeom.paper.toy (the paper's constructions) uses the simulator's energy and minimisers,
    the geometry and the lattices, and nothing of the measuring / estimating stack above them."""
    allowed = {"geometry", "data", "sim"}
    for path, parts, is_pkg in MODULES:
        if parts[:2] == ("paper", "toy"):
            for line, target, _ in _imports(path, parts, is_pkg):
                ok = target[:2] == ("paper", "toy") or target[:1] in {(a,) for a in allowed} or \
                    _layer(target) == 0
                assert ok, f"{path}:{line} imports {_name(target)}"


def _private(parts: tuple, names: tuple) -> list[str]:
    """The private pieces of an import from another package: a module or a name with a leading
    underscore below the package (``geometry._rings``, ``sim.run._generators``)."""
    out = [p for p in parts[1:] if p.startswith("_") and not p.startswith("__")]
    out += [n for n in names if n.startswith("_") and not n.startswith("__")]
    return out


#: private imports across packages still waiting for a public name (empty when there are none)
ALLOWED_PRIVATE: set[tuple[str, str]] = set()


def test_no_package_imports_another_packages_private_names():
    """Across packages only public names: the shared helpers of the top level (``hitgeom._atomic``,
    ``_json``, ...) are private to hitgeom as a whole and may be used by every package."""
    bad = []
    for path, parts, is_pkg in MODULES:
        for line, target, names in _imports(path, parts, is_pkg):
            if not target or not parts or target[0] == parts[0]:
                continue
            for piece in _private(target, names):
                if (_name(parts), _name(target)) in ALLOWED_PRIVATE:
                    continue
                bad.append(f"{path.relative_to(ROOT.parent)}:{line}: {_name(parts)} imports {piece} "
                           f"from {_name(target)}")
    assert not bad, "private imports across packages:\n" + "\n".join(bad)


@pytest.mark.parametrize("src, target", [
    ("from ..estimate.model import SIGMA_FLOOR", ("estimate", "model")),
    ("from .. import data", ("data",)),
    ("import hitgeom.sim.run", ("sim", "run")),
])
def test_the_resolver_reads_relative_and_absolute_imports(tmp_path, src, target):
    f = tmp_path / "m.py"
    f.write_text(src + "\n")
    got = [t for _, t, _ in _imports(f, ("calibrate", "figure"), False)]
    assert got == [target]
