"""API tokens may expire: `api_tokens.expires` (UTC; NULL: no expiry, what every older token gets).

`dmflab token create --expires-in 30d` sets it; the server refuses a token past it with 401 naming
the instant (docs/security.md).

Revision ID: 0003
Revises: 0002
"""

from __future__ import annotations

import sqlalchemy as sa
from alembic import op

revision = "0003"
down_revision = "0002"
branch_labels = None
depends_on = None


def upgrade() -> None:
    have = {c["name"] for c in sa.inspect(op.get_bind()).get_columns("api_tokens")}
    # a server run without Alembic (SQLite, storage/db.py ADDED_COLUMNS) may have added it already
    if "expires" not in have:
        op.add_column("api_tokens", sa.Column("expires", sa.DateTime(timezone=True), nullable=True))


def downgrade() -> None:
    with op.batch_alter_table("api_tokens") as batch:
        batch.drop_column("expires")
