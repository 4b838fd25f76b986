"""OIDC bearer JWTs (optional part): checked against a JWKS file made here with a
locally generated key (no identity provider, no network). Valid tokens sign in (user from `sub`, admin
from a group claim); expired ones, other audiences or issuers, unknown keys, `none` and HMAC tokens
signed with the public key (algorithm confusion) are refused."""

from __future__ import annotations

import json
import time

import pytest
from fastapi.testclient import TestClient

jwt = pytest.importorskip("jwt", reason="the oidc extra (PyJWT with cryptography) is not installed")
pytest.importorskip("cryptography")

from cryptography.hazmat.primitives import serialization  # noqa: E402
from cryptography.hazmat.primitives.asymmetric import ec, rsa  # noqa: E402

from dmflab_api.app import create_app  # noqa: E402
from dmflab_api.settings import Settings  # noqa: E402

from .conftest import assert_problem  # noqa: E402

ISS, AUD = "https://idp.example.test/realms/dmf", "dmflab"
CSV = b"time_s,twist_deg,torque_Nm\n0,0,0\n0.1,1,10\n0.2,2,20\n"


@pytest.fixture(scope="module")
def idp(tmp_path_factory):
    d = tmp_path_factory.mktemp("idp")
    rsa_key = rsa.generate_private_key(public_exponent=65537, key_size=2048)
    ec_key = ec.generate_private_key(ec.SECP256R1())
    jwk_rsa = json.loads(jwt.algorithms.RSAAlgorithm.to_jwk(rsa_key.public_key()))
    jwk_ec = json.loads(jwt.algorithms.ECAlgorithm.to_jwk(ec_key.public_key()))
    jwks = {"keys": [{**jwk_rsa, "kid": "rsa1", "use": "sig", "alg": "RS256"}, {**jwk_ec, "kid": "ec1", "use": "sig"}]}
    path = d / "jwks.json"
    path.write_text(json.dumps(jwks))
    other = rsa.generate_private_key(public_exponent=65537, key_size=2048)
    return {"jwks": path, "rsa": rsa_key, "ec": ec_key, "other": other}


def make(idp, *, key="rsa", kid="rsa1", alg="RS256", **claims):
    now = int(time.time())
    body = {"iss": ISS, "aud": AUD, "sub": "u-alice", "iat": now, "exp": now + 300, **claims}
    body = {k: v for k, v in body.items() if v is not None}
    return jwt.encode(body, idp[key], algorithm=alg, headers={"kid": kid})


@pytest.fixture(scope="module")
def oidc_client(idp, tmp_path_factory):
    s = Settings(
        data_dir=tmp_path_factory.mktemp("oidc"),
        workers=1,
        analysis_workers=1,
        warmup=False,
        auth="token",
        oidc_jwks=str(idp["jwks"]),
        oidc_issuer=ISS,
        oidc_audience=AUD,
        oidc_admin_claim="groups=dmflab-admins",
        # the bad-token cases below are more than the default 10 refusals per address and
        # minute, whose 429 is test_token_limits.py's subject, not this module's
        auth_fail_limit=0,
    )
    with TestClient(create_app(s), base_url="http://127.0.0.1") as c:
        yield c


def bearer(t):
    return {"Authorization": f"Bearer {t}"}


def test_valid_tokens_sign_in(oidc_client, idp):
    me = oidc_client.get("/api/whoami", headers=bearer(make(idp))).json()
    assert me == {"auth": "token", "user": "u-alice", "admin": False, "via": "oidc"}
    ec_tok = make(idp, key="ec", kid="ec1", alg="ES256", sub="u-bob", groups=["staff", "dmflab-admins"])
    me = oidc_client.get("/api/whoami", headers=bearer(ec_tok)).json()
    assert me["user"] == "u-bob" and me["admin"] is True


def test_oidc_users_are_isolated(oidc_client, idp):
    alice, bob = bearer(make(idp)), bearer(make(idp, sub="u-carol"))
    r = oidc_client.post("/api/datasets", files={"file": ("m.csv", CSV, "text/csv")}, headers=alice)
    assert r.status_code == 201, r.text
    assert oidc_client.get(r.headers["location"], headers=alice).status_code == 200
    assert_problem(oidc_client.get(r.headers["location"], headers=bob), 404)


@pytest.mark.parametrize(
    "case",
    [
        "expired",
        "audience",
        "issuer",
        "no-exp",
        "unknown-kid",
        "foreign-key",
        "wrong-alg-for-key",
        "none",
        "hmac-confusion",
        "garbage",
        "empty-sub",
    ],
)
def test_bad_tokens_are_refused(oidc_client, idp, case):
    now = int(time.time())
    if case == "expired":
        t = make(idp, exp=now - 120, iat=now - 600)
    elif case == "audience":
        t = make(idp, aud="another-app")
    elif case == "issuer":
        t = make(idp, iss="https://evil.example.test")
    elif case == "no-exp":
        t = make(idp, exp=None)
    elif case == "unknown-kid":
        t = make(idp, kid="nope")
    elif case == "foreign-key":
        t = make(idp, key="other")
    elif case == "wrong-alg-for-key":
        t = make(idp, alg="PS256")
    elif case == "none":
        t = jwt.encode(
            {"iss": ISS, "aud": AUD, "sub": "root", "exp": now + 300}, None, algorithm="none", headers={"kid": "rsa1"}
        )
    elif case == "hmac-confusion":
        pem = (
            idp["rsa"]
            .public_key()
            .public_bytes(serialization.Encoding.PEM, serialization.PublicFormat.SubjectPublicKeyInfo)
        )
        import base64
        import hashlib
        import hmac

        def b64(b):
            return base64.urlsafe_b64encode(b).rstrip(b"=")

        head = b64(json.dumps({"alg": "HS256", "kid": "rsa1", "typ": "JWT"}).encode())
        body = b64(json.dumps({"iss": ISS, "aud": AUD, "sub": "root", "exp": now + 300}).encode())
        sig = b64(hmac.new(pem, head + b"." + body, hashlib.sha256).digest())
        t = (head + b"." + body + b"." + sig).decode()
    elif case == "garbage":
        t = "eyJhbGciOiJSUzI1NiJ9.bm90IGpzb24.c2ln"
    else:
        t = make(idp, sub="")
    r = oidc_client.get("/api/whoami", headers=bearer(t))
    assert_problem(r, 401)
    assert "invalid_token" in r.headers["www-authenticate"]


def test_oidc_configuration_is_checked(idp, tmp_path):
    from dmflab_api.auth_oidc import JwtVerifier

    with pytest.raises(ValueError, match="ISSUER"):
        JwtVerifier(str(idp["jwks"]), issuer="", audience=AUD)
    with pytest.raises(ValueError, match="claim=value"):
        JwtVerifier(str(idp["jwks"]), issuer=ISS, audience=AUD, admin_claim="groups")
    s = Settings.from_env(
        {
            "DMFLAB_AUTH": "token",
            "DMFLAB_OIDC_JWKS": str(idp["jwks"]),
            "DMFLAB_OIDC_ISSUER": ISS,
            "DMFLAB_OIDC_AUDIENCE": AUD,
            "DMFLAB_OIDC_ADMIN_CLAIM": "roles=admin",
        }
    )
    v = JwtVerifier.from_settings(s)
    assert v.verify(make(idp, roles=["admin"])).admin and not v.verify(make(idp)).admin
