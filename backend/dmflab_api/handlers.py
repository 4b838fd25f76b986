"""The one place where exceptions become HTTP answers: RFC 9457 problem+json for everything."""

from __future__ import annotations

import json
import logging
import secrets

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from starlette.exceptions import HTTPException as StarletteHTTPException

from dmflab.errors import DMFLabError
from dmflab.models.presets import PRESETS

from .problems import PROBLEM_JSON, ApiProblem, from_exception

log = logging.getLogger("dmflab_api")

_SLUGS = {400: "bad-request", 401: "unauthorized", 403: "forbidden", 404: "not-found", 405: "method-not-allowed",
          406: "not-acceptable", 409: "conflict", 413: "body-too-large", 415: "unsupported-media-type",
          422: "validation-error", 429: "queue-full", 503: "unavailable"}

_RULES = {
    "greater_than": "must be > {gt}", "greater_than_equal": "must be >= {ge}", "less_than": "must be < {lt}",
    "less_than_equal": "must be <= {le}", "finite_number": "must be finite (no NaN or infinity)",
    "extra_forbidden": "unknown field", "missing": "required", "float_type": "must be a number",
    "int_type": "must be an integer", "too_short": "must have at least {min_length} item(s)",
    "too_long": "must have at most {max_length} item(s)", "string_too_long": "must have at most {max_length} characters",
    "string_pattern_mismatch": "must match {pattern}", "literal_error": "must be one of {expected}",
    "json_invalid": "invalid JSON: {error}", "model_attributes_type": "must be an object",
    "dict_type": "must be an object", "list_type": "must be an array", "string_type": "must be a string",
    "bool_type": "must be a boolean",
}


def problem_response(p: ApiProblem) -> JSONResponse:
    return JSONResponse(p.to_dict(), status_code=p.status, media_type=PROBLEM_JSON, headers=p.headers or None)


def _field(loc) -> str:
    parts = [str(x) for x in loc]
    # a discriminated union puts the preset name into the location: body.model.<preset>.parameters...
    out = [p for i, p in enumerate(parts) if not (i > 0 and parts[i - 1] == "model" and p in PRESETS)]
    return ".".join(out) if out else "body"


def _rule(err: dict) -> str:
    t = err.get("type", "")
    ctx = err.get("ctx") or {}
    tmpl = _RULES.get(t)
    if tmpl:
        try:
            return tmpl.format(**ctx)
        except (KeyError, IndexError):
            pass
    msg = str(err.get("msg", "invalid"))
    return msg.removeprefix("Value error, ")


def _location(err: dict) -> tuple:
    """The error's location; a discriminated union's refused tag is located at the tag field itself
    (body.model.preset), where the client put the value, not at the union (body.model)."""
    loc = tuple(err.get("loc", ()))
    if err.get("type") in ("union_tag_invalid", "union_tag_not_found"):
        tag = str((err.get("ctx") or {}).get("discriminator", "")).strip("'\"")
        if tag.isidentifier():
            loc = (*loc, tag)
    return loc


def validation_problem(errors) -> ApiProblem:
    items = [{"field": _field(_location(e)), "rule": _rule(e)} for e in errors]
    detail = "; ".join(f"{i['field']}: {i['rule']}" for i in items[:5]) or "invalid request"
    return ApiProblem(422, "validation-error", "Invalid request", detail, errors=items)


