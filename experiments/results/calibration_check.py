"""The calibrated failure model simulated like a DEM run, and judged against it.

:func:`model_vs_dem` runs the model calibrated on a run at that run's speed, sampling interval
and duration (what ``dragcell calibrate --simulate`` does) and measures the distances of
:func:`analysis.compare.compare`; :class:`ModelCheck` holds them with the criteria they are
judged by (5 % two-sample KS limits, the spectral and correlation-length tolerances), and
:func:`_check_text` and :func:`_check_row` give the section's text and verdict rows.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.stats import ks_2samp

from analysis import avalanches, correlation
from analysis.compare import Comparison, compare
from analysis.series import GF, ForceSeries
from experiments.report.data import GAMMA, RunPoint
from experiments.report.verdicts import MIN_EVENT_SAMPLES, TOL, Row, Verdict
from spring_model.calibrate import Calibration
from spring_model.model import simulate

from .calibration_runs import SWEEPS
from .sections import md_table

#: Two-sample KS critical coefficient at 5 %: D_crit = 1.358 sqrt((n + m) / (n m)).
KS_C05 = 1.358
#: Largest RMS log10 distance of the variance-normalised, rate-collapsed spectra [decades].
#: Two spectra whose high-frequency slopes differ by the report's tolerance 0.3
#: (``TOL["psd_exponent"]``) across the ~2 decades of f/v compared differ by
#: 0.3 * 2 / (2 sqrt 3) = 0.17 decades RMS once normalised; 0.2 allows that plus Welch scatter.
SPECTRAL_MAX = 0.2
#: Largest factor between the two correlation lengths (the report's Delta x_c tolerance) [-].
DXC_FACTOR = TOL["dx_c_factor"]
PAPER_MODEL = (
    "the failure model with exponential thresholds reproduces P(F/<F>), the "
    "spectrum and the avalanche distributions (Sec. IV)"
)


@dataclass(frozen=True)
class ModelCheck:
    """The calibrated model simulated like one DEM run, and its distances to it.

    Attributes
    ----------
    point : str
        Point id of the DEM run.
    label : str
        E.g. ``γ = 0.754, replica 0``.
    model : str
        The simulated model: n, k0 [N/m], f0 [N], thresholds [N].
    comparison : Comparison or None
        :func:`analysis.compare.compare` (DEM as ``a``, model as ``b``); ``None`` on failure.
    ks_limits : dict of str -> float
        5 % two-sample KS critical distance for ``force``, ``size`` and ``duration`` [-].
    ks_duration : float
        KS distance of the release durations in seconds, unscaled [-].  Used instead of
        ``comparison.ks_avalanche_duration``: durations are whole numbers of samples, and two
        such samples scaled by slightly different means put their lattices apart, so that KS
        jumps by the weight of the one-sample bin (0.85 between two runs of one model).  The
        model is sampled at the DEM's interval, so the unscaled durations compare directly.
    moments : tuple of float
        <F> [N] and std(F)/<F> [-] of the DEM run, then of the model run.
    problem : str
        Why there is no comparison (empty otherwise).
    release_samples : float
        Mean DEM release duration in sampling intervals [-]; below
        :data:`~experiments.report.verdicts.MIN_EVENT_SAMPLES` the durations are mostly the
        lattice of whole samples and their KS distance is shown but not judged.
    """

    point: str
    label: str
    model: str
    comparison: Comparison | None
    ks_limits: dict[str, float]
    ks_duration: float = math.nan
    moments: tuple[float, ...] = ()
    problem: str = ""
    release_samples: float = math.nan

    @property
    def durations_resolved(self) -> bool:
        """Whether the DEM's releases last at least ``MIN_EVENT_SAMPLES`` samples on average."""
        return not self.release_samples < MIN_EVENT_SAMPLES

    def checks(self) -> list[tuple[str, float, str, bool | None]]:
        """(distance, value, limit text, passed) for each criterion; passed None if NaN."""
        c = self.comparison
        if c is None:
            return []
        lim = self.ks_limits
        dxc = math.nan if c.dx_c_ratio is None else c.dx_c_ratio
        rows = [
            ("KS of F/<F>", c.ks_force, f"≤ {lim['force']:.3f}", c.ks_force <= lim["force"]),
            (
                "spectral distance [decades]",
                c.log_spectral_distance,
                f"≤ {SPECTRAL_MAX}",
                c.log_spectral_distance <= SPECTRAL_MAX,
            ),
            (
                "KS of release size/mean",
                c.ks_avalanche_size,
                f"≤ {lim['size']:.3f}",
                c.ks_avalanche_size <= lim["size"],
            ),
            *(
                [
                    (
                        "KS of release duration [s]",
                        self.ks_duration,
                        f"≤ {lim['duration']:.3f}",
                        self.ks_duration <= lim["duration"],
                    )
                ]
                if self.durations_resolved
                else []
            ),
            (
                "Δx_c(DEM)/Δx_c(model)",
                dxc,
                f"in [1/{DXC_FACTOR:g}, {DXC_FACTOR:g}]",
                1 / DXC_FACTOR <= dxc <= DXC_FACTOR,
            ),
        ]
        return [(n, v, t, ok if np.isfinite(v) else None) for n, v, t, ok in rows]

    @property
    def verdict(self) -> Verdict:
        """``agree`` if every distance passes, ``disagree`` if one fails, else inconclusive."""
        passed = [ok for *_, ok in self.checks()]
        if not passed or any(ok is None for ok in passed):
            return Verdict.INCONCLUSIVE
        return Verdict.AGREE if all(passed) else Verdict.DISAGREE


