"""Persistence: metadata in SQL (SQLite by default, PostgreSQL through the same code), arrays and large
results in files written atomically under the data directory."""

from .db import Store  # noqa: F401
