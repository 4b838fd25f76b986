"""The app factory. Routers first, the static dashboard last (its catch-all must not shadow /api)."""

from __future__ import annotations

import asyncio
import logging
import time
from collections.abc import Callable
from contextlib import asynccontextmanager
from pathlib import Path

from fastapi import FastAPI
from fastapi.openapi.utils import get_openapi

import dmflab

from . import handlers
from .jobs.executors import IsolatedPool, make_job_executor
from .jobs.manager import JobManager
from .lanes import CostModel, Lane
from .middleware import BodyLimitMiddleware
from .routes import analyses, datasets, diagnosis, health, jobs, presets, session, workspaces
from .routes.common import AppState
from .security import SecurityMiddleware
from .settings import Settings
from .static import DashboardFiles, placeholder_index
from .storage.db import Store

log = logging.getLogger("dmflab_api")

DESCRIPTION = """DMF Lab: dual mass flywheel torsional dynamics over HTTP (contract: docs/api.md).

Engineering units at the edge, the unit in the field name (`speed_rpm`, `amplitude_deg`, `frequency_Hz`,
`duration_s`, `torque_Nm`); preset parameters in their own unit (GET /api/presets). Every error is an
RFC 9457 `application/problem+json` naming the field and the rule."""


def create_app(
    settings: Settings | None = None,
    *,
    warm_in_background: bool = False,
    progress: Callable[[str], None] | None = None,
    warmup: Callable[[], float] | None = None,
) -> FastAPI:
    """The DMF Lab app. `settings` default to the environment (Settings.from_env()).

    warm_in_background: serve at once and load the compiled kernels meanwhile (`dmflab serve`); else the
    start-up waits for them (in-process use and tests: the first request is fast). `progress` receives a
    line of text at each warm-up step; `warmup` replaces dmflab.warmup (returns its seconds)."""
    settings = settings or Settings.from_env()
    st = AppState(settings=settings)
    warm = warmup or dmflab.warmup
    say = progress or (lambda line: log.info("%s", line))

    @asynccontextmanager
    async def lifespan(app: FastAPI):
        data = Path(settings.data_dir)
        data.mkdir(parents=True, exist_ok=True)
        st.store = Store(settings.resolved_database_url, busy_timeout_s=settings.db_busy_timeout_s)
        await asyncio.to_thread(st.store.create_all)
        st.analysis_pool = IsolatedPool(settings.analysis_workers)
        # bounded synchronous work (lanes.py): cheap requests have workers of their own
        cheap_pool = IsolatedPool(settings.sync_cheap_workers)
        st.extras["cost"] = CostModel()
        st.extras["lanes"] = {
            "cheap": Lane("cheap", cheap_pool, workers=settings.sync_cheap_workers, queue=settings.sync_queue),
            "heavy": Lane("heavy", st.analysis_pool, workers=settings.analysis_workers, queue=settings.sync_queue),
        }
        executor = await asyncio.to_thread(make_job_executor, settings)
        st.jobs = JobManager(settings, st.store, executor)
        await st.jobs.start()
        # health answers from this prober's last look at the database (routes/health.py)
        prober = asyncio.ensure_future(health.probe_loop(st))
        warm_task = None
        if settings.warmup and warm_in_background:
            # the server answers at once: /api/health says "starting" (kernels_warm false) and the dashboard
            # shows "warming up" until the kernels are loaded (first start: numba compiles them, ~2 min)
            warm_task = asyncio.ensure_future(_warm(st, warm, [st.analysis_pool, cheap_pool, executor], say))
        elif settings.warmup:
            await _warm(st, warm, [st.analysis_pool, cheap_pool, executor], say, wait_workers=False)
        else:
            st.kernels_warm = False
            st.status = "ok"
        try:
            yield
        finally:
            st.status = "shutting-down"
            prober.cancel()
            if warm_task is not None and not warm_task.done():
                warm_task.cancel()
            await st.jobs.stop()
            st.analysis_pool.shutdown()
            cheap_pool.shutdown()
            await asyncio.to_thread(executor.shutdown)
            st.store.dispose()

    app = FastAPI(
        title="DMF Lab API",
        version=dmflab.__version__,
        description=DESCRIPTION,
        lifespan=lifespan,
        openapi_url="/openapi.json",
        docs_url="/docs",
        redoc_url=None,
    )
    app.state.dmf = st
    handlers.install(app)
    app.add_middleware(
        BodyLimitMiddleware, max_body=settings.max_body_kb * 1024, max_upload=settings.max_upload_mb * 1024 * 1024
    )
    if settings.cors_origins:
        # CORS is closed unless origins are configured (docs/security.md); bearer tokens, no cookies
        from fastapi.middleware.cors import CORSMiddleware

        app.add_middleware(
            CORSMiddleware,
            allow_origins=list(settings.cors_origins),
            allow_credentials=False,
            allow_methods=["GET", "POST", "PUT", "PATCH", "DELETE"],
            allow_headers=["Authorization", "Content-Type", "Accept", "X-Request-ID"],
            expose_headers=["Location", "Retry-After", "X-Request-ID"],
            max_age=600,
        )
    # outermost: Host, Origin and authentication are checked before anything reads the body
    app.add_middleware(SecurityMiddleware, settings=settings, verifier=_oidc_verifier(settings))

    app.include_router(health.router)
    app.include_router(session.router)
    app.include_router(presets.router)
    app.include_router(analyses.router)
    app.include_router(jobs.submit_router())
    app.include_router(jobs.router)
    app.include_router(datasets.router)
    app.include_router(diagnosis.router)
    app.include_router(workspaces.router)

    app.openapi = lambda: _openapi(app)
    _mount_dashboard(app, Path(settings.frontend_dir))
    return app


