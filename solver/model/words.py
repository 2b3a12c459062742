"""How graspopt words lists and loads in its messages (for the layers above, from one place)."""

from __future__ import annotations

import numpy as np

from ..linalg import Array, chop

_AXES = ("x", "y", "z")


def _axis(v: Array) -> tuple[str, float]:
    """``("y", -0.5)`` for a vector along a world axis, else ``("(0.6, 0.8, 0)", |v|)``."""
    n = float(np.linalg.norm(v))
    k = int(np.argmax(np.abs(v)))
    if abs(v[k]) >= (1.0 - 1e-9) * n:
        return _AXES[k], float(v[k])
    u = v / n
    return "(" + ", ".join(f"{x:.3g}" for x in u + 0.0) + ")", n


def _part(v: Array, what: str, prep: str, unit: str) -> str | None:
    if not np.any(v):
        return None
    axis, value = _axis(v)
    return f"{what} {prep} {axis}, {value:.4g} {unit}"


def _motion(u: Array, tol: float = 1e-9) -> str:
    """A twist ``(Δr, Δφ)`` (moments about the reference point) in words."""
    dr, dphi = u[:3], u[3:]
    if np.linalg.norm(dphi) <= tol:
        return f"translate along {_axis(dr)[0]}"
    axis = _axis(dphi)[0]
    if np.linalg.norm(dr) <= tol:
        return f"rotate about {axis} through the reference point"
    w2 = float(dphi @ dphi)
    if abs(float(dr @ dphi)) <= tol * np.sqrt(w2) * np.linalg.norm(dr):  # a rotation about a shifted axis
        through = np.cross(dphi, dr) / w2  # from the reference point to the axis
        return f"rotate about an axis along {axis} offset by ({', '.join(f'{x:.3g}' for x in through + 0.0)}) m"
    return f"move along the twist (Δr, Δφ) = ({', '.join(f'{x:.3g}' for x in u + 0.0)})"


def unbalanced(load: Array, motions: Array, what: str = "load") -> str:
    """The sentence for a load (or a load ``direction``) with a component outside R(G).

    ``load`` is that component (force [N], moment [N·m]); ``motions`` (6, k) the
    object twists no contact resists.
    """
    load = chop(load, 1e-9 * float(np.abs(load).max(initial=0.0)))
    motions = chop(motions, 1e-9)  # columns have largest entry 1
    parts = [p for p in (_part(load[:3], "force", "along", "N"), _part(load[3:], "moment", "about", "N·m")) if p]
    free = "; ".join(_motion(motions[:, k]) for k in range(motions.shape[1])) or "move"
    parts_said = " and its ".join(parts)
    return f"the {what} cannot be balanced: its {parts_said}, has no contact to resist it: the object can {free}"


def listed(words: list[str]) -> str:
    """``a``, ``a and b``, ``a, b and c``: names that tie, in order, in one sentence."""
    return words[0] if len(words) == 1 else ", ".join(words[:-1]) + " and " + words[-1]
