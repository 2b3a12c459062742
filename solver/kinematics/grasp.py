"""The numeric grasp: a validated spec's numbers, made once, which the numerics below take.

The spec is the user's words; the layers below the results (the subspaces, the optimisation)
take these numbers instead: the geometry's key (which the decomposition's cache shares across
specs of the same geometry) and its matrices (built when first asked), the names, the
objective, the limits as arrays in the joints' order, the friction model, and the spec's own
load and current forces as arrays. A call with another load passes that load as an array;
nothing below makes a spec again. Made by :func:`grasp_of` from a resolved spec and kept on it,
as pinocchio keeps its Model apart from its Data.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace
from functools import cached_property
from typing import Any

import numpy as np

from ..linalg import Array
from ..model.incremental import PER_CALL_FIELDS, Known
from ..model.schema import LinearModel
from ..model.spec import GraspSpec
from .matrices import GraspMatrices, grasp_matrices
from .plausibility import checks_of
from .resolve import kinematics_of

#: Spec fields that do not change G, J, K (so not the decomposition). Listed by exclusion: a field
#: added later counts as geometry until said otherwise.
NOT_GEOMETRY = {"name", "description", "load", "current_forces", "limits", "objective", "friction_model", "solver"}
#: Spec fields besides the geometry that shape a program (the limits, the objective, the friction
#: model): with the geometry, every field but a call's own (PER_CALL_FIELDS).
PROGRAM_FIELDS = NOT_GEOMETRY - set(PER_CALL_FIELDS)
#: The validity thresholds where the spec gives none.
LINEAR_MODEL = LinearModel()


@dataclass(frozen=True)
class Goal:
    """The objective: ``kind`` (``max_margin``, ``min_force``, ``min_effort``, ``min_change``),
    ``norm`` (``min_force``'s: ``normal_sum`` or ``squared``), the required ``margin`` [N] (0 where
    none is given) and the joints' ``weights`` of ``Δq``'s metric (None: unweighted)."""

    kind: str
    norm: str
    margin: float
    weights: Array | None

    @property
    def code(self) -> str:
        """The objective as the kernel names it: ``min_force`` by its norm."""
        return self.norm if self.kind == "min_force" else self.kind


@dataclass(frozen=True)
class Bounds:
    """The limits as numbers, in the joints' order.

    ``normal_force`` (f_min, f_max) [N], f_max ``inf`` where unbounded; ``joint_torque`` and
    ``joint_displacement`` (q,) [N·m or N, rad or m], ``inf`` for a joint left out, None where not
    given; ``joint_position`` the URDF's position limits as bounds on ``Δq``
    ``(q_min − q, q_max − q)`` where the spec enforces them and one is finite, with
    ``configuration`` ``q`` (the box's offset); ``translation`` [m] and ``rotation`` [rad] the
    object's displacement bounds, None where not given.
    """

    normal_force: tuple[float, float]
    joint_torque: Array | None
    joint_displacement: Array | None
    joint_position: tuple[Array, Array] | None
    configuration: Array | None
    translation: float | None
    rotation: float | None

    @property
    def displacement_bounded(self) -> bool:
        """Whether any limit bounds a displacement (a joint's, a position's or the object's)."""
        moved = self.translation is not None or self.rotation is not None
        return self.joint_displacement is not None or self.joint_position is not None or moved


@dataclass(frozen=True)
class Grasp:
    """A validated spec's numbers (see the module). ``geometry`` keys the decomposition, and with
    ``program`` (the limits, objective and friction model as the spec states them) a program's;
    ``facets`` is the pyramids' (None: exact cones); ``linear_model`` the validity thresholds as
    given, ``(max_rotation [rad], max_translation [m] or None: a fraction of the length scale)``;
    ``load`` (6,) [N, N·m] and ``current_forces`` (l,) [N, N·m] or None are the spec's own call
    data, with its ``name`` and the ``solver`` it names. The matrices and the physical checks are
    made when first asked."""

    geometry: str
    program: str
    contact_names: tuple[str, ...]
    joint_names: tuple[str, ...]
    rank_tolerance: float
    goal: Goal
    bounds: Bounds
    facets: int | None
    linear_model: tuple[float, float | None]
    load: Array
    current_forces: Array | None
    name: str
    solver: str
    _matrices: Callable[[], GraspMatrices] = field(repr=False, compare=False)
    _checks: Callable[[GraspMatrices], list[dict[str, Any]]] = field(repr=False, compare=False)

    def at(self, load: Array, current_forces: Array | None) -> Grasp:
        """The same grasp for another call: ``load`` (6,) [N, N·m] and ``current_forces`` (l,)
        [N, N·m] or None."""
        return replace(self, load=load, current_forces=current_forces)

    @cached_property
    def matrices(self) -> GraspMatrices:
        """``G``, ``J``, ``K`` and the contacts' data, built when first asked."""
        return self._matrices()

    def called(self, load: Array, current_forces: Array | None, name: str, solver: str) -> Grasp:
        """This grasp for another call of a spec equal to its own but in the call's fields: its load
        (6,) [N, N·m], current forces (l,) [N, N·m] or None, name and solver. Its matrices, once
        built, are shared. (Its fields copied with these four set: ``dataclasses.replace`` runs
        ``__init__`` over all fifteen, twice the time, on every warm solve.)"""
        out = object.__new__(Grasp)
        out.__dict__.update(self.__dict__, load=load, current_forces=current_forces, name=name, solver=solver)
        return out

    def checks(self, m: GraspMatrices) -> list[dict[str, Any]]:
        """The grasp's physical checks (:mod:`.plausibility`), with its matrices ``m`` (made once:
        the decomposition's)."""
        return self._checks(m)


def grasp_of(spec: GraspSpec, known: Known | None = None) -> Grasp:
    """The numeric grasp of a resolved spec, made once and kept on it (``known``: the spec's
    remembered validation, which keeps the grasp of its static part: a spec that differs from it
    only in a call's fields takes that grasp with its own call data, and none is made afresh)."""
    if known is not None and known.grasp is not None:
        return _for_call(known.grasp, spec)
    made: Grasp | None = spec._grasp
    if made is None:
        made = _made(spec)
        spec._grasp = made
    if known is not None:
        known.grasp = made
    return made


def _for_call(static: Grasp, spec: GraspSpec) -> Grasp:
    """``static`` (the grasp of a spec equal to ``spec`` but in :data:`PER_CALL_FIELDS`) with
    ``spec``'s own call fields."""
    forces = None if spec.current_forces is None else np.asarray(spec.current_forces, dtype=float)
    return static.called(spec.wrench(), forces, spec.name, spec.solver)


def _made(spec: GraspSpec) -> Grasp:
    position, configuration = _position_bounds(spec)
    checked = checks_of(spec)
    obj, lim, names = spec.objective, spec.limits, spec.joint_names
    weights = None if obj.joint_weights is None else np.asarray(obj.joint_weights, dtype=float)
    f_max, moved = lim.normal_force[1], lim.object_displacement
    bounds = Bounds(
        (float(lim.normal_force[0]), np.inf if f_max is None else float(f_max)),
        bounds_of(lim.joint_torque, names),
        bounds_of(lim.joint_displacement, names),
        position,
        configuration,
        None if moved is None else moved.translation,
        None if moved is None else moved.rotation,
    )
    forces = None if spec.current_forces is None else np.asarray(spec.current_forces, dtype=float)
    lm = spec.linear_model or LINEAR_MODEL
    return Grasp(
        geometry=spec.model_dump_json(exclude=NOT_GEOMETRY),
        program=spec.model_dump_json(include=PROGRAM_FIELDS),
        contact_names=tuple(c.name for c in spec.contacts),
        joint_names=tuple(names),
        rank_tolerance=spec.rank_tolerance,
        goal=Goal(obj.kind, obj.norm, float(obj.margin or 0.0), weights),
        bounds=bounds,
        facets=spec.friction_model.facets if spec.friction_model.kind == "pyramid" else None,
        linear_model=(lm.max_rotation, lm.max_translation),
        load=spec.wrench(),
        current_forces=forces,
        name=spec.name,
        solver=spec.solver,
        _matrices=lambda: grasp_matrices(spec),
        _checks=checked,
    )


def bounds_of(given: list[float] | dict[str, float] | None, names: list[str] | tuple[str, ...]) -> Array | None:
    """A bound given as one number, one per row or by name, as one per name (None: no bound; a name
    left out of the keyed form: inf, no row)."""
    if given is None:
        return None
    if isinstance(given, dict):
        return np.array([given.get(n, np.inf) for n in names], dtype=float)
    return np.resize(np.asarray(given, dtype=float), len(names))


def _position_bounds(spec: GraspSpec) -> tuple[tuple[Array, Array] | None, Array | None]:
    """The URDF's position limits as bounds on ``Δq`` and the configuration, where the spec
    enforces them and one is finite; (None, None) otherwise."""
    robot = spec.robot
    if robot is None or robot.joint_limits != "enforce":
        return None, None
    kin = kinematics_of(spec)
    if not (np.isfinite(kin.lower).any() or np.isfinite(kin.upper).any()):
        return None, None
    return (kin.lower - kin.position, kin.upper - kin.position), kin.position
