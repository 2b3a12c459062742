from ..linalg import Array

MODEL_CODES: dict[str, int]

def parametric(
    basis: Array,
    wrench_map: Array,
    tangents: Array,
    normals: Array,
    models: Array,
    starts: Array,
    friction: Array,
    torsion: Array,
    J: Array,
    moves: tuple[Array, Array] | None,
    objective: int,
    margin: float,
    f_min: float,
    f_max: float,
    torque_bound: Array | None,
    displacement_bound: Array | None,
    position_bounds: tuple[Array, Array] | None,
    translation_bound: float,
    rotation_bound: float,
) -> tuple[Array | None, Array, Array, Array, list[tuple[str, int]], int | None, Array, Array, Array, Array]: ...
