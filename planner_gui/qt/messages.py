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

from ..core.modes import REGISTRY
from ..core.plan_error import PlanError
from ..project.job import SECTIONS
from ..project.project import BID_FIELD_INFO
from ..project.schema import BID_FIELD, SCENARIO_FIELD, SEARCH_FIELD, applicable_modes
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
_JOB_FIELD = re.compile(r"^project\.job\.(base|aircraft|days|wind)\.(\w+)$")


def field_title(field: str, currency: str = "money") -> str:
    """The label a person sees for ``field`` (a column title, a bid input's or a Job tab field's label)."""
    job_field = _JOB_FIELD.match(field)
    if job_field:  # project.job.aircraft.reserve_h: the Job tab's label
        spec = next((s for s in SECTIONS.get(job_field.group(1), ()) if s.name == job_field.group(2)), None)
        if spec is not None:
            return f"{spec.label} ({spec.unit})" if spec.unit else spec.label
    key = _SCENARIO_PREFIX.sub("", field).rsplit(".", 1)[-1]
    if key in COLUMN_TITLES:
        return COLUMN_TITLES[key]
    if key in BID_FIELD_INFO:
        label, unit, _least = BID_FIELD_INFO[key]
        return f"{label} ({with_currency(unit, currency)})"
    if key in BID_FIELD:  # the bid's texts (currency, client, …)
        return BID_FIELD[key].label
    if key in SEARCH_FIELD:  # the search's bounds, as its dialog labels them
        return SEARCH_FIELD[key].title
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



UNIT_WORDS: dict[str, str] = {"m": "metres (also km, ft, nmi)", "°": "degrees (also ′, ″, rad, mrad)",
                              "lines": "lines", "%": "per cent"}


def column_tooltip(column: Column, currency: str = "money") -> str:
    """A column header's tooltip: what the column holds, its unit, the rule a value must keep and the
    viewing modes it applies to, all from the field table (`planner_gui.project.schema`)."""
    spec = SCENARIO_FIELD.get(column.key)
    lines = [f"{spec.help}." if spec else (column.tip or column.title)]
    unit = currency if column.key == "bid_total" else column.unit
    if unit:
        lines.append(f"Unit: {UNIT_WORDS.get(unit, unit)}")
    if column.computed:
        lines.append("Computed, read-only: edit the inputs to change it")
    elif spec is not None:
        if spec.rule:
            lines.append(f"Rule: {spec.rule}")
        modes = applicable_modes(spec.name)
        if len(modes) < len(REGISTRY):
            lines.append("Applies to: " + "; ".join(m.label.lower() for m in modes) + " (n/a otherwise)")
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
