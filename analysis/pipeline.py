"""The one analysis pipeline every force series goes through, and the fits across runs.

``summarize`` turns one :class:`~analysis.series.ForceSeries` -- from the DEM, the spring
model or a lab's gauge log alike -- into a :class:`RunSummary`; ``cross_run`` fits what needs
several runs (k_eff from the rate peaks against drive speed, <F> against ln v).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Iterable
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from . import avalanches, correlation, fits, runlength, spectra, stats
from .errors import InputError
from .jsondata import jsonable
from .series import ForceSeries, startup_cut


@dataclass(frozen=True)
class EventSummary:
    """Statistics of the release (avalanche) or build-up events of one series.

    Attributes
    ----------
    count : int
        Number of events.
    mean_size : float
        Mean size (total force change) [N].
    mean_duration : float
        Mean duration [s].
    rate_peak : float
        Mode of the rate (size/duration) distribution [N/s].
    """

    count: int
    mean_size: float
    mean_duration: float
    rate_peak: float


@dataclass(frozen=True)
class RunSummary:
    """Every single-series statistic of the pipeline (SI units throughout).

    Attributes
    ----------
    mean, std : float
        Mean and (population) standard deviation of the force [N].
    mean_square : float
        <F^2> [N^2], the paper's spectral scale factor.
    psd_exponent, psd_exponent_err : float
        High-frequency log-log slope of the spectrum and its standard error [-].
    psd_band : tuple of float
        Frequency band [Hz] of that fit.
    psd_band_note : str or None
        Why the default band was widened (or the fit impossible): the warning
        :func:`~analysis.spectra.spectral_exponent` issued; ``None`` when the band is the rule's.
    correlation_time, correlation_time_err : float
        t_c of the exponential fit to C(t) [s].
    correlation_length : float or None
        dx_c = v t_c [m]; ``None`` when the drive speed is unknown.
    avalanches, buildups : EventSummary
        Release and build-up event statistics.
    transient, transient_samples : float, int
        Start-up left out before the analysis: drive [m] and samples [-]
        (:func:`analysis.series.startup_cut`).
    notes : tuple of str
        One line per statistic resting on too few correlation times or events, with how much
        longer to run (:func:`analysis.runlength.length_notes`); empty if none.
    """

    label: str
    source: str
    n_samples: int
    dt: float
    speed: float | None
    mean: float
    std: float
    mean_square: float
    psd_exponent: float
    psd_exponent_err: float
    psd_band: tuple[float, float]
    correlation_time: float
    correlation_time_err: float
    correlation_length: float | None
    avalanches: EventSummary
    buildups: EventSummary
    psd_band_note: str | None = None
    transient: float = 0.0
    transient_samples: int = 0
    notes: tuple[str, ...] = ()
    parameters: dict[str, Any] = field(default_factory=dict, repr=False)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary; NaN becomes ``None``."""
        out = asdict(self)
        out.pop("parameters")
        return jsonable(out)


