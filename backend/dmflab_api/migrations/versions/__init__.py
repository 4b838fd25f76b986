"""Revisions of the server schema, oldest first (see the package docstring)."""
