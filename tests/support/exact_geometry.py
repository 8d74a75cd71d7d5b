"""Monte Carlo of the exact stereo geometry: solve the two range circles with random errors.

Independent of the first-order formulas: nothing here differentiates anything.
The terrain point is at the origin (x = 0, z = 0); path i flies at
(x, z) = (−gᵢ, vᵢ).  Each trial perturbs the measured ranges and the paths'
believed positions, intersects the two circles exactly, and keeps the
intersection nearest the truth.
"""

from __future__ import annotations

import numpy as np


def intersect_circles(c1x, c1z, r1, c2x, c2z, r2):
    """Both intersections of two circles (arrays); NaN where they do not meet."""
    dx, dz = c2x - c1x, c2z - c1z
    d = np.hypot(dx, dz)
    a = (r1 * r1 - r2 * r2 + d * d) / (2.0 * d)
    chord_sq = r1 * r1 - a * a
    h = np.sqrt(np.where(chord_sq >= 0.0, chord_sq, np.nan))
    px, pz = c1x + a * dx / d, c1z + a * dz / d
    ox, oz = -dz / d * h, dx / d * h
    return (px + ox, pz + oz), (px - ox, pz - oz)


def simulated_heights(
    g1: float, v1: float, g2: float, v2: float,
    sigma_range: float, sigma_across: float, sigma_vertical: float,
    trials: int, rng: np.random.Generator,
    nearest_errors: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
) -> np.ndarray:
    """Solved terrain heights z (truth 0) for ``trials`` random error draws, metres.

    ``nearest_errors`` (range, across, vertical draws for path 1) lets several
    pairs share the nearest image's errors.
    """
    a1, b1, a2, b2 = -g1, v1, -g2, v2
    true_r1, true_r2 = np.hypot(g1, v1), np.hypot(g2, v2)
    if nearest_errors is None:
        nearest_errors = (
            rng.normal(0, sigma_range, trials),
            rng.normal(0, sigma_across, trials),
            rng.normal(0, sigma_vertical, trials),
        )
    dr1, da1, db1 = nearest_errors
    dr2 = rng.normal(0, sigma_range, trials)
    da2 = rng.normal(0, sigma_across, trials)
    db2 = rng.normal(0, sigma_vertical, trials)
    first, second = intersect_circles(a1 + da1, b1 + db1, true_r1 + dr1, a2 + da2, b2 + db2, true_r2 + dr2)
    use_first = np.hypot(*first) <= np.hypot(*second)
    return np.where(use_first, first[1], second[1])


def simulated_right_angle_heights(
    x: float, y: float, h: float,
    sigma_range: float, sigma_across: float, sigma_vertical: float, sigma_ortho_rad: float,
    trials: int, rng: np.random.Generator,
) -> np.ndarray:
    """Solved heights (truth 0) of a point seen from two crossing lines, metres.

    Line 1 flies along y over the ground track x = 0, line 2 along x over
    y = 0, both at height h.  Each image gives a slant range (from the line's
    true, perturbed position) and the point's along-track position, shifted by
    its ground range times the orthogonality error.  As in the paper, the
    height is solved from the sum of the two range circles:
    ``2(h − z)² = R1² + R2² − x² − y²`` with x read from image 2 and y from
    image 1.  Nothing here is linearised.
    """
    across1, vertical1 = rng.normal(0, sigma_across, trials), rng.normal(0, sigma_vertical, trials)
    across2, vertical2 = rng.normal(0, sigma_across, trials), rng.normal(0, sigma_vertical, trials)
    r1 = np.hypot(x - across1, h + vertical1) + rng.normal(0, sigma_range, trials)
    r2 = np.hypot(y - across2, h + vertical2) + rng.normal(0, sigma_range, trials)
    y_from_image1 = y + x * np.tan(rng.normal(0, sigma_ortho_rad, trials))
    x_from_image2 = x + y * np.tan(rng.normal(0, sigma_ortho_rad, trials))
    height_sq = (r1 * r1 + r2 * r2 - x_from_image2**2 - y_from_image1**2) / 2.0
    return h - np.sqrt(height_sq)
