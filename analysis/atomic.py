"""Owning and committing files, so that a kill at any moment leaves the old state or the new.

Writers here never open an existing path for writing before they own it.  A run directory is
owned through :class:`DirLock`, an advisory ``flock`` on a lock file inside it: the kernel drops
the lock when its process dies, so a killed run never leaves a stale lock, and a second process
is refused while the first is alive.  Data go to a temporary name first and reach their final
name with :func:`commit` (``fsync`` the file, atomic ``rename``, ``fsync`` the directory) or
:func:`publish` (the same, but refusing to replace an existing file), as LAMMPS and GSD do for
their restart and index files: a reader or a resumed run sees either the previous committed
file or the next one, never a torn one.  Small text files (a sweep's records and tables, the
calibration tables) are written whole with :func:`write_atomic`; a file another library writes
(an image, a movie) is made under the temporary name of :func:`replacing`, and a page of many
files (a report) in the temporary directory of :func:`replacing_dir`.
"""

from __future__ import annotations

import fcntl
import os
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from .errors import InputError

#: Name of the lock file inside an owned directory.
LOCK_NAME = "lock"


class BusyError(InputError):
    """What a process is told when another living one owns the path it wants to write."""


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

    def __init__(self, directory):
        self.directory = Path(directory)
        self._fd = _lock(self.directory / LOCK_NAME)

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


def _lock(path: Path) -> int:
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
                f"{path.parent}: being written by another process (pid {pid}); "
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
    fsync_dir(final.parent)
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

    On any error, Ctrl-C included, the temporary file is removed and ``path`` is untouched.
    """
    path = Path(path)
    tmp = path.with_name(f".{path.stem}.part{path.suffix}")
    try:
        yield tmp
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


@contextmanager
def replacing_dir(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a fresh temporary directory beside ``path``; on success it replaces ``path`` whole.

    The old directory is moved aside, the new one renamed in and the old one deleted, so a
    reader sees one complete version or the other; on any error the temporary one is removed.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{path.name}.", dir=path.parent))
    try:
        yield tmp
        old = path.with_name(f".{path.name}.old-{tmp.name.rsplit('.', 1)[-1]}")
        if path.exists():
            path.rename(old)
        tmp.rename(path)
        shutil.rmtree(old, ignore_errors=True)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
