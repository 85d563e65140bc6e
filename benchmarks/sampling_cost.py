"""What a finer sampling costs in the paper cell: step time with the sampler every m steps.

A sample reads the gauge, every body's position and velocity and the largest contact overlap
(``dem_cell.observers.monitored``, what the run's ``Sampler`` does before writing), so sampling
every 2 steps (0.0226 mm, what resolves the releases) instead of every 8 (the shipped 0.09 mm)
may cost more than the file space.  One prepared packing is driven 1.5 cm first (the medium in
front of the tracer compacts, as in ``dem_performance.py``), then blocks of steps with the
sampler at each period alternate in one process, so the machine's load changes hit every
period alike; the ratios to the unsampled step are the result.

    python benchmarks/sampling_cost.py [--steps 400] [--rounds 3] [--periods 2 4 8]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from dem_cell.loop import Simulation
from dem_cell.observers import monitored
from dem_cell.scene import load_scene


class _Sample:
    def __init__(self, period: int):
        self.period = period

    def __call__(self, sim: Simulation) -> None:
        monitored(sim)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=400, help="steps per block")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--periods", type=int, nargs="+", default=[2, 4, 8])
    args = ap.parse_args()
    scene = load_scene("paper", ["output.snapshot_interval_s=0"])
    sim = Simulation(scene)
    sim.run(round(0.015 / scene.speed / scene.solver.dt))  # 1.5 cm: compacted front
    times: dict[int, list[float]] = {0: [], **{p: [] for p in args.periods}}
    for _ in range(args.rounds):
        for period in times:
            observers = [_Sample(period)] if period else []
            t0 = time.process_time()
            sim.run(args.steps, observers)
            times[period].append((time.process_time() - t0) / args.steps)
    base = float(np.median(times[0]))
    print(f"paper cell, {scene.disks.count} disks, {args.rounds} rounds of {args.steps} steps")
    print("period [steps]\tsample every [mm]\tCPU ms/step (median)\tratio to unsampled")
    for period, ts in times.items():
        dx = "-" if not period else f"{1e3 * period * scene.solver.dt * scene.speed:.4g}"
        med = float(np.median(ts))
        print(f"{period or 'none'}\t{dx}\t{1e3 * med:.3f}\t{med / base:.3f}")


if __name__ == "__main__":
    main()
