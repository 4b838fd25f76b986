"""The dashboard's static files: long cache for versioned file names, revalidation for the rest."""

from __future__ import annotations

import os
import re
from os import PathLike
from pathlib import Path

from starlette.responses import HTMLResponse, Response
from starlette.staticfiles import StaticFiles
from starlette.types import Receive, Scope, Send

#: plotly-4.1.0.min.js, app.3f9a2c1b.js, vendor/x-2.0.js: the name changes when the content does
VERSIONED = re.compile(r"([.-]v?\d+\.\d+(\.\d+)?[.-])|(\.[0-9a-f]{8,}\.)")
LONG_CACHE = "public, max-age=31536000, immutable"

PLACEHOLDER = """<!doctype html><html lang="en"><head><meta charset="utf-8"><title>DMF Lab</title></head>
<body><h1>DMF Lab</h1><p>The dashboard is not built into this checkout. The API is at
<a href="/docs">/docs</a> (OpenAPI: <a href="/openapi.json">/openapi.json</a>).</p></body></html>"""


#: the wheel's copy of the dashboard (setup.py copies frontend/ there when it builds the wheel)
PACKAGED_FRONTEND = Path(__file__).resolve().parent / "frontend"
#: the checkout's dashboard (development layout and editable installs)
REPO_FRONTEND = Path(__file__).resolve().parents[2] / "frontend"


def default_frontend_dir() -> Path:
    """The dashboard directory served when DMFLAB_FRONTEND_DIR is not set: the installed package's
    copy if there is one, else the checkout's frontend/ (which may be missing: placeholder page)."""
    if (PACKAGED_FRONTEND / "index.html").is_file():
        return PACKAGED_FRONTEND
    return REPO_FRONTEND


class DashboardFiles(StaticFiles):
    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        path = scope.get("path", "")
        if scope["type"] == "http" and (path == "/api" or path.startswith("/api/")):
            # an API path the routers did not answer: 405 when another method exists there, else 404
            from starlette.exceptions import HTTPException

            from .handlers import allowed_methods

            raise HTTPException(405 if allowed_methods(scope) else 404)
        await super().__call__(scope, receive, send)

    def file_response(
        self, full_path: PathLike[str] | str, stat_result: os.stat_result, scope: Scope, status_code: int = 200
    ) -> Response:
        resp = super().file_response(full_path, stat_result, scope, status_code)
        name = str(full_path).rsplit("/", 1)[-1]
        resp.headers["Cache-Control"] = LONG_CACHE if VERSIONED.search(name) else "no-cache"
        return resp


def placeholder_index() -> HTMLResponse:
    return HTMLResponse(PLACEHOLDER, headers={"Cache-Control": "no-cache"})
