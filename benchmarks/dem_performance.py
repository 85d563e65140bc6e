"""DEM throughput: steps/s, wall time per simulated second and per plate revolution, and the
share of wall time spent outside pymunk's ``space.step`` (observers, writer, Python loop).

Each scene is first driven over ``--warmup-cm`` of plate displacement (default 2 cm) so that
the medium in front of the tracer has compacted and the contact count is that of steady drag;
a fresh packing has almost no contacts and runs twice as fast.

Usage: python benchmarks/dem_performance.py [--steps 3000] [--warmup-cm 2]
Runs on one core (pymunk's solver is single-threaded here); about 4 minutes.
"""

from __future__ import annotations

import argparse
import time

from dem_cell.loop import Simulation
from dem_cell.observers import Sampler
from dem_cell.scene import load_scene

CELLS = {
    "paper (gamma 0.754)": [],
    "1500 disks (gamma 0.75)": [
        "cell.inner_radius_cm=8.5",
        "cell.outer_radius_cm=20.0",
        "disks.packing_fraction=0.75",
        "tracer.radius_cm=14.25",
        "pin.radius_cm=14.25",
    ],
    "demo (default.toml)": None,
}


class _Sink:
    def add_sample(self, **values):
        pass


def measure(overrides: list[str] | None, steps: int, warmup: float) -> dict:
    from pathlib import Path

    path = None if overrides is None else Path(__file__).parents[1] / "scenes" / "paper.toml"
    scene = load_scene(path, overrides or [])
    sim = Simulation(scene)
    sampler = Sampler(scene.steps(scene.output.sample_interval), _Sink())
    sim.run(int(warmup / scene.speed / scene.solver.dt), [sampler])  # reach steady drag
    inside = [0.0]
    step = sim.space.step

    def timed(dt):
        t0 = time.perf_counter()
        step(dt)
        inside[0] += time.perf_counter() - t0

    sim.space.step = timed
    t0 = time.perf_counter()
    sim.run(steps, [sampler])
    wall = time.perf_counter() - t0
    rate = steps / wall
    contacts = sim.reader.contacts().body_a.size
    return {
        "disks": scene.disks.count,
        "contacts": contacts,
        "steps_per_s": rate,
        "wall_per_sim_s": 1 / (rate * scene.solver.dt),
        "wall_per_rev_min": 1 / (rate * scene.solver.dt * scene.drive.frequency) / 60,
        "outside_step": 1 - inside[0] / wall,
        "dt": scene.solver.dt,
        "f": scene.drive.frequency,
        "iterations": scene.solver.iterations,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=3000)
    parser.add_argument("--warmup-cm", type=float, default=2.0)
    args = parser.parse_args()
    for name, overrides in CELLS.items():
        r = measure(overrides, args.steps, args.warmup_cm / 100)
        print(
            f"{name:26s} N={r['disks']:5d} contacts={r['contacts']:5d} "
            f"{r['steps_per_s']:7.0f} steps/s  "
            f"{r['wall_per_sim_s']:6.2f} s wall per sim s  "
            f"{r['wall_per_rev_min']:6.1f} min per revolution "
            f"(f={r['f']:g} Hz, dt={r['dt']:g} s, "
            f"{r['iterations']} it.)  outside space.step: {100 * r['outside_step']:.1f}%"
        )


if __name__ == "__main__":
    main()
