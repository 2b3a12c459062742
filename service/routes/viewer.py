"""Routes of the grasp viewer: ``GET /`` leads to ``GET /viewer``; the page's assets are served
by the service itself (its own files, and plotly.js from the installed plotly package)."""

from __future__ import annotations

import importlib.resources
from pathlib import Path

from fastapi import APIRouter, HTTPException
from fastapi.responses import FileResponse, RedirectResponse, Response

router = APIRouter(include_in_schema=False)

_HERE = Path(__file__).resolve().parent.parent / "viewer"  # service/viewer: the page
_PLOTLY = Path(str(importlib.resources.files("plotly") / "package_data" / "plotly.min.js"))
_ASSETS = {
    "viewer.js": (_HERE / "viewer.js", "text/javascript"),
    "viewer.css": (_HERE / "viewer.css", "text/css"),
    "plotly.min.js": (_PLOTLY, "text/javascript"),
}
#: Assets change only with the installed version: let the browser keep them for a day.
_CACHE = {"Cache-Control": "public, max-age=86400"}


@router.get("/")
def root() -> RedirectResponse:
    return RedirectResponse("/viewer", status_code=307)


@router.get("/viewer")
def viewer() -> Response:
    return FileResponse(_HERE / "index.html", media_type="text/html")


@router.get("/viewer/assets/{name}")
def asset(name: str) -> Response:
    if name not in _ASSETS:
        raise HTTPException(404, f"no asset {name!r}")
    path, media_type = _ASSETS[name]
    return FileResponse(path, media_type=media_type, headers=_CACHE)
