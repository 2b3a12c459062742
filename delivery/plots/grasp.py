"""Pictures of a grasp: contacts, friction cones, limbs, and each contact's optimal force on
the object to a stated scale, optionally split into load / active / preload (matplotlib, headless).

The object-oriented matplotlib API only (no pyplot): figures are independent,
so the service can draw in several threads.
"""

from __future__ import annotations

import io
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from graspopt.solver.kinematics.grasp import grasp_of
from graspopt.solver.kinematics.resolve import parse_spec
from graspopt.solver.linalg import Array
from graspopt.solver.model.errors import SpecError
from graspopt.solver.model.spec import GraspSpec
from graspopt.solver.model.words import listed
from graspopt.solver.results.solve import solve
from graspopt.solver.subspaces.analysis import decomposition_of
from matplotlib.artist import Artist
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch
from mpl_toolkits.mplot3d.art3d import Poly3DCollection
from scipy.spatial import ConvexHull

from .scene import DrawnJoint, drawable, scene_of

MODEL_COLOURS = {
    "frictionless": "0.45",
    "hard_finger": "tab:blue",
    "soft_finger": "tab:green",
    "complete": "tab:purple",
}
PART_COLOURS = {"load": "tab:orange", "active": "tab:red", "preload": "tab:cyan"}
LOAD_COLOUR = "darkgreen"
OBJECT_COLOUR = "0.8"
FORMATS = {"png": "image/png", "svg": "image/svg+xml"}


@dataclass
class GraspFigure:
    """A drawn grasp and what was drawn on it (for tests and callers that annotate)."""

    figure: Figure
    total_arrows: dict[str, float] = field(default_factory=dict)  # contact -> arrow length [m]
    force_arrows: dict[str, list[str]] = field(default_factory=dict)  # part -> contacts drawn (parts=True)
    cones: list[str] = field(default_factory=list)
    flagged: list[str] = field(default_factory=list)  # contacts that slip or would pull
    labels: dict[str, Array] = field(default_factory=dict)  # contact -> where its name is written [m]
    limbs: int = 0  # segments drawn
    scale_bar: float = 0.0  # [N]: the bar's force
    newtons_per_metre: float = 0.0  # the arrows' scale [N/m]
    legend: list[str] = field(default_factory=list)
    caption: str = ""
    load_arrow: float = 0.0  # the load force's arrow length [m] (0: none drawn)
    object_faces: int = 0  # faces of the object's outline drawn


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


def _nice(x: float) -> float:
    """1, 2 or 5 times a power of ten, at most ``x`` (a scale bar's force)."""
    k = 10.0 ** np.floor(np.log10(x))
    return float(max(v * k for v in (1.0, 2.0, 5.0) if v * k <= x))


def _spread(anchors: Array, away: Array, gap: float) -> Array:
    """Label positions: ``away`` from each anchor, then pushed apart until no two are within ``gap``."""
    at = anchors + away
    for _ in range(50):
        moved = False
        for i in range(len(at)):
            for j in range(i + 1, len(at)):
                d = at[j] - at[i]
                dist = float(np.linalg.norm(d))
                if dist < gap:
                    push = (d / dist if dist > 1e-12 else np.array([0.0, 0.0, 1.0])) * 0.5 * (gap - dist)
                    at[i] -= push
                    at[j] += push
                    moved = True
        if not moved:
            break
    return at


def _caption(r: dict[str, Any]) -> str:
    a = r["analysis"]
    margin = "-" if r["margin"] is None else f"{r['margin']:.3g} N"
    verdict = "holds" if r["holds"] else ("infeasible" if r["status"] == "infeasible" else "SLIPS")
    at = listed(r["weakest_contacts"]) if r["weakest_contacts"] else "-"
    said = f"e = {a['e']}, p = {a['p']}; worst margin {margin} ({at}); {verdict}"
    if r["validity"]["linear_model_ok"] is False:
        said += "; outside the linear model: " + "; ".join(r["validity"]["warnings"])
    return said


