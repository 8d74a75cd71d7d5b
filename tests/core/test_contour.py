"""The marching-squares contour tracer (core, no Qt)."""

from __future__ import annotations

import math
from collections import Counter

import numpy as np
import pytest

from planner_gui.core.contour import contour_segments


def segments(xs: np.ndarray, ys: np.ndarray) -> list[tuple[tuple[float, float], tuple[float, float]]]:
    """The (start, end) points of each segment: the tracer gives x0, x1, NaN per segment."""
    assert len(xs) == len(ys) and len(xs) % 3 == 0
    assert np.all(np.isnan(xs[2::3])) and np.all(np.isnan(ys[2::3]))
    return [((xs[i], ys[i]), (xs[i + 1], ys[i + 1])) for i in range(0, len(xs), 3)]


def assert_closed(found) -> None:
    """Every end point is shared by exactly two segments: the line has no gaps and no loose ends."""
    ends = Counter((round(px, 9), round(py, 9)) for segment in found for px, py in segment)
    assert set(ends.values()) == {2}


# (100 r)² is no sum of two squares' worth of whole numbers here: no sample lies exactly on the circle,
# where a line through a grid point would be shared by more than two cells.
@pytest.mark.parametrize("radius", [0.37, 1.03, 1.34, 1.77])
def test_the_contour_of_a_radial_field_is_the_circle(radius):
    step = 0.1
    axis = np.linspace(-2.0, 2.0, 41)
    field = np.hypot(axis[None, :], axis[:, None])
    found = segments(*contour_segments(field, radius, axis, axis))
    points = np.array([p for segment in found for p in segment])
    distance = np.hypot(points[:, 0], points[:, 1])
    # Each point is where the linear interpolant along a grid edge equals r. |p| is convex along the
    # edge, so it lies below its interpolant: |p| <= r. And r - |p| is at most the interpolation error
    # h²/8 · max |d²|p|/ds²|, with d²|p|/ds² <= 1/|p| and |p| >= r - √2 h on a cell the circle crosses.
    bound = step**2 / (8.0 * (radius - math.sqrt(2.0) * step))
    assert np.all(distance <= radius + 1e-12)
    assert np.all(radius - distance <= bound + 1e-12)
    # All the way round: consecutive points are at most a cell's diagonal apart.
    angles = np.sort(np.arctan2(points[:, 1], points[:, 0]))
    gaps = np.diff(np.concatenate([angles, angles[:1] + 2 * math.pi]))
    assert gaps.max() <= math.sqrt(2.0) * step / (radius - bound)
    assert_closed(found)


@pytest.mark.parametrize("level", [-1.0, 3.0])
def test_a_field_that_does_not_cross_the_level_gives_nothing(level):
    axis = np.linspace(0.0, 1.0, 11)
    field = np.add.outer(axis, axis)  # 0 to 2
    xs, ys = contour_segments(field, level, axis, axis)
    assert xs.size == 0 and ys.size == 0


def test_nan_counts_as_above():
    axis = np.linspace(0.0, 1.0, 11)
    below = np.zeros((11, 11))
    assert contour_segments(np.full((11, 11), np.nan), 0.5, axis, axis)[0].size == 0  # all "above"
    assert contour_segments(below, 0.5, axis, axis)[0].size == 0
    field = below.copy()
    field[4, 6] = np.nan  # at x = 0.6, y = 0.4: the line goes round it, as round a sample above
    found = segments(*contour_segments(field, 0.5, axis, axis))
    # Four cells share the NaN sample, each crossed on its two edges that meet there; with no value to
    # interpolate, the crossing is each edge's midpoint: a diamond half a step round the sample.
    expected = {(0.55, 0.4), (0.65, 0.4), (0.6, 0.35), (0.6, 0.45)}
    assert len(found) == 4
    assert {(round(px, 9), round(py, 9)) for segment in found for px, py in segment} == expected
    assert_closed(found)


def test_a_nan_region_beside_a_crossing_keeps_the_line_closed():
    axis = np.linspace(-2.0, 2.0, 41)
    field = np.hypot(axis[None, :], axis[:, None])
    field[18:23, 28:33] = np.nan  # a hole straddling the circle r = 1.03 (x 0.8 to 1.2, y -0.2 to 0.2)
    found = segments(*contour_segments(field, 1.03, axis, axis))
    points = np.array([p for segment in found for p in segment])
    # The hole counts as above, like the outside: the line goes round its inner side, crossing the
    # row y = 0 half-way between the last sample below (x = 0.7) and the first NaN (x = 0.8).
    on_axis = points[np.abs(points[:, 1]) < 1e-9]
    assert on_axis[:, 0].max() == pytest.approx(0.75, abs=1e-12)
    assert not np.any((points[:, 0] > 0.8 + 1e-9) & (np.abs(points[:, 1]) < 0.2 - 1e-9))
    assert_closed(found)


def test_where_keeps_the_line_off_the_cells_left_out():
    # σz = distance from the origin; the requirement line is the circle r = 5.  The cells of the left half
    # are left out (masked ground): only the right half-circle is drawn, and no line runs along the mask's
    # edge, which `NaN counts as above` alone would draw.
    x = np.linspace(-10.0, 10.0, 81)
    y = np.linspace(-10.0, 10.0, 81)
    r = np.hypot(*np.meshgrid(x, y))
    kept = np.meshgrid(x, y)[0] >= 0.0
    sx, sy = contour_segments(np.where(kept, r, np.nan), 5.0, x, y, where=kept)
    points = np.isfinite(sx)
    assert points.any()
    assert np.allclose(np.hypot(sx[points], sy[points]), 5.0, atol=0.02)
    assert (sx[points] >= 0.0).all()
    outlined, _ = contour_segments(np.where(kept, r, np.nan), 5.0, x, y)
    assert np.nanmax(np.abs(np.hypot(outlined, _) - 5.0)) > 1.0  # without it the mask's edge is drawn too
