"""Column access to delimited files for the core (diagnosis, CLI) through the one reader
(dmflab.measurements.reader): explicit delimiter and decimal (German-locale files: ';' and ',')."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from .reader import Limits, Source, read_delimited


def read_table(
    source: Source,
    *,
    delimiter: str = ",",
    decimal: str = ".",
    unit_row: bool = False,
    required: Sequence[str] | None = None,
    numeric: Sequence[str] | None = None,
    max_rows: int = 5_000_000,
) -> tuple[dict[str, Any], dict[str, str]]:
    """Read a CSV (path, text, bytes or file object) into ({column: values}, {column: unit}).

    Columns named in `numeric` must parse as finite floats (float64 arrays; an empty cell is an
    error); the other columns stay strings (lists of the stripped cells). With `unit_row` the second
    line holds the units. Errors name the row (1-based, counting the header) and the column."""
    names_numeric = set(numeric or ())
    # text columns are every column not asked for as a number; the header decides which exist
    table = read_delimited(
        source,
        delimiter=delimiter,
        decimal=decimal,
        unit_row=unit_row,
        text_columns=_AllBut(names_numeric),
        required=list(required or ()),
        units_in_header=False,
        empty_is_nan=False,
        limits=Limits(rows=max_rows),
    )
    cols: dict[str, Any] = {
        n: (v if n in names_numeric else [str(s) for s in v.tolist()]) for n, v in table.columns.items()
    }
    return cols, dict(table.units)


def read_csv_columns(path: Source, names: list[str], **kw: Any) -> dict[str, npt.NDArray[np.float64]]:
    """The numeric columns `names` of a CSV file."""
    cols, _ = read_table(path, required=names, numeric=names, **kw)
    return {n: cols[n] for n in names}


class _AllBut(frozenset[str]):
    """Membership of every name except the given ones (the text columns of a table)."""

    def __contains__(self, name: object) -> bool:
        return not super().__contains__(name)
