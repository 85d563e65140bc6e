"""The paper's failure model (Sec. IV) calibrated on every DEM run, and run against it.

Geng & Behringer model the drag as n springs of stiffness k0 loaded at the drive speed that
fail at random thresholds g = f0 + excess (exponential in modification I) and reset to f0.
:func:`calibrate_points` calibrates that model on the analysed series of every finished point
of the packing and tracer sweeps (:data:`SWEEPS`), one run at a time, exactly as
``dragcell calibrate --per-run`` does (:func:`spring_model.calibrate.calibrate`, default
options); a run whose calibration fails or comes out non-finite is kept, with the reason
(:class:`RunCalibration`).  :func:`model_vs_dem` simulates the calibrated model like the DEM
run (its speed, sampling interval and duration: what ``dragcell calibrate --simulate`` does)
and measures the distances of :func:`analysis.compare.compare`; :class:`ModelCheck` holds them
with the criteria they are judged by (5 % two-sample KS limits, the spectral and
correlation-length tolerances) and :func:`check_row` turns one into its verdict row.
:func:`section` tabulates both, with the figures of the model's parameters against the sweep
axis, and :func:`calibration_table` gives the per-run rows.  The module reads from the run of
one point up to the page's section.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.stats import ks_2samp

from analysis import avalanches, correlation
from analysis.compare import Comparison, compare
from analysis.series import GF, ForceSeries
from analysis.stats import mean_sem
from experiments.comparison.run_points import RunPoint
from experiments.comparison.verdicts import MIN_EVENT_SAMPLES, TOL, Row, Verdict
from experiments.sweeps.grid import GAMMA, SIZE
from spring_model.calibrate import Calibration, calibrate
from spring_model.model import simulate

from .section import Section, by_value, figure, finished, md_table, progress

#: The sweeps calibrated and their axis: scene key, symbol, unit, figure stem.
SWEEPS = {
    "packing": (GAMMA, "γ", "", "calibration_gamma"),
    "tracer": (SIZE, "a", "cm", "calibration_a"),
}


@dataclass(frozen=True)
class RunCalibration:
    """The model calibrated on one DEM run (or why it could not be).

    Attributes
    ----------
    sweep, point : str
        Sweep name and point id.
    replica : int
        Replica index of the point.
    axis : float
        The sweep's axis value: packing fraction gamma [-] or tracer diameter a [cm].
    calibration : Calibration or None
        The result of :func:`spring_model.calibrate.calibrate` (SI units); ``None`` if it
        raised.
    problem : str
        Empty when the calibration is usable; else why not (the exception, or the fields
        that are not finite).
    """

    sweep: str
    point: str
    replica: int
    axis: float
    calibration: Calibration | None
    problem: str = ""

    @property
    def ok(self) -> bool:
        """Whether the calibration is usable (finite n, k_eff, f0 and law parameters)."""
        return self.calibration is not None and not self.problem

    @property
    def mean_excess(self) -> tuple[float, float]:
        """Mean threshold excess m1 = E[g - f0] and its standard error [N], any family."""
        c = self.calibration
        if c is None:
            return math.nan, math.nan
        p, e = c.law_params, c.law_params_err
        if "mean" in p:
            return p["mean"], e.get("mean", math.nan)
        return (p["lower"] + p["upper"]) / 2, math.hypot(e["lower"], e["upper"]) / 2


def calibrate_point(point: RunPoint, sweep_axis: str | None = None) -> RunCalibration:
    """Calibrate the failure model on one finished point's analysed series.

    Parameters
    ----------
    point : RunPoint
        A finished point; its series (transient dropped) must know its drive speed.
    sweep_axis : str, optional
        Scene key of the axis to record (default: that of the point's sweep in ``SWEEPS``,
        else the packing fraction).

    Returns
    -------
    RunCalibration
        Never raises for a bad run: the exception's type and message are in ``problem``.
    """
    key = sweep_axis or SWEEPS.get(point.sweep, (GAMMA,))[0]
    rep = point.record.get("replica")
    value = point.axis(key)
    head = dict(
        sweep=point.sweep,
        point=point.id,
        replica=-1 if rep is None else int(rep),
        axis=math.nan if value is None else float(value),
    )
    try:
        cal = calibrate([point.series()])
    except Exception as exc:  # any failure is a result to list, not a crash of the page
        return RunCalibration(
            **head, calibration=None, problem=f"{type(exc).__name__}: {exc}".splitlines()[0]
        )
    values = {"n": cal.n, "k_eff": cal.k_eff, "f0": cal.f0, **cal.law_params}
    bad = [name for name, v in values.items() if not np.isfinite(v)]
    if bad:
        problem = f"not finite: {', '.join(bad)}"
    elif not (cal.n > 0 and cal.k_eff > 0):
        problem = f"n = {cal.n:.3g}, k_eff = {cal.k_eff:.3g} N/m: both must be > 0"
    else:
        problem = ""
    return RunCalibration(**head, calibration=cal, problem=problem)


def calibrate_points(points: list[RunPoint]) -> list[RunCalibration]:
    """Calibrate every finished point of the packing and tracer sweeps (sweep, axis order)."""
    out = []
    for sweep, (key, *_) in SWEEPS.items():
        for _, group in by_value(finished(points, sweep), key).items():
            out += [calibrate_point(p, key) for p in group]
    return out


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
        :data:`~experiments.comparison.verdicts.MIN_EVENT_SAMPLES` the durations are mostly the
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
        f"{p.sweep} {sym} = {p.axis(key):g}{' ' + unit if unit else ''}, replica "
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


def check_row(c: ModelCheck) -> Row:
    """Return the paper-vs-DEM row of one check: agree when every distance passes its criterion.

    Release durations shorter on average than ``MIN_EVENT_SAMPLES`` samples are shown in the
    note but not judged; a check without a comparison is inconclusive, with its reason.
    """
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


def _figure(cals: list[RunCalibration], sym: str, unit: str):
    fig, axes = figure(1, 3, size=(11, 3.9))
    good = [c for c in cals if c.ok]
    values = sorted({c.axis for c in good})
    xlabel = f"{'packing fraction' if sym == 'γ' else 'tracer diameter'} {sym}" + (
        f" [{unit}]" if unit else ""
    )
    panels = [
        ("(a) effective springs n", "n [-]", [("n", lambda c: c.calibration.n, "C0", "o", 1.0)]),
        (
            "(b) collective stiffness k_eff = n k0",
            "k_eff [N/m]",
            [("k_eff", lambda c: c.calibration.k_eff, "C1", "s", 1.0)],
        ),
        (
            "(c) threshold scale",
            "force [gf]",
            [
                ("reset force f0", lambda c: c.calibration.f0, "C2", "^", 1 / GF),
                ("mean excess m", lambda c: c.mean_excess[0], "C3", "v", 1 / GF),
            ],
        ),
    ]
    for ax, (title, ylabel, series) in zip(axes[0], panels, strict=True):
        for name, get, color, marker, scale in series:
            ax.plot(
                [c.axis for c in good],
                [scale * get(c) for c in good],
                marker,
                color=color,
                alpha=0.3,
                ms=4,
                ls="none",
                label=f"{name}, each replica",
            )
            stats = [mean_sem([scale * get(c) for c in good if c.axis == v]) for v in values]
            ax.errorbar(
                values,
                [s[0] for s in stats],
                [np.nan_to_num(s[1]) for s in stats],
                fmt=marker + "-",
                color=color,
                capsize=3,
                lw=1,
                label=f"{name}, mean ± s.e.",
            )
        ys = [scale * get(c) for _, get, _, _, scale in series for c in good]
        if min(ys) > 0 and max(ys) / min(ys) > 10:  # decades of range: show them evenly
            ax.set_yscale("log")
        ax.set(title=title, xlabel=xlabel, ylabel=ylabel)
    fig.legend(loc="outside lower center", ncol=4, fontsize=7)
    return fig


#: Default model-against-DEM points: packing fractions [-] (the paper's reference point, and
#: one in the steep part of <F>(gamma)), and how far the nearest finished one may lie [-].
COMPARE_GAMMAS, COMPARE_REACH = (0.754, 0.68), 0.02
TITLE = "The failure model calibrated on the DEM runs"


def calibration_table(points: list[RunPoint] | list[RunCalibration]) -> list[dict]:
    """One flat row per run (SI units; ``a_cm`` in cm), ready for ``csv.DictWriter``.

    Parameters
    ----------
    points : list of RunPoint or of RunCalibration
        Points (calibrated here) or calibrations already made.

    Returns
    -------
    list of dict
        Keys ``sweep, point, replica, gamma, a_cm, status, problem, method, n, n_err, k_eff,
        k_eff_err, k0, k0_err, f0, f0_err, law, mean_excess, mean_excess_err, chi2``
        (forces [N], stiffnesses [N/m]); numbers are NaN for a failed calibration.
    """
    if all(isinstance(c, RunCalibration) for c in points):
        return [_flat(c) for c in points]
    return [_flat(c) for c in calibrate_points(points)]


def section(points: list[RunPoint], compare_ids: tuple[str, ...] = ()) -> Section:
    """Build the failure-model part of the results page.

    Parameters
    ----------
    points : list of RunPoint
        Points of any sweeps; the finished points of ``"packing"`` and ``"tracer"`` are
        calibrated.
    compare_ids : tuple of str
        Points to simulate the calibrated model against; default the packing point nearest
        gamma = 0.754 and the one nearest 0.68 (within 0.02), replica 0 where there is one.

    Returns
    -------
    Section
        Per-axis-value tables of n, k_eff, f0 and the mean threshold excess (replica means),
        a per-run CSV block, figures ``calibration_gamma`` / ``calibration_a``, the model
        against the DEM and one verdict row per compared point.
    """
    cals = calibrate_points(points)
    status = "; ".join(
        f"{s}: {progress(points, s)}" if any(p.sweep == s for p in points) else f"{s}: not loaded"
        for s in SWEEPS
    )
    if not cals:
        return Section(
            TITLE,
            f"Not measured yet: no finished packing or tracer point ({status}).",
            (),
            (
                Row(
                    "calibrated failure model against the DEM",
                    PAPER_MODEL,
                    "—",
                    Verdict.NOT_MEASURED,
                    f"no finished point ({status})",
                ),
            ),
        )
    parts, figures = [f"Runs: {status}.  " + _how()], []
    for sweep, (_, sym, unit, stem) in SWEEPS.items():
        mine = [c for c in cals if c.sweep == sweep]
        if mine:
            parts.append(_level_table(sweep, mine, sym, unit))
            if len({c.axis for c in mine if c.ok}) >= 2:
                figures.append((stem, _figure(mine, sym, unit)))
    parts.append(_failures(cals))
    parts.append(_f0_note(cals))
    checks = [model_vs_dem(p, c.calibration) for p, c in _compare_points(points, cals, compare_ids)]
    parts.append(_check_text(checks))
    parts.append(_csv_block(cals))
    why = (
        f"none of {', '.join(compare_ids)} is finished with a usable calibration"
        if compare_ids
        else "no packing point near γ = 0.754 or 0.68 with a usable calibration"
    )
    rows = tuple(check_row(c) for c in checks) or (
        Row(
            "calibrated failure model against the DEM", PAPER_MODEL, "—", Verdict.NOT_MEASURED, why
        ),
    )
    return Section(TITLE, "\n\n".join(parts), tuple(figures), rows)


def _flat(c: RunCalibration) -> dict:
    gamma = c.axis if c.sweep == "packing" else math.nan
    row = {
        "sweep": c.sweep,
        "point": c.point,
        "replica": c.replica,
        "gamma": gamma,
        "a_cm": c.axis if c.sweep == "tracer" else math.nan,
        "status": "ok" if c.ok else "failed" if c.calibration is None else "non-finite",
        "problem": c.problem,
    }
    cal = c.calibration
    names = ("n", "n_err", "k_eff", "k_eff_err", "k0", "k0_err", "f0", "f0_err")
    row.update(
        method=cal.method if cal else "",
        law=cal.law if cal else "",
        **{k: float(getattr(cal, k)) if cal else math.nan for k in names},
    )
    m, e = c.mean_excess
    row.update(
        mean_excess=m,
        mean_excess_err=e,
        chi2=min(cal.chi2.values()) if cal and cal.chi2 else math.nan,
    )
    return row


def _how() -> str:
    return (
        "Each run's analysed series (the sweep's start-up transient dropped, as "
        "`dragcell calibrate --per-run --transient-cm` does) is calibrated on its own "
        "with `spring_model.calibrate.calibrate` at its default options: k_eff = n k0 is "
        "the build-up rate peak over v (one speed per run), and n, f0 and the threshold "
        "excess come from the method of moments or, on noisy series where more than 30 % "
        "of the samples show a deficit, from the coarse estimator (mean, variance and "
        "Δx_c).  Errors of one run are batch means over 10 blocks (k_eff of one run has "
        "none: it is one ratio); the tables give mean ± standard error over replicas.  "
        "Forces in gf (1 gf = 9.80665 mN)."
    )


def _pm(values, scale: float = 1.0) -> str:
    m, e = mean_sem([v * scale for v in values if np.isfinite(v)])
    if not np.isfinite(m):
        return "n/a"
    return f"{m:.3g}" + (f" ± {e:.2g}" if np.isfinite(e) else "")


def _level_table(sweep: str, cals: list[RunCalibration], sym: str, unit: str) -> str:
    rows = []
    for value in sorted({c.axis for c in cals}):
        here = [c for c in cals if c.axis == value]
        good = [c for c in here if c.ok]
        laws = sorted(
            {c.calibration.law.split(":")[0] + f" ({c.calibration.method})" for c in good}
        )
        rows.append(
            [
                f"{value:g}",
                f"{len(good)}/{len(here)}",
                _pm([c.calibration.n for c in good]),
                f"{np.median([c.calibration.n for c in good]):.3g}" if good else "n/a",
                _pm([c.calibration.k_eff for c in good]),
                _pm([c.calibration.k0 for c in good]),
                _pm([c.calibration.f0 for c in good], 1 / GF),
                _pm([c.mean_excess[0] for c in good], 1 / GF),
                ", ".join(laws) or "—",
            ]
        )
    head = f"{sym}{f' [{unit}]' if unit else ''}"
    return f"**{sweep} sweep** (replica means ± s.e.; usable calibrations / runs):\n\n" + md_table(
        [
            head,
            "usable",
            "n",
            "n (median)",
            "k_eff [N/m]",
            "k0 [N/m]",
            "f0 [gf]",
            "mean excess m [gf]",
            "law (estimator)",
        ],
        rows,
    )


def _failures(cals: list[RunCalibration]) -> str:
    bad = [c for c in cals if not c.ok]
    if not bad:
        return f"All {len(cals)} calibrations are usable (finite, n and k_eff > 0)."
    lines = [f"- {c.sweep} `{c.point}`: {c.problem}" for c in bad]
    return f"{len(bad)} of {len(cals)} calibrations are not usable:\n\n" + "\n".join(lines)


def _f0_note(cals: list[RunCalibration]) -> str:
    """Say how often the reset force came out negative, and what that does to the model."""
    good = [c.calibration for c in cals if c.ok]
    neg = [c for c in good if c.f0 < 0]
    if not neg:
        return "Every usable calibration has f0 ≥ 0."
    clear = sum(c.f0 < -2 * c.f0_err for c in neg)
    return (
        f"f0 < 0 in {len(neg)} of {len(good)} usable calibrations ({clear} by more than two "
        "standard errors).  A negative reset force has no meaning in the model: "
        "`Calibration.model` refuses it (it is not raised to 0, which would keep n and the "
        "threshold excess m but not the DEM's <F> = n (f0 + m)), so these runs have no "
        "simulated model from the moment estimator; the calibration by simulation "
        "(`dragcell calibrate --by-simulation`) fits f0 ≥ 0 as a constraint.  With exponential "
        "thresholds the model's std(F)/<F> is at most 1/sqrt(n) (at f0 = 0); f0 < 0 is the "
        "estimator's way of fitting a DEM series whose std(F)/<F> exceeds 1/sqrt(n) for the "
        "n that its correlation length and k_eff imply."
    )


def _compare_points(
    points: list[RunPoint], cals: list[RunCalibration], compare_ids: tuple[str, ...]
) -> list[tuple[RunPoint, RunCalibration]]:
    # point ids are unique within a sweep only (packing and packing_mu share them)
    by_id = {(c.sweep, c.point): c for c in cals if c.ok}
    done = {(p.sweep, p.id): p for p in finished(points)}
    if compare_ids:
        chosen = [
            min((k for k in done if k[1] == i), key=lambda k: k[0] != "packing")
            for i in compare_ids
            if any(k[1] == i for k in done)
        ]
    else:
        packing = [
            by_id[("packing", p.id)]
            for p in finished(points, "packing")
            if ("packing", p.id) in by_id
        ]
        chosen = []
        for target in COMPARE_GAMMAS:
            near = [
                c
                for c in packing
                if abs(c.axis - target) <= COMPARE_REACH and (c.sweep, c.point) not in chosen
            ]
            if near:  # nearest first, replica 0 before the others at one distance
                best = min(near, key=lambda c: (abs(c.axis - target), c.replica != 0, c.replica))
                chosen.append((best.sweep, best.point))
    out = []
    for key in chosen:
        cal = by_id.get(key) or calibrate_point(done[key])
        if cal.ok:
            out.append((done[key], cal))
    return out


def _csv_block(cals: list[RunCalibration]) -> str:
    cols = [
        "sweep",
        "point",
        "gamma",
        "a_cm",
        "status",
        "method",
        "n",
        "n_err",
        "k_eff",
        "k0",
        "f0",
        "f0_err",
        "mean_excess",
        "mean_excess_err",
        "law",
        "problem",
    ]
    lines = [",".join(cols)]
    for row in (_flat(c) for c in cals):
        lines.append(
            ",".join(
                f"{row[k]:.6g}"
                if isinstance(row[k], float)
                else f'"{row[k]}"'
                if "," in str(row[k])
                else str(row[k])
                for k in cols
            )
        )
    return (
        "Per run (SI: N, N/m; `calibration_table` gives the same rows):\n\n```csv\n"
        + "\n".join(lines)
        + "\n```"
    )
