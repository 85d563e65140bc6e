"""The DEM run writer: :class:`DemWriter` commits samples, snapshots and checkpoints.

A run lives in ``RUN.h5.part.d/`` while it runs, as a ``base.h5`` and one never-modified
``seg-KKKKK.h5`` per checkpoint (temporary name, fsync, rename), with ``RUN.h5.part`` rebuilt
after every commit as a readable view; at the end the pieces are merged into ``RUN.h5``.  A kill
at any moment loses at most what followed the last checkpoint, and ``--resume`` continues from
it.  The layout and its units are in :mod:`dem_cell.runfile`; the design, the finished layout
and the crash tests are in ``docs/hdf5.md`` and ``docs/dem_cell.md`` ("HDF5 run file").
"""

from __future__ import annotations

import json
import os
import shutil
import warnings
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from analysis.atomic import LOCK_NAME, commit, fsync_dir, output_name, publish, run_lock
from analysis.runfile import (
    partial_dir,
    partial_path,
    run_attrs,
    segment_name,
    unfinished_segments,
)
from analysis.storage import disk_errors, storage_error, synced

from .loop import State
from .runfile import (
    COLUMNS,
    SNAPSHOT_UNITS,
    Counters,
    check_same_scene,
    read_state,
    run_parameters,
    scene_toml,
    write_cell,
    write_state,
)
from .scene import SceneError
from .sections import Scene

BASE, FINAL, TMP = "base.h5", "final.h5", ".tmp"


