"""Models of the results (docs/results.md), for the OpenAPI document and for validation.

``solve`` and ``analyse`` return plain dicts (JSON-ready, fast); these models
say what is in them, field by field, with units, and tests hold the dicts to them.
"""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field

Vector = list[float]
Matrix = list[list[float]]


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid")


class Analysis(_Model):
    """The subspaces of a grasp (docs/method.md, the decomposition)."""

    l: int = Field(description="Components of t (contact-force vector).")
    q: int = Field(description="Joints.")
    rank_G: int = Field(description="Rank of the grasp matrix G.")
    h: int = Field(description="Dimension of the internal forces N(G): l − rank G.")
    e: int = Field(description="Dimension of the active internal forces (joints control them).")
    p: int = Field(description="Dimension of the preload internal forces (joints cannot change them).")
    E: Matrix | None = Field(
        description="Basis of the active internal forces, l × e, list of rows [N, N·m]; "
        "in a solve result only when asked for (bases), else null."
    )
    P: Matrix | None = Field(
        description="Basis of the preload internal forces, l × p, list of rows [N, N·m]; "
        "in a solve result only when asked for (bases), else null."
    )
    joint_redundancy: int = Field(
        description="r = q − e: dimensions of joint motion that change no contact force (the hand carrying the "
        "object rigidly, or links that touch nothing move); Δq is the least-norm one of its fiber (least ‖W Δq‖ "
        "with objective.joint_weights)."
    )
    fiber: Matrix | None = Field(
        description="Orthonormal basis N of those joint motions, q × r, list of rows [rad or m]; only when asked "
        "for (bases), else null."
    )
    rank_tolerance: float = Field(description="Tolerance of every rank decision [-].")
    length_scale: float = Field(description="L [m]: moments divided by L compare with forces.")
    unresisted_object_motions: Matrix = Field(
        description="Object twists (Δr [m], Δφ [rad]) that no contact resists, one per row (max entry 1)."
    )
    load_balanced: bool = Field(description="False when the load has a component outside range(G).")
    unbalanced_load: Vector = Field(description="That component (force [N], moment [N·m]); zeros when balanced.")
    joint_names: list[str] = Field(description="Joint order of q, Δq and τ.")


class Parts(_Model):
    """The unique split of t (docs/method.md, the decomposition), each a vector like t [N, N·m]."""

    load: Vector = Field(description="−G_K^+ w: the load sharing with the joints held still [N, N·m].")
    active: Vector = Field(description="E y: what the joints set [N, N·m].")
    preload: Vector = Field(description="P s0: held from the current forces [N, N·m].")


class ContactFrame(_Model):
    """A contact's force and moment along its normal and two tangents (docs/results.md)."""

    axes: list[Vector] = Field(description="(n, o1, o2): the normal into the object and the tangents, world frame.")
    force: Vector = Field(description="(f_n, f_o1, f_o2) [N].")
    moment: Vector = Field(description="(m_n, m_o1, m_o2) [N·m].")


class ContactResult(_Model):
    """One contact's share of t and its friction margin."""

    name: str = Field(description="Name of the contact.")
    force: Vector = Field(description="Contact force on the object, world frame [N].")
    moment: Vector = Field(description="Contact moment on the object, world frame [N·m].")
    normal_force: float = Field(description="f_n = f · n [N] (negative: the contact pulls).")
    tangential_force: float = Field(description="‖f_t‖ [N].")
    normal_moment: float = Field(description="m_n = m · n [N·m].")
    margin: float | None = Field(
        description="Friction margin [N] (docs/results.md, margins); null for complete contacts."
    )
    contact_frame: ContactFrame | None = Field(
        None, description="With frame=contact: the force and moment in the contact's own frame."
    )


class InfeasibilityEntry(_Model):
    """One limit that cannot hold, and by how much it would have to give."""

    constraint: str = Field(description="The spec field of the limit.")
    kind: Literal[
        "normal_force_min",
        "normal_force_max",
        "joint_torque_max",
        "joint_torque_min",
        "joint_displacement_max",
        "joint_displacement_min",
        "joint_position_max",
        "joint_position_min",
        "object_translation_max",
        "object_translation_min",
        "object_rotation_max",
        "object_rotation_min",
        "margin",
        "equilibrium",
    ] = Field(description="Which limit, and which side of it (_max: the upper bound, _min: the lower).")
    contact: str | None = Field(None, description="The contact, for a normal-force limit.")
    joint: str | None = Field(None, description="The joint, for a torque, displacement or URDF position limit.")
    violation: float = Field(
        description="How far the best reachable grasp is beyond the limit [N, N·m, rad or m, as `unit` says]."
    )
    unit: str = Field(description="Unit of `violation`: N, N·m, rad or m.")
    message: str = Field(description="The limit, the value it would need and its bound, in one sentence.")


