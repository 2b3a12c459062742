from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..linalg import Array
from .records import ReadGains, Reading, ReadoutMaps

Bytes = NDArray[np.uint8]

def tie_cut(smallest: float, tie: float) -> float: ...

class Reader:
    def __init__(
        self,
        maps: ReadoutMaps,
        gains: ReadGains,
        sizes: tuple[int, int, int],
        names: list[str],
        length_scale: float,
        round_off: float,
        tie: float,
    ) -> None: ...
    def read(self, y: Array, y0: Array, t0: Array, w: Array, u: Array) -> Reading: ...
    def read_arrays(
        self, y: Array, y0: Array, t0: Array, w: Array, u: Array
    ) -> tuple[Array, Array | None, float | None]: ...
    def contacts(self, t: Array) -> list[dict[str, Any]]: ...
    def joint_displacement(self, y: Array, y0: Array) -> list[float] | None: ...

def moves(joints: Array, obj: Array, length_scale: float, prismatic: Bytes) -> tuple[Array, Array]: ...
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
) -> ReadoutMaps: ...
