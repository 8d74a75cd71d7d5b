"""Elevation error σz of one stereo measurement (Graham 1975, Eq. 1-3 and Eq. 11).

All functions work on numpy arrays (any broadcastable shapes), lengths in metres,
and return *variances* per error source so that a caller can both add them (the
total σz²) and report each source's share.  Sources are named descriptively:
``range`` (σR), ``across`` (horizontal navigation across the line, the paper's σa
in the parallel section), ``vertical`` (altitude, the paper's σb there) and
``orthogonality`` (σψ, right angle only).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

SOURCES: tuple[str, ...] = ("range", "across", "vertical", "orthogonality")

# Below this convergence angle two rays give no usable stereo: σz there is over ~50× the
# range error and grows without bound (the region mean would depend on the sampling).
# No case of the paper comes near it (GEMS pairs converge at 4.9° or more).
MIN_CONVERGENCE_DEG = 1.0
_MIN_SIN_SQ = math.sin(math.radians(MIN_CONVERGENCE_DEG)) ** 2


@dataclass(frozen=True)
class ErrorBudget:
    """1σ error sizes of one scenario, metres (σψ in radians)."""

    sigma_range_m: float
    sigma_across_m: float
    sigma_vertical_m: float
    sigma_ortho_rad: float = 0.0

    def scaled(self, factor: float) -> "ErrorBudget":
        """Every σ multiplied by ``factor``."""
        return ErrorBudget(
            self.sigma_range_m * factor,
            self.sigma_across_m * factor,
            self.sigma_vertical_m * factor,
            self.sigma_ortho_rad * factor,
        )


def parallel_pair_variances(
    g1: np.ndarray,
    v1: np.ndarray | float,
    g2: np.ndarray,
    v2: np.ndarray | float,
    budget: ErrorBudget,
) -> dict[str, np.ndarray]:
    """Per-source σz² of one pair of parallel flight paths, any two altitudes.

    Implicit differentiation of the two circles of Graham's Eq. 1,
    ``Rᵢ² = (x − aᵢ)² + (z − bᵢ)²``, solved for dz with independent errors in
    R₁, R₂ (range), a₁, a₂ (across) and b₁, b₂ (vertical)::

        dz·(g1·v2 − g2·v1) = g2·R1·dR1 − g1·R2·dR2 − g1·g2·(da2 − da1)
                             − g2·v1·db1 + g1·v2·db2

    With v1 = v2 = h this is exactly Eq. 3 and its two companions.

    Parameters
    ----------
    g1, g2 : array
        Signed horizontal offset of the terrain point from each path, ``x − aᵢ``, m.
    v1, v2 : array or float
        Height of each path above the point, ``bᵢ − z``, m (positive).
    budget : ErrorBudget
        1σ range and navigation errors.

    Returns
    -------
    dict
        ``range``, ``across``, ``vertical`` σz² in m², broadcast shape of the
        inputs; NaN where the rays converge too weakly (see `no_stereo_geometry`).
    """
    g1 = np.asarray(g1, dtype=float)
    g2 = np.asarray(g2, dtype=float)
    if np.ndim(v1) == 0 and np.ndim(v2) == 0 and float(v1) == float(v2):
        return _equal_altitude_pair_variances(g1, float(v1), g2, budget)
    if v1 is v2:  # one array of heights for both paths (a DEM under lines at one altitude): Eq. 3 per point
        return _equal_altitude_pair_variances(g1, np.asarray(v1, dtype=float), g2, budget)
    g1_sq, g2_sq = g1 * g1, g2 * g2
    v1_sq, v2_sq = np.square(v1), np.square(v2)
    r1_sq, r2_sq = g1_sq + v1_sq, g2_sq + v2_sq
    denominator = np.square(g1 * v2 - g2 * v1)
    inverse = _inverse_where_convergent(denominator, r1_sq * r2_sq)
    return {
        "range": (g2_sq * r1_sq + g1_sq * r2_sq) * (budget.sigma_range_m**2 * inverse),
        "across": g1_sq * g2_sq * (2.0 * budget.sigma_across_m**2 * inverse),
        "vertical": (g2_sq * v1_sq + g1_sq * v2_sq) * (budget.sigma_vertical_m**2 * inverse),
    }


def _equal_altitude_pair_variances(
    g1: np.ndarray, h: float | np.ndarray, g2: np.ndarray, budget: ErrorBudget
) -> dict[str, np.ndarray]:
    """Eq. 3 and its companions, both paths at height h (S = |g1 − g2|)::

        σz² = (G1²R2² + G2²R1²)σR²/(h²S²) + 2G1²G2²σa²/(h²S²) + (G1² + G2²)σb²/S²
    """
    return equal_altitude_pairs(g1, h, [g2], budget)[0]


def equal_altitude_pairs(g1: np.ndarray, h: float | np.ndarray, partners: list[np.ndarray],
                         budget: ErrorBudget) -> list[dict[str, np.ndarray]]:
    """Per-source σz² (Eq. 3 and its companions, as `parallel_pair_variances` at v1 = v2 = h) of the
    pairs of one near path, offsets ``g1``, with each farther path in ``partners`` (offsets g2): the
    near path's terms are worked out once for all of them."""
    g1_sq = g1 * g1
    h_sq = h * h
    r1_sq = g1_sq + h_sq
    range_scale = budget.sigma_range_m**2 / h_sq
    across_scale = 2.0 * budget.sigma_across_m**2 / h_sq
    pairs = []
    for g2 in partners:
        g2_sq = g2 * g2
        r2_sq = g2_sq + h_sq
        # (g1·v2 − g2·v1)² = h²S², so 1/S² = h² / denominator.
        inverse_s_sq = h_sq * _inverse_where_convergent(h_sq * np.square(g1 - g2), r1_sq * r2_sq)
        pairs.append({
            "range": range_scale * (g1_sq * r2_sq + g2_sq * r1_sq) * inverse_s_sq,
            "across": g1_sq * g2_sq * (across_scale * inverse_s_sq),
            "vertical": (g1_sq + g2_sq) * (budget.sigma_vertical_m**2 * inverse_s_sq),
        })
    return pairs