def _scale_bar(ax: Any, lo: Array, hi: Array, view: Array, biggest: float, metres_per_newton: float) -> float:
    """A bar of a round force along the box's most face-on edge, under the grasp; its force [N]."""
    force = _nice(0.5 * biggest)
    k = int(np.argmin(np.abs(view)))  # the axis most across the line of sight
    up = 2 if k != 2 and abs(view[2]) < 0.9 else (1 if k != 1 else 0)
    start = lo.copy()
    start[up] = lo[up] - 0.04 * float((hi - lo).max())
    end = start.copy()
    end[k] += force * metres_per_newton
    ax.plot(*np.stack([start, end]).T, color="k", lw=3)
    below = 0.5 * (start + end)
    below[up] -= 0.05 * float((hi - lo).max())
    ax.text(*below, f"{force:g} N", fontsize=8, ha="center", va="top")
    return force


def draw(spec_in: GraspSpec | dict[str, Any], result: dict[str, Any] | None = None, parts: bool = False) -> GraspFigure:
    """Draw a grasp and its optimal forces (``result``: solved if not given).

    Each contact's total force on the object is drawn from the contact, inside its friction
    cone when the grasp holds, to one scale: the largest arrow is 30 % of the grasp's size,
    and a bar shows a round force at that scale. ``parts`` adds the load / active /
    preload split of each force.
    """
    spec = parse_spec(spec_in)
    drawable(spec)
    r = result or solve(spec)
    m = decomposition_of(grasp_of(spec)).matrices
    sc = scene_of(spec)
    size, positions = sc.extent, sc.positions
    forces = np.array([c["force"] for c in r["contacts"]], dtype=float).reshape(-1, 3)
    wrench = {k: (m.wrench_map @ np.asarray(v)).reshape(-1, 6)[:, :3] for k, v in r["parts"].items()} if parts else {}
    biggest = max([float(np.linalg.norm(forces, axis=1).max(initial=0.0)), float(np.linalg.norm(spec.load.force))] + [
        float(np.linalg.norm(w, axis=1).max(initial=0.0)) for w in wrench.values()])  # fmt: skip
    metres_per_newton = 0.3 * size / biggest if biggest > 0 else 0.0
    threshold = 1e-6 * max(biggest, 1e-12)

    fig = Figure(figsize=(7.2, 5.4))
    FigureCanvasAgg(fig)
    # drawn in the order given, not by depth: the names (drawn last) stay on top of the hand
    ax: Any = fig.add_axes((0.0, 0.1, 0.74, 0.84), projection="3d", computed_zorder=False)  # untyped in the stubs
    out = GraspFigure(fig)
    ref = np.asarray(spec.reference_point)
    points = np.vstack([positions, ref[None]] + [j.origin[None] for j in sc.joints])
    view = view_direction(points)
    ax.view_init(
        elev=float(np.degrees(np.arcsin(np.clip(view[2], -1, 1)))), azim=float(np.degrees(np.arctan2(view[1], view[0])))
    )
    legend = _hand(ax, sc, out)
    ax.scatter(*ref, color="k", marker="*", s=70)
    load = _load(ax, spec, ref, metres_per_newton, threshold)
    if load:
        out.load_arrow, label = load
        legend.append(Line2D([], [], color=LOAD_COLOUR, lw=2.2, label=label))
    legend += _contacts(ax, spec, r, m, positions, forces, size, metres_per_newton, threshold, out)
    legend += _parts(ax, spec, wrench, positions, metres_per_newton, threshold, out)
    if out.cones:
        legend.append(Line2D([], [], color="0.4", lw=0.8, label="friction cones"))
    models = [c.model for c in spec.contacts]
    legend += [Line2D([], [], color=MODEL_COLOURS[k], marker="o", lw=0, label=k) for k in MODEL_COLOURS if k in models]
    if out.flagged:
        legend.append(Line2D([], [], color="red", marker="o", mfc="none", lw=0, label="slips / pulls"))

    # names outside the object (against each normal), apart from each other
    labels = _spread(positions, -0.12 * size * m.normals, 0.12 * size)
    for i, c in enumerate(spec.contacts):
        ax.text(*labels[i], c.name, fontsize=8, color=MODEL_COLOURS[c.model], ha="center", va="center",
                bbox={"facecolor": "white", "alpha": 0.75, "edgecolor": "none", "pad": 0.6}, zorder=10)  # fmt: skip
        out.labels[c.name] = labels[i]
    # mplot3d pads its box generously: a face-on (planar) grasp can fill more of the axes
    zoom = 1.25 if float(np.abs(view).max()) > 0.999 else 1.0
    lo, hi = _equal_axes(ax, np.vstack([points, labels]), positions, [metres_per_newton * forces, *(
        metres_per_newton * w for w in wrench.values())], zoom)  # fmt: skip
    if biggest > 0:
        out.scale_bar = _scale_bar(ax, lo, hi, view, biggest, metres_per_newton)
        out.newtons_per_metre = 1.0 / metres_per_newton
    _captioned(fig, ax, out, spec.name, r, legend, view)
    return out


