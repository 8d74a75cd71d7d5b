"""The Satellite tab (SPEC §20): a project file with images scenarios opens in the app, the tab lists them with
their σz, the preset pickers add and change one in undoable steps, and the file saves them back."""

from __future__ import annotations

import json
import math

import pytest

pytest.importorskip("PySide6")

from planner_gui.resources import example_project_path  # noqa: E402

pytestmark = pytest.mark.qt

IMAGES = {"name": "RADARSAT-1 F1/F5", "mode": "images", "earth": "sphere", "altitude_m": 798000,
          "latitude_deg": 39.6,
          "images": [{"incidence_deg": 38.5, "look_azimuth_deg": 280, "ground_pixel_m": 6.25, "matching_px": 0.3},
                     {"incidence_deg": 46.5, "look_azimuth_deg": 280, "ground_pixel_m": 6.25, "matching_px": 0.3}],
          "required_sigma_z_m": 10}


def _file(tmp_path, only: bool = False):
    data = json.loads(example_project_path().read_text(encoding="utf-8"))
    data["scenarios"] = [IMAGES] if only else [*data["scenarios"][:2], IMAGES]
    path = tmp_path / "satellite.json"
    path.write_text(json.dumps(data), encoding="utf-8")
    return path


def test_a_project_with_images_scenarios_opens_and_lists_them(make_window, tmp_path):
    window = make_window(str(_file(tmp_path)))
    assert len(window.document.project.scenarios) == 2 and len(window.document.project.images) == 1
    window.side_tabs.setCurrentWidget(window.images_tab)  # the list is computed when its tab shows
    panel = window.images_panel
    assert panel.list.rowCount() == 1
    assert panel.list.item(0, 0).text() == "3" and panel.list.item(0, 1).text() == "RADARSAT-1 F1/F5"
    expected = 6.25 * 0.3 / (1 / math.tan(math.radians(38.5)) - 1 / math.tan(math.radians(46.5)))
    assert panel.list.item(0, 3).text() == f"{expected:,.1f}"
    assert panel.list.item(0, 6).text() == "yes"


def test_only_images_scenarios_open_on_the_satellite_tab(make_window, tmp_path):
    window = make_window(str(_file(tmp_path, only=True)))
    assert window.model.rowCount() == 0
    assert window.side_tabs.currentWidget().widget() is window.images_panel


def test_the_pickers_add_a_crossing_pair_undoably_and_it_saves(make_window, tmp_path):
    path = _file(tmp_path)
    window = make_window(str(path))
    window.side_tabs.setCurrentWidget(window.images_tab)  # the list is computed when its tab shows
    panel = window.images_panel
    panel.name.setText("Crossing passes")
    panel.sensor.setCurrentText("RADARSAT-1")
    (beam1, pass1, side1), (beam2, pass2, side2) = panel.image_rows
    beam1.setCurrentText("F1")
    pass1.setCurrentText("ascending")
    beam2.setCurrentText("F5")
    pass2.setCurrentText("descending")
    panel.latitude.setText("45")
    panel.required.setText("15")
    assert panel.add_scenario()
    project = window.document.project
    assert [e.name for e in project.images] == ["RADARSAT-1 F1/F5", "Crossing passes"]
    added = project.images[1].scenario
    assert [im.label for im in added.images] == ["RADARSAT-1 F1 ascending right", "RADARSAT-1 F5 descending right"]
    assert panel.list.rowCount() == 2
    window.undo_stack.undo()
    assert len(window.document.project.images) == 1 and panel.list.rowCount() == 1
    window.undo_stack.redo()
    assert window.files.save()  # File > Save: the window's own path
    assert not window.files.modified
    saved = json.loads(path.read_text(encoding="utf-8"))["scenarios"]
    assert saved[2] == IMAGES and saved[3]["sensor"] == "RADARSAT-1" and saved[3]["passes"] == ["ascending",
                                                                                                "descending"]


def test_a_bad_pick_is_refused_with_nothing_changed(make_window, tmp_path):
    window = make_window(str(_file(tmp_path)))
    panel = window.images_panel
    refused = []
    window.editor.refused.connect(refused.append)
    panel.sensor.setCurrentText("ICEYE")  # no sourced altitude and inclination in the presets
    assert "No sourced altitude" in panel.sources.text()
    assert not panel.add_scenario()
    assert len(window.document.project.images) == 1 and refused and "altitude" in refused[0]
    panel.sensor.setCurrentText("RADARSAT-1")
    panel.required.setText("ten")
    assert not panel.add_scenario()
    assert len(window.document.project.images) == 1


