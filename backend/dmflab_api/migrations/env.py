"""Alembic environment: run the revisions on the connection `Store` hands over (config attribute
"connection"); offline SQL generation is not offered (the server migrates its own database)."""

from __future__ import annotations

from alembic import context

from dmflab_api.storage.db import Base

connection = context.config.attributes.get("connection")
if connection is None:
    raise RuntimeError("dmflab migrations run through Store.create_all() (or with a connection in "
                       "Config.attributes['connection']); offline mode is not supported")

context.configure(connection=connection, target_metadata=Base.metadata,
                  # SQLite alters a table by copying it: later revisions use op.batch_alter_table
                  render_as_batch=connection.dialect.name == "sqlite",
                  transaction_per_migration=False)
with context.begin_transaction():
    context.run_migrations()
