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
from ..project.schema import BID_FIELD
from ..project.table import COLUMNS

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
    if key in BID_FIELD:  # the bid's texts (currency, client, …)
        return BID_FIELD[key].label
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
