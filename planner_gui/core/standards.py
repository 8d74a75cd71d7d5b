"""Accuracy standards: requirement conversions and linear errors (LE90, LE95).

σz is a 1σ (standard deviation) elevation error; with no bias RMSEz = σz.
"""

from __future__ import annotations

import math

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
PLAIN_REQUIREMENT = "1σ σz (no standard named)"
"""What a bid's accuracy statement says of a requirement whose source (the standard it came from) is empty."""


def requirement_statement(source: str) -> str:
    """The standard a requirement came from, as a bid states it: ``source``, or `PLAIN_REQUIREMENT` if empty."""
    return source.strip() or PLAIN_REQUIREMENT


def erf(values: np.ndarray) -> np.ndarray:
    """Error function, |error| < 1.5e-7 (Abramowitz & Stegun 7.1.26); numpy has none."""
    values = np.asarray(values, dtype=float)
    sign = np.sign(values)
    a = np.abs(values)
    t = 1.0 / (1.0 + 0.3275911 * a)
    poly = t * (0.254829592 + t * (-0.284496736 + t * (1.421413741 + t * (-1.453152027 + t * 1.061405429))))
    return sign * (1.0 - poly * np.exp(-a * a))


def linear_error_of_region(sigma_z_m: np.ndarray, probability: float, weights: np.ndarray | None = None) -> float:
    """Radius that contains ``probability`` of all vertical errors over a region.

    σz varies over the region, so the error of a random point is a mixture of
    normals; this solves ``mean(erf(e / (σ√2))) = p`` for e (Newton's method,
    kept inside a bisection bracket).  With a constant σ it is ``Z·σ``
    (LE90 = 1.6449 σ).  NaN points are left out.  Every sample counts: pass a
    modest grid (the evaluation uses a 48 × 48 midpoint grid of the region).

    Parameters
    ----------
    sigma_z_m : array, shape (N,) or (N, M)
        σz at the region's sample points, metres.
    probability : float
        Fraction in (0, 1), e.g. 0.9 for LE90.
    weights : array, optional
        The share of the region each point stands for, any scale (cells of a DEM in degrees: their
        areas, ∝ cos φ); equal when omitted.  The mean above is then the weighted mean.
    """
    sigma = np.asarray(sigma_z_m, dtype=float).ravel()
    weight = None if weights is None else np.broadcast_to(np.asarray(weights, dtype=float).ravel(), sigma.shape)
    finite = np.isfinite(sigma)
    if weight is not None:
        finite &= weight > 0.0
    sigma = sigma[finite]
    weight = None if weight is None else weight[finite]
    if sigma.size == 0:
        return float("nan")
    positive_at = sigma > 0.0
    positive = sigma[positive_at]
    positive_weight = None if weight is None else weight[positive_at]
    # A point with σ = 0 is always inside: the others need to reach a higher share.
    total = float(sigma.size) if weight is None else float(weight.sum())
    positive_total = float(positive.size) if weight is None else float(positive_weight.sum())
    target = (probability * total - (total - positive_total)) / max(positive_total, 1e-300)
    if positive.size == 0 or target <= 0.0:
        return 0.0
    z = Z90 if probability == 0.90 else Z95 if probability == 0.95 else _normal_quantile(probability)
    hi = 1.01 * _normal_quantile(min(target, 1.0 - 1e-16)) * float(positive.max())
    mean_square = (float(np.mean(positive * positive)) if weight is None
                   else float(np.sum(positive_weight * positive * positive)) / positive_total)
    guess = min(z * np.sqrt(mean_square), 0.5 * hi)
    if positive.size > _BINS:
        positive, positive_weight = _binned(positive, positive_weight)
    return _mixture_radius(positive, positive_weight, target, guess, hi)


_BINS = 32_768


