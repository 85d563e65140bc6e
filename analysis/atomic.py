"""Owning and committing files, so that a kill at any moment leaves the old state or the new.

Writers here never open an existing path for writing before they own it.  A directory is
owned through :class:`DirLock`, an advisory ``flock`` on a lock file inside it: the kernel drops
the lock when its process dies, so a killed run never leaves a stale lock, and a second process
is refused while the first is alive.  Every command that writes an output file or folder
``NAME`` first takes the one *run lock* of that name, :func:`run_lock` (``NAME.part.d/lock``,
where a DEM run also keeps its pieces), so that no writer ever joins, truncates or deletes the
output of another living one.  Data go to a temporary name first and reach their final
name with :func:`commit` (``fsync`` the file, atomic ``rename``, ``fsync`` the directory) or
:func:`publish` (the same, but refusing to replace an existing file), as LAMMPS and GSD do for
their restart and index files: a reader or a resumed run sees either the previous committed
file or the next one, never a torn one.  Small text files (a sweep's records and tables, the
calibration tables) are written whole with :func:`write_atomic`; a file another library writes
(an image, a movie) is made under the temporary name of :func:`replacing`, and a page of many
files (a report) in the temporary directory of :func:`replacing_dir`, which keeps every file
of the old folder that it did not write.  A full disk or an I/O error is
:mod:`analysis.storage`'s.
"""

from __future__ import annotations

import fcntl
import hashlib
import json
import os
import shutil
import tempfile
import warnings
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from .errors import InputError
from .storage import synced

#: Name of the lock file inside an owned directory.
LOCK_NAME = "lock"
#: What :func:`replacing_dir` writes into a folder: the files it made and their SHA-256.
MANIFEST = ".dragcell-files.json"


class BusyError(InputError):
    """What a process is told when another living one owns the path it wants to write."""


def lock_dir(path: str | os.PathLike) -> Path:
    """Return ``NAME.part.d``: the directory of the run lock of ``NAME`` (:func:`run_lock`)."""
    path = Path(path)
    return path.with_name(path.name + ".part.d")


def run_lock(path: str | os.PathLike) -> DirLock:
    """Own the output name ``path`` (a file or a folder) for writing it: the run lock.

    Every writer of an output takes it before it touches anything of that name, and a DEM
    run keeps it for its whole life (its pieces live in the same directory), so a second
    writer of a live output is refused at once, whatever command it is.  Release it with
    :meth:`DirLock.close`, which also removes the directory if nothing but the lock is in it.

    Raises
    ------
    BusyError
        Another living process writes ``path`` (the message names its pid).
    InputError
        ``path`` has no file name.
    """
    path = output_name(path)
    return DirLock(lock_dir(path), name=path)


def output_name(path: str | os.PathLike) -> Path:
    """Return ``path`` as a Path, refusing one without a file name (``--out ''``, ``.``)."""
    if str(path).strip() == "" or Path(path).name in ("", ".", ".."):
        raise InputError(f"--out {str(path)!r}: needs a file name")
    return Path(path)


class DirLock:
    """Exclusive ownership of a directory (created if needed) by this process.

    Parameters
    ----------
    directory : path-like
        The directory to own.

    Raises
    ------
    BusyError
        Another living process owns it (the message names its pid).
    """

    def __init__(self, directory, *, name=None):
        self.directory = Path(directory)
        self._fd = _lock(self.directory / LOCK_NAME, self.directory if name is None else name)

    def release(self) -> None:
        """Give up ownership (also what the kernel does when the process dies)."""
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None

    def remove(self) -> None:
        """Delete the lock file and the (then empty) directory, then release."""
        (self.directory / LOCK_NAME).unlink(missing_ok=True)
        self.directory.rmdir()
        fsync_dir(self.directory.parent)
        self.release()

    def close(self) -> None:
        """Release; remove the directory too when nothing but the lock is left in it."""
        if self._fd is not None and os.listdir(self.directory) == [LOCK_NAME]:
            self.remove()
        self.release()


def _lock(path: Path, name) -> int:
    # The owner deletes the lock file when it finishes; a process that waited on the old inode
    # would then hold a lock nobody else can see, hence the inode check and the retry.
    for _ in range(10):
        path.parent.mkdir(parents=True, exist_ok=True)
        try:
            fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        except FileNotFoundError:
            continue
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            pid = os.read(fd, 32).decode(errors="replace").strip() or "?"
            os.close(fd)
            raise BusyError(
                f"{name}: being written by another process (pid {pid}); "
                "wait for it to finish or stop it"
            ) from None
        try:
            same = os.stat(path).st_ino == os.fstat(fd).st_ino
        except FileNotFoundError:
            same = False
        if same:
            os.ftruncate(fd, 0)
            os.write(fd, f"{os.getpid()}\n".encode())
            return fd
        os.close(fd)
    raise InputError(f"{path.parent}: could not be locked (it keeps being removed)")