def _hand(ax: Any, sc: Any, out: GraspFigure) -> list[Artist]:
    """The limbs, the joints and the object's hull, and their legend entries."""
    legend: list[Artist] = []
    for a, b in sc.limbs:
        ax.plot(*np.stack([a, b]).T, color="0.55", lw=3.0, alpha=0.7, solid_capstyle="round")
    out.limbs = len(sc.limbs)
    if sc.limbs:
        legend.append(Line2D([], [], color="0.55", lw=3, label="limbs"))
    legend += _joints(ax, sc.joints)
    out.object_faces = _object(ax, sc.positions)
    if out.object_faces:
        legend.append(Patch(facecolor=OBJECT_COLOUR, alpha=0.5, label="object (hull of the contacts)"))
    return legend


def _contacts(
    ax: Any, spec: GraspSpec, r: dict[str, Any], m: Any, positions: Array, forces: Array, size: float,
    metres_per_newton: float, threshold: float, out: GraspFigure,
) -> list[Artist]:  # fmt: skip
    """Each contact: its point, its cone (or its normal), a ring where it slips or pulls, and its
    force to scale [m/N]; the force's legend entry."""
    for i, c in enumerate(spec.contacts):
        pos, n, colour = positions[i], m.normals[i], MODEL_COLOURS[c.model]
        ax.scatter(*pos, color=colour, s=36, depthshade=False)
        if c.model in ("hard_finger", "soft_finger"):
            _cone(ax, pos, n, m.tangents[i], c.friction or 0.0, 0.22 * size, colour)
            out.cones.append(c.name)
        else:
            ax.plot(*np.stack([pos, pos + 0.12 * size * n]).T, color=colour, lw=1.0, ls=":")
        rc = r["contacts"][i]
        if (rc["margin"] is not None and rc["margin"] < 0) or rc["normal_force"] < -threshold:
            ax.scatter(*pos, s=240, facecolors="none", edgecolors="red", linewidths=2.0, depthshade=False)
            out.flagged.append(c.name)
        if np.linalg.norm(forces[i]) > threshold:
            _arrow(ax, pos, metres_per_newton * forces[i], "navy", lw=2.2)
            out.total_arrows[c.name] = float(metres_per_newton * np.linalg.norm(forces[i]))
    return [Line2D([], [], color="navy", lw=2.2, label="contact force on the object")]


def _parts(
    ax: Any, spec: GraspSpec, wrench: dict[str, Array], positions: Array, metres_per_newton: float, threshold: float,
    out: GraspFigure,
) -> list[Artist]:  # fmt: skip
    """Each force's load / active / preload parts to scale [m/N], and their legend entries."""
    legend: list[Artist] = []
    for part, w in wrench.items():
        out.force_arrows[part] = []
        for i, c in enumerate(spec.contacts):
            if np.linalg.norm(w[i]) > threshold:
                _arrow(ax, positions[i], metres_per_newton * w[i], PART_COLOURS[part], lw=1.2)
                out.force_arrows[part].append(c.name)
        if out.force_arrows[part]:
            legend.append(Line2D([], [], color=PART_COLOURS[part], lw=1.2, label=f"{part} part"))
    return legend


def _captioned(
    fig: Figure, ax: Any, out: GraspFigure, title: str, r: dict[str, Any], legend: list[Artist], view: Array
) -> None:
    """The title, the caption (red where the grasp does not hold), the legend and the axes' labels
    (none on an axis seen end-on: its ticks would pile up)."""
    out.caption = _caption(r)
    fig.suptitle(title, fontsize=10, y=0.97)
    fig.text(0.5, 0.02, out.caption, ha="center", fontsize=8.5, color="red" if not r["holds"] else "k", wrap=True)
    fig.legend(handles=legend, loc="center right", fontsize=8, frameon=False)
    out.legend = [str(h.get_label()) for h in legend]
    ax.zaxis.set_rotate_label(False)  # upright, whichever side of the box the z axis is drawn on
    for k, (axis, name) in enumerate(zip([ax.xaxis, ax.yaxis, ax.zaxis], "xyz", strict=True)):
        axis.set_label_text(f"{name} [m]", fontsize=8, rotation=90 if name == "z" else 0)
        if abs(view[k]) > 0.999:
            axis.set_ticklabels([])
            axis.set_label_text("")
    ax.tick_params(labelsize=6)


