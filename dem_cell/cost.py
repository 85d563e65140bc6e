"""What a DEM run will cost, estimated before it runs: steps from the scene, speed from a model.

The step count is exact (the runner's own rule); the speed is a power law of the disk count
through two measured throughputs, scaled by the solver iterations per step, so the wall time is
an estimate -- the machine's load and the contact count (it grows with the packing fraction)
move it too.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from analysis.errors import require

from .sections import Scene

#: Measured single-core throughputs, (disks, steps/s), of the shipped solver settings (dt 1 ms,
#: 20 iterations) in steady drag: ``benchmarks/dem_performance.py``, table in
#: ``docs/dem_cell.md`` ("Performance"): the demo cell (524 disks) ran ~1000 steps/s (994 on a
#: loaded machine), the paper cell (2443 disks) ~200 (178-244 over three runs).
THROUGHPUT_ANCHORS = ((524, 1000.0), (2443, 200.0))
#: The anchors' solver iterations per step [-].
ANCHOR_ITERATIONS = 20
#: Work per step outside the contact solver, in solver iterations [-]: the cost of a step is
#: ``ITERATION_OFFSET + iterations`` of them.  Fitted to the demo cell's accuracy study
#: (``docs/accuracy.md``, CPU s per cm divided by the steps per cm): relative per-step costs
#: 0.45, 0.62, 1.00 and 1.71-1.74 at 5, 10, 20 and 40 iterations, which this offset gives as
#: 0.45, 0.63, 1.00 and 1.73; assumed to carry over to other disk counts.
ITERATION_OFFSET = 7.26


@dataclass(frozen=True)
class RunCost:
    """Estimated cost of one DEM run on one core.

    Attributes
    ----------
    steps : int
        Time steps the runner will take [-] (exact, from the scene).
    disks : int
        Medium disks in the scene [-].
    steps_per_second : float
        Modelled single-core throughput at that disk count and iteration count [1/s] (an
        estimate).
    core_hours : float
        steps / steps_per_second / 3600 [h] (an estimate; packing preparation and I/O are not
        counted).
    """

    steps: int
    disks: int
    steps_per_second: float
    core_hours: float


def steps_per_second(disks: float) -> float:
    """Modelled single-core DEM throughput at ``disks`` disks [steps/s], an estimate.

    Parameters
    ----------
    disks : float
        Number of medium disks [-], > 0.

    Returns
    -------
    float
        Steps per second [1/s]: the power law through the two ``THROUGHPUT_ANCHORS``,
        r(N) = r1 (N / N1)^(-q) with q = ln(r1/r2) / ln(N2/N1) (~1.04: the cost per step grows
        a little faster than the disk count).  Outside 524 .. 2443 disks it is an extrapolation.

    Examples
    --------
    >>> round(steps_per_second(2443), 6), round(steps_per_second(524), 6)
    (200.0, 1000.0)
    """
    require(disks > 0, f"disks = {disks!r} must be > 0")
    (n1, r1), (n2, r2) = THROUGHPUT_ANCHORS
    q = math.log(r1 / r2) / math.log(n2 / n1)
    return r1 * (disks / n1) ** (-q)


def iteration_factor(iterations: int) -> float:
    """Cost of a step at ``iterations`` solver iterations over one at the anchors' 20 [-].

    Examples
    --------
    >>> iteration_factor(20), round(iteration_factor(5), 3), round(iteration_factor(40), 3)
    (1.0, 0.45, 1.734)
    """
    require(iterations >= 1, f"iterations = {iterations!r} must be >= 1")
    return (ITERATION_OFFSET + iterations) / (ITERATION_OFFSET + ANCHOR_ITERATIONS)


def run_steps(scene: Scene) -> int:
    """Time steps a run of ``scene`` takes [-]: :func:`dem_cell.runner.total_steps`.

    The run length ``scene.duration`` (displacement / v, or revolutions / f) in steps of
    ``scene.solver.dt``, rounded to a whole number of force samples, at least 16 samples.
    """
    from .runner import total_steps

    return total_steps(scene)


def run_cost(scene: Scene) -> RunCost:
    """Estimate the single-core cost of running ``scene`` (steps exact, wall time modelled).

    Parameters
    ----------
    scene : Scene
        The validated scene.

    Returns
    -------
    RunCost
        Steps [-], disks [-], modelled steps/s [1/s] and core-hours [h]: the throughput of
        :func:`steps_per_second` divided by :func:`iteration_factor` of the scene's solver.
    """
    steps = run_steps(scene)
    rate = steps_per_second(scene.disks.count) / iteration_factor(scene.solver.iterations)
    return RunCost(steps, scene.disks.count, rate, steps / rate / 3600.0)
