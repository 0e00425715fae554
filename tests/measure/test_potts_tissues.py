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


def test_fragments_are_absorbed_into_the_cell_around_them():
    from hitgeom.data.potts import absorb_fragments

    labels = np.ones((6, 6, 6), dtype=np.int64)
    labels[3:, :, :] = 2
    labels[1, 1, 1] = 3  # a one-voxel fragment inside cell 1
    labels[4, 4, 4:6] = 4  # a two-voxel fragment inside cell 2, at the border
    out = absorb_fragments(labels, 3)
    assert set(np.unique(out)) == {1, 2}
    assert out[1, 1, 1] == out[0, 0, 0] and out[4, 4, 5] == out[5, 5, 5]
    assert (out[:3] == out[0, 0, 0]).all() and (out[3:] == out[5, 5, 5]).all()


def test_each_label_takes_its_majority_type():
    labels, types, _ = potts_bilayer(24.0, J=6.0, cells=(4, 4, 4), side=6, steps=40, seed=1,
                                     max_activity=20.0, lambda_activity=40.0)
    vol = np.bincount(labels.ravel())[1:]
    assert vol.min() >= int(0.1 * 216)  # no fragment is a cell
    # the stack's A half (z in [6, 18)) is mostly A labels
    mid = labels[8:16]
    share_a = np.mean(types.loc[mid.ravel()].to_numpy() == "A")
    assert share_a > 0.9
