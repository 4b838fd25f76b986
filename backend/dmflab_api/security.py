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
   A remote address whose bearer tokens were refused `auth_fail_limit` times within `auth_fail_window_s`
   gets 429 (Retry-After) for every bearer request until the oldest failure leaves the window; the token
   is then not even looked up, so the limit bounds guesses, not just answers. Requests without a token,
   and accepted ones, do not count. Optionally (`token_rate_per_min`) each user's requests are limited;
5. the browser-safety headers of every answer (`SECURITY_HEADERS`, `csp_for`).
"""

from __future__ import annotations

import asyncio
import ipaddress
import json
import logging
import math
import re
import secrets
from urllib.parse import urlsplit

from . import auth
from .limits import SlidingWindow
from .problems import PROBLEM_BASE, PROBLEM_JSON

log = logging.getLogger("dmflab_api.security")

REQUEST_ID_KEY = "dmflab.request_id"
LOOPBACK_NAMES = ("localhost", "127.0.0.1", "::1")
WILDCARD_BINDS = ("", "0.0.0.0", "::")
UNSAFE_METHODS = frozenset({"POST", "PUT", "PATCH", "DELETE"})
_CLIENT_ID = re.compile(r"^[A-Za-z0-9._-]{8,64}$")
_DEFAULT_PORT = {"http": 80, "https": 443, "ws": 80, "wss": 443}

#: on every answer: no MIME sniffing (a JSON or CSV answer never runs as script or HTML), no Referer
#: leaving the server (URLs carry dataset and job ids), no framing (clickjacking; X-Frame-Options for
#: browsers older than CSP's frame-ancestors)
SECURITY_HEADERS = (
    (b"x-content-type-options", b"nosniff"),
    (b"referrer-policy", b"no-referrer"),
    (b"x-frame-options", b"DENY"),
)
#: the dashboard: its own files only. It has no inline script or <style> (index.html loads ES modules
#: and one stylesheet; its scripts set styles through the CSSOM, `el.style.x = ...`, which CSP does not
#: govern). plotly.js, though, writes `style` attributes (d3's attr("style", ...) on its SVG), which
#: a plain style-src 'self' refuses (the browser tests saw every plot's legend and axes refused):
#: style-src-attr (CSP Level 3) allows inline style *attributes* only — no <style> element, no
#: stylesheet from elsewhere, no script — and an attribute can load nothing the img-src and font-src
#: lists do not allow. plotly also appends one *empty* <style> element and fills it through the CSSOM
#: (insertRule, allowed): the hash of the empty string admits that element and no other content.
#: plotly's image export uses data: and blob: images.
EMPTY_STYLE_HASH = "'sha256-47DEQpj8HBSa+/TImW+5JCeuQeRkm5NMpJWZG3hSuFU='"
CSP_DASHBOARD = (
    f"default-src 'self'; script-src 'self'; style-src 'self' {EMPTY_STYLE_HASH}; style-src-attr 'unsafe-inline'; "
    "img-src 'self' data: blob:; font-src 'self'; connect-src 'self'; object-src 'none'; base-uri 'self'; "
    "form-action 'self'; frame-ancestors 'none'"
)
#: API answers (JSON, CSV) are data, never a document: nothing may load from them
CSP_API = "default-src 'none'; frame-ancestors 'none'; sandbox"
#: FastAPI's /docs page is an inline script loading Swagger UI from a CDN (which this server does not
#: reach offline): only framing is refused there, the page stays what FastAPI makes it
CSP_DOCS = "frame-ancestors 'none'"


def csp_for(path: str) -> bytes:
    """The Content-Security-Policy of an answer at `path` (CSP Level 3, W3C)."""
    if path in ("/docs", "/docs/oauth2-redirect", "/redoc"):
        return CSP_DOCS.encode()
    if path == "/api" or path.startswith("/api/") or path == "/openapi.json":
        return CSP_API.encode()
    return CSP_DASHBOARD.encode()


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
        name, rest = value[1:end], value[end + 1 :]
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
    return (
        path == "/api"
        or path.startswith("/api/")
        or path in ("/openapi.json", "/docs", "/docs/oauth2-redirect", "/redoc")
    )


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
        self.verifier = verifier  # OIDC JWT verifier (auth_oidc.JwtVerifier) or None
        fail_limit = int(getattr(settings, "auth_fail_limit", 0) or 0)
        self.failures = (
            SlidingWindow(fail_limit, float(settings.auth_fail_window_s)) if self.auth_on and fail_limit > 0 else None
        )
        per_min = int(getattr(settings, "token_rate_per_min", 0) or 0)
        self.per_user = SlidingWindow(per_min, 60.0) if self.auth_on and per_min > 0 else None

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
        method = scope.get("method", "GET").upper()
        path = scope.get("path", "")
        fixed = (rid_header, *SECURITY_HEADERS, (b"content-security-policy", csp_for(path)))
        replaced = {h[0] for h in fixed}

        async def send_with_id(msg):
            if msg["type"] == "http.response.start":
                hs = [h for h in msg.get("headers", ()) if h[0].lower() not in replaced]
                msg = {**msg, "headers": [*hs, *fixed]}
            await send(msg)

        async def refuse(status, slug, title, detail, extra_headers=(), **extra):
            if scope["type"] == "websocket":
                await send({"type": "websocket.close", "code": 1008})
                return
            body = problem_body(status, slug, title, detail, rid, **extra)
            await send(
                {
                    "type": "http.response.start",
                    "status": status,
                    "headers": [
                        (b"content-type", PROBLEM_JSON.encode()),
                        (b"content-length", str(len(body)).encode()),
                        *fixed,
                        *extra_headers,
                    ],
                }
            )
            await send({"type": "http.response.body", "body": body})

        # 2. Host
        raw_host = headers.get("host")
        host = split_host(raw_host) if raw_host is not None else None
        if host is None:
            return await refuse(400, "bad-host", "Bad Request", "missing or malformed Host header")
        if not self.policy.host_allowed(host[0]):
            log.warning("refused Host %r (%s %s) id=%s", raw_host[:100], method, path[:200], rid)
            return await refuse(
                421,
                "unknown-host",
                "Misdirected Request",
                f"this server does not answer to the host name {host[0][:100]!r}; "
                "allowed names: the loopback names, the bind address and DMFLAB_ALLOWED_HOSTS",
            )

        # 3. Origin
        origin = headers.get("origin")
        if (
            origin is not None
            and method in UNSAFE_METHODS
            and not self.policy.origin_allowed(origin, host, scope.get("scheme", "http"))
        ):
            log.warning("refused Origin %r on %s %s id=%s", origin[:100], method, path[:200], rid)
            return await refuse(
                403,
                "foreign-origin",
                "Forbidden",
                "a state-changing request from another origin is refused (Origin "
                f"{origin[:100]!r}); allowed: this server's own origin and DMFLAB_CORS_ORIGINS",
            )

        # 4. authentication
        if self.auth_on:
            preflight = (
                method == "OPTIONS"
                and origin is not None
                and "access-control-request-method" in headers
                and bool(self.policy.cors_origins)
            )
            header = headers.get("authorization")
            needs = _needs_auth(method, path) and not preflight
            loop_now = asyncio.get_running_loop().time()
            client = (scope.get("client") or ("unknown", 0))[0]
            if header and needs and self.failures is not None:
                wait = self.failures.retry_after(client, loop_now)
                if wait > 0:
                    ra = str(max(1, math.ceil(wait)))
                    return await refuse(
                        429,
                        "too-many-failed-authentications",
                        "Too Many Requests",
                        f"{self.failures.limit} refused bearer tokens from this address within "
                        f"{self.failures.window_s:g} s; retry in {ra} s",
                        [(b"retry-after", ra.encode())],
                    )
            principal, error = await self._authenticate(scope, header)
            if principal is not None:
                if needs and self.per_user is not None:
                    key = principal.user or ""
                    wait = self.per_user.retry_after(key, loop_now)
                    if wait > 0:
                        ra = str(max(1, math.ceil(wait)))
                        return await refuse(
                            429,
                            "rate-limited",
                            "Too Many Requests",
                            f"more than {self.per_user.limit} requests per minute for user "
                            f"{key!r} (DMFLAB_TOKEN_RATE_PER_MIN); retry in {ra} s",
                            [(b"retry-after", ra.encode())],
                        )
                    self.per_user.record(key, loop_now)
                scope[auth.SCOPE_KEY] = principal
            elif needs:
                if error == "unavailable":
                    return await refuse(
                        503,
                        "auth-unavailable",
                        "Service Unavailable",
                        "the token store cannot be read; retry",
                        [(b"retry-after", b"2")],
                    )
                if error and self.failures is not None:
                    self.failures.record(client, loop_now)
                challenge = 'Bearer realm="dmflab"' + (', error="invalid_token"' if error else "")
                if not error:
                    detail = (
                        "a valid bearer token is required (Authorization: Bearer <token>; "
                        "`dmflab token create --user NAME` makes one)"
                    )
                elif error.startswith("expired "):
                    detail = (
                        f"the bearer token expired at {error.removeprefix('expired ')}; "
                        "ask for a new one (`dmflab token create --user NAME --expires-in 30d`)"
                    )
                    challenge += ', error_description="the token expired"'
                else:
                    detail = "the bearer token is invalid, expired or revoked"
                return await refuse(
                    401, "unauthorized", "Unauthorized", detail, [(b"www-authenticate", challenge.encode())]
                )
        return await self.app(scope, receive, send_with_id)

    async def _authenticate(self, scope, header: str | None):
        """(principal, None) or (None, None: no credentials | "invalid" | "expired <instant>" | "unavailable")."""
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
                return await asyncio.to_thread(auth.check_token, st.store, token)
            except Exception:  # noqa: BLE001 - a database fault is not the client's: 503, details in the log
                log.exception("token lookup failed id=%s", scope.get(REQUEST_ID_KEY))
                return None, "unavailable"
        if self.verifier is not None and token.count(".") == 2:
            p = await asyncio.to_thread(self.verifier.verify, token)
            return (p, None) if p is not None else (None, "invalid")
        return None, "invalid"
