import numpy as np

from ..linalg import Array
from .records import ContactRows, LimitRows, ObjectiveRows, ProgramRows

def parametric(
    basis: Array,
    contacts: ContactRows,
    J: Array,
    moves: tuple[Array, Array] | None,
    objective: ObjectiveRows,
    limits: LimitRows,
) -> ProgramRows: ...
def csc(m: Array) -> tuple[Array, np.ndarray, np.ndarray]: ...
