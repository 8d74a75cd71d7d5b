"""Turns (Dubins), the wind triangle, the greedy sorties and the days, against independent calculations."""

from __future__ import annotations

import math

import pytest
from hypothesis import assume, example, given, settings
from hypothesis import strategies as st

from planner_gui.core.plan_error import PlanError
from planner_gui.core.sorties import (Aircraft, DayRule, Link, Sortie, TimedLine, Wind, assign_days,
                                      ground_speed_kmh, job_days, plan_sorties)
from planner_gui.core.turns import dubins_path, parallel_turn_m, sample_path, turn_radius_m


def test_turn_radius_by_hand():
    # 650 km/h = 180.556 m/s; tan 25° = 0.466308; r = 180.556² / (9.80665 · 0.466308) = 7129.0 m.
    assert turn_radius_m(650, 25) == pytest.approx(180.5556 ** 2 / (9.80665 * 0.4663077), rel=1e-5)


@settings(max_examples=200, deadline=None)
@given(st.floats(0.0, 8.0), st.floats(200.0, 20_000.0), st.sampled_from([1, -1]), st.floats(0, 2 * math.pi))
def test_opposite_parallels_match_the_closed_forms(spacing_over_r, radius, side, rotation):
    """§17: πr + (s − 2r) for s ≥ 2r, r(π + 4 arccos((s + 2r)/(4r))) for s < 2r, the lines in any direction."""
    s = spacing_over_r * radius
    # Exit heading `rotation`, the next line `s` to the right (side 1) or left (−1), flown the other way.
    ex, ey = side * s * math.cos(rotation), -side * s * math.sin(rotation)
    path = dubins_path((0.0, 0.0, rotation), (ex, ey, rotation + math.pi), radius)
    r = radius
    expected = math.pi * r + (s - 2 * r) if s >= 2 * r else r * (math.pi + 4 * math.acos((s + 2 * r) / (4 * r)))
    assert path.length_m == pytest.approx(expected, rel=1e-9, abs=1e-6)
    assert parallel_turn_m(s, r) == pytest.approx(expected, rel=1e-12)


@settings(max_examples=200, deadline=None)
@given(st.floats(-30_000, 30_000), st.floats(-30_000, 30_000), st.floats(0, 2 * math.pi), st.floats(0, 2 * math.pi),
       st.floats(500, 10_000))
@example(0.0, 1e-5, 0.0, 0.0, 500.0)  # RLR's middle circle, 2π, had wrapped to 0: a path of length 0 for 10 µm
@example(0.0, -1e-5, 0.0, 0.0, 5003.0)  # 10 µm behind: LSR's first arc, 2π − ε, had come out as ε
def test_every_path_reaches_the_end_pose_and_is_no_shorter_than_the_chord(x, y, b0, b1, radius):
    path = dubins_path((0.0, 0.0, b0), (x, y, b1), radius)
    points = sample_path((0.0, 0.0, b0), path, step_m=radius / 50)
    assert points[-1][0] == pytest.approx(x, abs=1e-6 * (radius + abs(x)))
    assert points[-1][1] == pytest.approx(y, abs=1e-6 * (radius + abs(y)))
    (xa, ya), (xb, yb) = points[-2], points[-1]
    if math.hypot(xb - xa, yb - ya) > 1e-9:
        heading = math.atan2(xb - xa, yb - ya)  # of the last chord: within half a step's turn of b1
        assert abs((heading - b1 + math.pi) % (2 * math.pi) - math.pi) < 0.02
    assert path.length_m >= math.hypot(x, y) - 1e-6
    # A pose straight ahead on the same heading: the path is the chord.
    ahead = dubins_path((0.0, 0.0, b0), (5 * radius * math.sin(b0), 5 * radius * math.cos(b0), b0), radius)
    assert ahead.length_m == pytest.approx(5 * radius, rel=1e-9)


def _wind_triangle_by_vectors(tas, track_deg, wind_from_deg, wind_kmh):
    """Ground speed by solving air vector + wind vector ∥ track numerically (bisection on the heading)."""
    t = math.radians(track_deg)
    wind_to = math.radians(wind_from_deg + 180.0)
    wx, wy = wind_kmh * math.sin(wind_to), wind_kmh * math.cos(wind_to)

    def across(heading):  # ground vector's component across the track
        gx, gy = tas * math.sin(heading) + wx, tas * math.cos(heading) + wy
        return gx * math.cos(t) - gy * math.sin(t)

    lo, hi = t - 1.5, t + 1.5
    for _ in range(200):
        mid = (lo + hi) / 2
        if (across(lo) > 0) == (across(mid) > 0):
            lo = mid
        else:
            hi = mid
    gx, gy = tas * math.sin(lo) + wx, tas * math.cos(lo) + wy
    return gx * math.sin(t) + gy * math.cos(t)


