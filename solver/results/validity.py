"""Is the answer inside the linear model? The validity report of every result (docs/results.md, validity).

Bicchi's method is linear: ``Δt = K (J Δq − G^T Δu)`` holds for small joint and
object displacements about the reference configuration. A result whose ``Δq``
or ``Δu`` is large still satisfies the model's equations, but the model no
longer describes the hand: the report says so, in plain sentences, with the
thresholds it used (``linear_model`` in the spec; defaults 0.1 rad, and 0.1 ×
the grasp's length scale for translations).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ..linalg import Mask
from ..model.spec import GraspSpec, LinearModel

#: Translations up to this fraction of the grasp's length scale count as small.
TRANSLATION_FRACTION = 0.1

#: A displacement that meets a threshold to this relative accuracy (the solver's, when a
#: displacement limit equals the threshold) counts as within it.
SLACK = 1e-6

_XYZ = ("x", "y", "z")

#: The thresholds when a spec sets none.
DEFAULTS = LinearModel()


def thresholds(spec: GraspSpec, length_scale: float) -> tuple[float, float]:
    """``(max_rotation [rad], max_translation [m])`` of the small-displacement model."""
    lm = spec.linear_model or DEFAULTS
    translation = lm.max_translation if lm.max_translation is not None else TRANSLATION_FRACTION * length_scale
    return lm.max_rotation, translation


def _largest(values: list[float], names: list[str] | tuple[str, ...]) -> tuple[float, str | None]:
    """The largest magnitude and its name, the first of equals (plain Python: a handful of numbers)."""
    if not values:
        return 0.0, None
    sizes = list(map(abs, values))
    best = max(sizes)
    return best, names[sizes.index(best)]


@dataclass(frozen=True)
class Validity:
    """The validity report of one grasp's results: its thresholds and joints, set once per
    compiled grasp (they depend on the geometry and ``linear_model`` alone)."""

    rotation: float  # [rad]
    translation: float  # [m]
    revolute: tuple[int, ...]  # indices of Δq in rad
    prismatic: tuple[int, ...]  # indices of Δq in m
    names: tuple[str, ...]

    def report(self, dq: list[float] | None, du: list[float] | None) -> dict[str, Any]:
        """The ``validity`` block for joint displacements ``dq`` [rad or m] and object twist ``du``
        (``Δr`` [m], ``Δφ`` [rad]); both None when the result has none (``subspace: internal``)."""
        rot_max, trans_max = self.rotation, self.translation
        if dq is None or du is None:
            none = "no displacements: with every internal force free there is no Δq to check"
            return self._block(None, None, None, None, None, [none])
        names = self.names
        if self.prismatic:
            rj, rj_name = _largest([dq[i] for i in self.revolute], [names[i] for i in self.revolute])
            pj, pj_name = _largest([dq[i] for i in self.prismatic], [names[i] for i in self.prismatic])
        else:  # the common case, without the split
            rj, rj_name = _largest(dq, names)
            pj, pj_name = 0.0, None
        ro, ro_axis = _largest(du[3:], _XYZ)
        to, to_axis = _largest(du[:3], _XYZ)
        rot_cut, trans_cut = rot_max * (1.0 + SLACK), trans_max * (1.0 + SLACK)
        warnings = []
        if rj > rot_cut:
            warnings.append(f"joint {rj_name} moves {rj:.3g} rad (small: ≤ {rot_max:.3g} rad)")
        if pj > trans_cut:
            warnings.append(f"joint {pj_name} moves {pj:.3g} m (small: ≤ {trans_max:.3g} m)")
        if ro > rot_cut:
            warnings.append(f"the object rotates {ro:.3g} rad about {ro_axis} (small: ≤ {rot_max:.3g} rad)")
        if to > trans_cut:
            warnings.append(f"the object moves {to:.3g} m along {to_axis} (small: ≤ {trans_max:.3g} m)")
        return self._block(rj, pj, ro, to, not warnings, warnings)

    def _block(
        self, joint: float | None, prismatic: float | None, rotation: float | None, translation: float | None,
        ok: bool | None, warnings: list[str],
    ) -> dict[str, Any]:  # fmt: skip
        return {
            "max_joint_displacement": joint,
            "max_prismatic_displacement": prismatic,
            "max_object_rotation": rotation,
            "max_object_translation": translation,
            "thresholds": {"rotation": self.rotation, "translation": self.translation},
            "linear_model_ok": ok,
            "warnings": warnings,
        }


def validity(spec: GraspSpec, length_scale: float, prismatic: Mask) -> Validity:
    """The validity check of a grasp's results (``length_scale`` [m]; ``prismatic``: per joint)."""
    rotation, translation = thresholds(spec, length_scale)
    kinds = prismatic.tolist()
    return Validity(
        rotation,
        translation,
        tuple(i for i, p in enumerate(kinds) if not p),
        tuple(i for i, p in enumerate(kinds) if p),
        tuple(spec.joint_names),
    )
