"""The commands of the graspopt command line, one function each: arguments in, the text to print out.

Each command imports the numerics it uses when it runs, so that ``graspopt --version`` and
``graspopt example`` load none of them, and a command of an extra (plot, serve, links) says
which extra it needs when that is not installed.
"""

from __future__ import annotations

import argparse
import json
import sys
import warnings
from importlib.util import find_spec
from pathlib import Path
from typing import TYPE_CHECKING, Any

from graspopt.solver.model.errors import CliError, SpecError
from graspopt.solver.model.examples import example, example_names
from graspopt.solver.model.jsontext import strict_json

if TYPE_CHECKING:
    from graspopt.solver.model.spec import GraspSpec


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
    from graspopt.solver.kinematics.resolve import parse_spec

    return parse_spec(data)


def _urdf_beside(data: Any, folder: Path) -> Any:
    """The spec with a relative ``robot.urdf`` path made the file beside the spec (a spec and its
    robot travel together; from stdin a path is the working directory's, as in Python)."""
    robot = data.get("robot") if isinstance(data, dict) else None
    if not isinstance(robot, dict):
        return data
    from graspopt.solver.model.schema import SHIPPED_ROBOT

    urdf = robot.get("urdf")
    if not isinstance(urdf, str) or "<robot" in urdf or urdf.startswith(SHIPPED_ROBOT) or Path(urdf).is_absolute():
        return data
    return data | {"robot": robot | {"urdf": str((folder / urdf).resolve())}}


def _dump(obj: Any) -> str:
    return json.dumps(obj, indent=2, allow_nan=False)


def cmd_analyse(args: argparse.Namespace) -> str:
    from graspopt.solver.results.analyse import analyse

    from .tables import analysis_table

    spec = read_spec(args.spec)
    a = analyse(spec)
    return analysis_table(spec, a) if args.format == "table" else _dump(a)


def cmd_solve(args: argparse.Namespace) -> str:
    from graspopt.solver.results.solve import solve

    from .tables import solve_table

    spec = read_spec(args.spec)
    r = solve(spec, subspace=args.subspace, bases=args.bases, frame=args.frame, gradients=args.gradients)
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
    from graspopt.solver.quality import evaluate

    from .tables import evaluate_table

    spec = read_spec(args.spec)
    robust = None if args.robust is None else _uncertainty(json_arg(args.robust, "--robust"))
    r = evaluate(spec, directions=directions_arg(args.directions), min_friction=args.min_friction, robust=robust,
                 gradients=args.gradients)  # fmt: skip
    return evaluate_table(spec, r) if args.format == "table" else _dump(r)


def _uncertainty(given: Any) -> Any:
    """``--robust``'s JSON, checked here so that its error names the option, not the spec."""
    from graspopt.solver.model.errors import SpecError
    from graspopt.solver.quality.robust import uncertainty

    try:
        uncertainty(given)
    except SpecError as exc:
        field, said = exc.errors[0]
        raise CliError(f"--robust: {field.removeprefix('robust').lstrip('.') or 'value'}: {said}") from None
    return given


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
    from graspopt.solver.design import design_preload

    from .tables import design_table

    spec = read_spec(args.spec)
    r = design_preload(spec, json_arg(args.loads, "--loads"), objective=args.objective, margin=args.margin)
    return design_table(spec, r) if args.format == "table" else _dump(r)