def _binned(sigma: np.ndarray, weight: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
    """σ grouped in `_BINS` bins even in log σ (a DEM's million cells): each bin's total weight and its
    weighted mean σ.

    Within a bin erf(e/(σ√2)) is linear in σ to first order, so the bin's mean stands for its points but
    for a second-order term: with bins about 2e-4 wide in log σ (σ over three decades) the radius moves by
    a few 1e-9 of itself, far inside erf's own 1.5e-7.
    """
    log_sigma = np.log(sigma)
    low, high = float(log_sigma.min()), float(log_sigma.max())
    width = (high - low) / (_BINS - 1) if high > low else 1.0
    index = ((log_sigma - low) / width).astype(np.int64)
    total = np.bincount(index, weights=weight, minlength=_BINS)
    moment = np.bincount(index, weights=sigma if weight is None else weight * sigma, minlength=_BINS)
    used = total > 0
    return moment[used] / total[used], total[used]


def _mixture_radius(positive: np.ndarray, weight: np.ndarray | None, target: float, guess: float,
                    hi: float) -> float:
    """The e in (0, hi) with the (``weight``-ed) mean of ``erf(e / (σ√2))`` over σ = ``positive`` equal
    to ``target``, from ``guess``."""
    lo = 0.0
    inv_scale = 1.0 / (np.sqrt(2.0) * positive)
    density_scale = np.sqrt(2.0 / np.pi) / positive
    if weight is None:
        count = positive.size
    else:
        count = float(weight.sum())
        density_scale *= weight
    # erf (A&S 7.1.26 as `erf`, u ≥ 0 here) and its density share exp(−u²); in place, no temporaries:
    # a region of a DEM holds about a million points, and each pass over them counts.  Sums, not np.dot:
    # BLAS's threads would spin on the cores after each call.
    u, t, gauss = np.empty_like(positive), np.empty_like(positive), np.empty_like(positive)
    for _ in range(60):
        np.multiply(inv_scale, guess, out=u)
        np.multiply(u, 0.3275911, out=t)
        t += 1.0
        np.reciprocal(t, out=t)
        poly = _erf_polynomial(t)
        np.square(u, out=gauss)
        np.negative(gauss, out=gauss)
        np.exp(gauss, out=gauss)
        np.multiply(poly, gauss, out=poly)
        if weight is not None:
            poly *= weight
        miss = (1.0 - float(poly.sum()) / count) - target
        if miss > 0:
            hi = guess
        else:
            lo = guess
        if abs(miss) < 1e-12 or hi - lo <= 1e-12 * hi:
            break
        slope = float(np.multiply(density_scale, gauss, out=u).sum()) / count
        step = guess - miss / slope if slope > 0 else 0.5 * (lo + hi)
        if lo < step < hi and abs(step - guess) <= 1e-10 * guess:
            return step  # Newton's next error is about the square of this step's
        guess = step if lo < step < hi else 0.5 * (lo + hi)
    return guess


def _erf_polynomial(t: np.ndarray) -> np.ndarray:
    """A&S 7.1.26's polynomial in ``t = 1/(1 + 0.3275911·u)``, overwriting ``t``: erf(u) = 1 − poly·exp(−u²)."""
    poly = np.multiply(t, 1.061405429)
    for coefficient in (-1.453152027, 1.421413741, -0.284496736, 0.254829592):
        poly += coefficient
        poly *= t
    return poly


def _normal_quantile(p: float) -> float:
    """Two-sided standard-normal quantile z with erf(z/√2) = p (bisection on the C library's erf: a scalar,
    so not `erf`'s numpy arrays, 100 × faster; only a guess and a bracket for `_mixture_radius`)."""
    lo, hi = 0.0, 40.0
    root_half = math.sqrt(0.5)
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if mid in (lo, hi):  # converged to the last bit
            break
        if math.erf(mid * root_half) < p:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


# --- the accuracy statement of a bid (SPEC §21) -------------------------------------------------------------

ASPRS_2023 = ("ASPRS Positional Accuracy Standards for Digital Geospatial Data, Edition 2, Version 1.0 "
              "(American Society for Photogrammetry and Remote Sensing, August 2023)")
"""The standard a bid's vertical accuracy class is stated in."""
ASPRS_EXAMPLE_VERTICAL_CLASSES_CM = (1.0, 2.5, 5.0, 10.0, 15.0, 20.0, 33.3, 66.7, 100.0, 333.3)
"""The vertical accuracy classes tabulated as examples (NVA RMSEz ≤ X cm, the "X-cm" class).

What was checked, and against what (issue 21; the standard's own text was not in the reference corpus):

- The classes are open: a class is named by its RMSEz in cm ("X-cm", NVA RMSEz ≤ X cm) for any X, as since
  Edition 1 (2014), which replaced the 1990 standard's Classes 1–3 with "the value of RMSE without limiting it
  to any class" (GeoCue's note on the 2014 standard, support.geocue.com/minimum-contour-interval).
- These ten X are Edition 1's Table 7.5 rows (1 to 333.3 cm) as recalled; Edition 2 keeps the X-cm naming.
  They are only the rounder classes a statement picks first; coarser data, as radar stereo's tens of metres,
  is stated in a class of its own X (`asprs_vertical_class_cm`).
- Edition 2's changes, from ASPRS's approval notice (12 Sep 2023) and its summary in GPS World (6 Dec 2023,
  "ASPRS approves edition 2 of the ASPRS Positional Accuracy Standards for Digital Geospatial Data"): the
  95 % confidence level is no longer an accuracy measure; the accuracy required of ground control and
  checkpoints is relaxed; the checkpoints' own survey error counts in the product's accuracy; at least 30
  checkpoints (Edition 1: 20), at most 120 for a large project; no pass/fail on vegetated ground (VVA).
"""
ASPRS_CHECKPOINTS_MIN = 30
"""Edition 2: at least 30 checkpoints for a product's accuracy assessment (20 in Edition 1)."""
ASPRS_CHECKPOINTS_MAX = 120
"""Edition 2: the most checkpoints a large project needs."""
ASPRS_CHECKPOINT_ACCURACY_FACTOR = 2.0
"""Edition 2: checkpoints at least twice as accurate as the product (relaxed from Edition 1's three times,
whose wording "at least three times more accurate than the required accuracy" the 2014 drafts carry)."""
NVA_95_FACTOR = 1.96
"""Legacy NVA at the 95 % confidence level = 1.96 · RMSEz (Edition 1's Table 7.5; Edition 2 no longer uses
the 95 % level: its NVA is the RMSEz itself)."""
LE90_FACTOR = 1.6449
"""LE90 = 1.6449 · RMSEz for normally distributed errors without bias."""
NMAS_CONTOUR_FACTOR = 3.2898
"""NMAS (1947): 90 % of tested points within half a contour interval, so CI = 2 · 1.6449 · RMSEz.  (The 2014
standard's own table rounds this to CI = 3 · RMSEz; SPEC §21 states the NMAS figure.)"""


def rmse_z_against_checkpoints(data_rmse_m: float, checkpoint_rmse_m: float) -> float:
    """The RMSEz a test against checkpoints reports when their own survey error counts (Edition 2):
    independent errors add in quadrature, √(RMSEz_data² + RMSEz_checkpoints²).

    With checkpoints just twice as accurate (`ASPRS_CHECKPOINT_ACCURACY_FACTOR`) it is √1.25 ≈ 1.118 times
    the data's own RMSEz; a bid states the data's, and says so (`project.accuracy_statement.VERIFICATION`).
    """
    return math.hypot(data_rmse_m, checkpoint_rmse_m)


def rmse_z(sigma_z_m: np.ndarray, weights: np.ndarray | None = None) -> float:
    """RMSEz over a block: √(mean σz²) over its points with stereo (SPEC §21), not the mean σz.

    With no bias a point's error has RMS σz, so the expected RMSEz of checkpoints spread over the block is the
    root of the (area-weighted) mean of σz².  It is never below the mean σz (Jensen), and equal to it only
    where σz is uniform.

    Parameters
    ----------
    sigma_z_m : array, any shape
        σz (m, 1σ) at the block's sample points or cells; NaN where a point has no stereo (left out).
    weights : array, optional
        The ground each point stands for (cell areas), broadcastable to ``sigma_z_m``; equal when omitted.

    Returns
    -------
    float
        RMSEz in metres; NaN when no point has stereo.
    """
    sigma = np.asarray(sigma_z_m, dtype=float).ravel()
    weight = (np.ones_like(sigma) if weights is None
              else np.broadcast_to(np.asarray(weights, dtype=float), np.shape(sigma_z_m)).ravel())
    used = np.isfinite(sigma) & (weight > 0.0)
    return rmse_z_of_sums(float(np.sum(weight[used] * sigma[used] ** 2)), float(np.sum(weight[used])))


def rmse_z_of_sums(weighted_squares: float, weight: float) -> float:
    """`rmse_z` from its two sums over the points with stereo, √(Σ w σz² / Σ w): the one formula, for a
    block whose cells are summed window by window (`terrain.windows.FigureSums`) as for one held whole.

    Returns NaN when ``weight`` is 0 (no point has stereo).
    """
    return math.sqrt(weighted_squares / weight) if weight > 0.0 else float("nan")


def asprs_vertical_class_cm(rmse_m: float) -> float:
    """The ASPRS vertical accuracy class an RMSEz meets (Edition 2, 2023): the X of "NVA RMSEz ≤ X cm", in cm.

    The smallest of `ASPRS_EXAMPLE_VERTICAL_CLASSES_CM` at or above the RMSEz; above the largest, the RMSEz
    rounded up to two significant figures of centimetres (55.7 m is the 5,600-cm class).  NaN for NaN.
    """
    if not np.isfinite(rmse_m):
        return float("nan")
    rmse_cm = float(rmse_m) * 100.0
    for x_cm in ASPRS_EXAMPLE_VERTICAL_CLASSES_CM:
        if rmse_cm <= x_cm + 1e-9:
            return x_cm
    step = 10.0 ** (np.floor(np.log10(rmse_cm)) - 1)
    return float(np.ceil(rmse_cm / step - 1e-9) * step)


def legacy_vertical_figures(rmse_m: float) -> dict[str, float]:
    """The legacy figures beside the class (m): ``nva_95`` (1.96 RMSEz), ``le90`` (1.6449 RMSEz) and
    ``nmas_contour_interval`` (3.2898 RMSEz)."""
    return {"nva_95": NVA_95_FACTOR * rmse_m, "le90": LE90_FACTOR * rmse_m,
            "nmas_contour_interval": NMAS_CONTOUR_FACTOR * rmse_m}
