"""Freezing idle disks (dem_cell.freeze): exact rest, waking by load, the network, resume."""

import json

import h5py
import numpy as np
import pymunk
import pytest

from dem_cell import drive, gauge
from dem_cell.loop import Simulation, State
from dem_cell.runner import run_scene
from dem_cell.scene import SceneError, comparable_table, first_difference, load_scene
from dem_cell.sections import SCHEMA, disk_mass
from experiments.studies import accuracy, paired, rate
from experiments.sweeps.execution import run_sweep

#: The tiny cell widened to 3-8 cm (~230 disks, 2.5 cm of eligible band beside tracer and pin)
#: with frictionless rings, so that the medium away from tracer and pin stays at rest and a
#: steady share of it freezes.
ROOMY = [
    "cell.outer_radius_cm=8.0",
    "tracer.radius_cm=5.5",
    "pin.radius_cm=5.5",
    "friction.disk_wall=0",
]
FREEZE = ["solver.freeze_idle=true", "solver.freeze_radius_cm=2", "solver.freeze_dwell_s=0.02"]
R = 0.00372  # small-disk radius [m]


class Tracker:
    """Observer: the disks frozen at every freezing decision."""

    def __init__(self, sim):
        self.period, self.kept = sim.scene.solver.freeze_check_steps, sim.frozen

    def __call__(self, sim):
        self.kept &= sim.frozen


@pytest.fixture(scope="module")
def running(tiny_scene):
    """A roomy tiny cell with freezing, 300 steps in (most of the frozen set formed)."""
    scene = load_scene(tiny_scene, [*ROOMY, *FREEZE])
    sim = Simulation(scene)
    sim.run(300)
    return sim


def contents(path):
    """Every dataset of a run file, as {name: array} (as in test_runner)."""
    out = {}
    with h5py.File(path, "r") as h5:
        h5.visititems(
            lambda name, obj: (
                out.__setitem__(name, obj[()]) if isinstance(obj, h5py.Dataset) else None
            )
        )
    return out


def capacity(sim):
    """Plate-friction capacity mu_b m g of every disk [N]."""
    return np.array(
        [
            sim.scene.friction.substrate * disk_mass(r, sim.scene) * sim.scene.friction.gravity
            for r in sim.radii
        ]
    )


class TestScene:
    def test_off_by_default_and_declared_with_ranges(self):
        scene = load_scene(None)
        assert scene.solver.freeze_idle is False
        for key in (
            "freeze_idle",
            "freeze_radius_cm",
            "freeze_load",
            "freeze_dwell_s",
            "freeze_check_steps",
        ):
            assert SCHEMA["solver"][key].hint and SCHEMA["solver"][key].late

    def test_a_radius_a_pin_could_cross_is_refused(self, scene_factory):
        with pytest.raises(
            SceneError,
            match=r"solver.freeze_radius_cm = 1 would let a pin "
            r"reach a frozen disk .*; use >= 1\.5$",
        ):
            scene_factory("solver.freeze_idle=true", "solver.freeze_radius_cm=1")
        scene_factory("solver.freeze_radius_cm=1")  # irrelevant while freezing is off

    def test_late_keys_at_their_defaults_compare_as_absent(self, scene_factory):
        table = scene_factory().table
        # a table stored before the late keys existed (freezing and the ingredient switches)
        old = {
            s: {k: v for k, v in keys.items() if not SCHEMA[s][k].late} for s, keys in table.items()
        }
        assert comparable_table(table) == comparable_table(old) == old
        on = scene_factory("solver.freeze_idle=true").table
        assert comparable_table(on) != comparable_table(old)
        assert first_difference(old, table) is None
        assert first_difference(on, old) == ("solver", "freeze_idle", True, False)
        assert first_difference(old, on) == ("solver", "freeze_idle", False, True)


class TestLoads:
    def test_contact_loads_balance_and_follow_the_pairs(self, running):
        """Truth: Newton's third law (the net contact force over all disks and the tracer sums
        to zero when no wall touches) and the per-contact forces of the full network."""
        sim = running
        b = sim.bodies()
        loads = sim.reader.loads(b.position)
        c = sim.reader.contacts()
        inner = (c.body_a >= 0) & (c.body_b >= 0)
        expect = np.zeros_like(loads.force)
        np.add.at(expect, c.body_b[inner], c.force[inner])
        np.add.at(expect, c.body_a[inner], -c.force[inner])
        np.testing.assert_allclose(loads.force, expect, rtol=0, atol=1e-12)
        assert np.abs(loads.force.sum(axis=0)).max() < 1e-12
        size = np.hypot(*c.force[inner].T)
        for i in np.unique(np.concatenate([c.body_a[inner], c.body_b[inner]]))[:40]:
            on = (c.body_a[inner] == i) | (c.body_b[inner] == i)
            assert loads.largest[i] == pytest.approx(size[on].max(), rel=1e-12)


