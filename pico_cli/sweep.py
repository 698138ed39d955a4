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

What comes back: each task's result, and with it, as bytes, every file the
run wrote (:class:`RunFiles`: its report.json, run.png, a hospital's map).
A worker writes a run into a scratch folder of its own and removes it; the
files land under the sweep's ``--out`` on the machine that ran ``pico
bench``, so a cluster's disks never hold what the user asked for. The output
folders are checked (:func:`check_outputs`) before any work is submitted.

The progress bar is tqdm's, on stderr, and only on a terminal: on a pipe or
a log it stays quiet.
"""
from __future__ import annotations

import json
import logging
import os
import shutil
import sys
import tempfile
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path, PurePosixPath
from typing import Any, Callable, Iterable, Iterator, Sequence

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
    # the scheduler's HTTP server on a free local port: None still takes :8787, and with another cluster on
    # it a sweep's stderr opened with a 'Port 8787 is already in use' warning
    cluster = LocalCluster(n_workers=jobs or os.cpu_count() or 1, threads_per_worker=1, processes=True,
                           dashboard_address="127.0.0.1:0", memory_limit=config.worker_memory_limit,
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


#: report.json fields holding the path of one of the run's files (they follow the files when these move)
PATH_FIELDS = ("picture", "video", "log")

#: the result key under which a task sends its :class:`RunFiles` back
FILES_KEY = "_files"


def _relative(text: str) -> PurePosixPath:
    """``text`` as a relative POSIX path that stays inside the folder it is taken from (else ValueError, a bug)."""
    path = PurePosixPath(text)
    if path.is_absolute() or ".." in path.parts or not path.parts:
        raise ValueError(f"not a path inside a run folder: {text!r}")
    return path


def rebase_paths(report: dict, old: str | Path, new: Path) -> dict:
    """``report`` with each :data:`PATH_FIELDS` path that lies under ``old`` moved under ``new`` (in place)."""
    for key in PATH_FIELDS:
        value = report.get(key)
        if not isinstance(value, str):
            continue
        try:
            report[key] = str(new / Path(value).relative_to(old))
        except ValueError:        # not one of the moved files: left as it was
            pass
    return report


def copy_run_folder(src: Path, dest: Path, names: Iterable[str] | None = None) -> Path:
    """Copy a run's folder (or only the files ``names`` in it), its report.json's paths rebased onto ``dest``."""
    dest.mkdir(parents=True, exist_ok=True)
    for path in sorted(src.rglob("*")) if names is None else [src / n for n in names]:
        if not path.is_file():
            continue
        target = dest / path.relative_to(src)
        target.parent.mkdir(parents=True, exist_ok=True)
        if path.name == "report.json":
            report = rebase_paths(json.loads(path.read_text()), src, dest)
            target.write_text(json.dumps(report, indent=2, allow_nan=False) + "\n")
        else:
            shutil.copyfile(path, target)
    return dest


@dataclass(frozen=True)
class RunFiles:
    """The files one run wrote on a worker, as bytes, on their way back to the machine running the sweep."""

    folder: str                  # where they belong, relative to the sweep's output folder (POSIX)
    written_in: str              # the worker's scratch folder they were written in
    files: dict[str, bytes]      # path relative to ``written_in`` (POSIX) -> contents

    @classmethod
    def gather(cls, folder: str, written_in: Path) -> "RunFiles":
        """Every file under ``written_in`` (read on the worker), to land under ``folder``."""
        _relative(folder)
        files = {p.relative_to(written_in).as_posix(): p.read_bytes()
                 for p in sorted(written_in.rglob("*")) if p.is_file()}
        return cls(folder, str(written_in), files)

    def land(self, root: Path) -> Path:
        """Write the files under ``root / folder`` (report.json's paths rebased there); that folder."""
        dest = root / _relative(self.folder)
        for name, data in self.files.items():
            target = dest / _relative(name)
            target.parent.mkdir(parents=True, exist_ok=True)
            if target.name == "report.json":
                report = rebase_paths(json.loads(data), self.written_in, dest)
                data = (json.dumps(report, indent=2, allow_nan=False) + "\n").encode()
            target.write_bytes(data)
        return dest


@contextmanager
def scratch_folder() -> Iterator[Path]:
    """A fresh folder in this machine's temporary directory (a worker's, for a run's files), removed after."""
    root = Path(tempfile.mkdtemp(prefix="pico-sweep-"))
    try:
        yield root
    finally:
        shutil.rmtree(root, ignore_errors=True)


@contextmanager
def landing(out: Path | None, report: Path | None) -> Iterator[Path | None]:
    """Where the runs' files land on this machine: ``out``; with only ``report`` wanting some of them, a
    scratch folder removed once the report has copied what it shows; None when neither is given."""
    if out is not None:
        yield out
    elif report is not None:
        with scratch_folder() as scratch:
            yield scratch
    else:
        yield None


def check_outputs(out: Path | None, report: Path | None, run_folders: Iterable[str | None] = ()) -> None:
    """Refuse, before any work is submitted, a ``--out`` or ``--report`` that cannot take the sweep's files.

    Each must be a folder or not exist yet, with a writable folder as its
    nearest existing parent; no run's folder under ``out`` may be a file,
    and ``index.html``, ``summary.json`` in them may not be folders.
    """
    from pico_cli.run import check_out_dir

    if out is not None:
        check_out_dir(out, ["summary.json"])
        for folder in run_folders:
            if folder is not None and (out / folder).exists() and not (out / folder).is_dir():
                raise UserError(f"--out: {out / folder} exists and is not a folder: a run's files go there")
    if report is not None:
        try:
            check_out_dir(report, ["index.html", "summary.json"])
        except UserError as exc:
            raise UserError(str(exc).replace("--out", "--report", 1)) from None


def run_sweep(fn: Callable[[Any, Any], dict], shared: Any, items: Sequence[Any], jobs: int = 0,
              scheduler: str | None = None, config: SweepConfig = SweepConfig(),
              land_in: Path | None = None) -> Iterator[dict]:
    """``fn(item, shared)`` for every item on Dask; yields the results as they finish (not in order).

    ``shared`` goes to each worker once; ``items`` one per task. A task that
    raises ends the sweep with its exception (a bug, with its traceback).
    A result's :class:`RunFiles` (under :data:`FILES_KEY`) land under
    ``land_in`` on this machine (dropped if it is None); the result then
    names their folder in ``folder`` (relative to ``land_in``).
    """
    client = _client(jobs, scheduler, config)
    cluster = None if scheduler is not None else client.cluster
    try:
        from distributed import as_completed

        shared_future = client.scatter(shared, broadcast=True)
        futures = [client.submit(fn, item, shared_future, pure=False) for item in items]
        with progress_bar(len(futures)) as bar:
            for fut in as_completed(futures):
                yield land_result(_result(fut, scheduler), land_in)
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


def land_result(result: dict, land_in: Path | None) -> dict:
    """``result`` once its files (if any) are written under ``land_in``, its own path fields rebased there."""
    files = result.pop(FILES_KEY, None)
    if files is not None:
        result["folder"] = files.folder
        if land_in is not None:
            dest = files.land(land_in)
            rebase_paths(result, files.written_in, dest)
    return result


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
