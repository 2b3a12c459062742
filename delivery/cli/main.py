"""The graspopt command line: JSON grasp specs in, JSON (or a table) out.

Errors never show a traceback: a bad spec, file or format prints one line
naming it and exits 2; anything unexpected prints one line and exits 70.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Callable
from importlib.metadata import version
from typing import Any

from graspopt.solver.model.errors import GraspoptError, SpecError

from . import commands

EXIT_USAGE = 2
EXIT_INTERNAL = 70

DESCRIPTION = """\
Grasp force optimisation for whole-limb manipulation: which internal forces
the joints control, the best contact forces they can reach, and the joint
displacements that produce them. Try:

  graspopt example paper-4.4 | graspopt solve - --format table"""


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="graspopt", description=DESCRIPTION, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    p.add_argument("--version", action="version", version=f"graspopt {version('graspopt')}")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for arguments in COMMANDS:
        arguments(sub)
    return p


def _command(
    sub: Any, name: str, fn: Callable[[argparse.Namespace], str], help: str, computes: bool = True
) -> argparse.ArgumentParser:
    """The subcommand ``name``, run by ``fn`` (``computes``: it does numerics, so BLAS is held to one thread)."""
    sp: argparse.ArgumentParser = sub.add_parser(name, help=help, description=help)
    sp.set_defaults(fn=fn, computes=computes)
    return sp


def _analyse_arguments(sub: Any) -> None:
    sp = _command(sub, "analyse", commands.cmd_analyse, "active/preload decomposition of a grasp spec")
    sp.add_argument("spec", help="grasp spec JSON file, or - for stdin")
    sp.add_argument("--format", choices=["json", "table"], default="json")


def _solve_arguments(sub: Any) -> None:
    sp = _command(sub, "solve", commands.cmd_solve, "optimise the contact forces over the active subspace")
    sp.add_argument("spec", help="grasp spec JSON file, or - for stdin")
    sp.add_argument("--format", choices=["json", "table"], default="json")
    sp.add_argument(
        "--subspace",
        choices=["active", "internal"],
        default="active",
        help="active (default): the joints move only the active forces, the preload is held; "
        "internal: every internal force free, what an analysis ignoring the hand's defectivity promises",
    )
    sp.add_argument("--bases", action="store_true", help="include analysis.E and analysis.P (l × e, l × p)")
    sp.add_argument(
        "--frame", choices=["world", "contact"], default="world",
        help="contact: each contact also gives its force and moment along its normal and tangents (contact_frame)",
    )  # fmt: skip
    sp.add_argument(
        "--gradients", action="store_true",
        help="add the gradients block: d objective.value / d load, current_forces, contacts, joints",
    )  # fmt: skip


def _evaluate_arguments(sub: Any) -> None:
    sp = _command(
        sub, "evaluate", commands.cmd_evaluate, "grasp quality: load capacity per direction, and the minimum friction"
    )
    sp.add_argument("spec", help="grasp spec JSON file, or - for stdin (its load is the base load)")
    sp.add_argument(
        "--directions",
        default="axes",
        metavar="axes|sample:N[:SEED]|ROWS.json",
        help="the 12 ± axes (default; moments scaled by the grasp's length scale), N seeded random "
        "directions, or a JSON file with a list of 6-vectors (force [N], moment [N·m])",
    )
    sp.add_argument("--min-friction", action="store_true", help="also find the smallest friction scale that holds")
    sp.add_argument(
        "--gradients", action="store_true",
        help="each capacity and the score with its gradients block: d capacity / d load, contacts, joints",
    )  # fmt: skip
    sp.add_argument(
        "--robust", default=None, metavar="JSON",
        help='also the margin and capacities that hold for μ down to (1 − δ) μ and normals within α, and '
        'to first order for contact points within ε: {"friction": δ, "normal_angle": α [rad], "position": ε [m]}',
    )  # fmt: skip
    sp.add_argument("--format", choices=["json", "table"], default="json")


def _design_arguments(sub: Any) -> None:
    sp = _command(
        sub, "design", commands.cmd_design, "the one preload that makes a grasp hold across all the loads it must carry"
    )
    sp.add_argument("spec", help="grasp spec JSON file, or - for stdin (current_forces: the current state)")
    sp.add_argument(
        "--loads",
        required=True,
        metavar="LOADS.json|JSON",
        help='a file or inline JSON: a list of wrenches [fx, fy, fz, mx, my, mz], or {"weight": W, '
        '"orientations": [...]} or {"weight": W, "sample": N, "seed": S}',
    )
    sp.add_argument("--objective", choices=["max_margin", "min_preload"], default="max_margin")
    sp.add_argument("--margin", type=float, default=None, help="the margin every contact keeps, for min_preload [N]")
    sp.add_argument("--format", choices=["json", "table"], default="json")


def _batch_arguments(sub: Any) -> None:
    about = "solve (or evaluate) a JSON Lines file of specs into a JSON Lines file, in order"
    sp = _command(sub, "batch", commands.cmd_batch, about)
    sp.add_argument("input", metavar="IN.jsonl", help="one spec per line")
    sp.add_argument("-o", "--output", required=True, metavar="OUT.jsonl", help="one result or error object per line")
    sp.add_argument("--workers", type=int, default=1, help="worker processes (default 1)")
    sp.add_argument("--resume", action="store_true", help="continue an interrupted run: keep OUT's complete lines")
    sp.add_argument(
        "--task", choices=["solve", "evaluate"], default="solve", help="solve (default) or evaluate each spec"
    )
    sp.add_argument("--directions", default="axes", help="for --task evaluate: as graspopt evaluate's")
    sp.add_argument("--min-friction", action="store_true", help="for --task evaluate: also the minimum friction")
    sp.add_argument(
        "--engine",
        choices=["local", "ray"],
        default="local",
        help="local worker processes (default), or Ray tasks (pip install 'graspopt[ray]')",
    )
    sp.add_argument("--address", default=None, help="with --engine ray: a cluster to join (auto, ray://host:10001)")


def _mujoco_arguments(sub: Any) -> None:
    about = "read a grasp from a MuJoCo scene, solve it, and with --check run the answer in the scene's physics"
    sp = _command(sub, "mujoco", commands.cmd_mujoco, about)
    sp.add_argument(
        "scene",
        help="an MJCF file, or a shipped scene: graspopt:three-finger-box, graspopt:parallel-jaw-soft, "
        "graspopt:allegro-power, graspopt:allegro-fingertip",
    )
    sp.add_argument("--object", default=None, help="the grasped body (default for a shipped scene: its box or ball)")
    sp.add_argument("--hand", default=None, help="the hand's root body (default: every moving body but the object)")
    sp.add_argument("--key", default="grasp", help="the keyframe to start from, if the scene has it (default: grasp)")
    sp.add_argument(
        "--settle", type=float, default=5.0, metavar="SECONDS",
        help="simulate at most this long until the scene is still before reading it (default 5; 0: read as loaded)",
    )  # fmt: skip
    sp.add_argument(
        "--load", default=None, metavar="JSON", help='an extra load on the object, e.g. {"force": [0, 0, -1]}'
    )
    sp.add_argument(
        "--spec", default=None, metavar="JSON", help='spec fields to set, e.g. {"objective": {"kind": "min_change"}}'
    )
    sp.add_argument("--check", action="store_true", help="run the answer in the simulation: the simulation block")
    sp.add_argument(
        "--control", action="store_true",
        help="run the push protocol: the object pushed along ±x, ±y, ±z, with the closed-loop controller (and "
        "without it: --objective none)",
    )  # fmt: skip
    sp.add_argument(
        "--objective", default="gentle", metavar="NAME|JSON",
        help='with --control: gentle (default), hold, firm, none (no controller), or an objective, '
        'e.g. {"kind": "min_force", "margin": 1}',
    )  # fmt: skip
    sp.add_argument("--push", type=float, default=2.0, metavar="N", help="with --control: the push [N] (default 2)")
    sp.add_argument(
        "--duration", type=float, default=2.0, metavar="SECONDS", help="with --control: each push's run (default 2)"
    )
    sp.add_argument("--rate", type=float, default=100.0, metavar="HZ", help="with --control: control steps a second")
    sp.add_argument("--plot", default=None, metavar="PNG", help="with --control: margin, squeeze and displacement")
    sp.add_argument("--frame", choices=["world", "contact"], default="world", help="as graspopt solve's")
    sp.add_argument("--spec-only", action="store_true", help="print the spec read from the scene instead of solving it")
    sp.add_argument("--format", choices=["json", "table"], default="json")


def _export_arguments(sub: Any) -> None:
    sp = _command(
        sub, "export", commands.cmd_export, "write a grasp's force program as a C library for real-time controllers"
    )
    sp.add_argument("spec", help="grasp spec JSON file, or - for stdin")
    sp.add_argument("-o", "--output", required=True, metavar="DIR", help="the folder to write (created)")
    sp.add_argument("--name", default="grasp", help="the C API's prefix: NAME_solve, NAME.h (default grasp)")
    sp.add_argument(
        "--check", action="store_true",
        help="build it with the system's C compiler and compare it with solve() on loads around the spec's",
    )  # fmt: skip


def _example_arguments(sub: Any) -> None:
    sp = _command(
        sub, "example", commands.cmd_example, "print a shipped example spec (no name: list them)", computes=False
    )
    sp.add_argument("name", nargs="?")


def _plot_arguments(sub: Any) -> None:
    sp = _command(
        sub, "plot", commands.cmd_plot, "draw a grasp (contacts, cones, limbs, forces to scale) or the benchmark figure"
    )
    sp.add_argument("spec", nargs="?", help="grasp spec JSON file, or - for stdin")
    sp.add_argument("-o", "--output", required=True, help="grasp.png or grasp.svg")
    sp.add_argument("--format", choices=["png", "svg"], default=None, help="default: from the output's suffix")
    sp.add_argument("--parts", action="store_true", help="also draw each force's load / active / preload parts")
    sp.add_argument("--bench", metavar="CSV", help="draw the benchmark's time-against-contacts figure instead")


def _bench_arguments(sub: Any) -> None:
    sp = _command(sub, "bench", commands.cmd_bench, "time the fast path against the straightforward alternative")
    sp.add_argument("--sizes", type=int, nargs="+", default=[3, 8, 16, 32, 64], help="random grasp sizes")
    sp.add_argument("--out", default="benchmarks/results", help="folder for the CSV and the plot")
    sp.add_argument("--budget", type=float, default=2.0, help="seconds of interleaved rounds per case")
    sp.add_argument(
        "--batch-lines", type=int, default=1000, help="random grasps per batch run (1 and 2 workers); 0: no batch line"
    )


def _links_arguments(sub: Any) -> None:
    about = "each link's frame of a URDF at a configuration, in the frame of a spec's positions"
    sp = _command(sub, "links", commands.cmd_links, about)
    sp.add_argument("urdf", metavar="URDF", help="a URDF file, or a shipped robot as graspopt:NAME")
    sp.add_argument(
        "--configuration", metavar="JSON", default=None, help='joint values by name [rad or m], e.g. {"joint_1.0": 0.9}'
    )
    sp.add_argument("--base-link", default=None, help="the frame of the positions (robot.base_link); default: the root")
    sp.add_argument(
        "--joint-limits", choices=["enforce", "ignore"], default="enforce",
        help="enforce (default): refuse a configuration outside a joint's URDF limits, as a spec does",
    )  # fmt: skip
    sp.add_argument("--format", choices=["json", "table"], default="table")


def _serve_arguments(sub: Any) -> None:
    sp = _command(sub, "serve", commands.cmd_serve, "run the REST service (uvicorn)", computes=False)
    sp.add_argument("--host", default=None, help="default: GRASPOPT_HOST or 127.0.0.1")
    sp.add_argument("--port", type=int, default=None, help="default: GRASPOPT_PORT or 8000")
    sp.add_argument("--workers", type=int, default=None, help="default: GRASPOPT_WORKERS or 1")


#: Each command's arguments, in the order ``graspopt --help`` lists them.
COMMANDS = (
    _analyse_arguments,
    _solve_arguments,
    _evaluate_arguments,
    _design_arguments,
    _batch_arguments,
    _mujoco_arguments,
    _export_arguments,
    _example_arguments,
    _plot_arguments,
    _bench_arguments,
    _links_arguments,
    _serve_arguments,
)


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    try:
        if args.computes:  # graspopt's own process: its matrices are small (solver/kernels)
            from graspopt.solver.kernels import hold_blas_to_one_thread

            hold_blas_to_one_thread()
        out = args.fn(args)
    except SpecError as exc:
        print(f"graspopt: invalid spec: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except GraspoptError as exc:
        print(f"graspopt: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        return 130
    except Exception as exc:  # noqa: BLE001 - the promise is: never a traceback
        print(f"graspopt: internal error: {type(exc).__name__}: {exc}", file=sys.stderr)
        return EXIT_INTERNAL
    if out:
        try:
            print(out, flush=True)
        except BrokenPipeError:  # the reader (e.g. head) closed early: not an error of ours
            sys.stdout = open(os.devnull, "w")  # noqa: SIM115 - so that the exit flush is quiet too
            return 0
    return 0
