"""Running a sweep: the coordinator that runs every unfinished point and keeps its directory.

:func:`run_sweep` takes a :class:`~experiments.sweeps.file.Sweep`, owns the output directory
(:mod:`experiments.sweeps.layout`) for the whole call, hands the points that are not finished
to a Dask cluster, one started locally for the call or a running one
(:mod:`experiments.sweeps.workers`), stores each outcome as it arrives and keeps
``summary.csv`` current, with an optional progress bar or one log line per finished point.
A rerun skips what is done; SIGTERM stops the workers and leaves the running points pending.
"""

from __future__ import annotations

import json
import signal
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from analysis.atomic import write_atomic
from analysis.jsondata import jsonable
from dem_cell.scene import SceneError, first_difference

from . import workers as backends
from .events import EventKind
from .file import Sweep
from .grid import Point
from .layout import Status, SweepDir, summary_row, write_summary
from .progress import Progress


@dataclass(frozen=True)
class SweepResult:
    """What :func:`run_sweep` did.

    Attributes
    ----------
    out : Path
        The output directory.
    total, ok, failed, skipped : int
        Points declared; finished ok (including skipped ones); failed; skipped because an
        earlier run had finished them.
    failed_points : tuple of str
        Ids of the failed points.
    wall_time : float
        Wall time of this call [s].
    """

    out: Path
    total: int
    ok: int
    failed: int
    skipped: int
    failed_points: tuple[str, ...]
    wall_time: float


def block_order(points: list[Point]) -> list[Point]:
    """Return the points in the order they are run: replica by replica, each in declaration order.

    A replica is a block: one packing (seed) at every axis value.  Run block by block, a
    sweep stopped part way holds whole blocks that a paired analysis can use, instead of
    every replica of the first axis values and none of the last.  The order changes no
    result: each point's seed is its own.
    """
    return sorted(points, key=lambda p: p.replica)


def run_sweep(
    sweep: Sweep,
    out: str | Path,
    *,
    workers: int = 1,
    scheduler: str | None = None,
    progress: bool = False,
    retry_failed: bool = True,
) -> SweepResult:
    """Run every point of ``sweep`` not finished in ``out``; keep ``out/summary.csv`` current.

    Parameters
    ----------
    sweep : Sweep
        The declaration (:func:`load_sweep`).
    out : path-like
        Output directory (layout in :mod:`experiments.sweeps.layout`); created if missing.  A rerun
        into the same directory skips the finished points.
    workers : int
        Worker processes of the local Dask cluster started for this call (ignored with
        ``scheduler``).
    scheduler : str, optional
        Address of a Dask scheduler (``tcp://host:8786``); the points run on its workers.
    progress : bool or str
        ``True`` or ``"bar"``: one tqdm bar for the sweep (points done, ok / failed / running,
        ETA); ``"lines"``: one line on stderr per finished point (id, status, wall time), for
        logs; ``False``: nothing.
    retry_failed : bool
        Rerun points an earlier run recorded as failed (default); else leave them failed.

    Returns
    -------
    SweepResult

    Raises
    ------
    SceneError
        ``out`` is not a sweep directory, or holds a point of the same id run with another
        scene (the message names the point and the first key that differs).
    BusyError
        Another living sweep holds ``out`` (``out/lock``, an ``flock`` kept for the whole
        call and dropped by the kernel when its process dies).
    Terminated
        The process received SIGTERM (only when called from the main thread with the default
        SIGTERM handler): the workers were stopped and ``summary.csv`` shows the points that
        were running as pending again.

    Notes
    -----
    Points whose worker was still running when a coordinator died (SIGKILL) keep the status
    ``running`` in ``summary.csv`` until the next call, which derives every status from the
    records and so runs them again.
    """
    started = time.perf_counter()
    layout = SweepDir(Path(out))
    _check_out(layout)  # before the lock, which would leave a file in a foreign directory
    # a scheduler is reached before the directory is touched: a wrong address leaves nothing
    client = backends.connect(scheduler) if scheduler else None
    try:
        lock = _lock(layout.root)
        try:
            with _sigterm_raises():
                return _run_locked(sweep, layout, workers, client, progress, retry_failed, started)
        finally:
            lock.release()
    finally:
        if client is not None:
            client.close()


#: The status a point takes at an event about it.
_POINT_STATUS = {
    EventKind.START: Status.RUNNING,
    EventKind.QUEUED: Status.QUEUED,
    EventKind.PENDING: Status.PENDING,
}


