"""Measured data: readers (CSV, MDF4), channels, pulse timing → speed."""
