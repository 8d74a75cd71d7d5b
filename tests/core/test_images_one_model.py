"""Satellite images go through the one σz model (SPEC §16, §20): `core.images` combines them.

Independent routes: a weighted least squares of a satellite pair written here from the sensors' positions
(the Earth's centre, the sensor on its orbit sphere found by solving |C − S| = R + H, its own nadir and
across-track directions from those positions, not from `core.sphere`); and, for parallel lines, the closed
form of Section 15 (`rigorous_variances` of plain `Images`) against the same lines stated as general images.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from planner_gui.core.elevation_error import ErrorBudget
from planner_gui.core.image_scenario import images_scenario_from_dict, point_result
from planner_gui.core.images import SOURCES_3, Images, combine
from planner_gui.core.images3d import images_at_point, images_variances_batch, with_default_matching
from planner_gui.core.sphere import gaussian_mean_radius_m
from earth_centred import earth_centred_sigma_z2

# An ascending and a descending RADARSAT-1 pass crossing over a block at 45° N, with navigation errors.
SCENARIO = {"mode": "images", "sensor": "RADARSAT-1", "beams": ["F1", "F5"], "passes": ["ascending", "descending"],
            "latitude_deg": 45.0, "sigma_range_m": 1.0, "sigma_across_m": 2.0, "sigma_vertical_m": 3.0,
            "sigma_along_m": 1.5, "required_sigma_z_m": 10}


def _independent_sigma_z(scenario) -> float:
    """σz² = [(AᵀWA)⁻¹]_zz, the design and weights built from the sensors' positions in the point's frame."""
    radius = float(gaussian_mean_radius_m(scenario.latitude_deg))
    height = scenario.altitude_m
    centre = np.array([0.0, 0.0, -radius])
    rows, variances = [], []
    for image in with_default_matching(scenario.images):
        theta, alpha = math.radians(image.incidence_deg), math.radians(image.look_azimuth_deg)
        look = np.array([math.sin(alpha), math.cos(alpha), 0.0])  # sensor → point, horizontal
        ray = -math.sin(theta) * look + np.array([0.0, 0.0, math.cos(theta)])  # point → sensor
        # |P + r·ray − C| = R + H for the sensor's distance r (the quadratic's positive root).
        b_half = ray @ (-centre)
        r = -b_half + math.sqrt(b_half**2 - (centre @ centre - (radius + height) ** 2))
        sensor = r * ray
        up = (sensor - centre) / np.linalg.norm(sensor - centre)  # the sensor's own vertical
        down_ray = -ray
        across = down_ray - (down_ray @ up) * up
        across /= np.linalg.norm(across)  # the sensor's horizontal across-track direction
        track = np.array([math.cos(alpha), -math.sin(alpha), 0.0])
        sigma_m = image.ground_pixel_m * image.matching_px / math.sqrt(2.0)
        # Range: −ray·dP = dR − ray·dS, dS = σ_across·across + σ_vertical·up (independent).
        rows.append(-ray)
        variances.append(image.sigma_range_m**2 + (ray @ across) ** 2 * image.sigma_across_m**2
                         + (ray @ up) ** 2 * image.sigma_vertical_m**2 + (math.sin(theta) * sigma_m) ** 2)
        rows.append(track)
        variances.append(image.sigma_along_m**2 + sigma_m**2)
    design = np.array(rows)
    normal = design.T @ np.diag(1.0 / np.array(variances)) @ design
    return math.sqrt(np.linalg.inv(normal)[2, 2])


def test_a_satellite_pair_equals_a_least_squares_written_from_the_sensors_positions():
    scenario = images_scenario_from_dict(SCENARIO)
    got = point_result(scenario)["point_sigma_z_m"]
    assert got == pytest.approx(_independent_sigma_z(scenario), rel=1e-9)
    # The crossing really is one: ascending and descending tracks at 45° N are not parallel (161°).
    assert 150.0 < point_result(scenario)["pairs"][0]["azimuth_difference_deg"] < 170.0


def test_every_combination_of_a_satellite_pair_is_the_pair_itself():
    scenario = images_scenario_from_dict(SCENARIO)
    rigorous = point_result(scenario)["point_sigma_z_m"]
    arrays = {name: np.array([getattr(im, name) for im in with_default_matching(scenario.images)])
              for name in ("incidence_deg", "look_azimuth_deg", "off_nadir_deg", "sigma_range_m", "sigma_across_m",
                           "sigma_vertical_m", "sigma_along_m")}
    matching = np.array([im.ground_pixel_m * im.matching_px / math.sqrt(2) for im in with_default_matching(scenario.images)])
    for combination, reduction in (("paper", "all"), ("rigorous", "best-pair"), ("paper", "best-pair")):
        variances = images_variances_batch(**arrays, matching_m=matching, combination=combination, reduction=reduction)
        assert math.sqrt(sum(float(v) for v in variances.values())) == pytest.approx(rigorous, rel=1e-9)


def _two_image_least_squares(theta, alpha, errors, pair):
    """σz² of images ``pair`` by the least squares of their rays (flat Earth, navigation errors only)."""
    rows, weights = [], []
    for k in pair:
        t, a = math.radians(theta[k]), math.radians(alpha[k])
        rows += [[math.sin(t) * math.sin(a), math.sin(t) * math.cos(a), -math.cos(t)], [math.cos(a), -math.sin(a), 0]]
        sr, sa, sv, sl = errors
        weights += [1 / (sr**2 + (math.sin(t) * sa) ** 2 + (math.cos(t) * sv) ** 2), 1 / sl**2]
    a_matrix = np.array(rows)
    return np.linalg.inv(a_matrix.T @ np.diag(weights) @ a_matrix)[2, 2]


def test_three_crossing_images_paper_and_best_pair_from_independent_pairs():
    theta, alpha = [30.0, 42.0, 35.0], [80.0, 150.0, 260.0]
    errors = (1.0, 2.0, 3.0, 1.5)
    images = images_at_point(np.array(theta), np.array(alpha), sigma_range_m=errors[0], sigma_across_m=errors[1],
                             sigma_vertical_m=errors[2], sigma_along_m=errors[3])
    pairs = {p: _two_image_least_squares(theta, alpha, errors, p) for p in ((0, 1), (0, 2), (1, 2))}
    best = sum(float(v) for k, v in combine(images, "rigorous", "best-pair").items() if k != "orthogonality")
    assert best == pytest.approx(min(pairs.values()), rel=1e-9)
    # Graham: the nearest image (smallest ground range: θ 30°) paired with each other, inverse variance.
    paper = sum(float(v) for k, v in combine(images, "paper").items() if k != "orthogonality")
    assert paper == pytest.approx(1 / (1 / pairs[(0, 1)] + 1 / pairs[(0, 2)]), rel=1e-9)
    rigorous = sum(float(v) for k, v in combine(images, "rigorous").items() if k != "orthogonality")
    assert rigorous <= best * (1 + 1e-12)


@settings(max_examples=150, deadline=None)
@given(n=st.integers(2, 5), seed=st.integers(0, 10_000), sr=st.floats(0.1, 20), sa=st.floats(0, 40),
       sv=st.floats(0, 40), combination=st.sampled_from(["rigorous", "paper"]),
       reduction=st.sampled_from(["all", "best-pair"]), heading=st.floats(0, 360))
def test_parallel_lines_as_general_images_equal_the_closed_form(n, seed, sr, sa, sv, combination, reduction, heading):
    rng = np.random.default_rng(seed)
    g = rng.uniform(-40_000, 40_000, (n, 7))
    v = rng.uniform(2_000, 12_000, (n, 1))
    valid = rng.random((n, 7)) > 0.2
    assume(np.all(np.abs(g) > 500))
    budget = ErrorBudget(sr, sa, sv)
    plain = combine(Images(g, v, valid, budget), combination, reduction)
    general = combine(Images(g, v, valid, budget, azimuth_deg=np.full((n, 1), heading)), combination, reduction)
    total = sum(np.asarray(plain[s]) for s in SOURCES_3)
    scale = np.nanmax(total) if np.any(np.isfinite(total)) else 1.0  # one source may be ~0 (σ of 1e-157 m)
    for source in SOURCES_3:
        a, b = plain[source], general[source]
        assert np.array_equal(np.isnan(a), np.isnan(b))
        np.testing.assert_allclose(np.nan_to_num(b), np.nan_to_num(a), rtol=1e-7, atol=1e-9 * scale)
    assert np.all(np.nan_to_num(general["along"]) == 0) and np.all(np.nan_to_num(general["matching"]) == 0)


def test_an_images_scenario_s_combination_follows_the_one_model_and_evaluate_gives_both():
    # Three images: the paper's combination is optimistic beside the least squares (SPEC §16).
    three = {"mode": "images", "latitude_deg": 45.0, "required_sigma_z_m": 10, "sigma_range_m": 1.0,
             "images": [{"incidence_deg": 30, "look_azimuth_deg": 80}, {"incidence_deg": 42, "look_azimuth_deg": 150},
                        {"incidence_deg": 35, "look_azimuth_deg": 260}]}
    rigorous = point_result(images_scenario_from_dict(three))
    paper = point_result(images_scenario_from_dict(dict(three, combination="paper")))
    assert rigorous["combination"] == "rigorous" and paper["combination"] == "paper"
    assert rigorous["point_sigma_z_m"] == rigorous["rigorous"]["point_sigma_z_m"]
    assert paper["point_sigma_z_m"] == paper["paper"]["point_sigma_z_m"] == rigorous["paper"]["point_sigma_z_m"]
    # Independent: the least squares of the three rays and Graham's pairs of the nearest (θ 30°) with the others.
    theta, alpha = [30.0, 42.0, 35.0], [80.0, 150.0, 260.0]
    pairs = {p: _range_only(theta, alpha, p) for p in ((0, 1), (0, 2))}
    assert paper["point_sigma_z_m"] ** 2 == pytest.approx(1 / (1 / pairs[(0, 1)] + 1 / pairs[(0, 2)]), rel=1e-6)
    assert rigorous["point_sigma_z_m"] ** 2 == pytest.approx(_range_only(theta, alpha, (0, 1, 2)), rel=1e-6)
    assert paper["point_sigma_z_m"] < rigorous["point_sigma_z_m"]


def _range_only(theta, alpha, rows):
    """σz² of range equations only (σR 1 m; the azimuth rows have no error: weighted 10¹², the model's floor
    gives them 10¹² too, so the two agree to about 10⁻⁸)."""
    design, weights = [], []
    for k in rows:
        t, a = math.radians(theta[k]), math.radians(alpha[k])
        design += [[math.sin(t) * math.sin(a), math.sin(t) * math.cos(a), -math.cos(t)], [math.cos(a), -math.sin(a), 0]]
        weights += [1.0, 1e12]
    a_matrix = np.array(design)
    return np.linalg.inv(a_matrix.T @ np.diag(weights) @ a_matrix)[2, 2]


@settings(max_examples=100, deadline=None)
@given(g1=st.floats(5_000, 60_000), gap=st.floats(5_000, 40_000), h=st.floats(3_000, 12_000),
       sr=st.floats(1, 20), sa=st.floats(0, 30), sv=st.floats(0, 30), opposite=st.booleans())
def test_flat_lines_on_the_sphere_equal_an_earth_centred_intersection(g1, gap, h, sr, sa, sv, opposite):
    from planner_gui.core.images import on_sphere, rigorous_variances, stack

    radius = 6_371_000.0
    g2 = -(g1 + gap) if opposite else g1 + gap
    # The §16 stereo rule voids a pair converging < 1°: keep the pairs clear of it (the sphere shifts it).
    assume(abs(math.atan2(h, g1) - math.atan2(h, g2)) > math.radians(1.1))
    images = on_sphere(stack([np.array([g1]), np.array([g2])], [h, h], ErrorBudget(sr, sa, sv)), radius)
    got = sum(float(np.ravel(v)[0]) for k, v in rigorous_variances(images).items() if k != "orthogonality")
    assert got == pytest.approx(earth_centred_sigma_z2([g1, g2], [h, h], radius, (sr, sa, sv)), rel=1e-7)


def test_the_sphere_matters_at_airborne_ranges_and_vanishes_as_the_radius_grows():
    from planner_gui.core.images import on_sphere, rigorous_variances, stack

    def sigma(radius):
        images = stack([np.array([46_000.0]), np.array([61_000.0])], [6_000.0, 6_000.0], ErrorBudget(15, 30, 30))
        images = images if radius is None else on_sphere(images, radius)
        return math.sqrt(sum(float(np.ravel(v)[0]) for k, v in rigorous_variances(images).items()
                             if k != "orthogonality"))

    flat, round_earth, huge = sigma(None), sigma(6_371_000.0), sigma(6.371e12)
    assert huge == pytest.approx(flat, rel=1e-6)
    assert abs(round_earth - flat) / flat > 0.01  # the 166 m drop at 46 km changes σz by more than 1 %


@pytest.mark.parametrize("look", ["same-side", "opposite-side"])
def test_an_airborne_scenario_on_the_sphere_equals_the_earth_centred_intersection(look):
    from planner_gui.core.evaluation import parallel_variances
    from planner_gui.core.images import AIRBORNE_SPHERE_RADIUS_M
    from planner_gui.project.scenario import Scenario

    flat = Scenario.create(name="GEMS", look=look, altitude_m=6_000, near_range_m=9_000, swath_m=37_000,
                           spacing_m=15_000 if look == "same-side" else 40_000)
    round_earth = flat.with_changes(earth="sphere")
    ground = np.array([12_000.0, 20_000.0])
    got = parallel_variances(round_earth, ground)
    total = sum(np.asarray(got[s]) for s in ("range", "across", "vertical"))
    partner = ground + 15_000 if look == "same-side" else ground - 40_000
    for k, g in enumerate(ground):
        expected = earth_centred_sigma_z2([g, partner[k]], [6_000, 6_000], AIRBORNE_SPHERE_RADIUS_M, (15, 30, 30))
        assert total[k] == pytest.approx(expected, rel=1e-7)
    flat_total = sum(np.asarray(parallel_variances(flat, ground)[s]) for s in ("range", "across", "vertical"))
    assert not np.allclose(total, flat_total, rtol=1e-3)


def test_earth_is_written_only_for_a_sphere_and_refused_for_right_angle():
    from planner_gui.core.plan_error import PlanError
    from planner_gui.project.scenario import Scenario, scenario_from_dict

    flat = Scenario.create(name="a")
    assert "earth" not in flat.to_dict()
    sphere = flat.with_changes(earth="sphere")
    assert sphere.to_dict()["earth"] == "sphere" and scenario_from_dict(sphere.to_dict()) == sphere
    with pytest.raises(PlanError, match="earth"):
        flat.with_changes(earth="ellipsoid")
    with pytest.raises(PlanError, match="does not apply to right angle"):
        Scenario.create(mode="right-angle", earth="sphere")


@settings(max_examples=100, deadline=None)
@given(n=st.integers(2, 4), seed=st.integers(0, 10_000), sr=st.floats(0.1, 20), sa=st.floats(0, 40),
       sv=st.floats(0, 40))
def test_sphere_images_by_the_closed_form_equal_the_3d_least_squares(n, seed, sr, sa, sv):
    from planner_gui.core.images import general_variances, on_sphere, rigorous_variances

    rng = np.random.default_rng(seed)
    g = rng.uniform(-60_000, 60_000, (n, 5))
    assume(np.all(np.abs(g) > 1_000))
    v = rng.uniform(3_000, 12_000, (n, 1))
    images = on_sphere(Images(g, v, None, ErrorBudget(sr, sa, sv)), 6_371_000.0)
    closed, general = rigorous_variances(images), general_variances(images)
    total = sum(np.asarray(closed[s]) for s in SOURCES_3)
    scale = np.nanmax(total) if np.any(np.isfinite(total)) else 1.0
    for source in SOURCES_3:
        a, b = np.asarray(closed[source]), np.asarray(general[source])
        assert np.array_equal(np.isnan(a), np.isnan(b))
        np.testing.assert_allclose(np.nan_to_num(a), np.nan_to_num(b), rtol=1e-7, atol=1e-9 * scale)


@settings(max_examples=60, deadline=None)
@given(n=st.integers(2, 4), seed=st.integers(0, 10_000), sr=st.floats(0.1, 20), sa=st.floats(0, 40),
       sv=st.floats(0, 40), combination=st.sampled_from(["paper", "rigorous"]),
       reduction=st.sampled_from(["all", "best-pair"]))
def test_sphere_images_combine_alike_by_the_closed_forms_and_the_3d_least_squares(n, seed, sr, sa, sv,
                                                                                 combination, reduction):
    from planner_gui.core.images import on_sphere

    rng = np.random.default_rng(seed)
    g = rng.uniform(-60_000, 60_000, (n, 5))
    assume(np.all(np.abs(g) > 1_000))
    v = rng.uniform(3_000, 12_000, (n, 1))
    images = on_sphere(Images(g, v, rng.random((n, 5)) > 0.15, ErrorBudget(sr, sa, sv)), 6_371_000.0)
    as_3d = Images(images.offset_m, images.height_m, images.valid, images.budget,
                   azimuth_deg=np.full((n, 1), 90.0), off_nadir_rad=images.off_nadir_rad)
    fast, slow = combine(images, combination, reduction), combine(as_3d, combination, reduction)
    total = sum(np.asarray(fast[s]) for s in SOURCES_3)
    scale = np.nanmax(total) if np.any(np.isfinite(total)) else 1.0
    for source in SOURCES_3:
        a, b = np.asarray(fast[source]), np.asarray(slow[source])
        assert np.array_equal(np.isnan(a), np.isnan(b))
        np.testing.assert_allclose(np.nan_to_num(a), np.nan_to_num(b), rtol=1e-7, atol=1e-9 * scale)
