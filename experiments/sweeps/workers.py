"""Running sweep points: the task a worker executes, on a Dask cluster, local or remote.

:func:`execute` runs one point -- calls the point function on its scene, analyses the run
file with :func:`analysis.pipeline.summarize` -- and returns an *outcome* dict; it never raises
for a failing point, it reports ``status = "failed"`` and the error instead.  Both backends
hand the tasks to a :class:`distributed.Client` and share :func:`client_events`, which yields
``("start", point)`` and ``("done", outcome)`` events (``("queued", point)`` for a task handed
to a cluster all at once, ``("threads", n)`` for the size of a remote cluster):

- :func:`local_events`: a :class:`distributed.LocalCluster` of ``workers`` nanny-managed
  processes of one thread each, started for the call and closed after it; never more tasks in
  flight than workers, so a point is ``running`` exactly while a worker holds it.  The
  scheduler reruns the task of a worker that died on a fresh worker, as on a cluster (below).
  Workers write run files straight into the output directory
  (``ID.h5.part``, renamed when done), so a DEM point interrupted by a death continues from its
  last checkpoint.  A worker process exits the moment its parent, the coordinator, is gone
  (Dask watches the parent through a pipe), so a killed coordinator leaves no worker behind.
- :func:`dask_events`: a :class:`distributed.Client` connected to ``address`` (:func:`connect`).
  The scheduler
  reruns the task of a worker that died, up to its ``distributed.scheduler.allowed-failures``
  (default 3; then :class:`distributed.KilledWorker`, recorded as failed).  Workers may be on
  other machines, so each writes its run file to a private temporary directory and returns the
  bytes; the coordinator stores them (temporary name, then rename).
"""

from __future__ import annotations

import logging
import os
import socket
import tempfile
import time
import traceback
import uuid
import warnings
from collections import deque
from collections.abc import Iterable, Iterator
from contextlib import ExitStack
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from analysis.errors import InputError
from dem_cell.sections import Scene

from .events import EventKind
from .layout import Status

#: Transitions the local scheduler remembers (Dask's default is 1000); the ``attempts`` of a
#: point are counted from them.
TRANSITION_LOG = 100_000

Event = tuple[EventKind, Any]


@dataclass(frozen=True)
class Task:
    """What a worker needs to run one point; it pickles (frozen dataclasses, strings, numbers).

    Attributes
    ----------
    point : str
        Point id.
    scene : Scene
        The point's scene, validated when the sweep was loaded
        (:attr:`experiments.sweeps.grid.Point.scene`); the worker runs it as it is.
    function : str
        Point function, ``"module:function"`` (:func:`experiments.sweeps.points.resolve_point`).
    transient : float or None
        Start-up drive left out of the analysis [m]; ``None``: the default rule
        (:func:`analysis.series.startup_cut`).
    out : str or None
        Run file to write (shared file system), or ``None`` to write into a private
        temporary directory and return the file's bytes (cluster workers).
    notes : tuple of Warning
        Warnings loading the scene raised (:attr:`experiments.sweeps.grid.Point.notes`),
        raised again by the worker so they reach the point's outcome.
    """

    point: str
    scene: Scene
    function: str
    transient: float | None
    out: str | None
    notes: tuple[Warning, ...] = ()


