"""What a backend tells the sweep's coordinator: the kinds of its ``(kind, value)`` events.

A backend (:mod:`experiments.sweeps.workers`) yields ``(kind, value)`` pairs that
:func:`experiments.sweeps.execution.run_sweep` turns into point statuses, records and the
progress display.
"""

from __future__ import annotations

from enum import StrEnum


class EventKind(StrEnum):
    """Kind of a backend event, and what its value is."""

    #: A point's task was handed to a local worker; value: the point id.
    START = "start"
    #: A point finished (or could not be run); value: its outcome dict.
    DONE = "done"
    #: A start taken back (the pool broke before the task was accepted); value: the point id.
    PENDING = "pending"
    #: A task handed to a Dask cluster, not known to run yet; value: the point id.
    QUEUED = "queued"
    #: The number of threads of a cluster; value: an int.
    THREADS = "threads"
