"""The grasp spec's checks across fields (docs/spec.md, rules): names unique, each name referring
to one that exists (a contact's link, a joint's parent, bounds by joint name), the joints a tree,
every size following the contacts and joints, a given stiffness symmetric positive definite and
of sane condition. Each error carries its exact field path, so that a message reads
``contacts[2].link: no link 'j9': …``; :class:`~.spec.SpecSchema`'s validator runs
:func:`cross_errors`, and the URDF step :func:`joint_errors` once it knows the robot's joints.
"""

from __future__ import annotations

import numpy as np

from .schema import CONTACT_MODELS, KNOWN_SOLVERS, MAX_CONDITION, MAX_JOINTS, SHIPPED_ROBOT, Joint, SpecSchema


def _duplicates(names: list[str], where: str) -> list[tuple[str, str]]:
    seen: set[str] = set()
    out = []
    for i, n in enumerate(names):
        if n in seen:
            out.append((f"{where}[{i}].name", f"duplicate name {n!r}"))
        seen.add(n)
    return out


def _joint_tree_errors(joints: list[Joint]) -> list[tuple[str, str]]:
    index = {j.name: i for i, j in enumerate(joints)}
    for i, j in enumerate(joints):
        if j.parent is not None and j.parent not in index:
            known = ", ".join(index)
            return [(f"joints[{i}].parent", f"no joint {j.parent!r} (joints: {known}), or null for the base")]
    for i, j in enumerate(joints):
        seen, k = {i}, j
        while k.parent is not None:
            p = index[k.parent]
            if p in seen:
                return [(f"joints[{i}].parent", f"joint tree has a cycle through {j.name!r}")]
            seen.add(p)
            k = joints[p]
    return []


def _matrix_errors(m: list[list[float]], shape: tuple[int, int], field: str) -> list[tuple[str, str]]:
    rows, cols = shape
    if len(m) != rows:
        return [(field, f"expected {rows} rows, got {len(m)}")]
    for i, r in enumerate(m):
        if len(r) != cols:
            return [(f"{field}[{i}]", f"expected {cols} columns, got {len(r)}")]
    return []


def _spd_errors(m: list[list[float]], field: str) -> list[tuple[str, str]]:
    k = np.asarray(m, dtype=float)
    scale = float(np.abs(k).max(initial=0.0))
    if not np.allclose(k, k.T, rtol=0.0, atol=1e-9 * scale):
        return [(field, "must be symmetric")]
    w = np.linalg.eigvalsh(0.5 * (k + k.T))
    if not (w.size and w[0] > 0.0):  # ascending
        return [(field, "must be positive definite")]
    if w[-1] > MAX_CONDITION * w[0]:  # beyond it, the decomposition's rank decisions are noise
        return [(field, f"condition number {w[-1] / w[0]:.3g} is above {MAX_CONDITION:.0e}: check its units")]
    return []


def _contact_errors(spec: SpecSchema) -> list[tuple[str, str]]:
    joints = {j.name for j in spec.joints}
    geometry = spec.matrices is None
    out = []
    for i, c in enumerate(spec.contacts):
        at = f"contacts[{i}]"
        if CONTACT_MODELS[c.model].friction and c.friction is None:
            out.append((f"{at}.friction", f"required for a {c.model} contact"))
        if CONTACT_MODELS[c.model].torsion and c.torsional_friction is None:
            out.append((f"{at}.torsional_friction", "required for a soft_finger contact"))
        if not geometry:
            continue
        if c.position is None:
            out.append((f"{at}.position", "required in the geometry form"))
        if "link" not in c.model_fields_set:  # a forgotten link would silently put the contact on the palm
            out.append((f"{at}.link", "required in the geometry and URDF forms (null = the base or palm)"))
        if spec.robot is None and c.link is not None and c.link not in joints:
            known = f"joints: {', '.join(j.name for j in spec.joints)}" if joints else "this spec has no joints"
            said = f"no link {c.link!r}: a link is named by the joint that moves it ({known}), or null for the base"
            out.append((f"{at}.link", said))
        if spec.stiffness_matrix is None and c.compliance is None:
            out.append((f"{at}.compliance", "required unless stiffness_matrix is given"))
    return out


def _compliance_errors(spec: SpecSchema) -> list[tuple[str, str]]:
    return [
        (f"contacts[{i}].compliance.{field}", message)
        for i, c in enumerate(spec.contacts)
        if c.compliance is not None
        for field, message in c.compliance.errors(c.model)
    ]


def _robot_errors(spec: SpecSchema) -> list[tuple[str, str]]:
    """The URDF form's checks that need no URDF (the rest: solver/kinematics/resolve.py)."""
    robot = spec.robot
    assert robot is not None
    if spec.joints or spec.matrices is not None:
        return [("robot", "give joints, matrices or robot, not several")]
    if not spec._urdf_paths and "<robot" not in robot.urdf and not robot.urdf.startswith(SHIPPED_ROBOT):
        return [("robot.urdf", "give the URDF text or a shipped robot (graspopt:NAME), not a file path")]
    if robot.joint_stiffness is None and spec.stiffness_matrix is None:
        return [("robot.joint_stiffness", "required unless stiffness_matrix is given")]
    return []


