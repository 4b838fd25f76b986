"""Browser safety and authentication as one pure ASGI middleware, outermost in the stack
(docs/security.md). In order, for every HTTP request:

1. a correlation id (`X-Request-ID`) for the logs and every answer;
2. the Host allow-list: a Host the server does not know answers 421 (a DNS-rebinding page sends its
   own name as Host: `attacker.example` resolving to 127.0.0.1 must not reach the API);
3. the Origin check: a state-changing request (POST, PUT, PATCH, DELETE) whose Origin is neither the
   server itself nor a configured CORS origin answers 403 (a page elsewhere cannot post a form or an
   upload here); requests without Origin (curl, the CLI, scripts) pass;
4. authentication (when on): `Authorization: Bearer <token>` with an API token or an OIDC JWT; without a
   valid one, 401 with `WWW-Authenticate: Bearer` on everything but GET /api/health and the dashboard's
   static files (which hold no data). The principal goes into the scope for the routes' ownership rule.
"""

from __future__ import annotations

import asyncio
import ipaddress
import json
import logging
import re
import secrets
from urllib.parse import urlsplit

from . import auth
from .problems import PROBLEM_BASE, PROBLEM_JSON

log = logging.getLogger("dmflab_api.security")

REQUEST_ID_KEY = "dmflab.request_id"
LOOPBACK_NAMES = ("localhost", "127.0.0.1", "::1")
WILDCARD_BINDS = ("", "0.0.0.0", "::")
UNSAFE_METHODS = frozenset({"POST", "PUT", "PATCH", "DELETE"})
_CLIENT_ID = re.compile(r"^[A-Za-z0-9._-]{8,64}$")
_DEFAULT_PORT = {"http": 80, "https": 443, "ws": 80, "wss": 443}


def is_loopback(host: str | None) -> bool:
    """Is this bind address loopback-only? ("localhost", 127.0.0.0/8, ::1)."""
    if host is None:
        return True
    h = host.strip().strip("[]").lower()
    if h == "localhost":
        return True
    try:
        return ipaddress.ip_address(h).is_loopback
    except ValueError:
        return False


def split_host(value: str) -> tuple[str, int | None] | None:
    """A Host header as (lower-case name without brackets, port or None); None if malformed."""
    value = value.strip().lower()
    if not value or any(c in value for c in "/?#@ \t\\"):
        return None
    if value.startswith("["):
        end = value.find("]")
        if end < 0:
            return None
        name, rest = value[1:end], value[end + 1:]
        if rest and not rest.startswith(":"):
            return None
        port = rest[1:] if rest else None
    else:
        name, _, port = value.partition(":")
        port = port if _ else None
    if not name:
        return None
    if port is not None:
        if not port.isdigit() or not 0 < int(port) < 65536:
            return None
        return name.rstrip("."), int(port)
    return name.rstrip("."), None


def _is_ip(name: str) -> bool:
    try:
        ipaddress.ip_address(name)
        return True
    except ValueError:
        return False


class HostPolicy:
    """Which Host names this server answers to, and which Origins may change state."""

    def __init__(self, settings):
        bind = (settings.bind_host or "").strip().strip("[]").lower()
        names = set(LOOPBACK_NAMES)
        names.update(h.strip("[]") for h in settings.allowed_hosts)
        if bind and bind not in WILDCARD_BINDS:
            names.add(bind)
        self.any_host = "*" in names
        self.names = frozenset(n for n in names if n != "*")
        # bound to every interface: the machine's addresses are reached as IP literals, which a
        # DNS-rebinding page cannot produce (it needs a name it controls)
        self.ip_literals = bind in WILDCARD_BINDS and settings.bind_host is not None
        self.cors_origins = frozenset(o.lower() for o in settings.cors_origins)

    def host_allowed(self, name: str) -> bool:
        if self.any_host or name in self.names:
            return True
        if name.startswith("[") or ":" in name:
            name = name.strip("[]")
        return self.ip_literals and _is_ip(name)

    def origin_allowed(self, origin: str, host: tuple[str, int | None] | None, scheme: str) -> bool:
        o = origin.strip().lower().rstrip("/")
        if o in self.cors_origins:
            return True
        if o == "null" or host is None:
            return False
        try:
            parts = urlsplit(o)
            oport = parts.port or _DEFAULT_PORT.get(parts.scheme)
        except ValueError:
            return False
        oname = (parts.hostname or "").rstrip(".")
        if parts.scheme not in ("http", "https") or not oname:
            return False
        hname, hport = host
        hport = hport or _DEFAULT_PORT.get(scheme)
        # the same server under any of its names (localhost vs 127.0.0.1, same port); a page served by
        # another port of the same machine is another origin
        if oport != hport and not (hport == _DEFAULT_PORT.get(scheme) and oport == _DEFAULT_PORT.get(parts.scheme)):
            return False
        return oname == hname or oname in self.names


def _needs_auth(method: str, path: str) -> bool:
    if path == "/api/health" and method in ("GET", "HEAD"):
        return False
    return path == "/api" or path.startswith("/api/") or path in ("/openapi.json", "/docs", "/docs/oauth2-redirect",
                                                                   "/redoc")


