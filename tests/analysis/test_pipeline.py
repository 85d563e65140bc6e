"""The shared pipeline across runs: which runs a cross-run fit may pool."""

from __future__ import annotations

import json

import numpy as np
import pytest

from analysis.pipeline import cross_run, mixed_runs, summarize
from analysis.runfile import write_series
from analysis.series import ForceSeries
from dem_cell.runfile import SCENE_IDENTITY as DEM
from dragcell.cli import main
from spring_model.model import SCENE_IDENTITY as MODEL

#: What the producers say makes their scenes, as the command line passes it.
SCENES = (DEM, MODEL)

#: A DEM scene table as run files store it (a few sections suffice).
SCENE = {
    "disks": {"packing_fraction": 0.754},
    "tracer": {"diameter_cm": 1.25},
    "drive": {"frequency_hz": 0.01},
    "run": {"seed": 1, "revolutions": 0.25},
    "output": {"snapshot_interval_s": 1.0, "sample_interval_s": 0.02},
}


def sawtooth(v: float, *, source: str, parameters: dict, seed: int = 0) -> ForceSeries:
    """Build-ups at rate k v (k = 10 N/m) with random releases: k_eff from build-ups is 10."""
    rng = np.random.default_rng(seed)
    dt, force, f = 0.05 / (v * 1e3), [], 0.0
    for _ in range(4000):
        f = f + 10.0 * v * dt if rng.random() > 0.1 else f * rng.uniform(0.3, 0.8)
        force.append(f)
    return ForceSeries(dt * np.arange(len(force)), np.array(force), v, source, parameters)


def dem(frequency: float, seed: int = 1, **changes) -> ForceSeries:
    table = json.loads(json.dumps(SCENE))
    table["drive"]["frequency_hz"] = frequency
    table["run"]["seed"] = seed
    for key, value in changes.items():
        section, name = key.split("__")
        table[section][name] = value
    return sawtooth(
        frequency * 0.1, source="dem", parameters={"scene": table, "seed": seed}, seed=seed
    )


def model(v: float, n: int = 10) -> ForceSeries:
    params = {
        "n": n,
        "k0": 10.0 / n,
        "v": v,
        "f0": 0.0,
        "thresholds": "exponential:0.05",
        "decay": None,
        "duration": 1.0,
        "sample_dt": 0.05 / v,
        "seed": 0,
    }
    return sawtooth(v, source="model", parameters=params)


def summaries(*series):
    return [summarize(s, label=f"run{k}") for k, s in enumerate(series)]


class TestSceneIdentity:
    def test_rate_seed_and_length_are_not_part_of_the_scene(self):
        a, b = dem(0.01, seed=1), dem(0.04, seed=7)
        assert DEM.of(a.parameters) == DEM.of(b.parameters)
        assert "scene.disks.packing_fraction" in DEM.of(a.parameters)
        assert MODEL.of(model(1e-4).parameters) == MODEL.of(model(1e-3).parameters)

    def test_gauge_logs_have_no_scene_to_compare(self):
        # no producer declares one: two logs of unlike things are pooled, as before
        logs = [sawtooth(v, source="gauge", parameters={"path": f"{v}.csv"}) for v in (1, 2)]
        assert mixed_runs(summaries(*logs), SCENES) is None

    def test_without_the_producers_identity_no_scene_is_compared(self):
        # the analysis knows no scene key of its own: the rule is the producer's data
        runs = summaries(dem(0.01), dem(0.02, disks__packing_fraction=0.70))
        assert mixed_runs(runs, ()) is None
        assert "different scenes" in mixed_runs(runs, SCENES)


