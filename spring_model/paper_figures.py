"""The paper's model figures (section IV, Figs. 21-29), regenerated from the exact model.

Every figure is computed with the shared analysis pipeline, so the same functions that analyse
the DEM and a lab's gauge log produce these curves.  Parameters follow the paper's model
(n = 10, k0 = 1, thresholds of order 0.5), read in SI: k0 in N/m, thresholds in N, v in m/s.
Fig. 21 (the cartoon of the model) has no data and is drawn as a schematic of one spring's
force history.
"""

from __future__ import annotations

import textwrap
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from analysis import avalanches, fits, spectra, stats
from analysis.atomic import replacing
from analysis.runfile import refuse_existing

from .model import SpringModel, simulate
from .thresholds import Exponential, LogDecay, Uniform

SPEEDS = (2.5e-4, 5e-4, 1e-3, 2e-3)  # [m/s]
DECAY_SPEEDS = tuple(np.logspace(-4, -2, 5))  # two decades [m/s]
#: Fewest events at a speed for its rate peak to enter a k_eff verdict: the half-sample mode
#: of fewer rates is set by a handful of them (the report draws no event histogram of < 5).
MIN_EVENTS = 10


def model_figures(
    out: Path, *, seed: int = 0, quick: bool = False, force: bool = False
) -> list[Path]:
    """Write figures 21-29 as PNG files into ``out``; return their paths.

    An existing figure of the same name is replaced only with ``force`` (all are checked
    before any is drawn); each is written under a temporary name first.
    """
    out = Path(out)
    cycles = 300 if quick else 4000  # mean loading cycles per spring in each run
    makers = [
        _fig21_cartoon,
        _fig22_series_and_pdfs,
        _fig23_spectra,
        _fig24_avalanches,
        _fig25_rates,
        _fig26_no_decay,
        _fig27_decay_sketch,
        _fig28_decay_pdfs,
        _fig29_decay_mean,
    ]
    paths = [out / f"fig{k}_{m.__name__.split('_', 2)[2]}.png" for k, m in enumerate(makers, 21)]
    for path in paths:
        refuse_existing(path, force)
    out.mkdir(parents=True, exist_ok=True)
    for make, path in zip(makers, paths, strict=True):
        fig = make(seed=seed, cycles=cycles)
        with replacing(path) as tmp:
            fig.savefig(tmp, dpi=110, bbox_inches="tight", format="png")
    return paths


def _subplots(*args, **kwargs):
    """``pyplot.subplots`` without pyplot: a figure on its own Agg canvas, and its axes."""
    fig = Figure(figsize=kwargs.pop("figsize", None))
    FigureCanvasAgg(fig)
    return fig, fig.subplots(*args, **kwargs)


def _run(model: SpringModel, cycles: int, seed: int):
    # 50 samples per mean loading cycle at every speed, so the sampled series differ between
    # speeds only by the time scale -- what the rate collapse tests
    cycle = model.mean_interval()
    return simulate(model, duration=cycles * cycle, sample_dt=cycle / 50, seed=seed).series


def _exp_model(v: float, **kw) -> SpringModel:
    return SpringModel(n=kw.pop("n", 10), k0=1.0, v=v, thresholds=Exponential(0.5), **kw)


def _fig21_cartoon(seed: int, cycles: int):
    model = SpringModel(n=1, k0=1.0, v=1e-3, thresholds=Uniform(0.1, 0.9))
    s = simulate(model, duration=3000.0, sample_dt=1.0, seed=seed, burn_in=0.0).series
    fig, ax = _subplots(figsize=(6, 3))
    ax.plot(s.time, s.force, "k-")
    ax.set(
        xlabel="time [s]",
        ylabel="spring force f [N]",
        title="Fig. 21b: one spring loads at k0 v, fails at its threshold g, resets to f0",
    )
    return fig


