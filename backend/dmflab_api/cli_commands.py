"""`dmflab serve`: registered with the core's CLI when the server extra is installed."""

from __future__ import annotations

import sys

from dmflab.cli import register

from . import token_cli  # noqa: F401  (registers `dmflab token`)


def _serve_args(p):
    p.add_argument("--host", default="127.0.0.1", help="interface to listen on (default 127.0.0.1)")
    p.add_argument("--port", type=int, default=8000, help="TCP port (default 8000)")
    p.add_argument("--log-level", default="info", choices=["critical", "error", "warning", "info", "debug"])
    p.add_argument("--auth", choices=["none", "token"], default=None,
                   help="token: every route but /api/health needs 'Authorization: Bearer <token>' "
                        "(default: DMFLAB_AUTH, else none; required off loopback)")
    p.add_argument("--insecure", action="store_true",
                   help="allow a non-loopback --host without authentication (anyone reaching the port can read "
                        "and delete everything)")


def serve_settings(args, env=None):
    """The server's settings for `dmflab serve`: DMFLAB_* variables, --auth, the bind address, and the
    refusal to listen beyond loopback without authentication unless told --insecure (or DMFLAB_INSECURE=1)."""
    import os

    from .security import is_loopback
    from .settings import Settings

    env = dict(os.environ if env is None else env)
    try:
        settings = Settings.from_env(env)
        settings = settings.with_(bind_host=args.host, **({"auth": args.auth} if args.auth else {}))
    except ValueError as exc:
        print(f"dmflab serve: error: {exc}", file=sys.stderr)
        raise SystemExit(2) from None
    if settings.oidc_jwks and settings.auth_on and not (settings.oidc_issuer and settings.oidc_audience):
        print("dmflab serve: error: DMFLAB_OIDC_JWKS needs DMFLAB_OIDC_ISSUER and DMFLAB_OIDC_AUDIENCE",
              file=sys.stderr)
        raise SystemExit(2)
    if settings.oidc_jwks and not settings.auth_on:
        print("dmflab serve: warning: DMFLAB_OIDC_JWKS is ignored: authentication is off (--auth token)",
              file=sys.stderr)
    insecure = args.insecure or env.get("DMFLAB_INSECURE", "").strip().lower() in ("1", "true", "yes")
    # in a container the server must listen on 0.0.0.0; who reaches it is decided where the port is
    # published, which the deployment states in DMFLAB_PUBLISHED_HOST (docker/compose.yaml)
    exposed = env.get("DMFLAB_PUBLISHED_HOST", "").strip() or args.host
    if not is_loopback(exposed) and not settings.auth_on:
        if not insecure:
            where = f"--host {args.host}" if exposed == args.host else f"DMFLAB_PUBLISHED_HOST={exposed}"
            print(f"dmflab serve: error: {where} is reachable from other machines and authentication "
                  "is off: start with --auth token (create a token with `dmflab token create --user NAME`), or "
                  "pass --insecure to serve everyone without authentication", file=sys.stderr)
            raise SystemExit(2)
        print(f"dmflab serve: warning: serving {exposed} WITHOUT authentication (--insecure): anyone reaching "
              "the port can read and delete everything", file=sys.stderr)
    return settings


def uvicorn_limits(settings) -> dict:
    """Connection limits of `dmflab serve` (docs/api.md, "Limits"): beyond limit_concurrency open
    connections and tasks uvicorn answers 503 at once; a keep-alive connection idle for
    timeout_keep_alive seconds is closed; a request's line and headers must arrive within
    header_timeout_s (serving.py); a header block over 64 KiB is refused (h11)."""
    from .serving import header_timeout_protocol

    return {"limit_concurrency": settings.limit_concurrency, "timeout_keep_alive": settings.timeout_keep_alive_s,
            "h11_max_incomplete_event_size": 64 * 1024, "http": header_timeout_protocol(settings.header_timeout_s)}


def _serve_run(args):
    import uvicorn

    from .app import create_app

    # settings come from DMFLAB_* variables; the server listens at once and warms the kernels meanwhile
    # (dmflab.warmup), printing each step, while /api/health says "starting"
    settings = serve_settings(args)

    def progress(line: str) -> None:
        print(f"dmflab serve: {line}", file=sys.stderr, flush=True)

    progress(f"starting on http://{args.host}:{args.port} (another port: --port N; another interface: --host ADDR)")
    app = create_app(settings, warm_in_background=True, progress=progress)
    uvicorn.run(app, host=args.host, port=args.port, log_level=args.log_level, timeout_graceful_shutdown=10,
                **uvicorn_limits(settings))
    return None


register("serve", "run the DMF Lab server and dashboard (default http://127.0.0.1:8000)", _serve_args, _serve_run)