class Check(_Model):
    """One physical check a well-formed spec fails."""

    field: str = Field(description="The spec field it is about, e.g. contacts[1].normal.")
    message: str = Field(description="What looks wrong, and what to check, in one sentence.")


class Thresholds(_Model):
    rotation: float = Field(description="Largest joint or object rotation counted as small [rad].")
    translation: float = Field(description="Largest prismatic-joint or object translation counted as small [m].")


class Validity(_Model):
    """Is the answer inside the small-displacement (linear) model? (null values: no displacements)."""

    max_joint_displacement: float | None = Field(
        description="Largest motion of a revolute joint [rad]: of joint_motion, or of Δq where joints_judged "
        "is set_point."
    )
    max_prismatic_displacement: float | None = Field(description="Largest motion of a prismatic joint [m], likewise.")
    max_object_rotation: float | None = Field(
        description="Largest component of |Δφ| [rad], of the whole object displacement (load part included)."
    )
    max_object_translation: float | None = Field(description="Largest component of |Δr| [m], likewise.")
    joints_judged: Literal["motion", "set_point"] = Field(
        description="motion: the joints' actual motion is judged (the servos' compliance is known); set_point: "
        "their set-point change Δq (matrix form or stiffness_matrix: the servos' share of K is not known)."
    )
    thresholds: Thresholds = Field(description="The thresholds used (spec field linear_model).")
    linear_model_ok: bool | None = Field(
        description="Every displacement within its threshold; null when there are none (subspace internal)."
    )
    warnings: list[str] = Field(description="One sentence per displacement beyond its threshold.")


class DisplacementParts(_Model):
    """The object's displacement as the sum of what the load change and the joints do."""

    load: Vector = Field(description="(G K G^T)^+ Δw: under the load change Δw, the set-points held [m, rad].")
    active: Vector = Field(description="What Δq adds with the load held [m, rad].")


class ObjectiveValue(_Model):
    """The objective the optimiser used and its value at the answer."""

    kind: str = Field(description="The objective's kind, as in the spec.")
    value: float | None = Field(
        description="max_margin: the worst margin [N]; min_force: Σ f_n [N] or ‖t‖² [N²]; min_effort: ‖τ‖² "
        "[(N·m)²]; min_change: ‖y − y0‖² [N²]; null when there is none (unbalanced, solver_error)."
    )


class SolverInfo(_Model):
    """Which backend ran, and what it said."""

    backend: str = Field(description="Name of the backend (clarabel, cvxpy, qpsolvers:osqp, …).")
    status: str = Field(description="The backend's own word for how it ended.")
    iterations: int | None = Field(description="The backend's iteration count (a count; null if not reported).")
    solve_time_s: float = Field(description="The backend's own solve time [s].")
    total_time_s: float = Field(description="Wall time of the whole solve call [s].")


#: Derivatives, one per number; null where the value has a kink in that number.
Entries = list[float | None]


class ContactGradient(_Model):
    """d value / d one contact's numbers (per unit of the value: N for a margin or a force sum)."""

    name: str = Field(description="The contact's name.")
    position: Entries | None = Field(description="d / d position [per m]; null in the matrix form.")
    normal: Entries | None = Field(
        description="d / d normal: in the plane perpendicular to the unit normal, the derivative along each tangent "
        "of a unit normal turned that way [per rad]."
    )
    friction: float | None = Field(description="d / d μ [per unit μ]; null where the model has no friction.")
    torsional_friction: float | None = Field(description="d / d γ [per m]; null where the model has none.")
    compliance: dict[str, float | None] | None = Field(
        description="d / d each given compliance field [per m/N or per rad/(N·m)]; null where K is given whole."
    )


class JointGradient(_Model):
    """d value / d one joint's numbers."""

    name: str = Field(description="The joint's name.")
    stiffness: float | None = Field(
        description="d / d its servo stiffness [per N·m/rad or per N/m]; null where K is given whole."
    )
    configuration: float | None = Field(
        description="URDF form: d / d its value in robot.configuration, the contact points fixed on their links "
        "[per rad or per m]; null in the other forms."
    )


class Gradients(_Model):
    """The derivative of ``objective.value`` at the optimum (the envelope theorem on the program's
    multipliers)."""

    load: Entries | None = Field(
        description="d value / d load, (force, moment): per N and per N·m; null where it has none."
    )
    current_forces: Entries | None = Field(
        description="d value / d current_forces, in the order of t [per N, per N·m]; null without current_forces "
        "or where it has none."
    )
    contacts: list[ContactGradient] | None = Field(
        description="Per contact, in input order, d value / d its position, normal, friction and compliance; null "
        "where the value has no derivative in the geometry."
    )
    joints: list[JointGradient] | None = Field(
        description="Per joint, d value / d its servo stiffness; null where the value has no derivative in the "
        "geometry."
    )
    differentiable: bool = Field(
        description="Whether the value has a derivative in every number above; where it has none in one, that "
        "number is null (a kink: the value's derivative differs on each side) and reason says why."
    )
    reason: str | None = Field(
        description="Why not: no optimum, an unbalanced load, a limit met exactly with a zero multiplier, limits "
        "that bind without independent gradients (the multipliers not unique), an optimum that is not unique (no "
        "derivative in the geometry), another backend; null when it has one."
    )


