"""Shadow and layover along one range profile against closed-form geometry worked out here.

The sensor is at ground range 0, height H.  Each expected extent below comes from a ray or a slant range
written out by hand, not from the code's running extremes.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from planner_gui.terrain.visibility import LAYOVER, SHADOW, local_incidence_deg, profile_visibility

H = 5000.0
STEP = 10.0
G = np.arange(1, 2001) * STEP  # 10 m … 20 km


def bits(z):
    return profile_visibility(np.asarray(z, dtype=float)[None, :], G, H)[0]


def test_flat_ground_is_seen_everywhere():
    assert not bits(np.full(G.size, 321.0)).any()
    assert not profile_visibility(np.full((3, G.size), 200.0, dtype=np.float32), G, H).any()


@pytest.mark.parametrize("step, altitude, height", [(2.0, 12_000.0, 0.0), (1.0, 12_000.0, 1_500.0),
                                                    (0.5, 20_000.0, 300.0), (30.0, 3_000.0, 2_900.0)])
def test_flat_ground_next_to_the_track_on_fine_cells_is_seen_and_a_small_step_still_lays_over(step, altitude,
                                                                                              height):
    # From G = 1 step: R² grows by about 2·G·step a cell, far below H² and, at 12 km, below a float32 step
    # of H²: compared as H² + G² in single precision the first hundred metres laid over themselves.
    ground = np.arange(1, 3001) * step
    assert not profile_visibility(np.full((2, ground.size), height, dtype=np.float32), ground, altitude).any()
    # A step 1 m up after cell 199: the cells past it whose slant range is at most cell 199's lay over
    # (past the step R grows again), nothing else is hidden.
    z = np.full(ground.size, height, dtype=np.float32)
    z[200:] += 1.0
    k = np.arange(ground.size)
    expected = (k >= 200) & (np.hypot(ground, altitude - height - 1.0) <= math.hypot(ground[199], altitude - height))
    found = profile_visibility(z[None, :], ground, altitude)[0]
    np.testing.assert_array_equal((found & LAYOVER) > 0, expected)
    assert not (found & SHADOW).any()


@pytest.mark.parametrize("step", [0.5, 1.0, 2.0])
def test_a_lake_next_to_the_track_below_a_far_plateau_is_seen(step):
    # Flat water at 0 m from G = 1 step, a 2 km plateau beyond: R² of the lake grows by about 2·G·step a
    # cell however high the plateau lies; only the plateau's near edge, which a nearer slant range equals,
    # may lay over.  (Comparing R² less a constant fixed by the whole profile laid the lake over.)
    ground = np.arange(1, 4001) * step
    z = np.zeros((1, ground.size), dtype=np.float32)
    z[0, 2000:] = 2000.0
    found = profile_visibility(z, ground, 12_000.0)[0]
    assert not found[:2000].any()
    expected = np.hypot(ground[2000:], 10_000.0) <= math.hypot(ground[1999], 12_000.0)
    np.testing.assert_array_equal((found[2000:] & LAYOVER) > 0, expected)


@pytest.mark.parametrize("slope_deg, shadowed", [(40.0, True), (20.0, False)])
def test_a_plane_tilted_away_steeper_than_the_depression_angle_is_in_shadow(slope_deg, shadowed):
    # Flat to the edge at G0, then falling away at the slope.  The edge is seen at depression atan(H/G0)
    # = 26.6°; the ray from a cell on the plane to the sensor passes below the edge exactly when
    # tan(slope) > H/G0 (H(G − G0) < G0·tan(slope)·(G − G0)): all of the plane or none of it.
    g0 = 10_000.0
    z = np.where(G <= g0, 0.0, -math.tan(math.radians(slope_deg)) * (G - g0))
    shadow = (bits(z) & SHADOW) > 0
    assert not shadow[G <= g0].any()
    assert shadow[G > g0].all() == shadowed and shadow[G > g0].any() == shadowed
    assert not (bits(z) & LAYOVER).any()


def test_shadow_behind_a_drop_ends_where_the_ray_over_the_edge_meets_the_ground():
    # Flat at 0 to G0, a slope down at 60° for 300 m, then flat at −300·tan60.  The ray from the edge
    # (G0, 0) meets the lower ground z1 at G = G0·(H − z1)/H: shadow from G0 to there.
    g0 = 8_000.0
    drop = 300.0 * math.tan(math.radians(60.0))
    z = np.where(G <= g0, 0.0, np.maximum(-math.tan(math.radians(60.0)) * (G - g0), -drop))
    end = g0 * (H + drop) / H
    shadow = (bits(z) & SHADOW) > 0
    assert not shadow[G <= g0].any()
    assert shadow[(G > g0) & (G < end - STEP)].all()
    assert not shadow[G > end + STEP].any()


def test_a_slope_facing_the_line_steeper_than_the_look_angle_lays_over():
    # Flat at 0 to G0 = 4 km, then rising toward the far range at 60° to a top at zt = 500 m, flat after.
    # The look angle there is atan(G/(H − z)) ≤ atan(4289/4500) = 43.6° < 60°: the slant range falls
    # along the whole slope.  Beyond the top, a cell's return arrives with or before the foot's while
    # G² + (H − zt)² ≤ G0² + H²: layover up to G = √(G0² + H² − (H − zt)²).
    g0, top = 4_000.0, 500.0
    z = np.clip(math.tan(math.radians(60.0)) * (G - g0), 0.0, top)
    layover = (bits(z) & LAYOVER) > 0
    end = math.sqrt(g0**2 + H**2 - (H - top) ** 2)
    assert not layover[G <= g0].any()
    assert layover[(G > g0) & (G <= end - STEP)].all()
    assert not layover[G > end + STEP].any()


def test_a_slope_facing_the_line_gentler_than_the_look_angle_does_not_lay_over():
    # Rising at 30° from G0 = 10 km: the look angle there is atan(10000/5000) = 63° > 30°, and stays
    # above 30° up the slope (the ground never gets within 45° of the sensor below 2.4 km).
    g0 = 10_000.0
    z = np.clip(math.tan(math.radians(30.0)) * (G - g0), 0.0, 2_000.0)
    assert not (bits(z) & LAYOVER).any()


def test_a_step_up_lays_over_and_a_step_down_shadows():
    g0, s = 6_000.0, 400.0
    # Up: the first cell on the step, at G0 + STEP, is nearer in slant range than the last one below
    # (R² = (G0 + 10)² + (H − s)² < G0² + H²); layover lasts while G² + (H − s)² ≤ G0² + H².
    up = bits(np.where(G <= g0, 0.0, s))
    end = math.sqrt(g0**2 + H**2 - (H - s) ** 2)
    assert ((up & LAYOVER) > 0)[(G > g0) & (G <= end - STEP)].all()
    assert not ((up & LAYOVER) > 0)[G > end + STEP].any()
    assert not (up & SHADOW).any()
    # Down: from the edge (G0, s) the ray reaches the ground z = 0 at G0·H/(H − s).
    down = bits(np.where(G <= g0, s, 0.0))
    end = g0 * H / (H - s)
    assert ((down & SHADOW) > 0)[(G > g0) & (G < end - STEP)].all()
    assert not ((down & SHADOW) > 0)[G > end + STEP].any()
    assert not (down & LAYOVER).any()


def test_cells_without_heights_neither_shadow_nor_lay_over():
    # A NODATA hole (NaN) in flat ground: the cells around it and beyond it are seen as on flat ground.
    z = np.zeros(G.size)
    z[(G > 9_000) & (G < 9_500)] = np.nan
    assert not bits(z).any()


def test_local_incidence_on_flat_ground_is_the_look_angle_and_on_a_facing_plane_less():
    flat = local_incidence_deg(np.zeros((3, G.size)), G, H, STEP)
    assert flat[1, 500] == pytest.approx(math.degrees(math.atan(G[500] / H)), abs=1e-4)
    # A plane rising toward the far range at 20°: incidence = look angle − 20° (in the plane of the range).
    z = np.tile(math.tan(math.radians(20.0)) * G, (3, 1))
    g = G[500]
    look = math.degrees(math.atan(g / (H - z[0, 500])))
    assert local_incidence_deg(z, G, H, STEP)[1, 500] == pytest.approx(look - 20.0, abs=1e-3)
