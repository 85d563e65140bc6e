import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg

from analysis.runfile import write_series
from analysis.series import ForceSeries
from experiments.comparison.run_points import RunPoint
from experiments.results import tracer as rt
from experiments.sweeps.grid import SIZE

SIZES = (0.744, 0.876, 1.25, 1.61, 1.93)  # the paper's tracer diameters [cm]
SCALE = (0.8, 1.0, 1.25)  # each packing's force scale, the same at every a
N = 10_000


def narrowing(a):
    """Gamma shape k(a): std/mean = 1/sqrt(k) = 0.5 (0.744/a), excess kurtosis 6/k."""
    return 4.0 * (a / 0.744) ** 2


def make_points(root, *, p=1.5, shape=narrowing, scatter=0.05, sizes=SIZES, seed=0):
    """Tracer points on disk: <F>(a, packing) = 0.05 N scale_k a^p e^(noise), F ~ Gamma.

    ``scatter`` is a log-normal noise particular to each (a, packing) run, on top of the
    packing's own scale (common to every a) and the sampling noise of N independent samples.
    """
    rng = np.random.default_rng(seed)
    points = []
    for k, scale in enumerate(SCALE, start=1):
        for a in sizes:
            level = 0.05 * scale * a**p * np.exp(rng.normal(0, scatter))
            force = level * rng.gamma(shape(a), 1 / shape(a), N)
            path = root / f"a{a}_r{k}.h5"
            write_series(path, ForceSeries(np.arange(1, N + 1) * 0.01, force, 0.01, source="dem"))
            scene = {
                "tracer": {"diameter_cm": a},
                "run": {"seed": 100 + k},
                "drive": {"frequency_hz": 0.005},
            }
            points.append(
                RunPoint("tracer", path.stem, "ok", {"scene": scene, "summary": {}}, path, 0.0)
            )
    return points


@pytest.fixture(scope="module")
def sweeps(tmp_path_factory):
    cases = {
        "fast": dict(p=1.5),
        "linear": dict(p=1.0),
        "slow": dict(p=0.5),
        "widening": dict(p=1.5, shape=lambda a: 16.0 * (0.744 / a) ** 2),
    }
    return {name: make_points(tmp_path_factory.mktemp(name), **kw) for name, kw in cases.items()}


@pytest.fixture(scope="module")
def sections(sweeps):
    return {name: rt.section(points) for name, points in sweeps.items()}


def rows(sec):
    return {r.quantity: r for r in sec.rows}


class TestRunStats:
    def test_width_and_kurtosis_of_a_gamma_law(self, sweeps):
        # Gamma(k): std/mean = 1/sqrt(k), excess kurtosis 6/k.  With 10^4 samples the width
        # is known to ~0.5 % (its sd: cv sqrt((kurt + 2) / 4N)) and the kurtosis to ~0.2
        # (k = 4), so 4 % and 0.8 are over 4 sd
        for p in sweeps["fast"]:
            s = rt.run_stats(p)
            k = narrowing(s.a_cm)
            assert s.width == pytest.approx(1 / np.sqrt(k), rel=0.04)
            assert s.kurtosis == pytest.approx(6 / k, abs=0.8)
            assert 0.7 < s.tail_cv < 1.0  # a Gamma tail: between Gaussian and exponential
            assert s.packing in (101, 102, 103)


class TestPairedTrend:
    def test_packing_offsets_drop_out_of_the_slope(self):
        # y = -0.2 ln a + offset_k exactly: the slope is -0.2 on every packing, se 0
        a = np.tile(SIZES, 3)
        y = -0.2 * np.log(a) + np.repeat([0.1, 0.5, 0.9], 5)
        t = rt.paired_trend(a, np.repeat([1, 2, 3], 5), y)
        assert t.slope == pytest.approx(-0.2, abs=1e-12) and t.se < 1e-12 and t.n == 3

    def test_the_width_trend_matches_the_synthetic_law(self, sweeps):
        # truth: the least-squares slope of 1/sqrt(k(a)) against ln a; each run's width has
        # sd ~0.5 %, a packing's slope ~0.006, three packings ~0.0035: 0.02 is over 5 sd
        runs = [rt.run_stats(p) for p in sweeps["fast"]]
        t = rt.paired_trend(
            [r.a_cm for r in runs], [r.packing for r in runs], [r.width for r in runs]
        )
        a = np.array(SIZES)
        truth = np.polyfit(np.log(a), 1 / np.sqrt(narrowing(a)), 1)[0]
        assert t.slope == pytest.approx(truth, abs=0.02)

    def test_fewer_than_two_packings_is_an_error(self):
        with pytest.raises(ValueError, match="paired trend needs >= 2"):
            rt.paired_trend(SIZES, [1] * 5, np.arange(5.0))


