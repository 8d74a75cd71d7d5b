"""Graham's equations typed straight from the paper, for tests to compare the core with."""

from __future__ import annotations

import math


def equation_3_parts(g1: float, g2: float, h: float, sr: float, sa: float, sb: float) -> dict[str, float]:
    """The three variances of Eq. 3 (range, across σa, vertical σb), m²."""
    r1, r2, s = math.hypot(g1, h), math.hypot(g2, h), g2 - g1
    return {
        "range": (g1**2 * r2**2 + g2**2 * r1**2) / (h**2 * s**2) * sr**2,
        "across": 2 * g1**2 * g2**2 / (h**2 * s**2) * sa**2,
        "vertical": (g1**2 + g2**2) / s**2 * sb**2,
    }


def equation_3(g1: float, g2: float, h: float, sr: float, sa: float, sb: float) -> float:
    """σz² of Eq. 3 with its two companions, m²."""
    return sum(equation_3_parts(g1, g2, h, sr, sa, sb).values())


def equation_11(x: float, y: float, h: float, sr: float, psi_rad: float, sv: float, sa: float) -> float:
    """σz of Eq. 11 (σa here is across track, sv the vertical error), m."""
    return math.sqrt((x * x + y * y + 2 * h * h) * sr**2 + 2 * x * x * y * y * psi_rad**2
                     + 2 * h * h * sv**2 + (x * x + y * y) * sa**2) / (2 * h)
