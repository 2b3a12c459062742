"""`graspopt batch`: JSON Lines in, JSON Lines out, in order, resumable, in parallel."""

from __future__ import annotations

import itertools
import json
import multiprocessing
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

from graspopt.batch import local
from graspopt.batch.lines import CHUNK
from graspopt.bench.grasps import random_grasp
from graspopt.solver.model.examples import example

from .cli import graspopt


def _untimed(line: str) -> dict:
    out = json.loads(line)
    if "solver" in out:
        out["solver"].pop("solve_time_s")
        out["solver"].pop("total_time_s")
    return out


GOOD = [example(n) for n in ("paper-4.1", "paper-4.2", "paper-4.4", "allegro-fingertip")]


def _mixed(path: Path) -> list[str]:
    lines = [json.dumps(s) for s in GOOD]
    lines.insert(1, "{not json")
    lines.insert(3, "")
    lines.insert(4, json.dumps(example("bad-normal")))
    lines.append(json.dumps({"contacts": [GOOD[0]["contacts"][0]] * 300}))  # over the cap: 413
    path.write_text("\n".join(lines) + "\n")
    return lines


def test_one_line_out_per_line_in_with_the_clis_answers_and_numbered_errors(tmp_path):
    source, out = tmp_path / "in.jsonl", tmp_path / "out.jsonl"
    lines = _mixed(source)
    r = graspopt("batch", str(source), "-o", str(out))
    assert r.returncode == 0, r.stderr
    got = out.read_text().splitlines()
    assert len(got) == len(lines)
    for n, (line, result) in enumerate(zip(lines, got, strict=True), 1):
        entry = json.loads(result)
        if "status_code" in entry:
            assert entry["line"] == n
            continue
        cli = graspopt("solve", "-", stdin=line)
        assert _untimed(result) == _untimed(cli.stdout), n
    errors = {json.loads(x)["line"]: json.loads(x) for x in got if "status_code" in json.loads(x)}
    assert sorted(errors) == [2, 4, 5, 8]
    assert errors[2]["status_code"] == 422 and errors[2]["error"]["errors"][0]["field"] == "spec"
    assert errors[4]["error"]["message"] == "spec: empty line: give one spec per line"
    assert errors[5]["error"]["message"] == "contacts[2].normal: must be a non-zero vector"
    assert errors[8]["status_code"] == 413


def test_a_line_of_binary_garbage_is_said_to_be_no_text(tmp_path):
    source, out = tmp_path / "in.jsonl", tmp_path / "out.jsonl"
    source.write_bytes(json.dumps(GOOD[0]).encode() + b"\n\xff\xfe\x00\x9c garbage\n")
    assert graspopt("batch", str(source), "-o", str(out)).returncode == 0
    first, second = (json.loads(x) for x in out.read_text().splitlines())
    assert first["status"] == "optimal"
    assert second["line"] == 2 and second["error"]["message"] == "spec: line 2 is not UTF-8 text"


def _close(a, b, path: str = "") -> None:
    """Equal results up to the solver's round-off: numbers to 1e-9 (relative), all else exactly."""
    if isinstance(a, dict):
        assert isinstance(b, dict) and a.keys() == b.keys(), path
        for k in a:
            _close(a[k], b[k], f"{path}.{k}")
    elif isinstance(a, list):
        assert isinstance(b, list) and len(a) == len(b), path
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            _close(x, y, f"{path}[{i}]")
    elif isinstance(a, float) and isinstance(b, float):
        assert abs(a - b) <= 1e-9 * max(1.0, abs(a), abs(b)), (path, a, b)
    else:
        assert a == b, (path, a, b)


def test_a_load_sweep_of_one_grasp_answers_line_by_line_as_the_cli(tmp_path):
    """One geometry through many loads (its validation remembered after the first line), with bad
    per-call fields in between: each line is what a fresh `graspopt solve` of it prints, to the
    solver's round-off (a worker re-solves with the set-up solver updated, the CLI sets one up)."""
    base = example("paper-4.4")
    calls = [
        {"load": {"force": [0.0, 0.0, -9.81]}},
        {"load": {"force": [0.5, 0.0, -12.0]}, "name": "second"},
        {"load": {"force": [0.0, 0.0, "-9.81"]}},  # a string: refused, naming the field
        {"current_forces": [1.0, 2.0]},  # the wrong length for this grasp's l
        {"solver": "nope"},
        {"load": {"force": [0.0, 0.3, -9.0], "moment": [0.0, 0.0, 0.01]}, "solver": "cvxpy"},
    ]
    lines = [json.dumps(base | c) for c in calls]
    source, out = tmp_path / "in.jsonl", tmp_path / "out.jsonl"
    source.write_text("\n".join(lines) + "\n")
    r = graspopt("batch", str(source), "-o", str(out))
    assert r.returncode == 0, r.stderr
    got = out.read_text().splitlines()
    for n, (line, result) in enumerate(zip(lines, got, strict=True), 1):
        cli = graspopt("solve", "-", stdin=line)
        entry = json.loads(result)
        if "status_code" in entry:
            assert cli.returncode != 0 and entry["line"] == n
            assert entry["error"]["message"] in cli.stderr, n
            continue
        _close(_untimed(result), _untimed(cli.stdout), f"line {n}")
    assert [json.loads(x).get("line") for x in got] == [None, None, 3, 4, 5, None]


