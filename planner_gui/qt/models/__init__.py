"""Qt adapters over the pure project model: the table model and the undo wrappers."""

from .scenario_table import ScenarioTableModel
from .undo import ProjectEditor, ProjectUndoCommand

__all__ = ["ProjectEditor", "ProjectUndoCommand", "ScenarioTableModel"]