class SolveResult(_Model):
    """The best contact forces the joints can reach, and how to reach them."""

    name: str = Field(description="The spec's name.")
    status: Literal["optimal", "infeasible", "unbounded", "unbalanced", "solver_error"] = Field(
        description="optimal; infeasible (the hard limits cannot all hold: the best reachable grasp is shown); "
        "unbounded; unbalanced (the load has a component no contact can resist: no margin); solver_error."
    )
    holds: bool = Field(description="The limits hold and every margin is ≥ 0 (the model's verdict; see validity).")
    margin: float | None = Field(description="The smallest friction margin [N].")
    weakest_contact: str | None = Field(
        description="Name of the contact with the smallest margin (ties: the first in input order); null if none."
    )
    weakest_contacts: list[str] = Field(
        description="Every contact with the smallest margin (margins within 1e-6 relative, and absolute in N, "
        "tie), in input order; empty if none."
    )
    slips_first: str | None = Field(description="The contact with the most negative margin, when the grasp slips.")
    message: str = Field(description="The verdict in one sentence (the spec's checks, then validity warnings first).")
    checks: list[Check] = Field(
        description="A well-formed spec that looks physically wrong: a normal pointing away from the object, "
        "positions that look like mm; empty when none. The answer is computed as given."
    )
    infeasibility: list[InfeasibilityEntry] = Field(
        description="What blocks, one entry per limit that cannot hold (empty when none)."
    )
    validity: Validity = Field(description="Whether the answer is inside the small-displacement model.")
    analysis: Analysis = Field(description="The subspaces of the grasp.")
    t: Vector = Field(description="Contact forces and moments, contact by contact [N, N·m].")
    parts: Parts = Field(description="The unique split of t into load, active and preload parts.")
    y: Vector = Field(
        description="Active coordinates [N]: t = −G_K^+ w + E y + P s0 (E's columns are unit in force terms)."
    )
    y0: Vector = Field(description="Active coordinates of current_forces [N] (zeros if none).")
    contacts: list[ContactResult] = Field(description="Per contact, in input order.")
    joint_displacement: Vector | None = Field(
        description="Δq: the joints' set-point (servo reference) change to send [rad or m]; the least-norm one "
        "(least ‖W Δq‖ with objective.joint_weights)."
    )
    joint_motion: Vector | None = Field(
        description="The joints' actual motion Δq − C_q J^T Δt [rad or m] (the servos' springs wind up); null "
        "where the servos' compliance is not known (matrix form, stiffness_matrix) or there is no Δq."
    )
    object_displacement: Vector | None = Field(
        description="Δu: the object's whole displacement (Δr [m], Δφ [rad]) from the reference state (the "
        "current_forces' when given, else the unloaded one), its load part included."
    )
    object_displacement_parts: DisplacementParts | None = Field(
        description="The split of object_displacement: the load change's part and the active part."
    )
    joint_torques: Vector = Field(description="τ = J^T t [N·m or N].")
    objective: ObjectiveValue = Field(description="The objective and its value.")
    solver: SolverInfo = Field(description="The backend's report.")
    gradients: Gradients | None = Field(
        None, description="With gradients=true: the derivative of objective.value (docs/results.md, gradients)."
    )


class SceneContact(_Model):
    name: str = Field(description="The contact.")
    model: str = Field(description="Its contact model.")
    friction: float | None = Field(description="μ [-]; null when it has none.")
    position: Vector = Field(description="Contact point [m].")
    normal: Vector = Field(description="Unit normal, into the object [-].")


class SceneJoint(_Model):
    name: str = Field(description="The joint.")
    origin: Vector = Field(description="A point of its axis [m] (at the configuration, for a URDF).")
    prismatic: bool = Field(description="Prismatic (else revolute).")


class Scene(_Model):
    """What a picture of the grasp shows besides its forces, in the frame of the spec's positions."""

    contacts: list[SceneContact] = Field(description="Per contact, in input order.")
    joints: list[SceneJoint] = Field(description="The joints (movable ones, for a URDF).")
    limbs: list[list[Vector]] = Field(description="Segments [m]: joint to joint, joint to the contacts on its link.")
    reference_point: Vector = Field(description="The reference point [m].")
    extent: float = Field(description="The largest distance between the points above [m].")
