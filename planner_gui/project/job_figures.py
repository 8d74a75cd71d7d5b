"""Each block of a job judged as the client will see it (SPEC §17 with §11–§12): the block figures of its
scenario over its polygon, and over its own DEM when the block names a terrain (``blocks[i].terrain.path``,
relative to the project file).

A block's DEM is read for that block alone (the window under its polygon and its scenario's swaths) and
its figures are those `evaluate_terrain` gives a project whose block it is, so a job of one block over a
DEM and the same block as a version 2 project's block give the same figures.
"""

from __future__ import annotations

import dataclasses
import os
from dataclasses import dataclass
from typing import Any

from ..core.evaluation import DEFAULT_RESOLUTION, evaluate
from ..core.plan_error import PlanError
from ..terrain.evaluate import TerrainFigures
from ..terrain.source import terrain_figures
from .accuracy_statement import AccuracyStatement, accuracy_statement, terrain_statement
from .bidding import block_result
from .job import block_as_project
from .project import Project
from .terrain import project_dem


@dataclass(frozen=True)
class JobBlockFigures:
    """One block's accuracy: over its polygon (flat), and over its DEM (None without one; ``terrain_note``
    says why when the DEM could not judge it, e.g. swaths beyond the DEM)."""

    name: str
    scenario: str
    stereo_share: float
    share_within_requirement: float
    terrain: TerrainFigures | None = None
    terrain_note: str = ""

    def to_json(self) -> dict[str, Any]:
        data: dict[str, Any] = {"stereo_share": self.stereo_share,
                                "share_within_requirement": self.share_within_requirement,
                                "terrain": None if self.terrain is None else self.terrain.to_json()}
        if self.terrain_note:
            data["terrain_note"] = self.terrain_note
        return data


def block_alone(project: Project, name: str) -> Project:
    """The project as one block of its job: that block located, only the scenario flown on it."""
    alone, index = block_as_project(project, name)
    return dataclasses.replace(alone, scenarios=[alone.scenarios[index]])


def job_block_figures(project: Project, project_file: str | os.PathLike[str] | None,
                      resolution: int = DEFAULT_RESOLUTION) -> list[JobBlockFigures]:
    """Every block's figures (the module's docstring); [] without a job.

    Raises
    ------
    PlanError
        A block's DEM that cannot be read (naming the file).
    """
    return [JobBlockFigures(j.name, j.scenario.name, j.flat.stereo_share, j.flat.share_within_requirement,
                            j.terrain, j.note) for j in _judged(project, project_file, resolution)]


@dataclass(frozen=True)
class _Judged:
    """One block evaluated once: its scenario over its polygon, and over its DEM when it names one."""

    name: str
    alone: Project
    scenario: Any
    evaluation: Any
    flat: Any
    terrain: TerrainFigures | None
    note: str


def _judged(project: Project, project_file: str | os.PathLike[str] | None, resolution: int) -> list[_Judged]:
    if project.job is None:
        return []
    found = []
    for block in project.job.blocks:
        alone = block_alone(project, block.name)
        scenario = alone.scenarios[0]
        evaluation = evaluate(scenario, resolution, alone.bid.block)
        flat = block_result(scenario, evaluation, alone.bid, alone.block)
        dem = project_dem(alone, project_file) if project_file is not None else None
        terrain, note = None, ""
        if dem is not None:
            try:
                terrain = terrain_figures(scenario, alone.block, dem, alone.bid.run_in_m)
            except PlanError as error:  # its swaths leave the DEM: the block keeps its flat figures
                note = error.message
        found.append(_Judged(block.name, alone, scenario, evaluation, flat, terrain, note))
    return found


@dataclass(frozen=True)
class BlockAccuracy:
    """One block's accuracy statement as the client reads it (SPEC §21): over its DEM when it names one that
    judges it, else over its polygon."""

    name: str
    scenario: str
    statement: AccuracyStatement
    stereo_share: float
    share_within_requirement: float
    shadow_share: float | None
    layover_share: float | None
    terrain_note: str = ""

    @property
    def over_dem(self) -> bool:
        return self.statement.over_terrain


def job_block_accuracy(project: Project, project_file: str | os.PathLike[str] | None,
                       resolution: int = DEFAULT_RESOLUTION) -> list[BlockAccuracy]:
    """Every block's statement (the proposal's page 1 and job page, the workbook's Summary); [] without a job.

    Raises
    ------
    PlanError
        A block's DEM that cannot be read (naming the file).
    """
    found = []
    for j in _judged(project, project_file, resolution):  # each block evaluated once
        if j.terrain is not None:
            found.append(BlockAccuracy(j.name, j.scenario.name, terrain_statement(j.terrain),
                                       max(0.0, 1.0 - j.terrain.share_no_stereo), j.terrain.share_within_requirement,
                                       j.terrain.share_shadow, j.terrain.share_layover))
            continue
        statement = accuracy_statement(j.scenario, j.evaluation, j.alone.bid, j.alone.block)
        found.append(BlockAccuracy(j.name, j.scenario.name, statement, j.flat.stereo_share,
                                   j.flat.share_within_requirement, None, None, j.note))
    return found
