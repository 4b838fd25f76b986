"""Baseline: the schema of the servers released before migrations — jobs, results, datasets (with the
CSV options and owner columns added since the first release) and API tokens.

A database made by one of those servers is adopted: missing tables are created and missing columns and
indexes added (each added column is nullable or has a server default), nothing present is changed. The
tables are spelled out here, not taken from storage/db.py: a revision must stay what it was when the
models move on.

Revision ID: 0001
Revises: (none)
"""

from __future__ import annotations

import sqlalchemy as sa

from dmflab_api.migrations.helpers import ensure_table

revision = "0001"
down_revision = None
branch_labels = None
depends_on = None

_md = sa.MetaData()
_T = sa.DateTime(timezone=True)   # storage/db.py's UTCDateTime stores through this type

JOBS = sa.Table(
    "jobs", _md,
    sa.Column("id", sa.String(32), primary_key=True),
    sa.Column("kind", sa.String(64), nullable=False, index=True),
    sa.Column("status", sa.String(16), nullable=False, index=True),
    sa.Column("progress", sa.Float, nullable=False),
    sa.Column("message", sa.Text, nullable=False),
    sa.Column("params", sa.JSON, nullable=False),
    sa.Column("error", sa.JSON, nullable=True),
    sa.Column("attempts", sa.Integer, nullable=False),
    sa.Column("created", _T, nullable=False, index=True),
    sa.Column("started", _T, nullable=True),
    sa.Column("finished", _T, nullable=True),
    sa.Column("owner", sa.String(128), nullable=True, index=True),
)
RESULTS = sa.Table(
    "results", _md,
    sa.Column("job_id", sa.String(32), sa.ForeignKey("jobs.id", ondelete="CASCADE"), primary_key=True),
    sa.Column("path", sa.Text, nullable=False),
    sa.Column("bytes", sa.Integer, nullable=False),
    sa.Column("media_type", sa.String(64), nullable=False),
    sa.Column("created", _T, nullable=False),
)
DATASETS = sa.Table(
    "datasets", _md,
    sa.Column("id", sa.String(32), primary_key=True),
    sa.Column("name", sa.String(256), nullable=False),
    sa.Column("kind", sa.String(32), nullable=False),
    sa.Column("format", sa.String(16), nullable=False),
    sa.Column("rows", sa.Integer, nullable=False),
    sa.Column("columns", sa.JSON, nullable=False),
    sa.Column("units", sa.JSON, nullable=False),
    sa.Column("channels", sa.JSON, nullable=False),
    sa.Column("summary", sa.JSON, nullable=False),
    sa.Column("path", sa.Text, nullable=False),
    sa.Column("bytes", sa.Integer, nullable=False),
    sa.Column("created", _T, nullable=False, index=True),
    sa.Column("csv_delimiter", sa.String(1), nullable=False, server_default=","),
    sa.Column("csv_decimal", sa.String(1), nullable=False, server_default="."),
    sa.Column("csv_unit_row", sa.Boolean, nullable=False, server_default=sa.false()),
    sa.Column("owner", sa.String(128), nullable=True, index=True),
)
API_TOKENS = sa.Table(
    "api_tokens", _md,
    sa.Column("id", sa.String(16), primary_key=True),
    sa.Column("token_hash", sa.String(64), nullable=False, unique=True, index=True),
    sa.Column("user", sa.String(128), nullable=False, index=True),
    sa.Column("admin", sa.Boolean, nullable=False, server_default=sa.false()),
    sa.Column("note", sa.Text, nullable=False, server_default=""),
    sa.Column("created", _T, nullable=False),
    sa.Column("revoked", _T, nullable=True),
)


def upgrade() -> None:
    # parents before children: results references jobs
    for table in (JOBS, RESULTS, DATASETS, API_TOKENS):
        ensure_table(table)


def downgrade() -> None:
    raise NotImplementedError("the baseline is not downgraded: it would drop every table")