def fsync_file(path) -> None:
    """Force a closed file's data to disk."""
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def fsync_dir(directory) -> None:
    """Force a directory's entries (renames, links, deletions) to disk."""
    fd = os.open(directory, os.O_RDONLY | os.O_DIRECTORY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def commit(tmp, final) -> Path:
    """Replace ``final`` by the closed file ``tmp`` atomically and durably; return ``final``."""
    fsync_file(tmp)
    os.replace(tmp, final)
    fsync_dir(Path(final).parent)
    return Path(final)


def publish(tmp, final, *, replace: bool = False) -> Path:
    """Give the closed file ``tmp`` the name ``final`` as well, atomically and durably.

    Unless ``replace``, an existing ``final`` is never touched: the hard link fails instead,
    so two writers racing for one name cannot both win.  ``tmp`` keeps its name (the caller
    removes it once the rest of its bookkeeping is gone).

    Raises
    ------
    InputError
        ``final`` exists and ``replace`` is false.
    """
    final = Path(final)
    fsync_file(tmp)
    if replace:
        new = final.with_name(final.name + ".new")
        new.unlink(missing_ok=True)
        os.link(tmp, new)
        os.replace(new, final)
    else:
        try:
            os.link(tmp, final)
        except FileExistsError:
            raise InputError(
                f"{final}: exists; choose another name or add --force to replace it"
            ) from None
    synced(lambda: fsync_dir(final.parent), final, "syncing its directory")
    return final


def _umask() -> int:
    """Return the process's umask, read without changing it (Linux), else the usual 022."""
    try:
        with open("/proc/self/status") as fh:
            for line in fh:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError):
        pass
    return 0o022


def write_atomic(path: str | os.PathLike, data: str | bytes, *, durable: bool = True) -> Path:
    """Write ``data`` to ``path`` via a temporary file in the same directory and a rename.

    Readers see either the old file or the complete new one, never a partial write.  With
    ``durable`` the data are flushed to disk (fsync) before the rename, so a power cut cannot
    leave an empty file under the final name; the summary table, rebuilt from the records at
    every rerun, skips that.  The file gets the mode ``open`` would give it (0666 less the
    umask), not the temporary file's 0600.
    """
    path = Path(path)
    mode = "wb" if isinstance(data, bytes) else "w"
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        os.fchmod(fd, 0o666 & ~_umask())
        with os.fdopen(fd, mode) as fh:
            fh.write(data)
            fh.flush()
            if durable:
                os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


@contextmanager
def replacing(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary name beside ``path`` to write to; on success it replaces ``path``.

    The run lock of ``path`` (:func:`run_lock`) is held meanwhile.  On any error, Ctrl-C
    included, the temporary file is removed and ``path`` is untouched.
    """
    path = Path(path)
    tmp = path.with_name(f".{path.stem}.part{path.suffix}")
    lock = run_lock(path)
    try:
        yield tmp
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
        lock.close()


@contextmanager
def replacing_dir(path: str | os.PathLike, *, force: bool = False) -> Iterator[Path]:
    """Yield a fresh temporary directory beside ``path``; on success it replaces ``path``.

    A non-empty ``path`` is replaced only with ``force``, and even then no file the old folder
    holds is lost that was not written there by this function: the new folder gets a manifest
    (:data:`MANIFEST`) of the files written into it and their SHA-256, and every file of the
    old folder that the old manifest does not list (a user's notes) is copied into the new
    one.  A listed file whose content changed since (a user's edit) is replaced with a
    warning naming it.  An old folder without a manifest (written before there was one) has
    only the files the new one also writes replaced.  The old folder is then moved aside, the
    new one renamed in and the old one deleted, so a reader sees one complete version or the
    other; the run lock of ``path`` is held throughout, and on any error the temporary folder
    is removed.

    Raises
    ------
    InputError
        ``path`` is not empty and ``force`` is false.
    """
    path = Path(path)
    if path.is_dir() and any(path.iterdir()) and not force:
        raise InputError(
            f"--out {path}: holds earlier output; add --force to replace it (files you "
            "added there are kept)"
        )
    path.parent.mkdir(parents=True, exist_ok=True)
    lock = run_lock(path)
    tmp = Path(tempfile.mkdtemp(prefix=f".{path.name}.", dir=path.parent))
    try:
        yield tmp
        made = _digests(tmp)
        if path.is_dir():
            _keep_foreign(path, tmp, made)
        (tmp / MANIFEST).write_text(json.dumps(made, indent=1, sort_keys=True))
        old = path.with_name(f".{path.name}.old-{tmp.name.rsplit('.', 1)[-1]}")
        if path.exists():
            path.rename(old)
        tmp.rename(path)
        shutil.rmtree(old, ignore_errors=True)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
        lock.close()


def _digests(root: Path) -> dict[str, str]:
    """SHA-256 of every file under ``root``, by path relative to it."""
    return {
        str(p.relative_to(root)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(root.rglob("*"))
        if p.is_file() and p.name != MANIFEST
    }


def _keep_foreign(old: Path, new: Path, made: dict[str, str]) -> None:
    """Copy the files of ``old`` that were not written by us into ``new`` (replacing_dir)."""
    try:
        ours = json.loads((old / MANIFEST).read_text())
    except (OSError, ValueError):
        ours = None  # an older folder: what we write now is what we wrote then
    for rel, digest in _digests(old).items():
        if ours is None:
            if rel in made:
                continue
        elif rel in ours:
            if ours[rel] != digest:
                warnings.warn(
                    f"{old / rel}: edited since it was written; replaced (--force)", stacklevel=4
                )
            continue
        if rel in made:
            raise InputError(f"{old / rel}: is not ours and would be replaced; move it first")
        else:
            (new / rel).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(old / rel, new / rel)
