"""The parametric program of a compiled grasp, assembled in one compiled call when it can be.

:func:`solver.optimisation.program.parametric_program` of :func:`build_problem` (``parametric=True``)
is the definition: readable, row by row, and what every other backend, the diagnosis and the
pyramids use. A new geometry solved with exact cones (the default) pays it once, in numpy calls
on rows of a dozen numbers; solver/kernels/parametric.pyx writes the same rows in the same order
from the grasp's matrices in one compiled call (tests/test_assembly.py holds the two equal).
"""

from __future__ import annotations

import numpy as np

from ..kernels import parametric as kernel
from ..kernels.records import ContactRows, Limits, Objective
from ..kinematics.matrices import transmits
from ..model.spec import GraspSpec
from ..subspaces.decomposition import Decomposition
from .problem import bounds_of, build_problem, position_bounds, subspace_basis, torsion_gains
from .program import ConeProgram, ParametricProgram, parametric_program

#: The kernel's code of each objective (``min_force`` by its norm).
OBJECTIVE_CODE = {"max_margin": 0, "normal_sum": 1, "squared": 2, "min_effort": 3, "min_change": 4}


def parametric_of(spec: GraspSpec, d: Decomposition, subspace: str = "active") -> ParametricProgram:
    """The parametric program of a validated spec over ``subspace`` (see the module docstring)."""
    if spec.friction_model.kind != "cone":  # the pyramids: the definition itself
        return parametric_program(build_problem(spec, d, subspace, parametric=True))
    m, lim, obj = d.matrices, spec.limits, spec.objective
    active = subspace == "active"
    contacts = spec.contacts
    f_max = lim.normal_force[1]
    moved = lim.object_displacement
    contact_rows = ContactRows(
        np.ascontiguousarray(m.wrench_map),
        np.ascontiguousarray(m.tangents),
        np.ascontiguousarray(m.normals),
        transmits(m.models),
        np.array([b.start for b in m.blocks], dtype=np.intc),
        np.array([c.friction or 0.0 for c in contacts]),
        torsion_gains(spec),
    )
    limits = Limits(
        lim.normal_force[0],
        np.nan if f_max is None else f_max,
        bounds_of(lim.joint_torque, spec.joint_names),
        bounds_of(lim.joint_displacement, spec.joint_names),
        position_bounds(spec),
        np.nan if moved is None or moved.translation is None else moved.translation,
        np.nan if moved is None or moved.rotation is None else moved.rotation,
    )
    moves = (np.ascontiguousarray(d.active_to_joints), np.ascontiguousarray(d.active_to_object)) if active else None
    objective = Objective(OBJECTIVE_CODE[obj.norm if obj.kind == "min_force" else obj.kind], obj.margin or 0.0)
    rows = kernel.parametric(
        np.ascontiguousarray(subspace_basis(d, subspace)),
        contact_rows,
        np.ascontiguousarray(m.J),
        moves,
        objective,
        limits,
    )
    e = rows.q0.shape[0] - (1 if rows.margin_index is not None else 0)
    program = ConeProgram(rows.P, rows.q0, rows.A, rows.b0, tuple(rows.cones), e, 0.0, rows.margin_index)
    return ParametricProgram(program, rows.A_theta, rows.P_theta, rows.q_theta, rows.P_theta_theta)
