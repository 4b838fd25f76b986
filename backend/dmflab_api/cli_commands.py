"""`dmflab serve`: registered with the core's CLI when the server extra is installed."""

from __future__ import annotations

from dmflab.cli import register


def _serve_args(p):
    p.add_argument("--host", default="127.0.0.1", help="interface to listen on (default 127.0.0.1)")
    p.add_argument("--port", type=int, default=8000, help="TCP port (default 8000)")
    p.add_argument("--log-level", default="info", choices=["critical", "error", "warning", "info", "debug"])


def _serve_run(args):
    import uvicorn

    from .app import create_app
    from .settings import Settings

    # kernels are warmed in the app's lifespan (dmflab.warmup); settings come from DMFLAB_* variables
    app = create_app(Settings.from_env())
    uvicorn.run(app, host=args.host, port=args.port, log_level=args.log_level, timeout_graceful_shutdown=10)
    return None


register("serve", "run the DMF Lab server and dashboard (default http://127.0.0.1:8000)", _serve_args, _serve_run)
