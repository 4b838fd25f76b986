"""Readers of uploaded measurement files → named float columns with units.

Errors are dmflab.errors.MeasurementError naming the row (1-based line of the file) and the column.
These functions run in worker processes: a 50 MB file must not hold the server's event loop.
"""

from __future__ import annotations

import io
import re
from pathlib import Path

import numpy as np

from dmflab.errors import MeasurementError
from dmflab.measurements.reader import Limits, label_codes, read_delimited

from ..storage.files import write_arrays_atomic, write_bytes_atomic, write_json_atomic

ROLES = ("time", "angle", "torque", "speed")
#: roles each kind of dataset needs (the analyses that use the data read these columns)
REQUIRED_ROLES = {
    "torsion_rig": ("angle", "torque"),
    "order_tracks": ("speed",),
    "time_series": (),
    "dynamic_stiffness": (),
}
#: dataset kinds of earlier servers → today's (the core's measurement kinds); stored rows are read through it
LEGACY_KINDS = {
    "torsion-rig": "torsion_rig",
    "dynamic-stiffness": "dynamic_stiffness",
    "order-track": "order_tracks",
    "time-series": "time_series",
}
_ROLE_GUESS = {
    "time": re.compile(r"^(t|time|zeit|timestamps?)$", re.I),
    "angle": re.compile(r"(angle|twist|winkel|verdrehung)", re.I),
    "torque": re.compile(r"(torque|moment)", re.I),
    "speed": re.compile(r"(speed|drehzahl|rpm|n_)", re.I),
}
_UNIT_IN_NAME = re.compile(r"^\s*(.*?)\s*[\[(]\s*([^\])]*)\s*[\])]\s*$")


class UnsupportedFormat(Exception):
    """The file is of a format this server cannot read (e.g. MDF4 without asammdf)."""


#: default limits of an upload (settings max_csv_columns, max_csv_rows, max_cell_chars)
LIMITS = {"columns": 64, "rows": 2_000_000, "cell": 100}


def read_csv(
    data: bytes,
    *,
    delimiter: str = ",",
    decimal: str = ".",
    unit_row: bool = False,
    limits: dict | None = None,
    labels: dict | None = None,
):
    """(columns, units, arrays) of a delimited text file, read by the core's one reader
    (dmflab.measurements.reader.read_delimited). Header line first; with `unit_row` a second line of
    units; otherwise a unit may be given in the header as `torque [N·m]` or `torque (N·m)`. Empty
    cells are NaN; 'nan'/'inf' texts are rejected. `limits` (LIMITS): most columns, data rows and
    characters per cell — a 1 × 1 000 000 CSV is refused at its header, not stored. A column whose
    first value is not a number holds labels (test ids, signal names): stored as codes 0, 1, … in
    order of appearance, unit "label"; the diagnosis reads the original file for the labels. A dict
    passed as `labels` receives each label column's texts in code order (column -> tuple)."""
    lim = {**LIMITS, **(limits or {})}
    table = read_delimited(
        data,
        delimiter=delimiter,
        decimal=decimal,
        unit_row=unit_row,
        empty_is_nan=True,
        units_in_header=True,
        limits=Limits(columns=lim["columns"], rows=lim["rows"], cell=lim["cell"]),
    )
    units = dict(table.units)
    arrays = {}
    for n in table.names:
        if n in table.text:
            arrays[n], texts = label_codes(table.columns[n])
            if labels is not None:
                labels[n] = texts
            units[n] = units[n] or "label"
        else:
            arrays[n] = table.columns[n]
    return list(table.names), units, arrays


def read_mdf(data: bytes, channels: dict[str, str]):
    """(columns, units, arrays) of the MDF4 channels named in `channels` (role → channel name),
    resampled onto the first channel's time raster; the time column is 'time' [s]."""
    try:
        from asammdf import MDF
    except ModuleNotFoundError:
        raise UnsupportedFormat("reading MDF4 needs the `mdf` extra: pip install 'dmflab[mdf]'") from None
    if not channels:
        raise MeasurementError(
            "an MDF4 file needs `channels`: a JSON mapping of roles (angle, torque, speed, time) to channel names"
        )
    try:
        mdf = MDF(io.BytesIO(data))
    except Exception as exc:  # noqa: BLE001 - asammdf raises many kinds on a corrupt file
        raise MeasurementError(f"not a readable MDF file: {exc}") from None
    with mdf:
        wanted = [c for role, c in channels.items() if role != "time"]
        signals = []
        for name in wanted:
            try:
                signals.append(mdf.get(name))
            except Exception as exc:  # noqa: BLE001 - unknown or ambiguous channel
                raise MeasurementError(f"channel not found or ambiguous: {exc}", column=name) from None
        if not signals:
            raise MeasurementError("no channel besides time named in `channels`")
        t = np.asarray(signals[0].timestamps, dtype=float)
        arrays = {"time": t - t[0] if t.size else t}
        units = {"time": "s"}
        for name, sig in zip(wanted, signals):
            ts = np.asarray(sig.timestamps, dtype=float)
            vals = np.asarray(sig.samples, dtype=float)
            arrays[name] = vals if ts.shape == t.shape and np.array_equal(ts, t) else np.interp(t, ts, vals)
            units[name] = str(getattr(sig, "unit", "") or "")
        return list(arrays), units, arrays


