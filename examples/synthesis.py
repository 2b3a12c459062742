"""Grasp synthesis by gradient ascent: place three fingertips on a ball so that the margin the
hand's joints can reach is largest, with graspopt's exact gradients (docs/synthesis.md).

    python examples/synthesis.py [--out DIR]

The ball (radius 3 cm) rests on the palm; three one-joint fingers press it from around. Each
finger's contact slides on the ball's surface: its position ``c = R u`` and its normal ``−u``
move together with the unit vector ``u``, so the margin's derivative along the surface is
``R P g_position − P g_normal`` (``P`` the projection onto the sphere's tangent plane at ``u``).
Each step moves every ``u`` along that derivative, back onto the sphere, and halves the step until
the margin grows (a backtracking line search).

The same ascent is run twice: over the active margin (graspopt's, only the internal forces the
joints control) and over the all-internal-forces margin (``subspace="internal"``, what an analysis
that ignores the hand's defectivity climbs). Both final grasps are then judged by the active
margin. It prints one JSON object and, with ``--out``, writes synthesis.json and synthesis.png.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

import numpy as np
from graspopt import solver

RADIUS = 0.03  # m
FINGERS = 3


def ball_grasp(u: np.ndarray) -> dict[str, Any]:
    """The spec with the fingers' contacts at ``R u`` (u: (3, 3) unit rows), the palm's at the bottom."""
    joints, contacts = [], []
    for i in range(FINGERS):
        around = 2 * np.pi * i / FINGERS
        radial = np.array([np.cos(around), np.sin(around), 0.0])
        joints.append({
            "name": f"finger{i}", "axis": np.cross([0.0, 0.0, 1.0], radial).tolist(),
            "origin": (2.0 * RADIUS * radial - [0.0, 0.0, RADIUS]).tolist(), "stiffness": 5.0,
        })  # fmt: skip
        contacts.append(_contact(f"tip{i}", f"finger{i}", u[i]))
    contacts.append(_contact("palm", None, np.array([0.0, 0.0, -1.0])))
    return {
        "name": "ball on a palm, three one-joint fingers",
        "joints": joints,
        "contacts": contacts,
        "load": {"force": [1.0, 0.5, -1.18], "moment": [0.0, 0.0, 0.01]},
        "limits": {"normal_force": [0.0, 20.0]},
        "objective": {"kind": "max_margin"},
    }


def _contact(name: str, link: str | None, u: np.ndarray) -> dict[str, Any]:
    return {
        "name": name, "link": link, "position": (RADIUS * u).tolist(), "normal": (-u).tolist(),
        "model": "hard_finger", "friction": 0.5, "compliance": {"linear": 1e-4},
    }  # fmt: skip


def margin(u: np.ndarray, subspace: str) -> tuple[float, np.ndarray | None]:
    """The grasp's margin [N] over ``subspace`` and its derivative along the sphere (3, 3), or None."""
    r = solver.solve(ball_grasp(u), subspace=subspace, gradients=True)
    g = r["gradients"]
    if r["status"] != "optimal" or g["contacts"] is None:
        return float(r["margin"] if r["margin"] is not None else -np.inf), None
    along = np.zeros((FINGERS, 3))
    for i in range(FINGERS):
        c = g["contacts"][i]
        raw = RADIUS * np.array([v or 0.0 for v in c["position"]]) - np.array([v or 0.0 for v in c["normal"]])
        along[i] = raw - u[i] * (u[i] @ raw)  # on the tangent plane (a null, a kink, counts as 0)
    return float(r["margin"]), along


def ascend(u: np.ndarray, subspace: str, steps: int = 40, first: float = 0.2) -> dict[str, Any]:
    """Projected gradient ascent of the margin over ``subspace`` from ``u``, with backtracking;
    ``history`` the margin it climbs at each accepted step, ``path`` the fingertips there."""
    start = time.perf_counter()
    value, along = margin(u, subspace)
    history, path, step, solves = [value], [u], first, 1
    for _ in range(steps):
        if along is None or not np.linalg.norm(along):
            break
        direction = along / np.linalg.norm(along)
        while step > 1e-4:
            trial = u + step * direction
            trial /= np.linalg.norm(trial, axis=1, keepdims=True)
            got, got_along = margin(trial, subspace)
            solves += 1
            if got > value:
                u, value, along, step = trial, got, got_along, min(2.0 * step, 0.5)
                break
            step /= 2.0
        else:
            break
        history.append(value)
        path.append(u)
    return {"u": u, "margin": value, "history": history, "path": path, "iterations": len(history) - 1,
            "solves": solves, "time_s": time.perf_counter() - start}  # fmt: skip


