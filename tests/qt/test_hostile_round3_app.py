"""The app under issue 25's hostile files: File ▸ Import Area of Interest shows one message for a damaged KMZ
and does not freeze on a FIFO; File ▸ Set Terrain refuses a huge bogus DEM at once; a project opened reads
its DEM once.  Each case failed before issue 25's fix."""

from __future__ import annotations

import os
import signal
import time
from pathlib import Path

import pytest

pytest.importorskip("PySide6")

from hostile_files import bad_crc, corrupt_deflate, encrypted, method_99  # noqa: E402

pytestmark = pytest.mark.qt
posix_only = pytest.mark.skipif(os.name != "posix", reason="FIFOs and alarms")


@pytest.mark.parametrize("make", [bad_crc, encrypted, method_99, corrupt_deflate])
def test_a_damaged_kmz_is_one_message_not_an_unexpected_error(window, dialogs, tmp_path: Path, make) -> None:
    path = tmp_path / "area.kmz"
    path.write_bytes(make())
    assert not window.block_actions.import_aoi(str(path))  # before: the exception reached "Unexpected error"
    title, text = dialogs.errors[-1]
    assert title == "Cannot import the area of interest" and "area.kmz" in text
    assert window.document.project.block is None


class Frozen(Exception):
    pass


@posix_only
def test_importing_a_fifo_does_not_freeze_the_window(window, dialogs, tmp_path: Path) -> None:
    fifo = tmp_path / "area.shp"
    os.mkfifo(fifo)

    def frozen(*_args):
        raise Frozen

    previous = signal.signal(signal.SIGALRM, frozen)
    signal.alarm(20)
    try:
        assert not window.block_actions.import_aoi(str(fifo))  # before: waited for a writer for good
    except Frozen:
        pytest.fail("File ▸ Import Area of Interest froze on a FIFO")
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)
    assert "is a pipe (FIFO)" in dialogs.errors[-1][1]


def test_set_terrain_refuses_a_huge_bogus_dem_without_reading_it(make_window, dialogs, terrain_project) -> None:
    window = make_window(terrain_project)
    bogus = terrain_project.parent / "terrain" / "bogus.asc"
    bogus.write_text("ncols 2\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2\n3 4\n")
    with open(bogus, "r+b") as stream:
        stream.truncate(200 * 2**20)  # 200 MB of NUL bytes, sparse (the had 3 GB: 8.8 s on the UI thread)
    started = time.perf_counter()
    assert not window.block_actions.set_terrain(str(bogus))
    assert time.perf_counter() - started < 2.0
    assert "more than 2 × 2 = 4 heights take" in dialogs.errors[-1][1]  # refused by its size, not read
    window.terrain_map.wait()
    window.document.terrain.wait(20)


def test_a_project_opened_reads_its_dem_once(make_window, qtbot, terrain_project, monkeypatch) -> None:
    import planner_gui.project.terrain as project_terrain
    import planner_gui.qt.views.terrain_map as terrain_map
    import planner_gui.terrain.source as source
    from planner_gui.terrain import dem as dem_module

    reads: list[str] = []

    def counting(path, *args, **kwargs):
        if terrain_project.parent in Path(path).parents:  # not a late read of an earlier test's worker
            reads.append(str(path))
        return dem_module.read_dem(path, *args, **kwargs)

    for module in (project_terrain, terrain_map, source):
        monkeypatch.setattr(module, "read_dem", counting, raising=False)
    monkeypatch.setattr(project_terrain, "_shared", None, raising=False)  # nothing from another test
    # The window evaluates in a child process (issue 24): its reads are counted there, in a file.
    from child_lanes import patched_lane

    import planner_gui.project.terrain_process as terrain_process

    log = terrain_project.parent / "child-reads.txt"
    lane = patched_lane(log=log)
    monkeypatch.setitem(terrain_process._LANES, "terrain", lane)
    try:
        window = make_window(terrain_project)
        qtbot.waitUntil(lambda: window.terrain_map.data is not None, timeout=30_000)
        header = window.views_panel.header
        qtbot.waitUntil(lambda: "over the terrain (" in header.text(), timeout=30_000)
        window.terrain_map.wait()
        window.document.terrain.wait(20)
    finally:
        lane.close()
    child = [line for line in log.read_text(encoding="utf-8").splitlines()
             if terrain_project.parent in Path(line).parents]
    # Before: once for the Terrain tab, once for the table's figures; now once, in the one child, none here.
    assert len(child) == 1 and reads == [], (child, reads)
