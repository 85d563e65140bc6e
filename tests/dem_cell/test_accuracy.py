"""The error-against-cost study's bookkeeping (the DEM runs themselves are in the benchmark)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dem_cell import accuracy
from dragcell.cli import build_parser


class TestPareto:
    def test_known_front(self):
        cost = np.array([1.0, 2.0, 3.0, 2.5, 4.0])
        err = np.array([5.0, 2.0, 1.0, 3.0, 1.0])
        # (2.5, 3) is beaten by (2, 2); (4, 1) by (3, 1)
        assert accuracy.pareto(cost, err).tolist() == [True, True, True, False, False]


def _point(rng, mean, n=4000, dt=0.02, speed=1e-3):
    force = mean * (1 + 0.3 * rng.standard_normal(n))
    obs = accuracy.observables(force, dt, speed)
    obs["mean_overlap"] = 1e-6
    return {"force": force, "obs": obs, "wall_s": 1.0, "steps": n, "cost_s_per_cm": 1.0,
            "dt": dt, "speed": speed}


class TestTable:
    def test_errors_are_in_units_of_the_replica_spread(self):
        rng = np.random.default_rng(3)
        points = {"reference": _point(rng, 0.1)}
        points.update({r: _point(rng, 0.1) for r in accuracy.REPLICAS})
        points["biased"] = _point(rng, 0.2)
        rows = {r["label"]: r for r in accuracy.table(points)}
        sigma = math.sqrt(2) * np.std([points[r]["obs"]["mean"] for r in accuracy.REPLICAS],
                                      ddof=1)
        assert rows["biased"]["mean_noise"] == pytest.approx(sigma)
        assert rows["biased"]["mean_err_over_noise"] > 20  # a 100 % bias on white noise
        assert rows["reference"]["mean_err"] == 0.0
        assert rows["biased"]["cost_ratio"] == 1.0

    def test_block_noise_of_white_noise_matches_its_standard_error(self):
        rng = np.random.default_rng(4)
        ref = _point(rng, 0.1, n=40000)
        se = 0.3 * 0.1 / math.sqrt(ref["force"].size)
        # sqrt(2) x the standard error, estimated from 4 blocks (relative error ~ 40 %)
        assert accuracy.noise(ref)["mean"] == pytest.approx(math.sqrt(2) * se, rel=0.8)


class TestCommand:
    def test_registered(self):
        args = build_parser().parse_args(["accuracy", "scenes/demo.toml", "--out", "x",
                                          "--points", "reference", "default"])
        assert args.func is accuracy._command and args.points == ["reference", "default"]

    def test_unknown_point_is_a_one_line_error(self, tmp_path, capsys):
        from dragcell.cli import main

        assert main(["accuracy", "scenes/demo.toml", "--out", str(tmp_path / "a"),
                     "--points", "reference", "fast"]) == 2
        assert "unknown ['fast']" in capsys.readouterr().err
        assert not (tmp_path / "a").exists()
