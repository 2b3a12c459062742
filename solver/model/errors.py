"""One exception tree for the whole package, defined here.

Every failure a caller can provoke is a :class:`GraspoptError`; the CLI and the
service map these (and only these) to user-facing errors: the CLI to one line and
exit 2, the service to an HTTP status (graspopt.service.statuses).

    GraspoptError
    ├── SpecError (also a ValueError)      a malformed spec, naming each field
    ├── URDFError (also a ValueError)      a robot's URDF, naming the spec field
    ├── UnknownExample (also a KeyError)   no shipped example of that name
    ├── SolverNotFound                     a backend unknown or not installed
    ├── SolverError                        a backend could not take or solve it
    ├── CliError                           a command-line input (file, option, extra)
    ├── RayNotAvailable                    graspopt batch --engine ray without Ray
    ├── SceneError (also a ValueError)     a MuJoCo scene the bridge cannot read, naming what
    └── BenchFileError                     a benchmark CSV that cannot be read
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator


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


class URDFError(GraspoptError, ValueError):
    """A URDF problem, with the spec field it concerns (``oversized``: a size limit)."""

    def __init__(self, field: str, message: str, oversized: bool = False):
        super().__init__(message)
        self.field = field
        self.oversized = oversized


class UnknownExample(GraspoptError, KeyError):
    """No example of that name ships with graspopt."""

    def __str__(self) -> str:
        return str(self.args[0])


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


@contextlib.contextmanager
def numerical_failures() -> Iterator[None]:
    """A factorisation that fails on a grasp's numbers (numpy's ``LinAlgError``) as a
    :class:`SolverError` on ``spec``: the grasp's scales, not the caller's code."""
    import numpy as np  # here: the errors are imported by what must not load the numerics (the CLI's --version)

    try:
        yield
    except np.linalg.LinAlgError as exc:
        raise SolverError(f"numerical failure: {exc}; check the spec's scales", field="spec") from exc


class SceneError(GraspoptError, ValueError):
    """A MuJoCo scene or state the bridge cannot turn into a grasp (graspopt.mujoco), with
    ``what`` it concerns: ``object``, ``hand``, a joint, actuator or contact by its MuJoCo name."""

    def __init__(self, what: str, message: str):
        super().__init__(f"{what}: {message}")
        self.what = what


class RayNotAvailable(GraspoptError):
    """Ray is not installed, or the cluster cannot be reached."""


class BenchFileError(GraspoptError):
    """A benchmark CSV that cannot be read."""


class GraspoptWarning(UserWarning):
    """What graspopt warns of: an input it takes that deserves a look (``warnings.warn``)."""


class CreepWarning(GraspoptWarning):
    """A MuJoCo scene read while it still creeps (slower than graspopt.mujoco's CREEP): its
    forces change slowly (graspopt.mujoco.settle)."""
