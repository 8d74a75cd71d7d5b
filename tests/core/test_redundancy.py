"""Combining redundant pairs by inverse variance (planner_gui.core.redundancy), scalars and arrays."""

from __future__ import annotations

import math

import numpy as np
import pytest

from planner_gui.core.redundancy import combine_inverse_variance

NAN_PAIR = {"range": math.nan, "across": math.nan, "vertical": math.nan, "orthogonality": math.nan}


def pair(range_m2: float, across_m2: float) -> dict[str, float]:
    return {"range": range_m2, "across": across_m2, "vertical": 0.0, "orthogonality": 0.0}


def test_a_pair_with_no_geometry_carries_no_weight_for_scalars():
    # Once a TypeError: a 0-d value cannot be assigned through a mask.
    combined = combine_inverse_variance([pair(3.0, 1.0), dict(NAN_PAIR)])
    assert {k: float(v) for k, v in combined.items()} == pair(3.0, 1.0)


def test_two_scalar_pairs_by_hand():
    # σ1² = 4 (3 + 1), σ2² = 12 (8 + 4): weights 1/4 and 1/12 over 1/3, i.e. 3/4 and 1/4.
    # range: (3/4)²·3 + (1/4)²·8 = 27/16 + 8/16 = 35/16; across: (3/4)²·1 + (1/4)²·4 = 13/16.
    # Together 48/16 = 3 = 1 / (1/4 + 1/12), the paper's combined variance.
    combined = combine_inverse_variance([pair(3.0, 1.0), pair(8.0, 4.0), dict(NAN_PAIR)])
    assert float(combined["range"]) == pytest.approx(35 / 16, rel=1e-12)
    assert float(combined["across"]) == pytest.approx(13 / 16, rel=1e-12)
    assert float(combined["vertical"]) == 0.0


def test_no_pair_with_geometry_stays_nan_for_scalars():
    combined = combine_inverse_variance([dict(NAN_PAIR), dict(NAN_PAIR)])
    assert all(math.isnan(float(v)) for v in combined.values())


def test_arrays_give_what_each_point_gives_alone():
    first = {"range": np.array([[3.0, math.nan], [2.0, math.nan]]), "across": np.array([[1.0, math.nan], [2.0, math.nan]]),
             "vertical": np.zeros((2, 2)), "orthogonality": 0.0}
    second = {"range": np.array([[8.0, 5.0], [math.nan, math.nan]]), "across": np.array([[4.0, 1.0], [math.nan, math.nan]]),
              "vertical": np.zeros((2, 2)), "orthogonality": 0.0}
    combined = combine_inverse_variance([first, second])
    for index in np.ndindex(2, 2):
        alone = combine_inverse_variance([{k: np.asarray(v)[index] if np.ndim(v) else v for k, v in p.items()}
                                          for p in (first, second)])
        for source in combined:
            np.testing.assert_equal(np.broadcast_to(combined[source], (2, 2))[index], float(alone[source]))
    assert float(combined["range"][0, 0]) == pytest.approx(35 / 16)
    assert float(combined["range"][0, 1]) == 5.0 and float(combined["range"][1, 0]) == 2.0
    assert math.isnan(combined["range"][1, 1])
