"""Each viewing mode owns its colour (issue 24, item 15): every registered mode has one of its own, and the
workbook's charts and key draw a scenario in its mode's colour, asked of the mode (a colour changed on the
mode shows in the workbook)."""

from __future__ import annotations

import re
import zipfile

import openpyxl
import pytest

from planner_gui.core.modes import REGISTRY, RIGHT_ANGLE, viewing_mode
from planner_gui.export.excel import export_workbook
from planner_gui.project import fileformat
from planner_gui.resources import example_project_path

KEY_COLUMN = 16  # the chart sheet's "Kind" column (N #, O scenario, P kind)


def test_every_mode_has_a_colour_of_its_own() -> None:
    colours = [mode.colour for mode in REGISTRY]
    assert all(re.fullmatch(r"[0-9A-F]{6}", c) for c in colours), colours
    assert len(set(colours)) == len(REGISTRY)
    assert "808080" not in colours  # the grey a mode without its own colour would get


def chart_colours(path):
    """Each cost chart's series' marker colours (read from the file's chart parts), and the key's colours
    and labels."""
    series = []
    with zipfile.ZipFile(path) as archive:
        for name in sorted(n for n in archive.namelist() if n.startswith("xl/charts/chart")):
            xml = archive.read(name).decode()
            if "'Scenarios'!" not in xml:  # a grid sheet's chart
                continue
            series.append([re.search(r'<marker>.*?<a:srgbClr val="([0-9A-F]{6})"', ser).group(1)
                           for ser in re.findall(r"<ser>.*?</ser>", xml)])
    ws = openpyxl.load_workbook(path)["Cost vs accuracy"]
    count = len(series[0])
    key = [ws.cell(5 + i, KEY_COLUMN).font.color.rgb[-6:] for i in range(count)]
    labels = [ws.cell(5 + i, KEY_COLUMN).value for i in range(count)]
    return series, key, labels


def test_the_workbook_draws_each_scenario_in_its_modes_colour(tmp_path, monkeypatch) -> None:
    project = fileformat.load(example_project_path())
    modes = [viewing_mode(s) for s in project.scenarios]
    assert {m.key for m in modes} == {m.key for m in REGISTRY}  # the example flies every mode
    path = tmp_path / "bid.xlsx"
    export_workbook(project, path, resolution=4)
    series, key, labels = chart_colours(path)
    expected = [m.colour for m in modes]
    assert series == [expected, expected] and key == expected
    assert labels == [m.label for m in modes]
    # Asked of the mode, not of a table beside it: a new colour on the mode is the workbook's.
    monkeypatch.setattr(RIGHT_ANGLE, "colour", "123456")
    export_workbook(project, path, resolution=4)
    series, key, _labels = chart_colours(path)
    changed = ["123456" if m is RIGHT_ANGLE else m.colour for m in modes]
    assert series == [changed, changed] and key == changed


@pytest.mark.parametrize("mode", REGISTRY, ids=lambda m: m.key)
def test_a_mode_without_its_own_colour_is_grey(mode) -> None:
    from planner_gui.core.modes import ViewingMode

    assert ViewingMode.colour == "808080" and type(mode).colour != ViewingMode.colour
