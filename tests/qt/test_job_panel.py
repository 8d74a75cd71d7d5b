"""The Job tab: the example job's schedule, forms that edit the job in undoable steps, blocks added,
reordered, removed and given another scenario, and a bad value refused with nothing lost."""

from __future__ import annotations

import pytest

pytest.importorskip("PySide6")

from planner_gui.project.bidding import job_bid  # noqa: E402
from planner_gui.resources import example_project_path, resources_dir  # noqa: E402

pytestmark = pytest.mark.qt

JOB = example_project_path().parent / "job-two-blocks.json"
AOI = resources_dir() / "examples" / "aoi" / "block7.geojson"


def test_the_example_job_shows_its_sorties_and_days(make_window):
    window = make_window(str(JOB))
    panel = window.job_panel
    assert panel.wait()
    plan = job_bid(window.document.project).sorties
    assert panel.schedule.rowCount() == len(plan.sorties)
    assert panel.schedule.item(0, 1).text() == str(plan.sorties[0].day)
    assert f"{plan.days.days_on_site} days on site" in panel.days.text()
    assert f"Job bid: {job_bid(window.document.project).bid.total:,.0f} USD" in panel.days.text()
    assert panel.blocks.rowCount() == 2 and panel.blocks.item(1, 0).text() == "South-east block"


def test_a_field_edit_is_one_undo_step_and_a_bad_one_is_refused(make_window):
    window = make_window(str(JOB))
    panel = window.job_panel
    field = panel.fields[("aircraft", "bank_deg")]
    field.setText("30")
    field.editingFinished.emit()
    assert window.document.project.job.aircraft.bank_deg == 30
    window.undo_stack.undo()
    assert window.document.project.job.aircraft.bank_deg == 25 and field.text() == "25"
    field.setText("0")
    field.editingFinished.emit()
    assert window.document.project.job.aircraft.bank_deg == 25 and field.text() == "25"
    reserve = panel.fields[("aircraft", "reserve_h")]
    reserve.setText("9")
    reserve.editingFinished.emit()
    assert window.document.project.job.aircraft.reserve_h == 0.75  # not less than the endurance: refused
    # Leaving a field untouched changes nothing (its text holds every digit).
    count = window.undo_stack.count()
    panel.fields[("base", "lon")].editingFinished.emit()
    assert window.undo_stack.count() == count


def test_blocks_added_reordered_rescenarioed_and_removed(make_window):
    window = make_window(str(JOB))
    panel = window.job_panel
    project = window.document.project
    base = project.job.base
    # Block 7 (Washington) is far beyond the Learjet's reach from Alice Springs: refused, nothing changes.
    assert not panel.add_block(str(AOI))
    assert len(window.document.project.job.blocks) == 2
    panel.blocks.selectRow(1)
    assert panel.move_block(-1)
    assert [b.name for b in window.document.project.job.blocks] == ["South-east block", "North-west block"]
    other = project.scenarios[0].name
    assert panel.choose_scenario(0, other)
    assert window.document.project.job.blocks[0].scenario == other
    panel.blocks.selectRow(0)
    assert panel.remove_block()
    assert [b.name for b in window.document.project.job.blocks] == ["North-west block"]
    for _ in range(3):
        window.undo_stack.undo()
    job = window.document.project.job
    assert [b.name for b in job.blocks] == ["North-west block", "South-east block"] and job.base == base


def test_a_project_becomes_a_job(make_window):
    window = make_window()
    panel = window.job_panel
    assert window.document.project.job is None and panel.create_button.isVisibleTo(panel)
    assert panel.create_job()
    assert window.document.project.job is not None
    assert panel.add_block(str(AOI))
    panel.fields[("base", "name")].setText("KBFI")
    panel.fields[("base", "name")].editingFinished.emit()
    job = window.document.project.job
    assert job.base is not None and job.base.name == "KBFI" and len(job.blocks) == 1
    assert panel.wait()
    assert panel.schedule.rowCount() >= 1


def test_the_sorties_are_planned_in_a_worker_with_progress_and_cancel(make_window, monkeypatch):
    """The plan runs off the UI thread: while it runs the tab shows its progress and Cancel; a cancel leaves
    the job unplanned with a Plan button that plans it again; a newer change drops the older plan."""
    import threading

    from planner_gui.geo import sortie_plan

    gate, entered, threads = threading.Event(), threading.Event(), []
    real = sortie_plan._block_orders

    def held(paths, timing):  # the worker waits here until the test lets it go
        threads.append(threading.current_thread())
        entered.set()
        assert gate.wait(30)
        return real(paths, timing)

    monkeypatch.setattr(sortie_plan, "_block_orders", held)
    window = make_window(str(JOB))
    panel = window.job_panel
    assert entered.wait(30)
    assert panel.planning and panel.progress.isVisibleTo(panel) and panel.cancel_button.isVisibleTo(panel)
    assert threads[0] is not threading.main_thread()
    assert panel.schedule.rowCount() == 0 and "Planning" in panel.days.text()
    panel.cancel()
    gate.set()
    assert panel.wait()
    assert panel.result is None and panel.plan_button.isVisibleTo(panel)
    assert "cancelled" in panel.days.text() and not panel.progress.isVisibleTo(panel)
    panel.plan_button.click()
    assert panel.wait()
    assert panel.result is not None and panel.schedule.rowCount() == len(panel.result.sorties.sorties)
    assert not panel.plan_button.isVisibleTo(panel)
    # A change while planning: the older plan's result is dropped, the newer one shown.
    gate.clear()
    entered.clear()
    field = panel.fields[("aircraft", "bank_deg")]
    field.setText("30")
    field.editingFinished.emit()
    assert entered.wait(30)
    entered.clear()
    field.setText("20")
    field.editingFinished.emit()
    gate.set()
    assert panel.wait() and panel.wait()
    assert panel.result is not None
    assert panel.result.sorties.turn_radius_m == pytest.approx(
        job_bid(window.document.project).sorties.turn_radius_m)
    assert window.document.project.job.aircraft.bank_deg == 20


