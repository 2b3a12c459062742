"""Readable tables of results, for ``--format table``."""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import numpy as np
from graspopt.solver.model.spec import GraspSpec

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
    return "(" + ", ".join(f"{0.0 if abs(x) < 1e-12 else x:.4g}" for x in v) + ")"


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


def _opt(x: float | None, fmt: str = "10.4g") -> str:
    # below 1e-9 (N, N·m, rad) is round-off: print 0 so that the numbers that matter show
    return f"{'-':>10}" if x is None else format(0.0 if abs(x) < 1e-9 else x, fmt)


def solve_table(spec: GraspSpec, r: dict[str, Any]) -> str:
    """A solve result as text."""
    a = r["analysis"]
    verdict = "holds" if r["holds"] else "does NOT hold"
    outside = "OUTSIDE THE LINEAR MODEL, " if r["validity"]["linear_model_ok"] is False else ""
    check = "CHECK THE SPEC, " if r["checks"] else ""
    out = [
        f"grasp {spec.name}: {check}{outside}{r['status']}, {verdict}",
        *(f"  ! {c['field']}: {c['message']}" for c in r["checks"]),
        f"  {r['message']}",
        f"  e = {a['e']}, p = {a['p']}; objective {r['objective']['kind']} = "
        + ("-" if r["objective"]["value"] is None else f"{r['objective']['value']:.4g}"),
    ]
    for entry in r["infeasibility"]:
        out.append(f"  ! {entry['message']}")
    w = _name_width(c["name"] for c in r["contacts"])
    out.append(f"  {'contact':<{w}} {'f_n [N]':>10} {'f_t [N]':>10} {'m_n [N·m]':>10} {'margin [N]':>10}")
    for c in r["contacts"]:
        flag = "  <- slips first" if c["name"] == r["slips_first"] else ""
        out.append(
            f"  {c['name']:<{w}} {_opt(c['normal_force'])} {_opt(c['tangential_force'])}"
            f" {_opt(c['normal_moment'])} {_opt(c['margin'])}{flag}"
        )
    none = [None] * len(a["joint_names"])
    dq, moves = r["joint_displacement"] or none, r["joint_motion"] or none
    if a["joint_names"]:  # the set-point to send, what the joint then does, and its torque
        w = _name_width(a["joint_names"])
        out.append(f"  {'joint':<{w}} {'Δq [rad|m]':>10} {'moves':>10} {'τ [N·m|N]':>10}")
        out += [
            f"  {n:<{w}} {_opt(q)} {_opt(x)} {_opt(tau)}"
            for n, q, x, tau in zip(a["joint_names"], dq, moves, r["joint_torques"], strict=True)
        ]
    if r["object_displacement"] is not None:
        parts = r["object_displacement_parts"]
        out.append(f"  object displacement Δu [m, rad]: {_vec(r['object_displacement'])}")
        out.append(f"    of which the load's {_vec(parts['load'])}, the joints' {_vec(parts['active'])}")
    if "gradients" in r:
        out += _gradients(r["gradients"])
    s = r["solver"]
    iters = "" if s["iterations"] is None else f", {s['iterations']} iterations"
    out.append(
        f"  solver {s['backend']} ({s['status']}{iters}): solve {s['solve_time_s'] * 1e6:.0f} µs,"
        f" total {s['total_time_s'] * 1e6:.0f} µs"
    )
    return "\n".join(out)


def _maybe(v: list[float | None] | None) -> str:
    """A vector whose null entries (kinks) print as -."""
    if v is None:
        return "-"
    return "(" + ", ".join("-" if x is None else f"{0.0 if abs(x) < 1e-12 else x:.4g}" for x in v) + ")"


def _gradients(g: dict[str, Any]) -> list[str]:
    """The ``gradients`` block: d objective.value / d each number; - where it has a kink."""
    said = "differentiable" if g["differentiable"] else f"not everywhere differentiable: {g['reason']}"
    out = [f"  d value / d …: {said}", f"  load [per N, per N·m]: {_maybe(g['load'])}"]
    if g["current_forces"] is not None:
        out.append(f"  current forces [per N, per N·m]: {_maybe(g['current_forces'])}")
    if g["contacts"] is None:
        return out
    w = _name_width(c["name"] for c in g["contacts"])
    out.append(f"  {'contact':<{w}} {'position [per m]':>28} {'normal [per rad]':>28} {'μ':>10} {'γ [per m]':>10}")
    for c in g["contacts"]:
        out.append(f"  {c['name']:<{w}} {_maybe(c['position']):>28} {_maybe(c['normal']):>28}"
                   f" {_opt(c['friction'])} {_opt(c['torsional_friction'])}")  # fmt: skip
    joints = [j for j in g["joints"] if j["stiffness"] is not None or j["configuration"] is not None]
    if joints:
        w = _name_width(j["name"] for j in joints)
        out.append(f"  {'joint':<{w}} {'stiffness':>10} {'configuration':>14}")
        out += [f"  {j['name']:<{w}} {_opt(j['stiffness'])} {_opt(j['configuration'], '14.4g')}" for j in joints]
    return out


