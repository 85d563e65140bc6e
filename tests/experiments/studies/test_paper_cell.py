"""The paper cell's study designs: settings the cell admits, scene-derived sampling and band,
and the displacement-unit observables judged on synthetic paired families."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.signal import lfilter

from dem_cell.scene import SceneError, load_scene
from dem_cell.timescales import mean_diameter
from experiments.studies import accuracy, paper_cell


@pytest.fixture(scope="module")
def paper():
    return load_scene("paper")


class TestSampling:
    def test_four_times_finer_than_the_scene_in_whole_steps(self, paper):
        # truth by hand: v = 2 pi 0.01 Hz 0.1795 m = 11.278 mm/s, one step of 1 ms 11.278 um;
        # 0.09 mm is 8 steps, a quarter of it 2 steps
        v = 2 * math.pi * 0.01 * 0.1795
        assert paper.output.sample_interval == pytest.approx(8e-3)
        assert paper_cell.sample_spacing(paper) == pytest.approx(2 * v * 1e-3, rel=1e-12)

    @pytest.mark.parametrize("design", [paper_cell.ACCURACY, paper_cell.INGREDIENTS])
    def test_every_setting_samples_on_whole_steps(self, paper, design):
        # the runner rounds the sample interval to whole steps: the plan's spacing must be a
        # whole number of each setting's steps (but the 3 ms heavy gauge, said in its comment)
        spacing = paper_cell.sample_spacing(paper)
        for label, over in design.points.items():
            scene = load_scene("paper", list(over))
            steps = spacing / (scene.speed * scene.solver.dt)
            if label != "gauge40_dt3e-3":
                assert steps == pytest.approx(round(steps), abs=1e-9), label


class TestBand:
    def test_four_cycles_per_diameter_binds_in_the_paper_cell(self, paper):
        d = mean_diameter(paper)
        lo, hi = paper_cell.band(paper)
        assert (lo * d, hi * d) == pytest.approx(paper_cell.BAND_CPD)
        assert hi * paper.speed < paper.gauge_resonance / 3  # 5.6 Hz against 23.8 Hz

    def test_a_heavy_gauge_cuts_it_at_a_third_of_its_resonance(self):
        # 400 g: f0 = sqrt(1000 / 0.40097) / (2 pi) = 7.95 Hz, f0/3 = 2.65 Hz below 4 v / d
        scene = load_scene("paper", ["gauge.moving_mass_g=400"])
        f0 = math.sqrt(1000 / (0.4 + 0.97e-3)) / (2 * math.pi)
        assert scene.gauge_resonance == pytest.approx(f0, rel=1e-3)
        top = scene.gauge_resonance / 3 / scene.speed
        assert top < paper_cell.BAND_CPD[1] / mean_diameter(scene)
        assert paper_cell.band(scene)[1] == pytest.approx(top, rel=1e-12)


class TestDesigns:
    @pytest.mark.parametrize("design", [paper_cell.ACCURACY, paper_cell.INGREDIENTS])
    def test_the_paper_cell_admits_every_setting(self, design):
        sw = accuracy.sweep("scenes/paper.toml", seeds=3, check_seeds=3, design=design)
        assert {p.params["setting"] for p in sw.points} == set(design.points)
        length = 100 * sw.points[0].scene.run.displacement  # [cm]
        assert length == paper_cell.TRANSIENT_CM + paper_cell.ANALYSED_CM

    def test_the_demo_cells_long_steps_are_refused_naming_the_setting(self):
        # the 4 g gauge: omega dt = 2 pi 71.4 Hz 2 ms = 0.90 > 0.5 (docs/stability.md)
        with pytest.raises(SceneError, match=r"setting dt2e-3_it20: .*omega\*dt = 0.90 > 0.5"):
            accuracy.sweep(
                "scenes/paper.toml", labels=["reference", "dt2e-3_it20"], seeds=3, check_seeds=3
            )

    def test_the_paper_cells_longest_admitted_step_is_the_gauges(self, paper):
        # omega dt <= 0.5: dt <= 0.5 / (2 pi 71.4 Hz) = 1.114 ms, on both sides
        limit = 0.5 / (2 * math.pi * paper.gauge_resonance)
        assert limit == pytest.approx(1.114e-3, rel=1e-3)
        load_scene("paper", [f"solver.dt_s={0.99 * limit:.6g}"])
        with pytest.raises(SceneError, match="too large for the gauge"):
            load_scene("paper", [f"solver.dt_s={1.01 * limit:.6g}"])


def _series(rng, level, length, n, dx):
    """AR(1) force of correlation length ``length`` [m], 30 % scatter about ``level`` [N]."""
    phi = math.exp(-dx / length)
    noise = lfilter([math.sqrt(1 - phi**2)], [1, -phi], rng.standard_normal(n))
    return level * (1 + 0.3 * noise)


def _record(force, dx, scene, cost=1.0):
    obs = paper_cell.observables(force, dx, scene)
    obs["mean_overlap"] = 1e-6
    speed = scene.speed
    return {
        "force": force,
        "obs": obs,
        "cpu_s": cost,
        "steps": force.size,
        "cost_s_per_cm": cost,
        "dt": dx / speed,
        "speed": speed,
    }


@pytest.fixture(scope="module")
def families(paper):
    """Paired synthetic families on 10 seeds: each seed a level (10 % scatter) and a
    correlation length (30 % scatter about 0.31 d), as the DEM's packings differ."""
    rng = np.random.default_rng(11)
    dx = paper_cell.sample_spacing(paper)
    n = int(paper_cell.ANALYSED_CM / 100 / dx)
    d = mean_diameter(paper)
    seeds = range(1, 11)
    level = {s: 0.11 * (1 + 0.1 * rng.standard_normal()) for s in seeds}
    length = {s: 0.31 * d * math.exp(0.3 * rng.standard_normal()) for s in seeds}

    def family(scale=1.0, stretch=1.0, cost=1.0):
        return {
            s: _record(_series(rng, scale * level[s], stretch * length[s], n, dx), dx, paper, cost)
            for s in seeds
        }

    runs = {
        "reference": family(cost=7.0),
        "default": family(),
        "no_effect": family(cost=0.5),
        "scaled": family(scale=1.5, cost=0.5),
        "longer": family(stretch=2.0, cost=0.5),
    }
    return runs


