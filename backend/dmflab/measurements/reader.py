"""The one reader of delimited measurement files (CSV, German-locale ';' / decimal-comma files).

Uploads (dmflab_api.datasets.readers), the diagnosis (dmflab.diagnosis.measurements) and the CLI
(dmflab.measurements.csv) all read through `read_delimited`. The delimiter, the decimal mark and
whether a unit row follows the header are explicit (`TextFormat`): csv.Sniffer guesses German files
wrongly, and a stored dataset keeps its format so that it is re-read exactly as it was uploaded.

Two paths, one set of rules:

- fast: numpy's C parser (`numpy.loadtxt`) reads every numeric column at once, after vectorised
  checks of what it would let through differently (field counts per line, cell lengths, non-finite
  values, quotes, thousands separators);
- slow: the csv module cell by cell. It runs only when the fast path refuses a file, and either
  reads it (empty cells as NaN, quoted fields, '1.234,5') or raises the MeasurementError that names
  the row (1-based line of the file, the header is row 1) and the column.

Values are returned as read, in the file's units; the units (from a unit row, or `name [unit]`
headers) are returned beside them for the caller to convert.
"""

from __future__ import annotations

import csv
import io
import math
import re
from collections.abc import Collection
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

import numpy as np
import numpy.typing as npt

from ..errors import MeasurementError

DELIMITERS = (",", ";", "\t", "|", " ")
DECIMALS = (".", ",")
_UNIT_IN_NAME = re.compile(r"^\s*(.*?)\s*[\[(]\s*([^\])]*)\s*[\])]\s*$")

Source = str | Path | bytes | IO[str] | IO[bytes]


@dataclass(frozen=True, slots=True)
class TextFormat:
    """How a delimited file is written: field delimiter, decimal mark, unit row after the header."""

    delimiter: str = ","
    decimal: str = "."
    unit_row: bool = False

    def __post_init__(self) -> None:
        if self.delimiter not in DELIMITERS:
            shown = ", ".join(repr(d) for d in DELIMITERS)
            raise MeasurementError(f"unsupported delimiter {self.delimiter!r}; use one of {shown}")
        if self.decimal not in DECIMALS:
            raise MeasurementError(f"unsupported decimal separator {self.decimal!r}; use '.' or ','")
        if self.delimiter == self.decimal:
            raise MeasurementError(
                f"delimiter and decimal mark are both {self.delimiter!r}: the delimiter and decimal separator must differ"
            )

    def as_dict(self) -> dict[str, Any]:
        return {"delimiter": self.delimiter, "decimal": self.decimal, "unit_row": self.unit_row}


@dataclass(frozen=True, slots=True)
class Limits:
    """Size limits of one file: columns, data rows, characters of one cell (header names included)."""

    columns: int = 10_000
    rows: int = 5_000_000
    cell: int = 10_000


@dataclass(frozen=True)
class Table:
    """A delimited file read into columns.

    `columns[name]` is a float64 array for numeric columns and an array of stripped strings for text
    columns (`text`); `units[name]` is "" where the file gives none."""

    names: tuple[str, ...]
    units: dict[str, str]
    columns: dict[str, npt.NDArray[Any]]
    text: tuple[str, ...]
    format: TextFormat
    first_row: int  # line of the first data row (2, or 3 after a unit row)
    fast: bool = field(default=True, compare=False)  # read by the numpy path (else the csv module's)

    @property
    def rows(self) -> int:
        return int(next(iter(self.columns.values())).size) if self.columns else 0


def decode(data: bytes) -> str:
    """UTF-8 (with or without BOM), else Windows-1252 (what German Excel writes)."""
    for enc in ("utf-8-sig", "cp1252"):
        try:
            return data.decode(enc)
        except UnicodeDecodeError:
            continue
    raise MeasurementError("the file is neither UTF-8 nor Windows-1252 text", row=1)


def source_text(source: Source) -> str:
    """The text of `source`: bytes, a file object, text with a newline, or a path."""
    if isinstance(source, bytes):
        return decode(source)
    if isinstance(source, Path) or (isinstance(source, str) and source and "\n" not in source):
        try:
            return decode(Path(source).read_bytes())
        except OSError as exc:
            raise MeasurementError(f"cannot read {source}: {exc.strerror or exc}") from None
    if isinstance(source, str):
        return source
    raw = source.read()
    return decode(raw) if isinstance(raw, bytes) else raw


