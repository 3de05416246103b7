"""Numeric CSV tables: a header of named columns, then rows of finite numbers.

:func:`read_columns` checks the header of a table users bring against the columns it needs
and those it may have, and every cell, naming the line and the column of whatever is
wrong; :func:`csv_text` writes pmwm's own (12 significant digits).
"""

from __future__ import annotations

import csv
import io
import math

import numpy as np

from pmwm_pin.exceptions import InvalidInput


def read_columns(text: str, source: str, required: tuple[str, ...],
                 optional: tuple[str, ...] = (), *, what: str = "table",
                 min_rows: int = 1) -> tuple[list[str], np.ndarray]:
    """The columns of ``text`` (required first, then the optional ones present) and its rows.

    Raises:
        InvalidInput: a missing, unknown or repeated column; a row of another length; a cell
            that is not a finite number (line and column); fewer than ``min_rows`` rows.
    """
    reader = csv.reader(io.StringIO(text))
    header = [h.strip() for h in next(reader, [])]
    _check_header(header, source, required, optional, what)
    kept = list(required) + [c for c in optional if c in header]
    order = [header.index(c) for c in kept]
    rows = []
    for number, row in enumerate(reader, start=2):
        if len(row) != len(header):
            raise InvalidInput(source, f"line {number}: {len(row)} values, the header has "
                               f"{len(header)}")
        rows.append([_number(row[i], source, number, header[i]) for i in order])
    if len(rows) < min_rows:
        raise InvalidInput(source, f"{len(rows)} rows; a {what} needs at least {min_rows}")
    return kept, np.array(rows)


def _check_header(header: list[str], source: str, required, optional, what: str) -> None:
    missing = [c for c in required if c not in header]
    unknown = [c for c in header if c not in required + optional]
    repeated = sorted({c for c in header if header.count(c) > 1})
    for problem, names in (("lacks the columns", missing), ("has unknown columns", unknown),
                           ("repeats the columns", repeated)):
        if names:
            extra = f" (and may have {','.join(optional)})" if optional else ""
            raise InvalidInput(source, f"{problem} {', '.join(names)}; a {what} has the "
                               f"columns {','.join(required)}{extra}")


def _number(text: str, source: str, line: int, column: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise InvalidInput(source, f"line {line}, column {column}: {text!r} is not a "
                           "number") from None
    if not math.isfinite(value):
        raise InvalidInput(source, f"line {line}, column {column}: {text!r} is not finite")
    return value


def read_text(path, what: str) -> str:
    """The UTF-8 text of an input file (:func:`pmwm_pin.support.files.read_input`'s checks)."""
    from pmwm_pin.support.files import read_input

    try:
        return read_input(path, what).decode("utf-8")
    except UnicodeDecodeError:
        raise InvalidInput(what, f"{path} is not UTF-8 text") from None


def check_ranges(values: np.ndarray, lo: np.ndarray, hi: np.ndarray, source: str,
                 columns, *, slack: float = 0.0) -> None:
    """Every cell of ``values`` (N, k) within its column's joint range [lo, hi] (k,).

    ``slack`` widens the ranges (not the range the message gives); ``columns`` names the k
    columns; row r of ``values`` is the file's line r + 2.

    Raises:
        InvalidInput: the first cell outside, by line and column, with the range.
    """
    out = (values < lo - slack) | (values > hi + slack)
    if out.any():
        row, col = map(int, np.argwhere(out)[0])
        raise InvalidInput(source, f"line {row + 2}, column {columns[col]}: "
                           f"{values[row, col]:.9g} is outside the joint's range "
                           f"[{lo[col]:.9g}, {hi[col]:.9g}]")


def check_magnitude(values: np.ndarray, limit: float, source: str, columns,
                    unit: str) -> None:
    """Every cell of ``values`` (N, k) at most ``limit`` in magnitude (``unit`` names its unit).

    Raises:
        InvalidInput: the first cell beyond, by line (row r is line r + 2) and column.
    """
    big = np.abs(values) > limit
    if big.any():
        row, col = map(int, np.argwhere(big)[0])
        raise InvalidInput(source, f"line {row + 2}, column {columns[col]}: "
                           f"{values[row, col]:.6g} is beyond {limit:g} {unit}")


def csv_text(header, rows: np.ndarray) -> str:
    """A table of ``rows`` (N, k) under the ``header``'s k names, 12 significant digits."""
    fmt = ",".join(["%.12g"] * len(header))
    return ",".join(header) + "\n" + "\n".join(fmt % tuple(r) for r in
                                                np.asarray(rows).tolist()) + "\n"