def _form_errors(spec: SpecSchema) -> list[tuple[str, str]]:
    l = spec.l  # noqa: E741
    if spec.robot is not None:
        out = _robot_errors(spec)
        if not out and spec.stiffness_matrix is not None:
            out += _matrix_errors(spec.stiffness_matrix, (l, l), "stiffness_matrix")
            if not out:
                out += _spd_errors(spec.stiffness_matrix, "stiffness_matrix")
        return out
    if spec.matrices is None:
        out = []
        if spec.stiffness_matrix is None:
            out += [
                (f"joints[{i}].stiffness", "required unless stiffness_matrix is given")
                for i, j in enumerate(spec.joints)
                if j.stiffness is None
            ]
        else:
            out += _matrix_errors(spec.stiffness_matrix, (l, l), "stiffness_matrix")
            if not out:
                out += _spd_errors(spec.stiffness_matrix, "stiffness_matrix")
        return out
    m = spec.matrices
    if spec.joints:
        return [("joints", "not allowed with matrices (use matrices.joint_names)")]
    if spec.stiffness_matrix is not None:
        return [("stiffness_matrix", "not allowed with matrices (give matrices.K)")]
    q = len(m.J[0]) if m.J else 0
    if q > MAX_JOINTS:
        return [("matrices.J", f"at most {MAX_JOINTS} columns, got {q}")]
    out = _matrix_errors(m.G, (6, l), "matrices.G")
    out += _matrix_errors(m.J, (l, q), "matrices.J")
    if m.K is not None:
        out += _matrix_errors(m.K, (l, l), "matrices.K")
        if not out:
            out += _spd_errors(m.K, "matrices.K")
        if m.joint_stiffness is not None:
            out.append(
                ("matrices.joint_stiffness", "give K, or joint_stiffness and the contacts' compliance, not both")
            )
    elif m.joint_stiffness is None:
        out.append(("matrices.K", "required unless matrices.joint_stiffness is given"))
    else:
        out += [
            (f"contacts[{i}].compliance", "required with matrices.joint_stiffness (K is built from it)")
            for i, c in enumerate(spec.contacts)
            if c.compliance is None
        ]
    for name, what in (("joint_names", "names"), ("joint_types", "types"), ("joint_stiffness", "stiffnesses")):
        given = getattr(m, name)
        if given is not None and len(given) != q:
            out.append((f"matrices.{name}", f"expected {q} {what} (columns of J), got {len(given)}"))
    return out


def cross_errors(spec: SpecSchema) -> list[tuple[str, str]]:
    out = _duplicates([j.name for j in spec.joints], "joints")
    out += _duplicates([c.name for c in spec.contacts], "contacts")
    out += _joint_tree_errors(spec.joints)
    out += _contact_errors(spec)
    out += _compliance_errors(spec)
    out += _form_errors(spec)
    if out:
        return out
    if spec.current_forces is not None and len(spec.current_forces) != spec.l:
        out.append(("current_forces", f"expected {spec.l} components (l), got {len(spec.current_forces)}"))
    lo, hi = spec.limits.normal_force
    if hi is not None and hi < lo:
        out.append(("limits.normal_force", f"upper bound {hi} is below lower bound {lo}"))
    if spec.robot is None:  # the URDF form's joints are the URDF's: checked when it is read
        out += joint_errors(spec, spec.joint_names)
    if spec.objective.kind == "min_force" and spec.objective.margin is None:
        out.append(("objective.margin", "required for min_force"))
    if spec.solver not in KNOWN_SOLVERS:
        out.append(("solver", f"unknown solver {spec.solver!r}; known: {', '.join(KNOWN_SOLVERS)}"))
    return out


def joint_errors(spec: SpecSchema, names: list[str]) -> list[tuple[str, str]]:
    """The fields sized or keyed by the joints, against the joints' ``names``."""
    out: list[tuple[str, str]] = []
    q = len(names)
    for name in ("joint_torque", "joint_displacement"):
        bounds = getattr(spec.limits, name)
        if isinstance(bounds, dict):
            known = ", ".join(names)
            out += [(f"limits.{name}.{k}", f"no joint {k!r}; joints: {known}") for k in bounds if k not in names]
        elif bounds is not None and len(bounds) not in (1, q):
            out.append((f"limits.{name}", f"expected 1 or {q} bounds, got {len(bounds)}"))
    weights = spec.objective.joint_weights
    if weights is not None and len(weights) != q:
        out.append(("objective.joint_weights", f"expected {q} weights (one per joint), got {len(weights)}"))
    return out
