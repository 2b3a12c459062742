"""One exception tree for the whole package.

Every failure a caller can provoke is a :class:`GraspoptError`; the CLI and the
service map these (and only these) to user-facing errors.
"""

from __future__ import annotations


class GraspoptError(Exception):
    """Base of every error raised on purpose by graspopt."""


class SpecError(GraspoptError, ValueError):
    """A grasp spec is malformed.

    Parameters
    ----------
    errors
        ``(field, message)`` pairs; ``field`` is a path such as
        ``contacts[2].normal`` (empty for the spec as a whole).
    oversized
        True when a size limit was exceeded (too many contacts, joints, rows):
        the spec is refused rather than computed.
    """

    def __init__(self, errors: list[tuple[str, str]], oversized: bool = False):
        self.errors = list(errors)
        self.oversized = oversized
        super().__init__("; ".join(f"{f}: {m}" if f else m for f, m in self.errors))


class CliError(GraspoptError):
    """A command-line input problem (a file, an option's JSON, a missing extra), in one line."""


class SolverNotFound(GraspoptError):
    """The requested backend is unknown or not installed."""


class SolverError(GraspoptError):
    """A backend cannot take this problem, or the numerics failed.

    ``field`` names what the caller could change: ``solver`` (another backend)
    or ``spec`` (the grasp itself, e.g. numbers too ill-conditioned to factor).
    """

    def __init__(self, message: str, field: str = "solver"):
        super().__init__(message)
        self.field = field


def status_of(exc: Exception) -> tuple[int, list[tuple[str, str]]]:
    """The HTTP status the service answers for one of graspopt's errors, and its field errors.

    413 for a size limit, 404 for an unknown example, 422 for everything else the caller
    can mend; pydantic's ValidationError is read as a spec error. Anything else is re-raised.
    """
    from pydantic import ValidationError

    from .examples import UnknownExample
    from .spec import spec_error

    if isinstance(exc, ValidationError):
        exc = spec_error(exc)
    if isinstance(exc, SpecError):
        return (413 if exc.oversized else 422), exc.errors
    if isinstance(exc, UnknownExample):
        return 404, [("name", str(exc))]
    if isinstance(exc, SolverNotFound):
        return 422, [("solver", str(exc))]
    if isinstance(exc, SolverError):
        return 422, [(exc.field, str(exc))]
    raise exc


def error_body(errors: list[tuple[str, str]]) -> dict[str, object]:
    """The body of every error answer: ``{"message", "errors": [{"field", "message"}]}``."""
    return {
        "message": "; ".join(f"{f}: {m}" if f else m for f, m in errors),
        "errors": [{"field": f, "message": m} for f, m in errors],
    }