def summarize(
    series: ForceSeries,
    *,
    label: str = "",
    band: tuple[float, float] | None = None,
    resolution: float = 0.0,
    transient: float | None = None,
) -> RunSummary:
    """Run the whole single-series analysis on ``series``, its start-up left out.

    Parameters
    ----------
    series : ForceSeries
        The force series [N] at uniform sampling [s].
    label : str
        Name for reports (e.g. the file name).
    band : (float, float), optional
        Frequency band [Hz] for the spectral exponent; default
        :func:`analysis.spectra.default_band` above the correlation corner and below a third
        of the gauge resonance, when the series' parameters hold it (``gauge_resonance_hz``,
        as DEM runs do).
    resolution : float
        Force resolution [N] of the gauge: smaller steps do not start or extend an event.
    transient : float or None
        Start-up drive to leave out first [m] (:func:`analysis.series.startup_cut`); ``None``
        (the default) is the rule of every command and sweep: 3.5 cm of a DEM run, nothing of
        other series.  0 analyses every sample.
    """
    cut = startup_cut(series, transient)
    series = cut.series
    f, dt = series.force, series.dt
    mom = stats.moments(f)
    # only the lags the default fit uses: t_c of the full C(t) at ~1/10 of its cost
    tc = correlation.correlation_time(correlation.initial_decay(f, dt))
    spec = spectra.power_spectrum(f, dt)
    corner = tc.t_c if np.isfinite(tc.t_c) else None
    sfit = spectra.spectral_exponent(
        spec, band, corner=corner, resonance=gauge_resonance(series.parameters)
    )
    length = (
        correlation.correlation_length(tc.t_c, series.speed)
        if series.speed is not None and np.isfinite(tc.t_c)
        else None
    )
    releases, buildups = (
        _events(f, dt, "release", resolution),
        _events(f, dt, "buildup", resolution),
    )
    short = runlength.length_notes(
        series.duration,
        tc.t_c,
        releases.count,
        buildups.count,
        speed=series.speed,
        startup=cut.transient,
    )
    for note in short.notes:  # a number resting on too little says so where it is read
        warnings.warn(f"{label}: {note}" if label else note, RuntimeWarning, stacklevel=2)
    return RunSummary(
        label=label,
        source=series.source,
        n_samples=f.size,
        dt=dt,
        speed=series.speed,
        mean=mom.mean,
        std=mom.std,
        mean_square=mom.mean_square,
        psd_exponent=sfit.exponent,
        psd_exponent_err=sfit.stderr,
        psd_band=sfit.band,
        correlation_time=tc.t_c,
        correlation_time_err=tc.stderr,
        correlation_length=length,
        avalanches=releases,
        buildups=buildups,
        psd_band_note=sfit.note,
        transient=cut.transient,
        transient_samples=cut.samples,
        notes=short.notes,
        parameters=series.parameters,
    )


def gauge_resonance(parameters: dict[str, Any]) -> float | None:
    """Return the gauge resonance [Hz] a run's parameters record, or ``None`` if none is valid."""
    value = parameters.get("gauge_resonance_hz")
    if (
        isinstance(value, int | float)
        and not isinstance(value, bool)
        and value > 0
        and math.isfinite(value)
    ):
        return float(value)
    return None


def _events(force: np.ndarray, dt: float, kind: str, resolution: float) -> EventSummary:
    av = avalanches.find_avalanches(force, dt, kind=kind, resolution=resolution)
    if av.size.size == 0:
        return EventSummary(0, math.nan, math.nan, math.nan)
    return EventSummary(
        int(av.size.size),
        float(av.size.mean()),
        float(av.duration.mean()),
        float(avalanches.rate_peak(av)),
    )


@dataclass(frozen=True)
class SceneIdentity:
    """Which parameters of a producer's runs make the scene, and which may differ within it.

    The cross-run fits compare runs of one scene at several drive rates.  What makes a scene
    is the producer's knowledge, not the analysis's: each producer hands its identity over as
    data (``dem_cell.runfile.SCENE_IDENTITY``, ``spring_model.model.SCENE_IDENTITY``), and
    the caller passes them on to :func:`report`, :func:`cross_run` and :func:`mixed_runs`.

    Attributes
    ----------
    source : str
        The run source it describes (the run file's ``source``: ``"dem"``, ``"model"``).
    prefix : str
        Dotted prefix of the flattened run parameters that describe the scene (``""``: all).
    free : tuple of str
        Dotted keys in which runs of one scene may still differ (a trailing dot takes a whole
        table): the drive rate, which the cross-run fits are across, and each run's seed,
        length and bookkeeping.

    Examples
    --------
    >>> model = SceneIdentity("model", "", ("v", "seed"))
    >>> model.of({"n": 10, "k0": 1.0, "v": 1e-3, "seed": 3})
    {'n': 10, 'k0': 1.0}
    """

    source: str
    prefix: str
    free: tuple[str, ...]

    def of(self, parameters: dict[str, Any]) -> dict[str, Any]:
        """Return the parameters that make a run's scene, flattened to dotted keys.

        Two runs of one scene at different drive rates give the same dictionary.
        """
        return {
            k: v
            for k, v in _flatten(parameters).items()
            if k.startswith(self.prefix)
            and not any(k == f or (f.endswith(".") and k.startswith(f)) for f in self.free)
        }


