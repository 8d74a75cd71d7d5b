"""File ▸ Import Area of Interest, Set Terrain (DEM) and Export Flight Lines (the located block, SPEC §11-12)."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import TYPE_CHECKING, Callable

from PySide6.QtGui import QAction
from PySide6.QtWidgets import (
    QDialog,
    QDialogButtonBox,
    QFileDialog,
    QFormLayout,
    QInputDialog,
    QLabel,
    QLineEdit,
    QPlainTextEdit,
    QVBoxLayout,
    QWidget,
)

from ..core.plan_error import PlanError
from ..geo.aoi import aoi_features, parse_coordinates, read_aoi
from ..geo.located import LocatedBlock, make_block
from ..project import commands as cmd
from ..project.flight_lines import write_flight_lines
from ..project.terrain import check_dem_covers, shared_dem, terrain_path, with_dem
from ..terrain.dem import Dem
from ..terrain.source import cell_probe

if TYPE_CHECKING:
    from .main_window import MainWindow

AOI_FILTER = ("Area of interest (*.gpkg *.shp *.zip *.geojson *.json *.topojson *.fgb *.kml *.kmz *.gml);;"
              "All files (*)")
DEM_FILTER = ("DEM (*.tif *.tiff *.asc *.hgt *.dt0 *.dt1 *.dt2 *.img *.vrt *.bil *.flt *.dem);;All files (*)")
LINE_FILTERS = {
    ".kml": "KML (*.kml)", ".kmz": "KMZ (*.kmz)", ".geojson": "GeoJSON (*.geojson)",
    ".shp": "Shapefile (*.shp)", ".gpkg": "GeoPackage (*.gpkg)", ".fgb": "FlatGeobuf (*.fgb)",
    ".csv": "CSV (*.csv)", ".gpx": "GPX (*.gpx)",
}


class BlockActions:
    """The two actions, with their dialogs injectable for tests (``ask_path``, ``ask_part``)."""

    def __init__(self, window: "MainWindow") -> None:
        self.window = window
        self.import_action = QAction("Import &Area of Interest…", window)
        self.import_action.setStatusTip("Locate the block: a polygon from a GeoPackage, Shapefile, GeoJSON, KML, "
                                        "FlatGeobuf, GML…")
        self.import_action.triggered.connect(lambda: self.import_aoi())
        self.export_action = QAction("Export &Flight Lines…", window)
        self.export_action.setStatusTip("Write the selected scenario's lines over the located block "
                                        "(KML, KMZ, GeoJSON, Shapefile, GeoPackage, FlatGeobuf, CSV, GPX)")
        self.export_action.triggered.connect(lambda: self.export_lines())
        self.edit_action = QAction("&Edit Area of Interest…", window)
        self.edit_action.setStatusTip("Type or paste the polygon's coordinates; set the lines' heading and the CRS")
        self.edit_action.triggered.connect(lambda: self.edit_block())
        self.remove_action = QAction("&Remove Area of Interest", window)
        self.remove_action.setStatusTip("Back to the unlocated block of the bid inputs' length and width")
        self.remove_action.triggered.connect(lambda: self.remove_block())
        self.terrain_action = QAction("Set &Terrain (DEM)…", window)
        self.terrain_action.setStatusTip("The located block's DEM (any raster GDAL reads: GeoTIFF, SRTM .hgt, DTED, "
                                         "ESRI ASCII grid, VRT…): σz over the real terrain, with shadow and layover")
        self.terrain_action.triggered.connect(lambda: self.set_terrain())
        self.remove_terrain_action = QAction("Re&move Terrain", window)
        self.remove_terrain_action.setStatusTip("The block no longer names a DEM: σz over the flat block")
        self.remove_terrain_action.triggered.connect(lambda: self.remove_terrain())
        self.ask_dem: Callable[[], str] = self._ask_dem
        self.ask_open: Callable[[], str] = self._ask_open
        self.ask_save: Callable[[str], str] = self._ask_save
        self.ask_part: Callable[[int], int | None] = self._ask_part

    def import_aoi(self, path: str | None = None) -> bool:
        window = self.window
        path = path or self.ask_open()
        if not path:
            return False
        try:
            # Several features: the user picks one (by number; the refusal lists their names); a feature of
            # several polygons: one of them.
            features = aoi_features(path)
            part = self.ask_part(len(features)) if len(features) > 1 else 1
            if part is None:
                return False
            polygons = len(features[part - 1].polygons) if 1 <= part <= len(features) else 1
            polygon = self.ask_part(polygons) if polygons > 1 else None
            if polygons > 1 and polygon is None:
                return False
            outer, holes = read_aoi(path, part, polygon=polygon)
            block = make_block(outer, holes=holes)
        except PlanError as error:
            name = Path(path).name
            message = error.message if name in error.message else f"{name}: {error.message}"
            window.dialogs.error("Cannot import the area of interest", message)
            return False
        command, dropped = self.moved_to(block)
        refused = window.editor.submit(command)
        if refused is not None:
            return False
        frame = block.frame
        window.show_status(f"Block located: {frame.area_km2:,.1f} km² in {block.crs}, lines at "
                           f"{block.heading_deg:.1f}° ({Path(path).name})" + dropped)
        return True

    def moved_to(self, block: LocatedBlock) -> tuple[cmd.SetBlock, str]:
        """The command that puts the block at ``block`` (keeping its DEM, `commands.locate_block`), and the
        words to add when the DEM does not cover the new area: the block then no longer names it, or every
        cell of its Terrain column and map would be refused."""
        window = self.window
        project = window.document.project
        command = cmd.locate_block(project, block)
        path = terrain_path(dataclasses.replace(project, block=command.new), window.files.path)
        if path is None:
            return command, ""
        try:
            dem = shared_dem(path)
        except PlanError:  # a DEM that cannot be read now (moved, renamed) is said where it is used
            return command, ""
        try:
            check_dem_covers(dem, command.new)
        except PlanError:
            kept = {key: value for key, value in command.new.extra.items() if key != "terrain"}
            command = dataclasses.replace(command, new=dataclasses.replace(command.new, extra=kept))
            return command, (f"; {path.name} does not cover the new area, so the block no longer names a DEM "
                             "(Set Terrain names one under it; Undo brings back both)")
        return command, ""

    def edit_block(self, dialog: "BlockDialog | None" = None) -> bool:
        """Type, paste or change the polygon, the heading and the CRS (one undo step)."""
        window = self.window
        dialog = dialog or BlockDialog(window, window.document.project.block)
        while dialog.exec_or_answer():
            try:
                block = dialog.block()
            except PlanError as error:
                dialog.show_problem(error.message)
                continue
            if block == window.document.project.block:
                return False  # OK on an unchanged area: no edit, no undo step
            command, dropped = self.moved_to(block)
            if window.editor.submit(command) is not None:
                return False
            frame = window.document.project.block.frame
            window.show_status(f"Block located: {frame.length_m / 1000:,.1f} × {frame.width_m / 1000:,.1f} km "
                               f"({frame.area_km2:,.1f} km²) in {block.crs}, lines at {block.heading_deg:.1f}°"
                               + dropped)
            return True
        return False

    def set_terrain(self, path: str | None = None) -> bool:
        """Name a DEM for the located block (one undo step), read first so that a bad file is refused now."""
        window = self.window
        project = window.document.project
        if project.block is None:
            window.dialogs.error("No located block", "Import an area of interest first (File ▸ Import Area of "
                                                     "Interest): a DEM needs the block on the Earth.")
            return False
        path = path or self.ask_dem()
        if not path:
            return False
        try:
            dem = shared_dem(path)  # read once here to check it; the window evaluates in its child process
            check_dem_covers(dem, project.block)
            saved = None if window.files.is_example else window.files.path
            block = with_dem(project, path, saved)
        except PlanError as error:
            window.dialogs.error("Cannot use the DEM", error.message)
            return False
        command = cmd.SetBlock(project.block, block, project.bid, project.bid, label="Set the terrain (DEM)")
        if window.editor.submit(command) is not None:
            return False
        if isinstance(dem, Dem):
            rows, cols = dem.shape
            size = f"{cols:,} × {rows:,} cells"
        else:  # more than the planner holds at once: read under the block, by windows when that is too
            probe = cell_probe(dem, project.block)
            rows, cols = probe.whole_shape or probe.shape
            size = f"{cols:,} × {rows:,} cells, read by windows"
        window.show_status(f"Terrain: {Path(path).name}, {size}; σz over it on the Terrain tab")
        return True

    def remove_terrain(self) -> bool:
        """The block without its DEM (one undo step); False when it names none."""
        window = self.window
        project = window.document.project
        if project.block is None or "terrain" not in project.block.extra:
            window.show_status("The block names no DEM")
            return False
        kept = {key: value for key, value in project.block.extra.items() if key != "terrain"}
        block = dataclasses.replace(project.block, extra=kept)
        if window.editor.submit(cmd.SetBlock(project.block, block, project.bid, project.bid,
                                             label="Remove the terrain (DEM)")) is not None:
            return False
        window.show_status("Terrain removed: σz over the flat block (Undo brings it back)")
        return True

    def remove_block(self) -> bool:
        window = self.window
        if window.document.project.block is None:
            return False
        refused = window.editor.submit(cmd.locate_block(window.document.project, None))
        if refused is None:
            window.show_status("The block is no longer located: the bid uses its length and width")
        return refused is None

    def export_lines(self, path: str | None = None) -> bool:
        window = self.window
        project = window.document.project
        row = window.current_row()
        if project.block is None:
            window.dialogs.error("No located block", "Import an area of interest first (File ▸ Import Area of "
                                                     "Interest): flight lines need coordinates.")
            return False
        if row is None:
            window.dialogs.error("No scenario selected", "Select the scenario whose lines to export.")
            return False
        if path is None:
            folder = window.files.path.parent if window.files.path and not window.files.is_example else Path.home()
            stem = window.files.path.stem if window.files.path and not window.files.is_example else "lines"
            path = self.ask_save(str(folder / f"{stem}-scenario-{row + 1}-lines.kml"))
            if not path:
                return False
        try:
            # With a DEM the low-confidence areas are over it: the terrain map's result when it shows this row.
            shown = window.terrain_map.result_for(project, window.files.path, row)
            plan, written = write_flight_lines(project, row, Path(path), window.files.path, shown)
        except PlanError as error:
            window.dialogs.error("Cannot export the flight lines", f"{path}\n\n{error.rule}")
            return False
        window.show_status(f"Wrote {plan.line_count} lines ({plan.line_km:,.0f} line-km) to "
                           + ", ".join(p.name for p in written))
        return True

    def _ask_dem(self) -> str:
        path, _ = QFileDialog.getOpenFileName(self.window, "Set the terrain (DEM)", str(Path.home()), DEM_FILTER)
        return path

    def _ask_open(self) -> str:
        path, _ = QFileDialog.getOpenFileName(self.window, "Import area of interest", str(Path.home()), AOI_FILTER)
        return path

    def _ask_save(self, suggested: str) -> str:
        path, chosen = QFileDialog.getSaveFileName(self.window, "Export flight lines", suggested,
                                                   ";;".join(LINE_FILTERS.values()))
        if path and Path(path).suffix.lower() not in LINE_FILTERS:
            extension = next((e for e, f in LINE_FILTERS.items() if f == chosen), ".kml")
            path += extension
        return path

    def _ask_part(self, count: int) -> int | None:
        value, ok = QInputDialog.getInt(self.window, "Import area of interest",
                                        f"The file holds {count} features (or the feature {count} polygons). Which one is the block?", 1, 1, count)
        return value if ok else None


def _coordinates_text(polygon) -> str:
    return "\n".join(f"{lon:.8g}, {lat:.8g}" for lon, lat in polygon)


class BlockDialog(QDialog):
    """The area of interest as text: one ``longitude, latitude`` a line (or WKT), the heading, the CRS."""

    def __init__(self, parent: QWidget, block=None) -> None:
        super().__init__(parent)
        self.setWindowTitle("Area of interest")
        self.coordinates = QPlainTextEdit()
        self.coordinates.setPlaceholderText("-122.61, 47.02\n-122.10, 47.02\n-122.10, 47.35\n-122.61, 47.35")
        self.heading = QLineEdit()
        self.heading.setPlaceholderText("the polygon's long axis")
        self.crs = QLineEdit()
        self.crs.setPlaceholderText("the UTM zone of the centroid")
        self.original = block
        if block is not None:
            self.coordinates.setPlainText(_coordinates_text(block.polygon))
            self.heading.setText(f"{block.heading_deg:g}")
            self.crs.setText(block.crs)
        self._shown = (self.coordinates.toPlainText(), self.heading.text(), self.crs.text())
        self.problem = QLabel("")
        self.problem.setStyleSheet("color: #D62728")
        self.problem.setWordWrap(True)
        form = QFormLayout()
        form.addRow("Heading (° from grid north)", self.heading)
        form.addRow("Planning CRS", self.crs)
        buttons = QDialogButtonBox(QDialogButtonBox.StandardButton.Ok | QDialogButtonBox.StandardButton.Cancel)
        buttons.accepted.connect(self.accept)
        buttons.rejected.connect(self.reject)
        layout = QVBoxLayout(self)
        layout.addWidget(QLabel("Polygon, WGS 84: one longitude, latitude a line (or a WKT POLYGON):"))
        layout.addWidget(self.coordinates)
        layout.addLayout(form)
        layout.addWidget(self.problem)
        layout.addWidget(buttons)
        self.answers: list[bool] | None = None
        """Scripted answers for tests (True: OK); None: ask the person."""

    def exec_or_answer(self) -> bool:
        if self.answers is not None:
            return self.answers.pop(0) if self.answers else False
        return self.exec() == QDialog.DialogCode.Accepted

    def block(self):
        """The block as typed.  Coordinates left as shown keep the block's own polygon and holes; a heading or
        CRS left as shown follows new coordinates (the new polygon's long axis and UTM zone, not the old
        block's, which distort a block elsewhere)."""
        coordinates, heading_text, crs_text = self.coordinates.toPlainText(), self.heading.text(), self.crs.text()
        moved = self.original is None or coordinates != self._shown[0]
        if heading_text == self._shown[1]:
            heading_text = ""  # as shown: the old block's own heading (not its rounded text), or the new default
        if crs_text == self._shown[2]:
            crs_text = ""
        heading_text = heading_text.strip()
        heading = None
        if heading_text:
            try:
                heading = float(heading_text.replace("°", "").replace(",", "."))
            except ValueError:
                raise PlanError("heading_deg", heading_text, "must be a bearing in degrees, such as 30") from None
        crs = crs_text.strip() or None
        if not moved:
            original = self.original
            return make_block(original.polygon, original.heading_deg if heading is None else heading,
                              crs or original.crs, original.holes, original.extra)
        return make_block(parse_coordinates(coordinates), heading, crs)

    def show_problem(self, text: str) -> None:
        self.problem.setText(text)
