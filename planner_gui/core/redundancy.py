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
        One dict of per-source σz² (m²) for each pair, arrays of one shape (0-d for one point).

    Returns
    -------
    dict of str to ndarray
        The combined per-source σz² (m²), of the pairs' shape.
    """
    if len(pair_variances) == 1:
        return pair_variances[0]
    totals = [total_variance(v) for v in pair_variances]
    has_gaps = any(bool(np.isnan(t).any()) for t in totals)
    with np.errstate(divide="ignore", invalid="ignore"):
        # np.asarray: with 0-d input (one point) the arithmetic gives numpy scalars, which cannot be
        # assigned through a mask as below; 0-d arrays can.
        information = [np.asarray(1.0 / t) for t in totals]
        if has_gaps:
            for info in information:
                info[np.isnan(info)] = 0.0
        inverse_total = 1.0 / sum(information)
        weights_sq = [np.asarray(np.square(info * inverse_total)) for info in information]
    # A zero-variance pair (a zero error budget) takes all the weight: NaN → 1 keeps it finite.
    for weight_sq in weights_sq:
        if not np.isfinite(weight_sq).all():
            weight_sq[np.isnan(weight_sq)] = 1.0
    combined: dict[str, np.ndarray] = {}
    for source in pair_variances[0]:
        value = np.zeros(np.shape(totals[0]))
        for weight_sq, variances in zip(weights_sq, pair_variances):
            part = np.asarray(weight_sq * variances[source])
            if has_gaps:
                part[np.isnan(part)] = 0.0
            value += part
        if has_gaps:
            value[~np.isfinite(inverse_total)] = np.nan
        combined[source] = value
    return combined
