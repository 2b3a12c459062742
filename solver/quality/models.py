"""Models of ``evaluate``'s result (docs/quality.md), for the OpenAPI document and for
validation: ``evaluate`` returns a plain dict, and tests hold it to these (the request bodies
are the service's, service/requests.py)."""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict, Field

from ..model.result import Gradients, Validity

Vector = list[float]


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid")


class LimitReached(_Model):
    """The limit that stops a load from growing (it holds with equality at capacity)."""

    kind: str = Field(
        description="margin (a friction cone, or a frictionless contact's pull), normal_force_min, "
        "normal_force_max, joint_torque_max/_min, joint_displacement_max/_min, joint_position_max/_min, "
        "object_translation_max/_min, object_rotation_max/_min, or equilibrium (no contact resists it)."
    )
    constraint: str | None = Field(None, description="The spec field of the limit.")
    contact: str | None = Field(None, description="The contact, for a friction or normal-force limit.")
    joint: str | None = Field(None, description="The joint, for a torque, displacement or URDF limit.")
    message: str = Field(description="The limit, in one sentence.")


class DirectionCapacity(_Model):
    """How much of one direction the grasp carries on top of its base load."""

    name: str = Field(description="+fx … -mz for the axes; 'sample k' or 'direction k' otherwise.")
    direction: Vector = Field(description="The direction d (force [N], moment [N·m]).")
    capacity: float | None = Field(
        description="λ*: the largest multiple of d held on top of the base load [units of d]; "
        "null when unbounded or when the base load is not held."
    )
    unbounded: bool = Field(description="Nothing bounds λ along d.")
    limited_by: str | None = Field(
        description="What stops λ, in one sentence; limits that bind together are all named, in order "
        "(contacts c2 and c3 slip)."
    )
    limit: LimitReached | None = Field(description="The first of limits.")
    limits: list[LimitReached] = Field(
        description="Every limit that stops λ, structured: those whose share of the duals is within 5 % of the "
        "largest, the contacts in input order, then the force and joint limits."
    )
    joint_displacement: Vector | None = Field(
        description="Δq at capacity from the current state [rad or m]; null for subspace internal."
    )
    gradients: Gradients | None = Field(
        None, description="With gradients=true: d capacity / d the load, the forces and the grasp's numbers."
    )


class ScoreGradients(Gradients):
    """The score's derivative: its weakest direction's capacity's (a tie of directions is a kink)."""

    direction: str | None = Field(description="The weakest direction whose derivative this is; null on a tie.")


class BaseLoad(_Model):
    """Whether the base load (the spec's load) is held, from the solve of it."""

    held: bool = Field(description="Every margin ≥ the required margin and every limit met.")
    status: str = Field(description="The solve's status.")
    margin: float | None = Field(description="The solve's worst margin [N].")
    message: str = Field(description="The solve's sentence.")
    validity: Validity = Field(
        description="Whether the base answer is inside the linear model, as a solve's: capacities are measured "
        "from it, so where it is outside, they are too."
    )


class Capacities(_Model):
    """Capacities in one subspace (active: the joints, the preload held; internal: every internal force free)."""

    base_load_held: bool = Field(description="The base load is held (else no capacity).")
    base: BaseLoad = Field(description="The solve of the base load.")
    score: float | None = Field(
        description="min λ* over the bounded directions [units of each direction]; null if none is bounded "
        "or the base load is not held."
    )
    weakest_direction: str | None = Field(description="Name of the direction with the score (the first of a tie).")
    weakest_directions: list[str] = Field(
        description="Every direction with the score (within 1e-6 relative, and absolute), in order."
    )
    directions: list[DirectionCapacity] = Field(description="Per direction, in the order given.")
    resisted_score: float | None = Field(
        description="min λ* over the bounded directions the grasp resists [units of each direction] (those no "
        "contact resists left out: unresisted_directions), to rank grasps whose score is 0 by such a direction (a "
        "hard-finger pinch about its axis); null as score is."
    )
    unresisted_directions: list[str] = Field(
        description="The directions no contact resists (capacity 0, limited by equilibrium), in order."
    )
    score_gradients: ScoreGradients | None = Field(
        None, description="With gradients=true: d score / d the load, the forces and the grasp's numbers."
    )