class TestSection:
    def test_faster_than_linear_growth_is_found(self, sections):
        # <F> ~ a^1.5 with a 25 % packing spread (common to every a, so it cannot move p) and
        # a 5 % noise per run: each of the 3 packings' slopes scatters by 0.05 / (sd(ln a)
        # sqrt(5)) = 0.062, their mean by 0.036, and t(2) = 4.30 makes the half-width ~0.15:
        # the 95 % interval must hold 1.5 and lie above 1
        sec = sections["fast"]
        row = rows(sec)[rt.QUANTITIES["exponent"][0]]
        lo, hi = (float(x) for x in row.dem.split("[")[1].split("]")[0].split(","))
        assert lo < 1.5 < hi and lo > 1
        assert row.verdict == "agree"

    def test_means_wait_for_a_packing_to_finish_everywhere(self, sweeps):
        # without the largest packing (scale 1.25) at a = 1.93 cm, a mean over the rest would
        # be 11 % low there and pull p down by ~0.1 (to 1.38 on these data); over the two
        # packings common to every a it is not: 5 %/sqrt(2) noise on each mean over an ln a
        # spread of 0.8 gives se(p) ~ 0.044, and 0.09 is 2 se
        pts = [p for p in sweeps["fast"] if not (p.axis(SIZE) == 1.93 and p.scene.run.seed == 103)]
        sec = rt.section(pts)
        row = rows(sec)[rt.QUANTITIES["exponent"][0]]
        lo, hi = (float(x) for x in row.dem.split("[")[1].split("]")[0].split(","))
        p = float(row.dem.split("p = ")[1].split()[0])
        assert lo < 1.5 < hi and p == pytest.approx(1.5, abs=0.09)
        assert "4 run(s) left out of the means" in sec.body

    @pytest.mark.parametrize("name, verdict", [("linear", "inconclusive"), ("slow", "disagree")])
    def test_linear_and_slower_growth_are_not_called_faster(self, sections, name, verdict):
        # p = 1 exactly: a correct 95 % interval holds 1, so "inconclusive"; p = 0.5 lies
        # ~3 expected half-widths (0.15, above) below 1
        assert rows(sections[name])[rt.QUANTITIES["exponent"][0]].verdict == verdict

    def test_shape_verdicts_follow_the_sign_of_the_trend(self, sections):
        # narrowing: width 0.5 -> 0.19 and kurtosis 1.5 -> 0.22 over the sweep (slopes ~-0.32
        # and ~-1.3 per e-fold, against se ~0.004 and ~0.1); widening: the mirror image
        fast, wide = rows(sections["fast"]), rows(sections["widening"])
        for which in ("width", "gauss"):
            q = rt.QUANTITIES[which][0]
            assert fast[q].verdict == "agree" and wide[q].verdict == "disagree"

    def test_fewer_than_three_sizes_is_not_measured(self, sweeps):
        pts = [p for p in sweeps["fast"] if p.axis(SIZE) < 1.0]  # two sizes
        pending = [RunPoint("tracer", "x", "pending", {}, p.path, 0.0) for p in pts[:1]]
        other = [RunPoint("gauge", p.id, "ok", p.record, p.path, 0.0) for p in sweeps["fast"]]
        for points in ([], pts + pending + other):
            sec = rt.section(points)
            assert [r.verdict for r in sec.rows] == ["not measured"] * 3 and not sec.figures
        assert f"{len(pts)} of {len(pts) + 1} points finished" in rt.section(pts + pending).body

    def test_figures_have_titles_units_and_legends_off_the_data(self, sections):
        figs = dict(sections["fast"].figures)
        assert set(figs) == {"mean_size", "pdf_size"}
        for fig in figs.values():
            FigureCanvasAgg(fig).draw()
            for ax in fig.axes:
                assert ax.get_title() and "[" in ax.get_xlabel() and "[" in ax.get_ylabel()
                legend = ax.get_legend()
                assert legend is not None
                assert not ax.get_window_extent().overlaps(legend.get_window_extent())

    def test_an_inconclusive_fit_says_so_on_the_figure(self, sections):
        ax = dict(sections["linear"].figures)["mean_size"].axes[0]
        assert any("inconclusive" in t.get_text() for t in ax.texts)
        ax = dict(sections["fast"].figures)["mean_size"].axes[0]
        assert not any("inconclusive" in t.get_text() for t in ax.texts)
