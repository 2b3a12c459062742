"""The grasp spec's schema: every model and field of the one JSON document every surface reads
(docs/spec.md), with the per-field rules (finite numbers, unit vectors, positive coefficients,
sizes) as pydantic constraints. The checks across fields are :mod:`.checks`; :mod:`.spec` puts the
two together as :class:`~.spec.GraspSpec`.

Two forms share these models:

* geometry form: ``joints`` (a tree) and contact ``position``/``link``; ``G``,
  ``J`` and ``K`` are built from them (:mod:`solver.kinematics.matrices`);
* matrix form: ``matrices = {G, J, K}`` given directly; contacts still give
  ``model``, ``normal`` and friction so that the cones can be built.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Annotated, Any, Literal, Self

import numpy as np
from pydantic import (
    AfterValidator,
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Discriminator,
    Field,
    PrivateAttr,
    StringConstraints,
    Tag,
)
from pydantic_core import PydanticCustomError

from . import schema_rules as rules

MAX_CONTACTS = 256
MAX_JOINTS = 256
MAX_COMPONENTS = 6 * MAX_CONTACTS
#: Largest condition number accepted for a given stiffness matrix (eigenvalue ratio) [-].
MAX_CONDITION = 1e12

ContactModel = Literal["frictionless", "hard_finger", "soft_finger", "complete"]


@dataclass(frozen=True)
class ContactModelInfo:
    """What a contact model transmits (docs/method.md, conventions), written once for the package.

    ``moments``: per component of its block of ``t``, whether it is a moment (so the block's size
    is its length; one force or one moment is the one along the normal, the compiled kernels are
    given these as counts: solver/kernels/records.py ``Transmits``); ``friction``: μ bounds it
    (hard and soft fingers);
    ``torsion``: a moment about the normal, bounded by μ/γ (soft finger); ``bonded``: no friction
    limit and no margin, it may pull (complete).
    """

    moments: tuple[bool, ...]
    friction: bool = False
    torsion: bool = False
    bonded: bool = False

    @property
    def size(self) -> int:
        return len(self.moments)


CONTACT_MODELS: dict[str, ContactModelInfo] = {
    "frictionless": ContactModelInfo((False,)),
    "hard_finger": ContactModelInfo((False,) * 3, friction=True),
    "soft_finger": ContactModelInfo((False,) * 3 + (True,), friction=True, torsion=True),
    "complete": ContactModelInfo((False,) * 3 + (True,) * 3, bonded=True),
}

#: Size of a contact's block of ``t``, by model.
BLOCK_SIZE: dict[str, int] = {name: m.size for name, m in CONTACT_MODELS.items()}

#: The backends a spec's ``solver`` may name (each is a module of solver/optimisation/backends,
#: whose registry a test holds to this list; whether one is installed is checked when it is used).
KNOWN_SOLVERS = ("clarabel", "cvxpy", "osqp", "highs", "scs", "qpsolvers-clarabel")
#: A ``robot.urdf`` naming a robot shipped with graspopt: ``graspopt:NAME``.
SHIPPED_ROBOT = "graspopt:"


def _unit(v: tuple[float, float, float]) -> tuple[float, float, float]:
    # any non-zero vector is a direction (the schema says not [0, 0, 0]); a tiny one, whose norm
    # would lose digits (or be 0), is divided by its largest entry first
    n = math.hypot(*v)  # not numpy: this runs per vector of every spec
    if not n > 1e-150:
        top = max(abs(v[0]), abs(v[1]), abs(v[2]))
        if not top > 0.0:
            raise PydanticCustomError("zero_vector", "must be a non-zero vector")
        v = (v[0] / top, v[1] / top, v[2] / top)
        n = math.hypot(*v)
    return (v[0] / n, v[1] / n, v[2] / n)


# No control characters (NUL, newlines, escapes) in a name: checked by pydantic's own regex engine,
# and reported in words by spec_errors
PRINTABLE = r"^[^\x00-\x1f\x7f]*$"
Name = Annotated[str, StringConstraints(min_length=1, max_length=64, pattern=PRINTABLE)]
# Bounds keep every number far from overflow in the linear algebra (a spec in
# metres and newtons never comes near them); they are part of the schema.
# Strict: a number is a JSON number (an integer is fine), never a string such as "-4.9".
Number = Annotated[float, Field(ge=-1e9, le=1e9, strict=True)]
Vec3 = tuple[Number, Number, Number]
UnitVec3 = Annotated[Vec3, AfterValidator(_unit)]
Entry = Annotated[float, Field(ge=-1e15, le=1e15, strict=True)]
Row = Annotated[list[Entry], Field(max_length=MAX_COMPONENTS)]
Stiffness = Annotated[float, Field(ge=1e-9, le=1e12, strict=True)]
Compliance_ = Annotated[float, Field(ge=1e-15, le=1e6, strict=True)]
Coefficient = Annotated[float, Field(gt=0.0, le=1e3, strict=True)]
Bound = Annotated[float, Field(gt=0.0, le=1e9, strict=True)]
BoundList = Annotated[list[Bound], Field(max_length=MAX_JOINTS)]
Weight = Annotated[float, Field(ge=1e-6, le=1e6, strict=True)]
KeyedBounds = Annotated[dict[Name, Bound], Field(max_length=MAX_JOINTS)]

#: The tags of the joint bounds' two shapes: in an error's location, dropped (field_path).
PER_JOINT, BY_NAME = "per joint", "by name"


def _bounds_shape(v: Any) -> str | None:
    return BY_NAME if isinstance(v, dict) else (PER_JOINT if isinstance(v, list | tuple) else None)


#: Joint bounds: one number (made a list of one), one per joint, or keyed by joint name.
JointBounds = Annotated[
    Annotated[BoundList, Tag(PER_JOINT)] | Annotated[KeyedBounds, Tag(BY_NAME)],
    Discriminator(
        _bounds_shape,
        custom_error_type="bounds_shape",
        custom_error_message='give one number, one per joint [..], or by joint name {"joint": bound}',
    ),
]
Matrix = Annotated[list[Row], Field(max_length=MAX_COMPONENTS)]


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)


class Compliance(_Model):
    """Structural compliance of a contact (virtual springs): the same in every direction, or split
    along the normal (a simulator's contact, a pad that is stiffer in shear than in pressure)."""

    model_config = ConfigDict(json_schema_extra=rules.compliance_rules)

    linear: Compliance_ | None = Field(
        None, description="Translational compliance, the same in every direction [m/N]; or give normal and tangential."
    )
    normal: Compliance_ | None = Field(None, description="Translational compliance along the normal [m/N].")
    tangential: Compliance_ | None = Field(None, description="Translational compliance in the tangent plane [m/N].")
    angular: Compliance_ | None = Field(
        None, description="Rotational compliance [rad/(N·m)]: soft finger and complete contacts (their moments)."
    )
    torsional: Compliance_ | None = Field(
        None, description="Rotational compliance about the normal [rad/(N·m)], instead of angular there."
    )

    def errors(self, model: str) -> list[tuple[str, str]]:
        """What the contact's ``model`` needs and this does not give, as (field, message) under ``compliance``."""
        out = []
        split = self.normal is not None or self.tangential is not None
        if self.linear is not None and split:
            out.append(("linear", "give linear, or normal and tangential, not both"))
        elif self.linear is None and (self.normal is None or self.tangential is None):
            missing = "tangential" if self.normal is not None else ("normal" if split else "linear")
            out.append((missing, "required: give linear, or normal and tangential [m/N]"))
        info = CONTACT_MODELS[model]
        needs_angular = info.size == 6 or (info.torsion and self.torsional is None)
        if needs_angular and self.angular is None:
            out.append(("angular", f"required for a {model} contact [rad/(N·m)]"))
        return out

    def block(self, model: str, normal: np.ndarray) -> np.ndarray:
        """``C_s``'s block of one contact (b × b) in its components of ``t`` [m/N, rad/(N·m)]."""
        nn = np.outer(normal, normal)
        if self.linear is not None:
            forces = self.linear * np.eye(3)
        else:
            assert self.normal is not None and self.tangential is not None  # checked by errors()
            forces = self.tangential * np.eye(3) + (self.normal - self.tangential) * nn
        angular = self.angular if self.angular is not None else 0.0
        about_normal = self.torsional if self.torsional is not None else angular
        moments = angular * np.eye(3) + (about_normal - angular) * nn
        size = CONTACT_MODELS[model].size
        if size == 1:
            return np.array([[normal @ forces @ normal]])
        out = np.zeros((size, size))
        out[:3, :3] = forces
        if size == 4:
            out[3, 3] = about_normal
        elif size == 6:
            out[3:, 3:] = moments
        return out

    def diagonal(self, model: str) -> bool:
        """Whether ``C_s``'s block is diagonal in the world frame: no split along the normal
        (a soft finger's one moment is about the normal already)."""
        return self.linear is not None and (self.torsional is None or CONTACT_MODELS[model].size != 6)


class Joint(_Model):
    """One joint of the limb tree; its child link is named by the joint's name."""

    name: Name = Field(description="Name of the joint, and of the link it moves (contacts' link refers to it).")
    type: Literal["revolute", "prismatic"] = Field(
        "revolute", description="revolute (about axis, Δq in rad) or prismatic (along axis, Δq in m)."
    )
    axis: UnitVec3 = Field(
        description="Joint axis in the base frame (any non-zero vector; normalised).",
        json_schema_extra=rules.nonzero_vector,
    )
    origin: Vec3 = Field((0.0, 0.0, 0.0), description="A point on the axis [m].")
    parent: Name | None = Field(None, description="Parent joint; null = the base.")
    stiffness: Stiffness | None = Field(None, description="Servo stiffness [N·m/rad] (revolute) or [N/m] (prismatic).")


class Contact(_Model):
    """One contact between a limb (or the base) and the object."""

    model_config = ConfigDict(json_schema_extra=rules.contact_rules)

    name: Name = Field(description="Name of the contact, unique in the spec (results and messages use it).")
    link: Name | None = Field(
        None,
        description="Geometry form: the joint whose child link touches (one of joints[].name); URDF form: the "
        "URDF link. null = the base (palm, chest, ground). Required (null included) in both forms; not used "
        "in the matrix form.",
        json_schema_extra=rules.required_by_form,
    )
    position: Vec3 | None = Field(
        None,
        description="Contact point [m]: required in the geometry and URDF forms; not used in the matrix form.",
        json_schema_extra=rules.required_by_form,
    )
    normal: UnitVec3 = Field(
        description="Normal into the object (any non-zero vector; normalised).", json_schema_extra=rules.nonzero_vector
    )
    model: ContactModel = Field(
        "hard_finger",
        description="Contact model, one of: frictionless (normal force only, 1 component of t), hard_finger "
        "(point contact with friction, 3), soft_finger (also a moment about the normal, 4), complete (bonded, 6).",
    )
    friction: Coefficient | None = Field(
        None, description="Coulomb coefficient μ [-]: required for hard_finger (the default model) and soft_finger."
    )
    torsional_friction: Coefficient | None = Field(
        None, description="Soft finger γ [m]: |m_n| ≤ γ f_n with no tangential force (required for soft_finger)."
    )
    compliance: Compliance | None = Field(
        None, description="Structural compliance of the contact (geometry and URDF forms, unless stiffness_matrix)."
    )

    @property
    def mu(self) -> float:
        """μ where it bounds the contact's force (hard and soft fingers), else 0 [-]."""
        return self.friction if CONTACT_MODELS[self.model].friction and self.friction is not None else 0.0

    @property
    def torsion_gain(self) -> float:
        """μ/γ on a soft finger's moment about the normal [1/m], else 0: the cone's third component
        is this times the moment (docs/method.md, the friction cones)."""
        if not CONTACT_MODELS[self.model].torsion or self.friction is None or self.torsional_friction is None:
            return 0.0
        return self.friction / self.torsional_friction


class Load(_Model):
    """External wrench on the object, moment about the reference point."""

    force: Vec3 = Field((0.0, 0.0, 0.0), description="[N]")
    moment: Vec3 = Field((0.0, 0.0, 0.0), description="[N·m]")


#: What a load may be, said when it is neither.
LOAD_SHAPES = 'give {"force": [fx, fy, fz], "moment": [mx, my, mz]} or [fx, fy, fz, mx, my, mz] [N, N·m]'


def load_shape(v: Any) -> Any:
    """A load given as a 6-vector, as the compiled handle and ``--loads`` take it, in the dict form."""
    if isinstance(v, list | tuple):
        if len(v) != 6:
            raise PydanticCustomError("load_shape", f"a load as a list has 6 numbers, got {len(v)}; {LOAD_SHAPES}")
        return {"force": list(v[:3]), "moment": list(v[3:])}
    if not isinstance(v, dict | Load):
        raise PydanticCustomError("load_shape", LOAD_SHAPES)
    return v


def _either_load_shape(schema: dict[str, Any]) -> None:
    """The load's schema says both shapes it takes (the 6-vector is made the dict before validation)."""
    ref = schema.pop("$ref", None)
    shapes = schema.pop("allOf", None) or ([{"$ref": ref}] if ref else [])
    vector = {
        "type": "array",
        "items": {"type": "number", "minimum": -1e9, "maximum": 1e9},
        "minItems": 6,
        "maxItems": 6,
    }
    schema["anyOf"] = [*shapes, vector]


def _scalar_to_list(v: Any) -> Any:
    return [v] if isinstance(v, int | float) and not isinstance(v, bool) else v


class ObjectDisplacement(_Model):
    """Per-component bounds on the object's displacement Δu = (Δr, Δφ) (docs/results.md, validity)."""

    translation: Bound | None = Field(None, description="|Δr_k| ≤ translation for k = x, y, z [m]; null = none.")
    rotation: Bound | None = Field(None, description="|Δφ_k| ≤ rotation for k = x, y, z [rad]; null = none.")


class Limits(_Model):
    """Hard limits of the optimisation."""

    normal_force: tuple[Number, Number | None] = Field(
        (0.0, None), description="[f_min, f_max] on every normal force [N], f_max ≥ f_min; null = no upper bound."
    )
    joint_torque: Annotated[JointBounds | None, BeforeValidator(_scalar_to_list)] = Field(
        None,
        description="|τ_j| bound [N·m or N]: one number for all joints, one per joint (in the order of "
        "analysis.joint_names: the URDF's for a robot; a list has 1 or q entries), or by joint name (names of "
        "the spec's joints; joints left out are unbounded).",
        json_schema_extra=rules.one_number_or,
    )
    joint_displacement: Annotated[JointBounds | None, BeforeValidator(_scalar_to_list)] = Field(
        None,
        description="|Δq_j| bound on the set-points [rad for revolute, m for prismatic joints]: one number for all "
        "joints, one per joint (1 or q entries), or by joint name (joints left out are unbounded).",
        json_schema_extra=rules.one_number_or,
    )
    object_displacement: ObjectDisplacement | None = Field(
        None, description="Bounds on the object's displacement Δu; null = none."
    )


class LinearModel(_Model):
    """Thresholds of the small-displacement (linear) model that ``validity`` checks (docs/results.md, validity)."""

    max_rotation: Bound = Field(0.1, description="Largest joint or object rotation still linear [rad].")
    max_translation: Bound | None = Field(
        None,
        description="Largest prismatic-joint or object translation still linear [m]; "
        "null = 0.1 × the grasp's length scale.",
    )


class Objective(_Model):
    """What the optimiser minimises (docs/method.md, the optimisation)."""

    model_config = ConfigDict(json_schema_extra=rules.objective_rules)

    kind: Literal["max_margin", "min_force", "min_effort", "min_change"] = Field(
        "max_margin",
        description="One of: max_margin (maximise the worst friction margin), min_force (least Σ f_n or ‖t‖² "
        "with every margin ≥ margin), min_effort (least ‖J^T t‖²), min_change (least ‖y − y0‖²).",
    )
    margin: Number | None = Field(
        None, description="Required friction margin [N]: min_force needs it, others default 0."
    )
    norm: Literal["normal_sum", "squared"] = Field(
        "normal_sum", description="min_force: Σ f_n (normal_sum) or ‖t‖² (squared)."
    )
    joint_weights: Annotated[list[Weight], Field(max_length=MAX_JOINTS)] | None = Field(
        None,
        description="Per joint, w_j [1/rad or 1/m]: of the Δq that give the optimal forces, the one of least "
        "‖W Δq‖ (W = diag(w)) is returned; null = all 1 (a rad and a metre count alike).",
    )


class FrictionModel(_Model):
    """How friction cones enter the program."""

    kind: Literal["cone", "pyramid"] = Field(
        "cone", description="cone: the exact cones (a cone program); pyramid: inscribed polytopes (LP/QP)."
    )
    facets: int = Field(8, ge=3, le=64, strict=True, description="Pyramid facets (inscribed).")


class Matrices(_Model):
    """Matrix form: ``G`` (6×l), ``J`` (l×q), ``K`` (l×l, symmetric positive definite)."""

    model_config = ConfigDict(json_schema_extra=rules.matrices_rules)

    G: Matrix = Field(description="Grasp matrix, 6 × l, list of rows [1 on forces; m on moments from forces].")
    J: Matrix = Field(description="Hand Jacobian, l × q, list of rows [m/rad or 1, rad/rad].")
    K: Matrix | None = Field(
        None,
        description="Stiffness, l × l, symmetric positive definite, list of rows [N/m, N·m/rad]; null = built "
        "from joint_stiffness and the contacts' compliance as in the geometry form.",
    )
    joint_stiffness: Annotated[list[Stiffness], Field(max_length=MAX_JOINTS)] | None = Field(
        None,
        description="Per column of J, the servo's stiffness [N·m/rad or N/m], instead of K: then K = (C_s + J C_q "
        "J^T)^-1 and the joints' actual motion is known.",
    )
    joint_names: list[Name] | None = Field(
        None, max_length=MAX_JOINTS, description="Names of J's columns (the joints); null = j1, j2, …"
    )
    joint_types: list[Literal["revolute", "prismatic"]] | None = Field(
        None,
        max_length=MAX_JOINTS,
        description="Per column of J: the unit of Δq (rad or m) in the validity report; null = all revolute.",
    )


class Robot(_Model):
    """URDF form: the hand as planners hold it (kinematics by pinocchio, ``graspopt[urdf]``)."""

    urdf: Annotated[str, StringConstraints(min_length=1, max_length=4_000_000)] = Field(
        description="The URDF text, a shipped robot as graspopt:NAME, or (CLI and Python only) a file path.",
        json_schema_extra=rules.urdf_rule,
    )
    configuration: dict[Name, Number] = Field(
        default_factory=dict,
        description="Joint values [rad or m]; joints left out are at 0.",
        json_schema_extra=rules.closed_keys,
    )
    base_link: Name | None = Field(
        None, description="Frame of positions and normals (a link fixed to the root); null = the root."
    )
    joint_stiffness: Stiffness | dict[Name, Stiffness] | None = Field(
        None,
        description="Servo stiffness [N·m/rad or N/m]: one for all actuated joints, or one per joint.",
        json_schema_extra=rules.closed_keys,
    )
    actuated: list[Name] | None = Field(
        None, max_length=MAX_JOINTS, description="Joints the servos drive (the rest held rigid); null = all."
    )
    joint_limits: Literal["enforce", "ignore"] = Field(
        "enforce",
        description="enforce: q + Δq stays within each actuated joint's URDF position limits; ignore: it need not.",
    )


class SpecSchema(_Model):
    """The grasp spec's fields and what they give (:class:`~.spec.GraspSpec` adds the checks
    across fields)."""

    model_config = ConfigDict(json_schema_extra=rules.spec_rules)

    name: Annotated[str, StringConstraints(max_length=128)] = Field("grasp", description="Name of the grasp (echoed).")
    description: Annotated[str, StringConstraints(max_length=2000)] | None = Field(
        None, description="Free text about the grasp (ignored by the computation)."
    )
    reference_point: Vec3 = Field((0.0, 0.0, 0.0), description="Moment reference p [m].")
    joints: list[Joint] = Field(
        default_factory=list, max_length=MAX_JOINTS, description="Geometry form: the limb tree's joints (a list)."
    )
    contacts: list[Contact] = Field(
        min_length=1, max_length=MAX_CONTACTS, description="The contacts, in the order of t's blocks (a list)."
    )
    load: Annotated[Load, BeforeValidator(load_shape)] = Field(
        default_factory=Load,
        description="External wrench on the object (gravity, inertia, …): {force, moment}, or the 6-vector "
        "[fx, fy, fz, mx, my, mz] [N, N·m].",
        json_schema_extra=_either_load_shape,
    )
    current_forces: list[Number] | None = Field(
        None, max_length=MAX_COMPONENTS, description="Current t (l), e.g. measured [N, N·m]."
    )
    limits: Limits = Field(default_factory=Limits, description="Hard limits: forces, torques, displacements.")
    objective: Objective = Field(default_factory=Objective, description="What the optimiser minimises or maximises.")
    friction_model: FrictionModel = Field(default_factory=FrictionModel, description="Exact cones or pyramids.")
    solver: str = Field(
        "clarabel",
        description=f"Backend: one of {', '.join(KNOWN_SOLVERS)}.",
        json_schema_extra=rules.known(*KNOWN_SOLVERS),
    )
    stiffness_matrix: Matrix | None = Field(None, description="K (l×l) instead of compliances.")
    matrices: Matrices | None = Field(None, description="Matrix form: G, J and K given directly.")
    robot: Robot | None = Field(None, description="URDF form: the robot's URDF and configuration.")
    # The URDF form's kinematics, set by the step that reads the URDF (solver/kinematics/resolve.py),
    # and whether its robot.urdf may name a file (a local caller's spec, not a request body's).
    _kinematics: Any = PrivateAttr(None)
    _urdf_paths: bool = PrivateAttr(False)
    # its numbers (solver/kinematics/grasp.py), made once; a copy makes its own
    _grasp: Any = PrivateAttr(None)
    rank_tolerance: float = Field(1e-9, gt=0.0, lt=1e-2, strict=True, description="Rank decisions [-].")
    # None, not a default instance: pydantic deep-copies a model default on every validation
    linear_model: LinearModel | None = Field(
        None, description="Thresholds of the validity report; null = the defaults (0.1 rad, 0.1 × length scale)."
    )

    def model_copy(self, *, update: Mapping[str, Any] | None = None, deep: bool = False) -> Self:
        """pydantic's copy, without the numbers made of the original (its fields may differ)."""
        out = super().model_copy(update=update, deep=deep)
        out._grasp = None
        return out

    @property
    def l(self) -> int:  # noqa: E743 - the paper's name for the size of t
        return sum(BLOCK_SIZE[c.model] for c in self.contacts)

    @property
    def q(self) -> int:
        return len(self.joint_names)

    def wrench(self) -> np.ndarray:
        """The load ``w = (force, moment)`` [N, N·m]."""
        return np.array([*self.load.force, *self.load.moment])

    @property
    def joint_names(self) -> list[str]:
        if self.robot is not None:
            if self._kinematics is None:  # a bug of ours: every path to the numbers resolves first
                raise RuntimeError("the URDF form's joints are known once its URDF is read (solver.parse_spec)")
            return list(self._kinematics.joint_names)
        if self.matrices is None:
            return [j.name for j in self.joints]
        q = len(self.matrices.J[0])
        return self.matrices.joint_names or [f"j{i + 1}" for i in range(q)]
