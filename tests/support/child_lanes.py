"""Terrain lanes for tests: the window evaluates in a child process, which a test's monkeypatch does not
reach; these children apply the test's settings themselves, note each DEM they read in a file, or pause at
each progress step (slow enough to cancel or kill half-way on any machine)."""

from __future__ import annotations

import functools
import importlib
import time
from pathlib import Path
from typing import Any


def serve_patched(connection, cancel, patches: dict[str, Any], log: str | None, step_s: float,
                  evaluations: str | None = None) -> None:
    """`project.terrain_process.serve` with ``patches`` (``"module.name": value``) set in the child first;
    with ``log``, each `read_dem` of the child written as a line of that file; with ``step_s``, that long
    a pause at each progress step of an evaluation; with ``evaluations``, the name of each scenario the
    child evaluates written as a line of that file."""
    from planner_gui.project import terrain as project_terrain
    from planner_gui.project.terrain_process import serve
    from planner_gui.terrain import dem as dem_module
    from planner_gui.terrain import source

    for dotted, value in patches.items():
        module, name = dotted.rsplit(".", 1)
        setattr(importlib.import_module(module), name, value)
    if log is not None:
        def counting(path, *args, **kwargs):
            with open(log, "a", encoding="utf-8") as stream:
                stream.write(f"{path}\n")
            return dem_module.read_dem(path, *args, **kwargs)

        for module in (project_terrain, source):
            if hasattr(module, "read_dem"):
                module.read_dem = counting
    # The child evaluates through `project.terrain.evaluate_alone`, which calls this module's name.
    if step_s > 0:
        real = project_terrain.terrain_result

        def slow(scenario, block, dem, run_in_m=0.0, progress=None, cancelled=None):
            def step(fraction: float) -> None:
                time.sleep(step_s)
                if progress is not None:
                    progress(fraction)

            return real(scenario, block, dem, run_in_m, step, cancelled)

        project_terrain.terrain_result = slow
    if evaluations is not None:
        evaluating = project_terrain.terrain_result

        def noted(scenario, *args, **kwargs):
            with open(evaluations, "a", encoding="utf-8") as stream:
                stream.write(f"{scenario.name}\n")
            return evaluating(scenario, *args, **kwargs)

        project_terrain.terrain_result = noted
    serve(connection, cancel)


def patched_lane(patches: dict[str, Any] | None = None, log: Path | None = None, step_s: float = 0.0,
                 evaluations: Path | None = None):
    """A `TerrainLane` whose child runs `serve_patched`."""
    from planner_gui.project.terrain_process import TerrainLane

    target = functools.partial(serve_patched, patches=dict(patches or {}), log=None if log is None else str(log),
                               step_s=step_s, evaluations=None if evaluations is None else str(evaluations))
    return TerrainLane("patched", target=target)