def is_label(s: str) -> bool:
    """Text with a letter that is no number ('T01', 'secondary.speed'; not '1,5', 'nan' or '1e3')."""
    if not re.search(r"[A-Za-z_]", s):
        return False
    try:
        float(s)
        return False
    except ValueError:
        return True


def read_delimited(
    source: Source,
    *,
    delimiter: str = ",",
    decimal: str = ".",
    unit_row: bool = False,
    text_columns: Collection[str] | None = None,
    required: Collection[str] = (),
    units_in_header: bool = True,
    empty_is_nan: bool = True,
    limits: Limits | None = None,
) -> Table:
    """Read a delimited measurement file into named columns.

    Header line first; with `unit_row` a second line of units; otherwise (`units_in_header`) a unit
    may be written in the header as `torque [N·m]` or `torque (N·m)`. `text_columns` are kept as
    strings; None: a column whose first data value is text with a letter ('T01') is a text column,
    every other column numeric. Numeric cells must be finite numbers (with `decimal`; '1.234,5' when
    the decimal mark is ','); an empty numeric cell is NaN if `empty_is_nan`, else an error. Blank
    lines are skipped. Errors: MeasurementError naming the row and, where there is one, the column."""
    fmt = TextFormat(delimiter=delimiter, decimal=decimal, unit_row=unit_row)
    lim = limits or Limits()
    text = source_text(source)
    names, units, body, first_row = _header(text, fmt, lim, units_in_header)
    missing = [c for c in required if c not in names]
    if missing:
        raise MeasurementError(f"missing column(s) {missing}; the header has {list(names)}", row=1)
    part = _Body(names, units, body, _text_columns(names, body, fmt, text_columns), first_row)
    table = _fast(part, fmt, lim)
    if table is None:
        table = _slow(part, fmt, lim, empty_is_nan)
    return table


@dataclass(frozen=True)
class _Body:
    """The file after its header: what both parsers read."""

    names: tuple[str, ...]
    units: dict[str, str]
    body: str  # the data lines as text
    text_columns: frozenset[str]
    first_row: int  # 1-based file line of the first data line (errors name file lines)


# ---------------------------------------------------------------------------------------------- header


def _header(
    text: str, fmt: TextFormat, lim: Limits, units_in_header: bool
) -> tuple[tuple[str, ...], dict[str, str], str, int]:
    """(names, units, the text after the header and unit row, line of the first data row)."""
    if not text.strip():
        raise MeasurementError("the file is empty", row=1)
    head, body = _split_line(text)
    try:
        header = next(csv.reader([head], delimiter=fmt.delimiter))
    except (csv.Error, StopIteration) as exc:
        raise MeasurementError(f"unreadable header: {exc}", row=1) from None
    if len(header) > lim.columns:
        raise MeasurementError(
            f"{len(header)} columns; at most {lim.columns} are accepted", row=1, column=f"#{lim.columns + 1}"
        )
    names: list[str] = []
    units: dict[str, str] = {}
    for j, raw in enumerate(header):
        h = raw.strip()
        if len(h) > lim.cell or any(ord(c) < 32 or ord(c) == 127 for c in h):
            raise MeasurementError(
                f"column name longer than {lim.cell} characters or with control characters", row=1, column=f"#{j + 1}"
            )
        m = _UNIT_IN_NAME.match(h) if units_in_header else None
        name, unit = (m.group(1), m.group(2)) if m and m.group(1) else (h, "")
        if not name:
            raise MeasurementError(f"column {j + 1} has no name", row=1, column=f"#{j + 1}")
        if name in units:
            raise MeasurementError(f"duplicate column name {name!r}", row=1, column=name)
        names.append(name)
        units[name] = unit
    if len(names) == 1 and any(d in header[0] for d in ",;\t" if d != fmt.delimiter):
        raise MeasurementError(
            f"only one column with delimiter {fmt.delimiter!r}; the header looks delimited "
            "differently (set the delimiter option)",
            row=1,
            column=names[0],
        )
    first_row = 2
    if fmt.unit_row:
        if not body.strip("\r\n"):
            raise MeasurementError("unit row expected but the file ends (the unit row is missing)", row=2)
        uline, body = _split_line(body)
        urow = next(csv.reader([uline], delimiter=fmt.delimiter), [])
        if len(urow) != len(names):
            raise MeasurementError(f"unit row has {len(urow)} fields, the header {len(names)}", row=2)
        for n, u in zip(names, urow):
            units[n] = u.strip().strip("[]()")
        first_row = 3
    return tuple(names), units, body, first_row


