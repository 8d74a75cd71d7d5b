"""The located block in the app: import an area of interest, see the map, export the lines, undo."""

from __future__ import annotations

import json

import pytest

pytest.importorskip("PySide6")

from planner_gui.core.plan_error import PlanError  # noqa: E402
from planner_gui.geo.aoi import read_aoi  # noqa: E402
from planner_gui.geo.layout import located_plan  # noqa: E402
from planner_gui.geo.located import make_block  # noqa: E402
from planner_gui.resources import resources_dir  # noqa: E402

pytestmark = pytest.mark.qt

AOI = resources_dir() / "examples" / "aoi" / "block7.kml"


def test_importing_an_area_of_interest_locates_the_block_in_one_undo_step(window, qtbot, tmp_path):
    project = window.document.project
    old_bid = project.bid
    assert project.block is None
    assert window.block_actions.import_aoi(str(AOI))
    block = window.document.project.block
    outer, holes = read_aoi(AOI)
    assert block == make_block(outer, holes=holes)
    frame = block.frame
    assert window.document.project.bid.block_length_m == pytest.approx(frame.length_m, abs=0.1)
    # The table's figures are over the polygon now: the bid counts the lines laid over it.
    row = len(window.document.scenarios) - 1  # the d = 30 km plan
    scenario = window.document.scenarios[row]
    plan = located_plan(scenario, block, window.document.project.bid.run_in_m)
    summary = window.document.summary(row)
    assert summary.stereo_share == pytest.approx(plan.stereo_share)
    assert 0 < plan.stereo_share < 1
    window.undo_stack.undo()
    assert window.document.project.block is None and window.document.project.bid == old_bid
    window.undo_stack.redo()
    assert window.document.project.block == block


def test_the_plan_view_is_a_map_of_the_located_block(window, qtbot):
    window.block_actions.import_aoi(str(AOI))
    window.select_row(0)
    panel = window.views_panel
    qtbot.waitUntil(lambda: panel.data is not None and panel.data.plan.map is not None, timeout=10_000)
    view = panel.data.plan.map
    plan = located_plan(window.document.scenarios[0], window.document.project.block,
                        window.document.project.bid.run_in_m)
    assert len(view.lines) == plan.line_count
    labels = {item.toPlainText() for item in panel.plan.texts.items if item.isVisible()}
    assert {str(n) for n in range(1, plan.line_count + 1)} <= labels
    assert "km²" in panel.plan.map_figures.text and "stereo" in panel.plan.map_figures.text
    assert panel.plan.map_figures.isVisible() and "grid north" in panel.plan.map_figures.text
    # Hover: latitude and longitude of a point of the polygon, with its E/N.
    east, north = (v / 1000 for v in window.document.project.block.frame.polygon_en.centroid.coords[0])
    readout = panel.plan.readout_at(east, north)
    assert "° N" in readout and "° W" in readout and "EPSG:32610" in readout


@pytest.mark.parametrize("size", [(1366, 768), (1600, 1000)])
def test_the_maps_caption_covers_no_line_and_no_number(make_window, qtbot, size):
    """Issue 24 item 10: the map's figures sat inside the view, over the lines' ends and their numbers."""
    window = make_window()
    window.resize(size[0] - 16, size[1] - 40)
    window.show()
    window.block_actions.import_aoi(str(AOI))
    window.select_row(0)
    panel = window.views_panel
    qtbot.waitUntil(lambda: panel.data is not None and panel.data.plan.map is not None, timeout=10_000)
    qtbot.wait(50)
    plan = panel.plan
    caption = plan.map_figures.sceneBoundingRect()
    box = plan.plan.getViewBox()
    assert caption.height() > 0 and not caption.intersects(box.sceneBoundingRect())
    drawn = [item for item in plan.lines.items + plan.texts.items if item.isVisible()]
    assert drawn
    for item in drawn:
        assert not caption.intersects(item.sceneBoundingRect()), item
    # No caption row without a map: the plot keeps the widget's height.
    window.select_row(0)
    plan.clear_data()
    qtbot.wait(50)
    assert plan.map_figures.maximumHeight() == 0


