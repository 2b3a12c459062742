"""What the routes share: their error answers, how a body they read themselves is documented,
and the entries of a batch's answer."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from fastapi import APIRouter, Query
from pydantic import BaseModel, Field

from ..errors import ErrorBody

ERRORS: dict[int | str, dict[str, Any]] = {
    413: {"model": ErrorBody, "description": "Body or spec over the size limits."},
    415: {"model": ErrorBody, "description": "A body not declared application/json (field content-type)."},
    422: {"model": ErrorBody, "description": "Malformed spec: each offending field named."},
    503: {
        "model": ErrorBody,
        "description": "At capacity (retry after the Retry-After seconds), or over the compute budget.",
    },
}

BASES = Query(False, description="Include analysis.E and analysis.P in each result (they grow as l²).")
FRAME = Query(
    "world",
    description="world (default), or contact: each contact also gives its force and moment in its own frame, "
    "normal and two tangents (contacts[].contact_frame).",
)


def request_body(*models: type[BaseModel]) -> dict[str, Any]:
    """The OpenAPI request body of a route that reads its body itself: one model, or any of several."""
    refs = [{"$ref": f"#/components/schemas/{m.__name__}"} for m in models]
    schema = refs[0] if len(refs) == 1 else {"anyOf": refs}
    return {"requestBody": {"required": True, "content": {"application/json": {"schema": schema}}}}


#: The options of /v1/evaluate and /v1/design when the body is the bare spec, as /v1/solve takes it.
BARE = 'with a bare spec as the body (as /v1/solve takes it); with {"spec": …} give it in the body instead'


class BatchError(BaseModel):
    """A spec of the batch that was refused, with the status it would have had alone."""

    status_code: int = Field(description="The HTTP status this spec alone would get (a code: 413 or 422).")
    error: ErrorBody = Field(description="Its error body, as /v1/solve would answer it.")


def posted(
    router: APIRouter, path: str, response_model: Any, operation_id: str, *bodies: type[BaseModel]
) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
    """``router.post`` for a route that reads its body itself: its answer's model, the error
    answers every such route shares, and its body documented as one of ``bodies``."""
    return router.post(
        path,
        response_model=response_model,
        operation_id=operation_id,
        responses=ERRORS,
        openapi_extra=request_body(*bodies),
    )
