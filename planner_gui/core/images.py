"""One σz model (SPEC §16): the images at a point, and the ways of combining them.

Every path that computes σz — the region (`core.evaluation`), the block (`core.block`), the polygon
(`geo.layout`), the search's engine (`search.engine`) and the DEM (`terrain`) — builds the
`Images` of its points and calls `combine` (right angle: `right_angle_combination`, Eq. 11 with the
nearest image of each set).  Nothing else decides which images a point has or how they make σz.

An *image* is one flight line that sees the point: the point lies in its swath (near ≤ ground range ≤
near + W) and, over a DEM, its ray is neither shadowed nor in layover.  Its geometry is its signed
ground offset ``g = x − a`` (the point's position minus the line's track, along the axis the line
looks across: the sign is the look direction), its height ``v`` above the point (``altitude − z``),
so that its ground range is ``|g|`` and its slant range ``√(g² + v²)``; its errors are σR,
σ_across and σ_vertical.

Flat Earth: airborne ranges are treated in a plane; the drop of a sphere at 46 km is
46² / (2·6371) km ≈ 166 m, well inside σ_vertical budgets of tens of metres once divided by the
depression geometry, and a scenario that needs it will ask for §20's sphere.

Images at any look azimuth (SPEC §20), on a sphere, with matching error
-----------------------------------------------------------------------
``look_azimuth_deg`` is the bearing of the +g axis shared by every image (parallel lines look across
one axis).  An `Images` may instead carry ``azimuth_deg`` per image (a crossing at any angle, a
satellite's ascending and descending passes), ``off_nadir_rad`` per image (a sphere: the sensor's
across-track and vertical errors project on the ray by sin η and cos η of its own nadir, not by the
incidence at the point), per-image 1σ ``errors_m`` (range, across, vertical, along, matching) and a
``matching_m`` error of each image's ground coordinate.  Such images are *general* (`is_general`) and
every combination below solves them by the 3-D least squares of `general_variances`: each image gives
a range equation ``−u·dP = dR − u·dS`` and a zero-Doppler azimuth equation ``b·dP = b·dS`` (u the unit
ray from the point to the sensor, b the along-track direction); σz² is the (up, up) element of
(AᵀWA)⁻¹ and each source's part follows from the same estimator.  For parallel images with the
budget's errors that least squares is exactly Section 15's (the azimuth equations only fix the
along-track coordinate), which is what `rigorous_variances` solves in closed form; a sphere changes
only how ``g`` and ``v`` (the sensor's horizontal offset and height in the point's own tangent plane)
are computed (`core.sphere`).

``extra_range_variance_m2``: per-image slant-range variance added to each range equation, lumped
with the range source, 0 by default.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from .elevation_error import MIN_CONVERGENCE_DEG, ErrorBudget, parallel_pair_variances, total_variance
from . import sphere
from .geometry import Combination, Reduction

_MIN_SIN_SQ = float(np.sin(np.radians(MIN_CONVERGENCE_DEG)) ** 2)
# A floor on an equation's variance, relative to its size, so that an equation with no error
# (σ range and σ vertical 0, the point under a line) keeps a finite weight.
_RELATIVE_VARIANCE_FLOOR = 1e-12
SOURCES_3 = ("range", "across", "vertical")
SOURCES_GENERAL = ("range", "across", "vertical", "along", "matching")
"""The sources of general images (`is_general`): the budget's three, the along-track error and matching."""


@dataclass(frozen=True)
class Images:
    """The images of a set of points, stacked on axis 0 (one row per candidate image).

    Attributes
    ----------
    offset_m : ndarray, shape (K, *points)
        Signed ground offset g = x − a of each point from each image's track, m.
    height_m : ndarray, broadcastable to (K, *points)
        Height v of each image's path above the point, m (positive).
    valid : ndarray of bool, broadcastable to (K, *points), or None
        True where the image exists at the point (in the swath, visible); None: everywhere.
    budget : ErrorBudget
        1σ range, across-track and vertical errors of every image.
    look_azimuth_deg : float
        Bearing of the +g axis (see the module's docstring) when the images share it.
    extra_range_variance_m2 : float or ndarray
        Added to each image's slant-range variance, m² (lumped with the range source).
    azimuth_deg : ndarray, broadcastable to (K, *points), or None
        Each image's own bearing of its +g axis (the look azimuth, from the sensor to the point); None:
        ``look_azimuth_deg`` for all.
    off_nadir_rad : ndarray, broadcastable to (K, *points), or None
        Each ray's off-nadir angle at its sensor (a sphere); None: the incidence at the point (flat).
    errors_m : dict or None
        Per-image 1σ errors ``range``, ``across``, ``vertical``, ``along``, ``matching`` (m, each
        broadcastable to (K, *points)); None: the budget's, with no along-track or matching error.
    """

    offset_m: np.ndarray
    height_m: np.ndarray
    valid: np.ndarray | None
    budget: ErrorBudget
    look_azimuth_deg: float = 90.0
    extra_range_variance_m2: float | np.ndarray = 0.0
    azimuth_deg: np.ndarray | None = None
    off_nadir_rad: np.ndarray | None = None
    errors_m: dict | None = None

    @property
    def is_general(self) -> bool:
        """True when the images need the 3-D least squares (`general_variances`): own azimuths, a sphere's
        off-nadir angles or per-image errors."""
        return self.azimuth_deg is not None or self.off_nadir_rad is not None or self.errors_m is not None

    @property
    def count(self) -> int:
        return int(np.shape(self.offset_m)[0])

    @property
    def ground_range_m(self) -> np.ndarray:
        return np.abs(self.offset_m)

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(np.broadcast_shapes(np.shape(self.offset_m), np.shape(self.height_m))[1:])

    def mask(self) -> np.ndarray:
        """``valid`` broadcast to (K, *points)."""
        full = (self.count, *self.shape)
        return np.ones(full, dtype=bool) if self.valid is None else np.broadcast_to(self.valid, full)