class DemWriter:
    """Crash-consistent incremental writer of one DEM run (module docstring).

    Parameters
    ----------
    path : path-like
        Final file name (the pieces live in ``path.part.d`` until :meth:`close`).
    scene : Scene
        The run's scene.
    resume : bool
        Continue the unfinished run: check the scene matches but for its length, drop whatever
        a kill left uncommitted.  Nothing committed yet means starting from the beginning.
    force : bool
        Start over although an unfinished run is there, and replace an existing ``path``
        when the run completes.

    Attributes
    ----------
    finished : bool
        ``path`` is already the complete run (a kill struck after it was published).
    resumable : bool
        A checkpoint is committed: :meth:`checkpoint` returns where to continue.
    """

    def __init__(self, path, scene: Scene, *, resume: bool = False, force: bool = False):
        self.scene, self.force = scene, force
        self.path, self.head = output_name(path), partial_path(path)
        self.dir = partial_dir(path)
        self.finished = self.resumable = False
        self._pending: dict[str, list[float]] = {name: [] for name in COLUMNS}
        self._radii = np.empty(0)
        self._segments: list[tuple[int, list[str]]] = []  # (samples, snapshot names) per piece
        self._counters = Counters(0, 0, 0, 0.0)
        self._seg: h5py.File | None = None
        if resume and not (self.head.exists() or self.dir.exists() or self.path.exists()):
            # a kill before anything was committed: the fresh start is what a resume would do
            warnings.warn(
                f"--resume: nothing of {self.path} was committed; starting it afresh", stacklevel=3
            )
        if not resume and self.path.exists() and not force:
            raise SceneError(f"{self.path}: exists; choose another --out, delete it or add --force")
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._lock = run_lock(self.path)
        try:
            with self._disk():
                self._open(resume)
        except BaseException:
            self._lock.release()
            raise

    def _open(self, resume: bool) -> None:
        base = self.dir / BASE
        if (
            resume
            and self.path.exists()
            and (not base.exists() or _exists_as(self.dir / FINAL, self.path))
        ):
            with h5py.File(self.path, "r") as h5:  # finished: not even its length may differ
                check_same_scene(h5, self.scene, self.path, finished=True)
            self._remove_pieces()
            self.finished = True
            return
        if resume and self.path.exists() and not self.force:
            raise SceneError(
                f"{self.path}: exists; add --force to replace it when the resumed run completes"
            )
        if not resume and unfinished_segments(self.path) and not self.force:
            raise SceneError(
                f"{self.head}: an unfinished run is there; continue it with "
                "--resume or start over with --force"
            )
        if not resume or not base.exists():
            # nothing past step 0 committed (a kill or a failure before the first segment, a
            # dead writer's .part): a fresh start is what a resume would do
            self._wipe()
            return
        with _intact(base) as h5:
            check_same_scene(h5, self.scene, self.head)
        for name in os.listdir(self.dir):
            if name.endswith(TMP):
                (self.dir / name).unlink()
        while (self.dir / segment_name(len(self._segments))).exists():
            with _intact(self.dir / segment_name(len(self._segments))) as h5:
                self._segments.append((h5["series/time"].shape[0], sorted(h5["snapshots"])))
        self._counters = self.checkpoint()[1]
        self.resumable = True
        self._write_head()

    @property
    def n_snapshots(self) -> int:
        """Snapshots taken so far (committed and in the current piece)."""
        open_ = len(self._seg["snapshots"]) if self._seg is not None else 0
        return self._counters.n_snapshots + open_

    def write_cell(self, state: State) -> None:
        """Keep the fixed geometry (radii, masses, rings, pins) for the first checkpoint."""
        self._radii = state.radii

    def add_sample(self, **values: float) -> None:
        """Buffer one sample of every column (written at the next :meth:`write_checkpoint`)."""
        for name, value in values.items():
            self._pending[name].append(value)

    def write_snapshot(self, data: dict[str, np.ndarray], attrs: dict[str, Any]) -> None:
        """Write snapshot number :attr:`n_snapshots` into the current piece."""
        with self._disk():
            self._snapshot(data, attrs)

    def _snapshot(self, data: dict[str, np.ndarray], attrs: dict[str, Any]) -> None:
        grp = self._piece()["snapshots"].create_group(f"{self.n_snapshots:05d}")
        for name, values in data.items():
            ds = grp.create_dataset(name, data=values, compression="gzip", compression_opts=4)
            ds.attrs["units"] = SNAPSHOT_UNITS[name]
        grp.attrs.update(attrs)

    def write_checkpoint(self, state: State, wall_time: float) -> None:
        """Commit the buffered samples, the snapshots since the last checkpoint and the state."""
        with self._disk():
            if not self.resumable:
                self._write_base(state)
            else:
                self._commit_piece(state, wall_time)
            self._write_head()

    def checkpoint(self) -> tuple[State, Counters]:
        """Return the last committed state and counters."""
        name = segment_name(len(self._segments) - 1) if self._segments else BASE
        with h5py.File(self.dir / name, "r") as h5:
            return read_state(h5)

    def samples(self, name: str) -> np.ndarray:
        """One series column as committed so far (excluding buffered samples)."""
        parts = [np.empty(0)]
        for k in range(len(self._segments)):
            with h5py.File(self.dir / segment_name(k), "r") as h5:
                parts.append(h5["series"][name][()])
        return np.concatenate(parts)

    def close(self, complete: bool, metadata: dict[str, Any] | None = None) -> Path:
        """Finish: merge into ``path`` when ``complete``, else keep the committed run.

        Returns ``path``, or ``path.part`` (the view of the unfinished run).
        """
        self._drop_piece()
        if not complete:
            self._lock.release()
            return self.head
        try:
            with self._disk(final=True):
                self._write_final(metadata or {})
                publish(self.dir / FINAL, self.path, replace=self.force)
        except BaseException:
            self._lock.release()
            raise
        synced(self._remove_pieces, self.path, f"removing its pieces in {self.dir}")
        self._lock.release()
        return self.path

    def _disk(self, *, final: bool = False):
        """Turn a full disk or an I/O error into one line: the path, the space, what to do."""
        if final and shutil.disk_usage(self.dir).free < (need := _size(self.dir)):
            # the merge needs about the committed pieces' size again: said before it starts
            raise storage_error(OSError(28, ""), self.path, need=need, advice=_RESUME)
        done = max(self._counters.step, 1) * self.scene.solver.dt / self.scene.duration
        # the rest of the run, then the merge
        return disk_errors(self.path, need=lambda: _size(self.dir) * (2 / done - 1), advice=_RESUME)

    def abort(self) -> None:
        """Delete the unfinished run (nothing worth resuming was written)."""
        self._drop_piece()
        self._wipe()
        self._lock.remove()

    # -- pieces -----------------------------------------------------------------------------

    def _piece(self) -> h5py.File:
        if self._seg is None:
            # the directory is ours (locked), so a leftover of this name may be truncated
            self._seg = h5py.File(self.dir / (segment_name(len(self._segments)) + TMP), "w")
            self._seg.create_group("snapshots")
        return self._seg

    def _drop_piece(self) -> None:
        if self._seg is not None:
            try:
                self._seg.close()
            except (OSError, RuntimeError):  # a failed write: the piece is dropped anyway
                pass
            self._seg = None
            (self.dir / (segment_name(len(self._segments)) + TMP)).unlink(missing_ok=True)

    def _write_base(self, state: State) -> None:
        tmp = self.dir / (BASE + TMP)
        with h5py.File(tmp, "w") as h5:
            self._root(h5)
            write_cell(h5, self.scene, self._radii)
            write_state(h5, state, self._counters)
        commit(tmp, self.dir / BASE)
        self.resumable = True

    def _commit_piece(self, state: State, wall_time: float) -> None:
        h5, names = self._piece(), sorted(self._seg["snapshots"])
        n = len(self._pending["time"])
        grp = h5.create_group("series")
        for name, unit in COLUMNS.items():
            grp.create_dataset(
                name, data=np.array(self._pending[name], dtype="f8"), maxshape=(None,)
            ).attrs["units"] = unit
            self._pending[name].clear()
        c = self._counters
        self._counters = Counters(
            state.step, c.n_samples + n, c.n_snapshots + len(names), wall_time
        )
        write_state(h5, state, self._counters)
        h5.close()
        self._seg = None
        name = segment_name(len(self._segments))
        commit(self.dir / (name + TMP), self.dir / name)
        self._segments.append((n, names))

    def _root(self, h5: h5py.File) -> None:
        """Root attributes and the empty series layout, for the scene being run."""
        h5.attrs.update(run_attrs("dem", run_parameters(self.scene)))
        h5.attrs.update(scene_toml=scene_toml(self.scene.table), seed=self.scene.run.seed)

    def _write_head(self) -> None:
        """Rebuild ``RUN.h5.part``, the view of the committed run (module docstring)."""
        tmp = self.dir / ("head.h5" + TMP)
        last = segment_name(len(self._segments) - 1) if self._segments else BASE
        with h5py.File(tmp, "w") as h5:
            with h5py.File(self.dir / BASE, "r") as base:
                h5.attrs.update(base.attrs)
                base.copy("cell", h5)
            with h5py.File(self.dir / last, "r") as src:
                src.copy("checkpoint", h5)
            self._series(h5, virtual=True)
            snaps = h5.create_group("snapshots")
            for k, (_, names) in enumerate(self._segments):
                for name in names:
                    snaps[name] = h5py.ExternalLink(
                        f"{self.dir.name}/{segment_name(k)}", f"snapshots/{name}"
                    )
            snaps.attrs["count"] = self._counters.n_snapshots
        commit(tmp, self.head)

    def _series(self, h5: h5py.File, *, virtual: bool) -> None:
        grp = h5.create_group("series")
        grp.attrs["speed"] = float(self.scene.speed)
        n = self._counters.n_samples
        for name, unit in COLUMNS.items():
            if virtual and n:
                layout, at = h5py.VirtualLayout(shape=(n,), dtype="f8"), 0
                for k, (m, _) in enumerate(self._segments):
                    layout[at : at + m] = h5py.VirtualSource(
                        f"{self.dir.name}/{segment_name(k)}", f"series/{name}", shape=(m,)
                    )
                    at += m
                # a missing piece reads as NaN (refused by the reader), never as zeros
                ds = grp.create_virtual_dataset(name, layout, fillvalue=np.nan)
            else:
                ds = grp.create_dataset(
                    name,
                    data=self.samples(name) if n else np.empty(0),
                    maxshape=(None,),
                    chunks=(min(65536, max(n, 1)),),  # a short run gets no 512 kB chunks
                )
            ds.attrs["units"] = unit

    def _write_final(self, metadata: dict[str, Any]) -> None:
        with h5py.File(self.dir / FINAL, "w") as h5:
            self._root(h5)  # the parameters of the scene as run (its length may have changed)
            h5.attrs.update(
                complete=True, run_metadata=json.dumps(metadata, sort_keys=True, default=float)
            )
            with h5py.File(self.dir / BASE, "r") as base:
                h5.attrs["created"] = base.attrs["created"]
                base.copy("cell", h5)
            self._series(h5, virtual=False)
            snaps = h5.create_group("snapshots")
            for k, (_, names) in enumerate(self._segments):
                with h5py.File(self.dir / segment_name(k), "r") as src:
                    for name in names:
                        src.copy(f"snapshots/{name}", snaps)
            snaps.attrs["count"] = self._counters.n_snapshots
            last = segment_name(len(self._segments) - 1) if self._segments else BASE
            with h5py.File(self.dir / last, "r") as src:
                src.copy("checkpoint", h5)

    def _wipe(self) -> None:
        """Delete everything of an unfinished run but the lock (ours)."""
        self.head.unlink(missing_ok=True)
        for name in os.listdir(self.dir):
            if name != LOCK_NAME:
                (self.dir / name).unlink()

    def _remove_pieces(self) -> None:
        # base.h5 goes before final.h5: while final.h5 is there, a resume can tell that
        # RUN.h5 is this run finished (same inode); once base.h5 is gone nothing is left to run.
        self.head.unlink(missing_ok=True)
        for name in sorted(os.listdir(self.dir)):
            if name not in (LOCK_NAME, BASE, FINAL):
                (self.dir / name).unlink()
        for name in (BASE, FINAL):
            (self.dir / name).unlink(missing_ok=True)
        fsync_dir(self.dir)
        self._lock.remove()


#: What a storage error says to do (the committed run is intact).
_RESUME = "; the committed run is safe: free space, then continue with --resume"


@contextmanager
def _intact(path: Path):
    """Open a committed piece, refusing in one line one damaged since (by a disk, a user)."""
    try:
        h5 = h5py.File(path, "r")
        h5["checkpoint"].attrs["step"]
    except (OSError, KeyError) as exc:
        raise SceneError(
            f"{path}: damaged ({str(exc).splitlines()[0][:80]}); the run cannot be resumed "
            "from it: start over with --force"
        ) from None
    with h5:
        yield h5


def _exists_as(a: Path, b: Path) -> bool:
    return a.exists() and os.path.samefile(a, b)


def _size(folder: Path) -> int:
    return sum(os.path.getsize(folder / n) for n in os.listdir(folder))


def _same(a: Path, b: Path) -> bool:
    try:
        return os.path.samefile(a, b)
    except FileNotFoundError:
        return False
