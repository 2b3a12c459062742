from ..linalg import Array
from .records import ContactRows, Limits, Objective, ProgramRows

def parametric(
    basis: Array,
    contacts: ContactRows,
    J: Array,
    moves: tuple[Array, Array] | None,
    objective: Objective,
    limits: Limits,
) -> ProgramRows: ...