def _fig22_series_and_pdfs(seed: int, cycles: int):
    fig, axes = _subplots(2, 2, figsize=(11, 7))
    v = 1e-3
    for (g0, g1), off in (((0.49, 0.51), 0.0), ((0.3, 0.7), 6.0), ((0.1, 0.9), 12.0)):
        model = SpringModel(n=10, k0=1.0, v=v, thresholds=Uniform(g0, g1))
        s = simulate(model, duration=5000.0, sample_dt=5.0, seed=seed, burn_in=0.0).series
        axes[0, 0].plot(s.time, s.force + off, lw=0.8, label=f"[g0, g1] = [{g0}, {g1}] N")
    axes[0, 0].set(
        xlabel="time [s]", ylabel="F + offset [N]", title="(a) uniform thresholds, narrow to wide"
    )
    axes[0, 0].legend(fontsize=8)
    s = _run(SpringModel(n=10, k0=1.0, v=v, thresholds=Uniform(0.1, 0.9)), cycles, seed)
    d = stats.force_distribution(s.force)
    axes[0, 1].plot(d.centers, d.density, "o-", ms=3)
    axes[0, 1].set(xlabel="F [N]", ylabel="P(F) [1/N]", title="(b) uniform [0.1, 0.9] N, n=10")
    s = _run(_exp_model(v), cycles, seed)
    axes[1, 0].plot(s.time[:2000], s.force[:2000], lw=0.8)
    axes[1, 0].set(xlabel="time [s]", ylabel="F [N]", title="(c) exponential thresholds")
    for n in (1, 3, 10, 30):
        s = _run(_exp_model(v, n=n), cycles, seed + n)
        d = stats.force_distribution(s.force, scaled=True)
        axes[1, 1].semilogy(d.centers, d.density, "o-", ms=3, label=f"n = {n}")
    axes[1, 1].set(xlabel="F/<F>", ylabel="P(F/<F>)", title="(d) exponential thresholds, several n")
    axes[1, 1].legend(fontsize=8)
    fig.suptitle("Fig. 22: force series and force distributions of the model")
    fig.tight_layout()
    return fig


def _fig23_spectra(seed: int, cycles: int):
    fig, (a, b) = _subplots(1, 2, figsize=(11, 4))
    for k, v in enumerate(SPEEDS):
        s = _run(_exp_model(v), cycles, seed + k)
        spec = spectra.power_spectrum(s.force, s.dt)
        keep = spec.freq > 0
        a.loglog(spec.freq[keep], spec.psd[keep], lw=0.8, label=f"v = {v:g} m/s")
        x, y = spectra.collapse_by_rate(spec, v)
        b.loglog(x[keep], y[keep], lw=0.8, label=f"v = {v:g} m/s")
    # reference slope anchored on the last collapsed curve one decade below its top end
    xr = np.array([x[keep][-1] / 30, x[keep][-1] / 3])
    y_anchor = np.interp(xr[0], x[keep], y[keep])
    b.loglog(xr, 3 * y_anchor * (xr / xr[0]) ** -2.0, "k--", label="slope -2")
    a.set(xlabel="f [Hz]", ylabel="P [N$^2$/Hz]", title="(a) power spectra")
    b.set(xlabel="f / v [1/m]", ylabel="v P [N$^2$ m/(Hz s)]", title="(b) collapse by drive rate")
    for ax in (a, b):
        ax.legend(fontsize=8)
    fig.suptitle("Fig. 23: model power spectra")
    fig.tight_layout()
    return fig


def _fig24_avalanches(seed: int, cycles: int):
    fig, (a, b) = _subplots(1, 2, figsize=(11, 4))
    for k, v in enumerate(SPEEDS):
        s = _run(_exp_model(v), cycles, seed + k)
        av = avalanches.find_avalanches(s.force, s.dt, kind="release")
        d = avalanches.size_distribution(av)
        a.semilogy(d.centers, d.density, "o-", ms=3, label=f"v = {v:g} m/s")
        d = avalanches.duration_distribution(av, scaled=True)
        b.semilogy(d.centers, d.density, "o-", ms=3, label=f"v = {v:g} m/s")
    a.set(xlabel="avalanche size [N]", ylabel="P(size) [1/N]", title="(a) sizes (not scaled)")
    b.set(xlabel="duration / mean duration", ylabel="P (scaled)", title="(b) durations, scaled")
    for ax in (a, b):
        ax.legend(fontsize=8)
    fig.suptitle("Fig. 24: avalanche size and duration distributions of the model")
    fig.tight_layout()
    return fig


