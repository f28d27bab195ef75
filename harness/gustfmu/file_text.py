"""How values become the text of output files: numbers, CSV and Markdown cells, file names.

Every writer of a CSV or Markdown file, and every writer that names a file after a
variable, goes through these functions:

* :func:`number`: a float as the shortest text that reads back to the same float
  (``0.1``, ``1e+200``, ``inf``, ``nan``), never a type's ``repr`` such as numpy 2's
  ``np.float64(0.1)``.
* :func:`csv_cell` and :func:`csv_text`: a cell of a CSV file and back. Text that a
  spreadsheet would take for a formula (it begins with ``=``, ``+``, ``-``, ``@``, a tab or
  a carriage return and is not a number) gets a leading ``'``, as does text that begins
  with ``'`` (so that reading back is exact); :func:`write_csv` quotes as the ``csv``
  module does.
* :func:`markdown_cell`: text in a Markdown table cell: ``|``, the characters of emphasis,
  code, links and HTML escaped with a backslash, line breaks as spaces.
* :func:`file_stem`: a variable's name in a file name: letters, digits, ``_`` and ``-``
  kept, every other byte (``/``, ``.``, ``%``, a space ...) as ``%XX``, so that a name can
  neither leave the folder (``../x``) nor make folders (``a/b``), and two names never
  give one file.
"""

from __future__ import annotations

import csv
import hashlib
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any
from urllib.parse import quote

import numpy as np

from .output_files import staged_output

__all__ = ["number", "csv_cell", "csv_text", "write_csv", "markdown_cell", "file_stem"]

_FORMULA_START = ("=", "+", "-", "@", "\t", "\r", "'")
_MARKDOWN_SPECIAL = "\\|`*_[]<>#!~"
#: The longest stem :func:`file_stem` gives (bytes): room for a prefix and a suffix in a file name of 255.
_STEM_MAX = 200


def number(value: Any) -> str:
    """``value`` as a float's shortest round-trip text.

    Examples
    --------
    >>> import numpy as np
    >>> number(np.float64(0.1)), number(3), number(1e200), number(float("nan"))
    ('0.1', '3.0', '1e+200', 'nan')
    """
    return repr(float(value))


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return "_" not in text


def csv_cell(value: Any) -> str:
    """The text of one CSV cell: None empty, a bool ``true``/``false``, a number :func:`number`,
    text escaped against formulas (module notes).

    Examples
    --------
    >>> [csv_cell(v) for v in (None, True, 0.5, "-2", "=HYPERLINK(1)", "'quoted", "plain")]
    ['', 'true', '0.5', '-2', "'=HYPERLINK(1)", "''quoted", 'plain']
    """
    if value is None:
        return ""
    if isinstance(value, (bool, np.bool_)):
        return "true" if value else "false"
    if isinstance(value, (int, float, np.number)):
        return number(value)
    text = str(value)
    return "'" + text if text.startswith(_FORMULA_START) and not _is_number(text) else text


def csv_text(cell: str) -> str:
    """The text that :func:`csv_cell` wrote as ``cell`` (a leading ``'`` removed).

    Examples
    --------
    >>> csv_text(csv_cell("=1+1")), csv_text(csv_cell("'x")), csv_text("-2")
    ('=1+1', "'x", '-2')
    """
    return cell[1:] if cell.startswith("'") else cell


def write_csv(path: str | Path, header: Sequence[Any], rows: Iterable[Sequence[Any]]) -> Path:
    """Write a CSV file atomically (:mod:`gustfmu.output_files`), every cell through :func:`csv_cell`."""
    with staged_output(path) as staged, staged.open("w", newline="") as handle:
        writer = csv.writer(handle, lineterminator="\n")
        writer.writerow([csv_cell(name) for name in header])
        writer.writerows([csv_cell(v) for v in row] for row in rows)
    return Path(path)


def markdown_cell(text: Any) -> str:
    """``text`` as the content of a Markdown table cell (module notes).

    Examples
    --------
    >>> markdown_cell("a|b\\nc <img> `x`")
    'a\\\\|b c \\\\<img\\\\> \\\\`x\\\\`'
    """
    out = str(text).replace("\r\n", " ").replace("\r", " ").replace("\n", " ")
    return "".join("\\" + c if c in _MARKDOWN_SPECIAL else c for c in out)


def file_stem(name: str) -> str:
    """A variable's name as the variable part of a file name (module notes).

    A stem longer than 200 bytes is cut, and the digest of the whole name appended.

    Raises
    ------
    ValueError
        If ``name`` is empty.

    Examples
    --------
    >>> file_stem("lift"), file_stem("../../etc/x"), file_stem("der(h)")
    ('lift', '%2E%2E%2F%2E%2E%2Fetc%2Fx', 'der%28h%29')
    """
    if not name:
        raise ValueError("a variable's name is empty: it cannot name a file")
    stem = quote(name, safe="").replace(".", "%2E").replace("~", "%7E")
    if len(stem) > _STEM_MAX:
        stem = stem[:_STEM_MAX - 17] + "-" + hashlib.sha256(name.encode()).hexdigest()[:16]
    return stem
