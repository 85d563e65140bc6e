"""Candidate DEM speedups, each as a ratio against the shipped setup from one warmed-up state.

The paper cell is driven over ``--warmup-cm`` (default 2 cm, steady drag), then every variant
continues from that same state for ``--steps`` steps, one after the other in one process, so
the ratios share the machine's load.  Variants:

- spatial index: pymunk's bounding-box tree (shipped) against its spatial hash at cell sizes of
  1, 1.5 and 2 mean diameters;
- sleeping (chipmunk's idle-body sleeping, the engine's way of doing less work far from the
  tracer and pin): idle below 1 % of the drive speed for 50 ms;
- chipmunk's threaded solver on 2 threads, and whether it reproduces itself bit for bit;
- no plate-friction constraints: not physics, the upper bound of what any cheaper substrate-
  friction scheme could save;
- reading the contact network: ``pymunk.batch`` against a Python loop over the arbiters.

Freezing idle disks (``solver.freeze_idle``) has its own benchmark, ``dem_freeze.py``: it
needs a settled frozen set and short alternating turns to be measured at the 1 % level.

Usage: python benchmarks/dem_speedups.py [--steps 1500] [--warmup-cm 2]   (~2-3 min, one core
but for the threaded variant)
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import pymunk

from dem_cell.loop import Simulation
from dem_cell.scene import load_scene
from dem_cell.timescales import mean_diameter

PAPER = Path(__file__).parents[1] / "scenes" / "paper.toml"


def rate(sim: Simulation, steps: int) -> float:
    """Steps per wall second of ``sim.run`` (lab-body update + ``space.step``)."""
    t0 = time.perf_counter()
    sim.run(steps)
    return steps / (time.perf_counter() - t0)


def python_contacts(sim: Simulation) -> int:
    """The contact network read arbiter by arbiter in Python (what pymunk.batch replaces)."""
    rows = []

    def add(arb: pymunk.Arbiter) -> None:
        cps = arb.contact_point_set
        a, b = arb.shapes
        rows.append(
            (
                id(a.body),
                id(b.body),
                *arb.total_impulse,
                *cps.normal,
                *(cps.points[0].point_a if cps.points else (0, 0)),
                cps.points[0].distance if cps.points else 0.0,
            )
        )

    for body in [*sim.disks, sim.tracer]:
        body.each_arbiter(add)  # each disk-disk contact twice, as a naive reader would
    return len(rows)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=1500)
    parser.add_argument("--warmup-cm", type=float, default=2.0)
    args = parser.parse_args()
    scene = load_scene(PAPER)
    warm = Simulation(scene)
    warm.run(int(args.warmup_cm / 100 / scene.speed / scene.solver.dt))
    state = warm.state()
    d = mean_diameter(scene)
    n = args.steps
    base = rate(Simulation(scene, state), n)
    print(
        f"paper cell, {scene.disks.count} disks, dt={scene.solver.dt:g} s, "
        f"{scene.solver.iterations} it.: "
        f"shipped (bounding-box tree) {base:.0f} steps/s",
        flush=True,
    )

    def report(label: str, value: float, extra: str = "") -> None:
        print(f"  {label:44s} {value:6.0f} steps/s  ratio {value / base:5.2f}x {extra}", flush=True)

    for cells in (1.0, 1.5, 2.0):
        sim = Simulation(scene, state)
        sim.space.use_spatial_hash(cells * d, 4 * scene.disks.count)
        report(f"spatial hash, cell {cells:g} d", rate(sim, n))
    sim = Simulation(scene, state)
    sim.space.sleep_time_threshold = 0.05
    sim.space.idle_speed_threshold = 0.01 * scene.speed
    value = rate(sim, n)
    asleep = sum(b.is_sleeping for b in sim.disks)
    report(
        "sleeping idle bodies", value, f"({asleep} of {scene.disks.count} disks asleep at the end)"
    )

    original = pymunk.Space
    try:
        pymunk.Space = lambda: original(threaded=True)  # what Simulation's builder calls
        finals = []
        for _ in range(2):
            sim = Simulation(scene, state)
            sim.space.threads = 2
            value = rate(sim, n)
            finals.append(sim.bodies().position.copy())
    finally:
        pymunk.Space = original
    same = np.array_equal(finals[0], finals[1])
    report(
        "threaded solver, 2 threads", value, f"(two runs bit-identical: {'yes' if same else 'no'})"
    )

    sim = Simulation(scene, state)
    sim.space.remove(
        *[c for c in sim.space.constraints if isinstance(c, pymunk.PivotJoint | pymunk.SimpleMotor)]
    )
    report("no plate-friction constraints (not physics)", rate(sim, n))

    sim = Simulation(scene, state)
    sim.run(10)
    reps = 20
    k = sim.reader.contacts().body_a.size
    batch = _time(sim.reader.contacts, reps)
    loop = _time(lambda: python_contacts(sim), reps)
    print(
        f"  contact network ({k} contacts): pymunk.batch {1e3 * batch:.2f} ms, Python loop "
        f"{1e3 * loop:.2f} ms per read: ratio {loop / batch:.1f}x; monitor's two-field read "
        f"{1e3 * _time(sim.reader.max_overlap, reps):.2f} ms",
        flush=True,
    )


def _time(func, reps: int) -> float:
    t0 = time.perf_counter()
    for _ in range(reps):
        func()
    return (time.perf_counter() - t0) / reps


if __name__ == "__main__":
    main()
