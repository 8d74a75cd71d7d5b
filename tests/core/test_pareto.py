"""The Pareto front of cost against σz (core, no Qt), against a brute-force dominance check."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planner_gui.core.pareto import non_dominated, pareto_front_order


def brute_force_front(cost: list[float], sigma: list[float]) -> list[bool]:
    """O(n²): a finite point is on the front unless some other finite point is no worse in both and
    strictly better in one; a point with a NaN or infinite value is never on it and beats nothing."""
    finite = [math.isfinite(c) and math.isfinite(s) for c, s in zip(cost, sigma)]

    def dominates(j: int, i: int) -> bool:
        return (finite[j] and cost[j] <= cost[i] and sigma[j] <= sigma[i]
                and (cost[j] < cost[i] or sigma[j] < sigma[i]))

    return [finite[i] and not any(dominates(j, i) for j in range(len(cost)) if j != i)
            for i in range(len(cost))]


# A few values only, so that equal costs, equal σz and equal points are common.
VALUES = st.sampled_from([0.5, 1.0, 1.0, 1.5, 2.0, 3.0, math.nan, math.inf])


@settings(max_examples=400, deadline=None)
@given(st.lists(st.tuples(VALUES, VALUES), max_size=25))
def test_the_front_is_what_brute_force_finds(points):
    cost = [c for c, _ in points]
    sigma = [s for _, s in points]
    assert non_dominated(np.array(cost), np.array(sigma)).tolist() == brute_force_front(cost, sigma)
    order = pareto_front_order(np.array(cost), np.array(sigma))
    assert sorted(order.tolist()) == [i for i, on in enumerate(brute_force_front(cost, sigma)) if on]
    assert all(cost[a] <= cost[b] for a, b in zip(order[:-1], order[1:]))


def test_ties():
    cost = np.array([1.0, 1.0, 1.0, 2.0, 2.0, 0.5])
    sigma = np.array([80.0, 80.0, 90.0, 70.0, 80.0, 120.0])
    # Equal points (rows 0, 1) do not dominate each other; row 2 costs the same but is worse; row 4 is as
    # accurate as row 0 and dearer; row 3 is dearer but better; row 5 is the cheapest.
    assert non_dominated(cost, sigma).tolist() == [True, True, False, True, False, True]
    assert pareto_front_order(cost, sigma).tolist() == [5, 0, 1, 3]


def test_nan_and_infinity_are_never_on_the_front_and_dominate_nothing():
    cost = np.array([math.nan, 1.0, 0.5, 2.0])
    sigma = np.array([10.0, 100.0, math.inf, 50.0])
    assert non_dominated(cost, sigma).tolist() == [False, True, False, True]
    assert non_dominated(np.array([]), np.array([])).tolist() == []


def test_arrays_of_different_lengths_are_refused():
    with pytest.raises(ValueError, match="one length"):
        non_dominated(np.array([1.0, 2.0]), np.array([1.0]))
