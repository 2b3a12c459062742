"""Service settings, from the environment (prefix ``GRASPOPT_``), e.g. ``GRASPOPT_WORKERS=2``."""

from __future__ import annotations

import functools
from typing import Literal

from pydantic import Field
from pydantic_settings import BaseSettings, SettingsConfigDict


class Settings(BaseSettings):
    model_config = SettingsConfigDict(env_prefix="GRASPOPT_")

    host: str = "127.0.0.1"
    port: int = Field(8000, ge=1, le=65535)
    workers: int = Field(1, ge=1, le=64, description="uvicorn worker processes")
    log_level: Literal["critical", "error", "warning", "info", "debug"] = "info"
    access_log: bool = Field(True, description="one JSON line per request on stderr")
    max_body_bytes: int = Field(4_000_000, ge=1024, description="larger request bodies get 413")
    max_batch: int = Field(256, ge=1, description="specs per /v1/solve/batch request")
    inline_max_contacts: int = Field(
        16,
        ge=0,
        description="small specs (this many contacts and joints at most, clarabel, no URDF) are solved "
        "on the event loop",
    )
    inline_max_bytes: int = Field(
        16384, ge=0, description="bodies larger than this never run on the event loop [bytes]"
    )
    compute_processes: int = Field(2, ge=1, le=64, description="worker processes for everything not inline")
    compute_nice: int = Field(10, ge=0, le=19, description="CPU niceness added to the worker processes [-]")
    compute_budget_s: float = Field(5.0, gt=0, description="compute time per request before it is stopped (503) [s]")
    max_components: int = Field(
        1024,
        ge=6,
        description="force components of a spec (1 per frictionless, 3 hard finger, 4 soft finger, 6 complete "
        "contact) that are computed; more get 413 up front (the decomposition grows as their cube)",
    )
    max_pending_cost: int = Field(
        512, ge=1, description="cost units in flight (1 + body bytes // 8 KiB per request) before 503 + Retry-After"
    )
    cache_bytes: int = Field(256 * 2**20, ge=0, description="byte budget of each process's cache of grasps [bytes]")
    max_response_bytes: int = Field(64 * 2**20, ge=1024, description="largest batch answer [bytes]")
    header_timeout_s: float = Field(10.0, gt=0, description="a request's headers must arrive within this [s]")
    body_timeout_s: float = Field(10.0, gt=0, description="a request's body must arrive within this [s]")
    max_connections: int = Field(256, ge=1, description="open connections and tasks before uvicorn answers 503")
    graceful_shutdown_s: int = Field(10, ge=1, description="on SIGTERM, time to finish what was received [s]")


def get_settings() -> Settings:
    return Settings()


@functools.cache
def served_settings() -> Settings:
    """The settings of the app this process serves (``service.app:app``) and of its protocol,
    read from the environment once, when first needed."""
    return get_settings()
