"""Accuracy standards: requirement conversions and linear errors (LE90, LE95).

σz is a 1σ (standard deviation) elevation error; with no bias RMSEz = σz.
"""

from __future__ import annotations

import numpy as np

# Two-sided quantiles of the standard normal distribution.
Z90 = 1.6448536269514722
Z95 = 1.959963984540054


def sigma_from_contour_interval(contour_interval_m: float) -> float:
    """1σ needed for a contour interval under the US National Map Accuracy Standard.

    NMAS: 90 % of tested points within half the contour interval, so
    ``σz = CI / (2 × 1.6449)``.
    """
    return contour_interval_m / (2.0 * Z90)


def sigma_from_rmse(rmse_m: float) -> float:
    """1σ from an RMSEz (equal when the errors have no bias)."""
    return float(rmse_m)


def sigma_from_le90(le90_m: float) -> float:
    """1σ from a 90 % linear error, ``LE90 = 1.6449 σz``."""
    return le90_m / Z90


def sigma_from_le95(le95_m: float) -> float:
    """1σ from a 95 % linear error, ``LE95 = 1.96 σz``."""
    return le95_m / Z95


def sigma_from_requirement(kind: str, value_m: float) -> float:
    """1σ from a requirement stated as ``sigma``, ``rmse``, ``le90``, ``le95`` or
    ``contour-interval`` (NMAS)."""
    converters = {
        "sigma": float,
        "rmse": sigma_from_rmse,
        "le90": sigma_from_le90,
        "le95": sigma_from_le95,
        "contour-interval": sigma_from_contour_interval,
    }
    return converters[kind](value_m)


REQUIREMENT_KINDS = ("sigma", "rmse", "le90", "le95", "contour-interval")


def erf(values: np.ndarray) -> np.ndarray:
    """Error function, |error| < 1.5e-7 (Abramowitz & Stegun 7.1.26); numpy has none."""
    values = np.asarray(values, dtype=float)
    sign = np.sign(values)
    a = np.abs(values)
    t = 1.0 / (1.0 + 0.3275911 * a)
    poly = t * (0.254829592 + t * (-0.284496736 + t * (1.421413741 + t * (-1.453152027 + t * 1.061405429))))
    return sign * (1.0 - poly * np.exp(-a * a))


def linear_error_of_region(sigma_z_m: np.ndarray, probability: float) -> float:
    """Radius that contains ``probability`` of all vertical errors over a region.

    σz varies over the region, so the error of a random point is a mixture of
    normals; this solves ``mean(erf(e / (σ√2))) = p`` for e by bisection.  With
    a constant σ it is ``Z·σ`` (LE90 = 1.6449 σ).  NaN points are left out.

    Parameters
    ----------
    sigma_z_m : array
        σz at the region's sample points, any shape, metres.
    probability : float
        Fraction in (0, 1), e.g. 0.9 for LE90.
    """
    sigma = np.asarray(sigma_z_m, dtype=float).ravel()
    sigma = sigma[np.isfinite(sigma)]
    if sigma.size == 0:
        return float("nan")
    # A strided subsample is enough for a smooth field and keeps edits fast.
    stride = max(1, sigma.size // 16384)
    sigma = sigma[::stride]
    lo_sigma, hi_sigma = float(sigma.min()), float(sigma.max())
    if hi_sigma == 0.0:
        return 0.0
    if lo_sigma == 0.0:
        sigma = np.where(sigma == 0.0, np.finfo(float).tiny, sigma)
    target_z = float(np.sqrt(2.0) * _inverse_erf_scalar(probability))
    lo, hi = 0.99 * target_z * lo_sigma, 1.01 * target_z * hi_sigma
    inv_scale = 1.0 / (np.sqrt(2.0) * sigma)
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if float(np.mean(erf(mid * inv_scale))) < probability:
            lo = mid
        else:
            hi = mid
        if hi - lo <= 1e-9 * hi:
            break
    return 0.5 * (lo + hi)


def _inverse_erf_scalar(p: float) -> float:
    lo, hi = 0.0, 10.0
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        if float(erf(mid)) < p:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)
