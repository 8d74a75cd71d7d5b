"""The Satellite tab's Apply changes only what its pickers show (issue found trying the app: Apply had dropped
the imagery prices and σ range of the file)."""

from planner_gui.project.image_entries import applied_to, preset_scenario_data

PRICED = {"name": "F1 + F5", "mode": "images", "earth": "sphere", "sensor": "RADARSAT-1", "beams": ["F1", "F5"],
          "passes": ["descending", "descending"], "look_sides": ["right", "right"], "sigma_range_m": 5,
          "required_sigma_z_m": 10, "latitude_deg": 36.2,
          "imagery": {"archive_price_per_km2": 2.0, "tasking_price_per_km2": 8.0, "tasking": ["archive", "new"]}}


def test_the_pickers_fields_change_and_the_files_others_stay():
    picked = preset_scenario_data("F1 + F5", "RADARSAT-1", ["F1", "F5"], ["descending", "ascending"],
                                  ["right", "right"], 8.0, 36.2)
    merged = applied_to(PRICED, picked)
    assert merged["required_sigma_z_m"] == 8.0 and merged["passes"] == ["descending", "ascending"]
    assert merged["sigma_range_m"] == 5 and merged["imagery"] == PRICED["imagery"]


def test_a_blank_latitude_follows_the_block_and_unchanged_pickers_change_nothing():
    picked = preset_scenario_data("F1 + F5", "RADARSAT-1", ["F1", "F5"], ["descending", "descending"],
                                  ["right", "right"], 10)
    assert "latitude_deg" not in applied_to(PRICED, picked)
    same = preset_scenario_data("F1 + F5", "RADARSAT-1", ["F1", "F5"], ["descending", "descending"],
                                ["right", "right"], 10, 36.2)
    assert applied_to(PRICED, same) == PRICED


def test_images_stated_one_by_one_give_way_to_the_presets_with_their_orbit():
    stated = {"name": "Two images", "mode": "images", "altitude_m": 798000, "latitude_deg": 39.6,
              "images": [{"incidence_deg": 38.5}, {"incidence_deg": 46.5}], "required_sigma_z_m": 10,
              "sigma_along_m": 2.0}
    picked = preset_scenario_data("Two images", "RADARSAT-1", ["F1", "F5"], ["descending", "descending"],
                                  ["right", "right"], 10, 39.6)
    merged = applied_to(stated, picked)
    assert "images" not in merged and "altitude_m" not in merged
    assert merged["beams"] == ["F1", "F5"] and merged["sigma_along_m"] == 2.0
