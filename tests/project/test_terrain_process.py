"""Terrain evaluations in a child process (`project.terrain_process`): the same result as in the calling
thread, refusals and cancels carried back as the caller's own, a child that dies replaced (issue 24)."""

from __future__ import annotations

import dataclasses
import os
import shutil
import threading
import time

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


@pytest.fixture(scope="module")
def slow_lane():
    """A child that pauses 20 ms at each progress step: cancelled or killed half-way on any machine."""
    from child_lanes import patched_lane

    lane = patched_lane(step_s=0.02)
    yield lane
    lane.close()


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


def test_the_child_answers_the_figures_or_the_maps_picture_and_keeps_its_last_result(lane, monkeypatch):
    """The table's worker asks for the figures only (a whole result of a DEM held whole can be 100 MB); the
    map asks for its picture, made in the child: making it here parsed the DEM's CRS and built a transformer
    in the window's process, 10–15 ms of its interpreter.  The same request again (the map asking for the row
    the worker has just done) is answered from the child's last result, without evaluating it again."""
    import planner_gui.project.terrain as project_terrain
    from planner_gui.terrain.evaluate import TerrainFigures
    from planner_gui.terrain.view import TerrainViewData, terrain_view_data

    path, project = _alone(3)
    here = terrain_result(project.scenarios[0], project.block, shared_scenario_dem(path, project),
                          project.bid.run_in_m)
    expected = terrain_view_data(here, project.scenarios[0].required_sigma_z_m, project.block.frame)

    def not_here(*_args, **_kwargs):
        raise AssertionError("the picture was made in this process")

    monkeypatch.setattr(project_terrain, "terrain_view_data", not_here)
    lane.evaluate(path, _alone(2)[1], answer="figures")  # the module's lane: its last result another's
    first: list[float] = []
    figures = lane.evaluate(path, project, progress=first.append, answer="figures")
    assert isinstance(figures, TerrainFigures) and figures == here.figures and first  # evaluated
    again: list[float] = []
    view = lane.evaluate(path, project, progress=again.append, answer="view")
    assert not again  # from the child's last result: no evaluation, no progress
    assert isinstance(view, TerrainViewData) and view.result.figures == here.figures
    np.testing.assert_array_equal(view.rgba, expected.rgba)
    assert view.levels == expected.levels and view.rect == expected.rect
    for (n, x, y), (n0, x0, y0) in zip(view.lines, expected.lines, strict=True):
        assert n == n0
        np.testing.assert_allclose(x, x0)
        np.testing.assert_allclose(y, y0)
    other: list[float] = []
    lane.evaluate(path, _alone(0)[1], progress=other.append, answer="figures")
    assert other  # another scenario: evaluated


def test_the_window_cache_gives_its_worker_the_figures_and_its_map_the_picture_from_the_child(monkeypatch):
    """With `processes`, what crosses from the child: the worker's rows as figures only; the map's row, the
    worker's first or not, as its picture with its result (never made in the window's process)."""
    import planner_gui.project.terrain as project_terrain
    import planner_gui.project.terrain_process as terrain_process
    from planner_gui.terrain.evaluate import TerrainFigures
    from planner_gui.terrain.view import TerrainViewData

    project = fileformat.load(EXAMPLE)
    expected = [TerrainFigureCache().compute(project, EXAMPLE, i).figures for i in (0, 1)]
    crossed: list[tuple[str, type]] = []
    real = TerrainLane.evaluate

    def noted(self, path, alone, progress=None, cancelled=None, answer="result"):
        value = real(self, path, alone, progress, cancelled, answer)
        crossed.append((answer, type(value)))
        return value

    def not_here(*_args, **_kwargs):
        raise AssertionError("evaluated or drawn in the window's process")

    monkeypatch.setattr(TerrainLane, "evaluate", noted)
    monkeypatch.setattr(project_terrain, "terrain_result", not_here)
    monkeypatch.setattr(project_terrain, "terrain_view_data", not_here)
    monkeypatch.setitem(terrain_process._LANES, "terrain", TerrainLane("answers"))
    try:
        cache = TerrainFigureCache()
        cache.processes = True
        assert cache.figures(project, EXAMPLE, 0) == terrain_module.PENDING
        assert cache.wait(60)
        assert cache.figures(project, EXAMPLE, 0) == expected[0]
        view = cache.compute_view(project, EXAMPLE, 0)  # the worker's row: the child's last result
        assert isinstance(view, TerrainViewData) and view.result.figures == expected[0]
        assert cache.compute_view(project, EXAMPLE, 1).result.figures == expected[1]
        assert cache.figures(project, EXAMPLE, 1) == expected[1]  # the map's evaluation kept for the table
    finally:
        terrain_process.lane().close()
    assert crossed == [("figures", TerrainFigures), ("view", TerrainViewData), ("view", TerrainViewData)]


def test_a_refusal_in_the_child_is_the_callers_plan_error_and_the_lane_goes_on(lane, tmp_path):
    path, project = _alone(0)
    missing = tmp_path / "gone.asc"
    with pytest.raises(PlanError) as refused:
        lane.evaluate(missing, project)
    assert "gone.asc" in refused.value.message
    assert lane.evaluate(path, project).figures.cells > 0


def test_a_cancel_stops_the_childs_evaluation_and_the_next_one_runs(slow_lane):
    lane = slow_lane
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