def test_two_workers_write_what_one_writes(tmp_path):
    source = tmp_path / "in.jsonl"
    _mixed(source)
    one, two = tmp_path / "one.jsonl", tmp_path / "two.jsonl"
    assert graspopt("batch", str(source), "-o", str(one)).returncode == 0
    assert graspopt("batch", str(source), "-o", str(two), "--workers", "2").returncode == 0
    assert [_untimed(x) for x in one.read_text().splitlines()] == [_untimed(x) for x in two.read_text().splitlines()]


def test_workers_fork_from_a_clean_server_while_another_thread_runs():
    """A fork copies no other thread, so a lock one holds would stay held in the child: with a thread
    running, the workers come from the forkserver, and answer what the caller's own process does."""
    items = [(n, json.dumps(s)) for n, s in enumerate(GOOD, 1)]
    alone = [_untimed(x) for x in local.results(iter(items), workers=1)]
    stop = threading.Event()
    other = threading.Thread(target=stop.wait)
    other.start()
    try:
        workers = local.pool(2)
        assert workers._ctx.get_start_method() == "forkserver"  # type: ignore[attr-defined]
        workers.terminate()
        assert [_untimed(x) for x in local.results(iter(items), workers=2)] == alone
    finally:
        stop.set()
        other.join()


def test_a_started_pool_ends_when_closed_before_its_first_line():
    before = set(multiprocessing.active_children())
    results = local.results(iter([(1, json.dumps(GOOD[0]))]), workers=2)
    children = set(multiprocessing.active_children()) - before  # this pool's, not another test's
    assert len(children) == 2
    results.close()  # type: ignore[attr-defined]
    assert not any(c.is_alive() for c in children)


