"""Running sweep points: the task a worker executes, on local processes or a Dask cluster.

:func:`execute` runs one point -- builds its scene, calls the point function, analyses the run
file with :func:`analysis.pipeline.summarize` -- and returns an *outcome* dict; it never raises
for a failing point, it reports ``status = "failed"`` and the error instead.  Two backends feed
tasks to it and yield ``("start", point)`` and ``("done", outcome)`` events (and
``("pending", point)`` for a start taken back, ``("queued", point)`` for a task handed to Dask,
``("threads", n)`` for the size of a cluster):

- :func:`local_events`: a :class:`concurrent.futures.ProcessPoolExecutor` of ``workers``
  processes (forkserver), never more tasks in flight than workers.  A worker that dies (a
  crash, ``os._exit``, the OOM killer) breaks the pool: the points that were running become
  *suspects* and are rerun one at a time on a fresh pool, so a point that kills its worker
  alone is identified; after ``max_deaths`` such deaths it is recorded as failed.  Workers
  write run files straight into the output directory (``ID.h5.part``, renamed when done), so a
  DEM point interrupted by a death continues from its last checkpoint.  Each worker watches
  the coordinator and exits the moment it is gone (:func:`watch_coordinator`), so a killed
  coordinator leaves no worker, fork server or resource tracker behind.
- :func:`dask_events`: a :class:`distributed.Client` connected to ``address``.  The scheduler
  reruns the task of a worker that died, up to its ``distributed.scheduler.allowed-failures``
  (default 3; then :class:`distributed.KilledWorker`, recorded as failed).  Workers may be on
  other machines, so each writes its run file to a private temporary directory and returns the
  bytes; the coordinator stores them (temporary name, then rename).
"""

from __future__ import annotations

import multiprocessing
import os
import select
import socket
import tempfile
import threading
import time
import traceback
import uuid
import warnings
from collections import Counter, deque
from collections.abc import Iterable, Iterator
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from analysis.errors import InputError

from .events import EventKind
from .layout import Status

#: Deaths of a worker while it ran a point alone before the point is recorded as failed.
MAX_DEATHS = 2

#: Thread-count variables set to 1 in local workers (unless already set).
SINGLE_THREAD = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")

#: Exit status of a worker that found its coordinator gone.
ORPHAN_EXIT = 75
#: Polling interval of the coordinator watch where pidfd_open is missing (not Linux) [s].
WATCH_POLL_S = 1.0

Event = tuple[EventKind, Any]


@dataclass(frozen=True)
class Task:
    """What a worker needs to run one point (plain strings, cheap to pickle).

    Attributes
    ----------
    point : str
        Point id.
    base : str
        Base scene file.
    overrides : tuple of str
        The point's ``section.key=value`` overrides.
    function : str
        Point function, ``"module:function"`` (:func:`experiments.sweeps.points.resolve_point`).
    transient : float
        Start-up displacement left out of the analysis [m].
    out : str or None
        Run file to write (shared file system), or ``None`` to write into a private
        temporary directory and return the file's bytes (cluster workers).
    """

    point: str
    base: str
    overrides: tuple[str, ...]
    function: str
    transient: float
    out: str | None


def execute(task: Task) -> dict[str, Any]:
    """Run one point and analyse it; return its outcome (never raises for a failing point).

    Returns
    -------
    dict
        ``point``, ``status`` (``"ok"`` / ``"failed"``), ``error`` (one line), ``traceback``,
        ``summary`` (``RunSummary.to_dict()``), ``metadata`` (the run's diagnostics),
        ``warnings`` (messages raised during the run), ``wall_time_s`` [s], ``host``, ``pid``
        and ``data`` (the run file's bytes when ``task.out`` is ``None``).
    """
    started = time.perf_counter()
    outcome: dict[str, Any] = {
        "point": task.point,
        "host": socket.gethostname(),
        "pid": os.getpid(),
        "data": None,
        "error": "",
    }
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            outcome.update(_run(task), status=Status.OK)
        except Exception as exc:  # any failure of the point is recorded, not raised
            outcome.update(
                status=Status.FAILED, error=one_line(exc), traceback=traceback.format_exc()
            )
            if task.out is not None:
                _discard(task.out)
    outcome["warnings"] = list(dict.fromkeys(one_line(w.message) for w in caught))
    outcome["wall_time_s"] = time.perf_counter() - started
    return outcome


def _discard(out: Path) -> None:
    from analysis.atomic import BusyError
    from dem_cell.writers import discard_unfinished

    try:
        discard_unfinished(out)
    except BusyError:  # another process is running this point: its files are not ours
        pass


def one_line(exc: BaseException | Warning | str) -> str:
    """``TypeName: message`` of an exception (the message alone for InputError), one line."""
    if isinstance(exc, InputError | Warning | str):
        text = str(exc)
    else:
        text = f"{type(exc).__name__}: {exc}"
    return " ".join(text.split())