def test_presets_from_unchecked_sources_are_flagged(make_window, tmp_path):
    window = make_window(str(_file(tmp_path)))
    panel = window.images_panel
    panel.sensor.setCurrentText("RADARSAT-1")
    assert "rs1-illuminated — not checked" in panel.sources.text()
    panel.sensor.setCurrentText("TerraSAR-X")
    assert "not checked" not in panel.sources.text()


def test_the_map_shows_the_selected_scenario_s_footprints(make_window, tmp_path):
    import numpy as np

    from planner_gui.project.images import footprints_en

    window = make_window(str(_file(tmp_path)))
    window.side_tabs.setCurrentWidget(window.images_tab)  # the list is computed when its tab shows
    panel = window.images_panel
    panel.sensor.setCurrentText("RADARSAT-1")
    (beam1, pass1, _s1), (beam2, pass2, _s2) = panel.image_rows
    beam1.setCurrentText("F1")
    beam2.setCurrentText("F5")
    pass1.setCurrentText("ascending")
    pass2.setCurrentText("descending")
    panel.latitude.setText("45")
    assert panel.add_scenario()
    entry = window.document.project.images[1]
    rings = footprints_en(window.document.project, entry)
    assert len(rings) == 2
    for (_label, ring), image in zip(rings, entry.scenario.images):
        # Independent: the strip's width across the look is the beam's swath, its long sides along the track.
        alpha = np.radians(image.look_azimuth_deg)
        look = np.array([np.sin(alpha), np.cos(alpha)])
        across = ring[:4] @ look
        assert np.ptp(across) == pytest.approx(50_000.0, rel=1e-9)  # RADARSAT-1 Fine: 50 km swath
        track = np.array([np.cos(alpha), -np.sin(alpha)])
        assert abs(np.ptp(ring[:4] @ track)) > 100_000  # it spans the 100 × 60 km block
    panel.list.selectRow(1)
    assert panel.draw_footprints(1) == 2
    assert panel.draw_footprints(0) == 0  # images stated one by one have no swath


@pytest.mark.parametrize("only", [True, False])
def test_the_app_exports_the_proposal_and_workbook_of_images_scenarios(make_window, qtbot, dialogs, tmp_path, only):
    import openpyxl

    window = make_window(str(_file(tmp_path, only=only)))
    target = tmp_path / "satellite.pdf"
    assert window.proposal_exporter.export(str(target))
    qtbot.waitUntil(lambda: "Exported the proposal" in window.statusBar().currentMessage()
                    or bool(dialogs.errors), timeout=60_000)
    assert not dialogs.errors and target.read_bytes().startswith(b"%PDF")
    book = tmp_path / "satellite.xlsx"
    assert window.export_bid(str(book))
    qtbot.waitUntil(lambda: window.export_job is None or not window.export_job.running, timeout=60_000)
    qtbot.waitUntil(lambda: book.exists() or bool(dialogs.errors), timeout=60_000)
    assert not dialogs.errors
    assert "Images" in openpyxl.load_workbook(book).sheetnames


def test_opening_the_satellite_example_counts_its_images_scenarios(make_window) -> None:
    from planner_gui.resources import resources_dir

    window = make_window(resources_dir() / "examples" / "satellite-stereo.json")
    assert "2 scenarios and 2 images scenarios" in window.statusBar().currentMessage()


def test_the_figures_are_not_computed_while_the_tab_is_hidden(make_window, tmp_path):
    # Issue 24, item 16: images_figures ran on the UI thread on every change of the project, the tab hidden.
    from planner_gui.qt import images_panel as module

    calls = []
    real = module.images_figures
    module.images_figures = lambda project: calls.append(1) or real(project)
    try:
        window = make_window(str(_file(tmp_path)))
        panel = window.images_panel
        assert window.side_tabs.currentWidget() is not window.images_tab
        offer(window, 0)
        assert calls == [] and panel._map is None  # nothing computed, no plot built
        window.side_tabs.setCurrentWidget(window.images_tab)
        assert calls == [1] and panel.list.rowCount() == 1
        window.side_tabs.setCurrentIndex(0)
        offer(window, 1)
        assert calls == [1]
        window.side_tabs.setCurrentWidget(window.images_tab)
        assert calls == [1, 1]
        window.side_tabs.setCurrentIndex(0)
        window.side_tabs.setCurrentWidget(window.images_tab)  # nothing changed meanwhile: not computed again
        assert calls == [1, 1]
    finally:
        module.images_figures = real