def images_from_tracks(across_m: np.ndarray, ground_look: np.ndarray, altitude_m: np.ndarray,
                       x_m: np.ndarray, terrain_m: float | np.ndarray, near_range_m: float | np.ndarray,
                       swath_m: float | np.ndarray, budget: ErrorBudget,
                       exists: np.ndarray | None = None, visible: np.ndarray | None = None) -> Images:
    """The images of the points at across position ``x_m`` from lines at ``across_m`` (one per row).

    A line images a point where its ground range ``(x − a)·look`` is within its swath
    ``[near, near + W]`` (both edges included; a relative 1e-12 forgives float noise).

    Parameters
    ----------
    across_m, ground_look, altitude_m : ndarray, shape (K, ...) broadcastable against ``x_m``
        Each line's track position (m), the side it looks to (+1: larger x) and its altitude (m).
    x_m : ndarray
        The points' across positions (m), broadcastable against the lines' arrays.
    terrain_m : float or ndarray
        The points' heights (m).
    near_range_m, swath_m : float or ndarray
        The sensor's near range and swath (m).
    exists : ndarray of bool, optional
        False for padding rows (a batch of plans with different line counts).
    visible : ndarray of bool, optional
        False where terrain hides the point from the line (shadow, layover).
    """
    offset = x_m - across_m  # the signed offset x − a: the look direction is its sign
    slack = 1e-12 * (np.abs(near_range_m) + swath_m)
    near, far = near_range_m - slack, near_range_m + swath_m + slack
    # The ground range (x − a)·look within [near, far]; looking to smaller x, x − a within [−far, −near]
    # (negation is exact: the same test, on the line's small arrays instead of every point's).
    forward = np.asarray(ground_look) > 0
    low, high = np.where(forward, near, -far), np.where(forward, far, -near)
    if exists is not None:  # a padding row's bounds hold no point
        low = np.where(exists, low, np.inf)
    valid = (offset >= low) & (offset <= high)
    if visible is not None:
        valid &= visible
    return Images(offset, altitude_m - terrain_m, valid, budget)


def _angles(images: Images) -> np.ndarray:
    """Each image's ray elevation seen from the point, radians in (0, π): atan2(v, −g)."""
    return np.arctan2(np.broadcast_to(images.height_m, np.shape(images.offset_m)), -images.offset_m)