def failed_outcome(task: Task, error: str, **extra: Any) -> dict[str, Any]:
    """Outcome of a point that could not be run at all (its worker died, the task was lost)."""
    return {
        "point": task.point,
        "status": Status.FAILED,
        "error": error,
        "data": None,
        "warnings": [],
        "wall_time_s": None,
        **extra,
    }


def _run(task: Task) -> dict[str, Any]:
    from analysis.io import read_series
    from analysis.pipeline import summarize
    from analysis.series import drop_transient
    from dem_cell.scene import load_scene

    from .points import resolve_point

    scene = load_scene(task.base, list(task.overrides))
    with _target(task) as out:
        if not out.exists():  # a run file kept from an earlier attempt is only re-analysed
            resolve_point(task.function)(scene, out)
        series = drop_transient(read_series(out), task.transient)
        summary = summarize(series, label=task.point).to_dict()
        result = {"summary": summary, "metadata": _metadata(out)}
        if task.out is None:
            result["data"] = out.read_bytes()
    return result


class _target:
    """Context manager giving the run file path: the task's, or one in a private temp dir."""

    def __init__(self, task: Task):
        self.task, self.tmp = task, None

    def __enter__(self) -> Path:
        if self.task.out is not None:
            return Path(self.task.out)
        self.tmp = tempfile.TemporaryDirectory(prefix="dragcell-point-")
        return Path(self.tmp.name) / f"{self.task.point}.h5"

    def __exit__(self, *exc) -> None:
        if self.tmp is not None:
            self.tmp.cleanup()


def _metadata(path: Path) -> dict[str, Any]:
    import json

    import h5py

    with h5py.File(path, "r") as h5:
        text = h5.attrs.get("run_metadata")
    return json.loads(text) if text else {}


def local_events(
    tasks: Iterable[Task], workers: int, *, max_deaths: int = MAX_DEATHS
) -> Iterator[Event]:
    """Run ``tasks`` on ``workers`` local processes; yield start and done events.

    A point that was running when a worker died is rerun alone on a fresh pool; each death
    while it ran alone counts, and at ``max_deaths`` it is reported as failed (module
    docstring).  The outcome's ``attempts`` counts the runs started for the point.
    """
    pending, suspects = deque(tasks), deque()
    deaths, attempts = Counter(), Counter()
    isolated: set[str] = set()  # suspects now running alone
    pool = _pool(workers)
    running: dict[Any, Task] = {}
    try:
        while pending or suspects or running:
            batch = _to_submit(pending, suspects, running, isolated, workers)
            for k, task in enumerate(batch):
                # the summary says running before the worker starts
                yield EventKind.START, task.point
                try:
                    running[pool.submit(execute, task)] = task
                except BrokenProcessPool:  # a worker died since the last wait: not these tasks
                    for back in reversed(batch[k:]):
                        (suspects if back.point in isolated else pending).appendleft(back)
                        isolated.discard(back.point)
                    yield EventKind.PENDING, task.point
                    if not running:
                        _terminate(pool)
                        pool = _pool(workers)
                    break
                attempts[task.point] += 1
            if not running:
                continue
            done, _ = wait(running, return_when=FIRST_COMPLETED)
            broken = []
            for fut in done:
                task = running.pop(fut)
                isolated.discard(task.point)
                if isinstance(fut.exception(), BrokenProcessPool):
                    broken.append(task)
                else:
                    yield EventKind.DONE, {**_result(fut, task), "attempts": attempts[task.point]}
            if not broken:
                continue
            _terminate(pool)
            for fut, task in list(running.items()):  # the rest of the pool went down too
                running.pop(fut)
                isolated.discard(task.point)
                if fut.done() and not fut.cancelled() and fut.exception() is None:
                    yield EventKind.DONE, {**fut.result(), "attempts": attempts[task.point]}
                else:
                    broken.append(task)
            pool = _pool(workers)
            yield from _after_break(broken, suspects, deaths, attempts, max_deaths)
    finally:
        _terminate(pool)


def _to_submit(
    pending: deque, suspects: deque, running: dict, isolated: set[str], workers: int
) -> list[Task]:
    """Suspects go one at a time on an otherwise idle pool; the rest fill every worker."""
    if isolated:
        return []
    if suspects:
        if running:
            return []
        task = suspects.popleft()
        isolated.add(task.point)
        return [task]
    return [pending.popleft() for _ in range(min(workers - len(running), len(pending)))]


def _after_break(
    broken: list[Task], suspects: deque, deaths: Counter, attempts: Counter, max_deaths: int
) -> Iterator[Event]:
    alone = len(broken) == 1
    for task in broken:
        if alone:
            deaths[task.point] += 1
        if deaths[task.point] >= max_deaths:
            yield (
                EventKind.DONE,
                failed_outcome(
                    task,
                    f"the worker process died {deaths[task.point]} times while running this "
                    "point alone (crash, os._exit or out of memory)",
                    attempts=attempts[task.point],
                ),
            )
        else:
            suspects.append(task)


