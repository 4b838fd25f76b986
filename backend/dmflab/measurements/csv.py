"""CSV readers with explicit delimiter and decimal (German-locale files: ';' and ',')."""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path

import numpy as np

from ..errors import MeasurementError


def read_table(
    source,
    *,
    delimiter: str = ",",
    decimal: str = ".",
    unit_row: bool = False,
    required: list[str] | None = None,
    numeric: list[str] | None = None,
    max_rows: int = 5_000_000,
):
    """Read a CSV (path, text or file object) into {column: values}.

    delimiter and decimal are explicit (csv.Sniffer guesses German files wrongly); with unit_row the
    second line holds units, returned as `units`. Columns named in `numeric` must parse as finite
    floats; errors name the row (1-based, counting the header) and the column. Other columns stay
    strings. Returns (columns, units)."""
    if delimiter not in (",", ";", "\t", "|", " "):
        raise MeasurementError(f"unsupported delimiter {delimiter!r}")
    if decimal not in (".", ","):
        raise MeasurementError(f"unsupported decimal separator {decimal!r}")
    if delimiter == decimal:
        raise MeasurementError("delimiter and decimal separator must differ")
    if isinstance(source, (str, Path)) and (isinstance(source, Path) or "\n" not in str(source)):
        text = Path(source).read_text(encoding="utf-8-sig")
    elif isinstance(source, str):
        text = source
    else:
        raw = source.read()
        text = raw.decode("utf-8-sig") if isinstance(raw, bytes) else raw
    reader = csv.reader(io.StringIO(text), delimiter=delimiter)
    try:
        header = [h.strip() for h in next(reader)]
    except StopIteration:
        raise MeasurementError("the file is empty", row=1) from None
    if len(set(header)) != len(header):
        dup = sorted({h for h in header if header.count(h) > 1})
        raise MeasurementError(f"duplicate column names {dup}", row=1)
    units = {}
    first_data_row = 2
    if unit_row:
        try:
            urow = next(reader)
        except StopIteration:
            raise MeasurementError("the unit row is missing", row=2) from None
        units = {h: u.strip() for h, u in zip(header, urow)}
        first_data_row = 3
    missing = [c for c in (required or []) if c not in header]
    if missing:
        raise MeasurementError(f"missing column(s) {missing}; the header has {header}", row=1)
    numeric = set(numeric or [])
    cols: dict[str, list] = {h: [] for h in header}
    n = 0
    for i, row in enumerate(reader, start=first_data_row):
        if not row or all(not c.strip() for c in row):
            continue
        if len(row) != len(header):
            raise MeasurementError(f"has {len(row)} fields, the header has {len(header)}", row=i)
        n += 1
        if n > max_rows:
            raise MeasurementError(f"more than {max_rows} rows", row=i)
        for h, cell in zip(header, row):
            cell = cell.strip()
            if h in numeric:
                txt = cell.replace(decimal, ".") if decimal == "," else cell
                try:
                    v = float(txt)
                except ValueError:
                    raise MeasurementError(f"{cell!r} is not a number", row=i, column=h) from None
                if not math.isfinite(v):
                    raise MeasurementError(f"{cell!r} is not finite", row=i, column=h)
                cols[h].append(v)
            else:
                cols[h].append(cell)
    if n == 0:
        raise MeasurementError("no data rows", row=first_data_row)
    out = {h: (np.asarray(v, dtype=float) if h in numeric else v) for h, v in cols.items()}
    return out, units


def read_csv_columns(path, names: list[str], **kw) -> dict[str, np.ndarray]:
    """The numeric columns `names` of a CSV file."""
    cols, _ = read_table(path, required=names, numeric=names, **kw)
    return {n: cols[n] for n in names}
