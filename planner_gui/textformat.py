"""Plain-text output shared by the command line and the ``reproduce`` report."""

from __future__ import annotations

import math
from decimal import ROUND_HALF_UP, Decimal
from typing import Sequence


def format_table(headers: Sequence[str], rows: Sequence[Sequence[str]]) -> list[str]:
    """Rows as aligned text: the first column left, the others right-aligned.

    Parameters
    ----------
    headers : sequence of str
        One heading a column.
    rows : sequence of sequences of str
        The cells, each row as long as ``headers``.

    Returns
    -------
    list of str
        The heading line, a line of dashes under each column, then one line a row (no trailing spaces).
    """
    widths = [max(len(str(r[i])) for r in [headers, *rows]) for i in range(len(headers))]

    def line(cells: Sequence[str]) -> str:
        parts = [str(cells[0]).ljust(widths[0])]
        parts += [str(c).rjust(w) for c, w in zip(cells[1:], widths[1:])]
        return "  ".join(parts).rstrip()

    return [line(headers), "  ".join("-" * w for w in widths), *(line(r) for r in rows)]


def metres(value: float, decimals: int = 1) -> str:
    """A length in metres to ``decimals`` places, with thousands separators; "—" when there is none (NaN)."""
    return f"{value:,.{decimals}f}" if math.isfinite(value) else "—"


def percent(share: float) -> str:
    """A share (0–1) as a whole per cent, never rounded up to 100 % or down to 0 % when it is neither."""
    if not math.isfinite(share):
        return "—"
    value = 100.0 * share
    if 99.5 <= value < 100.0:
        return "> 99 %"
    if 0.0 < value < 0.5:
        return "< 1 %"
    return f"{value:.0f} %"


def counted(number: float, singular: str, plural: str | None = None) -> str:
    """``1 sortie``, ``2 sorties``, ``1 flying day``, ``6.5 crew days``: the number (to two places, thousands
    separated) and the noun agreeing with the number as written."""
    text = f"{number:,}" if isinstance(number, int) else f"{number:,.2f}".rstrip("0").rstrip(".")
    return f"{text} {singular if text == '1' else (plural or singular + 's')}"


def ordinal(number: int) -> str:
    """``1st``, ``2nd``, ``3rd``, ``4th`` … ``11th``, ``12th``, ``13th``, ``21st``."""
    if 10 <= number % 100 <= 20:
        return f"{number}th"
    return f"{number}{ {1: 'st', 2: 'nd', 3: 'rd'}.get(number % 10, 'th')}"


RELATIVE_COST_DECIMALS = 3
"""Places of the relative cost (Table 1) wherever it is shown: its usual values are eighths (1.125, 0.625)."""
RELATIVE_COST_NUMBER_FORMAT = "0." + "0" * RELATIVE_COST_DECIMALS
"""The workbook's number format for it: a spreadsheet shows what `relative_cost_text` says."""


def relative_cost_text(value: float) -> str:
    """The relative cost (Graham 1975, Table 1: normal stereo = 1) as the table, the panel, the chart, the
    workbook and the proposal all show it: `RELATIVE_COST_DECIMALS` places, a half rounded away from zero after
    taking 15 significant digits, as a spreadsheet rounds its number format (so 1.125 is 1.125 everywhere and
    1.0625 is 1.063 everywhere, where ``f"{x:.2f}"`` gave 1.12 and Excel's ``0.00`` 1.13); "—" for none."""
    if not math.isfinite(value):
        return "—"
    places = Decimal(1).scaleb(-RELATIVE_COST_DECIMALS)
    return str(Decimal(f"{value:.15g}").quantize(places, rounding=ROUND_HALF_UP))
