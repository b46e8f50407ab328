import itertools

import pytest

from cpg_mujoco.gait_state import FLIGHT, global_state, indicator

# eq. 3: (right_on, left_on, right heel ahead) -> g index (0..5 = s_g1..s_g6)
TRUTH = {
    (1, 1, 1): 0,  # g1 double support, right in front
    (1, 0, 1): 1,  # g2 right single support, right in front
    (1, 0, 0): 2,  # g3 right single support, left in front
    (1, 1, 0): 3,  # g4 double support, left in front
    (0, 1, 0): 4,  # g5 left single support, left in front
    (0, 1, 1): 5,  # g6 left single support, right in front
    (0, 0, 0): FLIGHT,
    (0, 0, 1): FLIGHT,
}


@pytest.mark.parametrize("ron,lon,r", list(itertools.product((0, 1), repeat=3)))
def test_truth_table(ron, lon, r):
    assert global_state(ron, lon, r) == TRUTH[(ron, lon, r)]


def test_product_form_of_eq3():
    # the states are the printed products (with s_g5, s_g6 using s_roff) and exactly one holds
    for ron, lon, r in itertools.product((0, 1), repeat=3):
        roff, loff, l_ = 1 - ron, 1 - lon, 1 - r
        products = [ron * lon * r, ron * loff * r, ron * loff * l_, lon * ron * l_,
                    lon * roff * l_, lon * roff * r]
        g = global_state(ron, lon, r)
        assert products == [int(k == g) for k in range(6)]


def test_indicator():
    assert indicator(1e-9) == 1 and indicator(0.0) == 0 and indicator(-1.0) == 0
