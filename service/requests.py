"""The request bodies of the service's enveloped routes (``{"spec": …, options}``) and of its
batches, for the OpenAPI document: the routes read their bodies raw (:mod:`service.work`
validates them), so these models document them and the schemathesis run holds the service to
them. The results' models are the numerics' (``graspopt.solver.model.result``, the quality and
design models), since the Python API returns the same results."""

from __future__ import annotations

from typing import Annotated, Any, Literal

from graspopt.solver.model.schema_rules import NOT_ZERO, given
from graspopt.solver.model.spec import GraspSpec
from pydantic import BaseModel, ConfigDict, Field, SkipValidation

#: A direction: six numbers, not all zero (force [N], moment [N·m]).
Direction = Annotated[
    list[Annotated[float, Field(ge=-1e9, le=1e9)]], Field(min_length=6, max_length=6, json_schema_extra=NOT_ZERO)
]
#: A spec inside a request body: validated on its own, so that its errors are named from the body
#: (``spec.contacts[0].normal``); documented as the spec it is.
Spec = SkipValidation[GraspSpec]
#: A batch's entries: anything, each validated on its own (a bad one gets its error entry, and
#: the batch answers 200); a GraspSpec is what solves.
BATCH_SPECS = (
    "Grasp specs (a list of GraspSpec; more than the service's GRASPOPT_MAX_BATCH, 256 by default, get 413), each "
    "validated on its own: an entry that is not a valid spec gets its error entry in the results, and the batch "
    "is answered all the same."
)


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


class BatchRequest(_Model):
    """Several specs, each solved on its own."""

    specs: list[Any] = Field(description=BATCH_SPECS)


class SampledDirections(_Model):
    """Directions drawn uniformly on the unit sphere of scaled wrenches."""

    sample: int = Field(ge=1, le=1024, description="How many directions (a count).")
    seed: int = Field(0, ge=0, description="Seed of the draw: the same seed, the same directions (a number).")


Directions = Literal["axes"] | SampledDirections | Annotated[list[Direction], Field(min_length=1, max_length=1024)]


class Uncertainty(_Model):
    """What a robust margin holds for: every friction coefficient down to (1 − friction) μ, and
    every normal within normal_angle of the given one."""

    friction: float = Field(
        0.0, ge=0.0, lt=1.0, description="δ [-]: the friction coefficients may be as low as (1 − δ) μ."
    )
    normal_angle: float = Field(
        0.0, ge=0.0, lt=1.5707963267948966, description="α [rad]: each normal may be turned by up to α."
    )
    position: float = Field(
        0.0, ge=0.0, lt=1.0,
        description="ε [m]: each contact point may be off by up to ε; bounded to first order (robust.position).",
    )  # fmt: skip


class EvaluateRequest(_Model):
    """A grasp to evaluate, and what to ask of it. With this body the query gives no options (the
    query's options go with a bare spec as the body): a rule across the query and the body."""

    spec: Spec = Field(description="The grasp spec (GraspSpec); its load is the base load.")
    directions: Directions = Field(
        "axes",
        description='"axes" (the 12 ± axis wrenches, moments scaled by the length scale L), '
        '{"sample": n, "seed": s}, or a list of 6-vectors (force [N], moment [N·m]).',
    )
    min_friction: bool = Field(False, description="Also find the smallest friction scale that holds the load.")
    robust: Uncertainty | None = Field(
        None, description="Also the margin and capacities that hold under this uncertainty (docs/quality.md, robust)."
    )


class EvaluateBatchRequest(_Model):
    """Candidate grasps, each evaluated on its own with the same directions."""

    specs: list[Any] = Field(description=BATCH_SPECS)
    directions: Directions = Field("axes", description="As in EvaluateRequest, for every spec.")
    min_friction: bool = Field(False, description="As in EvaluateRequest, for every spec.")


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
