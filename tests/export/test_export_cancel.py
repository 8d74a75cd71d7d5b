"""Cancelling the PDF proposal (issue 24, item 8): at a scenario, within a scenario's figures over the DEM or
before the save, nothing is written and an existing file is left as it was."""

from __future__ import annotations

import pytest

from planner_gui.export.cancel import ExportCancelled, stop_if_cancelled
from planner_gui.export.pdf import export_proposal
from planner_gui.project import fileformat
from planner_gui.project.terrain import project_dem
from planner_gui.resources import example_project_path, resources_dir

TERRAIN_EXAMPLE = resources_dir() / "examples" / "terrain-jacksboro.json"


def test_stop_if_cancelled_raises_only_when_the_flag_is_up() -> None:
    stop_if_cancelled(None)
    stop_if_cancelled(lambda: False)
    with pytest.raises(ExportCancelled):
        stop_if_cancelled(lambda: True)


@pytest.mark.parametrize("example, stop_after", [("flat", 2), ("terrain", 1), ("terrain", "over the DEM"),
                                                 ("flat", "save")])
def test_a_cancelled_proposal_leaves_the_previous_file(tmp_path, example, stop_after) -> None:
    source = TERRAIN_EXAMPLE if example == "terrain" else example_project_path()
    project = fileformat.load(source)
    dem = project_dem(project, source) if example == "terrain" else None
    n = len(project.scenarios)
    path = tmp_path / "bid.pdf"
    path.write_bytes(b"the previous proposal")
    calls: list[int] = []
    asked = [0]

    def cancelled() -> bool:
        asked[0] += 1
        if stop_after == "save":
            return bool(calls) and calls[-1] == n  # every scenario evaluated: the pages are next
        if stop_after == "over the DEM":  # inside the first scenario's figures over the DEM
            return bool(calls) and calls[-1] == n and asked[0] > 3
        return len(calls) > stop_after

    with pytest.raises(ExportCancelled):
        export_proposal(project, path, resolution=8, progress=lambda done, total: calls.append(done), dem=dem,
                        cancelled=cancelled)
    assert path.read_bytes() == b"the previous proposal"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bid.pdf"]
    if stop_after == "over the DEM":
        assert calls[-1] == n  # stopped before the first scenario over the DEM was done
