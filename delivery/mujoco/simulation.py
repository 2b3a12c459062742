"""An answer run in the simulation it came from: ``Δq`` onto the servos, the load onto the object,
then what held and what the contacts measure (docs/mujoco.md, the check).

The simulation runs on a copy of the state; the caller's ``data`` is left as it was.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import mujoco
import numpy as np
from graspopt.solver.linalg import Array
from graspopt.solver.model.errors import SceneError
from graspopt.solver.model.schema import BLOCK_SIZE

from .bridge import Grasp, Touch, contact_forces, load_vector, normal_force, read, touches


@dataclass(frozen=True)
class Settings:
    """How the check simulates and judges [s, m/s, m]."""

    ramp: float = 0.3  # the set-points and the load reach their values linearly over this time
    hold: float = 0.7  # then they are held at least this long,
    longest: float = 3.0  # and at most this long while the object still moves
    window: float = 0.05  # the object's speed: its centre of mass's motion over this window
    still: float = 2e-4  # held: the object slower than this at the end,
    slip: float = 1e-4  # and no contact's material points moved apart tangentially beyond this


def creep_warnings(model: mujoco.MjModel) -> list[str]:
    """The scene options under which MuJoCo's friction creeps, so that a grasp that holds sinks."""
    if model.opt.noslip_iterations > 0:
        return []
    return [
        "option noslip_iterations is 0: MuJoCo's soft friction lets a steady tangential force slide "
        "(mm/s under a held load), so a grasp that holds in the model sinks here; set noslip_iterations "
        "(e.g. 30) for static friction"
    ]


def check(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    result: dict[str, Any],
    object: str,  # noqa: A002 - as spec_from_mujoco names it
    hand: str | None = None,
    load: Any = None,
    settings: Settings | None = None,
) -> dict[str, Any]:
    """Run ``result``, the answer to ``spec_from_mujoco(model, data, object, hand, load)``, in the
    simulation: its ``joint_displacement`` onto the position servos' set-points (``gear × Δq``) and
    ``load`` onto the object, both ramped, then held until the object is still.

    Returns the ``simulation`` block (docs/mujoco.md): whether the object is held, each contact's
    slip and forces measured against predicted, the object's displacement measured against
    predicted, the settings and warnings. An answer without ``Δq`` (no feasible grasp) is run
    with the set-points held.
    """
    settings = settings or Settings()
    grasp = read(model, data, object, hand)
    _same_grasp(grasp, result)
    sim = mujoco.MjData(model)
    mujoco.mj_copyData(sim, model, data)
    mujoco.mj_forward(model, sim)
    points = [_material_points(sim, t, grasp.root) for t in grasp.contacts]
    start = pose(sim, grasp.root)
    dq = result.get("joint_displacement") or [0.0] * len(grasp.joints)
    extra = load_vector(load)
    elapsed = _run(model, sim, grasp, np.asarray(dq, dtype=float), extra, settings)
    mujoco.mj_forward(model, sim)
    moved = displacement(sim, grasp.root, start)
    contacts, new = _contacts(model, sim, grasp, points, result)
    speed = end_speed(model, sim, grasp.root, settings.window)
    predicted = np.asarray(result["t"] or [], dtype=float)
    measured = np.array([x for c in contacts for x in c["t_measured"]])
    largest = float(np.abs(predicted).max(initial=0.0))
    error = float(np.abs(measured - predicted).max(initial=0.0)) if predicted.size else None
    slip = max(c["slip"] for c in contacts)
    held = all(c["touching"] for c in contacts) and slip <= settings.slip and speed <= settings.still
    return {
        "held": bool(held),
        "object_speed": speed,
        "max_slip": slip,
        "force_error": error,
        "force_error_relative": error / largest if error is not None and largest > 0 else None,
        "object_displacement": {"measured": moved.tolist(), "predicted": result.get("object_displacement")},
        "contacts": contacts,
        "new_contacts": new,
        "extra_load": extra.tolist(),
        "settings": {**_options(model), **asdict(settings), "simulated": elapsed},
        "warnings": creep_warnings(model),
    }


def _same_grasp(grasp: Grasp, result: dict[str, Any]) -> None:
    joints, contacts = [j.name for j in grasp.joints], [t.name for t in grasp.contacts]
    if result["analysis"]["joint_names"] != joints:
        raise SceneError("result", f"its joints are not the hand's {joints}: solve this state's spec")
    if [c["name"] for c in result["contacts"]] != contacts:
        raise SceneError("result", f"its contacts are not this state's {contacts}: solve this state's spec")


def _options(model: mujoco.MjModel) -> dict[str, Any]:
    """The simulator's settings the check ran under."""
    return {
        "timestep": float(model.opt.timestep),
        "cone": mujoco.mjtCone(model.opt.cone).name.removeprefix("mjCONE_").lower(),
        "noslip_iterations": int(model.opt.noslip_iterations),
        "impratio": float(model.opt.impratio),
        "integrator": mujoco.mjtIntegrator(model.opt.integrator).name.removeprefix("mjINT_").lower(),
    }


