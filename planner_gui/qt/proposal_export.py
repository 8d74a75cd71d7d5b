"""File ▸ Export Bid as PDF: the proposal (`planner_gui.export.pdf`) written off the UI thread, behind a progress
box with Cancel (`export_progress.ExportJob`)."""

from __future__ import annotations

import copy
from pathlib import Path
from typing import TYPE_CHECKING, Callable

from PySide6.QtCore import QObject
from PySide6.QtWidgets import QFileDialog

from ..core.evaluation import DEFAULT_RESOLUTION
from ..project.terrain import project_dem
from .export_progress import CANCELLED, ExportJob, step_words

if TYPE_CHECKING:
    from .main_window import MainWindow


def proposal_step_words(done: int, total: int, scenarios: int) -> str:
    """The progress box's line: `export_proposal` evaluates every scenario, then, with a DEM (``total`` is
    then 2 × scenarios + 1), every scenario over it, then lays the pages out and saves them."""
    if scenarios <= done < total - 1:
        return f"Writing the proposal… scenario {done - scenarios + 1} of {scenarios} over the DEM"
    return step_words(done, total, scenarios, "proposal")


class ProposalExporter(QObject):
    """Writes the window's project as a PDF proposal offering what the command line offers: the bid's offered
    option (Scenario ▸ Offer to the Client), else the cheapest that meets the requirement."""

    def __init__(self, window: "MainWindow") -> None:
        super().__init__(window)
        self.window = window
        self.job: ExportJob | None = None
        self._path = ""
        self._offer = ("", "")  # (what was offered, a warning), set by the worker before it reports

    @property
    def running(self) -> bool:
        return self.job is not None and self.job.running

    def export(self, path: str | None = None) -> bool:
        """Ask for a file (unless ``path``), then write the proposal in a worker; False if nothing started."""
        window = self.window
        try:
            from ..export.pdf import export_proposal
        except (ImportError, SyntaxError) as error:  # a build without reportlab, or a broken install
            window.dialogs.error("PDF export is not available",
                                 f"This build of the planner cannot write PDF files ({error}).")
            return False
        if self.running:
            window.show_status("A PDF export is already running")
            return False
        project = copy.deepcopy(window.document.project)  # the worker reads a snapshot
        if not project.scenarios and not project.images:  # images scenarios alone make their own proposal
            window.dialogs.error("Cannot export the bid", "Add a scenario first: a proposal offers one.")
            return False
        if path is None:
            files = window.files
            suggested = str(files.path.with_suffix(".pdf") if files.path and not files.is_example
                            else Path.home() / "bid.pdf")
            path, _ = QFileDialog.getSaveFileName(window, "Export bid as PDF", suggested, "PDF proposal (*.pdf)")
            if not path:
                return False
        if not path.lower().endswith(".pdf"):
            path += ".pdf"
        self._path = path
        project_file = window.files.path  # its DEM, read in the worker
        self._offer = ("", "")
        window.show_status("Writing the PDF proposal…")
        scenarios = len(project.scenarios)

        def work(report: Callable[[int, int], None], cancelled: Callable[[], bool]) -> None:
            offered = export_proposal(project, path, resolution=DEFAULT_RESOLUTION, progress=report,
                                      dem=project_dem(project, project_file), cancelled=cancelled,
                                      project_file=project_file)
            self._offer = window.offer_note(project, offered)

        self.job = ExportJob(window, "Export bid as PDF",
                             lambda done, total: proposal_step_words(done, total, scenarios),
                             work, "pdf-export")
        self.job.finished.connect(self._finished)
        self.job.start()
        return True

    def wait(self, msecs: int = -1) -> bool:
        """Block until the worker is done (closing, tests); False if it still runs after ``msecs``."""
        from .worker import join_all

        return join_all([None if self.job is None else self.job.thread], msecs)

    def _finished(self, reason: str) -> None:
        if reason == CANCELLED:
            self.window.show_status(f"PDF export cancelled: {self._path} was not written")
        elif reason:
            self.window.dialogs.error("Cannot export the bid", f"{self._path}\n\n{reason}")
            self.window.show_status("PDF export failed")
        else:
            note, warning = self._offer
            self.window.show_status(f"Exported the proposal to {self._path}" + (f", {note}" if note else ""))
            if warning:
                self.window.dialogs.warning("The offered option misses the requirement", warning)