def _rows(runs, paper):
    rows = accuracy.table(
        runs,
        paper.disks.diameters[0],
        statistical=paper_cell.STATISTICAL,
        overrides={},
        rule=paper_cell.ACCURACY.rule,
    )
    return {r["label"]: r for r in rows}


@pytest.fixture(scope="module")
def table(families, paper):
    return _rows(families, paper)


class TestObservables:
    def test_dx_c_of_an_ar1_series_is_its_correlation_length(self, paper):
        # truth: C(x) = phi^(x/dx) = exp(-x / length); 5300 samples of ~110 per length: the
        # fit's scatter over ~50 lengths is ~ sqrt(2/50) = 20 %, so 3 sigma is 60 %... the
        # log is tested instead: |ln(fit/length)| < 0.5
        rng = np.random.default_rng(2)
        dx = paper_cell.sample_spacing(paper)
        length = 0.31 * mean_diameter(paper)
        obs = paper_cell.observables(_series(rng, 0.1, length, 5300, dx), dx, paper)
        assert abs(obs["ln_dx_c"] - math.log(length / mean_diameter(paper))) < 0.5
        assert obs["dx_c"] == pytest.approx(math.exp(obs["ln_dx_c"]) * mean_diameter(paper))

    def test_a_gaussian_tail_is_lighter_than_exponential(self, paper):
        # truth: the excess CV of a Gaussian above its mean is sqrt(pi/2 - 1) = 0.756; with
        # ~110 samples per correlation length the 5300 samples hold ~50 independent ones,
        # hence the loose 0.15
        rng = np.random.default_rng(4)
        dx = paper_cell.sample_spacing(paper)
        obs = paper_cell.observables(
            _series(rng, 0.1, 0.31 * mean_diameter(paper), 5300, dx), dx, paper
        )
        assert obs["tail_cv"] == pytest.approx(math.sqrt(math.pi / 2 - 1), abs=0.15)

    def test_k_eff_of_a_sawtooth_is_its_release_slope(self, paper):
        # truth: releases fall linearly at K = 40 N/m of drive over 5-12 samples (rises at a
        # tenth of it), so every release's rate is K and the peak over v is K exactly, up to
        # the first and last sample of each ramp: 2 %
        dx = paper_cell.sample_spacing(paper)
        rng = np.random.default_rng(5)
        steps = []
        while len(steps) < 6000:
            n = int(rng.integers(5, 13))
            steps += [4.0 * dx] * (10 * n) + [-40.0 * dx] * n
        force = 0.1 + np.cumsum(steps[:6000])
        obs = paper_cell.observables(force, dx, paper)
        assert obs["ln_k_eff"] == pytest.approx(math.log(40.0), abs=0.02)


