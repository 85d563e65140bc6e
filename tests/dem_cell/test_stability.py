"""Both sides of the stability boundaries of docs/stability.md (benchmarks/stability_map.py).

Gauge: ``load_scene`` admits omega*dt <= 0.5 and refuses beyond with a safe dt; past that check
(``dataclasses.replace``) an undamped gauge integrates stably below omega*dt = 2 (semi-implicit
Euler) and blows up above it, which the run's monitor stops naming omega*dt and a safe dt.
Contacts: the overlap monitor stops a run whose overlap exceeds ``solver.max_overlap_fraction``
and keeps the series up to the last checkpoint readable; a limit just above the run's largest
overlap lets the same run finish.
"""

from __future__ import annotations

import dataclasses
import math
import warnings

import numpy as np
import pytest

from analysis.readers import read_series
from analysis.runfile import partial_path
from dem_cell.loop import Simulation, initial_state
from dem_cell.observers import check
from dem_cell.runner import run_scene
from dem_cell.scene import InstabilityError, SceneError, load_scene


def _dt_for(scene, omega_dt: float) -> float:
    return omega_dt / (2 * math.pi * scene.gauge_resonance)


class _Monitor:
    period = 5

    def __call__(self, sim):
        _, stretch = sim.gauge_reading()
        b = sim.bodies()
        c = sim.reader.contacts()
        ov = float(c.overlap.max()) if c.overlap.size else 0.0
        check(sim, b.position, ov, stretch, 0.0)


def _rung(scene, base):
    """Simulation of ``scene`` from ``base``'s packing with the tracer 0.1 mm off rest."""
    state = initial_state(base)
    pos = state.position.copy()
    pos[-1, 1] += 1e-4
    return Simulation(scene, dataclasses.replace(state, position=pos))


class TestGaugeBoundary:
    def test_load_scene_admits_omega_dt_just_below_half(self, scene_factory):
        base = scene_factory()
        scene = scene_factory(f"solver.dt_s={_dt_for(base, 0.49):.6g}")
        _rung(scene, base).run(200, [_Monitor()])  # runs clean

    def test_load_scene_refuses_just_above_half_with_a_safe_dt(self, scene_factory):
        base = scene_factory()
        with pytest.raises(
            SceneError,
            match=r"too large for the gauge .* omega\*dt = 0.51 > 0.5"
            r"\); use solver.dt_s <=",
        ):
            scene_factory(f"solver.dt_s={_dt_for(base, 0.51):.6g}")

    @pytest.mark.parametrize("omega_dt", [1.8, 2.2])
    def test_undamped_gauge_past_the_check(self, scene_factory, omega_dt):
        base = scene_factory()
        k = 1e5  # omega = 1.56e3 rad/s: dt ~ 1.2-1.4 ms, keeps the plate check irrelevant
        gauge = dataclasses.replace(base.gauge, stiffness=k, damping_ratio=0.0)
        soft = dataclasses.replace(base, gauge=gauge)
        solver = dataclasses.replace(soft.solver, dt=_dt_for(soft, omega_dt))
        scene = dataclasses.replace(soft, solver=solver)
        sim = _rung(scene, base)
        if omega_dt < 2:
            sim.run(400, [_Monitor()])  # bounded oscillation, the monitors stay quiet
            assert abs(sim.gauge_reading()[1]) < 2e-4
        else:
            with pytest.raises(
                InstabilityError,
                match=r"integrated unstably \(omega\*dt = 2.20"
                r" > 0.5\); use solver.dt_s <= ",
            ):
                sim.run(400, [_Monitor()])


@pytest.fixture(scope="module")
def clean(tiny_scene, tmp_path_factory):
    """One clean run of the boundary tests' scene, and its largest overlap [m]."""
    path = run_scene(
        load_scene(tiny_scene, ["run.displacement_cm=0.3", "output.checkpoint_interval_s=0.05"]),
        tmp_path_factory.mktemp("ov") / "clean.h5",
    )
    return path, float(read_series(path).extra["max_overlap"].max())