def problem_body(status: int, slug: str, title: str, detail: str, request_id: str | None, **extra) -> bytes:
    body = {"type": PROBLEM_BASE + slug, "title": title, "status": status, "detail": detail, **extra}
    if request_id:
        body["request_id"] = request_id
    return json.dumps(body).encode()


class SecurityMiddleware:
    def __init__(self, app, *, settings, verifier=None):
        self.app = app
        self.settings = settings
        self.policy = HostPolicy(settings)
        self.auth_on = settings.auth_on
        self.verifier = verifier          # OIDC JWT verifier (auth_oidc.JwtVerifier) or None

    async def __call__(self, scope, receive, send):
        if scope["type"] not in ("http", "websocket"):
            return await self.app(scope, receive, send)
        headers = {}
        for k, v in scope.get("headers", ()):
            headers.setdefault(k.decode("latin-1").lower(), v.decode("latin-1"))
        rid = headers.get("x-request-id", "")
        rid = rid if _CLIENT_ID.match(rid) else secrets.token_hex(8)
        scope[REQUEST_ID_KEY] = rid
        rid_header = (b"x-request-id", rid.encode())

        async def send_with_id(msg):
            if msg["type"] == "http.response.start":
                hs = [h for h in msg.get("headers", ()) if h[0].lower() != b"x-request-id"]
                msg = {**msg, "headers": [*hs, rid_header]}
            await send(msg)

        async def refuse(status, slug, title, detail, extra_headers=(), **extra):
            if scope["type"] == "websocket":
                await send({"type": "websocket.close", "code": 1008})
                return
            body = problem_body(status, slug, title, detail, rid, **extra)
            await send({"type": "http.response.start", "status": status,
                        "headers": [(b"content-type", PROBLEM_JSON.encode()), (b"content-length", str(len(body)).encode()),
                                    rid_header, *extra_headers]})
            await send({"type": "http.response.body", "body": body})

        method = scope.get("method", "GET").upper()
        path = scope.get("path", "")

        # 2. Host
        raw_host = headers.get("host")
        host = split_host(raw_host) if raw_host is not None else None
        if host is None:
            return await refuse(400, "bad-host", "Bad Request", "missing or malformed Host header")
        if not self.policy.host_allowed(host[0]):
            log.warning("refused Host %r (%s %s) id=%s", raw_host[:100], method, path[:200], rid)
            return await refuse(421, "unknown-host", "Misdirected Request",
                                f"this server does not answer to the host name {host[0][:100]!r}; "
                                "allowed names: the loopback names, the bind address and DMFLAB_ALLOWED_HOSTS")

        # 3. Origin
        origin = headers.get("origin")
        if origin is not None and method in UNSAFE_METHODS and not self.policy.origin_allowed(
                origin, host, scope.get("scheme", "http")):
            log.warning("refused Origin %r on %s %s id=%s", origin[:100], method, path[:200], rid)
            return await refuse(403, "foreign-origin", "Forbidden",
                                "a state-changing request from another origin is refused (Origin "
                                f"{origin[:100]!r}); allowed: this server's own origin and DMFLAB_CORS_ORIGINS")

        # 4. authentication
        if self.auth_on:
            preflight = (method == "OPTIONS" and origin is not None and "access-control-request-method" in headers
                         and bool(self.policy.cors_origins))
            principal, error = await self._authenticate(scope, headers.get("authorization"))
            if principal is not None:
                scope[auth.SCOPE_KEY] = principal
            elif _needs_auth(method, path) and not preflight:
                if error == "unavailable":
                    return await refuse(503, "auth-unavailable", "Service Unavailable",
                                        "the token store cannot be read; retry", [(b"retry-after", b"2")])
                challenge = 'Bearer realm="dmflab"' + (', error="invalid_token"' if error else "")
                return await refuse(401, "unauthorized", "Unauthorized",
                                    "a valid bearer token is required (Authorization: Bearer <token>; "
                                    "`dmflab token create --user NAME` makes one)" if not error else
                                    "the bearer token is invalid, expired or revoked",
                                    [(b"www-authenticate", challenge.encode())])
        return await self.app(scope, receive, send_with_id)

    async def _authenticate(self, scope, header: str | None):
        """(principal, None) or (None, None: no credentials | "invalid" | "unavailable")."""
        if not header:
            return None, None
        scheme, _, token = header.strip().partition(" ")
        token = token.strip()
        if scheme.lower() != "bearer" or not token:
            return None, "invalid"
        if token.startswith(auth.TOKEN_PREFIX):
            st = scope["app"].state.dmf
            if st.store is None:
                return None, "unavailable"
            try:
                p = await asyncio.to_thread(auth.principal_for_token, st.store, token)
            except Exception:  # noqa: BLE001 - a database fault is not the client's: 503, details in the log
                log.exception("token lookup failed id=%s", scope.get(REQUEST_ID_KEY))
                return None, "unavailable"
            return (p, None) if p is not None else (None, "invalid")
        if self.verifier is not None and token.count(".") == 2:
            p = await asyncio.to_thread(self.verifier.verify, token)
            return (p, None) if p is not None else (None, "invalid")
        return None, "invalid"