def model_vs_dem(point: RunPoint, cal: Calibration, *, seed: int = 0) -> ModelCheck:
    """Simulate the calibrated model like a DEM run and compare the two series.

    Parameters
    ----------
    point : RunPoint
        The DEM run (its analysed series).
    cal : Calibration
        The model calibrated on it.
    seed : int
        Seed of the model run (``dragcell calibrate --seed``, default 0).

    Returns
    -------
    ModelCheck
        The model is run at the DEM's speed and sampling interval for the DEM's analysed
        duration (so it costs no more than the series it is compared with).
    """
    dem = point.series()
    label = _label(point)
    try:
        model = cal.model(dem.speed)
        run = simulate(model, duration=dem.duration, sample_dt=dem.dt, seed=seed).series
        desc = (
            f"n = {model.n}, k0 = {model.k0:.3g} N/m, f0 = {model.f0 / GF:.3g} gf, "
            f"thresholds {model.thresholds.spec} N"
        )
        comp = compare(dem, run)
    except Exception as exc:  # a failed comparison is reported, not raised
        return ModelCheck(point.id, label, "—", None, {}, problem=f"{type(exc).__name__}: {exc}")
    releases = [avalanches.find_avalanches(s.force, s.dt) for s in (dem, run)]
    counts = [av.count for av in releases]
    limits = {
        "force": _ks_limit(*(_independent(s) for s in (dem, run))),
        "size": _ks_limit(*counts),
        "duration": _ks_limit(*counts),
    }
    ks_duration = (
        float(ks_2samp(releases[0].duration, releases[1].duration).statistic)
        if min(counts)
        else math.nan
    )
    moments = tuple(x for s in (dem, run) for x in (s.force.mean(), s.force.std() / s.force.mean()))
    samples = releases[0].mean_duration / dem.dt if counts[0] else math.nan
    return ModelCheck(point.id, label, desc, comp, limits, ks_duration, moments, "", samples)


def _label(p: RunPoint) -> str:
    key, sym, unit, _ = SWEEPS.get(p.sweep, (GAMMA, "γ", "", ""))
    return (
        f"{p.sweep} {sym} = {p.value(key):g}{' ' + unit if unit else ''}, replica "
        f"{p.record.get('replica', '?')}"
    )


def _independent(s: ForceSeries) -> float:
    """Effective number of independent samples T / (2 t_c) of a correlated series [-]."""
    tc = correlation.correlation_time(correlation.autocorrelation(s.force, s.dt)).t_c
    return s.duration / (2 * tc) if np.isfinite(tc) and tc > 0 else float(s.force.size)


def _ks_limit(n: float, m: float) -> float:
    """5 % two-sample KS critical distance for n and m independent values [-]."""
    return KS_C05 * math.sqrt((n + m) / (n * m)) if n > 0 and m > 0 else math.nan


def _check_text(checks: list[ModelCheck]) -> str:
    head = (
        "**The calibrated model against the DEM.**  The model calibrated on a run is "
        "simulated at that run's speed and sampling interval for its analysed duration "
        "(seed 0; `Calibration.model` rounds n and refuses a negative f0, which leaves that "
        "run without a comparison) and compared "
        "with `analysis.compare.compare`.  `compare` states no thresholds; the criteria "
        "here: KS distances below the 5 % two-sample critical value "
        f"{KS_C05} sqrt((n + m)/(n m)), with n, m the effective numbers of independent "
        "samples T/(2 t_c) for F/<F> and the numbers of releases for their sizes (over "
        "their mean) and durations (in seconds: the model has the DEM's sampling interval, "
        "and `compare`'s durations over their means are whole-sample lattices that a small "
        "difference of the means puts apart); spectral distance "
        f"≤ {SPECTRAL_MAX} decades (what a slope difference "
        "of 0.3, the report's spectral tolerance, gives over two decades); correlation "
        f"lengths within a factor {DXC_FACTOR:g} (the report's tolerance).  Agree when "
        "every criterion passes."
    )
    if not checks:
        return head + "\n\nNo point to compare (none finished near γ = 0.754 or 0.68)."
    parts = [head]
    for c in checks:
        if c.comparison is None:
            parts.append(f"{c.label} (`{c.point}`): no comparison ({c.problem}).")
            continue
        rows = [
            [name, f"{v:.3g}", lim, {True: "pass", False: "fail", None: "n/a"}[ok]]
            for name, v, lim, ok in c.checks()
        ]
        dm, dcv, mm, mcv = c.moments
        parts.append(
            f"{c.label} (`{c.point}`), model {c.model}: **{c.verdict}**.  DEM <F> = "
            f"{dm / GF:.3g} gf, std(F)/<F> = {dcv:.2f}; model <F> = {mm / GF:.3g} gf, "
            f"std(F)/<F> = {mcv:.2f}.\n\n" + md_table(["distance", "value", "criterion", ""], rows)
        )
    return "\n\n".join(parts)


def _check_row(c: ModelCheck) -> Row:
    q = f"calibrated failure model against the DEM series ({c.label})"
    if c.comparison is None:
        return Row(q, PAPER_MODEL, "—", Verdict.INCONCLUSIVE, f"no comparison: {c.problem}")
    failed = [name for name, _, _, ok in c.checks() if ok is False]
    dem = "; ".join(f"{name} {v:.2g}" for name, v, _, _ in c.checks())
    note = f"model {c.model}; agree when every distance passes its criterion (section text)" + (
        f"; fails: {', '.join(failed)}" if failed else ""
    )
    if not c.durations_resolved:
        note += (
            f"; release durations not judged: the DEM's last {c.release_samples:.2g} samples "
            f"(< {MIN_EVENT_SAMPLES}, not measurable at this sampling; KS {c.ks_duration:.2g})"
        )
    return Row(q, PAPER_MODEL, dem, c.verdict, note + ".")