def stereo_pair(images: Images) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The stereo rule of SPEC §16, written once.

    A point has stereo where some two of its images converge by at least `MIN_CONVERGENCE_DEG`.  The
    two rays that converge most are the ones of smallest and largest elevation angle (the rays to a
    point lie in one vertical plane), so the rule is the pair test (`pair_converges`) on those two.

    Returns
    -------
    has_stereo : ndarray of bool, the points' shape
    low, high : ndarray of int, the points' shape
        Indices of the two images of widest convergence (meaningless where there is no stereo).
    """
    mask = images.mask()
    angle = _angles(images)
    low = np.argmin(np.where(mask, angle, np.inf), axis=0)
    high = np.argmax(np.where(mask, angle, -np.inf), axis=0)
    g = np.broadcast_to(images.offset_m, mask.shape)
    v = np.broadcast_to(images.height_m, mask.shape)
    pick = lambda a, i: np.take_along_axis(a, i[None], axis=0)[0]  # noqa: E731
    ok = pair_converges(pick(g, low), pick(v, low), pick(g, high), pick(v, high))
    ok &= mask.sum(axis=0) >= 2
    return ok, low, high


def has_stereo(images: Images) -> np.ndarray:
    """True where some two of the point's images converge by ≥ 1° (the rule of `stereo_pair`).

    The same test without picking the pair: the ray elevation θ = atan2(v, −g) falls as
    c = −g/v = cot θ rises, so the extreme rays are those of largest and smallest c, and the pair
    converges by Δθ with sin²Δθ > sin²(1°) exactly as `pair_converges` asks.
    """
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.asarray(images.offset_m, dtype=float) / images.height_m
    return _stereo_of_ratio(ratio, images.valid)


def _stereo_of_ratio(ratio: np.ndarray, valid: np.ndarray | None) -> np.ndarray:
    """`has_stereo` from g/v (= −cot θ) of every image, reduced over axis 0 (the per-image work once)."""
    if valid is None:
        high, low = -ratio.min(axis=0), -ratio.max(axis=0)
    else:
        # NaN where the point has not the image: fmin and fmax pass over it (NaN where it has none at all).
        seen = np.where(valid, ratio, np.nan)
        high = -np.fmin.reduce(seen, axis=0)
        low = -np.fmax.reduce(seen, axis=0)
    with np.errstate(invalid="ignore"):
        spread = np.arctan(high) - np.arctan(low)  # θ_max − θ_min, in [0, π)
        sin_sq = np.square(np.sin(spread))
    return np.isfinite(high) & np.isfinite(low) & (high > low) & (sin_sq > _MIN_SIN_SQ)


def pair_converges(g1, v1, g2, v2) -> np.ndarray:
    """True where two rays converge by at least `MIN_CONVERGENCE_DEG`: sin² = (g1·v2 − g2·v1)²/(R1²R2²)."""
    cross_sq = np.square(g1 * v2 - g2 * v1)
    return cross_sq > _MIN_SIN_SQ * (g1 * g1 + np.square(v1)) * (g2 * g2 + np.square(v2))


def _equation_variances(images: Images, g: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Each range equation's variance split by source (range, across, vertical), m⁴ units of g·dx."""
    b = images.budget
    g_sq, v_sq = g * g, v * v
    range_part = (g_sq + v_sq) * b.sigma_range_m**2 + images.extra_range_variance_m2 * (g_sq + v_sq)
    if images.off_nadir_rad is not None:  # a sphere: the sensor's own frame
        eta = np.broadcast_to(np.asarray(images.off_nadir_rad, dtype=float), g.shape)
        slant_sq = g_sq + v_sq
        return range_part, slant_sq * np.sin(eta) ** 2 * b.sigma_across_m**2, slant_sq * np.cos(eta) ** 2 * b.sigma_vertical_m**2
    return range_part, g_sq * b.sigma_across_m**2, v_sq * b.sigma_vertical_m**2


def _weighting_coefficients(images: Images) -> tuple[float, float]:
    """The equation's variance as a·g² + b·v² (scalar ``extra_range_variance_m2``), each coefficient at
    least the relative floor (`_RELATIVE_VARIANCE_FLOOR`), so that an equation with no error keeps a finite
    weight; with every coefficient above the floor the weights are the exact inverse variances."""
    b = images.budget
    floor = _RELATIVE_VARIANCE_FLOOR * max(b.sigma_range_m**2 + b.sigma_across_m**2 + b.sigma_vertical_m**2, 1e-300)
    radial = b.sigma_range_m**2 + float(images.extra_range_variance_m2)
    return max(radial + b.sigma_across_m**2, floor), max(radial + b.sigma_vertical_m**2, floor)


def _no_errors(images: Images) -> bool:
    b = images.budget
    return (b.sigma_range_m**2 + b.sigma_across_m**2 + b.sigma_vertical_m**2 == 0.0
            and bool(np.all(images.extra_range_variance_m2 == 0.0)))


def rigorous_variances(images: Images) -> dict[str, np.ndarray]:
    """Per-source σz² of the least-squares intersection of all the point's images (SPEC §15).

    Each image gives ``gᵢ·dx − vᵢ·dz = Rᵢ·dRᵢ + gᵢ·daᵢ − vᵢ·dbᵢ`` with weight
    ``wᵢ = 1/(Rᵢ²σR² + gᵢ²σ_across² + vᵢ²σ_vertical²)`` (0 for an image the point does not have);
    σz² = [(AᵀWA)⁻¹]₂₂ in closed form: with t = Σwgv/Σwv², eᵢ = gᵢ − t·vᵢ and Q = Σw·e², the
    coefficient of equation i in dz is ``cᵢ = wᵢ·(t·eᵢ/Q − vᵢ/Σwv²)`` and each source's σz² is
    ``Σ cᵢ²·(its part of var εᵢ)``.  For two images this is Section 4's pair formula.  The sources add
    up to `rigorous_total_variance` (to rounding), which the block figures read.

    Returns ``range``, ``across``, ``vertical`` σz² (m²) and a 0-d ``orthogonality``; NaN where the
    point has no stereo (`has_stereo`).  Images at their own azimuths or with per-image errors go to
    `general_variances`; a sphere's (``off_nadir_rad``, one look axis) stay here, the across and vertical
    parts projected by the off-nadir angle: Rᵢ²·sin²ηᵢ·σ_across², Rᵢ²·cos²ηᵢ·σ_vertical².
    """
    if _is_3d(images):
        return general_variances(images)
    if _no_errors(images):
        unit = rigorous_variances(Images(images.offset_m, images.height_m, images.valid, ErrorBudget(1.0, 1.0, 1.0),
                                         off_nadir_rad=images.off_nadir_rad))
        return {s: value * 0.0 for s, value in unit.items()}
    mask = images.mask()
    g = np.broadcast_to(np.asarray(images.offset_m, dtype=float), mask.shape)
    v = np.broadcast_to(np.asarray(images.height_m, dtype=float), mask.shape)
    parts = _equation_variances(images, g, v)
    with np.errstate(divide="ignore", invalid="ignore"):
        if np.ndim(images.extra_range_variance_m2) or images.off_nadir_rad is not None:
            floor = _RELATIVE_VARIANCE_FLOOR * (images.budget.sigma_range_m**2 + images.budget.sigma_across_m**2
                                                + images.budget.sigma_vertical_m**2)
            w = np.where(mask, 1.0 / (parts[0] + parts[1] + parts[2] + floor * (g * g + v * v)), 0.0)
        else:
            a, b = _weighting_coefficients(images)
            w = np.where(mask, 1.0 / (g * g * a + v * v * b), 0.0)
        sum_vv = (w * v * v).sum(axis=0)
        t = (w * g * v).sum(axis=0) / sum_vv
        e = g - t * v
        q = (w * e * e).sum(axis=0)
        c_sq = np.square(w * (t / q * e - v / sum_vv))
        variances = {s: (c_sq * part).sum(axis=0) for s, part in zip(SOURCES_3, parts)}
    ok = has_stereo(images)
    if not ok.all():
        variances = {s: np.where(ok, value, np.nan) for s, value in variances.items()}
    variances["orthogonality"] = np.zeros(())
    return variances


