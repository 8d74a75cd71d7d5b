"""The terrain map in the app: the example terrain project opens on it, computed in the worker."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("PySide6")

from planner_gui.terrain.evaluate import OUTSIDE  # noqa: E402

pytestmark = pytest.mark.qt


def test_the_terrain_project_opens_on_the_terrain_map(make_window, qtbot, terrain_project):
    window = make_window(terrain_project)
    view = window.terrain_map
    assert window.side_tabs.currentWidget() is view
    qtbot.waitUntil(lambda: view.data is not None, timeout=20_000)
    data = view.data
    rows, cols = data.result.dem.shape
    assert data.rgba.shape == (rows, cols, 4) and data.rgba.dtype == np.uint8
    assert len(data.lines) == len(data.result.lines) > 0
    assert "within" in view.status.text() and "layover" in view.status.text()
    # Hover over a block cell: position, height, σz or a mask reason.
    i, j = np.argwhere(data.result.mask != OUTSIDE)[0]
    dem = data.result.dem
    text = data.describe(dem.x0 + (j + 0.5) * dem.dx, dem.y0 - (i + 0.5) * dem.dy)
    assert "height" in text and "°" in text
    assert data.describe(dem.x0 - 1.0, dem.y0) == ""
    # Over a visible cell: σz, the sources' shares and the local incidence from each image of its pairs.
    i, j = np.argwhere(data.result.mask == 0)[0]
    text = data.describe(dem.x0 + (j + 0.5) * dem.dx, dem.y0 - (i + 0.5) * dem.dy)
    assert "σz" in text and text.count("local incidence line ") == 1 and text.count("°, line ") >= 1
    view.wait()


def test_another_scenario_recomputes_and_cancel_stops(make_window, qtbot, terrain_project):
    window = make_window(terrain_project)
    view = window.terrain_map
    qtbot.waitUntil(lambda: view.data is not None, timeout=20_000)
    first = view.data
    # Cancelled at once: the worker stops at its next progress step and nothing new is drawn.
    view.show_scenario(window.document.project, window.files.path, 2)
    view.cancel()
    assert view.wait(20_000)
    qtbot.wait(50)
    assert view.data is first and view.status.text() == "Cancelled."
    window.select_row(3)
    qtbot.waitUntil(lambda: view.data is not first, timeout=20_000)
    assert view.data.result.figures.share_layover > 0.05  # the steep look lays over 5.4 % (tests/terrain/test_jacksboro_layover.py)
    assert view.wait(20_000)


def test_a_project_without_terrain_says_how_to_add_one(window):
    view = window.terrain_map
    assert view.data is None and "terrain" in view.status.text()


def test_the_hidden_tab_builds_its_plot_and_draws_when_first_shown(make_window, qtbot, terrain_project):
    # Issue 24, item 16: the Terrain tab's plot was built with the window, and drawn while hidden.
    window = make_window(terrain_project)
    window.show()
    qtbot.waitExposed(window)
    view = window.terrain_map
    window.side_tabs.setCurrentWidget(window.cost_chart)  # before the first result is drawn
    qtbot.waitUntil(lambda: view.data is not None, timeout=30_000)
    assert view.plot_widget is None and "within" in view.status.text()  # the figures shown, nothing drawn
    window.side_tabs.setCurrentWidget(view)
    assert view.plot_widget is not None and view.plot_widget.isVisible()
    # One item for all the lines (NaN between them), one number a line.
    xs, _ys = view.lines_item.getData()
    assert np.isnan(xs).sum() == len(view.data.lines) - 1
    assert sum(label.isVisible() for label in view._labels) == len(view.data.lines)
    assert view.image.image.shape == view.data.rgba.shape
    view.wait()
    window.document.terrain.wait(20)


def test_a_project_without_terrain_builds_no_terrain_plot(window):
    assert window.terrain_map.plot_widget is None


def test_an_edit_redraws_the_map_without_resizing_it(make_window, qtbot, terrain_project):
    # The status line changed height as it changed words ("Computing σz …", then two lines of figures):
    # the plot was laid out again and redrawn whole each edit, the map jumping up and down.
    from PySide6.QtCore import QEvent, QObject

    window = make_window(terrain_project)
    window.resize(1366, 768)
    window.show()
    view = window.terrain_map
    qtbot.waitUntil(lambda: view.data is not None and view.plot_widget is not None, timeout=30_000)
    qtbot.wait(200)

    class Resizes(QObject):
        count = 0

        def eventFilter(self, watched, event):  # noqa: N802
            if event.type() == QEvent.Type.Resize:
                Resizes.count += 1
            return False

    counter = Resizes()
    # The status line too: the progress bar and Cancel, shown while computing, took its width (its words
    # wrapped again each edit, the tab laid out again).
    watched = (view.plot_widget, view.status)
    for widget in watched:
        widget.installEventFilter(counter)
    model = window.model
    column = model.column_of("altitude_m")
    for altitude in ("4100", "4200"):
        before = view.data
        assert model.setData(model.index(0, column), altitude)
        qtbot.waitUntil(lambda: view.data is not before and view._drawn is view.data, timeout=30_000)
        qtbot.wait(50)
    assert Resizes.count == 0
    for widget in watched:
        widget.removeEventFilter(counter)
    view.wait()
