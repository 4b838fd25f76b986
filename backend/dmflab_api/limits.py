"""Input limits checked before anything is stored: names (length, control characters) and the storage
quota (docs/api.md, "Limits"). The CSV's width, rows and cells are checked by its reader
(datasets/readers.py) before the columns are written."""

from __future__ import annotations

import asyncio
import unicodedata

from .problems import ApiProblem, field_error

MAX_NAME_CHARS = 200


def name_rule(value: str | None, max_chars: int = MAX_NAME_CHARS) -> str | None:
    """The rule a dataset or file name breaks, or None: at most `max_chars` characters, no NUL or other
    control character (Unicode category C*: also DEL, the C1 range, bidi overrides' format chars)."""
    if value is None:
        return None
    if len(value) > max_chars:
        return f"must have at most {max_chars} characters (has {len(value)})"
    for i, ch in enumerate(value):
        if unicodedata.category(ch) in ("Cc", "Cf", "Cs", "Co", "Cn"):
            return f"must not contain control characters (U+{ord(ch):04X} at character {i + 1})"
    return None


def check_name(field: str, value: str | None) -> None:
    rule = name_rule(value)
    if rule is not None:
        raise field_error(field, rule)


async def check_quota(st, incoming: int, owner: str | None = None) -> None:
    """413 quota-exceeded when the user's stored bytes plus `incoming` pass settings.quota_mb."""
    quota = int(getattr(st.settings, "quota_mb", 0) or 0) * 1024 * 1024
    if quota <= 0:
        return
    used = await asyncio.to_thread(st.store.usage_bytes, owner)
    if used + incoming > quota:
        raise ApiProblem(
            413,
            "quota-exceeded",
            "Storage quota exceeded",
            f"{used} bytes stored and {incoming} more would pass the quota of {quota} bytes; "
            "delete datasets or jobs first",
            errors=[{"field": "body", "rule": f"quota {quota} bytes"}],
            used_bytes=used,
            quota_bytes=quota,
        )


def check_csv_width(data: bytes, delimiter: str, max_columns: int) -> None:
    """422 at once for a CSV whose first line has more than `max_columns` fields: counted on the raw
    bytes in the server (a 1 × 1 000 000 file is refused in milliseconds, before the parsing worker
    gets it). Quoted delimiters can only make the count high by the quoted ones; the reader checks
    the parsed header exactly."""
    end = data.find(b"\n", 0, 64 * 1024 * 1024)
    first = data if end < 0 else data[:end]
    n = first.count(delimiter.encode()) + 1
    if n > max_columns and first.count(b'"') == 0:
        rule = f"{n} columns; at most {max_columns} are accepted"
        raise ApiProblem(
            422,
            "malformed-measurement",
            "Malformed measurement file",
            f"row 1: {rule}",
            errors=[{"field": "body.file", "rule": rule, "row": 1, "column": f"#{max_columns + 1}"}],
        )


class SlidingWindow:
    """At most `limit` events per key in any `window_s` seconds (a sliding log of event times).

    `retry_after(key, now)` is 0 while the key may have another event, else the seconds until its
    oldest event leaves the window. Memory is bounded: at most `max_keys` keys are kept (the least
    recently active go first) and each keeps at most `limit` times. Single-threaded use (the event
    loop); `now` is a monotonic clock [s]."""

    def __init__(self, limit: int, window_s: float, *, max_keys: int = 10_000):
        if limit < 1 or not window_s > 0:
            raise ValueError(f"SlidingWindow: limit {limit} must be >= 1 and window_s {window_s} > 0")
        self.limit = int(limit)
        self.window_s = float(window_s)
        self.max_keys = int(max_keys)
        self._log: dict[str, list[float]] = {}

    def _recent(self, key: str, now: float) -> list[float]:
        times = self._log.get(key)
        if not times:
            return []
        cut = now - self.window_s
        while times and times[0] <= cut:
            times.pop(0)
        if not times:
            del self._log[key]
        return times

    def retry_after(self, key: str, now: float) -> float:
        times = self._recent(key, now)
        if len(times) < self.limit:
            return 0.0
        return max(0.0, times[0] + self.window_s - now)

    def record(self, key: str, now: float) -> None:
        times = self._recent(key, now)
        if not times:
            if len(self._log) >= self.max_keys:
                # dicts keep insertion order: drop the key whose log was started first
                self._log.pop(next(iter(self._log)))
            times = self._log[key] = []
        times.append(now)
        del times[: -self.limit]
