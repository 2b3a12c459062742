"""A spec read once for a caller that validates its own input: ``prepare(data, files=False)``.

A service checks a request's spec (its size, say) before it computes anything, then solves it.
:func:`prepare` validates and resolves the spec once and keeps what the validation remembered
(:mod:`..model.incremental`: a geometry posted again validates only its per-call fields), so that
:func:`~.solve.solve` of the :class:`Prepared` does neither again.
"""

from __future__ import annotations

from typing import Any, NamedTuple

from ..kinematics.resolve import resolved
from ..model import incremental
from ..model.spec import GraspSpec, validate_body, validate_spec


class Prepared(NamedTuple):
    """A validated, resolved spec and its remembered validation (None: not remembered). The spec
    may share its parts with the remembered one: read it, do not change it."""

    spec: GraspSpec
    known: incremental.Known | None


def prepare(data: GraspSpec | dict[str, Any] | str | bytes | Prepared, files: bool = True) -> Prepared:
    """Validate a spec and read its robot, remembering a dict spec's static part.

    ``files``: whether ``robot.urdf`` may name a file (a local caller's spec); False for input
    from elsewhere (a request body), whose URDF must be inline or shipped. A :class:`Prepared`
    is returned as it is.

    Raises
    ------
    SpecError
        Naming every offending field.
    """
    if isinstance(data, Prepared):
        return data
    spec, known = incremental.parse(data, resolved, validate_spec if files else validate_body)
    return Prepared(spec, known)