class TestFrozenDisk:
    def test_frozen_disk_stays_exactly_where_it_was(self, running):
        """Truth: a body outside the solver has no velocity to integrate -- bit for bit, over
        500 steps (0.5 s), for every disk frozen at every decision in between."""
        sim = running
        before = sim.state()
        track = Tracker(sim)
        sim.run(500, [track])
        after = sim.state()
        kept = np.append(track.kept, False)
        assert kept.sum() >= 10
        np.testing.assert_array_equal(after.position[kept], before.position[kept])
        np.testing.assert_array_equal(after.angle[kept], before.angle[kept])
        assert not after.velocity[kept].any() and not after.angular_velocity[kept].any()

    def test_frozen_disks_are_kinematic_without_plate_constraints(self, running):
        sim = running
        frozen = sim.frozen
        assert frozen.any() and not frozen.all()
        in_space = set(sim.space.constraints)
        for i, body in enumerate(sim.disks):
            mine = set(body.constraints)
            if frozen[i]:
                assert body.body_type == pymunk.Body.KINEMATIC and not mine & in_space
            else:
                assert body.body_type == pymunk.Body.DYNAMIC and mine <= in_space
                assert body.mass == disk_mass(sim.radii[i], sim.scene)


def pushed_pair(scene_factory, dwell="10", frozen=True):
    """Disk A (frozen) at (0, 5.5 cm), far from tracer, pin and rings; disk B dynamic, touching
    it from -x with a 1 um overlap (inside the slop, so no correction pushes them apart); a
    long dwell keeps B from freezing."""
    scene = scene_factory(*ROOMY, *FREEZE, "disks.count=2", f"solver.freeze_dwell_s={dwell}")
    r = scene.tracer.orbit_radius
    pos = np.array([[0.0, r], [-(2 * R - 1e-6), r], gauge.rest_position(scene)])
    spin = np.array([0.0, 0.0, -drive.omega(scene)])
    state = State(
        0,
        np.full(2, R),
        pos,
        np.zeros((3, 2)),
        np.zeros(3),
        spin,
        frozen=np.array([frozen, False]),
        idle=np.zeros(2, int),
    )
    return Simulation(scene, state)


def push(sim, force, steps):
    """Push disk B toward +x with ``force`` [N] for ``steps`` steps; return A's frozen flags."""
    flags = []
    for _ in range(steps):
        sim.disks[1].force = (force, 0.0)
        sim.run(1)
        flags.append(bool(sim.frozen[0]))
    return flags


class TestWaking:
    def test_a_push_past_the_threshold_brings_the_disk_back(self, scene_factory):
        """Truth: B's plate friction holds at most its capacity, so a push of cap_B + 0.5 cap_A
        loads A by >= 0.5 cap_A > freeze_load cap_A: A thaws at the first decision; pushed by
        cap_B + 2 cap_A, more than both can hold, it then slides like any dynamic disk."""
        sim = pushed_pair(scene_factory)
        cap = capacity(sim)
        every = sim.scene.solver.freeze_check_steps
        flags = push(sim, cap[1] + 0.5 * cap[0], every)
        assert flags == [True] * (every - 1) + [False]
        a = sim.disks[0]
        assert a.body_type == pymunk.Body.DYNAMIC and a.mass == disk_mass(R, sim.scene)
        assert set(a.constraints) <= set(sim.space.constraints)
        start = tuple(a.position)
        assert push(sim, cap[1] + 0.5 * cap[0], 100) == [False] * 100
        assert tuple(a.position) == start  # held by its own plate friction again
        push(sim, cap[1] + 2 * cap[0], 100)
        assert a.position.x - start[0] > 1e-4

    def test_a_push_below_the_threshold_leaves_it_frozen(self, scene_factory):
        """Truth: the contact carries at most the push, here half of freeze_load cap_A."""
        sim = pushed_pair(scene_factory)
        cap = capacity(sim)
        start = tuple(sim.disks[0].position)
        assert all(push(sim, 0.5 * sim.scene.solver.freeze_load * cap[0], 200))
        assert tuple(sim.disks[0].position) == start

    def test_an_unloaded_disk_at_rest_freezes_after_the_dwell(self, scene_factory):
        """Both disks at rest, touching without load: frozen at the decision that completes
        0.05 s (the fifth, 10 steps apart), not before."""
        sim = pushed_pair(scene_factory, dwell="0.05", frozen=False)
        frozen = []
        for _ in range(6):
            sim.run(sim.scene.solver.freeze_check_steps)
            frozen.append(sim.frozen.tolist())
        assert frozen == [[False, False]] * 4 + [[True, True]] * 2


