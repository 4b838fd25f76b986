"""Idempotent schema steps for revisions that adopt databases made before migrations existed: create a
table only where it is missing, add only the columns and indexes it lacks."""

from __future__ import annotations

import sqlalchemy as sa
from alembic import op


def ensure_table(table: sa.Table) -> None:
    """Create `table` (with its indexes) where it is missing; otherwise add the columns and indexes it
    lacks. An added column must be nullable or have a server default (the rows already there need a
    value) — anything else is a revision bug and raises."""
    bind = op.get_bind()
    insp = sa.inspect(bind)
    if not insp.has_table(table.name):
        table.create(bind)   # its indexes too
        return
    have = {c["name"] for c in insp.get_columns(table.name)}
    for col in table.columns:
        if col.name in have:
            continue
        if not col.nullable and col.server_default is None:
            raise RuntimeError(f"migration: cannot add NOT NULL column {table.name}.{col.name} without a "
                               "server default to a table that has rows")
        op.add_column(table.name, col._copy())
    have_ix = {ix["name"] for ix in insp.get_indexes(table.name)}
    for ix in table.indexes:
        if ix.name not in have_ix:
            op.create_index(ix.name, table.name, [c.name for c in ix.columns], unique=bool(ix.unique))
