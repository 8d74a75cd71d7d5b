"""The Satellite tab: the project's images scenarios (SPEC §20), and pickers that make one from the presets.

The list shows every images scenario with its σz at the block's centre and over the block and the
imagery's total (`project.images.images_figures`, the workbook's and the proposal's figures).  The form
below picks a sensor, and for each image a beam, a pass (ascending or descending) and a look side, from
the sensor presets (resources/sensors/sensors.json); "Add" makes a new images scenario of them and
"Apply" changes the selected one; the map shows the selected one's footprints (each beam's swath, from the
presets, centred on the block along its pass's track) over the block.  Every change is one `commands.SetImages` through the editor: undoable,
and refused whole (the window says why) when the scenario breaks a rule.  A figure whose source the presets
mark ``checked: false`` (recalled from the document, not read in a stored copy) is flagged under the form.
"""

from __future__ import annotations

import math
from typing import Callable

import pyqtgraph as pg
from PySide6.QtWidgets import (
    QComboBox, QFormLayout, QGroupBox, QHBoxLayout, QHeaderView, QLabel, QLineEdit, QPushButton, QTableWidget,
    QTableWidgetItem, QVBoxLayout, QWidget,
)

from ..core.passes import DIRECTIONS
from ..core.plan_error import PlanError
from ..core.sensors import SensorCatalogue, load_sensors
from ..project import commands as cmd
from ..project.image_entries import (applied_to, block_latitude_deg, images_entry, preset_scenario_data,
                                     with_entry)
from ..project.images import block_outline_en, footprints_en, images_figures
from ..project.schema import IMAGES_SCENARIO_FIELDS
from .models.undo import ProjectEditor
from .views.style import paper_plot
from .views.lazy_tab import LazyTab

_FIELD = {f.name: f for f in IMAGES_SCENARIO_FIELDS}
FOOTPRINT_COLOURS = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b")
LIST_HEADERS = ("#", "Name", "Images", "σz centre (m)", "Mean σz (m)", "Required (m)", "Meets", "Imagery")
MAX_IMAGES = 6


def no_sigma_words(point: dict) -> str:
    """Why an images scenario has no σz (``evaluate``'s point figures), or "" when it has one."""
    sigma = point.get("point_sigma_z_m")
    if isinstance(sigma, (int, float)) and math.isfinite(sigma):
        return ""
    angles = [p["intersection_angle_deg"] for p in point.get("pairs", ())
              if isinstance(p.get("intersection_angle_deg"), (int, float))]
    widest = max(angles, default=0.0)
    return (f"No σz: no pair of images sees the ground from different enough directions (the widest intersection "
            f"angle is {widest:.2f}°): images from the same beam, pass and side, or nearly so, give no parallax")


def _metres(value) -> str:
    return f"{value:,.1f}" if isinstance(value, (int, float)) and math.isfinite(value) else "—"


