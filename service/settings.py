"""Service settings, from the environment (prefix ``GRASPOPT_``), e.g. ``GRASPOPT_WORKERS=2``."""

from __future__ import annotations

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
    urdf_paths: bool = Field(
        False, description="let robot.urdf name files on the server (off: text and shipped robots)"
    )
    inline_max_contacts: int = Field(
        16, ge=0, description="specs with at most this many contacts are solved on the event loop"
    )


def get_settings() -> Settings:
    return Settings()
