"""Block-structure specs: parsing, sizes, structure membership, errors naming the token."""

from __future__ import annotations

import numpy as np
import pytest

from maglev_control.robust import Block, BlockStructure, BlockStructureError


def test_spec_parses_kinds_sizes_and_order():
    s = BlockStructure.from_spec("r2 c1 f2x3")
    assert [b.kind for b in s.blocks] == ["real", "complex", "full"]
    assert (s.n_w, s.n_z) == (2 + 1 + 2, 2 + 1 + 3)
    assert s.spec == "r2 c1 f2x3"
    assert s.w_slices[2] == slice(3, 5) and s.z_slices[2] == slice(3, 6)


def test_square_full_shorthand_and_complexified():
    s = BlockStructure.from_spec(["r1", "f2"])
    assert s.blocks[1] == Block("full", 2, 2)
    assert s.complexified().spec == "c1 f2x2"
    assert s.has_real and not s.complexified().has_real


@pytest.mark.parametrize("spec, token", [("r1 x2", "x2"), ("c0", "c0"), ("f2x", "f2x"), ("", "spec")])
def test_bad_spec_names_the_token(spec, token):
    with pytest.raises(BlockStructureError, match=token):
        BlockStructure.from_spec(spec)


def test_check_matrix_rejects_wrong_shape_and_non_finite():
    s = BlockStructure.from_spec("c1 c1")
    with pytest.raises(BlockStructureError, match=r"M: has shape \(3, 3\)"):
        s.check_matrix(np.eye(3))
    with pytest.raises(BlockStructureError, match="non-finite"):
        s.check_matrix(np.array([[np.nan, 0], [0, 1]]))


def test_contains_distinguishes_structure(rng):
    s = BlockStructure.from_spec("r1 c2 f1x2")
    d = s.random_delta(rng)
    assert s.contains(d)
    bad = d.copy()
    bad[0, 0] = 1j  # a real block with an imaginary value
    assert not s.contains(bad)
    off = d.copy()
    off[0, 3] = 0.5  # an entry outside the block diagonal
    assert not s.contains(off)
