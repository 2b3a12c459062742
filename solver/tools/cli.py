"""The graspopt command line: JSON grasp specs in, JSON (or a table) out.

Errors never show a traceback: a bad spec, file or format prints one line
naming it and exits 2; anything unexpected prints one line and exits 70.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from collections.abc import Callable
from importlib.metadata import version
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from ..kernels import hold_blas_to_one_thread
from ..model.errors import GraspoptError, SpecError
from ..model.examples import example, example_names
from ..model.jsontext import strict_json
from ..model.spec import GraspSpec, parse_spec, spec_errors
from ..optimisation.solve import solve
from ..subspaces.analysis import analyse
from .report import analysis_table, design_table, evaluate_table, links_table, solve_table

EXIT_USAGE = 2
EXIT_INTERNAL = 70

DESCRIPTION = """\
Grasp force optimisation for whole-limb manipulation: which internal forces
the joints control, the best contact forces they can reach, and the joint
displacements that produce them. Try:

  graspopt example paper-4.4 | graspopt solve - --format table"""


class CliError(GraspoptError):
    """A command-line input problem (file, JSON) reported in one line."""


def read_spec(path: str) -> GraspSpec:
    """Read and validate a spec from a file, or from stdin when ``path`` is ``-``."""
    try:
        text = sys.stdin.read() if path == "-" else open(path, encoding="utf-8").read()
    except OSError as exc:
        raise CliError(f"{path}: {exc.strerror or exc}") from None
    try:
        data = strict_json(text, field=path)
    except SpecError as exc:
        raise CliError(str(exc)) from None
    if path != "-":
        data = _urdf_beside(data, Path(path).parent)
    return parse_spec(data)


def _urdf_beside(data: Any, folder: Path) -> Any:
    """The spec with a relative ``robot.urdf`` path made the file beside the spec (a spec and its
    robot travel together; from stdin a path is the working directory's, as in Python)."""
    robot = data.get("robot") if isinstance(data, dict) else None
    if not isinstance(robot, dict):
        return data
    urdf = robot.get("urdf")
    if not isinstance(urdf, str) or "<robot" in urdf or urdf.startswith("graspopt:") or Path(urdf).is_absolute():
        return data
    return data | {"robot": robot | {"urdf": str((folder / urdf).resolve())}}


def _dump(obj: Any) -> str:
    return json.dumps(obj, indent=2, allow_nan=False)


def cmd_analyse(args: argparse.Namespace) -> str:
    spec = read_spec(args.spec)
    a = analyse(spec)
    return analysis_table(spec, a) if args.format == "table" else _dump(a)


def cmd_solve(args: argparse.Namespace) -> str:
    spec = read_spec(args.spec)
    r = solve(spec, subspace=args.subspace, bases=args.bases)
    return solve_table(spec, r) if args.format == "table" else _dump(r)


def directions_arg(given: str) -> Any:
    """``axes``, ``sample:N`` or ``sample:N:SEED``, or a JSON file holding a list of 6-vectors."""
    if given == "axes":
        return given
    if given.startswith("sample:"):
        parts = given.split(":")[1:]
        if len(parts) not in (1, 2) or not all(p.isdigit() for p in parts):
            raise CliError(f"--directions: give sample:N or sample:N:SEED (whole numbers), got {given!r}")
        return {"sample": int(parts[0]), "seed": int(parts[1]) if len(parts) == 2 else 0}
    return json_arg(given, "--directions")


def cmd_evaluate(args: argparse.Namespace) -> str:
    from ..quality import evaluate

    spec = read_spec(args.spec)
    r = evaluate(spec, directions=directions_arg(args.directions), min_friction=args.min_friction)
    return evaluate_table(spec, r) if args.format == "table" else _dump(r)


def json_arg(given: str, option: str) -> Any:
    """An option's JSON: inline when it starts with ``[`` or ``{``, else the file it names."""
    if given.lstrip().startswith(("[", "{")):
        text, field = given, option
    else:
        try:
            text, field = open(given, encoding="utf-8").read(), given
        except OSError as exc:
            raise CliError(f"{option}: {given}: {exc.strerror or exc}") from None
    try:
        return strict_json(text, field=field)
    except SpecError as exc:
        raise CliError(str(exc)) from None


def cmd_design(args: argparse.Namespace) -> str:
    from ..design import design_preload

    spec = read_spec(args.spec)
    r = design_preload(spec, json_arg(args.loads, "--loads"), objective=args.objective, margin=args.margin)
    return design_table(spec, r) if args.format == "table" else _dump(r)


def cmd_batch(args: argparse.Namespace) -> str:
    from . import batchfile

    source, out = Path(args.input), Path(args.output)
    if not source.is_file():
        raise CliError(f"{source}: No such file")
    if args.workers < 1:
        raise CliError(f"--workers: give 1 or more, got {args.workers}")
    if args.address and args.engine != "ray":
        raise CliError("--address: only with --engine ray")
    task = batchfile.Task(args.task, directions_arg(args.directions), args.min_friction)
    try:
        outcome = batchfile.run(
            source, out, workers=args.workers, resume=args.resume, task=task, engine=args.engine, address=args.address
        )
    except OSError as exc:
        raise CliError(f"{exc.filename or out}: {exc.strerror or exc}") from None
    if outcome.interrupted:
        print(
            f"graspopt: interrupted after {outcome.skipped + outcome.written} lines; "
            f"--resume continues from line {outcome.skipped + outcome.written + 1}",
            file=sys.stderr,
        )
        raise KeyboardInterrupt
    return f"wrote {outcome.written} lines to {out}" + (
        f" (after {outcome.skipped} done before)" if args.resume else ""
    )


def _first_sentence(text: str) -> str:
    """A description's first sentence."""
    return text.split(". ")[0].rstrip(".")


def cmd_example(args: argparse.Namespace) -> str:
    if args.name is None:  # each with its one line, so that a newcomer can pick one
        names = example_names()
        width = max(len(n) for n in names)
        return "\n".join(f"{n:<{width}}  {_first_sentence(example(n).get('description') or '')}" for n in names)
    return _dump(example(args.name))


def cmd_bench(args: argparse.Namespace) -> str:
    from . import batch_bench, bench, design_bench, quality_bench

    if 0 < args.batch_lines <= batch_bench.SHORT:
        raise CliError(f"--batch-lines: give more than {batch_bench.SHORT} lines (the steady clock starts there), or 0")
    out = Path(args.out)
    rows = bench.run(sizes=args.sizes, out_dir=out, budget=args.budget)
    quality = quality_bench.run(budget=args.budget)
    bench.write_csv(quality, out / "quality.csv")
    design = design_bench.run(budget=args.budget)
    bench.write_csv(design, out / "design.csv")
    batch = ""
    if args.batch_lines > 0:
        rates = batch_bench.run(lines=args.batch_lines)
        batch = "\n\nbatch throughput (graspopt batch, a new geometry every line):\n"
        batch += batch_bench.summary(rates, args.batch_lines, 8)
    return (
        bench.table(rows)
        + "\n\ngrasp quality (graspopt evaluate) against one solve of the same grasp:\n"
        + quality_bench.table(quality)
        + "\n\npreload design (graspopt design) against one solve of the same grasp:\n"
        + design_bench.table(design)
        + batch
        + f"\nwrote {out}/solve.csv, quality.csv, design.csv and solve.png"
    )


def _picture_format(out: Path, given: str | None, allowed: tuple[str, ...]) -> str:
    fmt = given or out.suffix.lstrip(".").lower()
    if fmt not in allowed:
        raise CliError(f"{out}: cannot write a {fmt or 'suffix-less'} picture; give {' or '.join(allowed)}")
    return fmt


def _write(out: Path, data: bytes) -> None:
    try:
        out.write_bytes(data)
    except OSError as exc:
        raise CliError(f"{out}: {exc.strerror or exc}") from None


def cmd_plot(args: argparse.Namespace) -> str:
    out = Path(args.output)
    if args.bench:
        from . import bench

        _picture_format(out, args.format, ("png",))
        rows = bench.read_csv(Path(args.bench))
        bench.plot(rows, out)
        return f"wrote {out}"
    if args.spec is None:
        raise CliError("plot: give a SPEC (or --bench results.csv)")
    from .plot import FORMATS, plot_grasp

    fmt = _picture_format(out, args.format, tuple(FORMATS))
    data = plot_grasp(read_spec(args.spec), fmt, parts=args.parts)
    _write(out, data)
    return f"wrote {out} ({len(data)} bytes)"


def cmd_links(args: argparse.Namespace) -> str:
    from ..kinematics import urdf
    from ..model.spec import Robot

    configuration = {}
    if args.configuration is not None:
        try:
            configuration = strict_json(args.configuration, field="--configuration")
        except SpecError as exc:
            raise CliError(str(exc)) from None
    try:
        given = {"urdf": args.urdf, "configuration": configuration, "base_link": args.base_link}
        robot = Robot.model_validate(given | {"joint_limits": args.joint_limits})
        frames = urdf.link_frames(robot, allow_paths=True)
    except ValidationError as exc:
        raise SpecError(spec_errors(exc)) from None
    except urdf.URDFError as exc:
        raise SpecError([(exc.field.replace("robot.", "--", 1).replace("--urdf", "URDF"), str(exc))]) from None
    return links_table(frames, args.base_link) if args.format == "table" else _dump(frames)


def cmd_serve(args: argparse.Namespace) -> str:
    # Imported here so that the numerical package never loads the web stack.
    from graspopt.service.main import run

    run(host=args.host, port=args.port, workers=args.workers)
    return ""


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="graspopt", description=DESCRIPTION, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    p.add_argument("--version", action="version", version=f"graspopt {version('graspopt')}")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

    def add(name: str, fn: Callable[[argparse.Namespace], str], help: str) -> argparse.ArgumentParser:
        sp = sub.add_parser(name, help=help, description=help)
        sp.set_defaults(fn=fn)
        return sp

    sp = add("analyse", cmd_analyse, "active/preload decomposition of a grasp spec")
    sp.add_argument("spec", help="grasp spec JSON file, or - for stdin")
    sp.add_argument("--format", choices=["json", "table"], default="json")

    sp = add("solve", cmd_solve, "optimise the contact forces over the active subspace")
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

    sp = add("evaluate", cmd_evaluate, "grasp quality: load capacity per direction, and the minimum friction")
    sp.add_argument("spec", help="grasp spec JSON file, or - for stdin (its load is the base load)")
    sp.add_argument(
        "--directions",
        default="axes",
        metavar="axes|sample:N[:SEED]|ROWS.json",
        help="the 12 ± axes (default; moments scaled by the grasp's length scale), N seeded random "
        "directions, or a JSON file with a list of 6-vectors (force [N], moment [N·m])",
    )
    sp.add_argument("--min-friction", action="store_true", help="also find the smallest friction scale that holds")
    sp.add_argument("--format", choices=["json", "table"], default="json")

    sp = add("design", cmd_design, "the one preload that makes a grasp hold across all the loads it must carry")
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

    sp = add("batch", cmd_batch, "solve (or evaluate) a JSON Lines file of specs into a JSON Lines file, in order")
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

    sp = add("example", cmd_example, "print a shipped example spec (no name: list them)")
    sp.add_argument("name", nargs="?")

    sp = add("plot", cmd_plot, "draw a grasp (contacts, cones, limbs, forces to scale) or the benchmark figure")
    sp.add_argument("spec", nargs="?", help="grasp spec JSON file, or - for stdin")
    sp.add_argument("-o", "--output", required=True, help="grasp.png or grasp.svg")
    sp.add_argument("--format", choices=["png", "svg"], default=None, help="default: from the output's suffix")
    sp.add_argument("--parts", action="store_true", help="also draw each force's load / active / preload parts")
    sp.add_argument("--bench", metavar="CSV", help="draw the benchmark's time-against-contacts figure instead")

    sp = add("bench", cmd_bench, "time the fast path against the straightforward alternative")
    sp.add_argument("--sizes", type=int, nargs="+", default=[3, 8, 16, 32, 64], help="random grasp sizes")
    sp.add_argument("--out", default="benchmarks/results", help="folder for the CSV and the plot")
    sp.add_argument("--budget", type=float, default=2.0, help="seconds of interleaved rounds per case")
    sp.add_argument(
        "--batch-lines", type=int, default=1000, help="random grasps per batch run (1 and 2 workers); 0: no batch line"
    )

    sp = add("links", cmd_links, "each link's frame of a URDF at a configuration, in the frame of a spec's positions")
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

    sp = add("serve", cmd_serve, "run the REST service (uvicorn)")
    sp.add_argument("--host", default=None, help="default: GRASPOPT_HOST or 127.0.0.1")
    sp.add_argument("--port", type=int, default=None, help="default: GRASPOPT_PORT or 8000")
    sp.add_argument("--workers", type=int, default=None, help="default: GRASPOPT_WORKERS or 1")
    return p


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    hold_blas_to_one_thread()  # graspopt's own process: its matrices are small (solver/kernels)
    try:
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


if __name__ == "__main__":
    sys.exit(main())