class TestMixedRuns:
    def test_one_scene_at_several_rates_is_pooled(self):
        runs = summaries(dem(0.01), dem(0.02, seed=2), dem(0.04, seed=3))
        assert mixed_runs(runs, SCENES) is None
        fits = cross_run(runs, SCENES)
        assert fits["refused"] is None and fits["k_eff_buildup"] == pytest.approx(10, rel=1e-6)

    def test_dem_and_model_runs_are_not_pooled(self):
        runs = summaries(dem(0.01), model(1e-3), model(2e-3))
        fits = cross_run(runs, SCENES)
        assert "different sources (dem: run0; model: run1, run2)" in fits["refused"]
        assert fits["k_eff"] is fits["k_eff_buildup"] is fits["mean_vs_log_speed"] is None

    @pytest.mark.parametrize(
        "runs, key",
        [
            (
                lambda: [dem(0.01), dem(0.02, disks__packing_fraction=0.70)],
                "scene.disks.packing_fraction = 0.754, run1: 0.7",
            ),
            (
                lambda: [dem(0.01), dem(0.02, output__sample_interval_s=0.01)],
                "scene.output.sample_interval_s",
            ),
            (lambda: [model(1e-3), model(2e-3, n=5)], "k0 = 1.0, run1: 2.0"),
        ],
    )
    def test_scenes_that_differ_in_more_than_the_rate_are_not_pooled(self, runs, key):
        fits = cross_run(summaries(*runs()), SCENES)
        assert (
            fits["refused"].startswith("the runs are of different scenes")
            and key in fits["refused"]
        )
        assert fits["k_eff"] is None


class TestAnalyzeCommand:
    @pytest.fixture
    def files(self, tmp_path):
        paths = {"dem": write_series(tmp_path / "dem.h5", dem(0.01))}
        for v in (1e-3, 2e-3, 4e-3):
            paths[v] = write_series(tmp_path / f"model_v{v:g}.h5", model(v))
        return paths

    def test_pooling_a_dem_run_with_model_runs_is_refused_in_words(self, files, capsys):
        assert main(["analyze", *map(str, files.values())]) == 0
        out = capsys.readouterr().out
        assert (
            "fits across runs (k_eff, <F> against ln v): none, since the runs come from "
            "different sources" in out
        )
        assert "k_eff (releases) =" not in out

    def test_json_says_why_and_warns(self, files, capsys):
        assert main(["analyze", "--json", *map(str, files.values())]) == 0
        captured = capsys.readouterr()
        out = json.loads(captured.out)
        assert out["k_eff"] is None and "different sources" in out["refused"]
        assert captured.err.startswith("dragcell: warning: no fits across runs: the runs come")

    def test_the_model_runs_alone_are_fitted(self, files, capsys):
        models = [str(p) for k, p in files.items() if k != "dem"]
        assert main(["analyze", "--json", *models]) == 0
        out = json.loads(capsys.readouterr().out)
        assert out["refused"] is None and out["k_eff_buildup"] == pytest.approx(10, rel=1e-6)


class TestBandNote:
    """A default spectral band that must be widened: the same words from Python and the CLI."""

    @pytest.fixture
    def narrow(self, tmp_path):
        # OU with t_c = 0.15 s at dt = 10 ms: 4 corners up (4.2 Hz) is above Nyquist/4 / 4
        # (3.1 Hz), so the rule's band is narrower than a factor 4 and must be widened
        rng = np.random.default_rng(1)
        phi = np.exp(-1 / 15)
        x = np.zeros(3000)
        for k in range(1, x.size):
            x[k] = phi * x[k - 1] + np.sqrt(1 - phi**2) * rng.normal()
        series = ForceSeries(np.arange(x.size) * 1e-2, 0.05 + 0.01 * x, 1e-3, "gauge")
        return write_series(tmp_path / "narrow.h5", series)

    def test_python_warns_and_records_what_the_cli_prints(self, narrow, capsys):
        from analysis.readers import read_series

        with pytest.warns(RuntimeWarning, match="narrower than a factor 4") as caught:
            s = summarize(read_series(narrow))
        assert s.psd_band_note == str(caught[0].message)
        assert s.psd_band == pytest.approx((3.125, 12.5))  # widened to (Nyquist/16, Nyquist/4)
        assert main(["analyze", "--json", str(narrow)]) == 0
        captured = capsys.readouterr()
        assert json.loads(captured.out)["psd_band_note"] == s.psd_band_note
        assert f"dragcell: warning: {s.psd_band_note}" in captured.err
        assert main(["analyze", str(narrow)]) == 0
        assert "default band widened" in capsys.readouterr().out

    def test_a_band_that_fits_has_no_note(self, tmp_path):
        rng = np.random.default_rng(2)
        series = ForceSeries(np.arange(4096) * 1e-2, 1 + np.cumsum(rng.normal(size=4096)), 1e-3)
        assert summarize(series).psd_band_note is None
