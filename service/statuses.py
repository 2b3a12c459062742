"""The HTTP status of each of graspopt's errors, and the one error envelope every answer carries.

Shared by the service's handlers, the request bodies' own work (a batch's entries) and
``graspopt batch``'s error lines (whose ``status_code`` is what the service would answer), so
this module imports no web framework.
"""

from __future__ import annotations

from typing import Any

from graspopt.solver.model.errors import SolverError, SolverNotFound, SpecError, UnknownExample, URDFError
from graspopt.solver.model.spec import spec_error
from pydantic import ValidationError


def http_status(exc: Exception) -> tuple[int, list[tuple[str, str]]]:
    """The HTTP status the service answers for one of graspopt's errors, and its field errors.

    413 for a size limit, 404 for an unknown example, 422 for everything else the caller
    can mend; pydantic's ValidationError is read as a spec error. Anything else is re-raised.
    """
    if isinstance(exc, ValidationError):
        exc = spec_error(exc)
    if isinstance(exc, SpecError):
        return (413 if exc.oversized else 422), exc.errors
    if isinstance(exc, URDFError):
        return (413 if exc.oversized else 422), [(exc.field, str(exc))]
    if isinstance(exc, UnknownExample):
        return 404, [("name", str(exc))]
    if isinstance(exc, SolverNotFound):
        return 422, [("solver", str(exc))]
    if isinstance(exc, SolverError):
        return 422, [(exc.field, str(exc))]
    raise exc


def error_body(errors: list[tuple[str, str]]) -> dict[str, object]:
    """The body of every error answer: ``{"message", "errors": [{"field", "message"}]}``."""
    return {
        "message": "; ".join(f"{f}: {m}" if f else m for f, m in errors),
        "errors": [{"field": f, "message": m} for f, m in errors],
    }


def entry_error(exc: Exception) -> dict[str, Any]:
    """A batch entry's error object, ``{"status_code", "error"}``, in place of its result."""
    status, errors = http_status(exc)
    return {"status_code": status, "error": error_body(errors)}
