"""An airborne sphere's radius is the Gaussian mean radius at the located block's latitude (SPEC §20).

The radius is computed here from the WGS 84 formulas (M, N of the ellipsoid), not from `core.sphere`; the
σz of a sphere scenario is checked against a least squares in the vertical plane through the Earth's centre
with that radius, and a block at 70° N against one on the equator.
"""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path

import numpy as np
import pytest

from planner_gui.core.evaluation import evaluate, parallel_variances
from planner_gui.core.images import sphere_radius_m
from planner_gui.project import fileformat
from planner_gui.project.commands import SetBlock, apply
from planner_gui.project.scenario import Scenario
from earth_centred import earth_centred_sigma_z2

EXAMPLE = Path(__file__).resolve().parents[2] / "resources" / "examples" / "gems-1975.json"


def _wgs84_gaussian_radius(latitude_deg: float) -> float:
    a, f = 6_378_137.0, 1 / 298.257223563
    e2 = f * (2 - f)
    w2 = 1 - e2 * math.sin(math.radians(latitude_deg)) ** 2
    meridian = a * (1 - e2) / w2**1.5
    normal = a / math.sqrt(w2)
    return math.sqrt(meridian * normal)


@pytest.mark.parametrize("latitude", [0.0, 23.5, 45.0, 70.0, -70.0, 89.0])
def test_the_radius_is_the_wgs84_gaussian_mean_radius_at_the_block(latitude):
    scenario = Scenario.create(earth="sphere", block_latitude_deg=latitude)
    assert sphere_radius_m(scenario) == pytest.approx(_wgs84_gaussian_radius(latitude), rel=1e-12)


def test_an_unlocated_sphere_takes_45_degrees():
    assert sphere_radius_m(Scenario.create(earth="sphere")) == pytest.approx(_wgs84_gaussian_radius(45.0), rel=1e-12)
    # The pole's radius a²/b and the equator's b bracket it (0.7 % apart).
    assert _wgs84_gaussian_radius(0.0) == pytest.approx(6_356_752.314, abs=1e-3)
    assert _wgs84_gaussian_radius(90.0) == pytest.approx(6_378_137.0**2 / 6_356_752.314245, rel=1e-9)


def test_a_sphere_scenario_at_70_north_equals_the_earth_centred_intersection_of_that_radius():
    scenario = Scenario.create(name="GEMS", altitude_m=6_000, near_range_m=9_000, swath_m=37_000, spacing_m=15_000,
                               earth="sphere", block_latitude_deg=70.0)
    ground = np.array([12_000.0, 30_000.0])
    got = parallel_variances(scenario, ground)
    total = sum(np.asarray(got[s]) for s in ("range", "across", "vertical"))
    for k, g in enumerate(ground):
        expected = earth_centred_sigma_z2([g, g + 15_000], [6_000, 6_000], _wgs84_gaussian_radius(70.0), (15, 30, 30))
        assert total[k] == pytest.approx(expected, rel=1e-7)


def _located(latitude: float, earth: str) -> fileformat.Project:
    data = json.loads(EXAMPLE.read_text())
    data["version"] = 2
    data["scenarios"] = [dict(data["scenarios"][0], earth=earth)]
    data["project"]["block"] = {"polygon": [[10.0, latitude - 0.2], [10.5, latitude - 0.2], [10.5, latitude + 0.2],
                                            [10.0, latitude + 0.2]], "heading_deg": 0.0}
    return fileformat.loads(json.dumps(data))


def test_a_block_at_70_north_is_nearer_the_flat_figure_than_one_on_the_equator():
    """The radius grows from the equator (b) to the poles (a²/b): the Earth at 70° N is flatter, so its σz
    lies between the equator's and the flat Earth's, on the same side."""
    sigma = {}
    for latitude, earth in ((0.0, "sphere"), (70.0, "sphere"), (70.0, "flat")):
        project = _located(latitude, earth)
        scenario = project.scenarios[0]
        sigma[latitude, earth] = evaluate(scenario, 200, project.bid.block).mean_sigma_z_m
    equator, north, flat = sigma[0.0, "sphere"], sigma[70.0, "sphere"], sigma[70.0, "flat"]
    assert north != equator
    assert np.sign(north - flat) == np.sign(equator - flat) != 0
    assert abs(north - flat) < abs(equator - flat)


def test_the_latitude_follows_the_block_through_edits_and_is_not_written():
    project = _located(70.0, "sphere")
    assert project.scenarios[0].block_latitude_deg == pytest.approx(70.0, abs=0.01)
    assert "block_latitude_deg" not in project.scenarios[0].to_dict()
    moved = copy.deepcopy(_located(10.0, "flat"))
    apply(project, SetBlock(old=project.block, new=moved.block, old_bid=project.bid, new_bid=moved.bid))
    assert project.scenarios[0].block_latitude_deg == pytest.approx(10.0, abs=0.01)
    apply(project, SetBlock(old=project.block, new=None, old_bid=project.bid, new_bid=moved.bid))
    assert project.scenarios[0].block_latitude_deg is None
    assert sphere_radius_m(project.scenarios[0]) == pytest.approx(_wgs84_gaussian_radius(45.0), rel=1e-12)
    flat = _located(70.0, "flat").scenarios[0]
    assert flat.block_latitude_deg is None  # a flat scenario equals itself anywhere