def start() -> np.ndarray:
    """The fingers bunched on one side, a little above the equator: a poor grasp to start from."""
    out = []
    for i in range(FINGERS):
        around = 0.5 * np.pi * (i - 1) / FINGERS
        v = np.array([np.cos(around), np.sin(around), 0.3])
        out.append(v / np.linalg.norm(v))
    return np.array(out)


def run() -> dict[str, Any]:
    u0 = start()
    active, internal = ascend(u0, "active"), ascend(u0, "internal")
    out: dict[str, Any] = {"start": {"active": margin(u0, "active")[0], "internal": margin(u0, "internal")[0]}}
    for name, a in (("active", active), ("internal", internal)):
        out[f"{name}_ascent"] = {k: v for k, v in a.items() if k not in ("u", "path")} | {
            "active_margin": margin(a["u"], "active")[0],
            "internal_margin": margin(a["u"], "internal")[0],
            "active_history": [margin(u, "active")[0] for u in a["path"]],  # the hand's own margin on the way
        }
    out["u"] = {"start": u0.tolist(), "active": active["u"].tolist(), "internal": internal["u"].tolist()}
    return out


def picture(result: dict[str, Any], path: Path) -> None:
    """The ball with the three grasps' contacts, and the margins against the iterations."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(11, 4.6))
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    a, b = np.mgrid[0 : 2 * np.pi : 30j, 0 : np.pi : 16j]
    ax.plot_wireframe(np.cos(a) * np.sin(b), np.sin(a) * np.sin(b), np.cos(b), color="0.85", linewidth=0.5)
    ax.scatter([0], [0], [-1], color="k", s=40, label="palm")
    for key, colour, label in (("start", "0.5", "start"), ("internal", "tab:orange", "all internal forces"),
                               ("active", "tab:blue", "active (graspopt)")):  # fmt: skip
        u = np.array(result["u"][key])
        ax.scatter(*u.T, color=colour, s=50, label=label, depthshade=False)
        ax.quiver(*(1.35 * u).T, *(-0.35 * u).T, color=colour, linewidth=1.5)
    ax.set_box_aspect((1, 1, 1))
    ax.view_init(elev=25, azim=-60)
    ax.set_title("fingertips on the ball (unit radius); normals inward")
    ax.legend(loc="upper left", fontsize=8)
    ax2 = fig.add_subplot(1, 2, 2)
    ax2.plot(result["active_ascent"]["active_history"], "o-", color="tab:blue", markersize=3,
             label="climbing the active margin")  # fmt: skip
    ax2.plot(result["internal_ascent"]["active_history"], "o-", color="tab:orange", markersize=3,
             label="climbing the all-internal margin")  # fmt: skip
    ax2.axhline(0.0, color="k", linewidth=0.8)
    ax2.set_xlabel("iteration")
    ax2.set_ylabel("active margin [N] (what the joints can reach)")
    ax2.set_title("the hand's own margin during each ascent")
    right = ax2.twinx()
    right.plot(result["internal_ascent"]["history"], "--", color="tab:orange", alpha=0.6,
               label="the all-internal margin it climbs (right axis)")  # fmt: skip
    right.set_ylabel("all-internal margin [N]", color="tab:orange")
    lines = ax2.get_legend_handles_labels()[0] + right.get_legend_handles_labels()[0]
    ax2.legend(lines, [str(line.get_label()) for line in lines], fontsize=8, loc="center right")
    ax2.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, help="folder for synthesis.json and synthesis.png")
    args = parser.parse_args()
    result = run()
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        (args.out / "synthesis.json").write_text(json.dumps(result, indent=1) + "\n")
        picture(result, args.out / "synthesis.png")
    print(json.dumps({k: v for k, v in result.items() if k != "u"}, indent=1))


if __name__ == "__main__":
    main()
