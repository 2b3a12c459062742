from collections.abc import Callable

from ..linalg import Array

def decompose(
    G: Array, J: Array, K: Array, unit_scale: Array, L: float, tol: float, probe: Callable[[int, int], Array]
) -> tuple[int, Array, Array, Array, Array, Array, Array, Array, Array, Array, Array, Array]: ...
