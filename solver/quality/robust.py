"""Robust margins and capacities: what holds for every friction coefficient down to ``(1 − δ) μ``
and every normal within ``α`` of the given one (docs/quality.md, robust), and to first order for
contact points within ``ε``.

Each contact's friction cone is tightened to the intersection of all the cones allowed, which is
again a cone, so the margin and the capacity of the tightened grasp are exact robust values, not
samples:

- friction: the cones shrink with μ (a soft finger's too, its torsional friction γ as given), so
  the intersection over ``[(1 − δ) μ, μ]`` is the cone of ``(1 − δ) μ``;
- normal direction: every cone of half-angle ``β = atan μ`` whose axis is within ``α`` of ``n``
  contains, and the intersection is, the cone about ``n`` of half-angle ``β − α``: ``μ' = tan(β −
  α)``, 0 where ``α ≥ β`` (only a push along the normal is in every cone). For a soft finger this
  is its tangential part; a tilt also turns the moment it bounds about the normal, which the
  tightening leaves as given.
"""

from __future__ import annotations

import math
from typing import Any

from ..model.errors import SpecError
from ..model.schema import CONTACT_MODELS
from ..model.spec import GraspSpec

#: The uncertainties one may give, and their ranges (δ [-], α [rad], ε [m]).
FIELDS = {"friction": (0.0, 1.0), "normal_angle": (0.0, math.pi / 2), "position": (0.0, 1.0)}
#: μ′ where no friction is in every cone allowed [-].
NO_FRICTION = 1e-12


def uncertainty(given: Any) -> tuple[float, float, float]:
    """``(δ, α, ε)`` from ``{"friction": δ, "normal_angle": α [rad], "position": ε [m]}`` (each
    optional, 0 by default), checked: δ in [0, 1), α in [0, π/2), ε in [0, 1)."""
    if not isinstance(given, dict):
        raise SpecError([("robust", 'give {"friction": δ, "normal_angle": α [rad], "position": ε [m]}')])
    unknown = sorted(set(given) - set(FIELDS))
    if unknown:
        raise SpecError([(f"robust.{unknown[0]}", f"unknown; give {' and/or '.join(FIELDS)}")])
    out = []
    for name, (lo, hi) in FIELDS.items():
        v = given.get(name, 0.0)
        if isinstance(v, bool) or not isinstance(v, int | float) or not lo <= v < hi:
            raise SpecError([(f"robust.{name}", f"give a number in [{lo:g}, {hi:.4g})")])
        out.append(float(v))
    return out[0], out[1], out[2]


def first_order(
    value: float | None, gradients: dict[str, Any] | None, epsilon: float
) -> tuple[float | None, str | None]:
    """``value − ε Σ_i |∂value/∂c_i|``: the value's first-order worst case when every contact point
    may move by up to ``ε`` [m] (each its own way), from its position gradients; ``(None, reason)``
    where there are none. First order: exact only as ``ε → 0``, and the cones' own curvature in the
    positions is not in it."""
    if value is None or gradients is None:
        return None, "there is no value to bound"
    contacts = gradients.get("contacts")
    if contacts is None:
        return None, gradients.get("reason") or "no derivative in the positions"
    if all(c["position"] is None for c in contacts):
        return None, "the matrix form gives no contact positions to move"
    norms = []
    for c in contacts:
        if c["position"] is None:
            continue  # the matrix form: no positions to move
        if None in c["position"]:
            return None, f"contact {c['name']}'s position has a kink: {gradients['reason']}"
        norms.append(math.hypot(*c["position"]))
    return value - epsilon * sum(norms), None


def tightened_friction(mu: float, delta: float, alpha: float) -> float:
    """The friction coefficient of the intersection of the cones allowed (see the module)."""
    beta = math.atan((1.0 - delta) * mu) - alpha
    # beyond, only a push along the normal is in every cone: μ′ = 0, kept as 1e-12 so that the contact
    # stays one with friction (its tangential force counted against its margin, not dropped)
    return math.tan(beta) if beta > 0.0 else NO_FRICTION


def tightened(spec: GraspSpec, delta: float, alpha: float) -> GraspSpec:
    """The spec whose contacts' cones are the intersections of the cones allowed."""
    contacts = []
    for c in spec.contacts:
        if not CONTACT_MODELS[c.model].friction or c.friction is None:
            contacts.append(c)
            continue
        contacts.append(c.model_copy(update={"friction": tightened_friction(c.friction, delta, alpha)}))
    return spec.model_copy(update={"contacts": contacts})