def test_an_interrupted_run_resumes_without_redoing_or_losing_a_line(tmp_path):
    source, out, whole = tmp_path / "in.jsonl", tmp_path / "out.jsonl", tmp_path / "whole.jsonl"
    specs = [random_grasp(8 + k % 8, seed=k) for k in range(400)]
    source.write_text("".join(json.dumps(s) + "\n" for s in specs))
    proc = subprocess.Popen(
        [sys.executable, "-m", "graspopt.cli", "batch", str(source), "-o", str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        # Ctrl-C as a terminal sends it: a test run in the background of a shell inherits SIGINT
        # ignored, and Python then installs no KeyboardInterrupt for it (the run finished, exit 0)
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and (not out.exists() or out.stat().st_size < 20_000):
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "--resume continues from line" in err and "Traceback" not in err
    done = out.read_text().splitlines()
    assert 0 < len(done) < len(specs)
    for line in done:
        json.loads(line)  # every line written is whole
    r = graspopt("batch", str(source), "-o", str(out), "--resume")
    assert r.returncode == 0, r.stderr
    assert graspopt("batch", str(source), "-o", str(whole)).returncode == 0
    assert [_untimed(x) for x in out.read_text().splitlines()] == [_untimed(x) for x in whole.read_text().splitlines()]


def test_a_cut_off_last_line_is_dropped_on_resume(tmp_path):
    source, out = tmp_path / "in.jsonl", tmp_path / "out.jsonl"
    source.write_text("".join(json.dumps(s) + "\n" for s in GOOD))
    assert graspopt("batch", str(source), "-o", str(out)).returncode == 0
    whole = out.read_text().splitlines()
    out.write_text(whole[0] + "\n" + whole[1][:40])  # killed in the middle of the second line
    assert graspopt("batch", str(source), "-o", str(out), "--resume").returncode == 0
    assert [_untimed(x) for x in out.read_text().splitlines()] == [_untimed(x) for x in whole]


def test_memory_stays_flat_the_reader_never_runs_ahead_of_the_window():
    read = itertools.count()

    def endless():
        for n in itertools.count(1):
            next(read)
            yield n, json.dumps(example("paper-4.1"))

    results = local.results(endless(), workers=2)
    first = [next(results) for _ in range(20)]
    results.close()
    assert len(first) == 20
    assert next(read) <= 20 + 2 * local.WINDOW_PER_WORKER + 2 * CHUNK  # the window, and a chunk or two


def test_file_mistakes_are_one_line(tmp_path):
    r = graspopt("batch", str(tmp_path / "none.jsonl"), "-o", str(tmp_path / "o.jsonl"))
    assert (r.returncode, r.stderr.strip()) == (2, f"graspopt: error: {tmp_path / 'none.jsonl'}: No such file")


def test_the_ray_engine_writes_what_the_local_engine_writes(tmp_path):
    """On a real local Ray instance (two CPUs): the same lines, order and error lines, and resume."""
    source = tmp_path / "in.jsonl"
    _mixed(source)
    local, on_ray = tmp_path / "local.jsonl", tmp_path / "ray.jsonl"
    assert graspopt("batch", str(source), "-o", str(local)).returncode == 0
    r = graspopt("batch", str(source), "-o", str(on_ray), "--engine", "ray", "--workers", "2")
    assert r.returncode == 0, r.stderr
    want = [_untimed(x) for x in local.read_text().splitlines()]
    assert [_untimed(x) for x in on_ray.read_text().splitlines()] == want
    # resume on Ray: keep the first three lines, compute the rest
    on_ray.write_text("\n".join(on_ray.read_text().splitlines()[:3]) + "\n")
    r = graspopt("batch", str(source), "-o", str(on_ray), "--engine", "ray", "--resume")
    assert r.returncode == 0 and "after 3 done before" in r.stdout, r.stderr
    assert [_untimed(x) for x in on_ray.read_text().splitlines()] == want


def test_batches_evaluate_too(tmp_path):
    from graspopt.solver.quality import evaluate

    source, out = tmp_path / "in.jsonl", tmp_path / "out.jsonl"
    source.write_text(json.dumps(example("paper-4.4")) + "\n{bad\n")
    r = graspopt("batch", str(source), "-o", str(out), "--task", "evaluate", "--directions", "sample:3:1")
    assert r.returncode == 0, r.stderr
    first, second = (json.loads(x) for x in out.read_text().splitlines())
    want = evaluate(example("paper-4.4"), directions={"sample": 3, "seed": 1})
    assert [d["capacity"] for d in first["directions"]] == [d["capacity"] for d in want["directions"]]
    assert second["line"] == 2 and second["status_code"] == 422


def test_the_ray_engine_joins_an_existing_cluster_and_refuses_one_that_is_not_there(tmp_path):
    import socket

    ray_cli = str(Path(sys.executable).parent / "ray")
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    r = graspopt("batch", str(tmp_path / "in.jsonl"), "-o", str(tmp_path / "o.jsonl"))  # no file yet: one line
    assert r.returncode == 2
    source = tmp_path / "in.jsonl"
    source.write_text(json.dumps(example("paper-4.4")) + "\n")
    r = graspopt(
        "batch", str(source), "-o", str(tmp_path / "o.jsonl"), "--engine", "ray", "--address", f"127.0.0.1:{port}"
    )
    assert (r.returncode, r.stderr.strip()) == (
        2,
        f"graspopt: error: --address 127.0.0.1:{port}: no Ray cluster answers there (Connection refused)",
    )
    start = [ray_cli, "start", "--head", "--num-cpus", "2", "--port", str(port), "--include-dashboard", "false"]
    subprocess.run([*start, "--disable-usage-stats"], check=True, capture_output=True, timeout=120)
    try:
        out = tmp_path / "o.jsonl"
        r = graspopt("batch", str(source), "-o", str(out), "--engine", "ray", "--address", f"127.0.0.1:{port}")
        assert r.returncode == 0, r.stderr
        assert json.loads(out.read_text())["status"] == "optimal"
    finally:
        subprocess.run([ray_cli, "stop", "--force"], capture_output=True, timeout=120)


def test_the_batch_benchmark_runs_both_engines_and_checks_they_agree():
    """graspopt bench's batch line: 1 and 2 workers on the same distinct grasps, outputs compared."""
    from graspopt.bench import batch as batch_bench

    rates = batch_bench.run(lines=100, contacts=3)
    assert set(rates) == {"1", "2"} and all(r.rate > 0 and r.startup >= 0 for r in rates.values())
    said = batch_bench.summary(rates, 100, 3)
    assert said.startswith("batch of 100 random 3-contact grasps, steady rates: 1 worker ") and "outputs agree" in said
