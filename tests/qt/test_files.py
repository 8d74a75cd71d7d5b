"""Files like a desktop app: save/open, bad files, recent files, prompts, autosave recovery."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("PySide6")
pytest.importorskip("pytestqt")

from planner_gui.project import commands as cmd  # noqa: E402
from planner_gui.project.fileformat import load  # noqa: E402
from planner_gui.resources import example_project_path  # noqa: E402

pytestmark = pytest.mark.qt


def edit(window, row: int, key: str, text: str) -> None:
    assert window.model.setData(window.model.index(row, window.model.column_of(key)), text)


DIE_HOLDING_THE_LOCK = (
    "import os, sys\n"
    "from PySide6.QtCore import QLockFile\n"
    "lock = QLockFile(sys.argv[1])\n"
    "assert lock.tryLock(0)\n"
    "os._exit(0)  # a crash: the lock file stays, naming a process that is gone\n"
)


def crash(window) -> None:
    """Leave the window's autosave as a crashed process would: with a stale lock file."""
    files = window.files
    files.autosave_timer.stop()
    lock_path = files._lock_path(files.instance_id)
    files._lock.unlock()
    files._lock = None
    subprocess.run([sys.executable, "-c", DIE_HOLDING_THE_LOCK, str(lock_path)], check=True, timeout=60)
    assert lock_path.exists()


def test_no_argument_opens_the_bundled_example_unmodified(window) -> None:
    assert window.model.rowCount() == len(load(example_project_path()).scenarios)
    assert window.files.is_example
    assert not window.isWindowModified()
    assert "(example)" in window.windowTitle()


def test_save_then_open_round_trip(window, make_window, dialogs, tmp_path: Path) -> None:
    edit(window, 0, "altitude_m", "10 km")
    edit(window, 3, "name", "Option B")
    window.editor.submit(cmd.SetBid("hourly_rate", 6_000.0, 7_250.0))
    target = tmp_path / "bid"
    dialogs.save_path_answer = str(target)
    assert window.files.save()  # the example is never overwritten: Save asks where
    saved = target.with_suffix(".json")
    assert window.files.path == saved
    assert not window.isWindowModified()
    assert saved.name in window.windowTitle()

    other = make_window(saved, recover=False)
    assert other.document.project.scenarios == window.document.project.scenarios
    assert other.document.project.bid.hourly_rate == 7_250.0
    assert other.model.scenario(3).name == "Option B"
    assert not other.isWindowModified()
    # Save again after one more edit writes the same file without asking.
    dialogs.save_path_answer = None
    edit(other, 0, "terrain_m", "500 m")
    assert other.files.save()
    assert load(saved).scenarios[0].terrain_m == 500.0


@pytest.mark.parametrize(
    ("content", "expected"),
    [
        (b"{not json", "not valid JSON"),
        (json.dumps({"format": "stereo-radar-plan", "version": 99}).encode(), "newer planner"),
        (json.dumps({"format": "stereo-radar-plan", "version": 1,
                     "scenarios": [{"altitude_m": -3, "mode": "parallel", "near_range_m": 9000,
                                    "swath_m": 37000, "spacing_m": 15000}]}).encode(), "scenarios[0].altitude_m"),
        (b"", "empty"),
    ],
)
def test_a_bad_or_newer_file_gives_a_clear_message_and_leaves_the_project_alone(
        window, dialogs, tmp_path: Path, content: bytes, expected: str) -> None:
    edit(window, 0, "altitude_m", "11 km")
    before = list(window.document.scenarios)
    path = tmp_path / "bad.json"
    path.write_bytes(content)
    assert not window.files.open(path, ask=False)
    assert dialogs.errors and expected in dialogs.errors[-1][1]
    assert window.document.scenarios == before
    assert window.isWindowModified()
    assert window.undo_stack.canUndo()


def test_a_bad_file_on_the_command_line_falls_back_to_the_example(make_window, dialogs, tmp_path: Path) -> None:
    path = tmp_path / "broken.json"
    path.write_text("[]")
    window = make_window(path)
    assert "a project file must hold one JSON object" in dialogs.errors[0][1]
    assert window.files.is_example


def test_losing_changes_asks_first(window, dialogs, tmp_path: Path) -> None:
    edit(window, 0, "altitude_m", "11 km")
    dialogs.save_answer = "cancel"
    assert not window.files.new()
    assert window.model.scenario(0).altitude_m == 11_000.0
    assert not window.close()
    assert dialogs.asked_save == ["gems-1975.json (example)"] * 2

    dialogs.save_answer = "discard"
    assert window.files.new()
    assert window.model.rowCount() == 1
    assert not window.isWindowModified()
    assert not window.undo_stack.canUndo()


