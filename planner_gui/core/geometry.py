"""Viewing geometry: which ground each scenario's stereo combination covers.

Ground ranges are horizontal distances from a line's ground track, in metres.
The *evaluation region* is the ground the combination being assessed actually
covers; averages over it are plain means, uniform in ground area.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

PARALLEL = "parallel"
RIGHT_ANGLE = "right-angle"
SAME_SIDE = "same-side"
OPPOSITE_SIDE = "opposite-side"
ALL_PAIRS = "all"
BEST_PAIR = "best-pair"

MODES = (PARALLEL, RIGHT_ANGLE)
LOOKS = (SAME_SIDE, OPPOSITE_SIDE)
REDUCTIONS = (ALL_PAIRS, BEST_PAIR)


class StereoGeometry(Protocol):
    """What the core reads from a scenario (the project's `Scenario` is one)."""

    mode: str
    look: str
    altitude_m: float
    altitude2_m: float | None
    terrain_m: float
    near_range_m: float
    swath_m: float
    spacing_m: float
    coverage: int
    reduction: str


@dataclass(frozen=True)
class Interval:
    """A closed interval of ground range, metres."""

    start_m: float
    stop_m: float

    @property
    def width_m(self) -> float:
        return self.stop_m - self.start_m

    @property
    def is_empty(self) -> bool:
        return not self.stop_m > self.start_m


def height_above_terrain(geometry: StereoGeometry) -> tuple[float, float]:
    """Heights h1, h2 of the nearer and the farther path above the terrain, metres.

    The farther path (line 2 of an opposite-side pair) flies at ``altitude2_m``
    when one is given (Graham's alternate mode), else at ``altitude_m``.
    """
    h1 = geometry.altitude_m - geometry.terrain_m
    second = geometry.altitude_m if geometry.altitude2_m is None else geometry.altitude2_m
    return h1, second - geometry.terrain_m


def is_two_altitude(geometry: StereoGeometry) -> bool:
    """True for the paper's alternate mode (the two paths at different altitudes)."""
    return (
        geometry.mode == PARALLEL
        and geometry.altitude2_m is not None
        and geometry.altitude2_m != geometry.altitude_m
    )


def lines_per_measurement(geometry: StereoGeometry) -> int:
    """Flight lines combined at one point: n for same-side parallel, else 2."""
    if geometry.mode == PARALLEL and geometry.look == SAME_SIDE:
        return geometry.coverage
    return 2


def evaluation_region(geometry: StereoGeometry) -> Interval:
    """Ground-range interval of the region, measured from line 1 (parallel) or
    from the nearest line of either set (right angle, the same on both axes).

    - same side, n lines every d: ``[near, near + W − (n−1)·d]`` (for n = 2,
      d = 15 km this is the overlap of Graham's Figure 4, 9 km < G2 < 31 km);
    - opposite side, two facing lines d apart:
      ``[max(near, d − near − W), min(near + W, d − near)]``;
    - right angle, lines every d in both directions: ``[near, near + d]``.
    """
    near, swath, spacing = geometry.near_range_m, geometry.swath_m, geometry.spacing_m
    if geometry.mode == RIGHT_ANGLE:
        return Interval(near, near + spacing)
    if geometry.look == OPPOSITE_SIDE:
        return Interval(max(near, spacing - near - swath), min(near + swath, spacing - near))
    n = lines_per_measurement(geometry)
    return Interval(near, near + swath - (n - 1) * spacing)


def sample_points(region: Interval, count: int) -> np.ndarray:
    """``count`` cell-centre ground ranges across ``region`` (midpoint rule), metres."""
    step = region.width_m / count
    return region.start_m + step * (np.arange(count, dtype=float) + 0.5)


def pair_offsets(
    geometry: StereoGeometry, ground_range_m: np.ndarray, lines_apart: int = 1
) -> tuple[np.ndarray, np.ndarray]:
    """Signed offsets g1, g2 of each point from the two paths of one pair, metres.

    ``ground_range_m`` is measured from line 1.  Same side: line 2 is
    ``lines_apart·d`` farther on the same side; opposite side: it is d away on
    the other side of the point, so ``g2 = G1 − d``.
    """
    g1 = np.asarray(ground_range_m, dtype=float)
    separation = lines_apart * geometry.spacing_m
    if geometry.look == OPPOSITE_SIDE:
        return g1, g1 - separation
    return g1, g1 + separation