def k_eff_note(fit, truth: float, counts: list[int]) -> str | None:
    """Say why a k_eff fit drawn against the model's truth [N/m] is not a measurement of it.

    Parameters
    ----------
    fit : analysis.fits.LinearFit
        Rate peaks [N/s] against speed [m/s] (:func:`analysis.avalanches.k_eff`).
    truth : float
        n k0 of the model [N/m].
    counts : list of int
        Events behind the rate peak at each speed.

    Returns
    -------
    str or None
        ``None`` when the truth lies inside the fit's 95 % interval (Student t with m - 2
        degrees of freedom for m speeds) and every speed has ``MIN_EVENTS``; else why not.

    Examples
    --------
    >>> from analysis.fits import LinearFit
    >>> print(k_eff_note(LinearFit(57.4, 2.1, 0.0, 0.0), 10.0, [900] * 4))
    biased: 57.4 +- 2.1 N/m, the truth 10 N/m lies outside its 95% interval (+- 9 N/m)
    >>> k_eff_note(LinearFit(10.1, 0.2, 0.0, 0.0), 10.0, [900] * 4) is None
    True
    """
    from scipy import stats as sps

    if min(counts) < MIN_EVENTS:
        return (
            f"inconclusive: {min(counts)} events at one speed (fewer than {MIN_EVENTS} "
            "make its rate peak a guess)"
        )
    dof = len(counts) - 2
    if dof < 1 or not np.isfinite(fit.stderr):
        return "inconclusive: a line through two speeds has no error to judge it by"
    half = float(sps.t.ppf(0.975, dof)) * fit.stderr
    if abs(fit.slope - truth) <= max(half, 1e-9 * abs(truth)):  # exact fits: rounding only
        return None
    return (
        f"biased: {fit.slope:.3g} +- {fit.stderr:.2g} N/m, the truth {truth:g} N/m lies "
        f"outside its 95% interval (+- {half:.2g} N/m)"
    )


def _fig25_rates(seed: int, cycles: int):
    fig, (a, b) = _subplots(1, 2, figsize=(11, 4))
    peaks, counts = {"release": [], "buildup": []}, {"release": [], "buildup": []}
    for k, v in enumerate(SPEEDS):
        s = _run(_exp_model(v), cycles, seed + k)
        for kind in peaks:
            av = avalanches.find_avalanches(s.force, s.dt, kind=kind)
            peaks[kind].append(avalanches.rate_peak(av))
            counts[kind].append(av.count)
            if kind == "release":
                d = avalanches.rate_distribution(av)
                a.semilogx(d.centers, d.density * d.centers, "o-", ms=3, label=f"v = {v:g} m/s")
    a.set(
        xlabel="avalanche rate [N/s]",
        ylabel="rate x P(rate)",
        title="(a) release-rate distributions",
    )
    a.legend(fontsize=8)
    v = np.array(SPEEDS)
    notes = []
    for kind, marker in (("release", "o"), ("buildup", "s")):
        lf = avalanches.k_eff(v, np.array(peaks[kind]))
        b.plot(
            v, peaks[kind], marker, label=f"{kind}: k_eff = {lf.slope:.3g} +- {lf.stderr:.2g} N/m"
        )
        b.plot(v, lf.intercept + lf.slope * v, "k:", lw=0.8)
        note = k_eff_note(lf, truth=10 * 1.0, counts=counts[kind])
        if note is not None:
            notes.append(f"{kind} k_eff {note}")
    if any(n.startswith("release k_eff biased") for n in notes):
        # the model's failures are instantaneous: a release is a drop within one sample
        # (cycle/50 here, so ~1/v), and its rate measures the sampling, not n k0
        notes.append("(model releases are instantaneous: their rate is a drop per sample)")
    if notes:  # under the panel, where it hides neither points nor legend
        b.text(
            0.0,
            -0.3,
            "\n".join(textwrap.fill(n, 80) for n in notes),
            transform=b.transAxes,
            va="top",
            ha="left",
            fontsize=8,
            color="firebrick",
        )
    b.set(xlabel="v [m/s]", ylabel="rate peak [N/s]", title="(b) k_eff (model truth n k0 = 10 N/m)")
    b.legend(fontsize=8)
    fig.suptitle("Fig. 25: avalanche rates and the force-chain force constant")
    fig.tight_layout()
    return fig


