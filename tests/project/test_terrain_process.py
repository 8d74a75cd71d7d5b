"""Terrain evaluations in a child process (`project.terrain_process`): the same result as in the calling
thread, refusals and cancels carried back as the caller's own, a child that dies replaced (issue 24)."""

from __future__ import annotations

import dataclasses
import os
import shutil
import threading

import numpy as np
import pytest

from planner_gui.core.plan_error import PlanError
from planner_gui.project import fileformat
from planner_gui.project import terrain as terrain_module
from planner_gui.project.project import Project
from planner_gui.project.terrain import TerrainFigureCache, shared_scenario_dem, terrain_path
from planner_gui.project.terrain_process import TerrainLane, TerrainProcessFailed
from planner_gui.resources import resources_dir
from planner_gui.terrain.evaluate import TerrainCancelled
from planner_gui.terrain.source import terrain_result

EXAMPLE = resources_dir() / "examples" / "terrain-jacksboro.json"


@pytest.fixture(scope="module")
def lane():
    lane = TerrainLane("test")
    yield lane
    lane.close()
    assert not lane.running


def _alone(index: int) -> tuple[object, Project]:
    project = fileformat.load(EXAMPLE)
    scenario = project.scenarios[index]
    return terrain_path(project, EXAMPLE), Project(name="", bid=project.bid, scenarios=[scenario],
                                                   block=project.block)


def test_the_child_gives_the_result_of_the_calling_thread(lane):
    for index in (0, 3):
        path, project = _alone(index)
        here = terrain_result(project.scenarios[0], project.block, shared_scenario_dem(path, project),
                              project.bid.run_in_m)
        seen: list[float] = []
        there = lane.evaluate(path, project, progress=seen.append)
        assert there.figures == here.figures
        np.testing.assert_array_equal(there.sigma_z_m, here.sigma_z_m)
        np.testing.assert_array_equal(there.mask, here.mask)
        assert there.lines == here.lines
        assert seen and seen == sorted(seen) and 0.0 <= seen[0] and seen[-1] <= 1.0
    assert lane._process.pid != os.getpid()


def test_a_refusal_in_the_child_is_the_callers_plan_error_and_the_lane_goes_on(lane, tmp_path):
    path, project = _alone(0)
    missing = tmp_path / "gone.asc"
    with pytest.raises(PlanError) as refused:
        lane.evaluate(missing, project)
    assert "gone.asc" in refused.value.message
    assert lane.evaluate(path, project).figures.cells > 0


def test_a_cancel_stops_the_childs_evaluation_and_the_next_one_runs(lane):
    path, project = _alone(1)
    steps = []

    def cancel_after_first_step() -> bool:
        return bool(steps)

    with pytest.raises(TerrainCancelled):
        lane.evaluate(path, project, progress=steps.append, cancelled=cancel_after_first_step)
    assert lane.evaluate(path, project).figures.cells > 0  # the flag was cleared for the next


def test_a_caller_waiting_for_a_busy_lane_can_cancel_while_it_waits(lane):
    path, project = _alone(2)
    lane._lock.acquire()  # another caller's evaluation
    try:
        with pytest.raises(TerrainCancelled):
            lane.evaluate(path, project, cancelled=lambda: True)
    finally:
        lane._lock.release()


def test_a_child_that_dies_is_reported_and_replaced(lane):
    path, project = _alone(0)
    lane.evaluate(path, project)
    old = lane._process.pid
    started = threading.Event()

    def kill_on_first_progress(_fraction: float) -> None:
        if not started.is_set():
            started.set()
            lane._process.kill()

    with pytest.raises(TerrainProcessFailed):
        lane.evaluate(path, project, progress=kill_on_first_progress)
    assert lane.evaluate(path, project).figures.cells > 0
    assert lane._process.pid != old


def test_the_cache_in_processes_mode_evaluates_nothing_in_this_process(monkeypatch, tmp_path):
    """The window's cache (`processes`): its figures and `compute` equal the in-thread ones, and this
    process's `terrain_result` is never called."""
    shutil.copytree(EXAMPLE.parent / "terrain", tmp_path / "terrain")
    example = tmp_path / EXAMPLE.name
    shutil.copy(EXAMPLE, example)
    project = fileformat.load(example)
    here = TerrainFigureCache()
    expected = [here.compute(project, example, i).figures for i in (0, 1)]

    def not_here(*_args, **_kwargs):
        raise AssertionError("evaluated in the window's process")

    monkeypatch.setattr(terrain_module, "terrain_result", not_here)
    cache = TerrainFigureCache()
    cache.processes = True
    assert cache.figures(project, example, 0) == terrain_module.PENDING
    assert cache.wait(60)
    assert cache.figures(project, example, 0) == expected[0]
    assert cache.compute(project, example, 1).figures == expected[1]
    moved = dataclasses.replace(project, scenarios=[project.scenarios[1]])
    assert cache.figures(moved, example, 0) == expected[1]  # kept by value


def test_when_no_child_can_be_started_the_cache_evaluates_in_its_own_thread(monkeypatch):
    """A system that refuses a new process (a limit on processes, a sandbox) still gets its figures."""
    import multiprocessing

    import planner_gui.project.terrain_process as terrain_process

    class Refusing:
        def __init__(self, context):
            self._context = context

        def __getattr__(self, name):
            return getattr(self._context, name)

        def Process(self, *args, **kwargs):  # noqa: N802 - multiprocessing's name
            process = self._context.Process(*args, **kwargs)

            def refuse():
                raise OSError(11, "Resource temporarily unavailable")

            process.start = refuse
            return process

    real = multiprocessing.get_context
    monkeypatch.setattr(terrain_process.multiprocessing, "get_context", lambda method: Refusing(real(method)))
    monkeypatch.setitem(terrain_process._LANES, "terrain", TerrainLane("refused"))
    project = fileformat.load(EXAMPLE)
    expected = TerrainFigureCache().compute(project, EXAMPLE, 2).figures
    cache = TerrainFigureCache()
    cache.processes = True
    assert cache.compute(project, EXAMPLE, 2).figures == expected
    with pytest.raises(terrain_process.TerrainProcessUnavailable, match="cannot start"):
        terrain_process.lane().evaluate(terrain_path(project, EXAMPLE), _alone(2)[1])
    assert not terrain_process.lane().running