def rigorous_total_variance(images: Images) -> tuple[np.ndarray, np.ndarray]:
    """σz² (m²) of the least squares of all the point's images and where the point has stereo, in one pass.

    The total of `rigorous_variances` without splitting it by source.  With the weights wᵢ of the
    equations' whole variance, σz² = [(AᵀWA)⁻¹]₂₂ = Σwg² / (Σwg²·Σwv² − (Σwgv)²) (Cramer's rule on the
    2 × 2 normal matrix), equal to the sum of the sources where the weights are the exact inverse
    variances (`_weighting_coefficients`).  With the variance a·g² + b·v² and u = g/v the three sums are
    Σq·u², Σq and Σq·u with q = 1/(a·u² + b) (computed as a·q, σz² = a·Σ/(…) of those): the per-image
    work is a few products of u, which the stereo rule's extreme rays read too (`has_stereo`).  What the
    block figures and the search read.

    Returns
    -------
    sigma_sq : ndarray, the points' shape
        NaN where the point has no stereo.
    stereo : ndarray of bool, the points' shape
    """
    if images.is_general or _no_errors(images) or np.ndim(images.extra_range_variance_m2):
        variances = rigorous_variances(images)
        return np.broadcast_to(total_variance(variances), images.shape), has_stereo(images)
    a, b = _weighting_coefficients(images)
    valid = images.valid
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.divide(np.asarray(images.offset_m, dtype=float), images.height_m)
        stereo = _stereo_of_ratio(ratio, valid)
        # q·a = 1/(u² + b/a): the sums a times too small, σz² = a·Σ/(…) of them.
        q = np.multiply(ratio, ratio)
        q += b / a
        if valid is None:
            np.divide(1.0, q, out=q)
        else:
            q = np.divide(1.0, q, out=np.zeros(q.shape), where=np.broadcast_to(valid, q.shape))
        sum_vv = q.sum(axis=0)
        q *= ratio
        sum_gv = q.sum(axis=0)
        q *= ratio
        sum_gg = q.sum(axis=0)
        sigma_sq = a * sum_gg / (sum_gg * sum_vv - sum_gv * sum_gv)
    return np.where(stereo, sigma_sq, np.nan), stereo


def _pair_arrays(g1, v1, g2, v2, budget: ErrorBudget, eta1=None, eta2=None) -> dict[str, np.ndarray]:
    """Section 4's pair formula on broadcast arrays (NaN where the rays converge < 1°); with the rays'
    off-nadir angles (a sphere), the same pair by `rigorous_variances` (two images: the pair formula with
    the navigation errors projected by η)."""
    if eta1 is None:
        return parallel_pair_variances(g1, v1, g2, v2, budget)
    shape = np.broadcast_shapes(*(np.shape(a) for a in (g1, v1, g2, v2, eta1, eta2)))
    both = lambda a, b: np.stack([np.broadcast_to(a, shape), np.broadcast_to(b, shape)])  # noqa: E731
    pair = rigorous_variances(Images(both(g1, g2), both(v1, v2), None, budget, off_nadir_rad=both(eta1, eta2)))
    return {source: pair[source] for source in SOURCES_3}


def _is_3d(images: Images) -> bool:
    """Images only the 3-D least squares combines: their own look azimuths, or per-image errors."""
    return images.azimuth_deg is not None or images.errors_m is not None


def _off_nadir(images: Images, shape: tuple[int, ...]) -> np.ndarray | None:
    return None if images.off_nadir_rad is None else np.broadcast_to(np.asarray(images.off_nadir_rad, dtype=float),
                                                                      shape)


