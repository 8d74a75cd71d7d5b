"""Terrain lanes for tests: the window evaluates in a child process, which a test's monkeypatch does not
reach; these children apply the test's settings themselves, or note each DEM they read in a file."""

from __future__ import annotations

import functools
import importlib
from pathlib import Path
from typing import Any


def serve_patched(connection, cancel, patches: dict[str, Any], log: str | None) -> None:
    """`project.terrain_process.serve` with ``patches`` (``"module.name": value``) set in the child first,
    and with ``log``, each `read_dem` of the child written as a line of that file."""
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
    serve(connection, cancel)


def patched_lane(patches: dict[str, Any] | None = None, log: Path | None = None):
    """A `TerrainLane` whose child runs `serve_patched`."""
    from planner_gui.project.terrain_process import TerrainLane

    target = functools.partial(serve_patched, patches=dict(patches or {}), log=None if log is None else str(log))
    return TerrainLane("patched", target=target)