def cmd_batch(args: argparse.Namespace) -> str:
    from graspopt import batch

    source, out = Path(args.input), Path(args.output)
    if not source.is_file():
        raise CliError(f"{source}: No such file")
    if args.workers < 1:
        raise CliError(f"--workers: give 1 or more, got {args.workers}")
    if args.address and args.engine != "ray":
        raise CliError("--address: only with --engine ray")
    task = batch.Task(args.task, directions_arg(args.directions), args.min_friction)
    try:
        outcome = batch.run(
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
    from graspopt.bench import batch as batch_bench
    from graspopt.bench import design as design_bench
    from graspopt.bench import quality as quality_bench
    from graspopt.bench import solve as bench
    from graspopt.bench.timing import write_csv

    if 0 < args.batch_lines <= batch_bench.SHORT:
        raise CliError(f"--batch-lines: give more than {batch_bench.SHORT} lines (the steady clock starts there), or 0")
    out = Path(args.out)
    rows = bench.run(sizes=args.sizes, out_dir=out, budget=args.budget)
    quality = quality_bench.run(budget=args.budget)
    write_csv(quality, out / "quality.csv")
    design = design_bench.run(budget=args.budget)
    write_csv(design, out / "design.csv")
    control = ""
    if find_spec("mujoco") is not None:  # the mujoco extra: the closed loop's step
        from graspopt.bench import control as control_bench

        row = control_bench.run()
        write_csv([row], out / "control.csv")
        control = "\n\nclosed-loop control step (GraspController, gentle, 100 Hz) against bare Clarabel:\n"
        control += control_bench.table(row)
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
        + control
        + batch
        + f"\nwrote {out}/solve.csv, quality.csv, design.csv{', control.csv' if control else ''} and solve.png"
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
        _extra("matplotlib", "plots", "graspopt plot")
        from graspopt.bench import solve as bench
        from graspopt.bench.timing import read_csv

        _picture_format(out, args.format, ("png",))
        rows = read_csv(Path(args.bench))
        bench.plot(rows, out)
        return f"wrote {out}"
    if args.spec is None:
        raise CliError("plot: give a SPEC (or --bench results.csv)")
    _extra("matplotlib", "plots", "graspopt plot")
    from graspopt.plots.grasp import FORMATS, plot_grasp

    fmt = _picture_format(out, args.format, tuple(FORMATS))
    data = plot_grasp(read_spec(args.spec), fmt, parts=args.parts)
    _write(out, data)
    return f"wrote {out} ({len(data)} bytes)"


def cmd_links(args: argparse.Namespace) -> str:
    _extra("pinocchio", "urdf", "graspopt links")
    from graspopt.solver.kinematics import urdf
    from graspopt.solver.model.schema import Robot
    from graspopt.solver.model.spec import spec_errors
    from pydantic import ValidationError

    from .tables import links_table

    configuration = {}
    if args.configuration is not None:
        try:
            configuration = strict_json(args.configuration, field="--configuration")
        except SpecError as exc:
            raise CliError(str(exc)) from None
    try:
        given = {"urdf": args.urdf, "configuration": configuration, "base_link": args.base_link}
        robot = Robot.model_validate(given | {"joint_limits": args.joint_limits})
        said = urdf.Options(configuration="--configuration", ignore_limits="pass --joint-limits ignore")
        frames = urdf.link_frames(robot, allow_paths=True, said=said)
    except ValidationError as exc:
        raise SpecError(spec_errors(exc)) from None
    except urdf.URDFError as exc:
        raise SpecError([(exc.field.replace("robot.", "--", 1).replace("--urdf", "URDF"), str(exc))]) from None
    return links_table(frames, args.base_link) if args.format == "table" else _dump(frames)


def cmd_mujoco(args: argparse.Namespace) -> str:
    _extra("mujoco", "mujoco", "graspopt mujoco")
    from graspopt.mujoco import (
        SCENES,
        CreepWarning,
        check,
        initial_state,
        settle,
        spec_from_mujoco,
        within_linear_model,
    )
    from graspopt.solver.model.schema import SHIPPED_ROBOT
    from graspopt.solver.results.solve import solve

    from .tables import mujoco_table

    if args.settle < 0:
        raise CliError(f"--settle: must be ≥ 0 seconds, got {args.settle:g}")
    load = json_arg(args.load, "--load") if args.load is not None else None
    fields = json_arg(args.spec, "--spec") if args.spec is not None else {}
    if not isinstance(fields, dict):
        raise CliError("--spec: give a JSON object of spec fields")
    model, data = initial_state(args.scene, args.key)
    shipped = SCENES.get(args.scene.removeprefix(SHIPPED_ROBOT)) if args.scene.startswith(SHIPPED_ROBOT) else None
    body = args.object or shipped
    if body is None:
        raise CliError("--object: required: the body the scene grasps")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", CreepWarning)
        settled = settle(model, data, body, longest=args.settle) if args.settle > 0 else 0.0
    said = [str(w.message) for w in caught if issubclass(w.category, CreepWarning)]
    for line in said:
        print(f"graspopt: warning: {line}", file=sys.stderr)
    if args.control:
        return _pushes(args, model, data, body, said)
    # an answer to apply stays inside the linear model, unless the user bounds the displacements
    spec, bounds = within_linear_model(spec_from_mujoco(model, data, body, hand=args.hand, load=load, **fields))
    if args.spec_only:
        return _dump(spec.model_dump(mode="json", exclude_none=True))
    result = solve(spec, frame=args.frame)
    result["scene"] = {"file": args.scene, "object": body, "settled_s": settled, "time_s": float(data.time),
                       "warnings": said, "bounds": bounds}  # fmt: skip
    if args.check:
        result["simulation"] = check(model, data, result, body, hand=args.hand, load=load)
    return mujoco_table(spec, result) if args.format == "table" else _dump(result)


def _pushes(args: argparse.Namespace, model: Any, data: Any, body: str, said: list[str]) -> str:
    """``graspopt mujoco --control``: the push protocol, with the controller unless ``--objective none``."""
    from graspopt.mujoco import OBJECTIVES
    from graspopt.mujoco.push import plot, push_all

    from .tables import pushes_table

    if args.push <= 0 or args.duration <= 0 or args.rate <= 0:
        raise CliError("--push, --duration and --rate: must be > 0")
    if args.plot:  # before the runs, not after them
        _extra("matplotlib", "plots", "graspopt mujoco --plot")
    objective: Any = args.objective
    if objective.lstrip().startswith("{"):
        objective = json_arg(objective, "--objective")
    elif objective not in (*OBJECTIVES, "none"):
        raise CliError(f"--objective: {', '.join(OBJECTIVES)}, none or a JSON objective, got {objective!r}")
    control = None if objective == "none" else objective
    pushes = push_all(model, data, body, args.push, args.duration, control, rate=args.rate)
    if args.plot:
        plot(pushes, args.plot, f"{args.scene}: {args.push:g} N pushes, controller {args.objective}")
    out = {"scene": {"file": args.scene, "object": body, "warnings": said}, "objective": control,
           "pushes": [p.as_json() for p in pushes]}  # fmt: skip
    return pushes_table(out) if args.format == "table" else _dump(out)


def cmd_export(args: argparse.Namespace) -> str:
    _extra("qocogen", "export", "graspopt export")
    from graspopt.solver.embedded.export import check, compile_bench, export

    spec = read_spec(args.spec)
    exported = export(spec, args.output, args.name)
    out: dict[str, Any] = {
        "directory": str(exported.directory),
        "name": exported.name,
        "files": sorted(str(p.relative_to(exported.directory)) for p in exported.directory.rglob("*") if p.is_file()),
    }
    if args.check:
        out["check"] = check(spec, exported)
        bench = compile_bench(exported)
        import subprocess

        out["bench"] = json.loads(subprocess.run([str(bench)], capture_output=True, text=True, check=True).stdout)
        if not out["check"]["agree"]:
            print(_dump(out))
            why = out["check"]["failures"] or out["check"]["missed"] or out["check"]["largest_relative_error"]
            raise CliError(f"--check: the export does not agree with solve(): {why}")
    return _dump(out)


def cmd_serve(args: argparse.Namespace) -> str:
    _extra("uvicorn", "service", "graspopt serve")
    from graspopt.service.main import run

    run(host=args.host, port=args.port, workers=args.workers)
    return ""


def _extra(module: str, extra: str, command: str) -> None:
    """Refuse, in one line, a command whose optional dependency is not installed."""
    if find_spec(module) is None:
        raise CliError(f"{command} needs the {extra} extra: pip install 'graspopt[{extra}]'")
