"""Pictures of a grasp: contacts, friction cones, joints, and the optimal forces
split into their load / active / preload parts (matplotlib, headless).

The object-oriented matplotlib API only (no pyplot): figures are independent,
so the service can draw in several threads.
"""

from __future__ import annotations

import io
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from .analysis import decomposition_of
from .errors import SpecError
from .linalg import Array
from .matrices import GraspMatrices
from .solve import solve
from .spec import GraspSpec, parse_spec

MODEL_COLOURS = {
    "frictionless": "0.45",
    "hard_finger": "tab:blue",
    "soft_finger": "tab:green",
    "complete": "tab:purple",
}
PART_COLOURS = {"load": "tab:orange", "active": "tab:red", "preload": "tab:cyan"}
FORMATS = {"png": "image/png", "svg": "image/svg+xml"}


@dataclass
class GraspFigure:
    """A drawn grasp and what was drawn on it (for tests and callers that annotate)."""

    figure: Figure
    force_arrows: dict[str, list[str]] = field(default_factory=dict)  # part -> contacts drawn
    cones: list[str] = field(default_factory=list)
    flagged: list[str] = field(default_factory=list)  # contacts that slip or would pull
    caption: str = ""


def view_direction(points: Array) -> Array:
    """Unit direction to look from: the normal of the points' best plane when they are
    nearly planar (the paper's examples lie in the y–z plane), else an oblique one."""
    centred = points - points.mean(axis=0)
    if len(points) >= 3:
        _, s, vt = np.linalg.svd(centred)
        if s[0] > 0 and s[-1] <= 1e-3 * s[0]:
            n = vt[-1]
            return n if n[int(np.argmax(np.abs(n)))] > 0 else -n
    return np.array([1.0, 0.6, 0.45]) / np.linalg.norm([1.0, 0.6, 0.45])


def _cone(ax: Any, apex: Array, n: Array, tangents: Array, mu: float, height: float, colour: str) -> None:
    """The friction cone (half-angle atan μ) at a contact, opening into the object."""
    radius = mu * height
    th = np.linspace(0.0, 2 * np.pi, 33)
    ring = apex + height * n + radius * (np.cos(th)[:, None] * tangents[0] + np.sin(th)[:, None] * tangents[1])
    ax.plot(*ring.T, color=colour, lw=0.8, alpha=0.6)
    for k in range(0, 32, 8):
        ax.plot(*np.stack([apex, ring[k]]).T, color=colour, lw=0.8, alpha=0.6)


def _arrow(ax: Any, start: Array, vec: Array, colour: str, lw: float = 2.0) -> None:
    ax.quiver(*start, *vec, color=colour, lw=lw, arrow_length_ratio=0.18, normalize=False)


def _joints(ax: Any, spec: GraspSpec, m: GraspMatrices, scale: float) -> None:
    """Joint axes through their origins, the limb chains, and each contact's link."""
    index = {j.name: i for i, j in enumerate(spec.joints)}
    for j in spec.joints:
        o, s = np.asarray(j.origin), np.asarray(j.axis)
        ax.plot(*np.stack([o - 0.35 * scale * s, o + 0.35 * scale * s]).T, "k--", lw=0.8)
        ax.scatter(*o, color="k", marker="D" if j.type == "prismatic" else "o", s=18)
        ax.text(*(o + 0.05 * scale), j.name, fontsize=7, color="k")
        if j.parent is not None:
            ax.plot(*np.stack([np.asarray(spec.joints[index[j.parent]].origin), o]).T, color="0.3", lw=2.5, alpha=0.5)
    for c in spec.contacts:  # (URDF-form links are not joints: no chain drawn for them)
        if c.link in index and c.position is not None:
            o = np.asarray(spec.joints[index[c.link]].origin)
            ax.plot(*np.stack([o, np.asarray(c.position)]).T, color="0.3", lw=1.2, alpha=0.5)