#: while the kernels load, a progress line this often [s]
WARM_TICK_S = 10.0


async def _warm(
    st: AppState, warm: Callable[[], float], pools: list, say: Callable[[str], None], *, wait_workers: bool = True
) -> None:
    """Load the compiled kernels in this process (dmflab.warmup: numba's cache, or a compile on the first
    start), then start every pool's workers (each loads them too; `wait_workers`: until they are ready);
    `st` says "starting" until done."""
    t0 = time.perf_counter()
    say(
        "warming up: loading the compiled kernels (the first start compiles them, about 2 min; "
        "the dashboard answers meanwhile and shows 'warming up')"
    )
    task = asyncio.ensure_future(asyncio.to_thread(warm))
    while True:
        done, _ = await asyncio.wait({task}, timeout=WARM_TICK_S)
        if done:
            break
        say(f"warming up: kernels still loading ({time.perf_counter() - t0:.0f} s)")
    try:
        secs = task.result()
    except Exception as exc:  # noqa: BLE001 - a failed warm-up leaves a slower first request, not a dead server
        say(f"warm-up failed ({type(exc).__name__}: {exc}); kernels load at the first request")
        st.status = "ok"
        return
    say(f"warming up: kernels loaded in {secs:.1f} s; starting the worker processes")
    futs = [f for pool in pools for f in (pool.warm() or [])]
    pending = [asyncio.wrap_future(f) for f in futs] if wait_workers else []
    n = len(pending)
    while pending:
        done, pending_set = await asyncio.wait(pending, timeout=WARM_TICK_S)
        pending = list(pending_set)
        say(f"warming up: {n - len(pending)}/{n} worker processes ready ({time.perf_counter() - t0:.0f} s)")
    st.kernels_warm = True
    st.status = "ok"
    say(f"ready in {time.perf_counter() - t0:.1f} s")


def _oidc_verifier(settings: Settings):
    if not (settings.auth_on and settings.oidc_jwks):
        return None
    from .auth_oidc import JwtVerifier

    return JwtVerifier.from_settings(settings)


def _mount_dashboard(app: FastAPI, root: Path) -> None:
    if root.is_dir() and (root / "index.html").is_file():
        app.mount("/", DashboardFiles(directory=root, html=True), name="dashboard")
        return

    @app.get("/", include_in_schema=False)
    async def index():
        return placeholder_index()

    if root.is_dir():
        app.mount("/", DashboardFiles(directory=root, html=True), name="dashboard")


def _openapi_security(schema: dict, problem_ref: dict) -> None:
    """With authentication on: the bearer scheme, required by every operation but the health check,
    each of which may answer 401."""
    schema.setdefault("components", {}).setdefault("securitySchemes", {})["bearer"] = {
        "type": "http",
        "scheme": "bearer",
        "description": "an API token (`dmflab token create --user NAME`) or an OIDC access token",
    }
    for path, item in schema.get("paths", {}).items():
        for _method, op in item.items():
            if path == "/api/health":
                op["security"] = []
                continue
            op["security"] = [{"bearer": []}]
            op.setdefault("responses", {})["401"] = {
                "description": "Missing or invalid bearer token (WWW-Authenticate: Bearer)",
                "content": {"application/problem+json": {"schema": problem_ref}},
            }
            # too many refused tokens from this address, or the per-user rate (docs/security.md)
            op["responses"].setdefault(
                "429",
                {
                    "description": "Too many requests (see Retry-After)",
                    "content": {"application/problem+json": {"schema": problem_ref}},
                },
            )


def _openapi(app: FastAPI) -> dict:
    """FastAPI's schema with every error response as application/problem+json and its Problem schema
    instead of FastAPI's own validation-error shape."""
    if app.openapi_schema:
        return app.openapi_schema
    schema = get_openapi(title=app.title, version=app.version, description=app.description, routes=app.routes)
    problem_ref = {"$ref": "#/components/schemas/Problem"}
    for path in schema.get("paths", {}).values():
        for op in path.values():
            for code, resp in op.get("responses", {}).items():
                if code.isdigit() and int(code) >= 400:
                    resp["content"] = {"application/problem+json": {"schema": problem_ref}}
                    if code == "422":
                        resp["description"] = "Invalid request: the errors name each field and the rule"
    comps = schema.get("components", {}).get("schemas", {})
    for name in ("HTTPValidationError", "ValidationError"):
        comps.pop(name, None)
    if app.state.dmf.settings.auth_on:
        _openapi_security(schema, problem_ref)
    from .openapi_tools import json_schema_keywords

    json_schema_keywords(schema)
    app.openapi_schema = schema
    return schema
