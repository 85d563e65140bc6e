import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402

from analysis import plots  # noqa: E402
from analysis.avalanches import find_avalanches, k_eff, size_duration_histogram  # noqa: E402
from analysis.correlation import autocorrelation  # noqa: E402
from analysis.errors import InputError  # noqa: E402
from analysis.series import FORCE_UNITS  # noqa: E402
from analysis.spectra import power_spectrum  # noqa: E402
from analysis.stats import force_distribution  # noqa: E402


@pytest.fixture
def series(ou):
    return ou(2**14, 5.0, 0.01, var=0.04, mean=1.0, seed=0)


@pytest.fixture(autouse=True)
def no_pyplot_figures():
    before = plt.get_fignums()
    yield
    assert plt.get_fignums() == before  # plots never open pyplot-managed figures


class TestPlotDistribution:
    def test_raw_in_gram_force(self, series, tmp_path):
        dist = force_distribution(series, bins=20)
        ax = plots.plot_distribution(dist, label="run", force_unit="gf", logy=True)
        assert isinstance(ax, Axes)
        line = ax.get_lines()[0]
        gf = FORCE_UNITS["gf"]
        np.testing.assert_allclose(line.get_xdata(), dist.centers / gf)
        np.testing.assert_allclose(line.get_ydata(), dist.density * gf)
        assert ax.get_xlabel() == "$F$ [gf]" and ax.get_ylabel() == "$P(F)$ [1/gf]"
        assert ax.get_yscale() == "log"
        ax.figure.savefig(tmp_path / "p.png")
        assert (tmp_path / "p.png").stat().st_size > 0

    def test_scaled_labels(self, series):
        ax = plots.plot_distribution(force_distribution(series, scaled=True))
        assert "langle F" in ax.get_xlabel() and "[" not in ax.get_xlabel()

    def test_bad_unit(self, series):
        with pytest.raises(InputError, match="force_unit = 'lb'"):
            plots.plot_distribution(force_distribution(series), force_unit="lb")


class TestPlotSpectrum:
    def test_raw_and_collapses(self, series):
        spec = power_spectrum(series, 0.01)
        ax = plots.plot_spectrum(spec, label="raw")
        assert ax.get_xscale() == ax.get_yscale() == "log"
        assert ax.get_ylabel() == "PSD [N$^2$/Hz]" and ax.get_xlabel() == "$f$ [Hz]"
        assert ax.get_lines()[0].get_xdata()[0] > 0  # the f = 0 bin is left out
        ax = plots.plot_spectrum(spec, collapse="rate", omega0=5e-4)
        np.testing.assert_allclose(ax.get_lines()[0].get_xdata(), spec.freq[1:] / 5e-4)
        assert "omega_0" in ax.get_xlabel() and "[N$^2$]" in ax.get_ylabel()
        ax = plots.plot_spectrum(spec, collapse="amplitude", mean_square=np.mean(series**2))
        assert "[1/Hz]" in ax.get_ylabel()

    def test_missing_scale(self, series):
        with pytest.raises(InputError, match="omega0 = None"):
            plots.plot_spectrum(power_spectrum(series, 0.01), collapse="rate")
        with pytest.raises(InputError, match="collapse = 'time'"):
            plots.plot_spectrum(power_spectrum(series, 0.01), collapse="time")


class TestPlotCorrelation:
    def test_time_and_displacement(self, series):
        corr = autocorrelation(series, 0.01, max_lag=500)
        assert plots.plot_correlation(corr).get_xlabel() == "$t$ [s]"
        ax = plots.plot_correlation(corr, speed=1e-3, label="v = 1 mm/s")
        np.testing.assert_allclose(ax.get_lines()[0].get_xdata(), corr.lag * 1e-3)
        assert "[m]" in ax.get_xlabel()


class TestPlotAvalanches:
    @pytest.mark.parametrize(
        "quantity, unit", [("size", "[N]"), ("duration", "[s]"), ("rate", "[N/s]")]
    )
    def test_quantities(self, series, quantity, unit):
        av = find_avalanches(series, 0.01)
        ax = plots.plot_avalanches(av, quantity=quantity)
        assert unit in ax.get_xlabel() and ax.get_yscale() == "log"
        ax = plots.plot_avalanches(av, quantity=quantity, scaled=True)
        assert "overline" in ax.get_xlabel() or "langle" in ax.get_xlabel()

    def test_bad_quantity(self, series):
        with pytest.raises(InputError, match="quantity = 'area'"):
            plots.plot_avalanches(find_avalanches(series, 0.01), quantity="area")


class TestPlotHistogram2d:
    def test_greyscale_map(self, series):
        h = size_duration_histogram(find_avalanches(series, 0.01))
        ax = plots.plot_histogram2d(h, label="omega = 5e-4 Hz")
        mesh = ax.collections[0]
        assert mesh.get_cmap().name == "gray_r"
        assert ax.get_xlabel() == r"$\Delta t$ [s]" and ax.get_ylabel() == r"$\Delta F$ [N]"


class TestPlotKEff:
    def test_line_through_points(self):
        v = np.array([1e-4, 2e-4, 4e-4])
        r = 30.0 * v + np.array([1e-5, -1e-5, 0.0])
        fit = k_eff(v, r)
        ax = plots.plot_k_eff(v, r, label="build-ups")
        line = ax.get_lines()[1]
        np.testing.assert_allclose(line.get_ydata(), fit.intercept + fit.slope * line.get_xdata())
        assert "N/m" in line.get_label() and ax.get_xlabel() == "$v$ [m/s]"
