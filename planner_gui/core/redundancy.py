"""Combining redundant stereo pairs (Graham 1975, "Redundant flightpaths").

The image of the line nearest the point is paired with each farther image; the
pairs' elevations are combined as a maximum-likelihood (inverse-variance)
estimate, ``1/σ² = 1/σ₁² + … + 1/σₘ²``.  As in the paper, the pairs are treated
as independent although they share the nearest image.
"""

from __future__ import annotations

import numpy as np

from .elevation_error import total_variance


def combine_inverse_variance(
    pair_variances: list[dict[str, np.ndarray]],
) -> dict[str, np.ndarray]:
    """Per-source σz² of the inverse-variance combination of several pairs.

    With weights ``wk = σk⁻² / Σ σj⁻²`` the combined estimate is ``Σ wk·zk``, so
    each source contributes ``Σ wk²·σ²(k, source)``; the sources add up to
    ``1 / Σ σk⁻²``, the paper's combined variance.  A pair with no stereo
    geometry (NaN) carries no information (weight 0); a point where no pair has
    any stays NaN.

    Parameters
    ----------
    pair_variances : list of dict
        One dict of per-source σz² (m²) for each pair, arrays of one shape.
    """
    if len(pair_variances) == 1:
        return pair_variances[0]
    information = [np.nan_to_num(1.0 / total_variance(v), nan=0.0) for v in pair_variances]
    total_information = np.sum(information, axis=0)
    with np.errstate(divide="ignore", invalid="ignore"):
        inverse_total = np.where(total_information > 0, 1.0 / total_information, np.nan)
    combined: dict[str, np.ndarray] = {}
    for source in pair_variances[0]:
        acc = np.zeros_like(inverse_total)
        for info, variances in zip(information, pair_variances):
            weight = info * inverse_total
            acc = acc + np.where(info > 0, weight * weight * np.nan_to_num(variances[source]), 0.0)
        combined[source] = np.where(np.isnan(inverse_total), np.nan, acc)
    return combined
