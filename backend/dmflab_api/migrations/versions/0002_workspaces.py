"""Workspaces: the dashboard's saved state per owner (name, state JSON and its size).

Servers between the baseline and this revision created the table without migrations; it is then
adopted as it is (created only where missing).

Revision ID: 0002
Revises: 0001
"""

from __future__ import annotations

import sqlalchemy as sa
from alembic import op

from dmflab_api.migrations.helpers import ensure_table

revision = "0002"
down_revision = "0001"
branch_labels = None
depends_on = None

_T = sa.DateTime(timezone=True)

WORKSPACES = sa.Table(
    "workspaces", sa.MetaData(),
    sa.Column("id", sa.String(32), primary_key=True),
    sa.Column("name", sa.String(256), nullable=False),
    sa.Column("state", sa.JSON, nullable=False),
    sa.Column("bytes", sa.Integer, nullable=False),
    sa.Column("created", _T, nullable=False, index=True),
    sa.Column("updated", _T, nullable=False),
    sa.Column("owner", sa.String(128), nullable=True, index=True),
)


def upgrade() -> None:
    ensure_table(WORKSPACES)


def downgrade() -> None:
    op.drop_table("workspaces")