def is_mdf(filename: str | None, head: bytes) -> bool:
    return head.startswith(b"MDF     ") or (filename or "").lower().endswith((".mf4", ".mdf"))


def assign_channels(kind: str, columns: list[str], channels: dict[str, str] | None, fmt: str) -> dict[str, str]:
    """role → column: the given mapping (checked) or guessed from the column names."""
    out: dict[str, str] = {}
    for role, col in (channels or {}).items():
        if role not in ROLES:
            raise MeasurementError(f"unknown role {role!r}; roles: {', '.join(ROLES)}", column=str(col))
        if fmt == "mdf4" and role == "time":
            out["time"] = "time"
            continue
        if col not in columns:
            raise MeasurementError(f"no such column (role {role!r}); columns: {', '.join(columns)}", column=str(col))
        out[role] = col
    for role, pat in _ROLE_GUESS.items():
        if role not in out:
            hit = next((c for c in columns if pat.search(c)), None)
            if hit is not None and hit not in out.values():
                out[role] = hit
    missing = [r for r in REQUIRED_ROLES.get(kind, ()) if r not in out]
    if missing:
        raise MeasurementError(
            f"a {kind} dataset needs column(s) for {', '.join(missing)}; map them with "
            f'channels={{"{missing[0]}": "<column>"}}'
        )
    return out


def read_meta(columns_path) -> dict:
    """The sidecar metadata of a stored dataset ({} when missing), kind in today's vocabulary and the CSV
    options defaulted for datasets stored before they were kept."""
    import json

    try:
        meta = json.loads(Path(columns_path).with_suffix(".meta.json").read_text())
    except (OSError, ValueError):
        meta = {}
    if "kind" in meta:
        meta["kind"] = LEGACY_KINDS.get(meta["kind"], meta["kind"])
    meta.setdefault("delimiter", ",")
    meta.setdefault("decimal", ".")
    meta.setdefault("unit_row", False)
    return meta


MAX_LABELS = 1000  # label texts kept per column in the summary [-]; a longer column keeps its codes only


def source_path(columns_path) -> Path:
    """Where the original upload of a dataset is kept (next to its .npz columns)."""
    return Path(columns_path).with_suffix(".src")


def import_dataset(
    data: bytes,
    filename: str | None,
    *,
    kind: str,
    delimiter: str,
    decimal: str,
    unit_row: bool,
    channels: dict | None,
    out_path: str,
    limits: dict | None = None,
) -> dict | tuple:
    """Parse an upload and store its columns at `out_path` (.npz, atomically). Returns the metadata, or
    ("problem", kind, message) for errors that are not MeasurementErrors."""
    labels: dict = {}
    try:
        if is_mdf(filename, data[:8]):
            fmt = "mdf4"
            columns, units, arrays = read_mdf(data, channels or {})
        else:
            fmt = "csv"
            columns, units, arrays = read_csv(
                data, delimiter=delimiter, decimal=decimal, unit_row=unit_row, limits=limits, labels=labels
            )
        roles = assign_channels(kind, columns, channels, fmt)
    except UnsupportedFormat as exc:
        return ("unsupported", str(exc))
    except MeasurementError as exc:
        return ("measurement", str(exc), exc.row, exc.column)
    nbytes = write_arrays_atomic(Path(out_path), arrays)
    # the file as uploaded: analyses that read a measurement format of their own (the diagnosis);
    # and the columns' units and kind, for jobs that read the columns without the database
    write_bytes_atomic(source_path(out_path), data)
    # delimiter, decimal and unit row: a job re-reading the original (the diagnosis) parses it as uploaded
    write_json_atomic(
        Path(out_path).with_suffix(".meta.json"),
        {
            "kind": kind,
            "columns": columns,
            "units": units,
            "format": fmt,
            "delimiter": delimiter,
            "decimal": decimal,
            "unit_row": bool(unit_row),
        },
    )
    rows = int(next(iter(arrays.values())).size)
    summary = {}
    for n, v in arrays.items():
        fin = v[np.isfinite(v)]
        summary[n] = (
            {"min": float(fin.min()), "max": float(fin.max()), "mean": float(fin.mean())}
            if fin.size
            else {"min": None, "max": None, "mean": None}
        )
        if n in labels:
            # the texts behind a label column's codes, so a picker can name "test A" rather than "#1"
            summary[n]["labels"] = list(labels[n][:MAX_LABELS])
    return {
        "format": fmt,
        "columns": columns,
        "units": units,
        "channels": roles,
        "rows": rows,
        "bytes": nbytes,
        "summary": summary,
    }
