"""QUndoCommand wrappers around the pure project commands.

The pure command is carried out *before* it is pushed, so that a refused
edit never reaches the stack; the wrapper's first ``redo`` (which
``QUndoStack.push`` calls) therefore does nothing.  Consecutive edits of one
cell merge into one step (Orange3's paint-data widget does the same).
"""

from __future__ import annotations

from PySide6.QtCore import QObject, Signal
from PySide6.QtGui import QUndoCommand, QUndoStack

from ...project import commands as cmd
from ...project.table import ProjectDocument

SINGLE_CELL_ID = 0x5E7


class ProjectUndoCommand(QUndoCommand):
    """One undo step: a pure command already carried out, and its inverse."""

    def __init__(self, document: ProjectDocument, command: cmd.Command, inverse: cmd.Command) -> None:
        super().__init__(command.label)
        self.document = document
        self.command = command
        self.inverse = inverse
        self._pushed = False

    def redo(self) -> None:
        if not self._pushed:
            self._pushed = True
            return
        self.inverse = self.document.execute(self.command)

    def undo(self) -> None:
        self.command = self.document.execute(self.inverse)

    def id(self) -> int:  # noqa: A003 (Qt's name)
        if isinstance(self.command, cmd.SetCells) and len(self.command.changes) == 1:
            return SINGLE_CELL_ID
        return -1

    def mergeWith(self, other: QUndoCommand) -> bool:  # noqa: N802 (Qt override)
        if not isinstance(other, ProjectUndoCommand) or other.id() != self.id():
            return False
        assert isinstance(self.command, cmd.SetCells) and isinstance(other.command, cmd.SetCells)
        assert isinstance(self.inverse, cmd.SetCells) and isinstance(other.inverse, cmd.SetCells)
        command = cmd.merged(self.command, other.command)
        inverse = cmd.merged(other.inverse, self.inverse)
        if command is None or inverse is None:
            return False
        self.command, self.inverse = command, inverse
        change = command.changes[0]
        if change.old == change.new and type(change.old) is type(change.new):
            self.setObsolete(True)
        return True


class ProjectEditor(QObject):
    """The document and its undo stack: every change of the project goes through `submit`.

    Signals
    -------
    refused(str)
        An edit was refused; the message says why (the project is unchanged).
    """

    refused = Signal(str)
    submitted = Signal(str)

    def __init__(self, document: ProjectDocument, parent: QObject | None = None) -> None:
        super().__init__(parent)
        self.document = document
        self.undo_stack = QUndoStack(self)

    def submit(self, *commands: cmd.Command, label: str | None = None) -> cmd.RefusedEdit | None:
        """Carry out ``commands`` as one undo step, or none of them.

        Returns
        -------
        RefusedEdit or None
            The reason, when refused (also emitted as `refused`).
        """
        done: list[tuple[cmd.Command, cmd.Command]] = []
        try:
            for command in commands:
                done.append((command, self.document.execute(command)))
        except cmd.RefusedEdit as error:
            for _command, inverse in reversed(done):
                self.document.execute(inverse)
            self.refused.emit(error.message)
            return error
        if not done:
            return None
        if len(done) == 1:
            self.undo_stack.push(ProjectUndoCommand(self.document, *done[0]))
        else:
            self.undo_stack.beginMacro(label or commands[0].label)
            for command, inverse in done:
                self.undo_stack.push(ProjectUndoCommand(self.document, command, inverse))
            self.undo_stack.endMacro()
        self.submitted.emit(label or commands[0].label)
        return None

    def reset(self, project, modified: bool = False) -> None:
        """Edit another project: the stack is emptied; ``modified`` for a recovered one."""
        self.undo_stack.clear()
        self.document.replace_project(project)
        if modified:
            self.undo_stack.resetClean()