def pose(data: mujoco.MjData, root: int) -> tuple[Array, Array]:
    """The object's centre of mass [m] and orientation (a quaternion)."""
    return data.subtree_com[root].copy(), data.xquat[root].copy()


def displacement(data: mujoco.MjData, root: int, start: tuple[Array, Array]) -> Array:
    """The object's displacement since its :func:`pose` ``start``: (Δr of its centre of mass [m],
    the world-frame rotation vector Δφ [rad])."""
    com, quat = pose(data, root)
    return np.concatenate([com - start[0], _rotation(quat, start[1])])


def _rotation(q1: Array, q0: Array) -> Array:
    """The world-frame rotation vector from orientation ``q0`` to ``q1`` [rad]."""
    local, frame = np.zeros(3), np.zeros(9)
    mujoco.mju_subQuat(local, q1, q0)  # q0 · exp(local) = q1: in q0's frame
    mujoco.mju_quat2Mat(frame, q0)
    return frame.reshape(3, 3) @ local


def _material_points(data: mujoco.MjData, t: Touch, root: int) -> tuple[Array, Array, Array]:
    """A contact's point fixed in the object and fixed in the other body (local frames), and its normal."""
    p = data.contact[t.index].pos

    def local(body: int) -> Array:
        return data.xmat[body].reshape(3, 3).T @ (p - data.xpos[body])

    return local(root), local(t.body), t.sign * data.contact[t.index].frame[:3].copy()


def _world(data: mujoco.MjData, body: int, local: Array) -> Array:
    return data.xpos[body] + data.xmat[body].reshape(3, 3) @ local


def _run(model: mujoco.MjModel, sim: mujoco.MjData, grasp: Grasp, dq: Array, extra: Array, s: Settings) -> float:
    """Ramp, hold, and stop once the object is still; the simulated time [s]."""
    ctrl0, xfrc0 = sim.ctrl.copy(), sim.xfrc_applied[grasp.root].copy()
    # xfrc_applied acts at the body's own centre of mass: the load is about the object's
    lever = sim.xipos[grasp.root] - sim.subtree_com[grasp.root]
    wrench = np.concatenate([extra[:3], extra[3:] - np.cross(lever, extra[:3])])
    start, window = sim.time, max(1, round(s.window / model.opt.timestep))
    track: list[Array] = []
    while True:
        share = min(1.0, (sim.time - start) / s.ramp) if s.ramp > 0 else 1.0
        for joint, step in zip(grasp.joints, dq, strict=True):
            for a, gear in zip(joint.actuators, joint.gears, strict=True):
                sim.ctrl[a] = ctrl0[a] + share * gear * step
        sim.xfrc_applied[grasp.root] = xfrc0 + share * wrench
        mujoco.mj_step(model, sim)
        track.append(sim.subtree_com[grasp.root].copy())
        elapsed = sim.time - start
        if elapsed >= s.ramp + s.hold and len(track) > window:
            speed = np.linalg.norm(track[-1] - track[-1 - window]) / s.window
            if speed < s.still or elapsed >= s.ramp + s.longest:
                return float(elapsed)


def _contacts(
    model: mujoco.MjModel,
    sim: mujoco.MjData,
    grasp: Grasp,
    points: list[tuple[Array, Array, Array]],
    result: dict[str, Any],
) -> tuple[list[dict[str, Any]], list[str]]:
    """Per contact of the start: still touching, its slip [m], its forces measured and predicted;
    and the contacts made since (a link that now touches the object)."""
    now = {t.name: t for t in touches(model, sim, set(grasp.bodies), set(grasp.hand), allow_none=True)}
    predicted = result["t"]
    out, start = [], 0
    for t, (in_object, in_other, normal) in zip(grasp.contacts, points, strict=True):
        size = BLOCK_SIZE[t.model]
        touching = t.name in now
        got = contact_forces(model, sim, [now[t.name]]) if touching else np.zeros(size)
        apart = _world(sim, grasp.root, in_object) - _world(sim, t.body, in_other)
        expected = predicted[start : start + size] if predicted else None
        out.append(
            {
                "name": t.name,
                "touching": touching,
                "slip": float(np.linalg.norm(apart - (apart @ normal) * normal)),
                "t_measured": got.tolist(),
                "t_predicted": expected,
                "normal_force_measured": normal_force(got, normal),
                "normal_force_predicted": None if expected is None else normal_force(np.asarray(expected), normal),
            }
        )
        start += size
    return out, sorted(set(now) - {t.name for t in grasp.contacts})


def end_speed(model: mujoco.MjModel, sim: mujoco.MjData, root: int, window: float) -> float:
    """The object's speed at the end [m/s]: one more ``window`` [s] simulated on a copy, as it is
    (its set-points and applied forces held)."""
    probe = mujoco.MjData(model)
    mujoco.mj_copyData(probe, model, sim)
    com = probe.subtree_com[root].copy()
    for _ in range(max(1, round(window / model.opt.timestep))):
        mujoco.mj_step(model, probe)
    return float(np.linalg.norm(probe.subtree_com[root] - com) / window)
