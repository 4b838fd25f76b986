"""The one measurement reader (dmflab.measurements.reader): the numpy fast path and the csv slow path
read the same values under the same rules; the slow path names the failing row and column.

The values are checked against an independent parse (Python's float of each formatted cell)."""

from __future__ import annotations

import io

import numpy as np
import pytest

from dmflab.errors import MeasurementError
from dmflab.measurements import Limits, label_codes, read_csv_columns, read_delimited, read_table
from dmflab.measurements import reader as R


def _csv(values: np.ndarray, names, *, delimiter=",", decimal=".", fmt="%.9g", unit_row=None) -> str:
    lines = [delimiter.join(names)]
    if unit_row:
        lines.append(delimiter.join(unit_row))
    for row in values:
        cells = [fmt % v for v in row]
        if decimal == ",":
            cells = [c.replace(".", ",") for c in cells]
        lines.append(delimiter.join(cells))
    return "\n".join(lines) + "\n"


@pytest.fixture(scope="module")
def values():
    return np.random.default_rng(7).normal(size=(300, 4)) * np.array([1e-3, 1.0, 1e3, 1e6])


@pytest.mark.parametrize("delimiter, decimal", [(",", "."), (";", ","), ("\t", "."), ("|", ",")])
def test_fast_path_reads_what_float_reads(values, delimiter, decimal):
    text = _csv(values, ["a", "b", "c", "d"], delimiter=delimiter, decimal=decimal)
    t = read_delimited(text, delimiter=delimiter, decimal=decimal)
    assert t.fast and t.rows == 300 and t.names == ("a", "b", "c", "d")
    expected = np.array([[float(f"{v:.9g}") for v in row] for row in values])
    for j, n in enumerate(t.names):
        assert np.array_equal(t.columns[n], expected[:, j])  # bit for bit: both are correctly rounded


def test_fast_and_slow_paths_agree(values):
    text = _csv(values, ["a", "b", "c", "d"], delimiter=";", decimal=",", unit_row=["s", "[°]", "N·m", "(rpm)"])
    fast = read_delimited(text.encode("cp1252"), delimiter=";", decimal=",", unit_row=True)
    names, units, body, first = R._header(text, fast.format, Limits(), True)
    slow = R._slow(R._Body(names, units, body, frozenset(), first), fast.format, Limits(), True)
    assert fast.fast and not slow.fast
    assert fast.units == {"a": "s", "b": "°", "c": "N·m", "d": "rpm"} and fast.first_row == 3
    for n in fast.names:
        assert np.array_equal(fast.columns[n], slow.columns[n])


def test_windows_line_ends_and_blank_lines_and_header_units():
    t = read_delimited(b"time [s],torque (N\xb7m)\r\n0,1.5\r\n\r\n1,2.5\r\n")
    assert t.fast and t.units == {"time": "s", "torque": "N·m"}  # b"\xb7" is '·' in Windows-1252
    assert t.columns["time"].tolist() == [0.0, 1.0] and t.columns["torque"].tolist() == [1.5, 2.5]


def test_text_columns_and_label_codes_in_order_of_appearance():
    text = "test_id;x\nT2;1,5\nT1;2\nT2;3\nT3;4\n"
    t = read_delimited(text, delimiter=";", decimal=",")
    assert t.fast and t.text == ("test_id",)
    codes, labels = label_codes(t.columns["test_id"])
    assert codes.tolist() == [0.0, 1.0, 0.0, 2.0] and labels == ("T2", "T1", "T3")
    assert t.columns["x"].tolist() == [1.5, 2.0, 3.0, 4.0]


def test_slow_path_reads_what_numpy_refuses():
    """Empty cells (NaN), quoted fields and '1.234,5' with a decimal comma."""
    t = read_delimited('x;y\n"1.234,5";2\n3;\n', delimiter=";", decimal=",")
    assert not t.fast
    assert t.columns["x"].tolist() == [1234.5, 3.0] and t.columns["y"][0] == 2.0 and np.isnan(t.columns["y"][1])


@pytest.mark.parametrize(
    "text, row, column, message",
    [
        ("x,y\n1,2\n3,abc\n", 3, "y", "not a number: 'abc'"),
        ("x,y\n1,2\n3,1,5\n", 3, None, "3 fields, the header has 2"),
        ("x,y\n1,2\n3\n", 3, "x", "1 fields, the header has 2"),
        ("x,y\n1,2\n4,inf\n", 3, "y", "not a finite number: 'inf'"),
        ("x,y\n1,nan\n", 2, "y", "not a finite number: 'nan'"),
        ("x,y\n1,2.5\n1,2,5\n", 3, None, "3 fields"),
        ("x;y\n1;2,5\n", 2, "y", "set decimal=','"),
        ("x,y\n", 2, None, "no data rows"),
        ("x,x\n1,2\n", 1, "x", "duplicate column name"),
        ("x,,z\n1,2,3\n", 1, "#2", "has no name"),
    ],
)
def test_errors_name_row_and_column(text, row, column, message):
    delimiter = ";" if text.startswith("x;") else ","
    with pytest.raises(MeasurementError, match=message.replace("(", r"\(").replace(")", r"\)")) as ei:
        read_delimited(text, delimiter=delimiter)
    assert (ei.value.row, ei.value.column) == (row, column)


def test_limits_rows_and_cells():
    text = "x\n" + "\n".join(str(i) for i in range(10)) + "\n"
    with pytest.raises(MeasurementError, match="more than 5 data rows") as ei:
        read_delimited(text, limits=Limits(rows=5))
    assert ei.value.row == 7  # the sixth data row is line 7
    with pytest.raises(MeasurementError, match="cell of 12 characters; at most 8") as ei:
        read_delimited("x,y\n1,2\n1.0000000001,2\n", limits=Limits(cell=8))
    assert (ei.value.row, ei.value.column) == (3, "x")


def test_format_options_are_checked():
    with pytest.raises(MeasurementError, match="must differ"):
        read_delimited("x;y\n1;2\n", delimiter=",", decimal=",")
    with pytest.raises(MeasurementError, match="unsupported delimiter ':'"):
        read_delimited("x:y\n1:2\n", delimiter=":")
    with pytest.raises(MeasurementError, match="only one column with delimiter ','"):
        read_delimited("x;y\n1;2\n")


def test_core_table_and_cli_columns(tmp_path, values):
    """read_table (diagnosis) keeps non-numeric columns as strings and refuses empty numeric cells;
    read_csv_columns (CLI) reads a file by path."""
    cols, units = read_table("id,x\nA,1\nB,2\n", numeric=["x"])
    assert cols["id"] == ["A", "B"] and cols["x"].tolist() == [1.0, 2.0] and units == {"id": "", "x": ""}
    with pytest.raises(MeasurementError, match="not a number: ''") as ei:
        read_table("id,x\nA,1\nB,\n", numeric=["x"])
    assert (ei.value.row, ei.value.column) == (3, "x")
    with pytest.raises(MeasurementError, match=r"missing column\(s\) \['y'\]"):
        read_table("id,x\nA,1\n", required=["y"])
    path = tmp_path / "m.csv"
    path.write_text(_csv(values, ["a", "b", "c", "d"]))
    got = read_csv_columns(path, ["b", "d"])
    ref = np.loadtxt(io.StringIO(path.read_text()), delimiter=",", skiprows=1)
    assert np.array_equal(got["b"], ref[:, 1]) and np.array_equal(got["d"], ref[:, 3])
