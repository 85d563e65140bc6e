"""Slide-hold-slide: the plate held still, and the restart peak of a scene that cannot age."""

import json

import numpy as np
import pytest

from dem_cell.hold import SlideHoldSlide, protocol_cost, slide_hold_slide
from dem_cell.loop import Simulation


class TestHold:
    def test_the_plate_and_lab_parts_stand_still(self, scene_factory):
        scene = scene_factory()
        sim = Simulation(scene)
        sim.run(50)
        angle, lab = sim.plate_angle, sim.lab.angle
        sim.hold(200)
        # held: the plate angle did not advance and the lab body (pins, anchor) did not turn
        assert sim.plate_angle == angle and sim.lab.angle == pytest.approx(lab, abs=1e-15)
        assert sim.held == 200 and sim.step == 250
        sim.run(30)
        # the drive resumes where it stopped: 80 steps of rotation in all
        assert sim.plate_angle == pytest.approx(2 * np.pi * scene.drive.frequency * 80e-3)
        assert sim.lab.angular_velocity == pytest.approx(-2 * np.pi * scene.drive.frequency)

    def test_a_held_simulation_has_no_state(self, scene_factory):
        sim = Simulation(scene_factory())
        sim.hold(1)
        with pytest.raises(RuntimeError, match="held"):
            sim.state()


class TestSlideHoldSlide:
    def test_rigid_contacts_do_not_age(self, scene_factory):
        # Limit case: rigid Coulomb contacts carry no state variable, so once the medium is
        # at rest (the gauge's ringing decays as exp(-zeta omega t): e^-11 after the shortest
        # hold, 50 ms) a longer hold changes nothing, and the restart peak must not depend on
        # t_w.  The noise is the spread of the largest force in 0.1 s windows of the steady
        # slide (~0.6 mN here); the peaks of a 20x longer hold must agree to 1 % of it.
        r = slide_hold_slide(scene_factory(), [0.05, 1.0], slide=1.2, window=0.1, sample_steps=10)
        assert r.windows >= 4 and r.noise > 0
        assert abs(r.peak[1] - r.peak[0]) <= 0.01 * r.noise
        assert r.flat and abs(r.change) <= 0.01 * r.noise
        # ... and the resting network holds the same force after either hold (no relaxation,
        # the paper's mechanism): to the same 1 % of the noise
        assert r.held.shape == (2,) and np.isfinite(r.stopped)
        assert abs(r.relaxation_change) <= 0.01 * r.noise

    def test_an_ageing_peak_is_not_flat(self):
        # The estimator on a known ageing law: peak = 10 mN + 2 mN per decade of t_w over
        # three decades (Dieterich's log t_w strengthening); noise 1 mN.
        holds = np.array([0.1, 1.0, 10.0, 100.0])
        r = SlideHoldSlide(
            holds, 0.01 + 0.002 * np.log10(holds), 0.008, 0.009, 0.001, 20, 0.1, 0.002
        )
        assert r.change == pytest.approx(0.006) and not r.flat
        np.testing.assert_allclose(r.excess, 0.001 + 0.002 * np.log10(holds))

    def test_a_relaxing_network_is_measured_with_its_sign(self):
        # The paper's mechanism (thresholds decaying ~ log t, after Hartley et al.): the held
        # force falls 1.5 mN per decade over three decades, the peak with it.
        holds = np.array([0.3, 3.0, 30.0, 300.0])
        held = 0.01 - 0.0015 * np.log10(holds / 0.3)
        r = SlideHoldSlide(
            holds, held + 0.001, 0.01, 0.011, 0.0005, 20, 1.0, -0.0015, 0.01, held, -0.0015
        )
        assert r.decades == pytest.approx(3.0)
        assert r.relaxation_change == pytest.approx(-0.0045) and not r.flat

    def test_bad_input(self, scene_factory):
        with pytest.raises(ValueError, match="holds"):
            slide_hold_slide(scene_factory(), [-1.0], slide=1.0, window=0.1)
        with pytest.raises(ValueError, match="fewer than 4 windows"):
            slide_hold_slide(scene_factory(), [0.1], slide=0.2, window=0.1)


class TestCost:
    def test_steps_are_the_protocol_time(self, scene_factory):
        # 1.2 s of slide, holds of 0.05 and 1 s, two 0.1 s windows: 2.45 s at dt = 1 ms
        c = protocol_cost(scene_factory(), [0.05, 1.0], slide=1.2, window=0.1)
        assert c.steps == 2450


class TestCommand:
    def test_cost_only(self, tiny_scene, capsys):
        from dragcell.cli import main

        assert (
            main(
                [
                    "slide-hold-slide",
                    str(tiny_scene),
                    "--holds",
                    "1",
                    "--slide-s",
                    "1",
                    "--window-s",
                    "0.1",
                    "--cost",
                ]
            )
            == 0
        )
        assert "2100 steps" in capsys.readouterr().out

    def test_refuses_existing_out(self, tiny_scene, tmp_path, capsys):
        from dragcell.cli import main

        out = tmp_path / "r.json"
        out.write_text(json.dumps({}))
        rc = main(
            [
                "slide-hold-slide",
                str(tiny_scene),
                "--holds",
                "1",
                "--slide-s",
                "1",
                "--window-s",
                "0.1",
                "--out",
                str(out),
            ]
        )
        assert rc == 2 and "exists" in capsys.readouterr().err

    def test_writes_units_and_the_scene_that_made_it(self, tiny_scene, tmp_path):
        from dragcell.cli import main

        out = tmp_path / "r.json"
        args = ["slide-hold-slide", str(tiny_scene), "--holds", "0.05", "0.2"]
        assert main([*args, "--slide-s", "0.8", "--window-s", "0.1", "--out", str(out)]) == 0
        data = json.loads(out.read_text())
        assert data["units"]["held"] == "N" and data["units"]["relaxation"] == "N/decade"
        assert len(data["held"]) == 2 and data["scene_table"]["solver"]["dt_s"] > 0
