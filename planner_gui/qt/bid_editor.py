"""The project's bid inputs, editable (and undoable), and the selected scenario's bid."""

from __future__ import annotations

import math

from PySide6.QtCore import Qt
from PySide6.QtWidgets import QFormLayout, QGroupBox, QLabel, QLineEdit, QVBoxLayout, QWidget, QToolTip

from ..core.cost import bid_cost
from ..core.plan_error import PlanError
from ..project import commands as cmd
from ..project.project import BID_FIELD_INFO
from ..project.scenario import Scenario
from ..project.units import edit_text, format_number, parse_bid_field
from .models.undo import ProjectEditor


class BidInputsEditor(QWidget):
    """A form of the bid inputs; each accepted change is one undo step."""

    def __init__(self, editor: ProjectEditor, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.editor = editor
        self.status = lambda text: None
        self.fields: dict[str, QLineEdit] = {}
        self._scenario: Scenario | None = None
        inputs = QGroupBox("Bid inputs (project)")
        form = QFormLayout(inputs)
        form.setFieldGrowthPolicy(QFormLayout.FieldGrowthPolicy.AllNonFixedFieldsGrow)
        self.name_edit = QLineEdit()
        self.name_edit.editingFinished.connect(self._commit_name)
        form.addRow("Project name", self.name_edit)
        for field, (label, unit, _least) in BID_FIELD_INFO.items():
            self.fields[field] = self._line_edit(field)
            form.addRow(f"{label} ({unit})", self.fields[field])
        self.fields["currency"] = self._line_edit("currency")
        form.addRow("Currency", self.fields["currency"])

        self.result_box = QGroupBox("Bid of the selected scenario")
        self.result = QLabel()
        self.result.setTextFormat(Qt.TextFormat.RichText)
        self.result.setTextInteractionFlags(Qt.TextInteractionFlag.TextSelectableByMouse)
        QVBoxLayout(self.result_box).addWidget(self.result)
        layout = QVBoxLayout(self)
        layout.addWidget(inputs)
        layout.addWidget(self.result_box)
        layout.addStretch(1)
        document = editor.document
        document.bid_changed.connect(self.refresh)
        document.name_changed.connect(self.refresh)
        document.reset.connect(self.refresh)
        self.refresh()

    def _line_edit(self, field: str) -> QLineEdit:
        edit = QLineEdit()
        edit.setAlignment(Qt.AlignmentFlag.AlignRight)
        edit.editingFinished.connect(lambda f=field: self._commit(f))
        return edit

    def refresh(self) -> None:
        project = self.editor.document.project
        self.name_edit.setText(project.name)
        self.name_edit.setCursorPosition(0)
        for field, edit in self.fields.items():
            edit.setText(edit_text(getattr(project.bid, field)))
            edit.setStyleSheet("")
        self.show_scenario(self._scenario)

    def _commit(self, field: str) -> None:
        edit = self.fields[field]
        bid = self.editor.document.project.bid
        old = getattr(bid, field)
        try:
            new = parse_bid_field(field, edit.text())
        except PlanError as error:
            self._refuse(edit, error.message)
            return
        if new == old:
            edit.setText(edit_text(old))
            return
        error = self.editor.submit(cmd.SetBid(field, old, new, label=f"Edit {BID_FIELD_INFO.get(field, (field,))[0]}"))
        if error is not None:
            self._refuse(edit, error.message)
        else:
            self.status(f"Bid: {field} = {edit_text(new)}")

    def _commit_name(self) -> None:
        project = self.editor.document.project
        text = self.name_edit.text()
        if text.strip() == project.name:
            return
        error = self.editor.submit(cmd.SetProjectName(project.name, text))
        if error is not None:
            self._refuse(self.name_edit, error.message)

    def _refuse(self, edit: QLineEdit, message: str) -> None:
        self.status(f"Refused: {message}")
        self.refresh()
        edit.setStyleSheet("background: #FFDCDC")
        edit.setToolTip(f"Refused: {message}")
        QToolTip.showText(edit.mapToGlobal(edit.rect().bottomLeft()), message, edit)

    def show_scenario(self, scenario: Scenario | None) -> None:
        """The bid in money for ``scenario`` with the project's inputs."""
        self._scenario = scenario
        if scenario is None:
            self.result.setText("<i>Select a scenario</i>")
            return
        bid = self.editor.document.project.bid
        cost = bid_cost(scenario, bid)
        currency = bid.currency

        def money(value: float) -> str:
            return f"{format_number(round(value)) if math.isfinite(value) else '—'} {currency}"

        rows = [
            ("Flight lines", f"{cost.lines}"),
            ("Line-km", f"{cost.line_km:,.0f} km"),
            ("Flight hours", f"{cost.flight_hours:,.1f} h"),
            ("Collection", money(cost.collection)),
            ("Reduction", money(cost.reduction)),
            ("Contingency", money(cost.contingency)),
            ("<b>Total</b>", f"<b>{money(cost.total)}</b>"),
        ]
        name = scenario.name.replace("&", "&amp;").replace("<", "&lt;")
        self.result.setText(
            f"<i>{name}</i><table cellspacing='4'>"
            + "".join(f"<tr><td>{k}</td><td align='right'>{v}</td></tr>" for k, v in rows)
            + "</table>"
        )
