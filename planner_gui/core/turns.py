"""Turns between flight lines: the shortest path of bounded curvature between two poses (Dubins 1957).

An aircraft at true airspeed V banked at φ turns on a circle of radius r = V²/(g·tan φ).  The shortest
path from one pose (position and heading) to another with curvature at most 1/r is one of six *Dubins
words*: three arcs and straights, LSL, RSR, LSR, RSL (curve–straight–curve) or RLR, LRL (three curves).
This module computes all six in closed form and keeps the shortest (SPEC §17).

Poses are in a plane in metres, ``(x, y, heading)`` with the heading a bearing in radians clockwise from
+y (a compass bearing when x is east and y north).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

G_M_S2 = 9.80665
"""Standard gravity (m/s²)."""

TWO_PI = 2.0 * math.pi
COINCIDENT = 1e-12
"""Distance between turn circles, in radii, below which two circles are one."""


def turn_radius_m(true_airspeed_kmh: float, bank_deg: float) -> float:
    """Radius of a coordinated level turn, r = V²/(g·tan φ) (m).

    Parameters
    ----------
    true_airspeed_kmh
        V, km/h.
    bank_deg
        φ, degrees, 0 < φ < 90.
    """
    speed = true_airspeed_kmh / 3.6
    return speed * speed / (G_M_S2 * math.tan(math.radians(bank_deg)))


@dataclass(frozen=True)
class DubinsPath:
    """A Dubins path: its word (``"LSL"`` …), the three segment lengths (m) and the radius (m)."""

    word: str
    segments_m: tuple[float, float, float]
    radius_m: float

    @property
    def length_m(self) -> float:
        return sum(self.segments_m)


ANGLE_EPS = 1e-9
"""Turns closer to a whole circle than this (rad) are none: float noise in a bearing of 2π − ε must not
add a loop of 2πr to a path (found by the tangent-circle property test: 7 m became 3,149 m)."""


def _mod2pi(angle: float) -> float:
    turned = angle % TWO_PI
    return 0.0 if turned > TWO_PI - ANGLE_EPS else turned


def _words(alpha: float, beta: float, d: float) -> dict[str, tuple[float, float, float] | None]:
    """Normalised segment lengths (t, p, q) of each word, radius 1 (Shkel & Lumelsky 2001), None when the
    word does not exist.  ``alpha``/``beta``: the start/end headings measured from the line joining the
    two points (counter-clockwise), ``d``: their distance / r."""
    sa, ca, sb, cb = math.sin(alpha), math.cos(alpha), math.sin(beta), math.cos(beta)
    cab = math.cos(alpha - beta)
    # 2 − 2·cos(α − β) without the cancellation that loses circles a hair apart.
    apart = 4.0 * math.sin((alpha - beta) / 2.0) ** 2
    words: dict[str, tuple[float, float, float] | None] = {}

    # LSL and RSR on one circle (p = 0, the end on the start's turn circle): the tangent's angle is 0/0, and
    # the two arcs are one arc of the heading change (a naive split can add a whole circle).
    p2 = apart + d * d + 2 * d * (sa - sb)
    if p2 < COINCIDENT ** 2:
        words["LSL"] = (_mod2pi(beta - alpha), 0.0, 0.0) if p2 > -COINCIDENT else None
    else:
        angle = math.atan2(cb - ca, d + sa - sb)
        words["LSL"] = (_mod2pi(angle - alpha), math.sqrt(p2), _mod2pi(beta - angle))

    p2 = apart + d * d + 2 * d * (sb - sa)
    if p2 < COINCIDENT ** 2:
        words["RSR"] = (_mod2pi(alpha - beta), 0.0, 0.0) if p2 > -COINCIDENT else None
    else:
        angle = math.atan2(ca - cb, d - sa + sb)
        words["RSR"] = (_mod2pi(alpha - angle), math.sqrt(p2), _mod2pi(angle - beta))

    p2 = -2 + d * d + 2 * cab + 2 * d * (sa + sb)
    if p2 >= 0:
        p = math.sqrt(p2)
        angle = math.atan2(-ca - cb, d + sa + sb) - math.atan2(-2.0, p)
        words["LSR"] = (_mod2pi(angle - alpha), p, _mod2pi(angle - beta))
    else:
        words["LSR"] = None

    p2 = -2 + d * d + 2 * cab - 2 * d * (sa + sb)
    if p2 >= 0:
        p = math.sqrt(p2)
        angle = math.atan2(ca + cb, d - sa - sb) - math.atan2(2.0, p)
        words["RSL"] = (_mod2pi(alpha - angle), p, _mod2pi(beta - angle))
    else:
        words["RSL"] = None

    tmp = (6.0 - d * d + 2 * cab + 2 * d * (sa - sb)) / 8.0
    if abs(tmp) <= 1.0:
        p = TWO_PI - math.acos(tmp)  # in [π, 2π]: a wrap of 2π to 0 would drop the middle circle
        t = _mod2pi(alpha - math.atan2(ca - cb, d - sa + sb) + p / 2.0)
        words["RLR"] = (t, p, _mod2pi(alpha - beta - t + p))
    else:
        words["RLR"] = None

    tmp = (6.0 - d * d + 2 * cab + 2 * d * (sb - sa)) / 8.0
    if abs(tmp) <= 1.0:
        p = TWO_PI - math.acos(tmp)  # in [π, 2π]: a wrap of 2π to 0 would drop the middle circle
        t = _mod2pi(-alpha + math.atan2(-ca + cb, d + sa - sb) + p / 2.0)
        words["LRL"] = (t, p, _mod2pi(beta - alpha + p - t))
    else:
        words["LRL"] = None
    return words


def dubins_path(start: tuple[float, float, float], end: tuple[float, float, float], radius_m: float) -> DubinsPath:
    """The shortest path of curvature ≤ 1/``radius_m`` from pose ``start`` to pose ``end``.

    Parameters
    ----------
    start, end
        ``(x_m, y_m, bearing_rad)``, the bearing clockwise from +y.
    radius_m
        r, the least turn radius (m), > 0.
    """
    x0, y0, bearing0 = start
    x1, y1, bearing1 = end
    # The words are written for angles counter-clockwise from +x: a bearing b is the angle π/2 − b.
    theta0, theta1 = math.pi / 2 - bearing0, math.pi / 2 - bearing1
    dx, dy = x1 - x0, y1 - y0
    d = math.hypot(dx, dy) / radius_m
    phi = math.atan2(dy, dx) if d > 0 else 0.0
    alpha, beta = _mod2pi(theta0 - phi), _mod2pi(theta1 - phi)
    best: DubinsPath | None = None
    for word, lengths in _words(alpha, beta, d).items():
        if lengths is None:
            continue
        # No path is shorter than the chord: a word that claims so has lost a whole circle to rounding (a pose
        # micrometres behind on the same heading, where an arc of 2π − ε comes out as ε).
        if sum(lengths) < d * (1.0 - 1e-9):
            continue
        path = DubinsPath(word, tuple(v * radius_m for v in lengths), radius_m)  # type: ignore[arg-type]
        if best is None or path.length_m < best.length_m - 1e-9:
            best = path
    assert best is not None  # LSL/RSR/LSR/RSL: at least one exists for every pair of poses
    return best


def sample_path(start: tuple[float, float, float], path: DubinsPath, step_m: float = 100.0
                ) -> list[tuple[float, float]]:
    """Points along ``path`` from ``start`` every ``step_m`` or less (for drawing and for checking)."""
    x, y, bearing = start
    points = [(x, y)]
    r = path.radius_m
    for kind, length in zip(path.word, path.segments_m):
        count = max(1, math.ceil(length / step_m))
        ds = length / count
        for _ in range(count):
            if kind == "S":
                x += ds * math.sin(bearing)
                y += ds * math.cos(bearing)
            else:
                turn = ds / r * (1.0 if kind == "R" else -1.0)  # R: the bearing grows (clockwise)
                # Exact arc step: chord along the mean bearing.
                chord = 2.0 * r * math.sin(abs(turn) / 2.0)
                mean = bearing + turn / 2.0
                x += chord * math.sin(mean)
                y += chord * math.cos(mean)
                bearing += turn
            points.append((x, y))
    return points


def parallel_turn_m(spacing_m: float, radius_m: float) -> float:
    """Shortest turn between opposite-direction parallel lines ``spacing_m`` apart, ends level (SPEC §17):
    πr + (s − 2r) for s ≥ 2r, r(π + 4·arccos((s + 2r)/(4r))) for s < 2r (m)."""
    s, r = spacing_m, radius_m
    if s >= 2 * r:
        return math.pi * r + (s - 2 * r)
    return r * (math.pi + 4.0 * math.acos((s + 2 * r) / (4 * r)))
