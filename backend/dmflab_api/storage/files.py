"""Atomic file writes: write a temporary file next to the target, flush it to disk, os.replace it in.
A reader (or a server killed half-way) sees the old file or the new one, never a torn one."""

from __future__ import annotations

import io
import json
import os
import tempfile
from pathlib import Path

import numpy as np


def write_bytes_atomic(path: Path, data: bytes) -> int:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
    return len(data)


def write_json_atomic(path: Path, obj) -> int:
    return write_bytes_atomic(path, json.dumps(obj, allow_nan=False, separators=(",", ":")).encode())


def write_arrays_atomic(path: Path, arrays: dict[str, np.ndarray]) -> int:
    """Columns as an .npz archive (keys are the column names)."""
    buf = io.BytesIO()
    np.savez(buf, **{f"c{i}": np.asarray(v, dtype=float) for i, v in enumerate(arrays.values())},
             __names__=np.array(list(arrays.keys()), dtype=str))
    return write_bytes_atomic(path, buf.getvalue())


def read_arrays(path: Path) -> dict[str, np.ndarray]:
    with np.load(path, allow_pickle=False) as z:
        names = [str(n) for n in z["__names__"]]
        return {n: z[f"c{i}"] for i, n in enumerate(names)}
