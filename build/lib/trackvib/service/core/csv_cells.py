"""Cells of the CSV exports, safe to open in a spreadsheet (issue 19 item 15).

OWASP, "CSV Injection" (https://owasp.org/www-community/attacks/CSV_Injection): a cell that
starts with ``=``, ``+``, ``-``, ``@``, a tab or a carriage return may be run as a formula by a
spreadsheet; prefixing it with a single quote makes it text. The dashboard's own CSVs
(frontend/js/state/csv.js) follow the same rule; frontend/tests/fixtures/csv-text-cells.json
is the table both are tested against."""

from __future__ import annotations

FORMULA_STARTS = ("=", "+", "-", "@", "\t", "\r")


def text_cell(value: str) -> str:
    """A text cell (an id, a name, a label, a note, a km+m chainage) with a leading ``'`` when
    it starts as a formula would. Only for text: a number (``-1.5`` in a value column) is
    written as it is, never through this function, so it stays a number."""
    return "'" + value if value.startswith(FORMULA_STARTS) else value
