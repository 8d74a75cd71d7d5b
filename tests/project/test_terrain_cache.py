"""The table's terrain figures cache: a map waiting for the row the worker is evaluating shows that
evaluation's progress (issue 24, item 8: the Terrain tab's bar sat at 0 % until the figures were done)."""

from __future__ import annotations

import threading
import time

from planner_gui.project import fileformat
from planner_gui.project import terrain as terrain_module
from planner_gui.project.terrain import TerrainFigureCache
from planner_gui.resources import resources_dir

EXAMPLE = resources_dir() / "examples" / "terrain-jacksboro.json"


def test_a_compute_waiting_for_the_workers_row_reports_the_workers_progress(monkeypatch):
    real = terrain_module.terrain_result
    started = threading.Event()

    def slow(scenario, block, dem, run_in_m=0.0, progress=None, cancelled=None):
        started.set()
        for fraction in (0.25, 0.5, 0.75):
            if progress is not None:
                progress(fraction)
            time.sleep(0.15)
        return real(scenario, block, dem, run_in_m)

    monkeypatch.setattr(terrain_module, "terrain_result", slow)
    project = fileformat.load(EXAMPLE)
    cache = TerrainFigureCache()
    assert cache.figures(project, EXAMPLE, 0) == terrain_module.PENDING  # the worker takes row 0
    assert started.wait(10)
    seen: list[float] = []
    result = cache.compute(project, EXAMPLE, 0, progress=seen.append)
    assert cache.wait(10)
    assert result.figures.cells > 0
    assert {0.25, 0.5, 0.75} & set(seen) and max(seen) < 1.0  # the worker's steps, seen while waiting
    assert seen == sorted(seen)


def test_the_worker_waits_while_held_and_at_most_the_hold_limit(monkeypatch):
    """The window holds the figures' worker while an edit's views are drawn (they share the interpreter);
    the worker goes once released, and after `HOLD_LIMIT_S` whatever the hold says."""
    project = fileformat.load(EXAMPLE)
    cache = TerrainFigureCache()
    held = threading.Event()
    held.set()
    cache.hold = held.is_set
    assert cache.figures(project, EXAMPLE, 0) == terrain_module.PENDING
    time.sleep(0.3)
    assert cache.figures(project, EXAMPLE, 0) == terrain_module.PENDING  # still waiting: not even started
    assert cache._working is None
    held.clear()
    assert cache.wait(10)
    assert cache.figures(project, EXAMPLE, 0).cells > 0

    monkeypatch.setattr(terrain_module, "HOLD_LIMIT_S", 0.2)
    stuck = TerrainFigureCache()
    stuck.hold = lambda: True  # a hold never released (the views never drawn) delays, never blocks
    began = time.perf_counter()
    assert stuck.figures(project, EXAMPLE, 1) == terrain_module.PENDING
    assert stuck.wait(10)
    assert stuck.figures(project, EXAMPLE, 1).cells > 0
    assert time.perf_counter() - began >= 0.2