def test_a_job_astride_the_antimeridian_is_drawn_in_one_piece(make_window, tmp_path):
    """Nadi (177.4° E) and a block from 179.7° E to 179.7° W: the map's longitudes stay within a few degrees
    of the base (179.7° W drawn as 180.3°), no curve jumps across the world."""
    import json

    data = json.loads(JOB.read_text())
    job = data["project"]["job"]
    job["base"] = {"name": "NFFN Nadi", "lon": 177.443, "lat": -17.755}
    block = dict(job["blocks"][0], name="Astride", heading_deg=90.0,
                 polygon=[[179.7, -17.6], [-179.7, -17.6], [-179.7, -17.1], [179.7, -17.1]])
    block.pop("crs", None)
    job["blocks"] = [block]
    path = tmp_path / "astride.json"
    path.write_text(json.dumps(data))
    window = make_window(str(path))
    panel = window.job_panel
    assert panel.wait() and panel.result is not None and panel.result.sorties is not None
    xs = [x for item in panel.map.listDataItems() for x in item.getData()[0]]
    assert len(xs) > 4
    assert min(xs) > 177.0 and max(xs) < 180.5


def test_the_map_is_built_and_drawn_only_when_the_tab_shows(make_window, qtbot):
    # Issue 24, item 16: the Job tab's plot was built with the window and redrawn, hidden, on every change.
    window = make_window(str(JOB))
    window.show()
    qtbot.waitExposed(window)
    panel = window.job_panel
    assert panel.wait() and panel.result is not None and panel.result.sorties is not None
    assert window.side_tabs.currentWidget() is not window.job_tab
    assert panel._map is None
    window.side_tabs.setCurrentWidget(window.job_tab)
    assert panel._map is not None and panel._map.isVisible()
    sorties = len(panel.result.sorties.sorties)
    blocks = len(window.document.project.job.blocks)
    assert len(panel._map.listDataItems()) == blocks + 1 + sorties  # the blocks, the base, each sortie
    drawn = panel._map.listDataItems()
    window.side_tabs.setCurrentIndex(0)
    panel.refresh()  # a change while hidden: not drawn, the map is drawn again once shown
    assert panel.wait()
    assert panel._map.listDataItems() == drawn
    window.side_tabs.setCurrentWidget(window.job_tab)
    assert panel._map.listDataItems() != drawn and len(panel._map.listDataItems()) == blocks + 1 + sorties


def test_a_block_is_renamed_in_its_cell_and_a_new_one_takes_its_features_name(make_window, tmp_path):
    # Found trying the app: the Block column could not be edited, and a block added from an AOI was always
    # "Block N" whatever the feature was called.
    import json

    window = make_window(str(JOB))
    panel = window.job_panel
    steps = window.undo_stack.count()
    panel.blocks.item(0, 0).setText("Alice North")  # as the cell's editor commits it
    job = window.document.project.job
    assert [b.name for b in job.blocks] == ["Alice North", "South-east block"]
    assert window.undo_stack.count() == steps + 1
    panel.blocks.item(1, 0).setText("Alice North")  # another block's name: refused, the old one shown
    assert window.document.project.job.blocks[1].name == "South-east block"
    assert panel.blocks.item(1, 0).text() == "South-east block"
    panel.blocks.item(1, 0).setText("   ")  # empty: refused
    assert window.document.project.job.blocks[1].name == "South-east block"
    window.undo_stack.undo()
    assert window.document.project.job.blocks[0].name == "North-west block"
    # A feature named in its file gives the block its name (a square near the north-west block).
    near = {"type": "Feature", "properties": {"name": "Near Alice"}, "geometry": {"type": "Polygon", "coordinates": [
        [[132.5, -23.0], [132.8, -23.0], [132.8, -22.7], [132.5, -22.7], [132.5, -23.0]]]}}
    aoi = tmp_path / "near.geojson"
    aoi.write_text(json.dumps({"type": "FeatureCollection", "features": [near]}))
    assert panel.add_block(str(aoi))
    assert window.document.project.job.blocks[-1].name == "Near Alice"