def test_exporting_flight_lines_writes_the_chosen_format(window, qtbot, tmp_path):
    window.select_row(0)
    assert not window.block_actions.export_lines(str(tmp_path / "lines.geojson"))
    assert window.dialogs.errors[-1][0] == "No located block"
    window.block_actions.import_aoi(str(AOI))
    assert window.block_actions.export_lines(str(tmp_path / "lines.geojson"))
    features = json.loads((tmp_path / "lines.geojson").read_text())["features"]
    assert {f["properties"]["kind"] for f in features} == {"line", "block", "swath", "stereo"}
    assert window.block_actions.export_lines(str(tmp_path / "lines.shp"))
    assert all((tmp_path / f"lines{suffix}").exists() for suffix in (".shp", ".shx", ".dbf", ".prj"))


def test_a_bad_area_of_interest_is_one_message_and_changes_nothing(window, tmp_path):
    bad = tmp_path / "bowtie.geojson"
    bad.write_text(json.dumps({"type": "Polygon", "coordinates": [[[0, 0], [1, 1], [1, 0], [0, 1], [0, 0]]]}))
    assert not window.block_actions.import_aoi(str(bad))
    title, text = window.dialogs.errors[-1]
    assert title == "Cannot import the area of interest" and "not a simple polygon" in text
    assert text.startswith("bowtie.geojson: ")  # the file named, as every other refusal of a file
    assert window.document.project.block is None
    with pytest.raises(PlanError):
        read_aoi(bad, part=3)


def test_the_area_of_interest_typed_as_coordinates_with_a_heading(window):
    from planner_gui.qt.block_actions import BlockDialog

    dialog = BlockDialog(window)
    dialog.coordinates.setPlainText("-122.61, 47.02\n-122.10, 47.02\n-122.10, 47.35\n-122.61, 47.35\n")
    dialog.heading.setText("forty")
    dialog.answers = [True, True]
    # The first OK is refused at the dialog (a heading that is no number); the second is taken.
    original = dialog.block

    def fix_then_build():
        if dialog.heading.text() == "forty":
            try:
                return original()
            finally:
                dialog.heading.setText("40")
        return original()

    dialog.block = fix_then_build
    assert window.block_actions.edit_block(dialog)
    assert "heading_deg" in dialog.problem.text()
    block = window.document.project.block
    assert block.heading_deg == 40.0 and block.crs == "EPSG:32610" and len(block.polygon) == 4
    assert window.block_actions.remove_block()
    assert window.document.project.block is None


def test_the_map_is_prepared_again_and_again_in_the_worker_without_crashing(tmp_path):
    """pyproj in a reused Qt pool thread crashed on the second job (a segfault): the views' worker runs
    each job in a Python thread of its own.  Run in a child process, so a crash fails the test only."""
    import subprocess
    import sys

    script = tmp_path / "repeat.py"
    script.write_text('''
import os
os.environ["QT_QPA_PLATFORM"] = "offscreen"
from planner_gui.qt.app import application
app = application()
from PySide6.QtCore import QEventLoop, QTimer
from planner_gui.geo.located import make_block
from planner_gui.project import fileformat
from planner_gui.qt.compute import AsyncEvaluator
from planner_gui.resources import example_project_path
project = fileformat.load(example_project_path())
evaluator = AsyncEvaluator()
evaluator.bid = project.bid
ready = []
evaluator.ready.connect(ready.append)
for i in range(8):
    evaluator.located = make_block([(-122.61 + 0.01 * i, 47.02), (-122.1, 47.02), (-122.1, 47.35), (-122.61, 47.35)],
                                   heading_deg=10.0 * i)
    evaluator.request(project.scenarios[i % 5], 16)
    loop = QEventLoop()
    QTimer.singleShot(300, loop.quit)
    loop.exec()
evaluator.wait()
print(sum(d.plan.map is not None for d in ready))
''')
    result = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr[-2000:]
    assert int(result.stdout.strip().splitlines()[-1]) >= 6