def install(app: FastAPI) -> None:
    @app.exception_handler(ApiProblem)
    async def _problem(request: Request, exc: ApiProblem):
        return problem_response(exc)

    @app.exception_handler(RequestValidationError)
    async def _validation(request: Request, exc: RequestValidationError):
        return problem_response(validation_problem(exc.errors()))

    @app.exception_handler(StarletteHTTPException)
    async def _http(request: Request, exc: StarletteHTTPException):
        status = exc.status_code
        headers = dict(exc.headers or {})
        detail = str(exc.detail)
        if status == 400 and "parsing the body" in detail:
            # undecodable bytes are invalid JSON like any other: 422, as for a syntax error
            return problem_response(ApiProblem(422, "validation-error", "Invalid request", "the body is not valid JSON",
                                               errors=[{"field": "body", "rule": "must be UTF-8 encoded JSON"}]))
        if status == 400 and request.headers.get("content-type", "").lower().startswith("multipart/"):
            # Starlette's form parser refused the body (broken framing, missing boundary): an invalid
            # body like invalid JSON above, so 422 as well
            return problem_response(ApiProblem(422, "validation-error", "Invalid request",
                                               f"the body is not valid multipart/form-data: {detail}",
                                               errors=[{"field": "body",
                                                        "rule": "must be well-formed multipart/form-data"}]))
        if status == 405:
            # Starlette lists the methods of the first route with this path; a path has several
            allowed = allowed_methods(request.scope)
            headers["Allow"] = ", ".join(allowed)
            detail = f"{request.method} is not allowed here; allowed: {', '.join(allowed)}"
            if request.method == "POST" and request.url.path.startswith("/api/jobs/"):
                from .jobs.kinds import KINDS

                kind = request.url.path.removeprefix("/api/jobs/")
                detail = f"no job kind {kind!r}; known: {', '.join(KINDS)} (GET /api/jobs/kinds)"
        return problem_response(ApiProblem(status, _SLUGS.get(status, "error"), _title(status), detail,
                                           headers=headers))

    @app.exception_handler(DMFLabError)
    async def _domain(request: Request, exc: DMFLabError):
        return problem_response(from_exception(exc))

    @app.exception_handler(Exception)
    async def _unexpected(request: Request, exc: Exception):
        return problem_response(internal_error(request, exc))


def internal_error(request: Request, exc: BaseException) -> ApiProblem:
    """The generic 500: nothing of the exception (its text may carry SQL, hosts, paths) reaches the
    client, only a correlation id; the details go to the log as one JSON record with that id."""
    from .security import REQUEST_ID_KEY

    rid = request.scope.get(REQUEST_ID_KEY) or secrets.token_hex(8)
    record = {"event": "internal_error", "request_id": rid, "method": request.method, "path": request.url.path,
              "error": type(exc).__name__, "message": str(exc)[:4000]}
    log.error(json.dumps(record, default=str), exc_info=exc, extra={"request_id": rid})
    return ApiProblem(500, "internal-error", "Internal server error",
                      f"an internal error occurred; the server log has the details under request id {rid}",
                      headers={"X-Request-ID": rid}, request_id=rid)


def _leaf_routes(routes):
    """The app's endpoint routes; FastAPI keeps included routers as nested route objects whose own
    matching reports no path parameters, so the routers are flattened here (they carry full paths:
    app.py includes them without a prefix)."""
    from starlette.routing import Mount

    for route in routes:
        inner = getattr(route, "original_router", None)
        if inner is not None:
            yield from _leaf_routes(inner.routes)
        elif not isinstance(route, Mount) and getattr(route, "path_regex", None) is not None:
            yield route


def allowed_methods(scope) -> list[str]:
    """Methods the API answers on this path: those of the most specific matching path template
    (fewest path parameters: /api/jobs/kinds is GET only, not also /api/jobs/{job_id}'s DELETE)."""
    path = scope.get("path", "")
    found: dict[str, int] = {}
    for route in _leaf_routes(scope["app"].routes):
        if not route.path_regex.match(path):
            continue
        n = len(getattr(route, "param_convertors", {}) or {})
        for m in getattr(route, "methods", None) or ():
            if m != "HEAD":
                found[m] = min(n, found.get(m, n))
    if not found:
        return []
    best = min(found.values())
    order = ("GET", "POST", "PUT", "PATCH", "DELETE")
    return sorted((m for m, n in found.items() if n == best), key=lambda m: order.index(m) if m in order else 99)


def _title(status: int) -> str:
    from http import HTTPStatus

    try:
        return HTTPStatus(status).phrase
    except ValueError:
        return "Error"