def test_save_answer_on_close_saves(window, dialogs, tmp_path: Path) -> None:
    edit(window, 1, "altitude_m", "11 km")
    dialogs.save_answer = "save"
    dialogs.save_path_answer = str(tmp_path / "kept.json")
    assert window.close()
    assert load(tmp_path / "kept.json").scenarios[1].altitude_m == 11_000.0


def test_recent_files(window, dialogs, tmp_path: Path) -> None:
    paths = []
    for number in range(3):
        dialogs.save_path_answer = str(tmp_path / f"p{number}.json")
        edit(window, 0, "sigma_range_m", str(10 + number))
        assert window.files.save_as()
        paths.append(str((tmp_path / f"p{number}.json").resolve()))
    assert window.files.recent_files() == paths[::-1]
    actions = [a for a in window.recent_menu.actions() if a.statusTip()]
    assert [a.statusTip() for a in actions] == paths[::-1]
    actions[-1].trigger()  # p0.json
    assert window.files.path == Path(paths[0])
    assert window.model.scenario(0).sigma_range_m == 10.0


def test_autosave_and_recovery_after_a_crash(window, make_window, dialogs, state_dir: Path, tmp_path: Path) -> None:
    saved = tmp_path / "mine.json"
    dialogs.save_path_answer = str(saved)
    window.files.save_as()
    assert not window.files.autosave()  # nothing unsaved: nothing written
    edit(window, 2, "altitude_m", "7 km")
    assert window.files.autosave()
    autosave = window.files.autosave_path
    assert autosave.exists() and autosave.parent == state_dir
    crashed = list(window.document.scenarios)
    # A crash: the window is never closed. The next start offers the autosave.
    crash(window)
    dialogs.recover_answer = True
    recovered = make_window(None)
    assert dialogs.asked_recover and dialogs.asked_recover[0][1] == str(saved)
    assert recovered.document.scenarios == crashed
    assert recovered.files.path == saved
    assert recovered.isWindowModified()  # recovered work is not saved yet
    assert recovered.files.save()
    assert load(saved).scenarios[2].altitude_m == 7_000.0
    assert not autosave.exists()
    assert not recovered.files.autosave_path.exists()


def test_declining_recovery_discards_the_autosave(window, make_window, dialogs, state_dir: Path) -> None:
    edit(window, 0, "altitude_m", "7 km")
    assert window.files.autosave()
    crash(window)
    dialogs.recover_answer = False
    fresh = make_window(None)
    assert dialogs.asked_recover
    assert fresh.model.scenario(0).altitude_m == 12_000.0
    assert not window.files.autosave_path.exists()


def test_a_corrupt_autosave_is_reported_not_fatal(make_window, dialogs, state_dir: Path) -> None:
    (state_dir / "autosave.json").write_text("{garbage")  # the single autosave of earlier versions
    window = make_window(None)
    assert dialogs.errors and "Cannot recover" in dialogs.errors[0][0]
    assert window.files.is_example


def test_a_clean_close_removes_the_autosave(window, dialogs, state_dir: Path) -> None:
    edit(window, 0, "altitude_m", "7 km")
    window.files.autosave()
    dialogs.save_answer = "discard"
    assert window.close()
    assert list(state_dir.iterdir()) == []  # the autosave and the lock


def test_save_failure_keeps_the_work(window, dialogs, tmp_path: Path) -> None:
    edit(window, 0, "altitude_m", "7 km")
    dialogs.save_path_answer = str(tmp_path / "no-such-folder" / "x.json")
    assert not window.files.save()
    assert dialogs.errors and "Cannot save" in dialogs.errors[-1][0]
    assert window.isWindowModified()
    assert window.model.scenario(0).altitude_m == 7_000.0


def test_window_layout_is_remembered(make_window, settings) -> None:
    first = make_window(None)
    # Within the offscreen platform's 800 × 600 screen: restoreGeometry keeps a window on screen.
    first.resize(720, 540)
    first.side_dock.hide()
    first.save_layout()
    second = make_window(None)
    assert (second.size().width(), second.size().height()) == (720, 540)
    assert second.side_dock.isHidden()


