"""What a person types into a cell, as a number in the field's unit, and back.

Every scenario length is stored in metres and the orthogonality error in
degrees (SPEC §2).  People type "12 km", "12,000 m", "37km", "0.1°" or paste a
cell from LibreOffice with a decimal comma; `parse_field` turns each into the
stored value or refuses it with a `PlanError` naming the field and the rule.
`format_field` gives the display text and `edit_text` the text an editor
starts from (plain, full precision, so copy → paste loses nothing).
"""

from __future__ import annotations

import math
import re
from typing import Any

from ..core.geometry import spoken_words
from ..core.plan_error import PlanError
from . import fields as check
from .project import bid_text
from .scenario import CHOICE_FIELDS
from .schema import BID_FIELDS_SPEC, SCENARIO_FIELDS, TEXT_KINDS, FieldSpec

LENGTH_UNITS: dict[str, float] = {
    "m": 1.0, "metre": 1.0, "metres": 1.0, "meter": 1.0, "meters": 1.0,
    "km": 1000.0, "kilometre": 1000.0, "kilometres": 1000.0, "kilometer": 1000.0, "kilometers": 1000.0,
    "ft": 0.3048, "foot": 0.3048, "feet": 0.3048,
    "nmi": 1852.0,
}
ANGLE_UNITS: dict[str, float] = {
    "°": 1.0, "deg": 1.0, "degree": 1.0, "degrees": 1.0,
    "'": 1.0 / 60.0, "′": 1.0 / 60.0, "arcmin": 1.0 / 60.0,
    '"': 1.0 / 3600.0, "″": 1.0 / 3600.0, "arcsec": 1.0 / 3600.0,
    "rad": 180.0 / math.pi, "mrad": 0.18 / math.pi,
}
COUNT_UNITS: dict[str, float] = {"lines": 1.0, "line": 1.0}
SPEED_UNITS: dict[str, float] = {"km/h": 1.0, "kmh": 1.0, "kph": 1.0, "m/s": 3.6,
                                 "kn": 1.852, "kt": 1.852, "kts": 1.852, "knots": 1.852, "mph": 1.609344}
MINUTE_UNITS: dict[str, float] = {"min": 1.0, "mins": 1.0, "minutes": 1.0, "s": 1 / 60.0, "h": 60.0}
HOUR_UNITS: dict[str, float] = {"h": 1.0, "hr": 1.0, "hrs": 1.0, "hours": 1.0, "min": 1 / 60.0}
MONEY_UNITS: dict[str, float] = {}
DAY_UNITS: dict[str, float] = {"days": 1.0, "day": 1.0, "d": 1.0}
# Per cent is the stored unit: "10 %", "10%" and "10" are ten per cent (never 0.1 %).
PERCENT_UNITS: dict[str, float] = {"%": 1.0, "percent": 1.0, "per cent": 1.0, "pct": 1.0}

UNITS_OF_KIND: dict[str, dict[str, float]] = {
    "length": LENGTH_UNITS, "angle": ANGLE_UNITS, "count": COUNT_UNITS, "speed": SPEED_UNITS,
    "minutes": MINUTE_UNITS, "hours": HOUR_UNITS, "money": MONEY_UNITS, "percent": PERCENT_UNITS,
    "days": DAY_UNITS,
}
# The unit each stored number is in, and what else a person may type for it (from the schema).
SCENARIO_UNITS: dict[str, tuple[str, dict[str, float]]] = {
    f.name: (f.unit, UNITS_OF_KIND[f.kind]) for f in SCENARIO_FIELDS if f.kind in UNITS_OF_KIND
}
BID_UNITS: dict[str, tuple[str, dict[str, float]]] = {
    f.name: ("" if f.kind == "money" else f.unit, UNITS_OF_KIND[f.kind])
    for f in BID_FIELDS_SPEC if f.kind in UNITS_OF_KIND
}
BID_TEXT_FIELDS = frozenset(f.name for f in BID_FIELDS_SPEC if f.kind in TEXT_KINDS)
OPTIONAL_FIELDS = frozenset(f.name for f in SCENARIO_FIELDS if f.optional)

CHOICE_ALIASES: dict[str, str] = spoken_words()
"""Each word a choice field takes, and its aliases (`core.geometry.WORD_ALIASES`), to the word."""
_CURRENCY_SIGNS = "$€£¥"
_NUMBER_AND_UNIT = re.compile(r"^\s*([+-]?[0-9][0-9 ,._\u00a0\u202f]*(?:[eE][+-]?[0-9]+)?|[+-]?\.[0-9]+(?:[eE][+-]?[0-9]+)?)\s*(.*?)\s*$")
_THOUSANDS = re.compile(r"^[+-]?[0-9]{1,3}(,[0-9]{3})+(\.[0-9]*)?$")