def _capacity(r: dict[str, Any]) -> str:
    if r["unbounded"]:
        return f"{'unbounded':>10}"
    return _opt(r["capacity"])


def evaluate_table(spec: GraspSpec, r: dict[str, Any]) -> str:
    """An evaluation (load capacity, minimum friction) as text: active and internal side by side."""
    internal = r["internal"]
    score = "-" if r["score"] is None else f"{r['score']:.4g}"
    free = "-" if internal["score"] is None else f"{internal['score']:.4g}"
    out = [
        f"grasp {spec.name}: capacity score {score} (every internal force free: {free})",
        f"  {r['message']}",
        f"  required margin {r['required_margin']:.4g} N; moment axes scaled by L = {r['length_scale']:.4g} m",
        "  capacity λ* in units of the direction: N for a force axis, L N·m for a moment axis",
        f"  {'direction':<12} {'active':>10} {'internal':>10}  what stops it (active)",
    ]
    for a, i in zip(r["directions"], internal["directions"], strict=True):
        out.append(f"  {a['name']:<12} {_capacity(a)} {_capacity(i)}  {a['limited_by'] or '-'}")
    f = r["min_friction"]
    if f is not None:
        for label, g in (("active", f), ("internal", f["internal"])):
            if g["scale"] is None:
                said = g["reason"]
            elif g["reason"]:  # held down to the smallest scale tried: an upper bound
                said = f"κ* ≤ {g['scale']:.4g}: {g['reason']}"
            else:
                said = f"κ* = {g['scale']:.4g} (±{g['tolerance']:g} relative)"
            out.append(f"  minimum friction, {label}: {said}")
            if g["scale"] is not None:  # what the multiplier means per contact: κ* μ_i
                each = ", ".join(f"{c.name} {'-' if mu is None else format(mu, '.4g')}"
                                 for c, mu in zip(spec.contacts, g["friction"], strict=True))  # fmt: skip
                out.append(f"    least μ per contact: {each}")
    robust = r.get("robust")
    if robust is not None:
        out += _robust_lines(spec, robust)
    out.append(f"  total {r['time_s'] * 1e6:.0f} µs")
    return "\n".join(out)


def _robust_lines(spec: GraspSpec, robust: dict[str, Any]) -> list[str]:
    """The robust block: what holds for μ down to (1 − δ) μ and normals within α."""
    score = "-" if robust["score"] is None else f"{robust['score']:.4g}"
    margin = robust["base"]["margin"]
    held = "held" if robust["base_load_held"] else "NOT held"
    each = ", ".join(f"{c.name} {'-' if mu is None else format(mu, '.4g')}"
                     for c, mu in zip(spec.contacts, robust["contact_friction"], strict=True))  # fmt: skip
    out = [
        f"  robust, μ down to (1 − {robust['friction']:g}) μ and normals within {robust['normal_angle']:g} rad: "
        f"base load {held} (margin {'-' if margin is None else format(margin, '.4g')} N), capacity score {score}",
        f"    tightened μ per contact: {each}",
    ]
    p = robust.get("position")
    if p is not None:
        best = "-" if p["margin"] is None else f"{p['margin']:.4g} N"
        least = "-" if p["score"] is None else f"{p['score']:.4g}"
        why = f" ({p['margin_reason']})" if p["margin_reason"] else ""
        out.append(f"    contact points within {p['epsilon']:g} m, to first order: best margin {best}{why}, "
                   f"capacity score {least}")  # fmt: skip
    return out


def design_table(spec: GraspSpec, r: dict[str, Any]) -> str:
    """A preload design as text: the preload per contact, then each load with it."""
    worst = "-" if r["worst_margin"] is None else f"{r['worst_margin']:.4g} N"
    out = [f"grasp {spec.name}: preload design ({r['objective']}), {r['status']}, worst margin {worst}"]
    out.append(f"  {r['message']}")
    p = r["preload"]
    if p is None:
        return "\n".join(out)
    gain = "-" if r["gain"] is None else f"{r['gain']:.4g} N"
    out.append(f"  gain over the current preload: {gain}")
    out.append(f"  {'preload':<10} {'f_n [N]':>10} {'f_t [N]':>10} {'m_n [N·m]':>10}")
    for c in p["contacts"]:
        out.append(
            f"  {c['name']:<10} {_opt(c['normal_force'])} {_opt(c['tangential_force'])} {_opt(c['normal_moment'])}"
        )
    head = f"  {'load':<14} {'force [N]':<26} {'moment [N·m]':<26} {'margin [N]':>10}  {'weakest':<8} {'max|Δq|':>8}"
    out.append(head + "  linear")
    for e in r["loads"]:
        dq = e["joint_displacement"]
        big = max((abs(x) for x in dq), default=0.0) if dq else None
        ok = {True: "ok", False: "NO", None: "-"}[e["validity"]["linear_model_ok"]]
        flag = "  <- hardest" if e["name"] == r["hardest_load"] else ""
        out.append(
            f"  {e['name']:<14} {_vec(e['load'][:3]):<26} {_vec(e['load'][3:]):<26} {_opt(e['margin'])}"
            f"  {e['weakest_contact'] or '-':<8}"
            f" {_opt(big, '8.3g')}  {ok}{flag}"
        )
    out.append(f"  total {r['time_s'] * 1e6:.0f} µs")
    return "\n".join(out)