def test_file_set_terrain_names_the_dem_in_one_undo_step_and_the_terrain_tab_draws_it(make_window, qtbot, tmp_path,
                                                                                     dialogs):
    # Found trying the app: a DEM could be added only by editing the project file.
    import shutil

    shutil.copytree(resources_dir() / "examples" / "terrain", tmp_path / "terrain")
    data = json.loads((resources_dir() / "examples" / "terrain-jacksboro.json").read_text())
    del data["project"]["block"]["terrain"]
    project_file = tmp_path / "p.json"
    project_file.write_text(json.dumps(data))
    window = make_window(project_file)
    assert not window.block_actions.set_terrain(str(tmp_path / "terrain" / "jacksboro.prj"))  # not a DEM
    assert dialogs.errors and "jacksboro.prj" in dialogs.errors[-1][1]
    assert "terrain" not in window.document.project.block.extra
    assert window.block_actions.set_terrain(str(tmp_path / "terrain" / "jacksboro.asc"))
    assert window.document.project.block.extra["terrain"] == {"path": "terrain/jacksboro.asc"}
    qtbot.waitUntil(lambda: window.terrain_map.data is not None, timeout=20_000)
    window.undo_stack.undo()
    assert "terrain" not in window.document.project.block.extra
    window.terrain_map.wait()
    window.document.terrain.wait(20)


def test_set_terrain_refuses_a_dem_of_another_place_and_keeps_the_project(make_window, tmp_path, dialogs):
    # Issue 24, item 3: the Jacksboro (Tennessee) DEM under a block in Nevada was accepted and saved; the
    # refusal came only later (another row, the PDF, the command line).
    import shutil

    import shapely

    from planner_gui.project import commands as cmd

    shutil.copytree(resources_dir() / "examples" / "terrain", tmp_path / "terrain")
    data = json.loads((resources_dir() / "examples" / "terrain-jacksboro.json").read_text())
    del data["project"]["block"]["terrain"]
    project_file = tmp_path / "p.json"
    project_file.write_text(json.dumps(data))
    window = make_window(project_file)
    jacksboro = window.document.project.block
    nevada = [(-116.0 + dx, 38.0 + dy) for dx, dy in ((0, 0), (0.2, 0), (0.2, 0.2), (0, 0.2))]
    window.editor.submit(cmd.locate_block(window.document.project, make_block(nevada)))
    depth = window.undo_stack.count()
    errors = len(dialogs.errors)
    assert not window.block_actions.set_terrain(str(tmp_path / "terrain" / "jacksboro.asc"))
    assert len(dialogs.errors) == errors + 1
    assert "does not cover the block" in dialogs.errors[-1][1] and "jacksboro.asc" in dialogs.errors[-1][1]
    assert "terrain" not in window.document.project.block.extra and window.undo_stack.count() == depth
    # Half the block outside the DEM is refused too; the block it was made for is accepted.
    x0, y0, x1, y1 = shapely.MultiPoint(list(jacksboro.polygon)).bounds
    half_out = [(x0 + (x1 - x0) / 2, y0), (x1 + (x1 - x0), y0), (x1 + (x1 - x0), y1), (x0 + (x1 - x0) / 2, y1)]
    window.editor.submit(cmd.locate_block(window.document.project, make_block(half_out)))
    assert not window.block_actions.set_terrain(str(tmp_path / "terrain" / "jacksboro.asc"))
    window.editor.submit(cmd.locate_block(window.document.project, jacksboro))
    assert window.block_actions.set_terrain(str(tmp_path / "terrain" / "jacksboro.asc"))
    window.terrain_map.wait()
    window.document.terrain.wait(20)