def draw(spec_in: GraspSpec | dict[str, Any], result: dict[str, Any] | None = None) -> GraspFigure:
    """Draw a grasp (geometry form) and its optimal forces (``result``: solved if not given)."""
    spec = parse_spec(spec_in)
    if spec.matrices is not None:
        raise SpecError([("matrices", "a picture needs the geometry form (contact positions, joints)")])
    r = result or solve(spec)
    m = decomposition_of(spec).matrices
    positions = np.array([c.position for c in spec.contacts], dtype=float)
    ref = np.asarray(spec.reference_point)
    points = np.vstack([positions, ref[None]] + [np.asarray([j.origin for j in spec.joints]).reshape(-1, 3)])
    size = float(np.ptp(points, axis=0).max()) or m.length_scale
    parts = {k: np.asarray(v) for k, v in r["parts"].items()}

    fig = Figure(figsize=(8.4, 6.0))
    FigureCanvasAgg(fig)
    ax: Any = fig.add_axes((0.0, 0.08, 0.74, 0.86), projection="3d")  # Axes3D: untyped in the stubs
    out = GraspFigure(fig)
    view = view_direction(points)
    ax.view_init(
        elev=float(np.degrees(np.arcsin(np.clip(view[2], -1, 1)))), azim=float(np.degrees(np.arctan2(view[1], view[0])))
    )

    ax.scatter(*ref, color="k", marker="*", s=80)
    ax.text(*(ref + 0.03 * size), "p", fontsize=8)
    _joints(ax, spec, m, size)
    wrench = {k: (m.wrench_map @ v).reshape(-1, 6)[:, :3] for k, v in parts.items()}
    biggest = max((float(np.linalg.norm(w, axis=1).max(initial=0.0)) for w in wrench.values()), default=0.0)
    force_scale = 0.45 * size / biggest if biggest > 0 else 0.0
    threshold = 1e-6 * max(biggest, 1e-12)
    for i, c in enumerate(spec.contacts):
        pos, n = positions[i], m.normals[i]
        colour = MODEL_COLOURS[c.model]
        ax.scatter(*pos, color=colour, s=40, depthshade=False)
        where = c.link or "palm"
        ax.text(*(pos + 0.04 * size * n), f"{c.name} @ {where}", fontsize=8, color=colour)
        _arrow(ax, pos, 0.18 * size * n, colour, lw=1.0)
        if c.model in ("hard_finger", "soft_finger"):
            _cone(ax, pos, n, m.tangents[i], c.friction or 0.0, 0.25 * size, colour)
            out.cones.append(c.name)
        rc = r["contacts"][i]
        if (rc["margin"] is not None and rc["margin"] < 0) or rc["normal_force"] < -threshold:
            ax.scatter(*pos, s=260, facecolors="none", edgecolors="red", linewidths=2.0, depthshade=False)
            out.flagged.append(c.name)
    for part, w in wrench.items():
        out.force_arrows[part] = []
        for i, c in enumerate(spec.contacts):
            if np.linalg.norm(w[i]) > threshold:
                _arrow(ax, positions[i], force_scale * w[i], PART_COLOURS[part])
                out.force_arrows[part].append(c.name)

    a = r["analysis"]
    margin = "-" if r["margin"] is None else f"{r['margin']:.3g} N"
    verdict = "holds" if r["holds"] else ("infeasible" if r["status"] == "infeasible" else "SLIPS")
    out.caption = f"e = {a['e']}, p = {a['p']}; worst margin {margin} ({r['weakest_contact']}); {verdict}"
    ax.set_title(spec.name, fontsize=10)
    fig.text(0.5, 0.03, out.caption, ha="center", fontsize=10, color="red" if not r["holds"] else "k")
    legend = [Line2D([], [], color=PART_COLOURS[k], lw=2, label=f"{k} force") for k in PART_COLOURS]
    legend += [Line2D([], [], color=MODEL_COLOURS[k], marker="o", lw=0, label=k) for k in MODEL_COLOURS]
    legend += [Line2D([], [], color="red", marker="o", mfc="none", lw=0, label="slips / pulls")]
    fig.legend(handles=legend, loc="center right", fontsize=8, frameon=False)
    _equal_axes(ax, points, positions, wrench, force_scale)
    axes = [ax.xaxis, ax.yaxis, ax.zaxis]
    for k, (axis, name) in enumerate(zip(axes, "xyz", strict=True)):
        axis.set_label_text(f"{name} [m]", fontsize=8)
        if abs(view[k]) > 0.999:  # seen end-on: its ticks would pile up
            axis.set_ticklabels([])
            axis.set_label_text("")
    ax.tick_params(labelsize=6)
    return out


def _equal_axes(ax: Any, points: Array, positions: Array, wrench: dict[str, Array], scale: float) -> None:
    tips = [positions + scale * w for w in wrench.values()]
    allp = np.vstack([points, *tips])
    centre = 0.5 * (allp.max(axis=0) + allp.min(axis=0))
    half = 0.55 * float(np.ptp(allp, axis=0).max() or 1.0)
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_zlim(centre[2] - half, centre[2] + half)
    ax.set_box_aspect((1, 1, 1))


def render(figure: Figure, fmt: str = "png") -> bytes:
    """The figure as PNG or SVG bytes."""
    if fmt not in FORMATS:
        raise SpecError([("format", f"must be one of {', '.join(FORMATS)}, got {fmt!r}")])
    buf = io.BytesIO()
    figure.savefig(buf, format=fmt, dpi=110)
    return buf.getvalue()


def plot_grasp(spec: GraspSpec | dict[str, Any], fmt: str = "png") -> bytes:
    """Solve and draw a grasp; PNG or SVG bytes."""
    return render(draw(spec).figure, fmt)
