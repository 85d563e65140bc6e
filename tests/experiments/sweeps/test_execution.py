"""The sweep coordinator's lifetime: killed, it leaves no process behind; alive, it owns DIR.

``dragcell sweep`` runs here as a real process in a session of its own, so every process it
starts (fork server, resource tracker, workers) is found by its session id in ``/proc`` and
the test can clean up whatever survives.  The points wait in ``sweep_points.held`` while the
file ``hold`` exists, so the coordinator is killed with points in flight.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

import dem_cell
from dragcell.cli import main
from experiments.sweeps.execution import run_sweep
from experiments.sweeps.file import load_sweep
from experiments.sweeps.layout import read_summary

pytestmark = pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc")

HELD = (
    'point = "sweep_points:held"\n[set]\n"run.displacement_cm" = 5.0\n'
    "[axes]\nrate = [0.01, 0.02, 0.03]\n"
)
#: Seconds to wait for the coordinator's start-up (imports, fork server) on a loaded machine.
START_S = 120
#: Seconds a killed coordinator's processes may take to exit: the watch is a pidfd, so at once,
#: but a loaded machine may be slow to schedule them; orphans without the watch never exit.
EXIT_S = 60


def session(sid: int) -> list[int]:
    """Pids of the living (not zombie) processes of session ``sid``."""
    pids = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except (OSError, IndexError):  # gone meanwhile
            continue
        if int(fields[3]) == sid and fields[0] not in "ZX":
            pids.append(int(stat.parent.name))
    return pids


def describe(pids: list[int]) -> str:
    """State and command line of each pid, for a failure message."""
    out = []
    for pid in pids:
        try:
            state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
            cmd = Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ")[:120]
        except OSError:
            continue
        out.append(f"{pid} {state} {cmd.decode(errors='replace')}")
    return "; ".join(out)


def wait_for(predicate, timeout: float) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return True
        time.sleep(0.1)
    return predicate()


class Sweeps:
    """``dragcell sweep`` processes (2 workers) on one held sweep, each in its own session."""

    def __init__(self, tmp_path: Path, path: Path):
        self.tmp, self.path, self.procs = tmp_path, path, []
        root = Path(dem_cell.__file__).resolve().parents[1]
        # a temporary directory of their own, removed by cleanup(): a SIGKILLed coordinator
        # cannot remove the one its process pool makes (multiprocessing's pymp-*).  Not in
        # tmp_path: the fork server's socket path there would be too long for AF_UNIX.
        self.tmpdir = tempfile.mkdtemp(prefix="dragcell-test-")
        self.env = {
            **os.environ,
            "TMPDIR": self.tmpdir,
            "PYTHONPATH": os.pathsep.join(
                [str(root), str(Path(__file__).parent), os.environ.get("PYTHONPATH", "")]
            ),
        }

    def spawn(self) -> subprocess.Popen:
        proc = subprocess.Popen(
            [
                sys.executable,
                "-m",
                "dragcell.cli",
                "sweep",
                str(self.path),
                "--out",
                str(self.tmp / "out"),
                "--workers",
                "2",
            ],
            cwd=self.tmp,
            env=self.env,
            start_new_session=True,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        self.procs.append(proc)
        return proc

    def start(self) -> subprocess.Popen:
        """Spawn one and wait until two of its points are in flight."""
        proc = self.spawn()
        assert wait_for(lambda: len(list(self.tmp.glob("started-*"))) == 2, START_S), (
            proc.stderr.read() if proc.poll() is not None else "no point started"
        )
        return proc

    def cleanup(self) -> None:
        for proc in self.procs:  # whatever a test left alive
            for pid in session(proc.pid):
                os.kill(pid, signal.SIGKILL)
            proc.kill()
            proc.communicate()
        shutil.rmtree(self.tmpdir, ignore_errors=True)


@pytest.fixture
def sweeps(sweep_file, tmp_path):
    path = sweep_file(HELD)
    (tmp_path / "hold").write_text("")
    made = Sweeps(tmp_path, path)
    yield made
    made.cleanup()


class TestKilledCoordinator:
    def test_sigkill_leaves_no_worker_fork_server_or_tracker(self, sweeps, tmp_path):
        proc = sweeps.start()
        workers = {int(p.read_text()) for p in tmp_path.glob("started-*")}
        assert workers <= set(session(proc.pid)) and len(session(proc.pid)) >= 4
        proc.kill()
        proc.wait()
        assert wait_for(lambda: not session(proc.pid), EXIT_S), (
            f"alive after the coordinator's SIGKILL: {describe(session(proc.pid))}"
        )
        rows = {r["point"]: r["status"] for r in read_summary(tmp_path / "out" / "summary.csv")}
        assert sorted(rows.values()) == ["pending", "running", "running"]  # stale, until ...
        (tmp_path / "hold").unlink()
        # one worker: what is under test is which points the next run takes, not how many
        # processes run them
        result = run_sweep(load_sweep(tmp_path / "sweep.toml"), tmp_path / "out")
        assert (result.ok, result.skipped) == (3, 0)  # ... the next run: not finished
        rows = read_summary(tmp_path / "out" / "summary.csv")
        assert {r["status"] for r in rows} == {"ok"}

    def test_a_second_sweep_is_refused_then_sigterm_stops_everything(self, sweeps, tmp_path):
        # one start-up for two promises (they are slow on a loaded machine): while it runs,
        # a second sweep into its directory is refused at once; then it is terminated
        proc = sweeps.start()
        second = sweeps.spawn()
        _, err = second.communicate(timeout=START_S)  # without the lock it would wait on hold
        assert second.returncode == 2
        assert err.count("\n") == 1 and err.startswith("dragcell: error: --out ")
        assert "another sweep is running into it" in err and f"pid {proc.pid}" in err
        assert proc.poll() is None  # the first sweep goes on
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=EXIT_S)
        assert proc.returncode == 128 + signal.SIGTERM
        assert "terminated" in err and "Traceback" not in err
        assert wait_for(lambda: not session(proc.pid), EXIT_S), (
            f"alive after the coordinator's SIGTERM: {describe(session(proc.pid))}"
        )
        rows = read_summary(tmp_path / "out" / "summary.csv")
        assert {r["status"] for r in rows} == {"pending"}


class TestProgressInALog:
    def test_one_line_per_finished_point_and_exit_1_with_failures(
        self, sweep_file, tmp_path, capsys
    ):
        # the exit status and summary of a sweep with a failure are checked here too, on the
        # same run (--no-progress, which prints nothing: test_sweep_commands.py)
        path = sweep_file(
            'point = "sweep_points:fail_fast_drive"\n[set]\n'
            '"run.displacement_cm" = 5.0\n[axes]\nrate = [0.01, 0.04]\n'
        )
        assert main(["sweep", str(path), "--out", str(tmp_path / "out"), "--workers", "1"]) == 1
        out, err = capsys.readouterr()
        assert "1 failed" in out and "failed: rate0.04_r0" in out
        assert "\r" not in err
        lines = [ln for ln in err.splitlines() if ln.startswith("sweep: ")]
        assert len(lines) == 2
        assert lines[0].startswith("sweep: rate0.01_r0 ok in ")
        assert "(1/2 points done" in lines[0]
        assert lines[1].startswith("sweep: rate0.04_r0 failed in ")
        assert lines[1].endswith("deliberate failure at f = 0.04 Hz")