class TestPairedFamilies:
    def test_no_effect_stays_within_noise_on_every_observable(self, table):
        row = table["no_effect"]
        bad = [k for k in (*paper_cell.STATISTICAL, "ks") if not row[f"{k}_ok"]]
        assert bad == [] and row["within_noise"]

    def test_a_planted_scale_is_caught_on_the_force_and_nowhere_else(self, table):
        # F -> 1.5 F: <F>, std(F) and release sizes scale; the tail CV, the correlation
        # length, the release length and the spectral exponent are scale-free
        row = table["scaled"]
        assert not row["mean_ok"] and not row["std_ok"] and not row["release_size_ok"]
        assert row["mean_bias"] == pytest.approx(0.5 * table["reference"]["mean"], rel=0.1)
        for k in ("ln_dx_c", "tail_cv", "release_length", "psd_exponent"):
            assert row[f"{k}_ok"], k
        # rates scale with the force: ln k_eff moves by ln 1.5 (within 4 se of its estimate)
        assert row["ln_k_eff_bias"] == pytest.approx(math.log(1.5), abs=4 * row["ln_k_eff_se"])

    def test_a_planted_longer_correlation_is_caught_in_ln_dx_c(self, table):
        # truth: ln 2 = 0.69 against a seed-to-seed spread of ln dx_c of ~0.3
        row = table["longer"]
        assert not row["ln_dx_c_ok"]
        assert row["ln_dx_c_bias"] == pytest.approx(math.log(2), abs=4 * row["ln_dx_c_se"])
        assert row["mean_ok"]


class TestCommand:
    def test_list_prints_each_point_and_the_total_cost(self, capsys):
        from dem_cell.cost import run_cost
        from dragcell.cli import main

        args = ["accuracy", "scenes/paper.toml", "--design", "paper", "--seeds", "3"]
        assert (
            main([*args, "--check-seeds", "3", "--points", "reference", "default", "--list"]) == 0
        )
        out = capsys.readouterr().out
        # truth: the cost model on the same scenes (dem_cell/cost.py), 3 seeds each
        ref = run_cost(
            load_scene(
                "paper",
                [*paper_cell.ACCURACY_POINTS["reference"], *paper_cell.plan(load_scene("paper"))],
            )
        )
        assert "total\t6 points" in out and f"~{3 * ref.core_hours:.3g} core-h" in out
        assert "reference_seed1\t" in out and "default_seed3\t" in out

    def test_without_out_or_list_it_is_a_one_line_error(self, capsys):
        from dragcell.cli import main

        assert main(["accuracy", "scenes/paper.toml", "--design", "paper"]) == 2
        err = capsys.readouterr().err
        assert "--out DIR is required" in err and err.count("\n") == 1


class TestWriters:
    def test_markdown_and_chart_carry_every_observable_of_the_design(self, table, paper, tmp_path):
        rows = list(table.values())
        text = accuracy.markdown(rows, paper_cell.ACCURACY)
        # the rule heads the table: the pooled yardstick and the t bounds, in words
        assert text.startswith(paper_cell.ACCURACY.rule.text("default"))
        assert "pooled" in text.splitlines()[0] and "Student" in text.splitlines()[0]
        md = [line for line in text.splitlines() if line.startswith("|")]
        head = md[0]
        for k in paper_cell.ACCURACY.observables:
            assert paper_cell.TITLES[k] in head
        # one cell per column in every row: 4 leading, one per observable, the verdict
        assert {line.count("|") for line in md} == {len(paper_cell.ACCURACY.observables) + 6}
        # the first row is each observable's yardstick, its dof said
        assert md[2].startswith("| noise (one run) |") and "dof" in md[2]
        assert "**x**" in next(line for line in md if line.startswith("| scaled"))
        path = accuracy.chart(rows, tmp_path, "synthetic", paper_cell.ACCURACY, paper)
        assert path.name == "accuracy-paper.png" and path.stat().st_size > 10_000
        assert paper_cell.band_text(paper) == "band 1-4 cycles/d (1.4-5.6 Hz)"


def test_the_page_sampling_reread_keeps_the_verdicts(families, paper):
    # read every 4th sample (0.09 mm, the scene's own sampling): the same runs, so no effect
    # stays within noise and the planted scale is still caught; <F> of the reread is the mean
    # of those samples (truth: the decimated series itself)
    scenes = dict.fromkeys(families, paper)
    coarse = accuracy.reread(families, scenes, paper_cell.RESOLVE, paper_cell.observe)
    r = families["default"][1]
    assert coarse["default"][1]["obs"]["mean"] == pytest.approx(r["force"][::4].mean())
    assert coarse["default"][1]["dt"] == pytest.approx(4 * r["dt"])
    rows = _rows(coarse, paper)
    assert rows["no_effect"]["within_noise"]
    assert not rows["scaled"]["mean_ok"] and rows["scaled"]["tail_cv_ok"]
