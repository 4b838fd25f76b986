"""Who is asking: API tokens (and OIDC bearer JWTs when configured), the principal of a request, and the
ownership rule every route applies (docs/security.md).

API tokens are `dmf_` + 43 URL-safe characters (256 random bits from `secrets`). The database keeps only
their SHA-256: a slow password KDF (bcrypt, scrypt, argon2) exists to make guessing a *low-entropy* secret
expensive; a 256-bit random token cannot be guessed or brute-forced from its hash anyway, and a fast hash
lets each request be checked by one indexed lookup instead of a ~100 ms KDF per request.
"""

from __future__ import annotations

import datetime as dt
import hashlib
import re
import secrets
from dataclasses import dataclass

TOKEN_PREFIX = "dmf_"
USER_RE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9._@+-]{0,127}$")
SCOPE_KEY = "dmflab.principal"


@dataclass(frozen=True, slots=True)
class Principal:
    """The user behind a request. `user` None: authentication is off (everything is visible)."""

    user: str | None
    admin: bool = False
    via: str = "none"  # none | token | oidc
    token_id: str | None = None

    @property
    def sees_all(self) -> bool:
        return self.user is None or self.admin

    @property
    def owner(self) -> str | None:
        """What a new object records as its owner."""
        return self.user


ANONYMOUS = Principal(user=None, admin=True, via="none")


def hash_token(token: str) -> str:
    return hashlib.sha256(token.encode("utf-8")).hexdigest()


def new_token() -> str:
    return TOKEN_PREFIX + secrets.token_urlsafe(32)


def check_user(name: str) -> str:
    if not isinstance(name, str) or not USER_RE.match(name):
        raise ValueError(
            f"user {name!r}: 1 to 128 characters of letters, digits and . _ @ + - (starting with a letter or digit)"
        )
    return name


#: the longest lifetime `--expires-in` accepts [s] (ten years: beyond that, say "no expiry")
MAX_LIFETIME_S = 10 * 366 * 86400.0
_DURATION = re.compile(r"^\s*(\d+(?:\.\d+)?)\s*([smhdw])\s*$")
_UNIT_S = {"s": 1.0, "m": 60.0, "h": 3600.0, "d": 86400.0, "w": 7 * 86400.0}


def parse_duration(text: str) -> dt.timedelta:
    """A lifetime such as "30d", "12h", "90m", "2w" or "3600s" (a number and one unit: s, m, h, d, w)."""
    m = _DURATION.match(text or "")
    if not m:
        raise ValueError(f"--expires-in {text!r}: a number and a unit s, m, h, d or w (e.g. 30d, 12h)")
    seconds = float(m.group(1)) * _UNIT_S[m.group(2)]
    if not 0 < seconds <= MAX_LIFETIME_S:
        raise ValueError(f"--expires-in {text!r}: must be more than 0 s and at most 10 years")
    return dt.timedelta(seconds=seconds)


def create_token(
    store, user: str, *, admin: bool = False, note: str = "", expires_in: dt.timedelta | None = None
) -> tuple[str, object]:
    """A new token for `user`: returns (the token, shown once; its stored row). `expires_in`: the token
    is refused from now + expires_in on (None: it does not expire)."""
    check_user(user)
    token = new_token()
    now = dt.datetime.now(dt.UTC)
    expires = now + expires_in if expires_in is not None else None
    row = store.insert_token(
        id=secrets.token_hex(6),
        token_hash=hash_token(token),
        user=user,
        admin=bool(admin),
        note=note or "",
        created=now,
        revoked=None,
        expires=expires,
    )
    return token, row


def check_token(store, token: str, *, now: dt.datetime | None = None) -> tuple[Principal | None, str | None]:
    """(principal, None) for a live API token; else (None, why): "invalid" (unknown, revoked or
    malformed) or "expired <ISO 8601 instant>"."""
    if not token.startswith(TOKEN_PREFIX) or len(token) > 200:
        return None, "invalid"
    row = store.token_by_hash(hash_token(token))
    if row is None:
        return None, "invalid"
    now = now or dt.datetime.now(dt.UTC)
    if row.expires is not None and now >= row.expires:
        return None, "expired " + row.expires.isoformat(timespec="seconds")
    return Principal(user=row.user, admin=bool(row.admin), via="token", token_id=row.id), None


def principal_for_token(store, token: str) -> Principal | None:
    """The principal of a live API token (not revoked, not expired), or None."""
    return check_token(store, token)[0]


def principal(request) -> Principal:
    """The principal the security middleware attached to this request (ANONYMOUS with auth off).
    Fails closed: with auth on, a request that reached a route without one is refused."""
    p = request.scope.get(SCOPE_KEY)
    if p is not None:
        return p
    st = getattr(request.app.state, "dmf", None)
    if st is None or st.settings.auth_on:
        from .problems import ApiProblem

        raise ApiProblem(
            401,
            "unauthorized",
            "Unauthorized",
            "a valid bearer token is required",
            headers={"WWW-Authenticate": 'Bearer realm="dmflab"'},
        )
    return ANONYMOUS


def visible(p: Principal, owner: str | None) -> bool:
    """May `p` see an object owned by `owner`? Objects made with auth off (owner None) are the admin's."""
    return p.sees_all or owner == p.user


def owner_filter(p: Principal) -> str | None:
    """The owner to filter a list by (None: no filter)."""
    return None if p.sees_all else p.user


def dataset_refs(payload, path: str = "body"):
    """(field path, dataset id) of every `dataset` reference in a job's request body."""
    if isinstance(payload, dict):
        for k, v in payload.items():
            if k == "dataset" and isinstance(v, str):
                yield f"{path}.{k}", v
            else:
                yield from dataset_refs(v, f"{path}.{k}")
    elif isinstance(payload, list):
        for i, v in enumerate(payload):
            yield from dataset_refs(v, f"{path}.{i}")


async def check_dataset_refs(request, payload) -> None:
    """With auth on, a job may read only datasets its submitter sees: another user's dataset is refused
    exactly as a dataset that does not exist (422 naming the field), so its existence does not leak."""
    import asyncio

    p = principal(request)
    if p.user is None:
        return
    store = request.app.state.dmf.store
    for field, ds in dataset_refs(payload):
        row = await asyncio.to_thread(store.get_dataset, ds)
        if row is None or not visible(p, row.owner):
            from .problems import field_error

            raise field_error(field, f"no dataset {ds!r} (unknown or deleted; GET /api/datasets lists yours)")