def offer(window, row):
    """A change of the bid (the offered option): the images panel's refresh follows every such change."""
    from planner_gui.project import commands as cmd

    old, name = window.document.project.bid.selected_scenario, window.document.scenarios[row].name
    assert window.editor.submit(cmd.SetBid("selected_scenario", old, name)) is None
    assert window.document.project.bid.selected_scenario == name


def test_apply_changes_what_the_pickers_show_and_keeps_the_rest_of_the_scenario(make_window, tmp_path):
    from planner_gui.resources import resources_dir

    data = json.loads((resources_dir() / "examples" / "satellite-stereo.json").read_text(encoding="utf-8"))
    entry = next(s for s in data["scenarios"] if s.get("sensor") and len(s.get("beams", [])) == 2)
    entry.update(sigma_range_m=5, imagery={"archive_price_per_km2": 2.0, "tasking_price_per_km2": 8.0,
                                           "minimum_order_km2": 100.0, "processing_per_image": 300.0,
                                           "tasking": ["archive", "new"]})
    path = tmp_path / "priced.json"
    path.write_text(json.dumps(data), encoding="utf-8")
    window = make_window(str(path))
    window.side_tabs.setCurrentWidget(window.images_tab)
    panel = window.images_panel
    index = next(i for i, e in enumerate(window.document.project.images) if e.data.get("imagery"))
    panel.list.selectRow(index)
    steps = window.undo_stack.count()
    assert not panel.apply_to_selected()  # the pickers show it as it is: nothing to apply, no undo step
    assert window.undo_stack.count() == steps
    panel.required.setText("8")
    assert panel.apply_to_selected()
    changed = window.document.project.images[index].data
    assert changed["required_sigma_z_m"] == 8.0
    assert changed["sigma_range_m"] == 5 and changed["imagery"] == entry["imagery"]  # kept, not dropped
    assert window.undo_stack.count() == steps + 1


def test_two_identical_images_say_why_they_have_no_sigma(make_window, tmp_path):
    # Found trying the app: F1/descending/right twice was added with σz "—" and "no", and no reason.
    window = make_window(str(_file(tmp_path)))
    window.side_tabs.setCurrentWidget(window.images_tab)
    panel = window.images_panel
    panel.name.setText("Same beam twice")
    panel.sensor.setCurrentText("RADARSAT-1")
    for beam, direction, _side in panel.image_rows:
        beam.setCurrentText("F1")
        direction.setCurrentText("descending")
    panel.latitude.setText("45")
    panel.required.setText("15")
    assert panel.add_scenario()
    row = panel.list.rowCount() - 1
    assert panel.list.item(row, 3).text() == "—"
    assert panel.list.item(row, 3).toolTip().startswith("No σz: no pair of images sees the ground")
    assert "0.00°" in panel.list.item(row, 3).toolTip()
    assert panel.list.item(0, 3).toolTip() == ""  # a pair with parallax has its σz and no such words


def test_apply_leaves_images_stated_one_by_one_alone_and_a_file_without_look_sides_unchanged(make_window, tmp_path):
    # Found in review: the pickers cannot show images stated one by one, and Apply replaced them with the
    # previous scenario's presets; a preset scenario without look_sides was changed by an unchanged Apply.
    from planner_gui.resources import resources_dir

    data = json.loads((resources_dir() / "examples" / "satellite-stereo.json").read_text(encoding="utf-8"))
    preset = next(s for s in data["scenarios"] if s.get("sensor") and len(s.get("beams", [])) == 2)
    preset.pop("look_sides", None)
    data["scenarios"].append(IMAGES)
    path = tmp_path / "mixed.json"
    path.write_text(json.dumps(data), encoding="utf-8")
    window = make_window(str(path))
    window.side_tabs.setCurrentWidget(window.images_tab)
    panel = window.images_panel
    names = [e.name for e in window.document.project.images]
    steps = window.undo_stack.count()
    panel.list.selectRow(names.index(preset["name"]))
    assert not panel.apply_to_selected() and window.undo_stack.count() == steps
    panel.list.selectRow(names.index(IMAGES["name"]))
    statuses = []
    panel.status = statuses.append
    panel.required.setText("12")
    assert not panel.apply_to_selected()
    assert "states its images one by one" in statuses[-1] and window.undo_stack.count() == steps
    assert window.document.project.images[names.index(IMAGES["name"])].data == IMAGES
