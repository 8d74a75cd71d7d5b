"""Plain-text output shared by the command line and the ``reproduce`` report."""

from __future__ import annotations

import math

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


def ordinal(number: int) -> str:
    """``1st``, ``2nd``, ``3rd``, ``4th`` … ``11th``, ``12th``, ``13th``, ``21st``."""
    if 10 <= number % 100 <= 20:
        return f"{number}th"
    return f"{number}{ {1: 'st', 2: 'nd', 3: 'rd'}.get(number % 10, 'th')}"