def test_a_child_that_dies_is_reported_and_replaced(slow_lane):
    lane = slow_lane
    path, project = _alone(0)
    lane.evaluate(path, project)
    old = lane._process.pid
    started = threading.Event()

    def kill_on_first_progress(_fraction: float) -> None:
        if not started.is_set():
            started.set()
            lane._process.kill()

    with pytest.raises(TerrainProcessFailed):  # another row: evaluated, not the child's last result
        lane.evaluate(path, _alone(1)[1], progress=kill_on_first_progress)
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


@pytest.mark.parametrize("refused", ["Process.start", "Event", "Pipe"])
def test_when_no_child_can_be_started_the_cache_evaluates_in_its_own_thread(monkeypatch, refused):
    """A system that refuses a new process (a limit on processes, a sandbox) still gets its figures: whether
    it refuses the child, the event (spawn's resource tracker is a process too) or the pipe."""
    import multiprocessing

    import planner_gui.project.terrain_process as terrain_process

    def refuse(*_args, **_kwargs):
        raise OSError(11, "Resource temporarily unavailable")

    class Refusing:
        def __init__(self, context):
            self._context = context

        def __getattr__(self, name):
            return refuse if name == refused else getattr(self._context, name)

        def Process(self, *args, **kwargs):  # noqa: N802 - multiprocessing's name
            process = self._context.Process(*args, **kwargs)
            if refused == "Process.start":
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
    terrain_process.lane().close()  # nothing started: nothing to stop, no error


def test_closing_a_lane_cancels_its_evaluation_and_every_later_one():
    """The app quitting: `close` does not wait for a long evaluation, and nothing starts a child again."""
    import time

    from child_lanes import patched_lane

    lane = patched_lane(step_s=0.02)
    path, project = _alone(0)
    lane.evaluate(path, project)  # started
    outcome: list[object] = []
    steps = threading.Event()

    def evaluate():
        try:
            outcome.append(lane.evaluate(path, _alone(1)[1],  # another row: evaluated, not the last result
                                         progress=lambda _f: (steps.set(), time.sleep(0.05))))
        except Exception as error:  # noqa: BLE001 - what the caller is told
            outcome.append(error)

    worker = threading.Thread(target=evaluate)
    worker.start()
    assert steps.wait(20)
    started = time.perf_counter()
    lane.close()
    worker.join(10)
    assert time.perf_counter() - started < 3.0 and not lane.running
    assert len(outcome) == 1 and isinstance(outcome[0], (TerrainCancelled, TerrainProcessFailed))
    with pytest.raises(TerrainCancelled):
        lane.evaluate(path, project)
    assert not lane.running


def test_a_refusals_value_that_does_not_pickle_comes_back_in_words():
    from planner_gui.project.terrain_process import _picklable

    assert _picklable(12.5) == 12.5 and _picklable("x.tif") == "x.tif"
    assert _picklable(threading.Lock()).startswith("<unlocked _thread.lock")


def test_the_maps_row_goes_before_the_row_the_worker_is_evaluating(monkeypatch, tmp_path):
    """They share one lane: a `compute` of another row cancels the worker's evaluation, which is done again
    after it (the map's row never waits for a whole evaluation of another)."""
    from child_lanes import patched_lane

    import planner_gui.project.terrain_process as terrain_process

    shutil.copytree(EXAMPLE.parent / "terrain", tmp_path / "terrain")
    example = tmp_path / EXAMPLE.name
    shutil.copy(EXAMPLE, example)
    project = fileformat.load(example)
    expected = [TerrainFigureCache().compute(project, example, i).figures for i in (0, 1)]
    slow = patched_lane(step_s=0.05)
    monkeypatch.setitem(terrain_process._LANES, "terrain", slow)
    cache = TerrainFigureCache()
    cache.processes = True
    begun: list[object] = []
    original = TerrainFigureCache._evaluate

    def noted(self, path, alone, *args, **kwargs):
        begun.append(alone.scenarios[0])
        return original(self, path, alone, *args, **kwargs)

    monkeypatch.setattr(TerrainFigureCache, "_evaluate", noted)
    try:
        assert cache.figures(project, example, 0) == terrain_module.PENDING  # the worker takes row 0
        deadline = time.perf_counter() + 30
        while cache._working is None and time.perf_counter() < deadline:
            time.sleep(0.01)
        time.sleep(0.2)  # half-way through row 0
        assert cache.compute(project, example, 1).figures == expected[1]
        assert cache.figures(project, example, 0) == terrain_module.PENDING  # not done: cancelled, queued again
        assert cache.wait(60)
        assert cache.figures(project, example, 0) == expected[0]
    finally:
        slow.close()
    rows = [project.scenarios.index(s) for s in begun]
    # Row 0, then the map's row 1 at once, then row 0 again: once, or more when the map's row outlasts the
    # worker's hold and the worker, trying, is cancelled again (a slow or loaded machine).
    assert rows[:2] == [0, 1] and len(rows) >= 3 and set(rows[2:]) == {0}, rows


def test_a_worker_whose_lane_is_closed_stops_rather_than_trying_again(monkeypatch):
    import planner_gui.project.terrain_process as terrain_process

    closed = TerrainLane("closed")
    closed.close()
    monkeypatch.setitem(terrain_process._LANES, "terrain", closed)
    project = fileformat.load(EXAMPLE)
    cache = TerrainFigureCache()
    cache.processes = True
    for row in range(len(project.scenarios)):
        assert cache.figures(project, EXAMPLE, row) == terrain_module.PENDING
    assert cache.wait(5)  # each row refused at once (the app is quitting), none queued again
    assert cache._queue == [] and not closed.running