def _fig26_no_decay(seed: int, cycles: int):
    return _mean_vs_speed_figure(seed, cycles, None, "Fig. 26: no decay -- rate independent")


def _fig27_decay_sketch(seed: int, cycles: int):
    decay = LogDecay(t0=1e6, tau1=1.0)
    tau = np.logspace(0, 5, 300)
    g = 0.5 * (1 - decay.amplitude * np.log1p(tau / decay.tau1))
    fig, ax = _subplots(figsize=(6, 4))
    ax.plot(tau, g, "k-", label="threshold g(tau), drawn g = 0.5 N")
    for v, ls in ((1e-4, "--"), (1e-5, ":")):
        ax.plot(tau, 1.0 * v * tau, ls, label=f"spring load k0 v tau, v = {v:g} m/s")
    ax.set(
        xscale="log",
        ylim=(0, 0.6),
        xlabel="spring age tau [s]",
        ylabel="force [N]",
        title="Fig. 27: slower loading fails at a lower (decayed) threshold",
    )
    ax.legend(fontsize=8)
    return fig


def _decay_model(v: float) -> SpringModel:
    return _exp_model(v, decay=LogDecay(t0=1e6, tau1=1.0))


def _fig28_decay_pdfs(seed: int, cycles: int):
    fig, (a, b) = _subplots(1, 2, figsize=(11, 4))
    for k, v in enumerate(DECAY_SPEEDS):
        s = _run(_decay_model(v), cycles, seed + k)
        d = stats.force_distribution(s.force)
        a.plot(d.centers, d.density, "-", label=f"v = {v:.2g} m/s")
        d = stats.force_distribution(s.force, scaled=True)
        b.semilogy(d.centers, d.density, "-", label=f"v = {v:.2g} m/s")
    a.set(xlabel="F [N]", ylabel="P(F) [1/N]", title="(a) decaying thresholds")
    b.set(xlabel="F/<F>", ylabel="P(F/<F>)", title="(b) rescaled")
    for ax in (a, b):
        ax.legend(fontsize=8)
    fig.suptitle("Fig. 28: force distributions with decaying thresholds")
    fig.tight_layout()
    return fig


def _fig29_decay_mean(seed: int, cycles: int):
    return _mean_vs_speed_figure(
        seed, cycles, _decay_model, "Fig. 29: decaying thresholds -- <F> grows like ln v"
    )


def _mean_vs_speed_figure(seed: int, cycles: int, make, title: str):
    make = make or _exp_model
    v = np.array(DECAY_SPEEDS)
    means = np.array([_run(make(float(x)), cycles, seed + k).force.mean() for k, x in enumerate(v)])
    fig, (a, b) = _subplots(1, 2, figsize=(11, 4))
    a.plot(v, means, "o")
    a.set(xlabel="v [m/s]", ylabel="<F> [N]", ylim=(0, 1.3 * means.max()), title="(a) lin")
    b.semilogx(v, means, "o")
    lf = fits.log_fit(v, means)
    b.semilogx(
        v,
        lf.a + lf.b * np.log(v),
        "k--",
        label=f"<F> = {lf.a:.3g} + ({lf.b:.3g} +- {lf.b_err:.2g}) ln v",
    )
    b.set(xlabel="v [m/s]", ylabel="<F> [N]", title="(b) log-lin")
    b.legend(fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    return fig
