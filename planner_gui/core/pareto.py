"""The Pareto front of cost against accuracy (Graham's Figure 6): the plans no other plan beats."""

from __future__ import annotations

import numpy as np


def non_dominated(cost: np.ndarray, sigma_z_m: np.ndarray) -> np.ndarray:
    """Which points are on the Pareto front of "lower cost and lower σz".

    A point is dominated when another costs no more and has no larger σz, and is strictly lower in
    one of the two.  Equal points do not dominate each other: all of them are on the front.

    Parameters
    ----------
    cost : array_like of float, shape (n,)
        The cost of each point (any unit, e.g. relative cost).
    sigma_z_m : array_like of float, shape (n,)
        The mean σz of each point (m).

    Returns
    -------
    ndarray of bool, shape (n,)
        True where the point is non-dominated.  A point with a non-finite cost or σz is never on the
        front and dominates nothing.
    """
    cost = np.asarray(cost, dtype=float)
    sigma = np.asarray(sigma_z_m, dtype=float)
    if cost.shape != sigma.shape or cost.ndim != 1:
        raise ValueError(f"cost and sigma_z_m must be 1-D and of one length, got {cost.shape} and {sigma.shape}")
    front = np.zeros(cost.shape, dtype=bool)
    finite = np.flatnonzero(np.isfinite(cost) & np.isfinite(sigma))
    order = finite[np.lexsort((sigma[finite], cost[finite]))]  # cheapest first, then most accurate
    best_cheaper = np.inf  # the lowest σz among the points strictly cheaper than the current cost
    start = 0
    while start < len(order):
        stop = start
        while stop < len(order) and cost[order[stop]] == cost[order[start]]:
            stop += 1
        group = order[start:stop]
        lowest = sigma[group[0]]
        # Of one cost, only the lowest σz survive, and only if no cheaper point is as accurate.
        if lowest < best_cheaper:
            front[group[sigma[group] == lowest]] = True
        best_cheaper = min(best_cheaper, lowest)
        start = stop
    return front


def pareto_front_order(cost: np.ndarray, sigma_z_m: np.ndarray) -> np.ndarray:
    """The indices of the non-dominated points, cheapest first (the order to draw the front's line).

    Parameters
    ----------
    cost, sigma_z_m : array_like of float, shape (n,)
        As in :func:`non_dominated`.

    Returns
    -------
    ndarray of int
        Indices into the inputs; among equal costs (equal points), in input order.
    """
    cost = np.asarray(cost, dtype=float)
    rows = np.flatnonzero(non_dominated(cost, sigma_z_m))
    return rows[np.argsort(cost[rows], kind="stable")]
