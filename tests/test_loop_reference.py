"""The step loop gives bit-identical trajectories to the references recorded before it became a
package (tests/loop_reference.py holds the cases and how to re-record them)."""

import json

import numpy as np
import pytest

import loop_reference as ref

REFERENCE = json.loads(ref.DATA.read_text())


@pytest.mark.parametrize("name", sorted(ref.CASES))
def test_trajectory_is_bit_identical_to_the_reference(name):
    got = ref.digest(ref.CASES[name]())
    want = REFERENCE[name]
    assert len(got) == len(want)
    for i, (g, w) in enumerate(zip(got, want)):
        assert g["outcome"] == w["outcome"], (name, i)
        for key, h in w["hashes"].items():
            # sampled rows first: a mismatch there says where the arrays part
            for (k, row), (k2, row2) in zip(w["rows"][key], g["rows"][key]):
                assert k == k2 and np.array_equal(np.array(row, float), np.array(row2, float),
                                                  equal_nan=True), (name, i, key, k)
            assert g["hashes"][key] == h, (name, i, key)
