"""The core's `PlanError` in the words of the window: column labels and tidy numbers.

The core names fields as the file does (``altitude_m = -500.0: must be above
terrain_m (0 m)``); that suits the command line and file errors, which keep
it.  In the window a person sees the column's title and the number as the
cell shows it: ``Altitude (m) = −500: must be above the terrain (0 m)``.
"""

from __future__ import annotations

import math
import re
from typing import Any

from ..core.plan_error import PlanError
from ..project.project import BID_FIELD_INFO
from ..project.scenario import (
    MAX_COVERAGE,
    MAX_SIGMA_ORTHO_DEG,
    MIN_HEIGHT_M,
    MIN_SPACING_M,
    MIN_SWATH_M,
)
from ..project.table import COLUMNS, Column
from ..project.units import format_field, format_number

COLUMN_TITLES: dict[str, str] = {c.key: c.title for c in COLUMNS}
# A field named inside a rule, as the rule's sentence reads best.
RULE_WORDS: dict[str, str] = {
    "altitude2_m": "Altitude 2",
    "altitude_m": "the altitude",
    "terrain_m": "the terrain",
    "near_range_m": "the near range",
    "swath_m": "the swath",
    "spacing_m": "the spacing",
    "required_sigma_z_m": "the required σz",
    "sigma_range_m": "σ range",
    "sigma_across_m": "σ across",
    "sigma_vertical_m": "σ vertical",
    "sigma_ortho_deg": "σ ortho",
}
_RULE_WORD = re.compile(r"\b(" + "|".join(sorted(RULE_WORDS, key=len, reverse=True)) + r")\b")
_MONEY = re.compile(r"\bmoney\b")
_SCENARIO_PREFIX = re.compile(r"^scenarios\[(\d+)\]\.")


def field_title(field: str, currency: str = "money") -> str:
    """The label a person sees for ``field`` (a column title or a bid input's label)."""
    key = _SCENARIO_PREFIX.sub("", field).rsplit(".", 1)[-1]
    if key in COLUMN_TITLES:
        return COLUMN_TITLES[key]
    if key in BID_FIELD_INFO:
        label, unit, _least = BID_FIELD_INFO[key]
        return f"{label} ({with_currency(unit, currency)})"
    if key == "currency":
        return "Currency"
    return key


def with_currency(text: str, currency: str) -> str:
    """``money`` in a unit or a rule replaced by the project's currency (USD/h)."""
    return _MONEY.sub(currency, text)


def tidy_value(value: Any) -> str:
    """A number as a cell shows it (thousands separated, a true minus sign); text quoted."""
    if isinstance(value, bool):
        return str(value)
    if isinstance(value, (int, float)):
        number = float(value)
        if not math.isfinite(number):
            return str(number)
        if number.is_integer() and abs(number) < 1e15:
            text = f"{int(number):,}"
        else:
            text = f"{number:,.6g}"
        return text.replace("-", "−", 1) if text.startswith("-") else text
    if isinstance(value, str):
        shown = value if len(value) <= 40 else value[:39] + "…"
        return f"“{shown}”"
    if value is None:
        return "empty"
    text = repr(value)
    return text if len(text) <= 40 else text[:39] + "…"


def tidy_rule(rule: str, currency: str = "money") -> str:
    """A rule with the field names in it spoken as labels."""
    return with_currency(_RULE_WORD.sub(lambda m: RULE_WORDS[m.group(1)], rule), currency)


def describe(error: PlanError, currency: str = "money") -> str:
    """One line for the status bar and the cell's tooltip.

    A `RefusedEdit` with a row starts with "Scenario N: ".
    """
    rule = tidy_rule(error.rule, currency)
    text = f"{field_title(error.field, currency)} = {tidy_value(error.value)}: {rule}" if error.field else rule
    row = getattr(error, "row", None)
    return text if row is None else f"Scenario {row + 1}: {text}"



# The rule each input obeys, in the words of `describe` (until the field metadata table carries them).
COLUMN_RULES: dict[str, str] = {
    "name": "any text; names need not be unique",
    "mode": "parallel or right-angle",
    "look": "same-side or opposite-side; ignored for right-angle",
    "altitude_m": f"at least {MIN_HEIGHT_M:g} m above the terrain",
    "altitude2_m": f"empty, or at least {MIN_HEIGHT_M:g} m above the terrain (then coverage 2)",
    "terrain_m": "any elevation below the altitudes",
    "near_range_m": "0 or more",
    "swath_m": f"at least {MIN_SWATH_M:g} m",
    "spacing_m": f"0 (stacked lines at two altitudes) or at least {MIN_SPACING_M:g} m; "
                 "less than the swath for overlapping lines",
    "coverage": f"a whole number from 2 to {MAX_COVERAGE}; 2 for opposite-side or two altitudes",
    "reduction": "all or best-pair; counts for same-side coverage above 2",
    "sigma_range_m": "0 or more",
    "sigma_across_m": "0 or more",
    "sigma_vertical_m": "0 or more",
    "sigma_ortho_deg": f"from 0 to {MAX_SIGMA_ORTHO_DEG:g}°",
    "required_sigma_z_m": "more than 0",
}
UNIT_WORDS: dict[str, str] = {"m": "metres (also km, ft, nmi)", "°": "degrees (also ′, ″, rad, mrad)",
                              "lines": "lines", "%": "per cent"}


def column_tooltip(column: Column, currency: str = "money") -> str:
    """A column header's tooltip: what the column holds, its unit and the rule a value must keep.

    Built from the `Column` alone (its ``tip``, ``unit`` and key), so that a table of
    field metadata can feed it later.
    """
    lines = [column.tip or column.title]
    unit = currency if column.key == "bid_total" else column.unit
    if unit:
        lines.append(f"Unit: {UNIT_WORDS.get(unit, unit)}")
    if column.computed:
        lines.append("Computed, read-only: edit the inputs to change it")
    elif column.key in COLUMN_RULES:
        lines.append(f"Rule: {COLUMN_RULES[column.key]}")
    return "\n".join(lines)


# Decimals a cell shows (trailing zeros dropped); the editor and the clipboard keep every digit.
CELL_DECIMALS: dict[str, int] = {
    "sigma_range_m": 2, "sigma_across_m": 2, "sigma_vertical_m": 2, "sigma_ortho_deg": 3, "coverage": 0,
    "hourly_rate": 2, "mobilisation": 2, "reduction_rate_per_km2": 2, "turn_time_min": 2, "transit_time_h": 2,
}
DEFAULT_DECIMALS = 1
"""Lengths and the other numbers: 0.1 m is finer than any planning input."""


def format_cell(field: str, value: Any) -> str:
    """A scenario or bid value as its cell shows it: thousands separated, the field's usual
    decimals ("30 ft" shows as 9.1, not 9.144); a value that would round to 0 keeps its figures."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        return format_field(field, value)
    rounded = round(float(value), CELL_DECIMALS.get(field, DEFAULT_DECIMALS))
    if rounded == 0 and value != 0:
        return format_number(value)
    return format_number(rounded + 0.0)  # + 0.0: no "-0"
