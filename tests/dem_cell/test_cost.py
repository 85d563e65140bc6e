import math

import pytest

from analysis.errors import InputError
from dem_cell.cost import (
    ANCHOR_ITERATIONS,
    THROUGHPUT_ANCHORS,
    iteration_factor,
    run_cost,
    run_steps,
    steps_per_second,
)


class TestStepsPerSecond:
    def test_reproduces_its_two_anchors(self):
        for disks, rate in THROUGHPUT_ANCHORS:
            assert steps_per_second(disks) == pytest.approx(rate, rel=1e-12)

    def test_power_law_between_them(self):
        # a power law maps the geometric mean of the disk counts to that of the rates
        (n1, r1), (n2, r2) = THROUGHPUT_ANCHORS
        assert steps_per_second(math.sqrt(n1 * n2)) == pytest.approx(math.sqrt(r1 * r2), rel=1e-12)

    def test_rejects_no_disks(self):
        with pytest.raises(InputError, match="disks"):
            steps_per_second(0)


class TestRunCost:
    def test_steps_by_hand(self, scene_factory):
        # tiny scene: v = 2 pi 0.01 Hz 0.045 m; 0.6 cm / (v 1 ms) = 2122.07 steps, in whole
        # samples of 0.01 s / 1 ms = 10 steps: 10 * round(212.207) = 2120
        scene = scene_factory()
        v = 2 * math.pi * 0.01 * 0.045
        assert 0.006 / (v * 1e-3) == pytest.approx(2122.07, abs=0.01)
        assert run_steps(scene) == 2120

    def test_steps_follow_displacement_and_dt(self, scene_factory):
        # 10x the displacement at half the step: 20x the steps, 20 per sample
        scene = scene_factory("run.displacement_cm=6.0", "solver.dt_s=0.0005")
        assert run_steps(scene) == 20 * round(0.06 / (2 * math.pi * 0.01 * 0.045 * 5e-4) / 20)

    def test_core_hours_by_hand(self, scene_factory):
        scene = scene_factory()
        cost = run_cost(scene)
        (n1, r1), (n2, r2) = THROUGHPUT_ANCHORS
        rate = r1 * (scene.disks.count / n1) ** (-math.log(r1 / r2) / math.log(n2 / n1))
        assert cost.disks == scene.disks.count
        assert cost.core_hours == pytest.approx(2120 / rate / 3600, rel=1e-12)


def test_examples():
    import doctest

    import dem_cell.cost

    result = doctest.testmod(dem_cell.cost)
    assert result.attempted > 0 and result.failed == 0


class TestIterationFactor:
    def test_the_anchors_iterations_cost_one(self):
        assert iteration_factor(ANCHOR_ITERATIONS) == 1.0

    def test_reproduces_the_measured_per_step_costs(self):
        # docs/accuracy.md (demo cell): CPU s per cm over steps per cm, relative to 20
        # iterations at 1 ms: 5 it. 0.45, 10 it. 0.62, 40 it. 3.47/2 = 1.74 (at 0.5 ms) and
        # 6.84/4 = 1.71 (at 0.25 ms).  The machine noise of those costs is ~+-5 % (two 40
        # iteration settings differ by 2 %), so a one-parameter model must meet each to 5 %.
        for iterations, measured in ((5, 0.45), (10, 0.62), (40, 1.74), (40, 1.71)):
            assert iteration_factor(iterations) == pytest.approx(measured, rel=0.05)

    def test_run_cost_divides_the_throughput_by_it(self, scene_factory):
        fast, slow = run_cost(scene_factory()), run_cost(scene_factory("solver.iterations=40"))
        assert slow.steps == fast.steps
        ratio = iteration_factor(40) / iteration_factor(20)
        assert slow.core_hours / fast.core_hours == pytest.approx(ratio, rel=1e-12)

    def test_rejects_no_iterations(self):
        with pytest.raises(InputError, match="iterations"):
            iteration_factor(0)
