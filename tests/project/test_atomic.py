"""The one atomic-write helper, and the project save that uses it: modes, symlinks, long names, failures."""

from __future__ import annotations

import errno
import os
import stat
from pathlib import Path

import pytest

from planner_gui.project import atomic, fileformat
from planner_gui.project.project import Project
from planner_gui.project.scenario import Scenario

posix_only = pytest.mark.skipif(os.name != "posix", reason="POSIX permission bits and symlinks")


@pytest.fixture
def umask_022():
    previous = os.umask(0o022)
    yield 0o644  # 0o666 less the umask: what any program's new file gets
    os.umask(previous)


def project(name: str = "Plan") -> Project:
    return Project(name=name, scenarios=[Scenario.create(name="Normal stereo")])


def mode_of(path: Path) -> int:
    return stat.S_IMODE(path.stat().st_mode)


@posix_only
def test_saving_keeps_an_existing_files_permission_bits(tmp_path: Path, umask_022) -> None:
    path = tmp_path / "plan.json"
    path.write_text("{}")
    path.chmod(0o664)  # shared with the group: mkstemp's 0600 would lock the colleagues out
    fileformat.save(project(), path)
    assert mode_of(path) == 0o664
    assert fileformat.load(path).name == "Plan"


@posix_only
def test_a_new_file_gets_the_umask_mode(tmp_path: Path, umask_022: int) -> None:
    path = tmp_path / "new.json"
    fileformat.save(project(), path)
    assert mode_of(path) == umask_022 == 0o644


@posix_only
def test_saving_writes_through_a_symlink(tmp_path: Path) -> None:
    real_folder = tmp_path / "shared"
    real_folder.mkdir()
    real = real_folder / "plan.json"
    fileformat.save(project("Old"), real)
    link = tmp_path / "plan-link.json"
    link.symlink_to(os.path.relpath(real, tmp_path))
    fileformat.save(project("New"), link)
    assert link.is_symlink() and os.readlink(link) == os.path.relpath(real, tmp_path)
    assert fileformat.load(real).name == "New"
    assert sorted(p.name for p in real_folder.iterdir()) == ["plan.json"]  # no temporary left beside it
    assert sorted(p.name for p in tmp_path.iterdir()) == ["plan-link.json", "shared"]


@posix_only
def test_a_dangling_symlink_creates_its_target(tmp_path: Path) -> None:
    link = tmp_path / "link.json"
    link.symlink_to("target.json")
    fileformat.save(project("Made"), link)
    assert link.is_symlink() and fileformat.load(tmp_path / "target.json").name == "Made"


def test_a_legal_245_character_name_saves(tmp_path: Path) -> None:
    limit = os.pathconf(tmp_path, "PC_NAME_MAX") if hasattr(os, "pathconf") else 255
    name = "p" * (245 - len(".json")) + ".json"
    assert len(name) == 245 and limit >= 245
    fileformat.save(project(), tmp_path / name)
    assert fileformat.load(tmp_path / name).name == "Plan"
    longest = "q" * limit
    fileformat.save(project("Longest"), tmp_path / longest)  # the longest name the folder allows
    assert fileformat.load(tmp_path / longest).name == "Longest"
    assert len(list(tmp_path.iterdir())) == 2


def test_temporary_names_fit_the_limit_and_are_recognised(tmp_path: Path) -> None:
    target = tmp_path / ("é" * 200)  # 400 bytes in UTF-8: the limit counts bytes
    temporary = atomic.temporary_path(target)
    assert len(os.fsencode(temporary.name)) <= 255
    assert temporary.parent == tmp_path
    assert atomic.TEMPORARY_NAME.match(atomic.temporary_path(tmp_path / "plan.json").name)


def test_a_failing_writer_leaves_the_old_file_and_no_temporary(tmp_path: Path) -> None:
    path = tmp_path / "plan.json"
    path.write_bytes(b"old")

    def writer(stream) -> None:
        stream.write(b"half of the new")
        raise OSError(errno.ENOSPC, "No space left on device")

    with pytest.raises(OSError, match="No space"):
        atomic.write_atomically(path, writer)
    assert path.read_bytes() == b"old"
    assert [p.name for p in tmp_path.iterdir()] == ["plan.json"]


def test_after_a_failed_write_later_writes_are_dropped_quietly(tmp_path: Path) -> None:
    """A writer that cleans up later (zipfile's close at garbage collection) cannot raise twice."""
    path = tmp_path / "book.xlsx"
    calls: list[str] = []

    class FullDisk:
        def write(self, data: bytes) -> int:
            raise OSError(errno.ENOSPC, "No space left on device")

        def flush(self) -> None:
            calls.append("flush")

    stream = atomic._QuietAfterFailure(FullDisk())  # type: ignore[arg-type]
    with pytest.raises(OSError):
        stream.write(b"x")
    assert stream.write(b"the central directory") == len(b"the central directory")
    stream.flush()
    assert calls == []  # nothing reaches the full disk again
    assert not path.exists()