def parse_number(field: str, text: str, unit: str, units: dict[str, float]) -> float:
    """A number with an optional unit, converted to ``unit``.

    Accepts thousands separators ("12,000", "12 000"), a decimal comma
    ("0,1", as LibreOffice pastes in many locales) and exponents ("1.2e4").

    Raises
    ------
    PlanError
        The text is not a number, or its unit is not one this field takes.
    """
    stripped = text.strip().strip(_CURRENCY_SIGNS).strip()
    if not stripped:
        raise PlanError(field, text, "must not be empty")
    # "37km" or "0.1°": separate the unit from the digits before parsing.
    match = _NUMBER_AND_UNIT.match(stripped.replace("\u2212", "-"))
    if match is None:
        raise PlanError(field, text, _expected(unit, units))
    digits, suffix = match.group(1).strip(), match.group(2).strip()
    number = _parse_digits(field, text, digits, unit, units, suffix)
    suffix_key = suffix.lower()
    if suffix_key and suffix_key != unit.lower():
        if suffix_key not in {key.lower() for key in units}:
            raise PlanError(field, text, f'unit "{suffix}" is not one this field takes: ' + _expected(unit, units))
        factor = next(value for key, value in units.items() if key.lower() == suffix_key)
        number *= factor
    if not math.isfinite(number):
        raise PlanError(field, text, "must be a finite number")
    return number


# The sign's "-" is escaped: unescaped between "+" and "−" it would make a range that takes in the digits.
_SPACE_GROUPED = re.compile(r"^[+\-−]?\d{1,3}([ _\u00a0\u202f]\d{3})+([.,]\d+)?$")
# "12.000" is twelve to some and twelve thousand to others (a point groups thousands
# where a comma is the decimal sign): refused for lengths and money rather than guessed.
_POINT_GROUPED = re.compile(r"^[+\-−]?[1-9]\d{0,2}(\.\d{3})+$")


def _parse_digits(field: str, text: str, digits: str, unit: str, units: dict[str, float],
                  suffix: str = "") -> float:
    if re.search(r"[ _\u00a0\u202f]", digits) and not _SPACE_GROUPED.match(digits):
        raise PlanError(field, text, "spaces may only group digits in threes, as in 12 000")
    if units is not ANGLE_UNITS and _POINT_GROUPED.match(digits):
        unit_typed = f" {suffix}" if suffix else ""
        readings = [digits.replace(".", "") + unit_typed]
        if digits.count(".") == 1:
            readings.append(_unambiguous_decimal(digits) + unit_typed)
        raise PlanError(field, text, "is ambiguous: write " + " or ".join(readings))
    cleaned = re.sub(r"[ _\u00a0\u202f]", "", digits)
    if "," in cleaned:
        if _THOUSANDS.match(cleaned):
            cleaned = cleaned.replace(",", "")
        elif cleaned.count(",") == 1 and "." not in cleaned:
            cleaned = cleaned.replace(",", ".")
        else:
            raise PlanError(field, text, _expected(unit, units))
    try:
        return float(cleaned)
    except ValueError:
        raise PlanError(field, text, _expected(unit, units)) from None


def _unambiguous_decimal(digits: str) -> str:
    """``digits`` ("1.625", "12.000") read as a decimal, written so that it is no digit group.

    A fraction of exactly three digits is what a point group looks like: "1.625" becomes "1.6250",
    "12.000" becomes "12.0", "1.250" becomes "1.25".
    """
    whole, fraction = digits.split(".")
    fraction = fraction.rstrip("0")
    if not fraction:
        return f"{whole}.0"
    return f"{whole}.{fraction}0" if len(fraction) == 3 else f"{whole}.{fraction}"


def _expected(unit: str, units: dict[str, float]) -> str:
    if units is LENGTH_UNITS:
        return "must be a length such as 12000, 12 km or 12,000 m"
    if units is ANGLE_UNITS:
        return "must be an angle such as 0.1, 0.1° or 0.1 deg"
    if units is COUNT_UNITS:
        return "must be a whole number of lines such as 3"
    shown = ", ".join(sorted(units)) if units else "none"
    return f"must be a number (in {unit or 'money'}; units taken: {shown})"