def _split_line(text: str) -> tuple[str, str]:
    """(first line without its line end, the rest)."""
    i = text.find("\n")
    if i < 0:
        return text.rstrip("\r"), ""
    return text[:i].rstrip("\r"), text[i + 1 :]


def _text_columns(names: tuple[str, ...], body: str, fmt: TextFormat, given: Collection[str] | None) -> frozenset[str]:
    if given is not None:
        return frozenset(n for n in names if n in given)
    # the first data line decides: a cell that is text with a letter makes its column a text column
    for line in body.split("\n", 64):
        if line.strip() and any(c.strip() for c in line.split(fmt.delimiter)):
            try:
                cells = next(csv.reader([line.rstrip("\r")], delimiter=fmt.delimiter))
            except csv.Error:
                return frozenset()
            return frozenset(
                n for n, c in zip(names, cells) if c.strip() and is_label(_number_text(c.strip(), fmt.decimal))
            )
    return frozenset()


def _number_text(s: str, decimal: str) -> str:
    if decimal == ",":
        if "." in s and "," in s:
            s = s.replace(".", "")  # 1.234,5: '.' groups thousands
        s = s.replace(",", ".")
    return s


# ---------------------------------------------------------------------------------------------- fast path


def _fast(part: _Body, fmt: TextFormat, lim: Limits) -> Table | None:
    """numpy's parser, or None when the file needs the csv module (quotes, empty cells, thousands
    separators, a bad row to name)."""
    names, units, body, text_set, first_row = part.names, part.units, part.body, part.text_columns, part.first_row
    delim = fmt.delimiter
    if '"' in body:
        return None
    if "\r" in body:
        body = body.replace("\r\n", "\n").replace("\r", "\n")
    ncol = len(names)
    raw = np.frombuffer(body.encode("utf-8"), dtype=np.uint8)
    if raw.size == 0:
        return None
    is_nl = raw == 10
    is_delim = raw == ord(delim)
    ends = np.flatnonzero(is_nl)
    if raw[-1] != 10:
        ends = np.append(ends, raw.size)
    starts = np.concatenate(([0], ends[:-1] + 1))
    n_rows = int(np.count_nonzero(ends > starts))  # numpy skips empty lines, as the csv path does
    if n_rows == 0 or n_rows > lim.rows:
        return None
    # the longest cell: the longest run between delimiters and line ends
    bounds = np.flatnonzero(is_nl | is_delim)
    if int(np.diff(bounds, prepend=-1, append=raw.size).max()) - 1 > lim.cell:
        return None
    if text_set:
        # numpy checks the field count of every line only when it reads all columns; with text
        # columns read apart, count the delimiters of every non-empty line here
        count = np.concatenate(([0], np.cumsum(is_delim, dtype=np.int64)))
        per_line = count[ends] - count[starts]
        if np.any(per_line[ends > starts] != ncol - 1):
            return None
    num_idx = [j for j, n in enumerate(names) if n not in text_set]
    txt_idx = [j for j, n in enumerate(names) if n in text_set]
    columns: dict[str, npt.NDArray[Any]] = {}
    if num_idx:
        # decimal ',': the delimiter is not ',', so every ',' is a decimal mark (text columns are read
        # from the original below); a cell '1.234,5' becomes '1.234.5', which numpy refuses and the
        # csv path reads as 1234.5
        num_body = body.replace(",", ".") if fmt.decimal == "," else body
        # all columns numeric: no usecols, so numpy itself refuses a line with another field count
        usecols = num_idx if text_set else None
        try:
            arr = np.loadtxt(
                io.StringIO(num_body), delimiter=delim, comments=None, usecols=usecols, dtype=np.float64, ndmin=2
            )
        except ValueError:
            return None
        if arr.shape != (n_rows, len(num_idx)) or not np.all(np.isfinite(arr)):
            return None
        for k, j in enumerate(num_idx):
            columns[names[j]] = np.ascontiguousarray(arr[:, k])
    if txt_idx:
        try:
            sarr = np.loadtxt(io.StringIO(body), delimiter=delim, comments=None, usecols=txt_idx, dtype=str, ndmin=2)
        except ValueError:
            return None
        if sarr.shape[0] != n_rows:
            return None
        for k, j in enumerate(txt_idx):
            columns[names[j]] = np.char.strip(sarr[:, k])
    ordered = {n: columns[n] for n in names}
    return Table(
        names=names,
        units=units,
        columns=ordered,
        text=tuple(n for n in names if n in text_set),
        format=fmt,
        first_row=first_row,
        fast=True,
    )


