"""Crash consistency: a run killed at any write resumes to exactly the uninterrupted run.

The kill is real: ``strace`` fault injection delivers SIGKILL to ``dragcell run`` on entry to
its N-th ``pwrite64`` (the syscall h5py writes with; ``strace -c`` shows no other data writes),
``rename`` (the commits) or ``link`` (the publication of ``RUN.h5``).  Every case is then
continued with ``dragcell run ... --resume`` and compared, dataset for dataset (series samples,
snapshots, cell, final checkpoint), with one uninterrupted run; the ``.part`` a kill leaves
behind must be readable and a prefix of that run.  CI sets ``DRAGCELL_REQUIRE_STRACE=1`` so
that a missing or non-working strace fails instead of skipping.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest

from analysis.readers import read_series
from analysis.runfile import partial_dir, partial_path

#: On the tiny scene: a write-heavy run, ~460 pwrite64, 4 pieces, snapshots inside and across.
OVERRIDES = [
    "output.snapshot_interval_s=0.2",
    "output.checkpoint_interval_s=0.3",
    "run.displacement_cm=0.3",
]
DRAGCELL = [sys.executable, "-m", "dragcell.cli"]


def _need_strace() -> str:
    exe = shutil.which("strace")
    ok = (
        exe is not None
        and subprocess.run(
            [
                exe,
                "-f",
                "-o",
                os.devnull,
                "-e",
                "trace=write",
                "-e",
                "inject=write:signal=SIGKILL",
                "echo",
            ],
            capture_output=True,
        ).returncode
        != 0
    )
    if not ok:
        reason = "strace with fault injection is not available (Debian package strace)"
        if os.environ.get("DRAGCELL_REQUIRE_STRACE"):
            pytest.fail(reason + ", and DRAGCELL_REQUIRE_STRACE is set")
        pytest.skip(reason)
    return exe


def _run(
    out: Path, scene: Path, overrides: list[str], *extra: str, strace: list[str] | None = None
):
    args = [
        *(strace or []),
        *DRAGCELL,
        "run",
        str(scene),
        "--out",
        str(out),
        "--no-progress",
        *extra,
    ]
    for item in overrides:
        args += ["--set", item]
    return subprocess.run(args, capture_output=True, text=True, cwd=out.parent)


def contents(path) -> dict[str, np.ndarray]:
    out = {}
    with h5py.File(path, "r") as h5:
        h5.visititems(
            lambda n, o: out.__setitem__(n, o[()]) if isinstance(o, h5py.Dataset) else None
        )
    return out


@pytest.fixture(scope="module")
def reference(tmp_path_factory, tiny_scene):
    """An uninterrupted run and how many of each traced syscall it makes."""
    exe = _need_strace()
    path = tmp_path_factory.mktemp("ref") / "run.h5"
    log = path.with_name("calls.txt")
    done = _run(
        path,
        tiny_scene,
        OVERRIDES,
        strace=[exe, "-f", "-qq", "-o", str(log), "-e", "trace=pwrite64,rename,link"],
    )
    assert done.returncode == 0, done.stderr
    calls = [line.split("(")[0].split()[-1] for line in log.read_text().splitlines()]
    counts = {name: calls.count(name) for name in ("pwrite64", "rename", "link")}
    return (exe, tiny_scene, OVERRIDES), contents(path), counts


def _kill_and_resume(tmp_path: Path, tool: tuple, syscall: str, when: int, ref: dict) -> None:
    exe, scene, overrides = tool
    out = tmp_path / f"{syscall}-{when}" / "run.h5"
    out.parent.mkdir()
    inject = f"inject={syscall}:signal=SIGKILL:when={when}"
    killed = _run(
        out,
        scene,
        overrides,
        strace=[exe, "-f", "-o", os.devnull, "-e", f"trace={syscall}", "-e", inject],
    )
    assert killed.returncode != 0, f"{syscall} #{when} was not reached: nothing was tested"
    head = partial_path(out)
    if head.exists() and not out.exists():  # what is left is readable: a prefix of the run
        with h5py.File(head, "r") as h5:
            force, count = h5["series/force"][()], h5["snapshots"].attrs["count"]
            assert not h5.attrs["complete"] and len(h5["snapshots"]) == count
        np.testing.assert_array_equal(force, ref["series/force"][: force.size])
        if force.size >= 16:
            with pytest.warns(UserWarning, match="incomplete"):
                assert read_series(head).time.size == force.size
    resumed = _run(out, scene, overrides, "--resume")
    assert resumed.returncode == 0, f"{syscall} #{when}: {resumed.stderr}"
    assert not head.exists() and not partial_dir(out).exists()
    got = contents(out)
    assert got.keys() == ref.keys(), f"{syscall} #{when}"
    for name in ref:
        np.testing.assert_array_equal(got[name], ref[name], err_msg=f"{syscall} #{when}: {name}")


def _spread(total: int, k: int) -> list[int]:
    return sorted({int(round(x)) for x in np.linspace(1, total, k)})


@pytest.mark.filterwarnings("ignore:.*not quasi-static")
class TestKillAtAnyWrite:
    def test_kills_at_a_spread_of_writes_and_commits_resume_identically(self, reference, tmp_path):
        exe, ref, counts = reference
        assert counts["pwrite64"] > 100 and counts["rename"] >= 5 and counts["link"] == 1
        # the first and last write, three between, the first and last commit and the
        # publication; every tenth write and every commit are the slow test's
        cases = [("pwrite64", n) for n in _spread(counts["pwrite64"], 5)]
        cases += [("rename", n) for n in _spread(counts["rename"], 2)] + [("link", 1)]
        for syscall, when in cases:
            _kill_and_resume(tmp_path, exe, syscall, when, ref)

    @pytest.mark.slow
    def test_kills_at_every_tenth_write_and_every_commit_resume_identically(
        self, reference, tmp_path
    ):
        exe, ref, counts = reference
        cases = [("pwrite64", n) for n in range(1, counts["pwrite64"] + 1, 10)]
        cases += [("rename", n) for n in range(1, counts["rename"] + 1)]
        for syscall, when in cases:
            _kill_and_resume(tmp_path, exe, syscall, when, ref)
