"""Alembic schema migrations of the server database (docs/api.md, "Database").

`Store.create_all()` runs them at start-up (`alembic upgrade head` on the server's own connection), so
there is no alembic.ini to keep: a database made by an earlier server — before migrations existed, with
or without the columns added since — is adopted by the first revision, which creates what is missing
and leaves what is there. Each later revision is an ordinary, hand-written Alembic script under
versions/ (`NNNN_<what>.py`, `down_revision` the previous one); tests/api/test_migrations.py fails when
the models in storage/db.py and the head of this chain disagree."""