# ---------------------------------------------------------------------------------------------- slow path


def _slow(part: _Body, fmt: TextFormat, lim: Limits, empty_is_nan: bool) -> Table:
    """The csv module, cell by cell: reads what the fast path refuses, or names the bad row and column."""
    names, units, body, text_set, first_row = part.names, part.units, part.body, part.text_columns, part.first_row
    ncol = len(names)
    is_text = [n in text_set for n in names]
    cols: list[list[Any]] = [[] for _ in names]
    reader = csv.reader(io.StringIO(body, newline=""), delimiter=fmt.delimiter)
    line = first_row - 1
    n_rows = 0
    try:
        for line, fields in enumerate(reader, start=first_row):
            if not fields or all(not f.strip() for f in fields):
                continue
            n_rows += 1
            if n_rows > lim.rows:
                raise MeasurementError(f"more than {lim.rows} data rows", row=line)
            for j, f in enumerate(fields):
                if len(f) > lim.cell:
                    raise MeasurementError(
                        f"cell of {len(f)} characters; at most {lim.cell} are accepted",
                        row=line,
                        column=names[j] if j < ncol else f"#{j + 1}",
                    )
            if len(fields) != ncol:
                raise MeasurementError(
                    f"{len(fields)} fields, the header has {ncol}",
                    row=line,
                    column=names[min(len(fields), ncol) - 1] if len(fields) < ncol else None,
                )
            for j, f in enumerate(fields):
                cell = f.strip()
                if is_text[j]:
                    cols[j].append(cell)
                    continue
                if not cell and empty_is_nan:
                    cols[j].append(math.nan)
                    continue
                try:
                    v = float(_number_text(cell, fmt.decimal))
                except ValueError:
                    hint = " (decimal mark is '.', set decimal=',')" if "," in cell and fmt.decimal == "." else ""
                    raise MeasurementError(f"not a number: {cell!r}{hint}", row=line, column=names[j]) from None
                if not math.isfinite(v):
                    raise MeasurementError(f"not a finite number: {cell!r}", row=line, column=names[j])
                cols[j].append(v)
    except csv.Error as exc:
        raise MeasurementError(f"unreadable line: {exc}", row=line + 1) from None
    if n_rows == 0:
        raise MeasurementError("no data rows", row=first_row)
    columns = {
        n: (np.asarray(c, dtype=str) if is_text[j] else np.asarray(c, dtype=np.float64))
        for j, (n, c) in enumerate(zip(names, cols))
    }
    return Table(
        names=names,
        units=units,
        columns=columns,
        text=tuple(n for n in names if n in text_set),
        format=fmt,
        first_row=first_row,
        fast=False,
    )


def label_codes(values: npt.NDArray[Any]) -> tuple[npt.NDArray[np.float64], tuple[str, ...]]:
    """Codes 0, 1, … of a text column in order of first appearance, and the labels they stand for."""
    uniq, first, inverse = np.unique(values, return_index=True, return_inverse=True)
    order = np.argsort(first, kind="stable")
    rank = np.empty(order.size, dtype=np.int64)
    rank[order] = np.arange(order.size)
    return rank[inverse].astype(np.float64), tuple(str(u) for u in uniq[order])