class TestOverlapBoundary:
    def test_just_inside_runs_clean(self, clean, scene_factory, tmp_path):
        _, largest = clean
        d = scene_factory().disks.diameters[0]
        scene = scene_factory(
            "run.displacement_cm=0.3",
            "output.checkpoint_interval_s=0.05",
            f"solver.max_overlap_fraction={1.05 * largest / d:.6g}",
        )
        run_scene(scene, tmp_path / "in.h5")

    def test_just_outside_stops_with_cause_and_readable_data(self, clean, scene_factory, tmp_path):
        _, largest = clean
        d = scene_factory().disks.diameters[0]
        scene = scene_factory(
            "run.displacement_cm=0.3",
            "output.checkpoint_interval_s=0.05",
            f"solver.max_overlap_fraction={0.95 * largest / d:.6g}",
        )
        with pytest.raises(
            InstabilityError,
            match=r"overlap .* > solver.max_overlap_fraction"
            r" .*; try solver.dt_s = .* or solver"
            r".iterations = 40",
        ):
            run_scene(scene, tmp_path / "out.h5")
        s = read_series(partial_path(tmp_path / "out.h5"))
        assert s.force.size > 0 and np.all(np.isfinite(s.force))
        assert s.extra["max_overlap"].max() <= 0.95 * largest


class TestIterationBoundary:
    """Dense demo cell (gamma 0.80), heavy gauge (400 g) so dt = 10 ms is admitted: with one
    solver iteration the overlaps grow past 5 % of a diameter within ~2.5 s (measured 6.4 %),
    with 20 they stay at ~2.4 % over 1 cm of drive (benchmarks/stability_map.py, docs)."""

    # at the demo cell's rate when the map was made (2.5 mHz): dt = 10 ms keeps the plate's
    # step at the outer ring below 1 % of a small diameter only that slowly
    BASE = [
        "disks.packing_fraction=0.8",
        "gauge.moving_mass_g=400",
        "solver.dt_s=1e-2",
        "drive.frequency_hz=0.0025",
        "run.displacement_cm=1",
        "output.snapshot_interval_s=0",
        "output.checkpoint_interval_s=0.5",
        "output.sample_interval_s=0.02",
    ]

    def test_twenty_iterations_run_clean(self, tmp_path):
        run_scene(load_scene(None, [*self.BASE, "solver.iterations=20"]), tmp_path / "in.h5")

    def test_one_iteration_is_stopped_with_cause_and_readable_data(self, tmp_path):
        scene = load_scene(None, [*self.BASE, "solver.iterations=1"])
        with pytest.raises(
            InstabilityError,
            match=r"overlap .* small diameters > solver"
            r".max_overlap_fraction = 0.05; try solver"
            r".dt_s = 0.005 or solver.iterations = 2",
        ):
            run_scene(scene, tmp_path / "out.h5")
        s = read_series(partial_path(tmp_path / "out.h5"))
        assert s.time.size > 0 and s.extra["max_overlap"].max() <= 0.05 * scene.disks.diameters[0]


