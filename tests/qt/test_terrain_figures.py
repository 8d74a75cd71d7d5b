"""The terrain figures in the table (a column computed in the background) and in the panel's header."""

from __future__ import annotations

import pytest

pytest.importorskip("PySide6")

from planner_gui.project.fileformat import load  # noqa: E402
from planner_gui.project.table import TERRAIN_KEY, ProjectDocument  # noqa: E402
from planner_gui.project.terrain import PENDING, project_dem, scenario_terrain  # noqa: E402
from planner_gui.textformat import percent  # noqa: E402

pytestmark = pytest.mark.qt


def test_the_table_shows_the_terrain_share_once_computed(qtbot, terrain_project):
    from planner_gui.qt.models.scenario_table import VALUE_ROLE, ScenarioTableModel
    from planner_gui.qt.models.undo import ProjectEditor

    project = load(terrain_project)
    document = ProjectDocument(project)
    document.project_file = str(terrain_project)
    model = ScenarioTableModel(ProjectEditor(document))
    column = model.column_of(TERRAIN_KEY)
    assert model.columns[column].title == "Terrain within req. (%)"
    index = model.index(1, column)
    assert model.data(index) == PENDING  # answered at once, computed in the worker
    with qtbot.waitSignal(model.terrain_ready, timeout=20_000):
        pass
    qtbot.waitUntil(lambda: model.data(index) != PENDING, timeout=20_000)
    expected = scenario_terrain(project, 1, project_dem(project, terrain_project)).figures
    assert model.data(index, VALUE_ROLE) == pytest.approx(expected.share_within_requirement, abs=1e-12)
    assert model.data(index) == percent(expected.share_within_requirement).removesuffix(" %")
    assert f"LE90 {expected.le90_m:.2f} m" in model.data(index, 3)  # ToolTipRole
    document.terrain.wait(20)


def test_without_terrain_the_column_says_so(qtbot):
    from planner_gui.qt.models.scenario_table import ScenarioTableModel
    from planner_gui.qt.models.undo import ProjectEditor
    from planner_gui.resources import example_project_path

    model = ScenarioTableModel(ProjectEditor(ProjectDocument(load(example_project_path()))))
    assert model.data(model.index(0, model.column_of(TERRAIN_KEY))) == "—"


def test_the_panel_header_gives_the_terrain_figures(make_window, qtbot, terrain_project):
    window = make_window(terrain_project)
    project = window.document.project
    row = window.current_row()
    expected = scenario_terrain(project, row, project_dem(project, terrain_project)).figures
    header = window.views_panel.header
    qtbot.waitUntil(lambda: "over the terrain (" in header.text(), timeout=20_000)
    text = header.text()
    assert f"{expected.cells:,} DEM cells" in text and f"LE90 {expected.le90_m:,.1f} m" in text
    assert f"mean σz <b>{expected.mean_sigma_z_m:,.1f} m</b>" in text
    # As the label draws it: a share under 1 % ("< 1 %") must not open a tag that hides the rest.
    from PySide6.QtGui import QTextDocument

    document = QTextDocument()
    document.setHtml(text)
    shown = document.toPlainText()
    assert (f"shadow {percent(expected.share_shadow)}, layover {percent(expected.share_layover)}, "
            f"no stereo {percent(expected.share_no_stereo)}") in shown
    window.terrain_map.wait()
    window.document.terrain.wait(20)