def test_two_running_instances_keep_their_own_autosaves(make_window, dialogs, state_dir: Path) -> None:
    first, second = make_window(None), make_window(None)
    edit(first, 0, "altitude_m", "7 km")
    edit(second, 0, "altitude_m", "8 km")
    assert first.files.autosave() and second.files.autosave()
    assert first.files.autosave_path != second.files.autosave_path
    assert load(first.files.autosave_path).scenarios[0].altitude_m == 7_000.0
    assert load(second.files.autosave_path).scenarios[0].altitude_m == 8_000.0
    # A third start while both run offers neither (their locks are live).
    third = make_window(None)
    assert dialogs.asked_recover == [] and third.files.is_example
    # One closing cleanly removes its own autosave only.
    dialogs.save_answer = "discard"
    assert first.close()
    assert not first.files.autosave_path.exists()
    assert load(second.files.autosave_path).scenarios[0].altitude_m == 8_000.0


def test_recovering_one_crashed_autosave_leaves_the_others(make_window, dialogs, state_dir: Path) -> None:
    import os
    import time

    older, newer = make_window(None), make_window(None)
    edit(older, 0, "altitude_m", "7 km")
    edit(newer, 0, "altitude_m", "8 km")
    assert older.files.autosave()
    stamp = time.time() - 60
    os.utime(older.files.autosave_path, (stamp, stamp))
    assert newer.files.autosave()
    crash(older)
    crash(newer)
    dialogs.recover_answer = True
    recovered = make_window(None)
    assert len(dialogs.asked_recover) == 1  # the newest first; one window holds one project
    assert recovered.model.scenario(0).altitude_m == 8_000.0
    assert not newer.files.autosave_path.exists()
    assert older.files.autosave_path.exists()  # still there for the next start
    assert recovered.files.autosave_path.exists()  # the recovered work, under its new owner
    again = make_window(None)
    assert len(dialogs.asked_recover) == 2
    assert again.model.scenario(0).altitude_m == 7_000.0


@pytest.mark.parametrize("name, expected", [
    ("GEMS 1975 cases (Graham, Flight Planning for Stereo Radar Mapping)", "GEMS 1975 cases-Graham-Flight Planning"),
    ("Block 7: north/south", "Block 7-north-south"),
    ("  ???  ", "project"),
    ("Höhe 12 km", "Höhe 12 km"),
])
def test_suggested_file_names_are_short_and_clean(name: str, expected: str) -> None:
    from planner_gui.qt.files import MAX_SUGGESTED_NAME, suggested_file_name

    assert suggested_file_name(name) == expected
    assert len(suggested_file_name("x" * 300)) <= MAX_SUGGESTED_NAME


def test_save_as_suggests_documents_for_the_example_and_the_files_folder_after(window, dialogs,
                                                                              tmp_path: Path) -> None:
    from planner_gui.qt.files import documents_dir

    assert window.files.is_example
    dialogs.save_path_answer = str(tmp_path / "mine.json")
    assert window.files.save_as()
    suggested = Path(dialogs.suggested[0])
    assert suggested.parent == documents_dir()
    assert suggested.name == "GEMS 1975 cases-Graham-Flight Planning.json"
    dialogs.save_path_answer = None
    window.files.save_as()
    assert Path(dialogs.suggested[1]) == tmp_path / "mine.json"  # the current file, in its folder


def test_save_as_elsewhere_and_the_autosave_keep_the_projects_dem(make_window, dialogs, tmp_path: Path) -> None:
    # Found trying the app: the DEM's path is relative to the project file, and Save As to another folder
    # (the example to Documents, above all) wrote it unchanged: the saved project had no terrain.
    import shutil

    from planner_gui.project.terrain import project_dem
    from planner_gui.resources import resources_dir

    source = tmp_path / "src"
    shutil.copytree(resources_dir() / "examples" / "terrain", source / "terrain")
    shutil.copy(resources_dir() / "examples" / "terrain-jacksboro.json", source / "p.json")
    window = make_window(source / "p.json")
    dem = (source / "terrain" / "jacksboro.asc").resolve()
    for target, stored in ((source / "sub" / "inside.json", "../terrain/jacksboro.asc"),
                           (tmp_path / "other" / "saved.json", "../src/terrain/jacksboro.asc")):
        target.parent.mkdir()
        dialogs.save_path_answer = str(target)
        assert window.files.save_as()
        saved = load(target)
        assert saved.block.extra["terrain"]["path"] == stored  # relative, as the folders are moved together
        assert Path(project_dem(saved, target).path).resolve() == dem
    edit(window, 0, "altitude_m", "5 km")
    assert window.files.autosave()
    recovered = load(window.files.autosave_path)
    assert Path(project_dem(recovered, window.files.autosave_path).path).resolve() == dem
    window.terrain_map.wait()
    window.document.terrain.wait(20)
