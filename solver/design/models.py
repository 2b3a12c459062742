"""Models of ``design_preload``'s result (docs/design.md), for the OpenAPI document and for
validation: ``design_preload`` returns a plain dict, and tests hold it to these (the request
body is the service's, service/requests.py)."""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field

from ..model.result import Validity

Vector = list[float]


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid")


class PreloadContact(_Model):
    name: str = Field(description="The contact.")
    normal_force: float = Field(description="Its share of P s along its normal [N].")
    tangential_force: float = Field(description="‖tangential part‖ of its share [N].")
    normal_moment: float = Field(description="Moment about its normal [N·m].")


class Preload(_Model):
    """The designed preload."""

    s: Vector = Field(description="Coordinates in R(P) [N] (P's columns are unit in force terms).")
    forces: Vector = Field(description="P s, in the order of t [N, N·m].")
    current_forces: Vector = Field(
        description="P s plus the current active part E y0 [N, N·m]: give it to solve as current_forces."
    )
    contacts: list[PreloadContact] = Field(description="Each contact's share of P s.")


class DesignedLoad(_Model):
    """One load, solved (max_margin) with the designed preload held."""

    name: str = Field(description="'load k', 'orientation k' or 'sample k'.")
    load: Vector = Field(description="The wrench (force [N], moment [N·m]).")
    status: str = Field(description="The solve's status.")
    holds: bool = Field(description="The solve's verdict.")
    margin: float | None = Field(description="The worst margin with this preload [N].")
    weakest_contact: str | None = Field(description="The contact with that margin (the first of a tie).")
    weakest_contacts: list[str] = Field(description="Every contact with that margin, in input order.")
    message: str = Field(description="The solve's sentence.")
    t: Vector = Field(description="Contact forces [N, N·m].")
    joint_displacement: Vector | None = Field(description="Δq from the spec's current state [rad or m].")
    validity: Validity = Field(description="Whether this load's answer is inside the linear model.")


class DesignSolver(_Model):
    status: str = Field(description="Clarabel's word for how the design program ended.")
    iterations: int = Field(description="Its iterations (a count).")
    solve_time_s: float = Field(description="Its own solve time [s].")


class DesignResult(_Model):
    """The one preload for every load, and each load's answer with it."""

    name: str = Field(description="The spec's name.")
    objective: str = Field(description="max_margin or min_preload.")
    required_margin: float = Field(description="The margin kept in min_preload (0 for max_margin) [N].")
    status: Literal["optimal", "infeasible", "unbounded", "unbalanced", "solver_error"] = Field(
        description="optimal; infeasible (no preload meets every load's limits: the message says which); "
        "unbounded; unbalanced (a load no contact can balance); solver_error."
    )
    message: str = Field(description="The verdict in one sentence.")
    worst_margin: float | None = Field(description="The worst margin over every contact and load [N].")
    hardest_load: str | None = Field(description="The load with the worst margin (ties: the first).")
    hardest_loads: list[str] = Field(description="Every load with the worst margin (ties within 1e-6), in order.")
    preload: Preload | None = Field(description="The designed preload; null unless optimal.")
    current_preload_worst_margin: float | None = Field(
        description="The worst margin with the current preload held [N]; null if it cannot meet every limit."
    )
    gain: float | None = Field(description="worst_margin − current_preload_worst_margin [N].")
    loads: list[DesignedLoad] = Field(description="Per load, in order.")
    solver: DesignSolver | None = Field(None, description="The design program's solve.")
    time_s: float = Field(description="Wall time of the design [s].")
