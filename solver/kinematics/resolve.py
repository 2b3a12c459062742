"""A spec made ready for the numbers: the URDF form's robot read and the spec checked against it.

Validation (:func:`graspopt.solver.model.spec.validate_spec`) checks a spec's shape and every
field that needs no file; this step reads a URDF form's robot (pinocchio), checks the contacts'
links and the fields keyed or sized by its joints, and keeps the kinematics on the spec. It is a
step of its own so that the model layer never imports the kinematics; every path from a spec to
a number passes here (:func:`parse_spec`, or :func:`resolved` on an already validated spec).
"""

from __future__ import annotations

from typing import Any

from ..model.checks import joint_errors
from ..model.errors import SpecError, URDFError
from ..model.spec import GraspSpec, validate_spec
from . import urdf


def parse_spec(data: GraspSpec | dict[str, Any] | str | bytes) -> GraspSpec:
    """Validate a spec given as a model, a dict or JSON text (as a local caller: ``robot.urdf``
    may be a file path) and read its robot.

    Raises
    ------
    SpecError
        Naming every offending field.
    """
    return resolved(validate_spec(data))


def resolved(spec: GraspSpec) -> GraspSpec:
    """``spec`` itself, its URDF form's kinematics read once and kept on it (the other forms as
    they are). A file path in ``robot.urdf`` is read only when the spec was validated for a local
    caller.

    Raises
    ------
    SpecError
        A URDF, link or joint-keyed field the robot does not have; ``oversized`` past a URDF's
        size limits.
    """
    if spec.robot is None or spec._kinematics is not None:
        return spec
    try:
        kin = urdf.kinematics(spec.robot, spec._urdf_paths)
        for i, c in enumerate(spec.contacts):
            if c.link is not None:
                urdf.link_frame(kin.model, c.link, f"contacts[{i}].link")
    except URDFError as exc:
        raise SpecError([(exc.field, str(exc))], oversized=exc.oversized) from None
    errors = joint_errors(spec, list(kin.joint_names))
    if errors:
        raise SpecError(errors)
    spec._kinematics = kin
    return spec


def kinematics_of(spec: GraspSpec) -> urdf.Kinematics:
    """The URDF form's kinematics (read now if they were not yet)."""
    kin: urdf.Kinematics = resolved(spec)._kinematics
    return kin
