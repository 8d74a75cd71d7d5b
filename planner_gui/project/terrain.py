"""The project's terrain: the DEM named in ``project.block.terrain.path`` and σz over it (SPEC §12)."""

from __future__ import annotations

import os
from pathlib import Path

from ..core.plan_error import PlanError
from ..terrain.dem import Dem, read_dem
from ..terrain.evaluate import Cancelled, Progress, TerrainResult, evaluate_terrain
from .project import Project


def terrain_path(project: Project, project_file: str | os.PathLike[str] | None) -> Path | None:
    """The DEM file of the project (its ``terrain.path`` taken relative to the project file), or None."""
    if project.block is None:
        return None
    terrain = project.block.extra.get("terrain")
    if not isinstance(terrain, dict) or not isinstance(terrain.get("path"), str):
        return None
    path = Path(terrain["path"])
    if not path.is_absolute() and project_file is not None:
        path = Path(project_file).resolve().parent / path
    return path


def project_dem(project: Project, project_file: str | os.PathLike[str] | None) -> Dem | None:
    """The project's DEM read (`PlanError` naming the file when it cannot be), or None without terrain."""
    path = terrain_path(project, project_file)
    return None if path is None else read_dem(path)


def scenario_terrain(project: Project, index: int, dem: Dem, progress: Progress | None = None,
                     cancelled: Cancelled | None = None) -> TerrainResult:
    """σz and the masks of scenario ``index`` (0-based) over ``dem`` at the project's located block."""
    if project.block is None:
        raise PlanError("project.block", None, "terrain needs a located block")
    if not 0 <= index < len(project.scenarios):
        raise PlanError("--scenario", index + 1, f"the project has {len(project.scenarios)} scenarios")
    return evaluate_terrain(project.scenarios[index], project.block, dem, project.bid.run_in_m, progress, cancelled)
