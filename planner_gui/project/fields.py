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


def text(field: str, value: Any, max_length: int = 200) -> str:
    """A non-empty line of printable text (no tabs, line breaks or control characters)."""
    if not isinstance(value, str):
        raise PlanError(field, value, "must be text")
    stripped = value.strip()
    if not stripped:
        raise PlanError(field, value, "must not be empty")
    if len(stripped) > max_length or _CONTROL_CHARACTERS.search(stripped):
        raise PlanError(field, value, f"must be one line of at most {max_length} printable characters")
    return stripped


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