def _with_partners(images: Images, reference: np.ndarray) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """Per-source σz² of the pair of image ``reference`` (index per point) with every image (axis 0), and
    where that pair is usable (both images valid, not the same image)."""
    mask = images.mask()
    g = np.broadcast_to(np.asarray(images.offset_m, dtype=float), mask.shape)
    v = np.broadcast_to(np.asarray(images.height_m, dtype=float), mask.shape)
    g_ref = np.take_along_axis(g, reference[None], axis=0)
    v_ref = np.take_along_axis(v, reference[None], axis=0)
    rows = np.arange(images.count).reshape((-1,) + (1,) * (mask.ndim - 1))
    usable = mask & (rows != reference[None]) & np.take_along_axis(mask, reference[None], axis=0)
    eta = _off_nadir(images, mask.shape)
    eta_ref = None if eta is None else np.take_along_axis(eta, reference[None], axis=0)
    variances = _pair_arrays(g_ref, v_ref, g, np.ascontiguousarray(v), images.budget, eta_ref, eta)
    return variances, usable


def paper_variances(images: Images) -> dict[str, np.ndarray]:
    """Per-source σz² of Graham's combination (Section 4, "Redundant flightpaths").

    The point's nearest image (smallest ground range) is paired with each of its other images and the
    pairs are combined by inverse variance as if independent — optimistic for three or more images,
    since every pair shares the nearest one: with weights wₖ = σₖ⁻²/Σσⱼ⁻², each source contributes
    Σ wₖ²·σ²(k, source).  A pair converging < 1° adds nothing; NaN where no pair remains.
    """
    if _is_3d(images):
        return _general_paper_variances(images)
    images = compact(images)
    mask = images.mask()
    ground = np.where(mask, np.broadcast_to(np.abs(images.offset_m), mask.shape), np.inf)
    nearest = np.argmin(ground, axis=0)
    pairs, usable = _with_partners(images, nearest)
    return _inverse_variance_of_pairs(pairs, usable, SOURCES_3)


def _inverse_variance_of_pairs(pairs: dict[str, np.ndarray], usable: np.ndarray, sources: tuple[str, ...]
                               ) -> dict[str, np.ndarray]:
    """Graham's inverse-variance combination of a point's pairs (axis 0), per source; NaN where none is usable."""
    total = sum(pairs[s] for s in sources)
    with np.errstate(divide="ignore", invalid="ignore"):
        information = np.where(usable & np.isfinite(total), 1.0 / total, 0.0)
        inverse = 1.0 / information.sum(axis=0)
        weight_sq = np.square(information * inverse)
        # A zero-variance pair (a zero error budget) takes all the weight.
        weight_sq = np.where(np.isnan(weight_sq), 1.0, weight_sq)
        combined = {s: np.where(information > 0, weight_sq * pairs[s], 0.0).sum(axis=0) for s in sources}
    none = ~np.isfinite(inverse)
    if none.any():
        combined = {s: np.where(none, np.nan, value) for s, value in combined.items()}
    combined["orthogonality"] = np.zeros(())
    return combined


def compact(images: Images) -> Images:
    """The same images with each point's valid ones first and rows no point uses dropped."""
    if images.is_general:
        return images
    mask = images.mask()
    count = int(mask.sum(axis=0).max(initial=0))
    if count == images.count or images.count == 0:
        return images
    order = np.argsort(~mask, axis=0, kind="stable")[: max(count, 1)]
    g = np.take_along_axis(np.broadcast_to(images.offset_m, mask.shape), order, axis=0)
    v = np.take_along_axis(np.broadcast_to(images.height_m, mask.shape), order, axis=0)
    return Images(g, v, np.take_along_axis(mask, order, axis=0), images.budget, images.look_azimuth_deg,
                  images.extra_range_variance_m2)


def best_pair_variances(images: Images) -> dict[str, np.ndarray]:
    """Per-source σz² of the best pair (smallest σz) among the point's images (``reduction: best-pair``)."""
    if _is_3d(images):
        return _general_best_pair_variances(images)
    images = compact(images)
    mask = images.mask()
    shape = mask.shape[1:]
    # Every pair, per point (each once: image i with every later image j > i): a point's figure never
    # depends on what else is computed with it.
    g = np.broadcast_to(np.asarray(images.offset_m, dtype=float), mask.shape)
    v = np.broadcast_to(np.asarray(images.height_m, dtype=float), mask.shape)
    eta = _off_nadir(images, mask.shape)
    # One altitude for every image (most plans): Eq. 3's equal-altitude form, fewer operations.
    level = float(v.flat[0]) if v.size and np.all(v == v.flat[0]) and eta is None else None
    best_total = np.full(shape, np.inf)
    best = {s: np.full(shape, np.nan) for s in SOURCES_3}
    for i in range(images.count - 1):
        usable = mask[i + 1 :] & mask[i][None]
        if not usable.any():
            continue
        if eta is not None:
            pairs = _pair_arrays(g[i][None], v[i][None], g[i + 1 :], v[i + 1 :], images.budget, eta[i][None],
                                 eta[i + 1 :])
        elif level is None:
            pairs = _pair_arrays(g[i][None], v[i][None], g[i + 1 :], np.ascontiguousarray(v[i + 1 :]),
                                 images.budget)
        else:
            pairs = _pair_arrays(g[i][None], level, g[i + 1 :], level, images.budget)
        total = np.where(usable, sum(pairs[s] for s in SOURCES_3), np.nan)
        with np.errstate(invalid="ignore"):
            pick = np.argmin(np.where(np.isfinite(total), total, np.inf), axis=0)
        chosen = np.take_along_axis(total, pick[None], axis=0)[0]
        better = chosen < best_total  # NaN compares False
        if better.any():
            best_total = np.where(better, chosen, best_total)
            for s in SOURCES_3:
                best[s] = np.where(better, np.take_along_axis(pairs[s], pick[None], axis=0)[0], best[s])
    best["orthogonality"] = np.zeros(())
    return best


