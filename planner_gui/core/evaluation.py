"""Evaluate one scenario: σz over its region, its summary, contributions and cost."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Protocol

import numpy as np

from .cost import RelativeCost, relative_cost
from .elevation_error import (
    SOURCES,
    ErrorBudget,
    parallel_pair_variances,
    right_angle_variances,
    total_variance,
)
from .geometry import (
    BEST_PAIR,
    RIGHT_ANGLE,
    StereoGeometry,
    evaluation_region,
    height_above_terrain,
    lines_per_measurement,
    pair_offsets,
    sample_points,
)
from .redundancy import combine_inverse_variance
from .standards import linear_error_of_region

DEFAULT_RESOLUTION = 256

VarianceFunction = Callable[[np.ndarray, "np.ndarray | None"], dict[str, np.ndarray]]


class ScenarioSpec(StereoGeometry, Protocol):
    """A scenario as the core reads it: geometry, error budget and requirement."""

    sigma_range_m: float
    sigma_across_m: float
    sigma_vertical_m: float
    sigma_ortho_deg: float
    required_sigma_z_m: float


def error_budget(spec: ScenarioSpec) -> ErrorBudget:
    """The scenario's 1σ errors, σψ converted to radians."""
    return ErrorBudget(
        spec.sigma_range_m,
        spec.sigma_across_m,
        spec.sigma_vertical_m,
        math.radians(spec.sigma_ortho_deg),
    )


@dataclass(frozen=True)
class Evaluation:
    """σz of one scenario over its evaluation region.

    Attributes
    ----------
    x_m : ndarray, shape (N,)
        Sample ground ranges across track (parallel: from line 1; right angle:
        from the nearest line of the set flown along y), cell centres, metres.
    y_m : ndarray, shape (N,) or None
        Right angle only: ground range from the nearest line of the other set.
    sigma_z_m : ndarray, shape (N,) or (N, N)
        σz at each sample, metres; rows follow ``y_m`` and columns ``x_m`` in
        2-D.  NaN where the point has no stereo geometry.
    """

    x_m: np.ndarray
    y_m: np.ndarray | None
    sigma_z_m: np.ndarray
    required_sigma_z_m: float
    mean_sigma_z_m: float
    min_sigma_z_m: float
    max_sigma_z_m: float
    share_within_requirement: float
    le90_m: float
    le95_m: float
    mean_contributions_m: dict[str, float]
    no_geometry_points: int
    relative_cost: RelativeCost
    variances_at: VarianceFunction = field(repr=False)

    @property
    def is_2d(self) -> bool:
        return self.y_m is not None

    def contribution_grids(self) -> dict[str, np.ndarray]:
        """σz each source alone gives at every sample (m), the shape of `sigma_z_m`."""
        y = None if self.y_m is None else self.y_m[:, None]
        variances = self.variances_at(self.x_m, y)
        return {s: np.sqrt(np.broadcast_to(variances[s], self.sigma_z_m.shape)) for s in SOURCES}

    def contributions_at(self, x_m: float, y_m: float | None = None) -> dict[str, float]:
        """σz each source alone gives at one ground position (m); ``total`` too."""
        y = None if y_m is None else np.array([y_m])
        variances = self.variances_at(np.array([x_m]), y)
        values = {s: float(np.sqrt(np.ravel(variances[s])[0])) for s in SOURCES}
        values["total"] = float(np.sqrt(sum(v * v for v in values.values())))
        return values


def evaluate(spec: ScenarioSpec, resolution: int = DEFAULT_RESOLUTION) -> Evaluation:
    """σz of a scenario on a grid of ``resolution`` samples per axis of its region.

    Parallel modes are evaluated across track (1-D), right angle on the 2-D
    region (Graham's Figure 8).  The summary statistics are plain means over the
    samples, i.e. uniform in ground area (Table 2's "average accuracy").
    """
    if resolution < 1:
        raise ValueError("resolution must be at least 1")
    if spec.mode == RIGHT_ANGLE:
        return _evaluate_right_angle(spec, resolution)
    return _evaluate_parallel(spec, resolution)


