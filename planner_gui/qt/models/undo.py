"""QUndoCommand wrappers around the pure project commands.

The pure command is carried out *before* it is pushed, so that a refused
edit never reaches the stack; the wrapper's first ``redo`` (which
``QUndoStack.push`` calls) therefore does nothing.  Every committed edit is
its own step, even of the same cell twice: Ctrl+Z goes back one entry, as in
a spreadsheet (a paste or a fill is one step because it is one command).
"""

from __future__ import annotations

from PySide6.QtCore import QObject, Signal
from PySide6.QtGui import QUndoCommand, QUndoStack

from ...project import commands as cmd
from ...project.table import ProjectDocument
from ...core.plan_error import PlanError
from ..messages import describe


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
            self.refused.emit(self.describe(error))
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

    def describe(self, error: PlanError) -> str:
        """``error`` in the window's words (column labels, tidy numbers, the currency)."""
        return describe(error, self.document.project.bid.currency)

    def reset(self, project, modified: bool = False) -> None:
        """Edit another project: the stack is emptied; ``modified`` for a recovered one."""
        self.undo_stack.clear()
        self.document.replace_project(project)
        if modified:
            self.undo_stack.resetClean()