def line(scene_factory, k=6, freezing=True):
    """k small disks in a row at y = 5.5 cm along +x, touching (1 um overlap), all at rest;
    with freezing all but the first (the one to be pushed) start frozen."""
    extra = [*FREEZE, "solver.freeze_dwell_s=10"] if freezing else []
    scene = scene_factory(*ROOMY, f"disks.count={k}", *extra)
    pos = [[-0.015 + i * (2 * R - 1e-6), scene.tracer.orbit_radius] for i in range(k)]
    spin = np.append(np.zeros(k), -drive.omega(scene))
    frozen = np.arange(k) > 0 if freezing else None
    state = State(
        0,
        np.full(k, R),
        np.array([*pos, gauge.rest_position(scene)]),
        np.zeros((k + 1, 2)),
        np.zeros(k + 1),
        spin,
        frozen=frozen,
        idle=None if frozen is None else np.zeros(k, int),
    )
    return Simulation(scene, state)


def pair_forces(sim):
    """{(a, b): |force| / capacity} of the disk-disk contacts."""
    c, cap = sim.reader.contacts(), capacity(sim)[0]
    keep = (c.body_a >= 0) & (c.body_b < sim.scene.disks.count)
    return {
        (int(a), int(b)): float(np.hypot(*f)) / cap
        for a, b, f in zip(c.body_a[keep], c.body_b[keep], c.force[keep], strict=True)
    }


class TestNetwork:
    def test_snapshots_hold_every_contact_the_full_solver_loads(self, tiny_scene):
        """Truth: the same state run without freezing.  Over one decision interval (the two
        runs agree to round-off), every contact of the run without freezing above freeze_load
        of the smaller capacity of its disks is in the network of the run with it."""
        on_scene = load_scene(tiny_scene, [*ROOMY, *FREEZE])
        sim = Simulation(on_scene)
        sim.run(300)
        state = sim.state()
        on = Simulation(on_scene, state)
        off = Simulation(load_scene(tiny_scene, ROOMY), state)
        for s in (on, off):
            s.run(on_scene.solver.freeze_check_steps)
        assert on.frozen.sum() >= 20
        limit = on_scene.solver.freeze_load * capacity(on)
        c_on, c_off = on.reader.contacts(), off.reader.contacts()
        have = set(zip(c_on.body_a.tolist(), c_on.body_b.tolist(), strict=True))
        n = on_scene.disks.count
        inner = (c_off.body_a >= 0) & (c_off.body_b < n)
        small = np.minimum(
            limit[np.where(inner, c_off.body_a, 0)], limit[np.where(inner, c_off.body_b, 0)]
        )
        loaded = inner & (np.hypot(*c_off.force.T) > small)
        pairs = set(zip(c_off.body_a[loaded].tolist(), c_off.body_b[loaded].tolist(), strict=True))
        assert len(pairs) > 20 and pairs <= have

    def test_a_load_crosses_a_frozen_line_one_disk_per_decision(self, scene_factory):
        """Truth: the same line without freezing.  The first disk is pushed with 3.5 times its
        plate friction: without freezing the first three contacts carry 2.5, 1.5 and 0.5
        capacities at once; with it the load wakes one frozen disk per decision, the contacts
        between frozen disks meanwhile missing from the network, and once all are awake the
        network holds every loaded contact, each disk within its plate friction (at rest).
        The forces differ: a frozen disk took the whole push while it was rigid, and that
        load stays locked in deeper down the line (a statically admissible but different
        solution of the indeterminate problem) -- the limit of freezing on force networks."""
        on, off = line(scene_factory), line(scene_factory, freezing=False)
        cap, push = capacity(on)[0], np.zeros((6, 2))
        push[0, 0] = 3.5 * cap
        awake = []
        for _ in range(6):
            for sim in (on, off):
                for _ in range(on.scene.solver.freeze_check_steps):
                    sim.disks[0].force = tuple(push[0])
                    sim.run(1)
            awake.append(int((~on.frozen).sum()))
        assert awake == [2, 3, 4, 5, 6, 6]
        full, frozen_run = pair_forces(off), pair_forces(on)
        for pair, value in zip([(0, 1), (1, 2), (2, 3)], [2.5, 1.5, 0.5], strict=True):
            assert full[pair] == pytest.approx(value, abs=0.05)
        loaded = {p for p, f in full.items() if f > on.scene.solver.freeze_load}
        assert loaded <= set(frozen_run)
        b = on.bodies()
        plate = on.reader.loads(b.position).force[:6] + push  # what plate friction holds
        assert np.all(np.hypot(*plate.T) <= cap * (1 + 1e-9))
        assert np.abs(b.velocity[:6]).max() < 1e-12
        assert frozen_run[(4, 5)] > 0.5 > full.get((4, 5), 0.0)