def _inverse_where_convergent(denominator: np.ndarray, radii_sq_product: np.ndarray) -> np.ndarray:
    """``1 / denominator``, NaN where sin²(convergence) = denominator / (R1²R2²) is too small."""
    weak = denominator <= _MIN_SIN_SQ * radii_sq_product
    with np.errstate(divide="ignore", invalid="ignore"):
        inverse = 1.0 / denominator
    return np.where(weak, np.nan, inverse) if weak.any() else inverse


def convergence_angle_deg(g1, v1, g2, v2) -> np.ndarray:
    """Angle between the two rays to the point, degrees: asin(|g1·v2 − g2·v1| / (R1·R2))."""
    g1 = np.asarray(g1, dtype=float)
    g2 = np.asarray(g2, dtype=float)
    cross = np.abs(g1 * v2 - g2 * v1)
    radii = np.sqrt((g1 * g1 + np.square(v1)) * (g2 * g2 + np.square(v2)))
    return np.degrees(np.arcsin(np.minimum(cross / radii, 1.0)))


def no_stereo_geometry(g1, v1, g2, v2) -> np.ndarray:
    """True where the two rays converge at less than `MIN_CONVERGENCE_DEG`.

    There the elevation is ill-determined: such points are reported as having
    no stereo geometry and left out of the region's averages, never divided by.
    """
    return convergence_angle_deg(g1, v1, g2, v2) < MIN_CONVERGENCE_DEG


def right_angle_variances(
    x: np.ndarray, y: np.ndarray, h: float, budget: ErrorBudget
) -> dict[str, np.ndarray]:
    """Per-source σz² of the right-angle mode (Graham 1975, Eq. 11).

    ``σz = (1/2h)·√[(x² + y² + 2h²)σR² + 2x²y²σψ² + 2h²σ_vertical² + (x² + y²)σ_across²]``

    The paper's σa there is the vertical error and σb the across-track one; the
    names here say which is which.

    Parameters
    ----------
    x, y : array
        Ground range from the nearest line of each of the two crossing sets, m;
        broadcast against each other (a column and a row give the whole grid).
    h : float
        Height of both paths above the terrain, m.
    budget : ErrorBudget
        Includes σψ in radians.

    Returns
    -------
    dict
        ``range``, ``across``, ``vertical``, ``orthogonality`` σz² in m²
        (``vertical`` is a 0-d array: it does not depend on position).
    """
    x_sq = np.square(np.asarray(x, dtype=float))
    y_sq = np.square(np.asarray(y, dtype=float))
    scale = 1.0 / (4.0 * h * h)
    r_sq = x_sq + y_sq
    return {
        "range": (r_sq + 2.0 * h * h) * (budget.sigma_range_m**2 * scale),
        "across": r_sq * (budget.sigma_across_m**2 * scale),
        "vertical": np.asarray(2.0 * h * h * budget.sigma_vertical_m**2 * scale),
        "orthogonality": x_sq * y_sq * (2.0 * budget.sigma_ortho_rad**2 * scale),
    }


def total_variance(variances: dict[str, np.ndarray]) -> np.ndarray:
    """σz² as the sum of independent per-source variances."""
    arrays = list(variances.values())
    total = np.asarray(arrays[0], dtype=float)
    for count, part in enumerate(arrays[1:]):
        if count and total.shape == np.broadcast_shapes(total.shape, np.shape(part)):
            total += part  # the sum's own array since the first addition: no new one per source
        else:
            total = total + part
    return total
