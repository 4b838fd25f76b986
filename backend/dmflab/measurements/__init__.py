"""Measurements: the one reader of delimited files (reader.py) and column access for the core (csv.py)."""

from .csv import read_csv_columns, read_table
from .reader import Limits, Table, TextFormat, label_codes, read_delimited

__all__ = ["Limits", "Table", "TextFormat", "label_codes", "read_csv_columns", "read_delimited", "read_table"]
