"""The least joint motion that gives the optimal forces (docs/method.md, the joint displacements).

Where a displacement is bounded, the program moves along the fiber too: its variables are
``(y, z)`` and ``Δq = M_q (y − y0) + N z``, so that a bound never makes the forces worse than
some ``Δq`` within it allows. The forces depend on ``y`` alone; once it is found, every ``z``
within the bounds gives the same forces, and since ``M_q``'s columns are orthogonal to ``N``,
``‖Δq‖² = ‖M_q (y − y0)‖² + ‖z‖²``: the least ``Δq`` is the least-norm ``z`` of the polytope

    lower ≤ F_other x_other + F_z z + c ≤ upper

that the displacement boxes leave at that ``y``: a least-distance problem in ``r`` variables,
solved by DAQP (a dual active-set solver made for small dense QPs of exactly this kind, where
setting an interior-point solver up per call cost more than the grasp's own solve).
"""

from __future__ import annotations

from dataclasses import dataclass

import daqp
import numpy as np

from ..linalg import Array


@dataclass(frozen=True)
class FiberRows:
    """Every finite side of the displacement boxes as ``g − F_z z ≥ 0`` with ``g = h − F_x x``,
    ``x`` the problem's other columns (``y``, and in the parametric form ``t0``, ``y0``, ``u_w``)."""

    F_x: Array  # (k, width − r)
    F_z: Array  # (k, r)
    h: Array  # (k,)
    free: int  # columns before z: the y's

    def settled(self, y: Array, t0: Array, y0: Array, u_w: Array) -> Array:
        """A solution ``(y, z)`` of the program with its ``z`` the least-norm one within the bounds
        at that ``y`` (the parameters: ``t0`` [N, N·m], the current ``y0``, ``u_w`` [m, rad])."""
        free = self.free
        z = self.least(np.concatenate([y[:free], t0, y0, u_w]), y[free:])
        return np.concatenate([y[:free], z])

    def least(self, x: Array, found: Array) -> Array:
        """The least-norm ``z`` within the boxes at the other columns ``x``; ``found`` (the
        program's own ``z``, within them) when the QP has no answer."""
        r = self.F_z.shape[1]
        g = self.h - self.F_x @ x
        if np.all(g >= 0.0):  # z = 0 is within every bound: no joint moves along the fiber
            return np.zeros(r)
        # each bound as the program met it: an interior-point answer may sit a hair outside one it
        # rests on (its feasibility tolerance on the program's scale), and where two bounds pin z
        # that hair would leave no z at all
        g = np.maximum(g, self.F_z @ found)
        # min ½‖z‖² s.t. F_z z ≤ g (no lower side); exit flag 1: optimal
        z, _, exitflag, _ = daqp.solve(np.eye(r), np.zeros(r), self.F_z, g, np.full(len(g), -1e30), primal_tol=1e-10)
        return np.asarray(z) if exitflag == 1 else found
