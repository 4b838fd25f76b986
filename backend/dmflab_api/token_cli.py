"""`dmflab token create|list|revoke`: the server's API tokens, in the database `dmflab serve` uses
(DMFLAB_DATA_DIR / DMFLAB_DATABASE_URL, docs/security.md). A token is printed once, at creation; the
database keeps only its SHA-256 (dmflab_api.auth explains why a fast hash suffices)."""

from __future__ import annotations

import argparse
import json
import sys

from dmflab.cli import register


def _json_flag(p):
    # the parent's --json holds the value unless the sub-command is given its own
    p.add_argument("--json", action="store_true", default=argparse.SUPPRESS, help="print one JSON object on stdout")


def _token_args(p):
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    sub = p.add_subparsers(dest="token_command", required=True, metavar="{create,list,revoke}")
    c = sub.add_parser(
        "create",
        help="create a token for a user and print it (shown once)",
        description="Create an API token for USER and print it on stdout (only its hash is kept).",
    )
    c.add_argument("--user", required=True, help="the user the token acts as (letters, digits, . _ @ + -)")
    c.add_argument("--admin", action="store_true", help="the token sees and manages every user's data")
    c.add_argument("--note", default="", help="what the token is for (shown by `list`)")
    c.add_argument(
        "--expires-in",
        default=None,
        metavar="DURATION",
        help="the token is refused after this long: a number and s, m, h, d or w (30d, 12h); "
        "default: it does not expire",
    )
    _json_flag(c)
    ls = sub.add_parser("list", help="list the tokens (never the tokens themselves)")
    ls.add_argument("--all", action="store_true", help="include revoked tokens")
    _json_flag(ls)
    r = sub.add_parser("revoke", help="revoke a token by its id, or all tokens of a user")
    r.add_argument("token_id", nargs="?", help="the token's id (from `list`)")
    r.add_argument("--user", help="revoke every token of this user instead")
    _json_flag(r)


def _store():
    from .settings import Settings
    from .storage.db import Store

    settings = Settings.from_env()
    settings.data_dir.mkdir(parents=True, exist_ok=True)
    store = Store(settings.resolved_database_url)
    store.create_all()
    return store


def _row(t) -> dict:
    return {
        "id": t.id,
        "user": t.user,
        "admin": bool(t.admin),
        "note": t.note or "",
        "created": t.created.isoformat() if t.created else None,
        "revoked": t.revoked.isoformat() if t.revoked else None,
        "expires": t.expires.isoformat() if getattr(t, "expires", None) else None,
        "expired": bool(getattr(t, "expires", None) and t.expires <= _now()),
    }


def _now():
    import datetime as dt

    return dt.datetime.now(dt.UTC)


def _fail(msg: str):
    print(f"dmflab token: error: {msg}", file=sys.stderr)
    raise SystemExit(2)


def _token_run(args):
    from .auth import check_user, create_token, parse_duration

    cmd = args.token_command
    lifetime = None
    if cmd == "create":
        try:
            check_user(args.user)
            lifetime = parse_duration(args.expires_in) if args.expires_in is not None else None
        except ValueError as exc:
            _fail(str(exc))
    if cmd == "revoke" and (args.token_id is None) == (args.user is None):
        _fail("give a token id or --user NAME (not both)")
    store = _store()
    try:
        if cmd == "create":
            token, row = create_token(store, args.user, admin=args.admin, note=args.note, expires_in=lifetime)
            if args.json:
                print(json.dumps({**_row(row), "token": token}))
            else:
                print(token)
                until = f", expires {row.expires.isoformat(timespec='seconds')}" if row.expires else ""
                print(
                    f"token {row.id} for user {row.user}{' (admin)' if row.admin else ''}{until}: shown only now; "
                    "send it as 'Authorization: Bearer <token>'",
                    file=sys.stderr,
                )
        elif cmd == "list":
            rows = [_row(t) for t in store.list_tokens(include_revoked=args.all)]
            if args.json:
                print(json.dumps({"tokens": rows}))
            else:
                for t in rows:
                    flags = ",".join(
                        f
                        for f, on in (("admin", t["admin"]), ("revoked", t["revoked"]), ("expired", t["expired"]))
                        if on
                    )
                    expires = f"expires {t['expires']}" if t["expires"] else "no expiry"
                    print(f"{t['id']}  {t['user']:24s} {flags or '-':22s} {t['created']}  {expires}  {t['note']}")
                if not rows:
                    print("no tokens", file=sys.stderr)
        else:
            ids = store.revoke_tokens(token_id=args.token_id, user=args.user)
            if not ids:
                _fail(f"no live token {args.token_id!r}" if args.token_id else f"user {args.user!r} has no live token")
            if args.json:
                print(json.dumps({"revoked": ids}))
            else:
                print(f"revoked {len(ids)} token(s): {', '.join(ids)}")
    finally:
        store.dispose()
    return None


register("token", "create, list or revoke API tokens (the server's database, DMFLAB_DATA_DIR)", _token_args, _token_run)
