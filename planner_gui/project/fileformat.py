"""The project file, version 1: one UTF-8 JSON object (see the README).

Loading refuses anything it cannot read faithfully with one `PlanError`;
unknown keys are kept and written back; saving is atomic.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from pathlib import Path
from typing import Any

from ..core.cost import BidInputs
from ..core.plan_error import PlanError
from . import fields as check
from .project import BID_FIELDS, Project, validate_bid
from .scenario import scenario_from_dict

FORMAT = "stereo-radar-plan"
VERSION = 1
MAX_FILE_BYTES = 20 * 1024 * 1024
FILE_SUFFIX = ".json"


def load(path: str | os.PathLike[str]) -> Project:
    """Read and validate a project file.

    Raises
    ------
    PlanError
        The file cannot be read, is not a version-1 project, or a value is bad.
    """
    path = Path(path)
    try:
        size = path.stat().st_size
        if size > MAX_FILE_BYTES:
            raise PlanError("", str(path), f"the file is {size / 1e6:.0f} MB: too large for a project file")
        raw = path.read_bytes()
    except OSError as error:
        raise PlanError("", str(path), f"cannot read the file: {error.strerror or error}") from None
    return loads(raw)


def loads(raw: bytes | str) -> Project:
    """Parse and validate a project from the file's bytes (or text)."""
    if isinstance(raw, bytes):
        if not raw.strip():
            raise PlanError("", "", "the file is empty")
        try:
            text = raw.decode("utf-8-sig")
        except UnicodeDecodeError as error:
            raise PlanError("", "", f"the file is not UTF-8 text (bad byte at offset {error.start})") from None
    else:
        text = raw
    if not text.strip():
        raise PlanError("", "", "the file is empty")
    return project_from_json(_parse_json(text))


def _parse_json(text: str) -> Any:
    def refuse_constant(name: str) -> Any:
        raise PlanError("", name, "numbers must be finite: NaN and Infinity are not allowed")

    def finite_float(literal: str) -> float:
        value = float(literal)
        if not math.isfinite(value):
            raise PlanError("", literal, "the number is too large to be finite")
        return value

    try:
        return json.loads(text, parse_constant=refuse_constant, parse_float=finite_float)
    except json.JSONDecodeError as error:
        raise PlanError("", "", f"not valid JSON: line {error.lineno}, column {error.colno}: {error.msg}") from None
    except PlanError:
        raise
    except ValueError:  # an integer of thousands of digits (Python's int-to-text limit)
        raise PlanError("", "", "a number in the file has far too many digits") from None
    except RecursionError:
        raise PlanError("", "", "the JSON is nested too deeply to be a project file") from None


def project_from_json(data: Any) -> Project:
    """A validated `Project` from the file's parsed JSON."""
    if not isinstance(data, dict):
        raise PlanError("", type(data).__name__, "a project file must hold one JSON object")
    if data.get("format") != FORMAT:
        raise PlanError("format", data.get("format"), f'must be "{FORMAT}": this is not a planner project file')
    version = data.get("version")
    if isinstance(version, bool) or not isinstance(version, int) or version < 1:
        raise PlanError("version", version, "must be a whole number, 1 or more")
    if version > VERSION:
        raise PlanError(
            "version", version,
            f"the file was written by a newer planner; this one reads version {VERSION}: update the planner",
        )
    name, bid, project_extra = _project_block(data.get("project", {}))
    scenarios_data = data.get("scenarios", [])
    if not isinstance(scenarios_data, list):
        raise PlanError("scenarios", type(scenarios_data).__name__, "must be a list of scenarios")
    scenarios = []
    for index, item in enumerate(scenarios_data):
        try:
            scenarios.append(scenario_from_dict(item))
        except PlanError as error:
            raise error.within(f"scenarios[{index}]") from None
    extra = {k: v for k, v in data.items() if k not in ("format", "version", "project", "scenarios")}
    return Project(name=name, bid=bid, scenarios=scenarios, extra=extra, project_extra=project_extra)


def _project_block(block: Any) -> tuple[str, BidInputs, dict[str, Any]]:
    if not isinstance(block, dict):
        raise PlanError("project", type(block).__name__, "must be a JSON object")
    try:
        name = check.text("name", block.get("name", "Untitled project"))
        values = {k: block[k] for k in BID_FIELDS if k in block}
        bid = validate_bid(BidInputs(**values))
    except PlanError as error:
        raise error.within("project") from None
    extra = {k: v for k, v in block.items() if k != "name" and k not in BID_FIELDS}
    return name, bid, extra


def project_to_json(project: Project) -> dict[str, Any]:
    """The file's JSON object for a project (known keys first, unknown after)."""
    block: dict[str, Any] = {"name": project.name}
    block.update({name: getattr(project.bid, name) for name in BID_FIELDS})
    for key, value in project.project_extra.items():
        block.setdefault(key, value)
    data: dict[str, Any] = {
        "format": FORMAT,
        "version": VERSION,
        "project": block,
        "scenarios": [s.to_dict() for s in project.scenarios],
    }
    for key, value in project.extra.items():
        data.setdefault(key, value)
    return _tidy_numbers(data)


def dumps(project: Project) -> str:
    """The project file's text."""
    return json.dumps(project_to_json(project), indent=2, ensure_ascii=False, allow_nan=False) + "\n"


def save(project: Project, path: str | os.PathLike[str]) -> None:
    """Write the project atomically: a temporary file beside ``path``, then replace.

    A failure at any point leaves an existing file at ``path`` as it was.
    """
    path = Path(path)
    text = dumps(project).encode("utf-8")
    handle, temporary = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent or ".")
    try:
        with os.fdopen(handle, "wb") as stream:
            stream.write(text)
            stream.flush()
            os.fsync(stream.fileno())
        os.replace(temporary, path)
    except BaseException:
        try:
            os.unlink(temporary)
        except FileNotFoundError:
            pass
        raise


def _tidy_numbers(value: Any) -> Any:
    """Whole floats written as integers (12000, not 12000.0), for people who read the file."""
    if isinstance(value, float) and value.is_integer() and abs(value) < 2**53:
        return int(value)
    if isinstance(value, dict):
        return {k: _tidy_numbers(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_tidy_numbers(v) for v in value]
    return value
