"""The error-against-cost study: verdicts on synthetic families, its design as a sweep, its CLI."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.signal import lfilter
from scipy.stats import norm

from dragcell import studies
from dragcell.cli import build_parser
from experiments.studies import accuracy

SMALL = 7.44e-3  # small diameter [m]


class TestPareto:
    def test_known_front(self):
        cost = np.array([1.0, 2.0, 3.0, 2.5, 4.0])
        err = np.array([5.0, 2.0, 1.0, 3.0, 1.0])
        # (2.5, 3) is beaten by (2, 2); (4, 1) by (3, 1)
        assert accuracy.pareto(cost, err).tolist() == [True, True, True, False, False]


def _run(rng, mean, *, n=3000, dt=0.02, speed=1e-3, cost=1.0, overlap=1e-6, shape="normal"):
    # AR(1) with a 0.2 s correlation time, so that dx_c is defined as for a DEM series
    phi = math.exp(-dt / 0.2)
    noise = lfilter([math.sqrt(1 - phi**2)], [1, -phi], rng.standard_normal(n))
    if shape == "exp":  # same correlations, exponential marginal of unit variance
        noise = -np.log(norm.sf(noise)) - 1.0
    force = mean * (1 + 0.3 * noise)
    obs = accuracy.observables(force, dt, speed)
    obs["mean_overlap"] = overlap
    return {
        "force": force,
        "obs": obs,
        "cpu_s": cost,
        "steps": n,
        "cost_s_per_cm": cost,
        "dt": dt,
        "speed": speed,
    }


def _family(rng, seeds=12, **kw):
    return {s: _run(rng, **kw) for s in range(1, seeds + 1)}


@pytest.fixture(scope="module")
def rows():
    rng = np.random.default_rng(3)
    # a run-to-run spread of the mean like the DEM's: each seed's level varies by 10 %
    levels = 0.1 * (1 + 0.1 * rng.standard_normal(12))
    runs = {
        "reference": {s: _run(rng, levels[s - 1], cost=4.0) for s in range(1, 13)},
        "default": {
            s: _run(rng, levels[s - 1] * (1 + 0.1 * rng.standard_normal())) for s in range(1, 13)
        },
        "biased": _family(rng, mean=0.2, cost=0.5),
        "other_shape": {s: _run(rng, levels[s - 1], shape="exp", cost=0.3) for s in range(1, 13)},
        "soft": _family(rng, mean=0.1, overlap=2 * accuracy.overlap_tolerance(SMALL), cost=0.2),
    }
    return runs, {r["label"]: r for r in accuracy.table(runs, SMALL)}


class TestTable:
    def test_noise_is_the_seed_to_seed_spread_at_the_shipped_settings(self, rows):
        runs, table = rows
        sigma = np.std([r["obs"]["mean"] for r in runs["default"].values()], ddof=1)
        assert table["biased"]["mean_noise"] == pytest.approx(sigma, rel=1e-12)

    def test_without_the_default_the_reference_spread_is_the_noise(self, rows):
        runs = {k: v for k, v in rows[0].items() if k != "default"}
        row = {r["label"]: r for r in accuracy.table(runs, SMALL)}["biased"]
        sigma = np.std([r["obs"]["mean"] for r in runs["reference"].values()], ddof=1)
        assert row["mean_noise"] == pytest.approx(sigma, rel=1e-12)

    def test_an_unbiased_family_is_within_noise(self, rows):
        # default: same levels, an independent 10 % scatter: bias ~ 0 +- 0.03 sigma-units
        row = rows[1]["default"]
        assert row["mean_ok"] and row["std_ok"] and row["mean_overlap_ok"]
        assert row["mean_bias"] == pytest.approx(0.0, abs=4 * row["mean_se"])

    def test_a_100_percent_bias_is_found(self, rows):
        row = rows[1]["biased"]
        # true bias 0.1 N against a seed-to-seed noise of ~0.01 N; 4 standard errors
        assert row["mean_bias"] == pytest.approx(0.1, abs=4 * row["mean_se"])
        assert row["mean_err_over_noise"] > 5 and not row["mean_ok"] and not row["within_noise"]

    def test_ks_tells_shapes_apart(self, rows):
        table = rows[1]
        # same Gaussian shape: as close to the reference as two reference seeds are (~1);
        # exponential against Gaussian marginals: KS ~ 0.1 against a null of ~0.04
        assert table["default"]["ks_ok"] and table["default"]["ks_err_over_noise"] < 1.5
        assert not table["other_shape"]["ks_ok"] and table["other_shape"]["ks_err_over_noise"] > 2

    def test_overlap_is_judged_against_the_tolerance(self, rows):
        row = rows[1]["soft"]
        assert row["mean_overlap_err_over_noise"] == pytest.approx(2.0)
        assert not row["mean_overlap_ok"]

    def test_front_choice_is_the_cheapest_setting_within_noise(self, rows):
        # "soft" and "other_shape" are cheaper but fail overlap and KS; "biased" fails <F>
        assert accuracy.front_choice(list(rows[1].values()))["label"] == "default"

    def test_cost_ratio_is_relative_to_the_default(self, rows):
        assert rows[1]["reference"]["cost_ratio"] == pytest.approx(4.0)

    def test_too_few_reference_seeds_is_an_input_error(self):
        rng = np.random.default_rng(5)
        with pytest.raises(accuracy.InputError, match="needs >= 3 seeds"):
            accuracy.table({"reference": _family(rng, seeds=2, mean=0.1)}, SMALL)


def test_overlap_tolerance_is_a_thousandth_of_a_diameter():
    assert accuracy.overlap_tolerance(SMALL) == pytest.approx(SMALL * 1e-3)
    assert math.isclose(accuracy.OVERLAP_TOLERANCE, 1e-3)


class TestCommand:
    def test_registered(self):
        args = build_parser().parse_args(
            [
                "accuracy",
                "scenes/demo.toml",
                "--out",
                "x",
                "--points",
                "reference",
                "default",
                "--seeds",
                "5",
            ]
        )
        assert args.func is studies.accuracy_command and args.points == ["reference", "default"]
        assert args.seeds == 5 and args.check_seeds == 4

    @pytest.mark.parametrize(
        "extra, message",
        [
            (["--points", "reference", "fast"], "unknown ['fast']"),
            (["--seeds", "2"], "--seeds 2: must be in [3, 1000]"),
            (
                ["--seeds", "3", "--check-seeds", "5"],
                "--check-seeds 5: must be in [3, --seeds = 3]",
            ),
            (["--jobs", "0"], "--jobs 0: must be >= 1"),
            (["--jobs", "2", "--scheduler", "tcp://h:1"], "--jobs counts local processes"),
            (["--transient-cm", "-1"], "--transient-cm -1: must be in [0, 1e4)"),
        ],
    )
    def test_bad_arguments_are_one_line_errors(self, tmp_path, capsys, extra, message):
        from dragcell.cli import main

        assert main(["accuracy", "scenes/demo.toml", "--out", str(tmp_path / "a"), *extra]) == 2
        err = capsys.readouterr().err
        assert message in err and err.count("\n") == 1
        assert not (tmp_path / "a").exists()


def test_the_study_runs_known_settings_with_reference_and_check():
    assert set(accuracy.STUDY) <= set(accuracy.POINTS)
    assert accuracy.STUDY[:2] == (accuracy.REFERENCE, accuracy.CHECK)


class TestSweep:
    """The study's design as the sweep engine runs it."""

    def test_every_setting_on_paired_seeds_and_the_check_on_fewer(self):
        sw = accuracy.sweep(
            "scenes/demo.toml", labels=["default", "reference", "check"], seeds=4, check_seeds=3
        )
        # the costly refinements first, each setting's seeds in order
        assert [p.id for p in sw.points][:4] == [f"reference_seed{k}" for k in range(1, 5)]
        by = {}
        for p in sw.points:
            by.setdefault(p.params["setting"], []).append(p.seed)
        assert by == {"reference": [1, 2, 3, 4], "check": [1, 2, 3], "default": [1, 2, 3, 4]}
        scenes = {p.id: p.scene.table for p in sw.points}
        # the same packing seed at every setting, and the setting's own overrides
        assert scenes["default_seed2"]["run"]["seed"] == scenes["check_seed2"]["run"]["seed"] == 2
        assert scenes["check_seed1"]["solver"]["dt_s"] == 1.25e-4
        assert scenes["default_seed1"]["output"]["snapshot_interval_s"] == accuracy.SNAPSHOT_S

    def test_the_table_keeps_the_order_the_settings_were_given(self):
        sw = accuracy.sweep("scenes/demo.toml", labels=["default", "reference"], seeds=4)
        assert dict(sw.axes)["setting"] == ("default", "reference")
