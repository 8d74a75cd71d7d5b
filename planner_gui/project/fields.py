"""Checking single values as a person typed them or a file holds them."""

from __future__ import annotations

import math
import re
from typing import Any

from ..core.plan_error import PlanError


def finite_number(field: str, value: Any) -> float:
    """A real, finite number (an int or a float, never a bool or a string)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise PlanError(field, value, "must be a number")
    try:
        number = float(value)
    except OverflowError:
        raise PlanError(field, value, "must be a finite number") from None
    if not math.isfinite(number):
        raise PlanError(field, value, "must be a finite number")
    return number


def whole_number(field: str, value: Any) -> int:
    """An integer (a float with no fraction, like 3.0, is accepted)."""
    number = finite_number(field, value)
    if number != int(number):
        raise PlanError(field, value, "must be a whole number")
    return int(number)


_CONTROL_CHARACTERS = re.compile("[\x00-\x1f\x7f]")
# What an XML 1.0 document cannot hold or a reader cannot trust in a name: C0 and C1 controls, lone
# surrogates, noncharacters (U+FDD0–U+FDEF and the last two code points of every plane), the line
# and paragraph separators, and the bidirectional embeddings, overrides and isolates.
_XML_UNSAFE = re.compile(
    "[\x00-\x08\x0b\x0c\x0e-\x1f\x7f-\x9f\ud800-\udfff\ufdd0-\ufdef\u2028\u2029"
    "\u202a-\u202e\u2066-\u2069"
    + "".join(f"{chr(plane * 0x10000 + 0xFFFE)}{chr(plane * 0x10000 + 0xFFFF)}" for plane in range(17))
    + "]"
)


def unsafe_character(value: str) -> str | None:
    """A description (``U+FFFF``) of the first character of ``value`` XML or a reader cannot take, or None.

    Tabs and line feeds are left to the caller: a one-line field refuses them, a paragraph keeps them.
    """
    match = _XML_UNSAFE.search(value)
    return None if match is None else f"U+{ord(match.group()):04X}"


def replace_unsafe(value: str, replacement: str = "\ufffd") -> str:
    """``value`` with every character `unsafe_character` names replaced (for writers: the last net)."""
    return _XML_UNSAFE.sub(replacement, value)


def _refuse_unsafe(field: str, value: str) -> None:
    bad = unsafe_character(value)
    if bad is not None:
        raise PlanError(field, value, f"must hold printable characters only: {bad} is a control "
                                      "or invisible character a workbook cannot hold")


def text(field: str, value: Any, max_length: int = 200, allow_empty: bool = False) -> str:
    """A line of printable text (no tabs, line breaks, control or XML-unsafe characters).

    Empty (after stripping) is refused unless ``allow_empty``.
    """
    if not isinstance(value, str):
        raise PlanError(field, value, "must be text")
    _refuse_unsafe(field, value)
    stripped = value.strip()
    if not stripped and not allow_empty:
        raise PlanError(field, value, "must not be empty")
    if len(stripped) > max_length or _CONTROL_CHARACTERS.search(stripped):
        raise PlanError(field, value, f"must be one line of at most {max_length} printable characters")
    return stripped


def paragraphs(field: str, value: Any, max_length: int = 4000) -> str:
    """Text of several lines (may be empty): line breaks kept (as ``\\n``), tabs become spaces."""
    if not isinstance(value, str):
        raise PlanError(field, value, "must be text")
    _refuse_unsafe(field, value)
    normalised = value.replace("\r\n", "\n").replace("\r", "\n").replace("\t", " ").strip()
    if len(normalised) > max_length:
        raise PlanError(field, value, f"must be at most {max_length} characters")
    return normalised


def choice(field: str, value: Any, options: tuple[str, ...]) -> str:
    """One of a few words."""
    if not isinstance(value, str) or value not in options:
        raise PlanError(field, value, "must be one of " + ", ".join(f'"{o}"' for o in options))
    return value


def at_least(field: str, value: float, minimum: float, unit: str = "") -> float:
    if value < minimum:
        raise PlanError(field, value, f"must be at least {minimum:g}{unit}")
    return value


def positive(field: str, value: float) -> float:
    if not value > 0:
        raise PlanError(field, value, "must be greater than 0")
    return value