def combine(images: Images, combination: str | Combination, reduction: str | Reduction = Reduction.ALL
            ) -> dict[str, np.ndarray]:
    """Per-source σz² of the point's images by the scenario's ``combination`` and ``reduction``.

    ``reduction`` best-pair keeps the best pair among the point's images (whichever combination);
    otherwise ``rigorous`` intersects them all by least squares and ``paper`` combines the nearest
    image's pairs by inverse variance.  With two images every choice gives Section 4's pair formula.
    """
    if Reduction(reduction) == Reduction.BEST_PAIR:
        return best_pair_variances(images)
    if Combination(combination) == Combination.RIGOROUS:
        return rigorous_variances(images)
    return paper_variances(images)


def combine_total(images: Images, combination: str | Combination, reduction: str | Reduction = Reduction.ALL
                  ) -> tuple[np.ndarray, np.ndarray]:
    """σz² (m², NaN where no stereo) of the point's images by ``combination`` and ``reduction`` — `combine`'s
    sources added up — and where the point has stereo (`has_stereo`): what the block figures read.

    The rigorous combination is `rigorous_total_variance` (one pass, no split by source).
    """
    if Reduction(reduction) != Reduction.BEST_PAIR and Combination(combination) == Combination.RIGOROUS:
        return rigorous_total_variance(images)
    variances = combine(images, combination, reduction)
    return np.broadcast_to(total_variance(variances), images.shape), has_stereo(images)


def stack(offsets: Sequence[np.ndarray], heights: Sequence[np.ndarray | float], budget: ErrorBudget,
          valid: Sequence[np.ndarray] | None = None) -> Images:
    """`Images` from per-image arrays (one entry per image), broadcast to one shape."""
    shape = np.broadcast_shapes(*(np.shape(o) for o in offsets), *(np.shape(h) for h in heights))
    g = np.stack([np.broadcast_to(np.asarray(o, dtype=float), shape) for o in offsets])
    v = np.stack([np.broadcast_to(np.asarray(h, dtype=float), shape) for h in heights])
    mask = None if valid is None else np.stack([np.broadcast_to(m, shape) for m in valid])
    return Images(g, v, mask, budget)


# -- general images (`Images.is_general`): any look azimuth, a sphere, per-image errors (SPEC §16, §20) --------


def _general_arrays(images: Images) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray], np.ndarray]:
    """The rays, along-track directions, per-equation variance parts and mask of general images, with the
    image axis moved last: u, b of shape (*points, K, 3); parts of shape (*points, 2K) (range rows, then
    azimuth rows); mask (*points, K)."""
    mask = images.mask()
    shape = mask.shape
    g = np.broadcast_to(np.asarray(images.offset_m, dtype=float), shape)
    v = np.broadcast_to(np.asarray(images.height_m, dtype=float), shape)
    azimuth = images.look_azimuth_deg if images.azimuth_deg is None else images.azimuth_deg
    alpha = np.broadcast_to(np.radians(np.asarray(azimuth, dtype=float)), shape)
    slant = np.hypot(g, v)
    slant = np.where(slant > 0.0, slant, 1.0)
    sin_t, cos_t = g / slant, v / slant  # signed: the +g axis is the look direction
    if images.off_nadir_rad is None:
        sin_e_sq, cos_e_sq = sin_t**2, cos_t**2
    else:
        eta = np.broadcast_to(np.asarray(images.off_nadir_rad, dtype=float), shape)
        sin_e_sq, cos_e_sq = np.sin(eta) ** 2, np.cos(eta) ** 2
    b = images.budget
    given = images.errors_m or {}
    default = {"range": b.sigma_range_m, "across": b.sigma_across_m, "vertical": b.sigma_vertical_m,
               "along": 0.0, "matching": 0.0}

    def variance(source: str) -> np.ndarray:
        return np.broadcast_to(np.square(np.asarray(given.get(source, default[source]), dtype=float)), shape)

    zeros = np.zeros(shape)
    matching = variance("matching")
    range_sq = variance("range") + np.broadcast_to(images.extra_range_variance_m2, shape)
    parts = {
        "range": (range_sq, zeros),
        "across": (sin_e_sq * variance("across"), zeros),
        "vertical": (cos_e_sq * variance("vertical"), zeros),
        "along": (zeros, variance("along")),
        # The ground coordinate's error carried to slant range (dR = sin θ·dG), and along the track.
        "matching": (sin_t**2 * matching, matching),
    }
    last = lambda a: np.moveaxis(a, 0, -1)  # noqa: E731
    sin_a, cos_a = np.sin(alpha), np.cos(alpha)
    u = np.stack([last(-sin_t * sin_a), last(-sin_t * cos_a), last(cos_t)], axis=-1)
    along = np.stack([last(cos_a), last(-sin_a), last(zeros)], axis=-1)
    parts = {s: np.concatenate([last(r), last(a)], axis=-1) for s, (r, a) in parts.items()}
    return u, along, parts, last(mask)