def links_table(frames: list[dict[str, Any]], base: str | None) -> str:
    """The links' frames as text: each origin [m] and its z axis (a revolute joint's usual axis)."""
    out = [f"link frames in the frame of {base or 'the root'} (positions for a spec's contacts) [m]"]
    width = max(12, *(len(f["link"]) for f in frames))
    out.append(f"  {'link':<{width}} {'origin':<32} {'z axis':<26} quaternion [w, x, y, z]")
    for f in frames:
        z = [row[2] for row in f["rotation"]]
        out.append(f"  {f['link']:<{width}} {_vec(f['position']):<32} {_vec(z):<26} {_vec(f['quaternion'])}")
    return "\n".join(out)


def _name_width(names: Iterable[str]) -> int:
    return max([10, *(len(n) for n in names)])


#: Below these the simulation does not resolve a motion (its friction is rigid): shown as 0 [m, m/s, rad].
SIMULATED_FLOOR = {"slip": 1e-6, "speed": 1e-6, "translation": 1e-7, "rotation": 1e-6}


def _measured(x: float, floor: float, fmt: str = ".3g") -> str:
    return f"< {floor:g}" if abs(x) < floor else format(x, fmt)


def mujoco_table(spec: GraspSpec, r: dict[str, Any]) -> str:
    """A MuJoCo scene's solve result as text, with the simulation's measurement beside it."""
    scene = r["scene"]
    out = [f"scene {scene['file']}: object {scene['object']}, settled for {scene['settled_s']:.3g} s"]
    out += [f"  ! {w}" for w in scene.get("warnings", [])]
    bounds = scene.get("bounds")
    if bounds is not None:
        joints = sorted(set(bounds["joint_displacement"].values()))
        moved = bounds["object_displacement"]
        out.append(
            f"  bounds applied (the linear model's thresholds; --spec limits to set your own): each joint's Δq "
            f"within {' or '.join(f'{b:.3g}' for b in joints)} (rad or m), the object within "
            f"{moved['translation']:.3g} m and {moved['rotation']:.3g} rad"
        )
    out.append(solve_table(spec, r))
    sim = r.get("simulation")
    if sim is None:
        return "\n".join(out)
    verdict = "held" if sim["held"] else "NOT held"
    error = sim["force_error_relative"]
    out.append(
        f"simulation: {verdict} (largest slip {_measured(sim['max_slip'], SIMULATED_FLOOR['slip'])} m, object speed "
        f"{_measured(sim['object_speed'], SIMULATED_FLOOR['speed'])} m/s)"
        + ("" if error is None else f"; forces within {100 * error:.2g} % of the largest predicted")
    )
    out += [f"  ! {w}" for w in sim["warnings"]]
    w = _name_width(c["name"] for c in sim["contacts"])
    out.append(f"  {'contact':<{w}} {'f_n sim [N]':>11} {'f_n model':>10} {'slip [m]':>10}")
    for c in sim["contacts"]:
        slip = _measured(c["slip"], SIMULATED_FLOOR["slip"])
        out.append(
            f"  {c['name']:<{w}} {_opt(c['normal_force_measured'], '11.4g')} {_opt(c['normal_force_predicted'])}"
            f" {slip:>10}"
        )
    moved = np.asarray(sim["object_displacement"]["measured"])
    floors = np.repeat([SIMULATED_FLOOR["translation"], SIMULATED_FLOOR["rotation"]], 3)
    out.append(
        f"  object displacement Δu [m, rad]: simulation {_vec(np.where(np.abs(moved) < floors, 0.0, moved).tolist())}"
    )
    if sim["object_displacement"]["predicted"] is not None:
        out.append(f"                                   model      {_vec(sim['object_displacement']['predicted'])}")
    return "\n".join(out)


def pushes_table(out: dict[str, Any]) -> str:
    """The push protocol's verdicts as text, one line per push."""
    scene = out["scene"]
    control = out["objective"] if out["objective"] is not None else "none (the set-points stay)"
    lines = [f"scene {scene['file']}: object {scene['object']}, controller {control}"]
    lines += [f"  ! {w}" for w in scene["warnings"]]
    lines.append(f"  {'push':<6} {'held':<5} {'moved [mm]':>10} {'turned [°]':>10} {'speed [mm/s]':>12} "
                 f"{'mean Σf_n [N]':>13} {'contacts':>8}")  # fmt: skip
    for p in out["pushes"]:
        lines.append(
            f"  {p['direction'] + ' ' + format(p['force'], 'g'):<6} {'yes' if p['held'] else 'NO':<5} "
            f"{1e3 * p['moved']:>10.2f} {np.degrees(p['turned']):>10.2f} {1e3 * p['speed']:>12.3f} "
            f"{p['mean_squeeze']:>13.1f} {p['contacts']:>8}"
        )
    held = sum(p["held"] for p in out["pushes"])
    lines.append(f"held {held} of {len(out['pushes'])} pushes")
    return "\n".join(lines)
