"""Is the answer inside the linear model? The validity report of every result (docs/results.md, validity).

Bicchi's method is linear: ``Δt = K (J Δq − G^T Δu)`` holds for small joint and
object displacements about the reference configuration. A result whose joints or
object move far still satisfies the model's equations, but the model no longer
describes the hand: the report says so, in plain sentences, with the thresholds it
used (``linear_model`` in the spec; defaults 0.1 rad, and 0.1 × the grasp's length
scale for translations).

The small-displacement assumption is about what moves: the joints' actual motion
``Δq − C_q J^T Δt`` (``Δq`` is the servos' set-point change; their springs wind up by
``C_q J^T Δt``), and the object's whole displacement from the reference state, the load
change's part included. Where the servos' compliance is not known (``K`` given whole),
the set-points' change is judged, and the warning says so.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any

from ..kernels.records import Largest
from ..kinematics.grasp import Grasp

#: Translations up to this fraction of the grasp's length scale count as small.
TRANSLATION_FRACTION = 0.1

#: A displacement that meets a threshold to this relative accuracy (the solver's, when a
#: displacement limit equals the threshold) counts as within it.
SLACK = 1e-6

_XYZ = ("x", "y", "z")


def thresholds(g: Grasp, length_scale: float) -> tuple[float, float]:
    """``(max_rotation [rad], max_translation [m])`` of the small-displacement model."""
    rotation, translation = g.linear_model
    return rotation, translation if translation is not None else TRANSLATION_FRACTION * length_scale


@dataclass(frozen=True)
class ValidityThresholds:
    """The validity report of one grasp's results: its thresholds and joints, set once per
    compiled grasp (they depend on the geometry and ``linear_model`` alone)."""

    rotation: float  # [rad]
    translation: float  # [m]
    names: tuple[str, ...]  # the joints'
    motion: bool  # the joints' motion is judged (else their set-points': C_q not known)

    def report(self, largest: Largest | None) -> dict[str, Any]:
        """The ``validity`` block of a solution whose largest displacements are ``largest`` (the
        read-out's: the joints' motion, or their set-points' [rad or m], the object's whole ``Δφ``
        [rad] and ``Δr`` [m]); None when the result has none (``subspace: internal``)."""
        if largest is None:
            none = "no displacements: with every internal force free there is no Δq to check"
            return self._block(None, None, None, None, None, [none])
        rj, rj_at, pj, pj_at, ro, ro_axis, to, to_axis = largest
        rot_cut, trans_cut = self.rotation * (1.0 + SLACK), self.translation * (1.0 + SLACK)
        warnings = []
        joint = "joint {}" if self.motion else "the set-point of joint {}"
        if rj > rot_cut:
            warnings.append(f"{joint.format(self.names[rj_at])} moves {rj:.3g} rad {self._small[0]}")
        if pj > trans_cut:
            warnings.append(f"{joint.format(self.names[pj_at])} moves {pj:.3g} m {self._small[1]}")
        if ro > rot_cut:
            warnings.append(f"the object rotates {ro:.3g} rad about {_XYZ[ro_axis]} {self._small[0]}")
        if to > trans_cut:
            warnings.append(f"the object moves {to:.3g} m along {_XYZ[to_axis]} {self._small[1]}")
        return self._block(rj, pj, ro, to, not warnings, warnings)

    def set_points_small(self, dq: list[float], prismatic: Any) -> bool:
        """Whether every set-point change ``Δq`` [rad or m] is within its threshold (``prismatic``:
        per joint); then a joint that moves beyond it does so by its servo's give."""
        cuts = [(self.translation if p else self.rotation) * (1.0 + SLACK) for p in prismatic]
        return all(abs(v) <= c for v, c in zip(dq, cuts, strict=True))

    @functools.cached_property
    def _small(self) -> tuple[str, str]:
        """What the warnings say is small, written once: ``(rotations, translations)``."""
        return f"(small: ≤ {self.rotation:.3g} rad)", f"(small: ≤ {self.translation:.3g} m)"

    def _block(
        self, joint: float | None, prismatic: float | None, rotation: float | None, translation: float | None,
        ok: bool | None, warnings: list[str],
    ) -> dict[str, Any]:  # fmt: skip
        return {
            "max_joint_displacement": joint,
            "max_prismatic_displacement": prismatic,
            "max_object_rotation": rotation,
            "max_object_translation": translation,
            "joints_judged": "motion" if self.motion else "set_point",
            "thresholds": {"rotation": self.rotation, "translation": self.translation},
            "linear_model_ok": ok,
            "warnings": warnings,
        }


def validity(g: Grasp, length_scale: float, motion: bool) -> ValidityThresholds:
    """The validity check of a grasp's results (``length_scale`` [m]; ``motion``: the servos'
    compliance is known, so the joints' motion is judged)."""
    rotation, translation = thresholds(g, length_scale)
    return ValidityThresholds(rotation, translation, g.joint_names, motion)
