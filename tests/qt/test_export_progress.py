"""File ▸ Export Bid to Excel / as PDF behind a progress box with Cancel (issue 24, item 8): the box counts
the export's steps before the end, Cancel at any step (a scenario, the save) leaves no file, and the next
export then runs to the end."""

from __future__ import annotations

from pathlib import Path

import pytest

pytest.importorskip("PySide6")
pytest.importorskip("pytestqt")

from planner_gui.qt.export_progress import CANCELLED, step_words  # noqa: E402
from planner_gui.qt.proposal_export import proposal_step_words  # noqa: E402

pytestmark = pytest.mark.qt

EXPORT_TIMEOUT_MS = 120_000


def press_cancel_at(job, step):
    """Press the box's Cancel button (as a person does) when the export reports ``step`` (a callable of
    ``(done, total)``)."""
    from PySide6.QtWidgets import QPushButton

    button = job.box.findChild(QPushButton)
    assert button is not None and button.text() == "Cancel"
    pressed = []

    def maybe(done, total):
        if not pressed and step(done, total):
            pressed.append((done, total))
            button.click()

    job.progressed.connect(maybe)
    return pressed


def only_files(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.is_file())


@pytest.mark.parametrize("at", ["first scenario", "save"])
def test_cancelling_the_excel_export_writes_no_file(window, qtbot, tmp_path: Path, at: str) -> None:
    out = tmp_path / "out"
    out.mkdir()
    target = out / "bid.xlsx"
    assert window.export_bid(str(target))
    job = window.export_job
    # 1 ≤ done: a scenario written; done == total - 1: the workbook being saved (its temporary complete).
    step = (lambda done, total: done == 1) if at == "first scenario" else (lambda done, total: done == total - 1)
    pressed = press_cancel_at(job, step)
    with qtbot.waitSignal(job.finished, timeout=EXPORT_TIMEOUT_MS) as finished:
        pass
    assert pressed and finished.args == [CANCELLED]
    qtbot.waitUntil(lambda: not job.running, timeout=10_000)  # the thread ends just after it reports
    assert "Export cancelled" in window.statusBar().currentMessage()
    assert only_files(out) == []  # neither the workbook nor its temporary
    # The box said how far it was before the end: some step between the first and the last.
    total = job.steps[-1][1]
    assert any(0 < done < total for done, _ in job.steps)
    assert total == len(window.document.project.scenarios) + 2
    # And the next export goes to the end.
    assert window.export_bid(str(target))
    qtbot.waitUntil(lambda: not window.export_job.running, timeout=EXPORT_TIMEOUT_MS)
    qtbot.waitUntil(lambda: "Exported the bid" in window.statusBar().currentMessage(), timeout=10_000)
    assert only_files(out) == ["bid.xlsx"]


def test_the_excel_box_counts_every_scenario_then_the_sheets_then_the_save(window, qtbot, tmp_path: Path) -> None:
    target = tmp_path / "bid.xlsx"
    assert window.export_bid(str(target))
    job = window.export_job
    with qtbot.waitSignal(job.finished, timeout=EXPORT_TIMEOUT_MS) as finished:
        pass
    assert finished.args == [""]
    n = len(window.document.project.scenarios)
    assert job.steps == [(done, n + 2) for done in range(n + 3)]
    labels = job.labels
    assert labels[1] == f"Writing the bid workbook… scenario 2 of {n}"
    assert labels[-3] == "Writing the bid workbook… the summary and the comparison"
    assert labels[-2] == labels[-1] == "Saving the bid workbook…"
    assert target.exists()


def test_step_words_name_each_step() -> None:
    assert step_words(0, 5, 3, "bid workbook") == "Writing the bid workbook… scenario 1 of 3"
    assert step_words(3, 5, 3, "bid workbook") == "Writing the bid workbook… the summary and the comparison"
    assert step_words(4, 5, 3, "bid workbook") == "Saving the bid workbook…"
    # The proposal over a DEM: 3 scenarios, then 3 over the DEM, then the pages (total 7).
    assert proposal_step_words(2, 7, 3) == "Writing the proposal… scenario 3 of 3"
    assert proposal_step_words(4, 7, 3) == "Writing the proposal… scenario 2 of 3 over the DEM"
    assert proposal_step_words(6, 7, 3) == "Saving the proposal…"
    assert proposal_step_words(3, 4, 3) == "Saving the proposal…"  # no DEM: no pass over it


@pytest.mark.parametrize("at", ["first scenario", "over the DEM"])
def test_cancelling_the_pdf_export_writes_no_file(make_window, qtbot, terrain_project, tmp_path: Path,
                                                  at: str) -> None:
    window = make_window(terrain_project)
    out = tmp_path / "out"
    out.mkdir()
    target = out / "bid.pdf"
    exporter = window.proposal_exporter
    assert exporter.export(str(target))
    n = len(window.document.project.scenarios)
    step = (lambda done, total: done == 1) if at == "first scenario" else (lambda done, total: done == n + 1)
    pressed = press_cancel_at(exporter.job, step)
    with qtbot.waitSignal(exporter.job.finished, timeout=EXPORT_TIMEOUT_MS) as finished:
        pass
    assert pressed and finished.args == [CANCELLED]
    assert exporter.wait(10_000)  # the thread ends just after it reports
    assert "PDF export cancelled" in window.statusBar().currentMessage()
    assert only_files(out) == []
    assert exporter.job.steps[-1][1] == 2 * n + 1  # each scenario, then each over the DEM, then the pages
    assert exporter.export(str(target))
    with qtbot.waitSignal(exporter.job.finished, timeout=EXPORT_TIMEOUT_MS) as finished:
        pass
    assert finished.args == [""] and only_files(out) == ["bid.pdf"]
    steps = exporter.job.steps
    assert [done for done, _ in steps] == list(range(2 * n + 2))


@pytest.mark.parametrize("kind", ["excel", "pdf"])
def test_the_window_does_not_close_while_an_export_writes(window, qtbot, tmp_path: Path, monkeypatch,
                                                          kind: str) -> None:
    # Closing the window under a running PDF export left its worker writing into a closed window.
    import threading

    import planner_gui.export.excel as excel
    import planner_gui.export.pdf as pdf

    release = threading.Event()
    module, name = (excel, "export_workbook") if kind == "excel" else (pdf, "export_proposal")
    real = getattr(module, name)

    def held(*args, **kwargs):
        assert release.wait(60)
        return real(*args, **kwargs)

    monkeypatch.setattr(module, name, held)
    window.show()
    if kind == "excel":
        assert window.export_bid(str(tmp_path / "bid.xlsx"))
        running = lambda: window.export_job.running  # noqa: E731
    else:
        assert window.proposal_exporter.export(str(tmp_path / "bid.pdf"))
        running = lambda: window.proposal_exporter.running  # noqa: E731
    qtbot.waitUntil(running, timeout=10_000)
    assert not window.close()
    assert window.isVisible() and "Wait for the" in window.statusBar().currentMessage()
    release.set()
    qtbot.waitUntil(lambda: not running(), timeout=EXPORT_TIMEOUT_MS)
    assert (tmp_path / f"bid.{'xlsx' if kind == 'excel' else 'pdf'}").exists()