class MinFrictionScale(_Model):
    """The smallest scale κ* of every friction coefficient (μ → κ μ and γ → κ γ) that holds the base load."""

    scale: float | None = Field(
        description="κ* [-]: the feasible end of the last bisection bracket; null if none. κ scales μ and a soft "
        "finger's γ alike; 0 is frictionless in every component."
    )
    friction: list[float | None] = Field(description="κ* μ per contact [-]; null for contacts without μ.")
    tolerance: float = Field(description="Relative tolerance of κ* [-].")
    steps: int = Field(description="Feasibility programs solved (a count).")
    reason: str | None = Field(
        description="Why there is no κ*, when there is none; or why scale is only an upper bound (a grasp held at "
        "every scale tried, down to 2^-10, but not without friction)."
    )


class MinFriction(MinFrictionScale):
    internal: MinFrictionScale = Field(description="The same with every internal force free.")


class PositionCapacity(_Model):
    """One direction's capacity, bounded to first order for contact points within ε."""

    name: str = Field(description="The direction's name.")
    capacity: float | None = Field(description="λ* − ε Σ_i |∂λ*/∂c_i| [units of the direction]; null where reason.")
    reason: str | None = Field(description="Why there is no bound (a kink in the positions, no capacity); null.")


class PositionBounds(_Model):
    """First-order bounds for contact points within ε of the given ones (each its own way): the
    value less ε times the sum over contacts of its position gradient's length. First order: exact
    only as ε → 0."""

    epsilon: float = Field(description="ε, as asked [m].")
    margin: float | None = Field(
        description="The best margin (max_margin) of the tightened grasp, less ε Σ_i |∂margin/∂c_i| [N]; null where "
        "margin_reason."
    )
    margin_reason: str | None = Field(description="Why the margin has no bound; null when it has one.")
    score: float | None = Field(
        description="The smallest bounded capacity [units of its direction]; null where a capacity has no bound."
    )
    capacities: list[PositionCapacity] = Field(description="Per direction, in order.")


class Robust(Capacities):
    """The active margin and capacities of the grasp whose cones are the intersections of all the
    cones the uncertainty allows: they hold for every cone in it."""

    friction: float = Field(description="δ, as asked [-].")
    normal_angle: float = Field(description="α, as asked [rad].")
    contact_friction: list[float | None] = Field(
        description="Each contact's tightened μ′ [-] = tan(atan((1 − δ) μ) − α), 0 where α reaches atan((1 − δ) μ) "
        "(as 1e-12: only a push along the normal is certain); null where the contact has no friction."
    )
    position: PositionBounds | None = Field(None, description="With robust.position ε: the first-order bounds.")


class EvaluateResult(_Model):
    """Load capacity per direction, active and internal side by side; optionally the minimum friction."""

    name: str = Field(description="The spec's name.")
    message: str = Field(description="The verdict in one sentence.")
    required_margin: float = Field(description="The margin every contact keeps (objective.margin, default 0) [N].")
    length_scale: float = Field(description="L [m]: a unit of a moment axis is L N·m.")
    base_load_held: bool = Field(description="The base load is held in the active subspace.")
    base: BaseLoad = Field(description="The solve of the base load (active).")
    score: float | None = Field(description="The active capacity score [units of its direction] (Capacities.score).")
    weakest_direction: str | None = Field(description="Name of the direction with the active score (first of a tie).")
    weakest_directions: list[str] = Field(description="Every direction with the active score, in order.")
    directions: list[DirectionCapacity] = Field(description="Active capacity per direction.")
    resisted_score: float | None = Field(
        description="The active score over the directions the grasp resists [units of its direction]."
    )
    unresisted_directions: list[str] = Field(description="The directions no contact resists, in order.")
    score_gradients: ScoreGradients | None = Field(
        None, description="With gradients=true: d score / d the load, the forces and the grasp's numbers (active)."
    )
    internal: Capacities = Field(description="The same with every internal force free.")
    min_friction: MinFriction | None = Field(description="The minimum friction, when asked for; else null.")
    robust: Robust | None = Field(None, description="The robust margin and capacities, when asked for.")
    time_s: float = Field(description="Wall time of the evaluation [s].")