@settings(max_examples=100, deadline=None)
@given(st.floats(0, 360), st.floats(0, 360), st.floats(0, 300))
def test_ground_speed_is_the_wind_triangle(track, wind_from, wind_speed):
    tas = 650.0
    assert ground_speed_kmh(tas, track, Wind(wind_from, wind_speed)) == pytest.approx(
        _wind_triangle_by_vectors(tas, track, wind_from, wind_speed), rel=1e-7)


def test_head_and_tail_wind_by_hand():
    assert ground_speed_kmh(650, 90, Wind(90, 100)) == pytest.approx(550)
    assert ground_speed_kmh(650, 90, Wind(270, 100)) == pytest.approx(750)
    assert ground_speed_kmh(650, 0, Wind(90, 100)) == pytest.approx(math.sqrt(650 ** 2 - 100 ** 2))
    assert ground_speed_kmh(650, 37, Wind(0, 0)) == 650


def _greedy_by_hand(lines, links, endurance, reserve):
    """The §17 rule written out afresh: each sortie's total recomputed from its members."""
    def total(members):
        ferry = lines[members[0]].ferry_in_h + lines[members[-1]].ferry_back_h
        between = sum(links[k].hours for k in members[:-1])
        return ferry + between + sum(lines[k].on_line_h for k in members)

    groups, current = [], []
    for index in range(len(lines)):
        if current and total(current + [index]) + reserve <= endurance + 1e-12:
            current.append(index)
        else:
            if current:
                groups.append(current)
            current = [index]
    groups.append(current)
    return groups, [total(g) for g in groups]


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(st.floats(0.1, 1.0), st.floats(0.05, 1.0), st.floats(0.1, 1.0), st.floats(0.01, 0.2),
                          st.booleans()), min_size=1, max_size=25))
def test_sorties_follow_the_greedy_rule_and_keep_the_endurance(rows):
    aircraft = Aircraft(endurance_h=4.5, reserve_h=0.75)
    lines = [TimedLine("B", k + 1, a, b, c) for k, (a, b, c, _, _) in enumerate(rows)]
    links = [Link("ferry" if ferry else "turn", h) for (_, _, _, h, ferry) in rows[:-1]]
    groups, hours = _greedy_by_hand(lines, links, 4.5, 0.75)
    sorties = plan_sorties(lines, links, aircraft)
    assert [list(s.lines) for s in sorties] == groups
    for sortie, flight in zip(sorties, hours):
        assert sortie.flight_h == pytest.approx(flight)
        assert sortie.flight_h + aircraft.reserve_h <= aircraft.endurance_h + 1e-9
        assert sortie.reserve_left_h == pytest.approx(4.5 - flight)
    assert sum(s.turns_h + s.transfer_h for s in sorties) == pytest.approx(
        sum(links[k].hours for g in groups for k in g[:-1]))


def test_a_line_no_sortie_can_fly_is_refused_with_its_shortfall():
    lines = [TimedLine("North", 1, 1.0, 1.0, 1.0), TimedLine("North", 2, 2.0, 1.5, 1.0)]
    with pytest.raises(PlanError) as caught:
        plan_sorties(lines, [Link("turn", 0.1)], Aircraft(endurance_h=4.5, reserve_h=0.75))
    text = str(caught.value)
    # 2 + 1.5 + 1 + 0.75 = 5.25 h: 0.75 h more than 4.5 h.
    assert "North" in text and "line 2" in text and "0.75 h more" in text


def _sortie(hours):
    return Sortie(0, (0,), hours, 0.0, 0.0, 0.0, 0.0, 10.0)