def _run_locked(
    sweep: Sweep,
    layout,
    workers: int,
    client,
    progress: bool | str,
    retry_failed: bool,
    started: float,
) -> SweepResult:
    scheduler = client is not None
    records = _prepare(sweep, layout)
    status = {
        p.id: _status(records.get(p.id), layout.run_file(p.id), retry_failed) for p in sweep.points
    }
    todo = block_order([p for p in sweep.points if status[p.id] == Status.PENDING])
    skipped = len(sweep.points) - len(todo)
    by_id = {p.id: p for p in sweep.points}
    axes = sweep.keys
    decl = {p["point"]: p for p in sweep.declaration()["points"]}

    def table() -> None:
        write_summary(
            layout.summary,
            [summary_row(decl[p.id], records.get(p.id), status[p.id]) for p in sweep.points],
            axes,
        )

    tasks = [
        backends.Task(
            p.id,
            p.scene,
            sweep.point,
            sweep.transient,
            None if scheduler else str(layout.run_file(p.id)),
            p.notes,
        )
        for p in todo
    ]
    events = (
        backends.dask_events(tasks, client) if scheduler else backends.local_events(tasks, workers)
    )
    table()
    bar = Progress(sweep.name, len(sweep.points), skipped, workers, progress)
    try:
        for kind, value in events:
            if kind == EventKind.THREADS:
                bar.threads = value
                continue
            if kind in _POINT_STATUS:
                status[value] = _POINT_STATUS[kind]
            else:
                point = by_id[value["point"]]
                if value.get("data") is not None:
                    write_atomic(layout.run_file(point.id), value["data"])
                records[point.id] = _record(point, value)
                layout.write_record(records[point.id])
                status[point.id] = value["status"]
                bar.finished(value, status)
            table()
            bar.show(status)
    finally:
        events.close()
        for pid, state in status.items():
            if state in (Status.RUNNING, Status.QUEUED):
                status[pid] = Status.PENDING
        table()
        bar.close()
    failed = tuple(p for p, s in status.items() if s == Status.FAILED)
    return SweepResult(
        layout.root,
        len(sweep.points),
        sum(s == Status.OK for s in status.values()),
        len(failed),
        skipped,
        failed,
        time.perf_counter() - started,
    )


def _prepare(sweep: Sweep, layout) -> dict[str, dict]:
    """Create or check the output directory; write the declaration; return the records."""
    root = layout.root
    _check_out(layout)
    if layout.declaration.exists():
        try:
            before = json.loads(layout.declaration.read_text()).get("name")
        except json.JSONDecodeError:
            before = None
        if before != sweep.name:
            raise SceneError(
                f"--out {root}: holds the sweep {before!r}, this one is "
                f"{sweep.name!r}; give each sweep its own directory"
            )
    layout.points.mkdir(parents=True, exist_ok=True)
    records = {}
    for p in sweep.points:
        rec = layout.read_record(p.id)
        if rec is None:
            continue
        if rec.get("fingerprint") != p.fingerprint:
            raise SceneError(
                f"--out {root}: point {p.id} was run with {_difference(rec, p)}; "
                "use another --out or delete that point's files"
            )
        records[p.id] = rec
    for p in sweep.points:  # a run file without a matching record cannot be vouched for
        if p.id not in records:
            layout.run_file(p.id).unlink(missing_ok=True)
    write_atomic(root / "sweep.toml", sweep.text)
    write_atomic(layout.declaration, json.dumps(jsonable(sweep.declaration()), indent=1))
    return records


def _check_out(layout) -> None:
    """Refuse an ``--out`` that is a file, or a non-empty directory holding no sweep."""
    from analysis.atomic import LOCK_NAME

    root = layout.root
    if root.exists() and not root.is_dir():
        raise SceneError(f"--out {root}: exists and is not a directory")
    if (
        root.is_dir()
        and any(p.name != LOCK_NAME for p in root.iterdir())
        and not layout.declaration.exists()
    ):
        raise SceneError(
            f"--out {root}: is not empty and holds no sweep (no sweep.json); "
            "choose another directory"
        )


def _lock(root: Path):
    """Own ``root`` for this sweep, or refuse at once if another sweep is running into it."""
    from analysis.atomic import LOCK_NAME, BusyError, DirLock

    try:
        return DirLock(root)
    except BusyError:
        try:  # the owner wrote its pid into the lock file
            pid = (root / LOCK_NAME).read_text().strip() or "?"
        except OSError:
            pid = "?"
        raise BusyError(
            f"--out {root}: another sweep is running into it (pid {pid}); wait "
            "for it to finish or stop it"
        ) from None


class Terminated(BaseException):  # noqa: N818 -- a signal, like KeyboardInterrupt
    """SIGTERM arrived during :func:`run_sweep` (a BaseException, so no handler swallows it)."""


@contextmanager
def _sigterm_raises() -> Iterator[None]:
    """Turn SIGTERM into :class:`Terminated`, so the sweep's cleanup runs before it exits.

    The default action ends the process at once: the workers lost their coordinator and
    ``summary.csv`` kept saying ``running``.  A second SIGTERM during the cleanup is ignored.
    Left alone off the main thread and when someone else installed a handler.
    """
    if (
        threading.current_thread() is not threading.main_thread()
        or signal.getsignal(signal.SIGTERM) is not signal.SIG_DFL
    ):
        yield
        return

    def handler(signum, frame):
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        raise Terminated(f"terminated by signal {signum}")

    signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, signal.SIG_DFL)


def _difference(record: dict, point: Point) -> str:
    diff = first_difference(record.get("scene") or {}, point.scene.table)
    if diff is not None:
        section, key, was, value = diff
        return f"{section}.{key} = {was!r}, this sweep has {value!r}"
    return "another point function or transient_cm"


def _status(record: dict | None, run_file: Path, retry_failed: bool) -> Status:
    if record is None:
        return Status.PENDING
    if record.get("status") == Status.OK and run_file.exists():
        return Status.OK
    if record.get("status") == Status.FAILED and not retry_failed:
        return Status.FAILED
    return Status.PENDING


def _record(point: Point, outcome: dict) -> dict:
    from datetime import UTC, datetime

    keep = {k: v for k, v in outcome.items() if k != "data"}
    return {
        **keep,
        "point": point.id,
        "replica": point.replica,
        "seed": point.seed,
        "params": point.params,
        "scene": point.scene.table,
        "fingerprint": point.fingerprint,
        "finished": datetime.now(UTC).isoformat(timespec="seconds"),
    }
