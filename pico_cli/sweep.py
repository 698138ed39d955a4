"""Sweeps on Dask: many independent runs, a local cluster or an existing one, a tqdm progress bar.

Every benchmark sweep goes through :func:`run_sweep`, the one code path:

- ``jobs = N``: a :class:`distributed.LocalCluster` of N worker processes
  with one thread each (the simulator and the controller are pure Python
  and numpy on small arrays, so threads would only share one GIL);
- ``scheduler = ADDRESS``: a :class:`distributed.Client` on a cluster that
  is already running; its workers must have pico-bt installed (the work
  function is shipped by reference, as ``module.function``).

What is shipped: the shared argument (the validated :class:`Configs`, a few
dataclasses) once to every worker with ``Client.scatter(broadcast=True)``,
then one small job per task (a strategy name and a world's seed); the world
is generated on the worker from its seed. Each task is one whole run (a
second or so); each result is a report dict of a few kB (with its tick times).

The progress bar is tqdm's, on stderr, and only on a terminal: on a pipe or
a log it stays quiet.
"""
from __future__ import annotations

import logging
import os
import sys
from dataclasses import dataclass
from typing import Any, Callable, Iterator, Sequence

import numpy as np

from pico_bt.common.errors import UserError


@dataclass(frozen=True)
class SweepConfig:
    """How a sweep reaches its cluster."""

    connect_timeout_s: float = 10.0     # [s] how long to wait for an existing scheduler to answer
    worker_wait_s: float = 60.0         # [s] how long to wait for it to have at least one worker
    worker_memory_limit: str = "auto"   # per local worker: "auto" splits the machine's memory evenly


def progress_bar(total: int, unit: str = "run", stream=None):
    """A tqdm bar over ``total`` items on ``stream`` (default stderr), disabled when it is not a terminal."""
    from tqdm import tqdm

    stream = stream if stream is not None else sys.stderr
    return tqdm(total=total, unit=unit, file=stream, disable=not stream.isatty())


def _client(jobs: int, scheduler: str | None, config: SweepConfig):
    """A Dask client on a fresh local cluster of ``jobs`` processes, or on the cluster at ``scheduler``."""
    from distributed import Client, LocalCluster

    if scheduler is not None:
        try:
            client = Client(scheduler, timeout=config.connect_timeout_s)
        except (OSError, TimeoutError, ValueError) as exc:
            raise UserError(f"--scheduler: cannot reach a Dask scheduler at {scheduler!r}: {exc}") from None
        try:
            client.wait_for_workers(1, timeout=config.worker_wait_s)
        except TimeoutError:
            client.close()
            raise UserError(f"--scheduler: the scheduler at {scheduler!r} has had no worker for "
                            f"{config.worker_wait_s:g} s (start some with: dask worker {scheduler} --nthreads 1)") from None
        return client
    cluster = LocalCluster(n_workers=jobs or os.cpu_count() or 1, threads_per_worker=1, processes=True,
                           dashboard_address=None, memory_limit=config.worker_memory_limit,
                           silence_logs=logging.ERROR)
    client = Client(cluster)
    client.run(_quiet_last_heartbeat)
    return client


LAST_HEARTBEAT = "Failed to communicate with scheduler during heartbeat"


class _LastHeartbeat(logging.Filter):
    """Drops a local worker's ERROR that its heartbeat found the scheduler gone, with its traceback.

    On a local cluster that closes, a worker's last heartbeat can race the
    scheduler's closing (dask/distributed#7192): a page of traceback after a
    sweep that went well. A scheduler lost mid-sweep still ends the sweep,
    through the tasks' futures.
    """

    def filter(self, record: logging.LogRecord) -> bool:
        return not record.getMessage().startswith(LAST_HEARTBEAT)


def _quiet_last_heartbeat() -> None:
    """Run on each local worker: install :class:`_LastHeartbeat` on its ``distributed.worker`` log."""
    log = logging.getLogger("distributed.worker")
    if not any(isinstance(f, _LastHeartbeat) for f in log.filters):
        log.addFilter(_LastHeartbeat())


def run_sweep(fn: Callable[[Any, Any], dict], shared: Any, items: Sequence[Any], jobs: int = 0,
              scheduler: str | None = None, config: SweepConfig = SweepConfig()) -> Iterator[dict]:
    """``fn(item, shared)`` for every item on Dask; yields the results as they finish (not in order).

    ``shared`` goes to each worker once; ``items`` one per task. A task that
    raises ends the sweep with its exception (a bug, with its traceback).
    """
    client = _client(jobs, scheduler, config)
    cluster = None if scheduler is not None else client.cluster
    try:
        from distributed import as_completed

        shared_future = client.scatter(shared, broadcast=True)
        futures = [client.submit(fn, item, shared_future, pure=False) for item in items]
        with progress_bar(len(futures)) as bar:
            for fut in as_completed(futures):
                yield _result(fut, scheduler)
                bar.update(1)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def _result(fut, scheduler: str | None) -> dict:
    """The task's result; a cluster that cannot even load the task (another pico-bt, or none, installed on
    its scheduler or workers) is the user's to fix, told in one line."""
    try:
        return fut.result()
    except (RuntimeError, ModuleNotFoundError, AttributeError) as exc:
        text = str(exc)
        if scheduler is not None and (isinstance(exc, ModuleNotFoundError) or "deserializ" in text
                                      or "Can't get attribute" in text):
            raise UserError(f"--scheduler {scheduler}: the cluster cannot load this pico-bt's work "
                            f"({type(exc).__name__}: {text.splitlines()[0].split('. ')[0]}); install the same pico-bt "
                            "on its scheduler and workers") from None
        raise


def workers_of(jobs: int, scheduler: str | None) -> int | str:
    """What to record as the sweep's workers: the local count, or the scheduler's address."""
    return scheduler if scheduler is not None else (jobs or os.cpu_count() or 1)


def pooled_ticks(records: list[dict]) -> dict[str, float | None]:
    """Tick percentiles [ms] pooled over the runs of a sweep, wall clock and thread CPU time.

    Takes (and removes) each record's raw ``_tick_ms`` and ``_tick_cpu_ms``
    (:func:`pico_cli.run.run_task` with ``keep_ticks``). On a machine running
    as many workers as it has cores the wall time also counts the other
    workers' turns; the CPU time is the controller's own work.
    """
    out: dict[str, float | None] = {}
    for key, name in (("_tick_ms", "tick"), ("_tick_cpu_ms", "tick_cpu")):
        parts = [np.asarray(r.pop(key, []), float) for r in records]
        t = np.concatenate(parts) if parts else np.zeros(0)
        for q in (50, 99):
            out[f"{name}_p{q}_ms"] = round(float(np.percentile(t, q)), 2) if len(t) else None
    return out
