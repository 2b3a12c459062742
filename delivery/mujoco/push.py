"""The push protocol: the grasped object pushed along ±x, ±y and ±z, with or without the controller.

After DexGraspBench's evaluation: each push starts from the same state, ramps a force on the
object's centre of mass up to its size, then holds it. The object is held when at the end it is
within 5 mm and 5° of where it started and moves slower than 1 mm/s (docs/mujoco.md, pushes).

    pushes = push_all(model, data, "ball", force=2.0, control="gentle")
    [p.held for p in pushes]
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from .bridge import body_id, subtree
from .control import GraspController
from .simulation import displacement, end_speed, pose

#: The six pushes, in the order they are run and reported.
DIRECTIONS: dict[str, tuple[float, float, float]] = {
    "+x": (1.0, 0.0, 0.0), "-x": (-1.0, 0.0, 0.0), "+y": (0.0, 1.0, 0.0),
    "-y": (0.0, -1.0, 0.0), "+z": (0.0, 0.0, 1.0), "-z": (0.0, 0.0, -1.0),
}  # fmt: skip
#: Held: at the end within this far of the start [m] and this turn [rad], and slower than this [m/s].
HELD = (0.005, np.radians(5.0), 0.001)
#: The ramp [s]; a push is ramped over it, then held to the end of its run.
RAMP = 0.5
#: The window over which the end speed is measured [s] (:func:`.simulation.end_speed`).
WINDOW = 0.1


@dataclass(frozen=True)
class Push:
    """One push's run and verdict.

    ``direction`` (a key of :data:`DIRECTIONS`), ``force`` [N]; ``held`` by the :data:`HELD`
    thresholds; at the end ``moved`` [m], ``turned`` [rad] and ``speed`` [m/s]; the trace, one
    entry per sample: ``time`` [s from the push's start], ``squeeze`` (Σ f_n on the object [N]),
    ``margin`` (the controller's worst margin [N]; NaN without a controller or without an answer),
    ``displacement`` (the distance from the start [m]); ``mean_squeeze`` over the run [N];
    ``contacts`` at the end.
    """

    direction: str
    force: float
    held: bool
    moved: float
    turned: float
    speed: float
    mean_squeeze: float
    contacts: int
    time: tuple[float, ...]
    squeeze: tuple[float, ...]
    margin: tuple[float, ...]
    displacement: tuple[float, ...]

    def as_json(self) -> dict[str, Any]:
        """The push as JSON takes it: a margin with no answer is null."""
        out = dict(self.__dict__)
        out["margin"] = [None if np.isnan(m) else m for m in self.margin]
        return out


def push(
    model: mujoco.MjModel, data: mujoco.MjData, object: str, direction: str, force: float = 2.0,
    duration: float = 2.0, control: Callable[[mujoco.MjModel, mujoco.MjData], GraspController] | None = None,
    sample: float = 0.01, lead: float = 0.0,
) -> Push:  # fmt: skip
    """Push ``object`` from the state ``data`` (left as it is: the run is on a copy) along
    ``direction`` with ``force`` [N], ramped over :data:`RAMP` and held for the rest of ``duration``
    [s]; ``control`` makes the controller of the copy (None: the set-points stay), ``sample`` [s]
    the trace's spacing, ``lead`` [s] the time the controller runs before the push starts (the
    push is judged from where the object is then)."""
    root = body_id(model, object, "object")
    sim = mujoco.MjData(model)
    mujoco.mj_copyData(sim, model, data)
    mujoco.mj_forward(model, sim)
    ctl = control(model, sim) if control else None
    dt = model.opt.timestep
    for _ in range(round(lead / dt)):  # the controller takes the grasp before the push
        if ctl:
            ctl(model, sim)
        mujoco.mj_step(model, sim)
    start = pose(sim, root)
    every = max(1, round(sample / dt))
    trace: list[tuple[float, float, float, float]] = []
    for step in range(round(duration / dt)):
        t = step * dt
        sim.xfrc_applied[root, :3] = force * min(1.0, t / RAMP) * np.asarray(DIRECTIONS[direction])
        if ctl:
            ctl(model, sim)
        mujoco.mj_step(model, sim)
        if step % every == 0:
            margin = ctl.record[-1].margin if ctl and ctl.record and ctl.record[-1].margin is not None else np.nan
            moved = float(np.linalg.norm(displacement(sim, root, start)[:3]))
            trace.append((t, squeeze(model, sim, root), float(margin), moved))
    end = displacement(sim, root, start)
    speed = end_speed(model, sim, root, WINDOW)
    moved, turned = float(np.linalg.norm(end[:3])), float(np.linalg.norm(end[3:]))
    times, squeezes, margins, moves = (tuple(v) for v in zip(*trace, strict=True))
    return Push(
        direction, force, moved < HELD[0] and turned < HELD[1] and speed < HELD[2], moved, turned, speed,
        float(np.mean(squeezes)), len(_on_object(model, sim, root)), times, squeezes, margins, moves,
    )  # fmt: skip


def push_all(
    model: mujoco.MjModel, data: mujoco.MjData, object: str, force: float = 2.0, duration: float = 2.0,
    control: str | dict[str, Any] | None = "gentle", lead: float = 2.0, **controller: Any,
) -> list[Push]:  # fmt: skip
    """The six pushes of :data:`DIRECTIONS` from ``data``; ``control`` the controller's objective
    (None: no controller), ``lead`` [s] its time on the grasp before each push, ``controller`` its
    other arguments (:class:`GraspController`)."""

    def make(model: mujoco.MjModel, sim: mujoco.MjData) -> GraspController:
        return GraspController(model, sim, object, objective=control, **controller)  # type: ignore[arg-type]

    maker = make if control is not None else None
    return [push(model, data, object, d, force, duration, maker, lead=lead if maker else 0.0) for d in DIRECTIONS]


def opened(
    model: mujoco.MjModel, data: mujoco.MjData, object: str, target: float, joints: tuple[str, ...],
    widest: float = 0.5, settling: float = 1.0,
) -> tuple[float, mujoco.MjData]:  # fmt: skip
    """The open-loop alternative to a controller: the servos of ``joints`` (their actuators of the
    same names) opened together by one common angle [rad] until the settled grasp squeezes
    ``target`` [N], found by bisection in [0, ``widest``]; the angle and the state, settled for
    ``settling`` [s]."""
    root = body_id(model, object, "object")
    servos = [model.actuator(name).id for name in joints]

    def at(angle: float) -> mujoco.MjData:
        sim = mujoco.MjData(model)
        mujoco.mj_copyData(sim, model, data)
        sim.ctrl[servos] -= angle
        for _ in range(round(settling / model.opt.timestep)):
            mujoco.mj_step(model, sim)
        return sim

    closed, wide = 0.0, widest
    for _ in range(14):  # to widest / 2^14: 3e-5 rad of 0.5
        middle = 0.5 * (closed + wide)
        closed, wide = (middle, wide) if squeeze(model, at(middle), root) > target else (closed, middle)
    return closed, at(closed)


def squeeze(model: mujoco.MjModel, data: mujoco.MjData, root: int) -> float:
    """Σ f_n of the contacts on the object ``root``'s subtree [N]."""
    out, f = 0.0, np.zeros(6)
    for i in _on_object(model, data, root):
        mujoco.mj_contactForce(model, data, i, f)
        out += float(f[0])
    return out


def _on_object(model: mujoco.MjModel, data: mujoco.MjData, root: int) -> list[int]:
    """The contacts between the object ``root``'s subtree and anything else, by index."""
    obj = subtree(model, root)
    pairs = ((int(model.geom_bodyid[c.geom1]), int(model.geom_bodyid[c.geom2])) for c in data.contact[: data.ncon])
    return [i for i, (a, b) in enumerate(pairs) if (a in obj) != (b in obj)]


def plot(pushes: list[Push], path: str | Path, title: str = "") -> Path:
    """The runs' margin, squeeze and displacement against time, one line per push, to ``path``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 1, figsize=(7.5, 7.5), sharex=True)
    for p in pushes:
        label = f"{p.direction} {'held' if p.held else 'not held'}"
        axes[0].plot(p.time, p.margin, label=label)
        axes[1].plot(p.time, p.squeeze, label=label)
        axes[2].plot(p.time, np.asarray(p.displacement) * 1e3, label=label)
    axes[0].ticklabel_format(axis="y", useOffset=False)
    axes[2].axhline(HELD[0] * 1e3, color="grey", linestyle="--", linewidth=0.8)
    for ax, what in zip(axes, ("worst margin [N]", "squeeze Σ f_n [N]", "displacement [mm]"), strict=True):
        ax.set_ylabel(what)
        ax.grid(alpha=0.3)
    axes[0].legend(ncol=3, fontsize=8)
    axes[2].set_xlabel("time from the push's start [s]")
    fig.suptitle(title or (f"pushes of {pushes[0].force:g} N" if pushes else ""))
    fig.tight_layout()
    out = Path(path)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out