class ImagesPanel(LazyTab):
    """The images scenarios' list and the preset pickers (see the module's docstring)."""

    def __init__(self, editor: ProjectEditor, parent: QWidget | None = None,
                 catalogue: SensorCatalogue | None = None) -> None:
        super().__init__(parent)
        self.editor = editor
        self.document = editor.document
        self.status: Callable[[str], None] = lambda text: None
        self.catalogue = catalogue or load_sensors()
        layout = QVBoxLayout(self)

        self.list = QTableWidget(0, len(LIST_HEADERS))
        self.list.setHorizontalHeaderLabels(list(LIST_HEADERS))
        self.list.horizontalHeader().setSectionResizeMode(QHeaderView.ResizeMode.ResizeToContents)
        self.list.horizontalHeader().setSectionResizeMode(1, QHeaderView.ResizeMode.Stretch)
        self.list.setSelectionBehavior(QTableWidget.SelectionBehavior.SelectRows)
        self.list.setSelectionMode(QTableWidget.SelectionMode.SingleSelection)
        self.list.setEditTriggers(QTableWidget.EditTrigger.NoEditTriggers)
        self.list.setMinimumHeight(110)
        self.list.itemSelectionChanged.connect(self._show_selected)
        layout.addWidget(QLabel("Images scenarios (satellite or stated images): σz is the least-squares "
                                "intersection of all their images, matching error included"))
        layout.addWidget(self.list, 1)

        box = QGroupBox("An images scenario from the sensor presets")
        form = QFormLayout(box)
        self.name = QLineEdit("Satellite stereo")
        self.name.setToolTip(_FIELD["name"].describe())
        form.addRow("Name", self.name)
        self.sensor = QComboBox()
        self.sensor.setToolTip(_FIELD["sensor"].describe())
        for name, sensor in self.catalogue.sensors.items():
            if sensor.kind == "satellite":
                self.sensor.addItem(name)
        self.sensor.currentTextChanged.connect(self._sensor_changed)
        form.addRow("Sensor", self.sensor)
        self.image_rows: list[tuple[QComboBox, QComboBox, QComboBox]] = []
        self.images_box = QVBoxLayout()
        form.addRow("Images (beam, pass, look side)", self.images_box)
        count_buttons = QHBoxLayout()
        self.more_button = QPushButton("One more image")
        self.fewer_button = QPushButton("One fewer")
        self.more_button.clicked.connect(lambda: self.set_image_count(len(self.image_rows) + 1))
        self.fewer_button.clicked.connect(lambda: self.set_image_count(len(self.image_rows) - 1))
        count_buttons.addWidget(self.more_button)
        count_buttons.addWidget(self.fewer_button)
        form.addRow("", count_buttons)
        self.latitude = QLineEdit()
        self.latitude.setPlaceholderText("the located block's")
        self.latitude.setToolTip(_FIELD["latitude_deg"].describe())
        form.addRow(_FIELD["latitude_deg"].title, self.latitude)
        self.required = QLineEdit("10")
        self.required.setToolTip(_FIELD["required_sigma_z_m"].describe())
        form.addRow(_FIELD["required_sigma_z_m"].title, self.required)
        self.sources = QLabel()
        self.sources.setWordWrap(True)
        form.addRow("Sources", self.sources)
        buttons = QHBoxLayout()
        self.add_button = QPushButton("Add")
        self.apply_button = QPushButton("Apply to the selected")
        self.remove_button = QPushButton("Remove the selected")
        self.add_button.clicked.connect(lambda: self.add_scenario())
        self.apply_button.clicked.connect(lambda: self.apply_to_selected())
        self.remove_button.clicked.connect(lambda: self.remove_selected())
        for button in (self.add_button, self.apply_button, self.remove_button):
            buttons.addWidget(button)
        form.addRow("", buttons)
        layout.addWidget(box)

        self._map: pg.PlotWidget | None = None
        """Built when first drawn (issue 24, item 16: a hidden tab's plot cost the window's opening)."""
        self._layout = layout
        self._stale = True
        """The list is not the project's: refreshed when the tab is next shown (never computed while hidden)."""
        self.refreshes = 0
        """How many times the list was computed (`images_figures`), for tests."""

        self._sensor_changed(self.sensor.currentText())
        self.set_image_count(2)
        for event in (self.document.bid_changed, self.document.reset):
            event.connect(lambda *_args: self.refresh())
        self.refresh()

    # The pickers ------------------------------------------------------------------------------------

    def set_image_count(self, count: int) -> None:
        """Show ``count`` image rows (2 to `MAX_IMAGES`): a new row copies the last one's pass and side."""
        count = max(2, min(MAX_IMAGES, count))
        while len(self.image_rows) > count:
            for widget in self.image_rows.pop():
                widget.setParent(None)
        while len(self.image_rows) < count:
            beam, direction, side = QComboBox(), QComboBox(), QComboBox()
            direction.addItems(list(DIRECTIONS))
            row = QHBoxLayout()
            for widget in (beam, direction, side):
                row.addWidget(widget)
            self.images_box.addLayout(row)
            self.image_rows.append((beam, direction, side))
            self._fill_beams(len(self.image_rows) - 1)
        self.more_button.setEnabled(count < MAX_IMAGES)
        self.fewer_button.setEnabled(count > 2)

    def _sensor_changed(self, name: str) -> None:
        for index in range(len(self.image_rows)):
            self._fill_beams(index)
        self._show_sources(name)

    def _fill_beams(self, index: int) -> None:
        name = self.sensor.currentText()
        if not name:
            return
        sensor = self.catalogue.sensor(name)
        beam, _direction, side = self.image_rows[index]
        beam.clear()
        beam.addItems([b.name for b in sensor.beams])
        beam.setCurrentIndex(min(index, len(sensor.beams) - 1) if index < 2 else len(sensor.beams) - 1)
        side.clear()
        side.addItems(list(sensor.look_sides))

    def _show_sources(self, name: str) -> None:
        if not name:
            self.sources.setText("")
            return
        sensor = self.catalogue.sensor(name)
        used = set(sensor.sources.values()) | {s for beam in sensor.beams for s in beam.sources.values()}
        lines = []
        for source in sorted(used):
            entry = self.catalogue.sources.get(source, {})
            flag = "" if entry.get("checked") else " — not checked against a stored copy (recalled)"
            lines.append(f"{source}{flag}")
        missing = [b.name for b in sensor.beams if b.incidence_centre_deg is None or b.ground_pixel_m is None]
        if sensor.altitude_m is None or sensor.inclination_deg is None:
            lines.append("No sourced altitude and inclination: state the images one by one in the file instead.")
        elif missing:
            lines.append("Beams without a sourced incidence or pixel spacing: " + ", ".join(missing))
        self.sources.setText("\n".join(lines))

    def picked_data(self) -> dict:
        """The images scenario's JSON object the pickers describe.

        Raises
        ------
        PlanError
            The latitude or the requirement is not a number.
        """
        def number(widget: QLineEdit, field: str) -> float | None:
            text = widget.text().strip().replace(",", "")
            if not text:
                return None
            try:
                return float(text.rstrip("m°").strip())
            except ValueError:
                raise PlanError(field, widget.text(), "must be a number") from None

        required = number(self.required, "required_sigma_z_m")
        if required is None:
            raise PlanError("required_sigma_z_m", "", "is needed")
        return preset_scenario_data(self.name.text().strip() or "Satellite stereo", self.sensor.currentText(),
                                    [b.currentText() for b, _d, _s in self.image_rows],
                                    [d.currentText() for _b, d, _s in self.image_rows],
                                    [s.currentText() for _b, _d, s in self.image_rows],
                                    required, number(self.latitude, "latitude_deg"))

    # Edits --------------------------------------------------------------------------------------------

    def selected_index(self) -> int | None:
        rows = self.list.selectionModel().selectedRows()
        return rows[0].row() if rows else None

    def add_scenario(self) -> bool:
        """A new images scenario of the pickers, after the file's other scenarios."""
        project = self.document.project
        return self._submit(None, len(project.scenarios) + len(project.images), "Add images scenario")

    def apply_to_selected(self) -> bool:
        index = self.selected_index()
        if index is None:
            self.status("Select an images scenario to change")
            return False
        return self._submit(index, 0, "Edit images scenario")

    def remove_selected(self) -> bool:
        index = self.selected_index()
        if index is None:
            return False
        images = list(self.document.project.images)
        removed = images.pop(index)
        refused = self.editor.submit(cmd.SetImages(tuple(self.document.project.images), tuple(images),
                                                   f"Remove images scenario {removed.name}"))
        return refused is None

    def _submit(self, index: int | None, place: int, label: str) -> bool:
        project = self.document.project
        try:
            data = self.picked_data()
            if index is not None:  # the pickers change their own fields; the file's others stay
                entry = project.images[index]
                if self.sensor.findText(str(entry.data.get("sensor", ""))) < 0:
                    self.status(f"“{entry.name}” states its images one by one, which the pickers cannot show: Apply "
                                "would replace them with presets. Add a scenario from the pickers instead, or "
                                "edit its images in the project file")
                    return False
                data = applied_to(entry.data, data)
                latitude = block_latitude_deg(project.block)
                if images_entry(entry.place, data, latitude).scenario == entry.scenario:  # as the file says it
                    self.status("Nothing to apply: the pickers show the selected scenario as it is")
                    return False
            new = with_entry(project.images, index, data, place, block_latitude_deg(project.block))
        except PlanError as error:
            refused = cmd.RefusedEdit.of(error)
            self.editor.refused.emit(self.editor.describe(refused))
            return False
        refused = self.editor.submit(cmd.SetImages(tuple(project.images), new, label))
        if refused is None:
            self.list.selectRow(len(new) - 1 if index is None else index)
        return refused is None

    # Showing --------------------------------------------------------------------------------------------

    @property
    def map(self) -> pg.PlotWidget:
        """The footprints' map, built on first use."""
        if self._map is None:
            self._map = pg.PlotWidget()
            paper_plot(self._map, "The selected scenario's footprints over the block (km from its centre, north up)")
            self._map.setAspectLocked(True)
            self._map.setMinimumHeight(240)
            self._layout.addWidget(self._map, 2)
            self._map.show()  # a child added to a shown widget is hidden until shown
        return self._map

    def catch_up(self) -> None:
        """Refresh the list if the project changed while the tab was hidden (the window calls it when the tab
        becomes the current one)."""
        if self._stale and self.shown():
            self.refresh()

    def refresh(self) -> None:
        """The list of the project's images scenarios and their figures; while the tab is hidden only marked
        stale (`images_figures` costs ~10 ms of the UI thread on every change of the project)."""
        if not self.shown():
            self._stale = True
            return
        self._stale = False
        self.refreshes += 1
        project = self.document.project
        try:
            figures = images_figures(project)
        except (PlanError, ValueError) as error:  # a block far beyond a sensor's horizon
            self.status(f"Images scenarios: {error}")
            figures = []
        selected = self.selected_index()
        self.list.setRowCount(len(figures))
        for row, figure in enumerate(figures):
            point, block = figure.point, figure.block
            total = figure.imagery_total
            cells = (str(figure.place + 1), figure.name, str(len(point["images"])), _metres(point["point_sigma_z_m"]),
                     _metres(block["mean_sigma_z_m"]), _metres(point["required_sigma_z_m"]),
                     "yes" if point["meets_requirement"] else "no",
                     "—" if total is None else f"{total:,.2f} {project.bid.currency}")
            why = no_sigma_words(point)
            for column, text in enumerate(cells):
                item = QTableWidgetItem(text)
                if why:  # "—" and "no" say what, this says why
                    item.setToolTip(why)
                self.list.setItem(row, column, item)
        if selected is not None and selected < len(figures):
            self.list.selectRow(selected)
        else:
            self.draw_footprints(None)
        self.apply_button.setEnabled(bool(figures))
        self.remove_button.setEnabled(bool(figures))

    def draw_footprints(self, index: int | None) -> int:
        """The block's outline and the footprints of images scenario ``index`` (None: the outline only);
        the number of footprints drawn."""
        self.map.clear()
        project = self.document.project
        outline = block_outline_en(project) / 1000.0
        self.map.plot(outline[:, 0], outline[:, 1], pen=pg.mkPen("#333333", width=2))
        if index is None or index >= len(project.images):
            return 0
        try:
            rings = footprints_en(project, project.images[index], self.catalogue)
        except PlanError:
            return 0
        for number, (_label, ring) in enumerate(rings):
            colour = FOOTPRINT_COLOURS[number % len(FOOTPRINT_COLOURS)]
            self.map.plot(ring[:, 0] / 1000.0, ring[:, 1] / 1000.0, pen=pg.mkPen(colour, width=1.5))
        return len(rings)

    def _show_selected(self) -> None:
        """The selected scenario's sensor, beams, passes and sides in the pickers (a preset scenario's), its
        footprints on the map."""
        index = self.selected_index()
        self.draw_footprints(index)
        if index is None:
            return
        data = self.document.project.images[index].data
        self.name.setText(str(data.get("name", "")))
        self.required.setText(f"{data.get('required_sigma_z_m', '')}")
        self.latitude.setText("" if data.get("latitude_deg") is None else f"{data['latitude_deg']}")
        if "sensor" not in data or self.sensor.findText(str(data["sensor"])) < 0:
            return
        self.sensor.setCurrentText(str(data["sensor"]))
        beams = data.get("beams") or []
        self.set_image_count(len(beams))
        sensor = self.catalogue.sensor(str(data["sensor"]))
        sides = data.get("look_sides") or [sensor.look_sides[0]] * len(beams)
        for (beam, direction, side), b, d, s in zip(self.image_rows, beams, data.get("passes") or [], sides):
            beam.setCurrentText(b)
            direction.setCurrentText(d)
            side.setCurrentText(s)