def parse_field(field: str, text: Any) -> Any:
    """The value to store in a scenario field for what a person typed.

    Non-text values (numbers from a spin box, None) pass through to be
    validated with the whole scenario.  The result is checked for its own
    type only; the rules between fields are the scenario's (`Scenario.with_changes`).

    Raises
    ------
    PlanError
        Naming ``field``, the text and the rule.
    """
    if not isinstance(text, str):
        return text
    if field == "name":
        return check.text("name", text)
    if field == "requirement_source":
        return check.text(field, text, allow_empty=True)
    if field in CHOICE_FIELDS:
        return parse_choice(field, text)
    if field in OPTIONAL_FIELDS and text.strip() in ("", "-", "—", "none", "None"):
        return None
    if field not in SCENARIO_UNITS:
        raise PlanError(field, text, "is not a scenario field")
    unit, units = SCENARIO_UNITS[field]
    number = parse_number(field, text, unit, units)
    if field == "coverage":
        return check.whole_number(field, number)
    return number


def parse_choice(field: str, text: str) -> str:
    """One of the field's words, forgiving case, spaces and a few of the paper's names."""
    options = CHOICE_FIELDS[field]
    key = re.sub(r"[\s_]+", "-", text.strip().lower())
    value = CHOICE_ALIASES.get(key, key)
    if value not in options:
        raise PlanError(field, text, "must be one of " + ", ".join(f'"{o}"' for o in options))
    return value


def parse_bid_field(field: str, text: Any) -> Any:
    """The value to store in a bid input for what a person typed (see `parse_field`)."""
    if not isinstance(text, str):
        return text
    if field in BID_TEXT_FIELDS:
        return bid_text(field, text)
    if field not in BID_UNITS:
        raise PlanError(field, text, "is not a bid input")
    unit, units = BID_UNITS[field]
    return parse_number(field, text, unit, units)


def parse_job_field(spec: FieldSpec, text: str) -> Any:
    """The value to store in a field of the job (`job.SECTIONS`) for what a person typed: a number with any
    unit of its kind ("405 kt", "270 min"), a share as 0.5 or 50 %; text and choices as typed.

    Raises
    ------
    PlanError
        Not a number, or a unit the field does not take (on the field's name).
    """
    if spec.kind in TEXT_KINDS or spec.kind == "choice":
        return text
    stripped = text.strip()
    if spec.kind == "share":
        rule = "must be a share: 0.5, or 50 % with the per-cent sign"
        try:
            if stripped.endswith("%") or stripped.lower().endswith(("percent", "per cent", "pct")):
                return parse_number(spec.name, stripped, "%", PERCENT_UNITS) / 100.0
            share = parse_number(spec.name, stripped, "", {})
        except PlanError:
            raise PlanError(spec.name, text, rule) from None
        if share > 1.0:  # "50" meant as a per cent
            raise PlanError(spec.name, text, f"{rule} (type {share:g} % for {share:g} per cent)")
        return share
    if spec.kind == "money":  # "6000", "6,000 USD", "6000 USD/h": the amount in the project's currency
        amount = re.sub(r"\s*(?:[A-Za-z]{3})?\s*(?:/\s*h)?\s*$", "", stripped)
        try:
            return parse_number(spec.name, amount, "", {})
        except PlanError:
            raise PlanError(spec.name, text, "must be an amount of money, such as 6000 or 6,000 USD") from None
    return parse_number(spec.name, text, spec.unit, UNITS_OF_KIND.get(spec.kind, {}))


def format_number(value: float) -> str:
    """Display text: thousands separated, no trailing zeros ("12,333.3", "0.1").

    Four significant figures after the thousands are plenty to read; the
    editor and the clipboard carry the full value (`edit_text`).
    """
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return str(value)
    if not math.isfinite(value):
        return "—"
    if value == int(value) and abs(value) < 1e15:
        return f"{int(value):,}"
    if abs(value) >= 1000:
        return f"{value:,.1f}".rstrip("0").rstrip(".")
    text = f"{value:.6g}"
    return text + "0" if _POINT_GROUPED.match(text) else text  # "1.6250": never taken for 1,625


def format_field(field: str, value: Any) -> str:
    """How a scenario or bid value is shown in a cell (no unit: the header has it)."""
    if value is None:
        return "—" if field in OPTIONAL_FIELDS else ""
    if isinstance(value, str):
        return value
    return format_number(value)


def edit_text(value: Any) -> str:
    """The text an editor starts from, and what Copy puts on the clipboard:
    plain digits at full precision, which Excel and LibreOffice read back."""
    if value is None:
        return ""
    if isinstance(value, str):
        return value
    if isinstance(value, bool):
        return str(value)
    if isinstance(value, int) or (isinstance(value, float) and value.is_integer() and abs(value) < 1e15):
        return str(int(value))
    text = repr(float(value))
    # "1.625" would read back as refused (it could be 1,625 written the German way): "1.6250" cannot.
    return text + "0" if _POINT_GROUPED.match(text) else text


__all__ = [
    "parse_field", "parse_bid_field", "parse_choice",
    "parse_number", "format_field", "format_number", "edit_text",
]
