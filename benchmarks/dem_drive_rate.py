"""Wall time per centimetre of drive in the paper cell: today's settings against the shipped ones.

"Before" is the paper cell as shipped until the rate study (``docs/rate.md``): f = 1 mHz, a
40 g gauge moving mass, a sample every 20 ms.  "After" is ``scenes/paper.toml`` as shipped now.
The same prepared packing is driven ``--warmup-cm`` (steady drag) at each setting's own rate
(a state is tied to its rate: the step count sets the plate angle); then the two runs continue
``--steps`` steps each, in alternation (``--rounds`` times) in this one process, so the ratio
shares the machine's load.  Printed: steps/s, wall seconds per
cm of plate displacement at the tracer, minutes per revolution, and the ratio of the medians.

Usage: python benchmarks/dem_drive_rate.py [--steps 2000] [--rounds 3] [--warmup-cm 2]
(one core, ~4 min: the 1 mHz warm-up is most of it).
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

from dem_cell.loop import Simulation
from dem_cell.observers import Sampler
from dem_cell.scene import load_scene

PAPER = Path(__file__).parents[1] / "scenes" / "paper.toml"
BEFORE = [
    "drive.frequency_hz=0.001",
    "gauge.moving_mass_g=40",
    "output.sample_interval_s=0.02",
    "friction.substrate=0.3",
    "output.sample_displacement_mm=0",
]


class _Sink:
    def add_sample(self, **values):
        pass


def timed(sim: Simulation, sampler: Sampler, steps: int) -> float:
    """Wall seconds of ``steps`` more steps of ``sim`` with its sampler."""
    t0 = time.perf_counter()
    sim.run(steps, [sampler])
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--warmup-cm", type=float, default=2.0)
    args = ap.parse_args()
    after = load_scene(PAPER)
    scenes = {
        "before (1 mHz, 40 g gauge)": load_scene(PAPER, BEFORE),
        f"after (paper.toml, {1e3 * after.drive.frequency:g} mHz)": after,
    }
    runs = {}
    for name, scene in scenes.items():
        sim = Simulation(scene)
        sampler = Sampler(scene.steps(scene.output.sample_interval), _Sink())
        sim.run(int(args.warmup_cm / 100 / (scene.speed * scene.solver.dt)), [sampler])
        runs[name] = (sim, sampler)
    walls: dict[str, list[float]] = {k: [] for k in scenes}
    for _ in range(args.rounds):
        for name, (sim, sampler) in runs.items():
            walls[name].append(timed(sim, sampler, args.steps))
    per_cm = {}
    for name, scene in scenes.items():
        wall = statistics.median(walls[name]) / args.steps  # s per step
        per_cm[name] = wall / (scene.speed * scene.solver.dt) / 100
        rev = wall / (scene.drive.frequency * scene.solver.dt) / 60
        print(
            f"{name:32s} {1 / wall:6.0f} steps/s  {per_cm[name]:7.2f} s wall per cm  "
            f"{rev:6.1f} min per revolution  (rounds: "
            + ", ".join(f"{args.steps / w:.0f}" for w in walls[name])
            + " steps/s)"
        )
    before, now = per_cm.values()
    print(f"wall time per cm of drive: {before / now:.1f}x lower after")


if __name__ == "__main__":
    main()