def mixed_runs(summaries: list[RunSummary], identities: Iterable[SceneIdentity]) -> str | None:
    """Say why ``summaries`` must not share a cross-run fit, or return ``None`` if they may.

    A fit across runs (k_eff from rate peaks against speed, <F> against ln v) compares runs
    that differ in the drive rate only: runs from different sources (DEM and model), or of
    scenes that differ in anything but the rate, seed and run length, would pool unlike
    things without a word.  ``identities`` say what makes each producer's scene
    (:class:`SceneIdentity`); runs of a source without one (gauge logs) carry no scene to
    compare.
    """
    sources = sorted({s.source for s in summaries})
    if len(sources) > 1:
        which = "; ".join(
            f"{src}: {', '.join(s.label for s in summaries if s.source == src)}" for src in sources
        )
        return (
            f"the runs come from different sources ({which}); analyse each source's "
            "runs on their own"
        )
    identity = next((i for i in identities if i.source == sources[0]), None)
    if identity is None:
        return None
    scenes = [identity.of(s.parameters) for s in summaries]
    for s, sc in zip(summaries[1:], scenes[1:], strict=True):
        key = next(
            (k for k in sorted(set(scenes[0]) | set(sc)) if scenes[0].get(k) != sc.get(k)), None
        )
        if key is not None:
            return (
                f"the runs are of different scenes ({summaries[0].label}: {key} = "
                f"{scenes[0].get(key)!r}, {s.label}: {sc.get(key)!r}); fits across runs "
                "need runs that differ in the drive rate only"
            )
    return None


def cross_run(summaries: list[RunSummary], identities: Iterable[SceneIdentity]) -> dict[str, Any]:
    """Fits across runs: k_eff (releases and build-ups) and <F> against ln v.

    k_eff needs at least two distinct known drive speeds; the logarithmic fit of the mean
    force against speed needs three.  Missing inputs give ``None``.  Runs that must not be
    pooled (:func:`mixed_runs`, by the producers' ``identities``) give ``None`` too, and
    ``refused`` says why.
    """
    known = [s for s in summaries if s.speed is not None]
    speeds = np.array([s.speed for s in known])
    out: dict[str, Any] = {
        "k_eff": None,
        "k_eff_err": None,
        "k_eff_buildup": None,
        "k_eff_buildup_err": None,
        "mean_vs_log_speed": None,
        "refused": None,
    }
    if np.unique(speeds).size < 2:
        return out
    out["refused"] = mixed_runs(summaries, identities)
    if out["refused"] is not None:
        return out
    for key, attr in (("k_eff", "avalanches"), ("k_eff_buildup", "buildups")):
        peaks = np.array([getattr(s, attr).rate_peak for s in known])
        ok = np.isfinite(peaks)
        if np.unique(speeds[ok]).size >= 2:
            lf = avalanches.k_eff(speeds[ok], peaks[ok])
            out[key], out[f"{key}_err"] = lf.slope, lf.stderr
    if np.unique(speeds).size >= 3:
        lf = fits.log_fit(speeds, np.array([s.mean for s in known]))
        out["mean_vs_log_speed"] = {
            "a": lf.a,
            "b": lf.b,
            "a_err": lf.a_err,
            "b_err": lf.b_err,
            "model": "<F> = a + b ln(v / (1 m/s)) [N]",
        }
    return jsonable(out)


def _flatten(table: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in table.items():
        if isinstance(value, dict):
            out.update(_flatten(value, f"{prefix}{key}."))
        else:
            out[f"{prefix}{key}"] = value
    return out


UNITS = {
    "mean": "N",
    "std": "N",
    "mean_square": "N^2",
    "psd_exponent": "1 (d ln P/d ln f)",
    "psd_band": "Hz",
    "correlation_time": "s",
    "correlation_length": "m",
    "dt": "s",
    "speed": "m/s",
    "mean_size": "N",
    "mean_duration": "s",
    "rate_peak": "N/s",
    "transient": "m",
    "k_eff": "N/m",
    "k_eff_buildup": "N/m",
}


def report(summaries: list[RunSummary], identities: Iterable[SceneIdentity]) -> dict[str, Any]:
    """Build the ``dragcell analyze --json`` object: one run at top level, or ``runs`` + fits.

    ``identities`` is passed on to :func:`cross_run`: what makes each producer's scene.
    """
    if not summaries:
        raise InputError("no series to analyse")
    fits_ = cross_run(summaries, identities)
    if len(summaries) == 1:
        return {**summaries[0].to_dict(), **fits_, "units": UNITS}
    return {"runs": [s.to_dict() for s in summaries], **fits_, "units": UNITS}
