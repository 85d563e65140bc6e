"""Faults a real run meets (issue 25): a second writer, a full disk, an I/O error, a kill
before the first checkpoint, a read-only folder.

Faults are real: ``strace`` injects an error (``ENOSPC``, ``EIO``, ``EROFS``) or a SIGKILL at a
given system call of ``dragcell`` run as a subprocess, as ``test_crash.py`` does.  Every run
that fails must say so in one line, keep what it committed, and resume to the run it would
have written uninterrupted.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import h5py
import numpy as np
import pytest

from analysis.runfile import partial_dir, partial_path

OVERRIDES = ["output.checkpoint_interval_s=0.3", "run.displacement_cm=0.3"]
DRAGCELL = [sys.executable, "-m", "dragcell.cli"]


def _strace() -> str:
    exe = shutil.which("strace")
    probe = exe and subprocess.run(
        [exe, "-f", "-o", os.devnull, "-e", "inject=write:signal=SIGKILL", "echo"],
        capture_output=True,
    )
    if not probe or probe.returncode == 0:
        if os.environ.get("DRAGCELL_REQUIRE_STRACE"):
            pytest.fail("strace with fault injection is needed (DRAGCELL_REQUIRE_STRACE is set)")
        pytest.skip("strace with fault injection is not available (Debian package strace)")
    return exe


def dragcell(*argv, strace: list[str] | None = None, cwd=None) -> subprocess.CompletedProcess:
    args = [*(strace or []), *DRAGCELL, *(str(a) for a in argv)]
    return subprocess.run(args, capture_output=True, text=True, cwd=cwd, timeout=600)


def run(out: Path, scene: Path, *extra, strace=None):
    sets = [a for item in OVERRIDES for a in ("--set", item)]
    return dragcell("run", scene, "--out", out, "--no-progress", *sets, *extra, strace=strace)


def contents(path) -> dict[str, np.ndarray]:
    out = {}
    with h5py.File(path, "r") as h5:
        h5.visititems(lambda n, o: out.__setitem__(n, o[()]) if isinstance(o, h5py.Dataset) else 0)
    return out


def assert_same(path, ref: dict, what: str) -> None:
    got = contents(path)
    assert got.keys() == ref.keys(), what
    for name in ref:
        np.testing.assert_array_equal(got[name], ref[name], err_msg=f"{what}: {name}")


def one_line(proc, *needles) -> str:
    err = proc.stderr.strip()
    assert "Traceback" not in err and len(err.splitlines()) == 1, err
    for needle in needles:
        assert needle in err, err
    return err


@pytest.fixture(scope="module")
def reference(tmp_path_factory, tiny_scene):
    """An uninterrupted run, and how many fsync calls it makes."""
    exe = _strace()
    out = tmp_path_factory.mktemp("ref") / "run.h5"
    log = out.with_name("calls.txt")
    done = run(out, tiny_scene, strace=[exe, "-f", "-qq", "-o", log, "-e", "trace=fsync"])
    assert done.returncode == 0, done.stderr
    fsyncs = sum(1 for line in log.read_text().splitlines() if "fsync(" in line)
    return exe, tiny_scene, contents(out), fsyncs


@pytest.mark.filterwarnings("ignore:.*not quasi-static")
class TestStorageErrors:
    @pytest.mark.parametrize(
        ("call", "error", "when", "says"),
        [
            ("pwrite64", "ENOSPC", 60, "no space left on device"),
            ("link", "EIO", 1, "input/output error"),
            pytest.param("fsync", "EIO", 3, "input/output error", marks=pytest.mark.slow),
            pytest.param("rename", "ENOSPC", 2, "no space left", marks=pytest.mark.slow),
            pytest.param("pwrite64", "EDQUOT", 200, "disk quota exceeded", marks=pytest.mark.slow),
        ],
    )
    def test_one_line_with_the_free_space_then_resume_identical(
        self, reference, tmp_path, call, error, when, says
    ):
        exe, scene, ref, _ = reference
        out = tmp_path / "run.h5"
        inject = ["-e", f"trace={call}", "-e", f"inject={call}:error={error}:when={when}"]
        failed = run(out, scene, strace=[exe, "-f", "-qq", "-o", os.devnull, *inject])
        assert failed.returncode == 1, failed.stderr  # the machine's fault, not the input's
        one_line(failed, f"{out}: {says}", "free in", "continue with --resume")
        assert not out.exists()
        resumed = run(out, scene, "--resume")
        assert resumed.returncode == 0, resumed.stderr
        assert not partial_path(out).exists() and not partial_dir(out).exists()
        assert_same(out, ref, f"{error} at {call} #{when}")

    def test_an_io_error_after_publication_is_not_a_failure_to_publish(self, reference, tmp_path):
        """The last fsync (of the folder, once the pieces are gone) fails: the run is complete
        under its name, and the warning says exactly that."""
        exe, scene, ref, fsyncs = reference
        out = tmp_path / "run.h5"
        inject = ["-e", "trace=fsync", "-e", f"inject=fsync:error=EIO:when={fsyncs}"]
        done = run(out, scene, strace=[exe, "-f", "-qq", "-o", os.devnull, *inject])
        assert done.returncode == 0, done.stderr
        assert f"wrote {out}" in done.stdout
        warning = [line for line in done.stderr.splitlines() if "warning" in line]
        assert len(warning) == 1 and "complete and published, but" in warning[0], done.stderr
        assert "Input/output error" in warning[0]
        assert_same(out, ref, "EIO at the last fsync")


@pytest.mark.filterwarnings("ignore:.*not quasi-static")
class TestKillBeforeTheFirstSegment:
    def test_a_kill_at_the_mkdir_of_the_pieces_resumes(self, reference, tmp_path):
        exe, scene, ref, _ = reference
        out = tmp_path / "run.h5"
        # -P: only the calls on that path, so the kill is the run's own mkdir of it
        kill = ["-P", partial_dir(out), "-e", "trace=mkdir", "-e", "inject=mkdir:signal=SIGKILL"]
        killed = run(out, scene, strace=[exe, "-f", "-qq", "-o", os.devnull, *kill])
        assert killed.returncode != 0, "the mkdir was not reached: nothing was tested"
        resumed = run(out, scene, "--resume")
        assert resumed.returncode == 0, resumed.stderr
        assert "starting it afresh" in resumed.stderr
        assert_same(out, ref, "kill at mkdir")


@pytest.mark.filterwarnings("ignore:.*not quasi-static")
class TestSecondWriter:
    def test_a_model_run_on_a_live_dem_run_is_refused_and_the_dem_run_publishes(
        self, tmp_path, tiny_scene
    ):
        out = tmp_path / "x.h5"
        live = subprocess.Popen(
            [*DRAGCELL, "run", tiny_scene, "--out", out, "--no-progress"]
            + ["--set", "run.displacement_cm=5"],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        try:
            deadline = time.monotonic() + 120
            while not (partial_dir(out) / "base.h5").exists():  # it holds the lock by then
                assert live.poll() is None and time.monotonic() < deadline, "no live run"
                time.sleep(0.05)
            model = [*DRAGCELL, "model", "--duration", "100", "--out", out]
            second = [  # both at once: the live run must still be running when they try
                subprocess.Popen([*model, *extra], stderr=subprocess.PIPE, text=True)
                for extra in ([], ["--force"])
            ]
            for proc in second:
                err = proc.communicate(timeout=300)[1]
                assert proc.returncode == 2, err
                one_line(
                    subprocess.CompletedProcess([], 2, "", err),
                    f"{out}: being written by another process (pid {live.pid})",
                )
            assert live.poll() is None, "the live run ended before the test: nothing was tested"
            stdout, stderr = live.communicate(timeout=600)
        finally:
            live.kill()
        assert live.returncode == 0, stderr
        assert f"wrote {out}" in stdout
        with h5py.File(out, "r") as h5:
            assert h5.attrs["source"] == "dem" and h5.attrs["complete"]
        assert sorted(p.name for p in tmp_path.iterdir()) == ["x.h5"]


class TestReadOnlyFolder:
    """As root no folder is read-only, so a read-only file system is injected there (EROFS
    at the first write, the mkdir of the output's lock directory); as a user, chmod."""

    @pytest.mark.parametrize("command", ["run", "model", "show", "sweep"])
    def test_one_line_and_exit_2(self, tmp_path, tiny_scene, command):
        folder = tmp_path / "ro"
        folder.mkdir()
        target = folder / {"run": "x.h5", "model": "x.h5", "show": "x.png", "sweep": "sw"}[command]
        argv = {
            "run": ["run", tiny_scene, "--no-progress"],
            "model": ["model", "--duration", "100"],
            "show": ["show", Path(__file__).parents[2] / "docs" / "missing.h5"],
            "sweep": ["sweep", Path(__file__).parents[2] / "scenes/sweeps/packing_quick.toml"],
        }[command]
        if command == "show":  # a real run to draw
            src = tmp_path / "src.h5"
            assert run(src, tiny_scene).returncode == 0
            argv = ["show", src]
        strace = None
        if os.geteuid() == 0:
            first = target if command == "sweep" else partial_dir(target)
            strace = [_strace(), "-f", "-qq", "-o", os.devnull, "-P", first]
            strace += ["-e", "trace=mkdir", "-e", "inject=mkdir:error=EROFS"]
        else:
            folder.chmod(0o555)
        try:
            proc = dragcell(*argv, "--out", target, strace=strace)
        finally:
            folder.chmod(0o755)
        assert proc.returncode == 2, proc.stderr
        one_line(proc, "dragcell: error:", str(folder))
        assert os.listdir(folder) == []
