"""Models of ``design_preload``'s request and result (docs/design.md), for the OpenAPI document
and for validation: ``design_preload`` returns a plain dict, and tests hold it to these."""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, SkipValidation

from ..model.result import Validity
from ..model.schema_rules import given
from ..model.spec import GraspSpec

Vector = list[float]
#: A wrench as six numbers, force [N] and moment [N·m].
Six = Annotated[list[float], Field(min_length=6, max_length=6)]
Three = Annotated[list[float], Field(min_length=3, max_length=3)]
#: A rotation: a unit quaternion [w, x, y, z], or a 3×3 matrix as its rows.
Orientation = (
    Annotated[list[float], Field(min_length=4, max_length=4)]
    | Annotated[list[Three], Field(min_length=3, max_length=3)]
)


def min_preload_rule(schema: dict[str, Any]) -> None:
    """min_preload keeps a stated margin."""
    schema["if"] = {"required": ["objective"], "properties": {"objective": {"const": "min_preload"}}}
    schema["then"] = given("margin", type_="number")


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid")


class Wrench(_Model):
    force: Three = Field([0.0, 0.0, 0.0], description="Force on the object [N].")
    moment: Three = Field([0.0, 0.0, 0.0], description="Moment about the reference point [N·m].")


class WeightInOrientations(_Model):
    """The object's weight seen from the hand in each given orientation."""

    weight: float = Field(gt=0, le=1e9, description="m·g [N], along the world's −z.")
    orientations: list[Orientation] = Field(
        min_length=1,
        max_length=256,
        description="The hand's rotations in the world: 3×3 matrices (rows) or unit quaternions [w, x, y, z] "
        "(of norm 1 to 1e-6; a matrix orthonormal with determinant +1).",
    )


class WeightSampled(_Model):
    """The object's weight in uniformly random orientations."""

    weight: float = Field(gt=0, le=1e9, description="m·g [N], along the world's −z.")
    sample: int = Field(ge=1, le=256, description="How many orientations (a count).")
    seed: int = Field(0, ge=0, le=2**32 - 1, description="Seed of the draw (a number).")


Loads = Annotated[list[Six | Wrench], Field(min_length=1, max_length=256)] | WeightInOrientations | WeightSampled


class DesignRequest(_Model):
    """A grasp, and the loads its one preload must hold. With this body the query gives no options
    (the query's options go with a bare spec as the body): a rule across the query and the body."""

    model_config = ConfigDict(json_schema_extra=min_preload_rule)

    spec: SkipValidation[GraspSpec] = Field(
        description="The grasp spec (GraspSpec); current_forces is the current state."
    )
    loads: Loads = Field(description="Wrenches (6-vectors [N, N·m] or {force, moment}), or the weight in orientations.")
    objective: Literal["max_margin", "min_preload"] = Field(
        "max_margin",
        description="max_margin: the worst margin over every contact and load, maximised; min_preload: the "
        "least Σ f_n of the preload with every margin ≥ margin.",
    )
    margin: float | None = Field(None, description="The margin every contact keeps, for min_preload [N].")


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
