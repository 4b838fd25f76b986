"""RFC 9457 problem details: one exception type for the HTTP layer and the translation of the core's
errors into it. Free of FastAPI so worker processes use it too (their errors cross the process
boundary as plain problem dicts: the core's exceptions have constructors pickle cannot replay)."""

from __future__ import annotations

import json
import logging
import math
import secrets

from dmflab.errors import (Cancelled, DMFLabError, MeasurementError, ModelError, ParameterError, SimulationDiverged,
                           SimulationError, StepSizeTooSmall)

log = logging.getLogger("dmflab_api.errors")

PROBLEM_BASE = "https://dmflab.dev/problems/"
PROBLEM_JSON = "application/problem+json"


class ApiProblem(Exception):
    """An error answered as problem+json. `errors` lists {"field", "rule"} (and row/column for data)."""

    def __init__(self, status: int, slug: str, title: str, detail: str = "", *, errors: list[dict] | None = None,
                 headers: dict[str, str] | None = None, **extra):
        super().__init__(detail or title)
        self.status = int(status)
        self.slug = slug
        self.title = title
        self.detail = detail
        self.errors = list(errors or [])
        self.headers = dict(headers or {})
        self.extra = extra

    def __reduce__(self):
        return (_rebuild, (self.to_dict(), self.headers))

    def to_dict(self) -> dict:
        body = {"type": PROBLEM_BASE + self.slug, "title": self.title, "status": self.status,
                "detail": self.detail or self.title}
        if self.errors:
            body["errors"] = self.errors
        for k, v in self.extra.items():
            body[k] = _finite(v)
        return body

    @classmethod
    def from_dict(cls, d: dict, headers: dict | None = None) -> "ApiProblem":
        known = {"type", "title", "status", "detail", "errors"}
        slug = str(d.get("type", "")).removeprefix(PROBLEM_BASE) or "error"
        return cls(int(d.get("status", 422)), slug, str(d.get("title", "Error")), str(d.get("detail", "")),
                   errors=d.get("errors"), headers=headers, **{k: v for k, v in d.items() if k not in known})


def _rebuild(d, headers):
    return ApiProblem.from_dict(d, headers)


def _finite(v):
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


def field_error(field: str, rule: str, *, title: str = "Invalid request", detail: str | None = None) -> ApiProblem:
    """422 naming one field (dotted path from the request root, e.g. body.model.parameters.J_pri)."""
    return ApiProblem(422, "validation-error", title, detail or f"{field}: {rule}", errors=[{"field": field, "rule": rule}])


def from_exception(exc: BaseException, *, parameter_prefix: str = "body.") -> ApiProblem:
    """The problem for an error of the core (or an ApiProblem as it is). Unknown errors are 500s."""
    if isinstance(exc, ApiProblem):
        return exc
    if isinstance(exc, ParameterError):
        field = exc.parameter if exc.parameter.startswith(("body.", "query.", "path.")) else parameter_prefix + exc.parameter
        return ApiProblem(422, "invalid-parameter", "Invalid parameter", str(exc),
                          errors=[{"field": field, "rule": exc.rule}])
    if isinstance(exc, MeasurementError):
        err = {"field": "body.file", "rule": str(exc)}
        if exc.row is not None:
            err["row"] = exc.row
        if exc.column is not None:
            err["column"] = exc.column
        return ApiProblem(422, "malformed-measurement", "Malformed measurement file", str(exc), errors=[err])
    if isinstance(exc, SimulationDiverged):
        return ApiProblem(422, "simulation-diverged", "simulation diverged", str(exc), time_s=float(exc.time),
                          state=exc.detail)
    if isinstance(exc, StepSizeTooSmall):
        return ApiProblem(422, "step-size-too-small", "Simulation could not meet its tolerance", str(exc))
    if isinstance(exc, SimulationError):
        return ApiProblem(422, "simulation-failed", "Simulation failed", str(exc))
    if isinstance(exc, ModelError):
        return ApiProblem(422, "invalid-model", "Invalid model", str(exc))
    if isinstance(exc, Cancelled):
        return ApiProblem(409, "cancelled", "Computation cancelled", str(exc))
    if isinstance(exc, DMFLabError):
        return ApiProblem(422, "analysis-error", "Analysis error", str(exc))
    # an unexpected error (a bug, a database or file-system fault): its text may name SQL, hosts or
    # paths, so the answer carries an id and the details go to this process's log under it
    eid = secrets.token_hex(8)
    log.error(json.dumps({"event": "internal_error", "error_id": eid, "error": type(exc).__name__,
                          "message": str(exc)[:4000]}, default=str), exc_info=exc)
    return ApiProblem(500, "internal-error", "Internal server error",
                      f"an internal error occurred; the server log has the details under error id {eid}",
                      error_id=eid)


def too_much_work(limit_s: float) -> ApiProblem:
    return ApiProblem(422, "too-much-work", "Analysis exceeds the synchronous limit",
                      f"the analysis did not finish within {limit_s:g} s of computation; submit it as a job "
                      "(POST /api/jobs/<kind>)")
