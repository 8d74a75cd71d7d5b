"""Start the desktop app (``planner-gui [PROJECT]``), or render it to a PNG and exit."""

from __future__ import annotations

import os
import sys
import tempfile
import traceback
from pathlib import Path
from types import TracebackType

from PySide6.QtCore import QCoreApplication, QElapsedTimer, QEventLoop, QSettings, QTimer
from PySide6.QtWidgets import QApplication, QMessageBox

from ..project.terrain import terrain_path
from ..project.terrain_process import close_lanes
from .collector import IdleCollector
from .files import Dialogs
from .main_window import APPLICATION, ORGANISATION, MainWindow

SCREENSHOT_SIZE = (1600, 1000)
SCREENSHOT_WAIT_MS = 8000


def application() -> QApplication:
    """The running QApplication, or a new one (never a second)."""
    existing = QApplication.instance()
    if existing is not None:
        assert isinstance(existing, QApplication)
        return existing
    QCoreApplication.setOrganizationName(ORGANISATION)
    QCoreApplication.setApplicationName(APPLICATION)
    app = QApplication(sys.argv[:1])
    app.setApplicationDisplayName("Stereo Radar Flight Planner")
    return app


class ExceptionHook:
    """Show each unexpected traceback once (PySide6 swallows some, so actions catch too)."""

    def __init__(self) -> None:
        self.seen: set[str] = set()
        self.previous = sys.excepthook

    def __call__(self, kind: type[BaseException], error: BaseException, trace: TracebackType | None) -> None:
        text = "".join(traceback.format_exception(kind, error, trace))
        self.previous(kind, error, trace)
        if text in self.seen or QApplication.instance() is None:
            return
        self.seen.add(text)
        box = QMessageBox(QMessageBox.Icon.Critical, "Unexpected error",
                          f"Something went wrong: {kind.__name__}: {error}\n\n"
                          "Your work is autosaved; saving now is a good idea.")
        box.setDetailedText(text)
        box.exec()


def run_app(project_path: str | Path | None, screenshot: str | Path | None = None) -> int:
    """Open the main window on ``project_path`` (the example when None) and run.

    With ``screenshot``, the window is rendered offscreen once its views have
    drawn, saved as a PNG at ``SCREENSHOT_SIZE`` and the program exits (0 on
    success).  Recovery of an autosave is not offered then, no dialog is ever
    shown (a file that cannot be opened is one line on stderr and exit 1), and
    with no ``QT_QPA_PLATFORM`` set the offscreen platform is used, so it runs
    with no display.
    """
    if screenshot is not None and not os.environ.get("QT_QPA_PLATFORM") and QApplication.instance() is None:
        os.environ["QT_QPA_PLATFORM"] = "offscreen"
    app = application()
    if screenshot is not None:
        return _screenshot(app, project_path, Path(screenshot))
    hook = ExceptionHook()
    sys.excepthook = hook
    collector = IdleCollector(app)
    try:
        window = MainWindow(project_path)
        window.show()
        return app.exec()
    finally:
        sys.excepthook = hook.previous
        collector.close()
        close_lanes()


class NoDialogs(Dialogs):
    """Answers for a run nobody watches: never a modal dialog; errors are collected."""

    def __init__(self) -> None:
        super().__init__(None)  # type: ignore[arg-type]
        self.errors: list[str] = []

    def ask_save_changes(self, name: str) -> str:
        return self.DISCARD

    def open_path(self, folder: str) -> str | None:
        return None

    def save_path(self, suggested: str) -> str | None:
        return None

    def error(self, title: str, text: str) -> None:
        self.errors.append(f"{title}: " + " ".join(line.strip() for line in text.splitlines() if line.strip()))

    def ask_recover(self, saved_at: str, original: str | None) -> bool:
        return False


def _screenshot(app: QApplication, project_path: str | Path | None, path: Path) -> int:
    # A fresh layout and no autosave: the picture must not depend on the user's last session.
    with tempfile.TemporaryDirectory() as scratch:
        settings = QSettings(str(Path(scratch) / "screenshot.ini"), QSettings.Format.IniFormat)
        dialogs = NoDialogs()
        window = MainWindow(project_path, settings=settings, dialogs=dialogs, autosave_dir=Path(scratch),
                            recover=False)
        if dialogs.errors:
            window.files.autosave_timer.stop()
            window.views_panel.shutdown()
            window.deleteLater()
            app.processEvents()
            print(f"planner-gui: {dialogs.errors[0]}", file=sys.stderr)
            return 1
        window.resize(*SCREENSHOT_SIZE)
        window.show()
        _wait_for_views(app, window)
        image = window.grab()
        terrain = window.terrain_map.status.text() if window.terrain_map.data is not None else ""
        saved = image.save(str(path), "PNG")
        window.files.autosave_timer.stop()
        window.views_panel.shutdown()
        window.document.terrain.clear_queue()  # nothing more for the child, which goes next
        window.terrain_map.shutdown()
        window.hide()
        window.deleteLater()
        app.processEvents()
        close_lanes()
    if not saved:
        print(f"planner-gui: cannot write the screenshot {path}", file=sys.stderr)
        return 1
    print(f"wrote {path} ({image.width()}×{image.height()})" + (f"; terrain: {terrain}" if terrain else ""))
    return 0


def _wait_for_views(app: QApplication, window: MainWindow) -> None:
    panel = window.views_panel
    drawn = {"done": panel is None}
    if panel is not None:
        panel.rendered.connect(lambda: drawn.update(done=panel.data is not None))
    clock = QElapsedTimer()
    clock.start()
    while not drawn["done"] and clock.elapsed() < SCREENSHOT_WAIT_MS:
        app.processEvents(QEventLoop.ProcessEventsFlag.AllEvents, 50)
    # A terrain project opens on its map: the picture shows it drawn (evaluated in the child process).
    over_terrain = terrain_path(window.document.project, window.files.path) is not None
    while (over_terrain and window.terrain_map.data is None and clock.elapsed() < 4 * SCREENSHOT_WAIT_MS
           and (window.terrain_map.computing or clock.elapsed() < SCREENSHOT_WAIT_MS)):
        app.processEvents(QEventLoop.ProcessEventsFlag.AllEvents, 50)
    # Let the last paint and layout settle.
    settle = QEventLoop()
    QTimer.singleShot(200, settle.quit)
    settle.exec()
