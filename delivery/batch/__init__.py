"""JSON Lines batches: one spec a line in, one result (or error object) a line out, in order.

    graspopt batch IN.jsonl -o OUT.jsonl [--workers N] [--resume] [--task solve|evaluate] [--engine local|ray]

* An error line is ``{"line": n, "status_code": 422, "error": {"message", "errors"}}``
  (``n`` counts from 1; ``status_code`` is what the service would answer).
* Memory stays flat however long the file: lines are read as they are needed
  and at most ``window`` of them are in flight (a semaphore holds the reader).
* Worker processes (``multiprocessing``: forked, :func:`graspopt.batch.local.pool`) solve in parallel; results are
  written in input order as soon as they are in, one whole line per write.
* ``--resume`` counts the complete lines already in OUT (a cut-off last line is
  dropped), skips as many input lines and appends the rest, so an interrupted
  run (Ctrl-C, a killed job) neither redoes nor loses a line.
* A progress bar with rate and ETA (tqdm) is shown when stderr is a terminal.
* ``--task evaluate`` evaluates each spec (:func:`graspopt.solver.quality.evaluate`) instead of solving it.
* ``--engine ray`` runs the same lines as Ray tasks over chunks, on a local Ray instance or an
  existing cluster (:mod:`graspopt.batch.ray_tasks`); output, order, errors and resume are the same.
"""

from .lines import Task
from .runner import Outcome, run

__all__ = ["Outcome", "Task", "run"]
