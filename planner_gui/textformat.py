"""Plain-text output shared by the command line and the ``reproduce`` report."""

from __future__ import annotations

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
