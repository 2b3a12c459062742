"""What the routes share: their error answers, how a body they read themselves is documented,
and the entries of a batch's answer."""

from __future__ import annotations

import inspect
import typing
from collections.abc import Callable
from typing import Any

from fastapi import APIRouter, Query, Request
from fastapi.routing import APIRoute
from pydantic import BaseModel, Field
from starlette.responses import Response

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
GRADIENTS = Query(
    False,
    description="Add the gradients block: the derivative of the value with respect to the load, the current "
    "forces and the grasp's numbers (docs/results.md, gradients).",
)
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


class QuickRoute(APIRoute):
    """A route whose requests without a query string call the endpoint with its query parameters'
    defaults, skipping FastAPI's solving of them (a third of its own cost per request on
    /v1/solve: the bench, benchmarks/load_test.py). With a query string, or on a route that
    has more than a request and query parameters with defaults, FastAPI's handler runs as
    always, so validation, its errors and the OpenAPI document are FastAPI's.

    Only an ``async`` endpoint annotated to return a ``Response`` is called directly (FastAPI
    would run a plain function in its thread pool and serialise anything else); the endpoints
    here read their bodies themselves and return one."""

    def get_route_handler(self) -> Callable[[Request], Any]:
        handler = super().get_route_handler()
        d = self.dependant
        others = d.path_params or d.header_params or d.cookie_params or d.body_params or d.dependencies
        try:
            answers = typing.get_type_hints(self.endpoint).get("return")
        except NameError:  # an annotation it cannot resolve: not one it can vouch for
            answers = None
        if (others or d.request_param_name is None or any(p.field_info.is_required() for p in d.query_params)
                or not (isinstance(answers, type) and issubclass(answers, Response))
                or not inspect.iscoroutinefunction(self.endpoint)):  # fmt: skip
            return handler
        defaults = {p.name: p.field_info.default for p in d.query_params}
        endpoint, name = self.endpoint, d.request_param_name

        async def quick(request: Request) -> Response:
            if request.scope.get("query_string"):
                return await handler(request)  # type: ignore[no-any-return]
            return await endpoint(**{name: request}, **defaults)  # type: ignore[no-any-return]

        return quick


def api_router(**options: Any) -> APIRouter:
    """The API's routers: ``APIRouter(**options)`` whose routes are :class:`QuickRoute`."""
    return APIRouter(route_class=QuickRoute, **options)