def execute(task: Task) -> dict[str, Any]:
    """Run one point and analyse it; return its outcome (never raises for a failing point).

    Returns
    -------
    dict
        ``point``, ``status`` (``"ok"`` / ``"failed"``), ``error`` (one line), ``traceback``,
        ``summary`` (``RunSummary.to_dict()``), ``metadata`` (the run's diagnostics),
        ``warnings`` (messages raised during the run), ``wall_time_s`` [s], ``cpu_time_s``
        [s] (CPU time of the point function's process; ``None`` when a run file kept from an
        earlier attempt was only re-analysed), ``host``, ``pid`` and ``data`` (the run
        file's bytes when ``task.out`` is ``None``).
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
    from dem_cell.runfile import discard_unfinished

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
    from analysis.pipeline import summarize
    from analysis.readers import read_series

    from .points import resolve_point

    for note in task.notes:  # the scene's own warnings, first, as when it was loaded here
        warnings.warn(note, stacklevel=1)
    scene = task.scene
    cpu = None
    with _target(task) as out:
        if not out.exists():  # a run file kept from an earlier attempt is only re-analysed
            started = time.process_time()
            resolve_point(task.function)(scene, out)
            # CPU, not wall, time: a point is one thread, so a shared machine does not inflate it
            cpu = time.process_time() - started
        series = read_series(out)
        summary = summarize(series, label=task.point, transient=task.transient).to_dict()
        result = {"summary": summary, "metadata": _metadata(out), "cpu_time_s": cpu}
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

    from analysis.readers import open_run

    with open_run(path) as h5:
        text = h5.attrs.get("run_metadata")
    return json.loads(text) if text else {}


#: Seconds a local sweep waits for its workers to start before it gives up [s].
LOCAL_START_S = 300.0


def local_events(tasks: Iterable[Task], workers: int) -> Iterator[Event]:
    """Run ``tasks`` on a LocalCluster of ``workers`` processes; yield start and done events.

    The cluster (:func:`local_cluster`, scratch space in a temporary directory removed
    afterwards) lives for this call.
    """
    from distributed import Client

    tasks = list(tasks)
    if not tasks:  # everything done before: no cluster to start
        return
    with ExitStack() as stack:
        scratch = stack.enter_context(tempfile.TemporaryDirectory(prefix="dragcell-dask-"))
        cluster = stack.enter_context(local_cluster(workers, scratch))
        client = stack.enter_context(Client(cluster, set_as_default=False))
        try:
            # a saturated machine can start workers slowly, but never wait for ever
            client.wait_for_workers(workers, timeout=LOCAL_START_S)
        except TimeoutError:
            raise RuntimeError(
                f"the local cluster's {workers} workers did not start within {LOCAL_START_S:g} s"
            ) from None
        yield from client_events(client, tasks, window=workers)


def local_cluster(workers: int, scratch: str):
    """Start the private LocalCluster of a local sweep: ``workers`` processes of one thread.

    Only this process can use it.  Dask's protocol carries pickles, so whoever reaches the
    scheduler runs code in the workers; the cluster therefore speaks TLS with certificates
    made for it alone (``Security.temporary()``: a fresh CA, and every connection must present
    a certificate it signed), on 127.0.0.1.  There is no dashboard: the scheduler's HTTP server,
    which Dask always starts, serves no routes and listens on a free loopback port (not 8787).
    Logs are silenced below CRITICAL; the scheduler takes ``allowed-failures`` from the Dask
    configuration.  Workers run single-threaded BLAS (``OMP/OPENBLAS/MKL_NUM_THREADS=1``
    unless set: Dask's nanny sets them before it spawns).
    """
    import dask
    from distributed import LocalCluster
    from distributed.security import Security

    private = {
        "distributed.admin.low-level-log-length": TRANSITION_LOG,
        "distributed.scheduler.http.routes": [],
        "distributed.worker.http.routes": [],
    }
    with dask.config.set(private):
        return LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            protocol="tls://",
            security=Security.temporary(),
            dashboard_address="127.0.0.1:0",
            scheduler_kwargs={"dashboard": False},
            silence_logs=logging.CRITICAL,
            memory_limit=0,
            local_directory=scratch,
        )


def client_events(client, tasks: list[Task], window: int | None = None) -> Iterator[Event]:
    """Run ``tasks`` through ``client``; yield start (or queued) and done events.

    With ``window``, at most that many tasks are submitted at a time, each announced by a
    ``start`` event just before it is handed over; without, every task is submitted at once
    and announced as ``queued``.  The outcome's ``attempts`` counts the times the scheduler
    gave the task to a worker.  Closing the generator cancels whatever is still in flight.
    """
    from distributed import as_completed

    token = uuid.uuid4().hex[:8]
    todo, futures = deque(tasks), {}
    flight = as_completed(loop=client.loop)

    def submit(task: Task):
        fut = client.submit(execute, task, key=f"dragcell-{task.point}-{token}", pure=False)
        futures[fut] = task
        flight.add(fut)

    try:
        if window is None:
            for task in todo:
                submit(task)
            for task in todo:
                yield EventKind.QUEUED, task.point
            todo.clear()
        else:
            for _ in range(min(window, len(todo))):
                # the summary says running before the worker starts
                yield EventKind.START, todo[0].point
                submit(todo.popleft())
        for fut in flight:
            task = futures.pop(fut)
            yield EventKind.DONE, _outcome(client, fut, task)
            fut.release()
            if todo:
                yield EventKind.START, todo[0].point
                submit(todo.popleft())
    finally:
        if futures:
            client.cancel(list(futures))


def _outcome(client, fut, task: Task) -> dict[str, Any]:
    """Return the outcome of a finished future and how often it was given to a worker."""
    from distributed import KilledWorker

    try:
        outcome = fut.result()
    except KilledWorker as exc:
        deaths = exc.allowed_failures + 1
        return failed_outcome(
            task,
            f"KilledWorker: the worker process died {deaths} times "
            "while it held this point (a crash, os._exit or out of memory)",
            attempts=deaths,
        )
    except Exception as exc:  # lost data, unpicklable result
        outcome = failed_outcome(task, f"the cluster could not run the point: {one_line(exc)}")
    return {**outcome, "attempts": max(1, _starts(client, fut.key))}


def _starts(client, key) -> int:
    """How many times the scheduler sent ``key`` to a worker (0 if its log has forgotten)."""
    try:
        story = client.story(key, on_error="ignore")
    except Exception:  # an old scheduler, a lost connection: the count is only informative
        return 0
    return sum(1 for entry in story if entry[0] == "scheduler" and entry[3] == "processing")


def connect(address: str, *, timeout: float = 5.0, workers_timeout: float = 30.0):
    """Return a ``distributed.Client`` of the scheduler at ``address`` that has a worker.

    Called before the sweep touches its directory, so that a wrong address leaves nothing.

    Raises
    ------
    InputError
        ``address`` is not ``[protocol://]host:port``, the scheduler cannot be reached within
        ``timeout`` seconds, or no worker joins within ``workers_timeout`` seconds.
    """
    import dask
    from distributed import Client
    from distributed.comm.addressing import parse_address, parse_host_port

    try:
        protocol, location = parse_address(address, strict=False)
        host, port = parse_host_port(location)
        if protocol not in ("tcp", "tls", "ws", "wss", "ucx") or not host or port is None:
            raise ValueError(f"protocol {protocol!r}, host {host!r}, port {port!r}")
    except (ValueError, TypeError) as exc:
        raise InputError(
            f"--scheduler {address!r}: not an address of the form tcp://HOST:PORT ({exc})"
        ) from None
    try:
        with dask.config.set({"distributed.comm.timeouts.connect": f"{timeout}s"}):
            client = Client(address, timeout=timeout, set_as_default=False)
    except (OSError, TimeoutError, ValueError) as exc:
        raise InputError(f"--scheduler {address}: cannot connect ({one_line(exc)})") from None
    try:
        client.wait_for_workers(1, timeout=workers_timeout)
    except (TimeoutError, OSError) as exc:
        client.close()
        raise InputError(
            f"--scheduler {address}: no worker joined within {workers_timeout:g} s "
            f"({one_line(exc)}); start some with 'dask worker {address}'"
        ) from None
    try:
        check_installs(client.run(installed_code), installed_code(), address)
    except InputError:
        client.close()
        raise
    return client


def dask_events(tasks: Iterable[Task], client) -> Iterator[Event]:
    """Run ``tasks`` on the cluster of ``client`` (:func:`connect`); yield start, done events."""
    yield EventKind.THREADS, sum(client.nthreads().values())
    yield from client_events(client, list(tasks))


#: The packages whose source a cluster worker must share with the coordinator.
PACKAGES = ("analysis", "dem_cell", "spring_model", "experiments", "dragcell")


def installed_code() -> str | None:
    """Return a digest of the dragcell sources this process imports (``None``: not installed).

    Run on each worker by :func:`dask_events`: a worker whose environment holds another
    checkout, or none, would compute other numbers, or fail every point, under the same name.
    """
    import hashlib
    import importlib.util

    digest = hashlib.sha256()
    for name in PACKAGES:
        spec = importlib.util.find_spec(name)
        if spec is None or not spec.submodule_search_locations:
            return None
        root = Path(next(iter(spec.submodule_search_locations)))
        for path in sorted(root.rglob("*.py")):
            digest.update(f"{name}/{path.relative_to(root)}".encode())
            digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def check_installs(workers: dict[str, str | None], mine: str | None, address: str) -> None:
    """Refuse a cluster whose workers do not run the coordinator's dragcell code, in one line.

    Examples
    --------
    >>> check_installs({"tcp://a:1": "ab12", "tcp://b:1": "ab12"}, "ab12", "tcp://h:8786")
    >>> check_installs({"tcp://a:1": None}, "ab12", "tcp://h:8786")
    Traceback (most recent call last):
    ...
    analysis.errors.InputError: --scheduler tcp://h:8786: worker tcp://a:1 has no dragcell ...
    """
    for worker, code in sorted(workers.items()):
        if code is None:
            raise InputError(
                f"--scheduler {address}: worker {worker} has no dragcell installed; install "
                "it there from this clone (pip install /path/to/clone), see docs/sweeps.md"
            )
        if code != mine:
            raise InputError(
                f"--scheduler {address}: worker {worker} runs other dragcell code (sources "
                f"{code}, here {mine}); install this clone's commit there, see docs/sweeps.md"
            )
