"""The FastAPI application."""

from __future__ import annotations

from fastapi import FastAPI

import solver

app = FastAPI(
    title="graspopt",
    version="0.1.0",
    description="Grasp force optimisation for whole-limb manipulation.",
)


@app.get("/healthz", operation_id="healthz", tags=["ops"])
def healthz() -> dict[str, str]:
    """Liveness: the process answers and the solver package imports."""
    return {"status": "ok", "solver": solver.__name__}