def test_days_by_hand():
    rule = DayRule(sorties_per_day=2, max_flight_h_per_day=8, flyable_share=0.5, mobilisation_days=2)
    dated = assign_days([_sortie(3)] * 5, rule)
    assert [s.day for s in dated] == [1, 1, 2, 2, 3]
    days = job_days(dated, rule, crew_people=4)
    # 3 flying days / 0.5 = 6 on site, 3 standby, 4 people × (6 + 2) = 32 crew days.
    assert (days.flying_days, days.days_on_site, days.standby_days, days.crew_days) == (3, 6, 3, 32)

    rule = DayRule(sorties_per_day=3, max_flight_h_per_day=8, flyable_share=0.3, mobilisation_days=1)
    dated = assign_days([_sortie(5), _sortie(4), _sortie(4), _sortie(9)], rule)
    # 5 + 4 > 8: a new day; 4 + 4 = 8 fits; 9 h flies alone.
    assert [s.day for s in dated] == [1, 2, 2, 3]
    days = job_days(dated, rule, crew_people=2)
    # ⌈3 / 0.3⌉ = 10 on site, 7 standby, 2 × (10 + 1) = 22.
    assert (days.flying_days, days.days_on_site, days.standby_days, days.crew_days) == (3, 10, 7, 22)
    assert job_days([], rule, 2).days_on_site == 0


def _rot_cw(v):
    return (v[1], -v[0])


def _arc(centre, a, b, turn, r):
    """Length travelled on the circle about ``centre`` from a to b, counter-clockwise (turn +1) or clockwise."""
    start = math.atan2(a[1] - centre[1], a[0] - centre[0])
    end = math.atan2(b[1] - centre[1], b[0] - centre[0])
    delta = ((end - start) * turn) % (2 * math.pi)
    return r * (0.0 if delta > 2 * math.pi - 1e-12 else delta)


def _shortest_by_tangents(p0, b0, p1, b1, r):
    """Every curve-straight-curve and curve-curve-curve path built from tangent circles, the shortest kept:
    the plane geometry of Dubins' result, written afresh (x east, y north, bearings clockwise from north)."""
    h0, h1 = (math.sin(b0), math.cos(b0)), (math.sin(b1), math.cos(b1))
    best = math.inf
    for t0 in (1, -1):  # +1: a left (counter-clockwise) turn
        c0 = (p0[0] - t0 * r * h0[1], p0[1] + t0 * r * h0[0])
        for t1 in (1, -1):
            c1 = (p1[0] - t1 * r * h1[1], p1[1] + t1 * r * h1[0])
            dx, dy = c1[0] - c0[0], c1[1] - c0[1]
            d = math.hypot(dx, dy)
            k = -r * (t1 - t0)
            if d > 1e-12 and d * d >= k * k:
                straight = math.sqrt(d * d - k * k)
                phi = math.atan2(dy, dx) - math.atan2(-k, straight)
                u = (math.cos(phi), math.sin(phi))
                w = _rot_cw(u)
                q0 = (c0[0] + r * t0 * w[0], c0[1] + r * t0 * w[1])
                q1 = (c1[0] + r * t1 * w[0], c1[1] + r * t1 * w[1])
                best = min(best, _arc(c0, p0, q0, t0, r) + straight + _arc(c1, q1, p1, t1, r))
            if t0 == t1 and 0 < d < 4 * r:
                height = math.sqrt(4 * r * r - d * d / 4)
                for side in (1, -1):
                    cm = ((c0[0] + c1[0]) / 2 - side * height * dy / d, (c0[1] + c1[1]) / 2 + side * height * dx / d)
                    q0 = ((c0[0] + cm[0]) / 2, (c0[1] + cm[1]) / 2)
                    q1 = ((cm[0] + c1[0]) / 2, (cm[1] + c1[1]) / 2)
                    best = min(best, _arc(c0, p0, q0, t0, r) + _arc(cm, q0, q1, -t0, r) + _arc(c1, q1, p1, t1, r))
    return best


@settings(max_examples=400, deadline=None)
@given(st.floats(-40_000, 40_000), st.floats(-40_000, 40_000), st.floats(0, 2 * math.pi), st.floats(0, 2 * math.pi),
       st.floats(500, 10_000))
@example(0.0, 7.0, 6.283185307179585, 6.283185307179585, 500.0)  # a bearing of 2π − ε looped a whole circle
def test_the_path_is_the_shortest_of_the_tangent_circle_paths(x, y, b0, b1, radius):
    # Below a millimetre apart the answer jumps between 0 and a whole circle on float noise: no turn is there.
    assume(math.hypot(x, y) > 1e-3)
    path = dubins_path((0.0, 0.0, b0), (x, y, b1), radius)
    expected = _shortest_by_tangents((0.0, 0.0), b0, (x, y), b1, radius)
    assert path.length_m == pytest.approx(expected, rel=1e-9, abs=1e-6 * radius)
