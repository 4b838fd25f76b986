"""OIDC bearer tokens: JWTs of an identity provider, checked against its JWKS (docs/security.md).

Configured by DMFLAB_OIDC_JWKS (a file path, or the provider's https jwks_uri), DMFLAB_OIDC_ISSUER and
DMFLAB_OIDC_AUDIENCE (both required: a token minted for another application of the same provider must
not open this one). Only asymmetric signatures are accepted (RS*, PS*, ES*, EdDSA): never `none`, never an
HMAC, whose "secret" an attacker would take from the public key. `exp` is required; 30 s of clock skew
are allowed. The user is the claim DMFLAB_OIDC_USER_CLAIM (default `sub`); DMFLAB_OIDC_ADMIN_CLAIM
`claim=value` makes a token admin when that claim equals or lists the value (e.g. `groups=dmflab-admins`).

Needs the `oidc` extra (PyJWT with cryptography).
"""

from __future__ import annotations

import json
import logging
import threading
import time
import urllib.request
from pathlib import Path

from .auth import Principal

log = logging.getLogger("dmflab_api.security")

ALGORITHMS = ("RS256", "RS384", "RS512", "PS256", "PS384", "PS512", "ES256", "ES384", "ES512", "EdDSA")
LEEWAY_S = 30
JWKS_TTL_S = 600.0          # a fetched JWKS is reused this long
REFETCH_MIN_S = 60.0        # an unknown `kid` triggers a new fetch at most this often


class JwtVerifier:
    def __init__(self, jwks_source: str, *, issuer: str, audience: str, user_claim: str = "sub",
                 admin_claim: str | None = None):
        import jwt  # noqa: F401  (fails early, at start-up, without the oidc extra)

        if not issuer or not audience:
            raise ValueError("OIDC needs DMFLAB_OIDC_ISSUER and DMFLAB_OIDC_AUDIENCE besides DMFLAB_OIDC_JWKS")
        self.source = jwks_source
        self.issuer = issuer
        self.audience = audience
        self.user_claim = user_claim or "sub"
        self.admin_claim = None
        if admin_claim:
            name, sep, value = admin_claim.partition("=")
            if not sep or not name.strip() or not value.strip():
                raise ValueError(f"DMFLAB_OIDC_ADMIN_CLAIM={admin_claim!r}: must be claim=value")
            self.admin_claim = (name.strip(), value.strip())
        self._lock = threading.Lock()
        self._keys: dict | None = None
        self._loaded_at = 0.0
        self._stamp = None
        self._load(force=True)

    @classmethod
    def from_settings(cls, settings) -> "JwtVerifier":
        return cls(settings.oidc_jwks, issuer=settings.oidc_issuer, audience=settings.oidc_audience,
                   user_claim=settings.oidc_user_claim, admin_claim=settings.oidc_admin_claim)

    # ------------------------------------------------------------------------------ keys
    def _is_url(self) -> bool:
        return self.source.startswith(("https://", "http://"))

    def _read(self) -> dict:
        if self._is_url():
            with urllib.request.urlopen(self.source, timeout=5) as r:  # noqa: S310 - the operator's URL
                return json.loads(r.read(1_000_000))
        return json.loads(Path(self.source).read_text())

    def _load(self, *, force: bool = False) -> None:
        import jwt

        with self._lock:
            now = time.monotonic()
            if self._is_url():
                if not force and self._keys is not None and now - self._loaded_at < JWKS_TTL_S:
                    return
                stamp = None
            else:
                stamp = Path(self.source).stat().st_mtime_ns
                if not force and stamp == self._stamp:
                    return
            try:
                data = self._read()
                keys = {}
                for k in jwt.PyJWKSet.from_dict(data).keys:
                    if k.public_key_use in (None, "sig"):
                        keys[k.key_id] = k
            except Exception:
                if self._keys is None:
                    raise
                log.exception("OIDC: the JWKS could not be read again; the old keys stay in use")
                return
            self._keys, self._loaded_at, self._stamp = keys, now, stamp

    def _key(self, kid):
        self._load()
        keys = self._keys or {}
        if kid in keys:
            return keys[kid]
        if kid is None and len(keys) == 1:
            return next(iter(keys.values()))
        if self._is_url() and time.monotonic() - self._loaded_at > REFETCH_MIN_S:
            self._load(force=True)  # the provider rotated its keys
            return (self._keys or {}).get(kid)
        return None

    # ---------------------------------------------------------------------------- verify
    def verify(self, token: str) -> Principal | None:
        """The principal of a valid token, or None (the reason goes to the log)."""
        import jwt

        try:
            header = jwt.get_unverified_header(token)
            alg = header.get("alg")
            if alg not in ALGORITHMS:
                raise jwt.InvalidAlgorithmError(f"algorithm {alg!r} is not accepted")
            key = self._key(header.get("kid"))
            if key is None:
                raise jwt.InvalidKeyError(f"no key {header.get('kid')!r} in the JWKS")
            declared = (getattr(key, "_jwk_data", None) or {}).get("alg")
            if declared and declared != alg:
                # a key published for one algorithm is not used with another
                raise jwt.InvalidAlgorithmError(f"key {key.key_id!r} is for {declared}")
            claims = jwt.decode(token, key.key, algorithms=[alg], audience=self.audience, issuer=self.issuer,
                                leeway=LEEWAY_S, options={"require": ["exp", "iss", "aud"]})
        except Exception as exc:  # noqa: BLE001 - every failure is a refusal
            log.info("OIDC token refused: %s: %s", type(exc).__name__, str(exc)[:200])
            return None
        user = claims.get(self.user_claim)
        if not isinstance(user, str) or not user or len(user) > 128 or not user.isprintable():
            log.info("OIDC token refused: claim %r is not a usable user name", self.user_claim)
            return None
        admin = False
        if self.admin_claim:
            name, value = self.admin_claim
            got = claims.get(name)
            admin = got == value or (isinstance(got, list) and value in got)
        return Principal(user=user, admin=admin, via="oidc")