def _general_converges(u: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """SPEC §16's stereo rule in 3-D: some two valid rays meet at `MIN_CONVERGENCE_DEG` or more; shape (*points)."""
    limit_sin = math.sin(math.radians(MIN_CONVERGENCE_DEG))
    count = u.shape[-2]
    found = np.zeros(u.shape[:-2], dtype=bool)
    for i in range(count):
        for j in range(i + 1, count):
            sine = np.linalg.norm(np.cross(u[..., i, :], u[..., j, :]), axis=-1)
            found |= mask[..., i] & mask[..., j] & (sine >= limit_sin)
    return found


def general_variances(images: Images) -> dict[str, np.ndarray]:
    """Per-source σz² of the 3-D least-squares intersection of general images (`SOURCES_GENERAL`, m²).

    The module's docstring gives the equations; σz² = [(AᵀWA)⁻¹]_zz with A the 2K × 3 design matrix and
    W the equations' inverse variances (0 for an image the point does not have).  dz = Σ cₖ·εₖ is linear
    in the equations' errors, so each source's part is Σ cₖ²·(its part of var εₖ).  NaN where no two
    valid rays converge by `MIN_CONVERGENCE_DEG`.
    """
    u, along, parts, mask = _general_arrays(images)
    converges = _general_converges(u, mask)
    variance = sum(parts.values())
    mask2 = np.concatenate([mask, mask], axis=-1)
    largest = np.where(mask2, variance, 0.0).max(axis=-1, keepdims=True)
    no_error = largest == 0.0
    scale = np.where(no_error, 1.0, largest)
    sqrt_w = np.where(mask2, 1.0 / np.sqrt(np.where(no_error, 1.0, variance)
                                           + _RELATIVE_VARIANCE_FLOOR * scale), 0.0)
    # Points without stereo get a harmless geometry (two rays 90° apart, every row used) and NaN afterwards.
    count = u.shape[-2]
    safe = np.zeros((count, 3))
    safe[0::2] = (0.0, 0.0, 1.0)
    safe[1::2] = (math.sqrt(0.5), 0.0, math.sqrt(0.5))
    bad = ~converges[..., None, None]
    u = np.where(bad, safe, u)
    along = np.where(bad, (0.0, 1.0, 0.0), along)
    sqrt_w = np.where(bad[..., 0], 1.0, sqrt_w)
    design = np.concatenate([-u, along], axis=-2)
    # dz = c·ε with c the up row of (AᵀWA)⁻¹AᵀW, from the QR of √W·A (conditioned as √W, not W).
    q, r = np.linalg.qr(design * sqrt_w[..., None])
    c_sq = np.square(np.linalg.solve(r, np.swapaxes(q, -1, -2))[..., 2, :] * sqrt_w)
    result = {}
    for source in SOURCES_GENERAL:
        value = np.where(no_error[..., 0], 0.0, np.sum(c_sq * parts[source], axis=-1))
        result[source] = np.where(converges, value, np.nan)
    result["orthogonality"] = np.zeros(())
    return result


def _subset(images: Images, rows: Sequence[int]) -> Images:
    """The general images ``rows`` (axis 0) of ``images``."""
    mask = images.mask()
    take = lambda a: None if a is None else np.broadcast_to(np.asarray(a, dtype=float), mask.shape)[list(rows)]  # noqa: E731
    extra = images.extra_range_variance_m2
    errors = None if images.errors_m is None else {s: take(e) for s, e in images.errors_m.items()}
    return Images(take(images.offset_m), take(images.height_m), mask[list(rows)], images.budget,
                  images.look_azimuth_deg, extra if np.ndim(extra) == 0 else take(extra),
                  take(images.azimuth_deg if images.azimuth_deg is not None
                       else np.full(mask.shape, images.look_azimuth_deg)),
                  take(images.off_nadir_rad), errors)


def _general_pairs(images: Images) -> list[tuple[int, int, dict[str, np.ndarray]]]:
    return [(i, j, general_variances(_subset(images, (i, j))))
            for i in range(images.count) for j in range(i + 1, images.count)]


def _general_paper_variances(images: Images) -> dict[str, np.ndarray]:
    """Graham's combination of general images: the nearest image (smallest ground range) paired with each
    other by the 3-D least squares, the pairs combined by inverse variance (`paper_variances`)."""
    mask = images.mask()
    ground = np.where(mask, np.broadcast_to(np.abs(images.offset_m), mask.shape), np.inf)
    nearest = np.argmin(ground, axis=0)
    pair_of = {(i, j): value for i, j, value in _general_pairs(images)}
    rows = []
    usable = []
    for k in range(images.count):
        stacked = {}
        for s in SOURCES_GENERAL:
            per_ref = [pair_of[tuple(sorted((ref, k)))][s] if ref != k else np.full(mask.shape[1:], np.nan)
                       for ref in range(images.count)]
            stacked[s] = np.choose(nearest, np.broadcast_arrays(*per_ref))
        rows.append(stacked)
        usable.append(mask[k] & (nearest != k) & np.take_along_axis(mask, nearest[None], axis=0)[0])
    pairs = {s: np.stack([row[s] for row in rows]) for s in SOURCES_GENERAL}
    combined = _inverse_variance_of_pairs(pairs, np.stack(usable), SOURCES_GENERAL)
    return combined


def _general_best_pair_variances(images: Images) -> dict[str, np.ndarray]:
    """The best pair (smallest σz) of general images, by the 3-D least squares of each pair."""
    shape = images.mask().shape[1:]
    best_total = np.full(shape, np.inf)
    best = {s: np.full(shape, np.nan) for s in SOURCES_GENERAL}
    for _, _, pair in _general_pairs(images):
        total = sum(pair[s] for s in SOURCES_GENERAL)
        better = total < best_total  # NaN compares False
        best_total = np.where(better, total, best_total)
        best = {s: np.where(better, pair[s], best[s]) for s in SOURCES_GENERAL}
    best["orthogonality"] = np.zeros(())
    return best


def on_sphere(images: Images, radius_m: float) -> Images:
    """Flat-Earth images (signed ground arc g from each track, height v above the point) on a sphere of
    ``radius_m`` (SPEC §16's "Earth", §20's sphere): general images in the point's own tangent plane.

    A sensor ``v`` above the point's sphere and a ground arc ``|g|`` from its nadir sees the point at the
    incidence θ and off-nadir η of `sphere.incidence_from_ground_range`, at the slant range r of the
    triangle centre–sensor–point: the image becomes ``g' = sign(g)·r·sin θ``, ``v' = r·cos θ`` (the ray's
    true length and direction at the point) with ``off_nadir_rad = η`` (the sensor's own across-track and
    vertical errors project on the ray by sin η, cos η).  Swath membership stays the arc's; the images'
    rays still lie in one vertical plane, so `has_stereo` reads the new g', v' as before.

    Raises
    ------
    ValueError
        A point is beyond a sensor's horizon.
    """
    if images.is_general:
        raise ValueError("on_sphere takes flat-Earth images (one look axis, the budget's errors)")
    mask = images.mask()
    g = np.broadcast_to(np.asarray(images.offset_m, dtype=float), mask.shape)
    v = np.broadcast_to(np.asarray(images.height_m, dtype=float), mask.shape)
    arc = np.where(mask, np.abs(g), 0.0)
    height = np.where(mask, v, 1.0)
    theta = sphere.incidence_from_ground_range(arc, height, radius_m)
    eta = sphere.off_nadir_from_incidence(theta, height, radius_m)
    slant = sphere.slant_range_from_off_nadir(eta, height, radius_m)
    sign = np.where(g < 0.0, -1.0, 1.0)
    return Images(sign * slant * np.sin(theta), slant * np.cos(theta), images.valid, images.budget,
                  images.look_azimuth_deg, images.extra_range_variance_m2, off_nadir_rad=eta)


EARTHS = ("flat", "sphere")
"""A flown scenario's ``earth`` (SPEC §16): the paper's plane, or a sphere (`on_sphere`)."""
AIRBORNE_SPHERE_LATITUDE_DEG = 45.0
"""The latitude of an airborne sphere's radius when the block is not located (SPEC §20 wants the block's)."""
AIRBORNE_SPHERE_RADIUS_M = float(sphere.gaussian_mean_radius_m(AIRBORNE_SPHERE_LATITUDE_DEG))
"""The sphere of an unlocated airborne scenario: the WGS 84 Gaussian mean radius √(MN) at 45° (from the equator
to the poles the radius differs by 0.7 %, the 166 m drop at 46 km by about 1 m)."""


def sphere_radius_m(spec) -> float:
    """The radius of a flown scenario's sphere (SPEC §20): the WGS 84 Gaussian mean radius √(MN) at the located
    block's latitude (``spec.block_latitude_deg``, set by the project), at 45° when the block is not located."""
    latitude = getattr(spec, "block_latitude_deg", None)
    if latitude is None:
        return AIRBORNE_SPHERE_RADIUS_M
    return float(sphere.gaussian_mean_radius_m(latitude))


def on_earth(images: Images, spec) -> Images:
    """The images on the scenario's Earth: unchanged for ``earth`` flat (or none), `on_sphere` of
    `sphere_radius_m` for sphere."""
    if getattr(spec, "earth", "flat") != "sphere":
        return images
    return on_sphere(images, sphere_radius_m(spec))
