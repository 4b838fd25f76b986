"""The app factory. Routers first, the static dashboard last (its catch-all must not shadow /api)."""

from __future__ import annotations

import asyncio
import logging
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
from .security import SecurityMiddleware
from .routes import analyses, datasets, diagnosis, health, jobs, presets, session
from .routes.common import AppState
from .settings import Settings
from .static import DashboardFiles, placeholder_index
from .storage.db import Store

log = logging.getLogger("dmflab_api")

DESCRIPTION = """DMF Lab: dual mass flywheel torsional dynamics over HTTP (contract: docs/api.md).

Engineering units at the edge, the unit in the field name (`speed_rpm`, `amplitude_deg`, `frequency_Hz`,
`duration_s`, `torque_Nm`); preset parameters in their own unit (GET /api/presets). Every error is an
RFC 9457 `application/problem+json` naming the field and the rule."""


def create_app(settings: Settings | None = None) -> FastAPI:
    """The DMF Lab app. `settings` default to the environment (Settings.from_env())."""
    settings = settings or Settings.from_env()
    st = AppState(settings=settings)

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
        st.extras["lanes"] = {"cheap": Lane("cheap", cheap_pool, workers=settings.sync_cheap_workers,
                                            queue=settings.sync_queue),
                              "heavy": Lane("heavy", st.analysis_pool, workers=settings.analysis_workers,
                                            queue=settings.sync_queue)}
        executor = await asyncio.to_thread(make_job_executor, settings)
        st.jobs = JobManager(settings, st.store, executor)
        await st.jobs.start()
        if settings.warmup:
            # kernels load from numba's cache; the pools warm their workers in the background
            secs = await asyncio.to_thread(dmflab.warmup)
            log.info("kernels warm in %.2f s", secs)
            st.analysis_pool.warm()
            cheap_pool.warm()
            executor.warm()
        st.kernels_warm = settings.warmup
        st.status = "ok"
        try:
            yield
        finally:
            st.status = "shutting-down"
            await st.jobs.stop()
            st.analysis_pool.shutdown()
            cheap_pool.shutdown()
            await asyncio.to_thread(executor.shutdown)
            st.store.dispose()

    app = FastAPI(title="DMF Lab API", version=dmflab.__version__, description=DESCRIPTION, lifespan=lifespan,
                  openapi_url="/openapi.json", docs_url="/docs", redoc_url=None)
    app.state.dmf = st
    handlers.install(app)
    app.add_middleware(BodyLimitMiddleware, max_body=settings.max_body_kb * 1024,
                       max_upload=settings.max_upload_mb * 1024 * 1024)
    if settings.cors_origins:
        # CORS is closed unless origins are configured (docs/security.md); bearer tokens, no cookies
        from fastapi.middleware.cors import CORSMiddleware

        app.add_middleware(CORSMiddleware, allow_origins=list(settings.cors_origins), allow_credentials=False,
                           allow_methods=["GET", "POST", "PUT", "PATCH", "DELETE"],
                           allow_headers=["Authorization", "Content-Type", "Accept", "X-Request-ID"],
                           expose_headers=["Location", "Retry-After", "X-Request-ID"], max_age=600)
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

    app.openapi = lambda: _openapi(app)
    _mount_dashboard(app, Path(settings.frontend_dir))
    return app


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
        "type": "http", "scheme": "bearer",
        "description": "an API token (`dmflab token create --user NAME`) or an OIDC access token"}
    for path, item in schema.get("paths", {}).items():
        for method, op in item.items():
            if path == "/api/health":
                op["security"] = []
                continue
            op["security"] = [{"bearer": []}]
            op.setdefault("responses", {})["401"] = {
                "description": "Missing or invalid bearer token (WWW-Authenticate: Bearer)",
                "content": {"application/problem+json": {"schema": problem_ref}}}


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
