from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..linalg import Array

class Reader:
    def __init__(
        self,
        first: Array,
        inverse_units: Array,
        part_units: Array,
        y_gains: Array,
        u_gains: Array,
        second: Array,
        l: int,
        q: int,
        b: int,
        names: list[str],
        normal_gains: Array,
        cone_gains: Array,
        bonded: NDArray[np.uint8],
        torque_gains: Array,
        prismatic: NDArray[np.uint8],
        length_scale: float,
        round_off: float,
        tie: float,
    ) -> None: ...
    def read(
        self, y: Array, y0: Array, t0: Array, w: Array, u: Array
    ) -> tuple[
        list[float],
        list[float],
        list[float],
        list[float],
        list[float] | None,
        list[float] | None,
        list[float] | None,
        list[float] | None,
        list[float] | None,
        list[dict[str, Any]],
        list[float],
        float | None,
        list[str],
        tuple[float, int, float, int, float, int, float, int] | None,
    ]: ...

def moves(joints: Array, obj: Array, length_scale: float) -> tuple[Array, Array]: ...
def maps(
    basis: Array,
    load_map: Array,
    moving_y: Array | None,
    moving_u: Array | None,
    unit_scale: Array,
    normals: Array,
    wrench_map: Array,
    torsion: Array,
    J: Array,
    length_scale: float,
) -> tuple[Array, Array, Array, Array, Array, Array]: ...
