"""Contour lines of a sampled field (marching squares), for the requirement line over a σz map."""

from __future__ import annotations

import numpy as np


def contour_segments(
    field_values: np.ndarray, level: float, x: np.ndarray, y: np.ndarray, where: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Marching squares: the segments where ``field_values`` crosses ``level``.

    Parameters
    ----------
    field_values : ndarray, shape (len(y), len(x))
        Samples on the grid ``x`` (columns) by ``y`` (rows); NaN counts as above.
    level : float
        The value of the contour.
    x, y : ndarray, shape (len(x),) and (len(y),)
        The grid's coordinates, increasing.
    where : bool ndarray, optional
        The samples the line may pass between (the field's shape): a cell with a corner outside them gets
        no segment, so the line ends at their edge instead of outlining it (σz's requirement line stops at
        the masked ground and the block's edge).

    Returns
    -------
    x, y : ndarray
        Segment end points in the units of ``x`` and ``y``, each segment followed
        by a NaN (draw with ``connect="finite"``); empty when the field does not cross ``level``.
        On an edge between two finite samples the crossing is interpolated linearly; on an edge
        with a NaN or infinite end it is the edge's midpoint, so that the two cells sharing the
        edge agree and the line stays closed.  Saddle cells are split one fixed way.
    """
    f = np.asarray(field_values, dtype=float) - level
    f = np.where(np.isnan(f), np.inf, f)
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    above = (f > 0).view(np.int8)
    corners = above[:-1, :-1] + above[:-1, 1:] + above[1:, :-1] + above[1:, 1:]
    crossed = (corners > 0) & (corners < 4)  # only the cells the line crosses
    if where is not None:
        w = np.asarray(where, dtype=bool)
        crossed &= w[:-1, :-1] & w[:-1, 1:] & w[1:, :-1] & w[1:, 1:]
    rows, cols = np.nonzero(crossed)
    if rows.size == 0:
        return np.zeros(0), np.zeros(0)
    # Corners of each crossed cell, counter-clockwise from (row, col); edges bottom, right, top, left.
    corner_rc = [(rows, cols), (rows, cols + 1), (rows + 1, cols + 1), (rows + 1, cols)]
    values = np.stack([f[r, c] for r, c in corner_rc], axis=-1)
    xs = np.stack([x[c] for _, c in corner_rc], axis=-1)
    ys = np.stack([y[r] for r, _ in corner_rc], axis=-1)
    ahead = [1, 2, 3, 0]
    v0, v1 = values, values[:, ahead]
    cross = (v0 > 0) != (v1 > 0)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        t = np.clip(v0 / (v0 - v1), 0.0, 1.0)
    t = np.where(np.isfinite(v0) & np.isfinite(v1), np.nan_to_num(t), 0.5)
    px = xs + t * (xs[:, ahead] - xs)
    py = ys + t * (ys[:, ahead] - ys)
    order = np.argsort(~cross, axis=-1, kind="stable")  # crossed edges first
    px = np.take_along_axis(px, order, -1)
    py = np.take_along_axis(py, order, -1)
    saddles = cross.sum(axis=-1) == 4
    seg_x = np.concatenate([px[:, :2], px[saddles, 2:]])
    seg_y = np.concatenate([py[:, :2], py[saddles, 2:]])
    gap = np.full((len(seg_x), 1), np.nan)
    return np.hstack([seg_x, gap]).ravel(), np.hstack([seg_y, gap]).ravel()
