"""How a running sweep reports itself: a progress bar, or one log line per finished point.

:class:`Progress` is driven by :func:`experiments.sweeps.execution.run_sweep` with the status of
every point; :func:`point_line` is the line a finished point prints in ``lines`` mode (for logs
of unattended runs).
"""

from __future__ import annotations

import sys
import time
from collections import Counter

from .layout import Status


class Progress:
    """The sweep's progress: a bar, a line per finished point (for logs), or nothing.

    The bar shows points done, ok / failed / running and the ETA.
    """

    def __init__(self, name: str, total: int, done: int, workers: int, mode: bool | str):
        self.threads = workers
        self.name, self.total, self.started = name, total, time.perf_counter()
        self.lines = mode == "lines"
        self.bar = None
        if mode is True or mode == "bar":
            from tqdm import tqdm

            self.bar = tqdm(
                total=total, initial=done, desc=name, unit="pt", dynamic_ncols=True, smoothing=0.1
            )

    def finished(self, outcome: dict, status: dict[str, Status]) -> None:
        """Print the log line of a finished point (``lines`` mode only)."""
        if not self.lines:
            return
        print(
            point_line(self.name, outcome, status, time.perf_counter() - self.started),
            file=sys.stderr,
            flush=True,
        )

    def show(self, status: dict[str, Status]) -> None:
        """Bring the bar to the points' current status (bar mode only)."""
        if self.bar is None:
            return
        counts = Counter(status.values())
        done = counts[Status.OK] + counts[Status.FAILED]
        running = counts[Status.RUNNING] + min(
            counts[Status.QUEUED], self.threads or counts[Status.QUEUED]
        )
        self.bar.set_postfix_str(
            f"ok {counts[Status.OK]}, failed {counts[Status.FAILED]}, running {running}",
            refresh=False,
        )
        self.bar.update(done - self.bar.n)
        self.bar.refresh()

    def close(self) -> None:
        """Close the bar, if any."""
        if self.bar is not None:
            self.bar.close()


def point_line(name: str, outcome: dict, status: dict[str, Status], elapsed: float) -> str:
    """One log line for a finished point: id, status, its wall time, the sweep's progress.

    Examples
    --------
    >>> point_line("rate", {"point": "r0", "status": "ok", "wall_time_s": 2.0},
    ...            {"r0": "ok", "r1": "running"}, 65.0)
    'rate: r0 ok in 2.0 s (1/2 points done, 1.1 min elapsed)'
    """
    counts = Counter(status.values())
    wall = outcome.get("wall_time_s")
    took = "" if wall is None else f" in {_duration(wall)}"
    error = f": {outcome['error']}" if outcome.get("status") == Status.FAILED else ""
    return (
        f"{name}: {outcome['point']} {outcome['status']}{took} "
        f"({counts[Status.OK] + counts[Status.FAILED]}/{len(status)} points done, "
        f"{_duration(elapsed)} elapsed){error}"
    )


def _duration(seconds: float) -> str:
    if seconds < 60:
        return f"{seconds:.1f} s"
    if seconds < 3600:
        return f"{seconds / 60:.1f} min"
    return f"{seconds / 3600:.1f} h"
