"""File ▸ Import Area of Interest and File ▸ Export Flight Lines (the located block, SPEC §11)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Callable

from PySide6.QtGui import QAction
from PySide6.QtWidgets import QFileDialog, QInputDialog

from ..core.plan_error import PlanError
from ..geo.aoi import read_aoi
from ..geo.located import make_block
from ..project import commands as cmd
from ..project.flight_lines import write_flight_lines

if TYPE_CHECKING:
    from .main_window import MainWindow

AOI_FILTER = "Area of interest (*.kml *.kmz *.geojson *.json *.shp);;All files (*)"
LINE_FILTERS = {
    ".kml": "KML (*.kml)", ".kmz": "KMZ (*.kmz)", ".geojson": "GeoJSON (*.geojson)",
    ".shp": "Shapefile (*.shp)", ".csv": "CSV (*.csv)", ".gpx": "GPX (*.gpx)",
}


class BlockActions:
    """The two actions, with their dialogs injectable for tests (``ask_path``, ``ask_part``)."""

    def __init__(self, window: "MainWindow") -> None:
        self.window = window
        self.import_action = QAction("Import &Area of Interest…", window)
        self.import_action.setStatusTip("Locate the block: a polygon from KML, KMZ, GeoJSON or a Shapefile")
        self.import_action.triggered.connect(lambda: self.import_aoi())
        self.export_action = QAction("Export &Flight Lines…", window)
        self.export_action.setStatusTip("Write the selected scenario's lines over the located block "
                                        "(KML, KMZ, GeoJSON, Shapefile, CSV, GPX)")
        self.export_action.triggered.connect(lambda: self.export_lines())
        self.ask_open: Callable[[], str] = self._ask_open
        self.ask_save: Callable[[str], str] = self._ask_save
        self.ask_part: Callable[[int], int | None] = self._ask_part

    def import_aoi(self, path: str | None = None) -> bool:
        window = self.window
        path = path or self.ask_open()
        if not path:
            return False
        try:
            try:
                outer, holes = read_aoi(path)
            except PlanError as error:
                if "polygons: say which one" not in error.rule:
                    raise
                count = int(error.rule.split("holds ")[1].split()[0])
                part = self.ask_part(count)
                if part is None:
                    return False
                outer, holes = read_aoi(path, part)
            block = make_block(outer, holes=holes)
        except PlanError as error:
            window.dialogs.error("Cannot import the area of interest", error.message)
            return False
        refused = window.editor.submit(cmd.locate_block(window.document.project, block))
        if refused is not None:
            return False
        frame = block.frame
        window.show_status(f"Block located: {frame.area_km2:,.1f} km² in {block.crs}, lines at "
                           f"{block.heading_deg:.1f}° ({Path(path).name})")
        return True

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
            plan, written = write_flight_lines(project, row, Path(path))
        except PlanError as error:
            window.dialogs.error("Cannot export the flight lines", f"{path}\n\n{error.rule}")
            return False
        window.show_status(f"Wrote {plan.line_count} lines ({plan.line_km:,.0f} line-km) to "
                           + ", ".join(p.name for p in written))
        return True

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
                                        f"The file holds {count} polygons. Which one is the block?", 1, 1, count)
        return value if ok else None