def test_edit_area_of_interest_takes_the_new_polygons_heading_and_zone_and_ok_unchanged_changes_nothing(
        make_window, terrain_project):
    # Issue 24, item 4: a 20 × 30 km box typed in Nevada over the Jacksboro block kept Jacksboro's heading and
    # UTM zone 16 and came out 31.3 × 22.0 km; OK on an unchanged area altered the block (an undo step).
    from pyproj import Transformer

    from planner_gui.qt.block_actions import BlockDialog

    window = make_window(terrain_project)
    before = window.document.project.block
    depth = window.undo_stack.count()
    dialog = BlockDialog(window, before)
    dialog.answers = [True]
    window.block_actions.edit_block(dialog)
    assert window.document.project.block == before and window.undo_stack.count() == depth

    # The box computed independently: ±10 km east, ±15 km north of a point in UTM zone 11 (EPSG:32611).
    to_lonlat = Transformer.from_crs("EPSG:32611", "EPSG:4326", always_xy=True)
    e0, n0 = 580_000.0, 4_200_000.0
    corners = [to_lonlat.transform(e0 + de, n0 + dn) for de, dn in ((-1e4, -1.5e4), (1e4, -1.5e4), (1e4, 1.5e4),
                                                                      (-1e4, 1.5e4))]
    dialog = BlockDialog(window, before)
    dialog.coordinates.setPlainText("\n".join(f"{lon:.7f}, {lat:.7f}" for lon, lat in corners))
    dialog.answers = [True]
    assert window.block_actions.edit_block(dialog)
    block = window.document.project.block
    assert block.crs == "EPSG:32611"
    frame = block.frame
    # 1 mm of coordinate rounding (7 decimals ≈ 1 cm) is far below 0.01 %.
    assert frame.length_m == pytest.approx(30_000.0, rel=1e-4) and frame.width_m == pytest.approx(20_000.0, rel=1e-4)
    assert frame.area_km2 == pytest.approx(600.0, rel=2e-4)
    assert block.heading_deg == pytest.approx(0.0, abs=0.01) or block.heading_deg == pytest.approx(180.0, abs=0.01)
    # Nevada lies beyond the Tennessee DEM: the block no longer names it (a new area inside it keeps it:
    # test_an_area_of_interest_beyond_the_dem_moves_the_block_without_it_and_says_so).
    assert "terrain" not in block.extra and "terrain" in before.extra
    # A heading the person typed is kept.
    dialog = BlockDialog(window, block)
    dialog.heading.setText("30")
    dialog.answers = [True]
    assert window.block_actions.edit_block(dialog)
    assert window.document.project.block.heading_deg == 30.0


def test_an_area_of_interest_beyond_the_dem_moves_the_block_without_it_and_says_so(make_window, terrain_project):
    # Found trying the app: block 7 (Washington) imported on the Jacksboro project kept the Tennessee DEM, and
    # every Terrain cell then read "refused".
    import shapely

    window = make_window(terrain_project)
    terrain = window.document.project.block.extra["terrain"]
    statuses = []
    window.show_status = statuses.append
    assert window.block_actions.import_aoi(str(resources_dir() / "examples" / "aoi" / "block7.geojson"))
    block = window.document.project.block
    assert "terrain" not in block.extra and "does not cover the new area" in statuses[-1]
    assert "jacksboro" in statuses[-1]
    window.undo_stack.undo()  # one step: the block and its DEM back
    assert window.document.project.block.extra["terrain"] == terrain
    # A new area inside the DEM keeps it.
    x0, y0, x1, y1 = shapely.MultiPoint(list(window.document.project.block.polygon)).bounds
    inner = [(x0 + (x1 - x0) * a, y0 + (y1 - y0) * b) for a, b in ((0.2, 0.2), (0.8, 0.2), (0.8, 0.8), (0.2, 0.8))]
    assert window.block_actions.moved_to(make_block(inner))[1] == ""
    window.terrain_map.wait()
    window.document.terrain.wait(20)


def test_remove_terrain_is_one_undo_step_and_leaves_the_block_where_it_is(make_window, terrain_project):
    window = make_window(terrain_project)
    before = window.document.project.block
    assert window.block_actions.remove_terrain_action in window.menuBar().actions()[0].menu().actions()
    window.block_actions.remove_terrain_action.trigger()
    after = window.document.project.block
    assert "terrain" not in after.extra and after.polygon == before.polygon
    assert not window.block_actions.remove_terrain()  # none left to remove: no undo step
    window.undo_stack.undo()
    assert window.document.project.block == before
    window.terrain_map.wait()
    window.document.terrain.wait(20)