class TestPaperCellBoundaries:
    """The paper cell's checks on both sides (docs/stability.md, its design): each failure
    mode of the map has the one-line refusal that fires before it, at numbers by hand.

    Paper cell: tracer 0.97 g (1200 kg/m^3 x 6.6 mm x pi (6.25 mm)^2) + 4 g on 1000 N/m,
    omega0 = sqrt(1000 / 4.97e-3) = 448.6 rad/s; plate edge speed 2 pi 0.01 Hz 0.254 m.
    """

    @staticmethod
    def _both_sides(name, value, overrides=(), match="", fmt=".6g"):
        load_scene("paper", [*overrides, f"{name}={value * 0.98:{fmt}}"])
        with pytest.raises(SceneError, match=match) as err:
            load_scene("paper", [*overrides, f"{name}={value * 1.02:{fmt}}"])
        assert "\n" not in str(err.value)

    def test_gauge_step_at_the_shipped_gauge(self):
        # omega0 dt <= 0.5: dt <= 1.115 ms
        self._both_sides("solver.dt_s", 0.5 / 448.6, match=r"omega\*dt = 0.51 > 0.5")

    def test_gauge_step_with_the_40_g_gauge(self):
        # 40.97 g: omega0 = 156.2 rad/s, dt <= 3.20 ms
        self._both_sides(
            "solver.dt_s", 0.5 / 156.2, ["gauge.moving_mass_g=40"], match="too large for the gauge"
        )

    def test_gauge_stiffness_at_the_shipped_step(self):
        # dt = 1 ms: omega0 <= 500 rad/s, k <= 500^2 x 4.97e-3 kg = 1242 N/m
        self._both_sides(
            "gauge.stiffness_N_per_m", 500**2 * 4.97e-3, match="too large for the gauge"
        )

    def test_plate_step_with_a_gauge_that_allows_it(self):
        # a 400 g gauge admits dt <= 10 ms; the plate then binds: 0.01 small diameters per
        # step at the outer ring, dt <= 0.01 x 7.44 mm / (2 pi 0.01 Hz 0.254 m) = 4.66 ms
        self._both_sides(
            "solver.dt_s",
            0.01 * 7.44e-3 / (2 * math.pi * 0.01 * 0.254),
            ["gauge.moving_mass_g=400"],
            match=r"small diameters per step at the outer ring \(> 0.01\)",
        )

    @pytest.mark.parametrize(
        "gamma, iterations, warns",
        [(0.78, 4, True), (0.78, 5, False), (0.77, 1, False), (0.8, 1, True)],
    )
    def test_few_iterations_in_a_dense_packing_warn(self, gamma, iterations, warns):
        # the map's boundary (docs/stability.md): gamma >= 0.78 with < 5 iterations leaves
        # 3-5 % overlaps at 1 ms; one side warns in one line, the other is silent
        overrides = [f"disks.packing_fraction={gamma}", f"solver.iterations={iterations}"]
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            load_scene("paper", overrides)
        said = [str(w.message) for w in caught if "solver.iterations" in str(w.message)]
        assert bool(said) == warns, said
        assert all("\n" not in m and "use solver.iterations >= 5" in m for m in said)

    def test_packing_fraction_up_to_the_preparations_ceiling(self):
        # MAX_PACKING_FRACTION = 0.80: every seed tried prepares there; 0.805-0.81 only some
        load_scene("paper", ["disks.packing_fraction=0.8"])
        with pytest.raises(SceneError, match=r"disks.packing_fraction.*0\.8"):
            load_scene("paper", ["disks.packing_fraction=0.81"])


class _Largest:
    """Observer keeping the largest contact overlap seen [m] (every 5 steps, as _Monitor)."""

    period = 5

    def __init__(self):
        self.largest = 0.0

    def __call__(self, sim):
        c = sim.reader.contacts()
        self.largest = max(self.largest, float(c.overlap.max()) if c.overlap.size else 0.0)


@pytest.fixture(scope="module")
def packing():
    """The paper cell at gamma 0.78, one iteration: scene, packing, largest free overlap [m]."""
    base = load_scene("paper", ["disks.packing_fraction=0.78", "solver.iterations=1"])
    state = initial_state(base)
    free = _Largest()
    scene = dataclasses.replace(
        base, solver=dataclasses.replace(base.solver, max_overlap_fraction=1.0)
    )
    Simulation(scene, state).run(600, [free])
    return base, state, free.largest


@pytest.mark.slow
class TestPaperCellOverlapBoundary:
    """The overlap monitor on both sides in the paper cell, where the map puts its boundary:
    gamma = 0.78 with one solver iteration at dt = 1 ms, overlaps of 3-5 % of a small diameter
    within 1 cm (docs/stability.md).  From one prepared packing, the same 600 steps (0.68 cm)
    stop with the monitor's one-line cause when its limit is 5 % below the largest overlap they
    reach, and run through when it is 5 % above (the run is deterministic, so the largest
    overlap of the free run is the one the limited runs meet)."""

    def _limited(self, packing, factor):
        base, state, largest = packing
        limit = factor * largest / base.disks.diameters[0]
        scene = dataclasses.replace(
            base, solver=dataclasses.replace(base.solver, max_overlap_fraction=limit)
        )
        Simulation(scene, state).run(600, [_Monitor()])

    def test_the_map_point_reaches_percent_overlaps(self, packing):
        base, _, largest = packing
        # the map measured 3.2 % (probe) and a stop at 5.2 % (monitor); 1 % is the floor of
        # "too few iterations" against the shipped 20 (0.69 % at the same gamma and dt)
        assert largest / base.disks.diameters[0] > 0.01

    def test_just_above_runs_through(self, packing):
        self._limited(packing, 1.05)

    def test_just_below_stops_with_its_cause(self, packing):
        with pytest.raises(
            InstabilityError, match=r"overlap .* small diameters > solver.max_overlap_fraction"
        ) as err:
            self._limited(packing, 0.95)
        assert "\n" not in str(err.value)
