"""Sweep performance: parallel efficiency of 2 local workers vs 1, and the Dask per-task overhead.

1. Parallel efficiency.  The same sweep of ``--points`` real DEM points (the tiny cell of the
   tests, ``--displacement`` cm of drive each, all of equal cost) runs with 1 and with 2 local
   workers, best of ``--repeats``; efficiency = T1 / (2 T2) (target >= 90 %), wall times
   including the start of the sweep's LocalCluster.  The machine's own ceiling is measured
   alongside: a pure-Python busy loop in 1 and in 2 processes, whose ratio is what any 2-way
   parallel job can get right now (other users' load lowers it).
2. Per-task overhead.  ``--trivial`` cheap points (the spring-model stand-in, ~0.1 s of work)
   run with ``--workers 2`` (the sweep's own LocalCluster, its start and close included) and
   with ``--scheduler`` on a running LocalCluster (2 worker processes x 1 thread on
   127.0.0.1).  Overhead per task = (elapsed x workers - sum of the in-task wall times) /
   tasks: everything that is not the point's own work (scheduling, pickling, shipping the run file
   back, records and summary rewrites).  Also the bare Dask round trip of a no-op task.

Usage: python benchmarks/bench_sweep.py [--points 8] [--displacement 6] [--trivial 40]
       [--repeats 2]   (about 4 minutes on the 2-core development machine)
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import statistics
import tempfile
import time
from pathlib import Path

TINY = """\
[cell]
inner_radius_cm = 3.0
outer_radius_cm = 6.0
[disks]
packing_fraction = 0.70
[tracer]
radius_cm = 4.5
[pin]
radius_cm = 4.5
[drive]
frequency_hz = 0.01
[run]
displacement_cm = {displacement}
[output]
sample_interval_s = 0.01
snapshot_interval_s = 0.0
checkpoint_interval_s = 1.0
"""


def busy(n: int) -> float:
    """A fixed amount of pure-Python work; returns its wall time [s]."""
    t = time.perf_counter()
    x = 0
    for i in range(n):
        x += i * i % 7
    return time.perf_counter() - t


def machine_ceiling(n: int = 30_000_000) -> float:
    """T1 / (2 T2) of the busy loop: the best 2-way efficiency available right now."""
    t = time.perf_counter()
    busy(n)
    busy(n)
    t1 = time.perf_counter() - t
    with multiprocessing.get_context("forkserver").Pool(2) as pool:
        t = time.perf_counter()
        pool.map(busy, [n, n])
        t2 = time.perf_counter() - t
    return t1 / (2 * t2)


def write_sweep(root: Path, name: str, body: str) -> Path:
    path = root / f"{name}.toml"
    path.write_text(f'name = "{name}"\nbase = "tiny.toml"\n{body}')
    return path


def timed_sweep(path: Path, out: Path, **kw) -> tuple[float, list[float]]:
    from experiments.sweeps.execution import run_sweep
    from experiments.sweeps.file import load_sweep

    sweep = load_sweep(path)
    t = time.perf_counter()
    result = run_sweep(sweep, out, **kw)
    elapsed = time.perf_counter() - t
    if result.failed:
        raise SystemExit(f"{result.failed} points failed in {out}")
    inside = [
        json.loads((out / "points" / f"{p.id}.json").read_text())["wall_time_s"]
        for p in sweep.points
    ]
    return elapsed, inside


def efficiency(root: Path, points: int, repeats: int) -> dict:
    """Best-of-``repeats`` wall times of the sweep on 1 and on 2 workers, interleaved.

    The points are the same run (same seed and physics) with checkpoint intervals that differ
    by 1 %: equal cost, distinct ids.
    """
    intervals = ", ".join(f"{1 + 0.01 * k:.2f}" for k in range(points))
    path = write_sweep(root, "dem", f'[axes]\n"output.checkpoint_interval_s" = [{intervals}]\n')
    t1 = t2 = float("inf")
    for k in range(repeats):
        a, in1 = timed_sweep(path, root / f"w1-{k}", workers=1)
        b, in2 = timed_sweep(path, root / f"w2-{k}", workers=2)
        t1, t2 = min(t1, a), min(t2, b)
    return {
        "points": points,
        "repeats": repeats,
        "T1_s": t1,
        "T2_s": t2,
        "efficiency": t1 / (2 * t2),
        "point_s_1worker": statistics.median(in1),
        "point_s_2workers": statistics.median(in2),
        "speedup": t1 / t2,
    }


def overhead(root: Path, tasks: int) -> dict:
    import dask
    from distributed import Client, LocalCluster

    rates = ", ".join(f"{0.01 * (1 + k / tasks):.6g}" for k in range(tasks))
    path = write_sweep(root, "trivial", f'point = "model"\n[axes]\nrate = [{rates}]\n')
    local, local_in = timed_sweep(path, root / "local", workers=2)
    with dask.config.set({"distributed.scheduler.allowed-failures": 3}):
        with LocalCluster(
            n_workers=2,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address="127.0.0.1:0",
        ) as cluster:
            with Client(cluster.scheduler_address) as client:
                client.submit(abs, -1).result()  # warm up
                t = time.perf_counter()
                for k in range(50):
                    client.submit(abs, -k, pure=False).result()
                roundtrip = (time.perf_counter() - t) / 50
            dask_t, dask_in = timed_sweep(path, root / "dask", scheduler=cluster.scheduler_address)
    per = {
        name: (elapsed * 2 - sum(inside)) / tasks
        for name, elapsed, inside in (("local", local, local_in), ("dask", dask_t, dask_in))
    }
    return {
        "tasks": tasks,
        "task_work_s": statistics.median(dask_in),
        "local_elapsed_s": local,
        "dask_elapsed_s": dask_t,
        "overhead_per_task_local_s": per["local"],
        "overhead_per_task_dask_s": per["dask"],
        "dask_roundtrip_noop_s": roundtrip,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=8)
    ap.add_argument("--displacement", type=float, default=6.0, help="cm of drive per DEM point")
    ap.add_argument("--trivial", type=int, default=40)
    ap.add_argument("--repeats", type=int, default=2, help="best-of repeats of the DEM sweeps")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="bench-sweep-") as tmp:
        root = Path(tmp)
        (root / "tiny.toml").write_text(TINY.format(displacement=args.displacement))
        before = machine_ceiling()
        eff = efficiency(root, args.points, args.repeats)
        after = machine_ceiling()
        ovh = overhead(root, args.trivial)
    ceiling = 0.5 * (before + after)
    print(
        f"machine ceiling (busy loop, 2 processes vs 1): {100 * before:.0f}% before, "
        f"{100 * after:.0f}% after the DEM sweeps"
    )
    print(
        f"parallel efficiency, {eff['points']} DEM points, best of {eff['repeats']}: "
        f"T1 = {eff['T1_s']:.1f} s, T2 = {eff['T2_s']:.1f} s, speed-up {eff['speedup']:.2f}, "
        f"efficiency {100 * eff['efficiency']:.0f}% (target >= 90%); "
        f"{100 * eff['efficiency'] / ceiling:.0f}% of the machine ceiling; median point "
        f"{eff['point_s_1worker']:.2f} s alone, {eff['point_s_2workers']:.2f} s with 2 workers"
    )
    point = eff["point_s_1worker"]
    for name in ("local", "dask"):
        o = ovh[f"overhead_per_task_{name}_s"]
        print(
            f"{name:5s} overhead per task: {1e3 * o:.0f} ms ({100 * o / point:.1f}% of a "
            f"{point:.1f} s DEM point; {ovh['tasks']} tasks of ~{1e3 * ovh['task_work_s']:.0f}"
            f" ms work)"
        )
    print(f"bare Dask round trip of a no-op task: {1e3 * ovh['dask_roundtrip_noop_s']:.1f} ms")
    print(json.dumps({"machine_ceiling": ceiling, **eff, **ovh}))


if __name__ == "__main__":
    main()