def parallel_variances(spec: ScenarioSpec, ground_range_m: np.ndarray) -> dict[str, np.ndarray]:
    """Per-source σz² at ground ranges from line 1, redundancy applied.

    Same side with n lines: the nearest line is paired with each farther one
    (spacings d … (n−1)d); "all" combines them by inverse variance,
    "best-pair" keeps the widest.  Other parallel modes have one pair.
    """
    budget = error_budget(spec)
    h1, h2 = height_above_terrain(spec)
    n = lines_per_measurement(spec)
    apart = [n - 1] if spec.reduction == BEST_PAIR else list(range(1, n))
    pairs = []
    for k in apart:
        g1, g2 = pair_offsets(spec, ground_range_m, k)
        pairs.append(parallel_pair_variances(g1, h1, g2, h2, budget))
    variances = combine_inverse_variance(pairs)
    variances["orthogonality"] = np.zeros_like(variances["range"])
    return variances


def _evaluate_parallel(spec: ScenarioSpec, resolution: int) -> Evaluation:
    x = sample_points(evaluation_region(spec), resolution)
    variances = parallel_variances(spec, x)
    sigma = np.sqrt(total_variance(variances))
    finite = np.isfinite(sigma)
    mean_contributions = {
        s: float(np.mean(np.sqrt(variances[s][finite]))) if finite.any() else math.nan
        for s in SOURCES
    }
    return _summarise(spec, x, None, sigma, mean_contributions,
                      lambda xs, _ys: parallel_variances(spec, xs))


def _evaluate_right_angle(spec: ScenarioSpec, resolution: int) -> Evaluation:
    budget = error_budget(spec)
    h = height_above_terrain(spec)[0]
    axis = sample_points(evaluation_region(spec), resolution)
    axis_sq = axis * axis
    scale = 1.0 / (4.0 * h * h)
    # Eq. 11 assembled from broadcast outer sums/products: a few passes over the grid.
    r_sq = np.add.outer(axis_sq, axis_sq)
    variance = r_sq * ((budget.sigma_range_m**2 + budget.sigma_across_m**2) * scale)
    variance += np.multiply.outer(axis_sq * (2.0 * budget.sigma_ortho_rad**2 * scale), axis_sq)
    variance += 2.0 * h * h * (budget.sigma_range_m**2 + budget.sigma_vertical_m**2) * scale
    sigma = np.sqrt(variance, out=variance)
    half_over_h = 0.5 / h
    mean_radius = float(np.mean(np.sqrt(r_sq)))
    r_sq += 2.0 * h * h
    mean_slant = float(np.mean(np.sqrt(r_sq, out=r_sq)))
    mean_axis = float(np.mean(axis))
    mean_contributions = {
        "range": budget.sigma_range_m * half_over_h * mean_slant,
        "across": budget.sigma_across_m * half_over_h * mean_radius,
        "vertical": budget.sigma_vertical_m / math.sqrt(2.0),
        "orthogonality": math.sqrt(2.0) * budget.sigma_ortho_rad * half_over_h * mean_axis**2,
    }
    return _summarise(spec, axis, axis.copy(), sigma, mean_contributions,
                      lambda xs, ys: right_angle_variances(xs, ys, h, budget))


def _summarise(
    spec: ScenarioSpec,
    x: np.ndarray,
    y: np.ndarray | None,
    sigma: np.ndarray,
    mean_contributions: dict[str, float],
    variances_at: VarianceFunction,
) -> Evaluation:
    finite_count = int(np.count_nonzero(np.isfinite(sigma))) if y is None else sigma.size
    no_geometry = sigma.size - finite_count
    if finite_count == 0:
        mean = low = high = math.nan
    elif no_geometry:
        mean, low, high = (float(f(sigma)) for f in (np.nanmean, np.nanmin, np.nanmax))
    else:
        mean, low, high = float(np.mean(sigma)), float(sigma.min()), float(sigma.max())
    share = float(np.count_nonzero(sigma <= spec.required_sigma_z_m)) / sigma.size
    return Evaluation(
        x_m=x,
        y_m=y,
        sigma_z_m=sigma,
        required_sigma_z_m=spec.required_sigma_z_m,
        mean_sigma_z_m=mean,
        min_sigma_z_m=low,
        max_sigma_z_m=high,
        share_within_requirement=share,
        le90_m=linear_error_of_region(sigma, 0.90),
        le95_m=linear_error_of_region(sigma, 0.95),
        mean_contributions_m=mean_contributions,
        no_geometry_points=no_geometry,
        relative_cost=relative_cost(spec),
        variances_at=variances_at,
    )