def _result(fut, task: Task) -> dict[str, Any]:
    exc = fut.exception()
    if exc is None:
        return fut.result()
    return failed_outcome(task, f"the task could not be run: {one_line(exc)}")


def _pool(workers: int) -> ProcessPoolExecutor:
    """Start a pool of forkserver processes with single-threaded BLAS (as Dask's nanny does).

    Multithreaded OpenBLAS makes the small L-BFGS-B problems of the packing preparation tens
    of times slower, and ``workers`` processes each with a thread per core oversubscribe the
    machine.  The variables are set (unless the user set them) only while the fork server
    starts: it and every worker forked from it keep them, the caller's environment does not.
    """
    from multiprocessing import forkserver

    ctx = multiprocessing.get_context("forkserver")
    ctx.set_forkserver_preload(
        ["experiments.sweeps.workers", "experiments.sweeps.points", "analysis.pipeline"]
    )
    saved = dict(os.environ)
    try:
        for name in SINGLE_THREAD:
            os.environ.setdefault(name, "1")
        forkserver.ensure_running()
    finally:
        os.environ.clear()
        os.environ.update(saved)
    return ProcessPoolExecutor(
        workers, mp_context=ctx, initializer=watch_coordinator, initargs=(os.getpid(),)
    )


def watch_coordinator(pid: int) -> None:
    """Worker initializer: end this process as soon as process ``pid`` (the coordinator) ends.

    A worker is a child of the fork server, not of the coordinator, so ``PR_SET_PDEATHSIG``
    would not fire, and every worker holds the task queue open, so none would ever see it
    close: after a SIGKILL of the coordinator they ran on and then waited forever, keeping the
    fork server and the resource tracker alive too.  A daemon thread waits on a pidfd of the
    coordinator (Linux >= 5.3; elsewhere it polls) and calls ``os._exit``; a DEM point keeps
    its last checkpoint, as after any kill.
    """
    threading.Thread(
        target=_exit_when_gone, args=(pid,), name="dragcell-coordinator-watch", daemon=True
    ).start()


def _exit_when_gone(pid: int) -> None:
    try:
        fd = os.pidfd_open(pid)
    except (AttributeError, OSError):  # no pidfd here, or the coordinator has already gone
        while _alive(pid):
            time.sleep(WATCH_POLL_S)
    else:
        select.select([fd], [], [])  # readable once the process has exited
    os._exit(ORPHAN_EXIT)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except OSError:  # gone, or the number now belongs to another user's process
        return False
    return True


def _terminate(pool: ProcessPoolExecutor) -> None:
    """Shut the pool down now, ending the worker processes this pool started."""
    procs = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for proc in procs:
        if proc.is_alive():
            proc.terminate()
    for proc in procs:
        proc.join(timeout=5)


def dask_events(tasks: Iterable[Task], address: str, *, timeout: float = 30.0) -> Iterator[Event]:
    """Run ``tasks`` on the Dask cluster at ``address``; yield start and done events.

    Raises
    ------
    InputError
        The scheduler cannot be reached, or no worker joins within ``timeout`` seconds.
    """
    try:
        from distributed import Client, as_completed
    except ImportError:
        raise InputError(
            "--scheduler needs dask.distributed: pip install 'dragcell[sweep]'"
        ) from None
    tasks = list(tasks)
    try:
        client = Client(address, timeout=timeout, set_as_default=False)
    except (OSError, TimeoutError, ValueError) as exc:
        raise InputError(f"--scheduler {address}: cannot connect ({one_line(exc)})") from None
    with client:
        try:
            client.wait_for_workers(1, timeout=timeout)
        except (TimeoutError, OSError) as exc:
            raise InputError(
                f"--scheduler {address}: no worker joined within {timeout:g} s "
                f"({one_line(exc)}); start some with 'dask worker {address}'"
            ) from None
        yield EventKind.THREADS, sum(client.nthreads().values())
        token = uuid.uuid4().hex[:8]
        futures = {
            client.submit(execute, t, key=f"dragcell-{t.point}-{token}", pure=False): t
            for t in tasks
        }
        try:
            for task in tasks:
                yield EventKind.QUEUED, task.point
            for fut in as_completed(futures, loop=client.loop):
                task = futures[fut]
                try:
                    outcome = fut.result()
                except Exception as exc:  # KilledWorker, lost data, unpicklable result
                    outcome = failed_outcome(
                        task, f"the cluster could not run the point: {one_line(exc)}"
                    )
                fut.release()
                yield EventKind.DONE, outcome
        finally:
            client.cancel(list(futures))
