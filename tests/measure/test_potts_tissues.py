"""The cellular Potts bilayers of hitgeom.data.potts (the glazier engine, an optional extra)."""

import numpy as np
import pytest

from hitgeom.data.potts import potts_bilayer, potts_description

pytest.importorskip("glazier")


def test_the_bilayer_starts_as_two_slabs_of_cubes_with_both_interfaces_inside_the_stack():
    labels, types, spacing = potts_bilayer(0.0, cells=(4, 4, 4), side=6, steps=0)
    assert labels.shape == (24, 24, 24) and spacing == (0.7, 0.7, 0.7)
    assert set(np.unique(labels)) == set(range(1, 65)) == set(types.index)
    assert np.all(np.bincount(labels.ravel())[1:] == 216)
    # A fills the lower half of the periodic box, rolled up by a quarter: z in [6, 18)
    z_type = np.array([types.loc[np.unique(labels[z])].unique().tolist() for z in range(24)], dtype=object)
    assert all(t == ["A"] for t in z_type[6:18]) and all(t == ["B"] for t in np.r_[z_type[:6], z_type[18:]])


def test_a_run_keeps_the_tissue_confluent_and_labels_each_piece_as_a_cell():
    """After a run, cells that cross a face of the periodic box show as pieces on opposite faces
    of the stack: each piece is its own label, of its cell's type, as in a field of view."""
    from scipy import ndimage as ndi

    labels, types, _ = potts_bilayer(12.0, J=6.0, cells=(4, 4, 4), side=6, steps=30, seed=3)
    vol = np.bincount(labels.ravel())
    assert vol[0] == 0 and labels.min() >= 1  # confluent: no medium
    assert set(types.index) == set(np.unique(labels))
    big = np.sort(vol[1:])[::-1][:64]
    assert np.all(np.abs(big - 216) < 40)  # the 64 cells, whole or in their largest piece, near target
    for lab in np.unique(labels)[:20]:  # every label is one connected piece
        assert ndi.label(labels == lab)[1] == 1


def test_the_description_states_differential_adhesion():
    d = potts_description(2.0, J=4.0)
    assert (d["width"], d["height"], d["depth"]) == (80, 80, 80)
    c = np.array(d["contact"]).reshape(3, 3)
    assert c[1, 1] == c[2, 2] == 4.0 and c[1, 2] == c[2, 1] == 6.0
    assert c[0, 1] > c[1, 2]  # the medium (absent) costs more than any cell contact
    with pytest.raises(ValueError, match="negative"):
        potts_description(-5.0, J=4.0)
    with pytest.raises(ValueError, match="even number"):
        potts_description(1.0, cells=(4, 4, 5))
