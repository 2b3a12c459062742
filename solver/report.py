"""Readable tables of results, for ``--format table``."""

from __future__ import annotations

from typing import Any

from .spec import GraspSpec

_COMPONENTS = {
    "frictionless": ["fn"],
    "hard_finger": ["fx", "fy", "fz"],
    "soft_finger": ["fx", "fy", "fz", "mn"],
    "complete": ["fx", "fy", "fz", "mx", "my", "mz"],
}


def component_labels(spec: GraspSpec) -> list[str]:
    """``c1.fx``-style names of the components of ``t``, in order."""
    return [f"{c.name}.{k}" for c in spec.contacts for k in _COMPONENTS[c.model]]


def _vec(v: list[float]) -> str:
    return "(" + ", ".join(f"{x:.4g}" for x in v) + ")"


def _num(x: float) -> str:
    # round-off below 1e-12 prints as 0 so that the structure of a basis shows
    return f"{0.0 if abs(x) < 1e-12 else x:10.4g}"


def matrix_table(title: str, labels: list[str], m: list[list[float]]) -> list[str]:
    """A labelled matrix, one row per label; empty matrices say so."""
    if not m or not m[0]:
        return [f"{title}: none"]
    width = max(len(s) for s in labels)
    out = [f"{title}:"]
    out += [f"  {lab:<{width}} " + " ".join(_num(v) for v in row) for lab, row in zip(labels, m, strict=True)]
    return out


def analysis_table(spec: GraspSpec, a: dict[str, Any]) -> str:
    """The ``analysis`` block as text."""
    labels = component_labels(spec)
    motions = a["unresisted_object_motions"]
    out = [
        f"grasp {spec.name}",
        f"  l = {a['l']:<4} q = {a['q']:<4} rank G = {a['rank_G']}",
        f"  h = {a['h']:<4} e = {a['e']:<4} p = {a['p']}   (internal, active, preload dimensions)",
        f"  rank tolerance {a['rank_tolerance']:g}, length scale {a['length_scale']:.4g} m",
        "  load: balanced by the contacts"
        if a["load_balanced"]
        else f"  load: NOT balanced, component outside range(G) {_vec(a['unbalanced_load'])} [N, N·m]",
        "  unresisted object motions: " + ("; ".join(_vec(m) for m in motions) or "none"),
    ]
    out += matrix_table("E (active internal forces, by column)", labels, a["E"])
    out += matrix_table("P (preload internal forces, by column)", labels, a["P"])
    return "\n".join(out)