def _joints(ax: Any, joints: tuple[DrawnJoint, ...]) -> list[Line2D]:
    """The joints, revolute as dots and prismatic as diamonds, and their legend entries."""
    for j in joints:
        ax.scatter(*j.origin, color="k", marker="D" if j.prismatic else "o", s=16, depthshade=False)
    kinds = [("o", "revolute joints", False), ("D", "prismatic joints", True)]
    return [
        Line2D([], [], color="k", marker=mark, lw=0, label=label)
        for mark, label, prismatic in kinds
        if any(j.prismatic == prismatic for j in joints)
    ]


def _object(ax: Any, positions: Array) -> int:
    """The object as the spec knows it: the convex hull of its contacts (a polygon where they lie
    in a plane, a bar between two), translucent; the faces drawn."""
    centred = positions - positions.mean(axis=0)
    _, s, vt = np.linalg.svd(centred) if len(positions) > 1 else (None, np.zeros(1), np.eye(3))
    rank = int(np.count_nonzero(s > 1e-6 * max(float(s[0]), 1e-300)))
    if rank >= 3:
        hull = ConvexHull(positions)
        faces = [positions[f] for f in hull.simplices]
    elif rank == 2:
        flat = centred @ vt[:2].T
        faces = [positions[ConvexHull(flat).vertices]]
    else:
        if len(positions) > 1:
            ends = positions[[int(np.argmin(centred @ vt[0])), int(np.argmax(centred @ vt[0]))]]
            ax.plot(*ends.T, color=OBJECT_COLOUR, lw=8, alpha=0.5, solid_capstyle="round")
            return 1
        return 0
    ax.add_collection3d(Poly3DCollection(faces, facecolor=OBJECT_COLOUR, edgecolor="0.6", lw=0.3, alpha=0.25))
    return len(faces)


def _load(ax: Any, spec: GraspSpec, ref: Array, metres_per_newton: float, threshold: float) -> tuple[float, str] | None:
    """The load's force at the reference point, to the forces' scale: its arrow's length [m] and
    its legend label (which gives the moment, not drawn), or None when the load has no force."""
    force, moment = np.asarray(spec.load.force), np.asarray(spec.load.moment)
    if float(np.linalg.norm(force)) <= threshold:
        return None
    _arrow(ax, ref, metres_per_newton * force, LOAD_COLOUR, lw=2.2)
    label = "load on the object (force)"
    if np.any(moment):
        label = f"load on the object (force; moment {np.linalg.norm(moment):.3g} N·m not drawn)"
    return float(metres_per_newton * np.linalg.norm(force)), label


def _equal_axes(ax: Any, points: Array, positions: Array, arrows: list[Array], zoom: float) -> tuple[Array, Array]:
    """Equal scales on the three axes around everything drawn; the box's corners [m]."""
    allp = np.vstack([points, *(positions + a for a in arrows)])
    centre = 0.5 * (allp.max(axis=0) + allp.min(axis=0))
    half = 0.55 * float(np.ptp(allp, axis=0).max() or 1.0)
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_zlim(centre[2] - half, centre[2] + half)
    ax.set_box_aspect((1, 1, 1), zoom=zoom)
    return allp.min(axis=0), allp.max(axis=0)


def render(figure: Figure, fmt: str = "png") -> bytes:
    """The figure as PNG or SVG bytes."""
    if fmt not in FORMATS:
        raise SpecError([("format", f"must be one of {', '.join(FORMATS)}, got {fmt!r}")])
    buf = io.BytesIO()
    figure.savefig(buf, format=fmt, dpi=110)
    return buf.getvalue()


def plot_grasp(spec: GraspSpec | dict[str, Any], fmt: str = "png", parts: bool = False) -> bytes:
    """Solve and draw a grasp; PNG or SVG bytes (``parts``: with the load / active / preload split)."""
    return render(draw(spec, parts=parts).figure, fmt)