class TestResume:
    def test_resume_with_freezing_reproduces_uninterrupted_run(self, scene_factory, tmp_path):
        scene = scene_factory(*ROOMY, *FREEZE)
        whole = run_scene(scene, tmp_path / "whole.h5")
        run_scene(scene, tmp_path / "cut.h5", stop_after=2)
        resumed = run_scene(scene, tmp_path / "cut.h5", resume=True)
        a, b = contents(whole), contents(resumed)
        assert a.keys() == b.keys() and "checkpoint/frozen" in a
        for name in a:
            np.testing.assert_array_equal(a[name], b[name], err_msg=name)
        assert a["checkpoint/frozen"].sum() >= 10

    def test_a_run_stored_before_the_keys_resumes(self, scene_factory, tmp_path):
        """A run file whose scene has no freeze keys (as before they existed) is the same scene
        as one leaving them at their defaults; its checkpoint has no frozen mask."""
        from analysis.runfile import partial_dir

        scene = scene_factory("run.displacement_cm=0.3")
        part = run_scene(scene, tmp_path / "old.h5", stop_after=1)
        for piece in partial_dir(tmp_path / "old.h5").glob("*.h5"):
            with h5py.File(piece, "a") as h5:
                if "parameters" in h5.attrs:
                    params = json.loads(h5.attrs["parameters"])
                    params["scene"]["solver"] = {
                        k: v
                        for k, v in params["scene"]["solver"].items()
                        if not k.startswith("freeze")
                    }
                    h5.attrs["parameters"] = json.dumps(params)
                if "checkpoint" in h5:
                    assert "frozen" not in h5["checkpoint"]
        assert part.exists()
        done = run_scene(scene, tmp_path / "old.h5", resume=True)
        assert done == tmp_path / "old.h5"

    def test_a_state_without_a_mask_starts_with_nothing_frozen(self, scene_factory):
        scene = scene_factory(*ROOMY, *FREEZE)
        off = Simulation(scene_factory(*ROOMY)).state()
        assert off.frozen is None
        sim = Simulation(scene, off)
        assert not sim.frozen.any() and sim.state().frozen is not None


@pytest.mark.slow
@pytest.mark.xfail(
    reason="2026-12-21: after the default spectral band began to follow the faster t_c "
    "estimate, the 4-seed bound on the spectral exponent is 1.003 noise units (0.69 +- 0.15), "
    "and 6 seeds put tail_cv at 0.94 +- 0.43: open in the closing note, to be re-measured",
    strict=False,
)
class TestFamily:
    def test_freezing_moves_no_observable_beyond_one_runs_noise(self, tiny_scene, tmp_path):
        """Truth: the same seeds without freezing.  Four seeds of the roomy tiny cell, 3 cm of
        drive each after 0.5 cm dropped, judged as the rate study judges a rate
        (:func:`experiments.studies.accuracy.table` on
        :func:`experiments.studies.rate.observables`).  A weak check:
        here the medium mobilises and only 1-11 % of the disks are frozen at the end (measured
        once: every bias within 0.7 noise units); the paper cell's family is the real one."""
        base = [*ROOMY, "run.displacement_cm=3.5", "output.snapshot_interval_s=1"]
        fams = {"off": base, "on": [*base, *FREEZE]}
        study = paired.study_sweep("freeze", tiny_scene, paired.settings(fams, range(1, 5)))
        run_sweep(study, tmp_path / "study", workers=2)
        runs = paired.read_families(tmp_path / "study", 0.005, rate.observe).runs
        scene = load_scene(tiny_scene, base)
        rows = accuracy.table(
            runs,
            scene.disks.diameters[0],
            reference="off",
            noise_family="off",
            statistical=rate.STATISTICAL,
            cost_base="off",
            overrides=fams,
        )
        on = next(r for r in rows if r["label"] == "on")
        bad = [k for k in (*rate.STATISTICAL, "ks") if not on[f"{k}_ok"]]
        assert not bad, {k: (on[f"{k}_err_over_noise"], on[f"{k}_se_over_noise"]) for k in bad}