def test_the_sorties_are_exported_from_the_job_tab_as_the_command_line_writes_them(make_window, tmp_path, capsys):
    # Found trying the app: the sorties could be written only with `planner-gui sorties -o`.
    import json

    from planner_gui.cli import main

    window = make_window(str(JOB))
    panel = window.job_panel
    assert panel.wait()
    assert panel.export_button.isEnabled()
    target = tmp_path / "from-app.geojson"
    assert panel.export_sorties(str(target))
    assert main(["sorties", str(JOB), "-o", str(tmp_path / "from-cli.geojson")]) == 0
    ours, theirs = (json.loads(p.read_text())["features"] for p in (target, tmp_path / "from-cli.geojson"))
    assert [f["properties"] for f in ours] == [f["properties"] for f in theirs]
    statuses = []
    panel.status = statuses.append
    assert not panel.export_sorties(str(tmp_path / "sorties.shp"))  # not a sorties format: said, nothing written
    assert "sorties.shp" in statuses[-1] and ".geojson" in statuses[-1] and not (tmp_path / "sorties.shp").exists()
    job = window.document.project.job
    from planner_gui.project import commands as cmd

    assert window.editor.submit(cmd.SetJob(job, type(job)(**{**job.__dict__, "base": None}))) is None
    assert not panel.export_button.isEnabled() and not panel.export_sorties(str(tmp_path / "none.csv"))


def test_job_fields_take_units_and_per_cents_and_refuse_in_the_fields_words(make_window):
    # Found trying the app: "50%" gave "must be a number", "650 km/h" was refused.
    window = make_window(str(JOB))
    panel = window.job_panel
    statuses = []
    panel.status = statuses.append

    def commit(section, name, text):
        widget = panel.fields[(section, name)]
        widget.setText(text)
        widget.editingFinished.emit()
        return getattr(getattr(window.document.project.job, section), name)

    assert commit("days", "flyable_share", "40%") == pytest.approx(0.4)
    assert commit("days", "flyable_share", "0.6") == pytest.approx(0.6)
    assert commit("aircraft", "true_airspeed_kmh", "350 kt") == pytest.approx(350 * 1.852)  # 1 kt = 1.852 km/h
    assert commit("aircraft", "endurance_h", "270 min") == pytest.approx(4.5)
    steps = window.undo_stack.count()
    assert commit("days", "flyable_share", "60 %") == pytest.approx(0.6)  # the same share: no undo step
    assert window.undo_stack.count() == steps and panel.fields[("days", "flyable_share")].text() == "0.6"
    assert commit("days", "flyable_share", "150 %") == pytest.approx(0.6)  # refused, named as the tab labels it
    assert statuses[-1].startswith("Flyable share of days = 150 %: ") and "project.job" not in statuses[-1]
    assert commit("aircraft", "bank_deg", "abc") == 25
    assert statuses[-1].startswith("Bank angle = abc: ") and "bank_deg" not in statuses[-1]


def test_a_rule_between_the_jobs_fields_is_refused_in_the_tabs_words(make_window):
    # Found in review: "Refused: reserve_h = 9: must be less than the endurance".
    window = make_window(str(JOB))
    panel = window.job_panel
    refusals = []
    window.editor.refused.connect(refusals.append)
    for section, name, text in (("aircraft", "reserve_h", "9"), ("wind", "speed_kmh", "1e3 km/h")):
        widget = panel.fields[(section, name)]
        widget.setText(text)
        widget.editingFinished.emit()
    assert refusals[0].startswith("Reserve (h) = 9: must be less than the endurance"), refusals
    assert refusals[1].startswith("Wind speed (km/h) = 1,000: must be less than the true airspeed"), refusals
    assert not any("_h" in r or "_kmh" in r for r in refusals)


def test_a_file_of_several_features_adds_each_as_a_block_in_one_undo_step(make_window, tmp_path):
    # Found trying the app: a file of two blocks was refused with the command line's advice (--part).
    import json

    def square(lon, lat, name):
        ring = [[lon, lat], [lon + 0.3, lat], [lon + 0.3, lat + 0.3], [lon, lat + 0.3], [lon, lat]]
        return {"type": "Feature", "properties": {"name": name}, "geometry": {"type": "Polygon", "coordinates": [ring]}}

    aoi = tmp_path / "two.geojson"
    aoi.write_text(json.dumps({"type": "FeatureCollection",
                               "features": [square(132.5, -23.0, "Near A"), square(133.0, -23.0, "North-west block")]}))
    window = make_window(str(JOB))
    panel = window.job_panel
    steps = window.undo_stack.count()
    assert panel.add_block(str(aoi))
    names = [b.name for b in window.document.project.job.blocks]
    # The second feature's name is taken: it gets the next free "Block N".
    assert names == ["North-west block", "South-east block", "Near A", "Block 1"]
    assert window.undo_stack.count() == steps + 1
    window.undo_stack.undo()
    assert len(window.document.project.job.blocks) == 2
