"""The exception handlers: graspopt's errors (by :func:`graspopt.service.statuses.http_status`, the
one mapping, shared with the request bodies' own work and with batch files) and FastAPI's.

Malformed spec → 422 naming each field; oversized body or spec → 413;
unknown example → 404; an unusable solver choice → 422 on ``solver``.
Every error body is ``{"message": "...", "errors": [{"field": ..., "message": ...}]}``.
"""

from __future__ import annotations

import logging

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from graspopt.service.statuses import error_body, http_status
from graspopt.solver.model.errors import GraspoptError
from graspopt.solver.model.spec import field_path
from pydantic import BaseModel, Field
from starlette.exceptions import HTTPException as StarletteHTTPException

log = logging.getLogger("graspopt.service")


class FieldError(BaseModel):
    """One offending field."""

    field: str = Field(description="Path of the field, e.g. contacts[2].normal (body: the request as a whole).")
    message: str = Field(description="What is wrong with it, in one sentence.")


class ErrorBody(BaseModel):
    """What every 4xx (and 503) answer carries."""

    message: str = Field(description="Every error in one line: 'field: message; …'.")
    errors: list[FieldError] = Field(description="The errors, one per offending field.")


def error_response(status: int, errors: list[tuple[str, str]]) -> JSONResponse:
    return JSONResponse(status_code=status, content=error_body(errors))


def _request_errors(exc: RequestValidationError) -> tuple[list[tuple[str, str]], bool]:
    """Field paths without FastAPI's leading ``body``, cross-field errors unpacked."""
    out: list[tuple[str, str]] = []
    oversized = False
    for err in exc.errors():
        if err.get("type") == "invalid_spec":
            out += [(f, m) for f, m in err["ctx"]["errors"]]
            continue
        oversized |= err.get("type") == "too_long"
        loc = tuple(err.get("loc", ()))
        if err.get("type") == "json_invalid":  # loc holds the character position, not a field
            where = f" at character {loc[1]}" if len(loc) > 1 else ""
            out.append(("body", f"not valid JSON: {err.get('ctx', {}).get('error', 'decode error')}{where}"))
            continue
        loc = loc[1:] if loc[:1] == ("body",) else loc
        out.append((field_path(loc) or "body", str(err.get("msg", "invalid"))))
    return out, oversized


def install(app: FastAPI) -> None:
    """Register the handlers on ``app``."""

    @app.exception_handler(StarletteHTTPException)
    async def _http(request: Request, exc: StarletteHTTPException) -> JSONResponse:
        if exc.status_code == 400:  # FastAPI could not read the body at all (not UTF-8, …)
            return error_response(422, [("body", "not valid JSON: the body could not be read as text")])
        headers = dict(exc.headers or {})  # a 405's Allow (RFC 9110), a 401's WWW-Authenticate, …
        if exc.status_code == 405 and "Allow" in headers:
            said = f"{request.method} is not allowed on {request.url.path}; allowed: {headers['Allow']}"
            errors = [("method", said)]
        else:
            errors = [("", str(exc.detail))]
        return JSONResponse(status_code=exc.status_code, content=error_body(errors), headers=headers)

    @app.exception_handler(RequestValidationError)
    async def _validation(request: Request, exc: RequestValidationError) -> JSONResponse:
        errors, oversized = _request_errors(exc)
        return error_response(413 if oversized else 422, errors)

    @app.exception_handler(GraspoptError)
    async def _graspopt(request: Request, exc: GraspoptError) -> JSONResponse:
        return error_response(*http_status(exc))

    @app.exception_handler(Exception)
    async def _bug(request: Request, exc: Exception) -> JSONResponse:
        # not the client's doing: log it whole, answer without internals
        log.exception("unhandled error on %s %s", request.method, request.url.path)
        return JSONResponse(status_code=500, content={"message": "internal error", "errors": []})
