"""What k_eff measures in the DEM: the force chains' stiffness or the gauge's.

Geng & Behringer (Sec. III.A.3, Eq. 2; Sec. IV) read k_eff = (peak avalanche rate dF/dt) / v
as the collective stiffness of the force chains, because their gauge is much stiffer than the
chains.  The DEM's disks are rigid, so its k_eff can only come from the gauge spring and the
contact solver.  The gauge sweep scans the gauge stiffness k (moving mass in step, so the
resonance does not move) on the same packings, so it cannot tell the stiffness from the mass;
the separated scan (``gauge_stiffness``) changes the stiffness alone at a fixed moving mass and
samples 4x finer.  :func:`section` judges the separated scan when it has run (the shipped one
otherwise, which it declines to judge), measures k_eff per run, fits k_eff = A k^q, says which
one k_eff follows, and re-reads each run at 2x and 4x its sampling interval
(:data:`COARSER`, :func:`sampling_ratio`): a k_eff that moves with the sampling is the
sampling's.

k_eff is the paper's and the repository's one definition (:func:`analysis.avalanches.rate_peak`,
as in ``dragcell analyze`` and :func:`spring_model.calibrate.calibrate`): the peak of the
distribution of event rates (size / duration, located as the half-sample mode of ln rate) over
the drive speed.  With one speed per run the paper's least-squares slope of the peak against v
reduces to the ratio peak / v, which is what ``calibrate`` does for a single series.

The module holds the scan's scene keys and event kinds, :class:`GaugeRun` (the numbers of
one run, :func:`measure`), the fits the verdicts rest on (:func:`stiffness_exponent`, k_eff =
A k^q over the per-stiffness means; the change of a quantity with the gauge taken packing by
packing and averaged, :class:`Slope`, :func:`analysis.inference.slope_over_groups`;
:func:`blocked_exponent`, that slope for ln k_eff), :func:`design_problem` (when the scan
cannot separate the gauge stiffness from its moving mass or from the sampling), the section's
prose and tables, and :func:`section`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike
from scipy.stats import t as student_t

from analysis import avalanches
from analysis.errors import InputError
from analysis.exponents import PowerLawInterval, power_law_interval
from analysis.inference import Slope, slope_over_groups
from analysis.series import GF
from analysis.stats import mean_sem
from experiments.comparison.run_points import RunPoint
from experiments.comparison.verdicts import MIN_EVENT_SAMPLES, Row, Verdict
from experiments.sweeps.grid import MASS, STIFFNESS

from .section import Section, by_value, figure, finished, md_table, note_on, progress

SWEEP = "gauge"
#: The scan that separates the stiffness from the moving mass and resolves the releases.
SEPARATED_SWEEP = "gauge_stiffness"
#: Multiples of a run's own sampling interval at which its k_eff is re-read [-].
COARSER = (1, 2, 4)
#: Event kinds: releases (the paper's avalanches, its Fig. 12) and build-ups.
KINDS = ("release", "buildup")
KIND_LABEL = {"release": "releases (force drops)", "buildup": "build-ups (force rises)"}
#: Confidence level of every interval in this section [-].
LEVEL = 0.95


@dataclass(frozen=True)
class GaugeRun:
    """The gauge-sweep numbers of one run.

    Attributes
    ----------
    point : str
        Point id.
    replica : int
        Replica (packing) index; the same packings are used at every stiffness.
    stiffness : float
        Gauge stiffness k [N/m].
    k_eff : dict of str -> float
        ``"release"`` / ``"buildup"``: peak event rate over the drive speed [N/m] (NaN when the
        series has no such event).
    mean : float
        Mean drag <F> [N].
    cv : float
        std(F) / <F> [-].
    releases_per_cm : float
        Number of releases per cm of analysed drive [1/cm].
    release_samples : float
        Median release duration in sampling intervals [-]: a rate peak of events one or two
        samples long is bounded by size / dt, so this says how far the sampling may set it.
        The median, not the mean: durations are heavy-tailed, and a few long releases would
        make the typical one look resolved.
    moving_mass : float
        Moving mass of the gauge [kg] (NaN when the scene does not say).
    resampled : dict of int -> (float, float)
        For each factor m of :data:`COARSER`: (k_eff of releases [N/m], median release duration
        [samples]) of the series read every m-th sample (empty when not measured).
    """

    point: str
    replica: int
    stiffness: float
    k_eff: dict[str, float]
    mean: float
    cv: float
    releases_per_cm: float
    release_samples: float
    moving_mass: float = math.nan
    resampled: dict[int, tuple[float, float]] = field(default_factory=dict)


def stiffness_exponent(stiffness: ArrayLike, k_eff: ArrayLike) -> PowerLawInterval:
    """Fit k_eff = A k^q to the per-stiffness means and give the interval of q.

    Parameters
    ----------
    stiffness : (m,) array_like
        Distinct gauge stiffnesses k [N/m], at least 3.
    k_eff : (m,) array_like
        Replica mean of k_eff at each k [N/m], > 0.

    Returns
    -------
    PowerLawInterval
        ``exponent_ci`` is the ``LEVEL`` Student-t interval of q (m - 2 dof) from the scatter
        of the means about the power law.

    Notes
    -----
    The means are fitted unweighted: the replicas are the same packings at every k (common
    random numbers), so they are not independent cases (:func:`power_law_interval`), and a
    standard error from two replicas is too rough to weight by.

    Examples
    --------
    >>> k = np.array([1e3, 2e3, 4e3, 8e3])
    >>> r = stiffness_exponent(k, 0.1 * k * np.array([1.02, 0.97, 1.01, 0.99]))
    >>> r.exponent_ci[0] < 1 < r.exponent_ci[1]
    True
    """
    return power_law_interval(stiffness, k_eff, level=LEVEL, n_boot=0)


@dataclass(frozen=True)
class SamplingRatio:
    """k_eff of releases read at m times a run's sampling interval, over its own value.

    Attributes
    ----------
    factor : int
        m [-].
    ratio : float
        Geometric mean over packings of k_eff(m dt) / k_eff(dt) [-].
    interval : tuple of float
        Its ``LEVEL`` Student-t interval over packings (on ln ratio) [-]; NaN with < 2.
    runs : int
        Runs with releases at both samplings [-].
    release_samples : float
        Median over runs of the median release duration at m dt [samples].
    packings : int
        Packings (blocks) the interval rests on [-].
    """

    factor: int
    ratio: float
    interval: tuple[float, float]
    runs: int
    release_samples: float
    packings: int = 0

    @property
    def moves(self) -> bool:
        """Whether the interval excludes 1: the sampling sets part of k_eff."""
        lo, hi = self.interval
        return bool(np.isfinite(lo) and not lo <= 1 <= hi)


def sampling_ratio(runs: list[GaugeRun], factor: int) -> SamplingRatio:
    """k_eff of releases re-read every ``factor``-th sample, over the run's own, over packings.

    Each run is its own control (the same packing, gauge and drive, only the sampling
    differs), so ln of the ratio is a within-run contrast; the runs of one packing (at the
    other stiffnesses) share it, so they are averaged first and the interval is Student t
    over the packings (blocks), not over the runs.

    Examples
    --------
    >>> runs = [GaugeRun("p", r, k, {}, 1, 1, 1, 7, resampled={1: (10.0, 8.0), 4: (v, 2.0)})
    ...         for r, v in enumerate((5.0, 5.5, 4.5)) for k in (1e3, 2e3)]
    >>> s = sampling_ratio(runs, 4)
    >>> round(s.ratio, 2), s.moves, s.release_samples, s.runs, s.packings
    (0.5, True, 2.0, 6, 3)
    """
    ok = [
        (r.replica, r.resampled[factor], r.resampled[1])
        for r in runs
        if factor in r.resampled and 1 in r.resampled
    ]
    ok = [(g, m, o) for g, m, o in ok if m[0] > 0 and o[0] > 0]  # NaN compares False
    samples = float(np.median([m[1] for _, m, _ in ok])) if ok else math.nan
    by_packing: dict[int, list[float]] = {}
    for g, m, o in ok:
        by_packing.setdefault(g, []).append(math.log(m[0] / o[0]))
    ln = np.array([np.mean(v) for v in by_packing.values()])
    nan2 = (math.nan, math.nan)
    if ln.size == 0:
        return SamplingRatio(factor, math.nan, nan2, 0, samples, 0)
    centre = float(np.mean(ln))
    if ln.size < 2:
        return SamplingRatio(factor, math.exp(centre), nan2, len(ok), samples, 1)
    half = float(student_t.ppf(0.5 + LEVEL / 2, ln.size - 1) * np.std(ln, ddof=1))
    half /= math.sqrt(ln.size)
    interval = (math.exp(centre - half), math.exp(centre + half))
    return SamplingRatio(factor, math.exp(centre), interval, len(ok), samples, int(ln.size))


def release_range(runs: list[GaugeRun]) -> str:
    """``"lo–hi"`` of the runs' median release durations in samples (``"n/a"`` without any)."""
    d = [r.release_samples for r in runs if np.isfinite(r.release_samples)]
    return f"{min(d):.2g}–{max(d):.2g}" if d else "n/a"


def blocked_exponent(runs: list[GaugeRun], kind: str) -> Slope | None:
    """Fit k_eff ~ k^q packing by packing: ln k_eff on ln k in each packing, then the mean.

    Parameters
    ----------
    runs : list of GaugeRun
        Every measured run of the scan.
    kind : {"release", "buildup"}
        Which events' k_eff.

    Returns
    -------
    Slope or None
        The mean of the packings' slopes q with its standard error over packings and
        ``LEVEL`` half-width on packings - 1 dof (:func:`slope_over_groups`); ``None``
        with fewer than 3 runs with that kind of event.

    Notes
    -----
    The same packings are used at every k, so a packing's offset in ln k_eff is common to
    its runs; a slope taken within each packing removes it.  The packings' slopes differ
    (0.34, 0.005 and 0.61 for the releases of the committed scan; packing x ln k interaction
    F(2, 6) = 4.1, p = 0.07), so one common slope would count that difference as run noise
    and give too narrow an interval: the mean over packings is judged on their own scatter.
    """
    good = [r for r in runs if np.isfinite(r.k_eff[kind]) and r.k_eff[kind] > 0]
    if len(good) < 3 or len({r.stiffness for r in good}) < 2:
        return None
    return _per_packing(
        np.log([r.stiffness for r in good]),
        np.log([r.k_eff[kind] for r in good]),
        [r.replica for r in good],
    )


def _per_packing(x, y, packing) -> Slope:
    """Return the mean over packings of each packing's slope of y on x (a Slope)."""
    return slope_over_groups(x, y, packing, LEVEL)[0]


def design_problem(runs: list[GaugeRun]) -> str | None:
    """Why the scan cannot separate the gauge stiffness from the rest, or ``None``.

    Two problems are checked: the moving mass changed with the stiffness (so any change of
    k_eff is the stiffness's or the mass's), and the releases last fewer than
    :data:`~experiments.comparison.verdicts.MIN_EVENT_SAMPLES` samples (the median run's median
    release; so the rate peak is bounded by size / dt, the sampling's, not the medium's).
    """
    parts = []
    masses = {r.moving_mass for r in runs if np.isfinite(r.moving_mass)}
    if len(masses) > 1:
        parts.append(
            f"confounded: the moving mass changed with the stiffness "
            f"({1e3 * min(masses):g}–{1e3 * max(masses):g} g), so a change of k_eff is the "
            "stiffness's or the mass's"
        )
    d = [r.release_samples for r in runs if np.isfinite(r.release_samples)]
    if d and np.median(d) < MIN_EVENT_SAMPLES:
        parts.append(
            f"releases last {release_range(runs)} samples (< {MIN_EVENT_SAMPLES}), so the rate "
            "peak is bounded by the sampling"
        )
    return "; ".join(parts) or None


TITLE = "What k_eff measures: the gauge-stiffness scan"
PAPER_CLAIM = (
    "k_eff = (peak dF/dt)/v is the stiffness of the force chains, independent of "
    "the (much stiffer) gauge"
)


#: The sweep that separates what the shipped scan confounds, and how to price it.
SEPARATED = (
    "`scenes/sweeps/gauge_stiffness.toml` separates them: the stiffness at a fixed moving "
    "mass, sampled finely enough that a release spans ≥ 5 samples (its cost: `dragcell "
    "sweep scenes/sweeps/gauge_stiffness.toml --list`); the section judges it once it has "
    "run at two stiffnesses."
)


def _durations(runs: list[GaugeRun]) -> str:
    return release_range(runs)


def _state(mine: list[RunPoint], sweep: str) -> str:
    ran = any(p.sweep == sweep for p in mine)
    return f"{sweep}: {progress(mine, sweep) if ran else 'not run'}"


def _missing(mine: list[RunPoint], done: list[RunPoint], levels: dict) -> Section:
    have = ", ".join(f"{k:g}" for k in levels) or "none"
    why = (
        f"needs finished points at ≥ 2 gauge stiffnesses; finished: {have} N/m "
        f"({'; '.join(_state(mine, sweep) for sweep in (SWEEP, SEPARATED_SWEEP))})"
        if mine
        else "no point of the gauge sweep was loaded"
    )
    rows = tuple(
        Row(
            f"k_eff from {KIND_LABEL[kind]} against the gauge stiffness k",
            PAPER_CLAIM,
            "—",
            Verdict.NOT_MEASURED,
            why,
        )
        for kind in KINDS
    )
    return Section(TITLE, f"Not measured yet: {why}.", (), rows)


def _conditions(sweep: str, mine: list[RunPoint], done: list[RunPoint]) -> str:
    p, s = done[0], done[0].series()
    meta = p.record.get("metadata") or {}
    res = meta.get("gauge_resonance_hz")
    sc = p.scene

    def listed(key: str) -> str:
        return ", ".join(f"{v:g}" for v in sorted({q.axis(key) for q in done}))

    return (
        f"Runs: `scenes/sweeps/{sweep}.toml`, {progress(mine, sweep)}.  "
        f"Cell: {meta.get('count', '?')} disks, "
        f"γ = {sc.disks.packing_fraction:g}, tracer a = "
        f"{1e2 * sc.tracer.diameter:g} cm, plate friction μ_b = "
        f"{sc.friction.substrate:g}, drive "
        f"{1e3 * sc.drive.frequency:g} mHz, v = {1e3 * s.speed:.3g} mm/s at "
        f"the tracer; gauge stiffness k = {listed(STIFFNESS)} N/m with moving mass "
        f"{listed(MASS)} g"
        + (f" (resonance {res:.3g} Hz)" if res else "")
        + f", damping ratio {sc.gauge.damping_ratio:g}; samples every "
        f"{1e3 * s.dt:.3g} ms (Nyquist frequency {0.5 / s.dt:.3g} Hz); "
        f"{100 * s.duration * s.speed:.3g} cm of drive analysed per run after "
        f"{100 * p.startup().transient:.3g} cm of start-up.  k_eff = peak of the event-rate "
        "distribution (half-sample mode of ln dF/dt, `analysis.avalanches.rate_peak`) over "
        "v, per run; means ± standard error over replicas (the same packings at every k)."
    )


def _pm(values, scale: float = 1.0, digits: int = 3) -> str:
    m, e = mean_sem([v * scale for v in values if np.isfinite(v)])
    if not np.isfinite(m):
        return "n/a"
    return f"{m:.{digits}g}" + (f" ± {e:.2g}" if np.isfinite(e) else "")


def _table(levels: dict[float, list[GaugeRun]]) -> str:
    rows = []
    for k, runs in levels.items():
        rows.append(
            [
                f"{k:g}",
                str(len(runs)),
                *(_pm([r.k_eff[kind] for r in runs]) for kind in KINDS),
                *(_pm([r.k_eff[kind] / k for r in runs]) for kind in KINDS),
                _pm([r.mean for r in runs], 1 / GF),
                _pm([r.cv for r in runs]),
                _pm([r.releases_per_cm for r in runs]),
            ]
        )
    return md_table(
        [
            "k [N/m]",
            "runs",
            "k_eff releases [N/m]",
            "k_eff build-ups [N/m]",
            "k_eff/k releases",
            "k_eff/k build-ups",
            "<F> [gf]",
            "std(F)/<F>",
            "releases per cm",
        ],
        rows,
    )


def _slope_text(slopes: dict[str, Slope], runs: list[GaugeRun], levels: dict) -> str:
    span = math.log(max(levels) / min(levels))
    lines = []
    for name, label, scale, unit in (
        ("mean", "<F>", 1 / GF, " gf"),
        ("cv", "std(F)/<F>", 1.0, ""),
        ("releases_per_cm", "releases per cm", 1.0, " /cm"),
    ):
        s = slopes[name]
        level = float(np.mean([getattr(r, name) for r in runs]))
        if not np.isfinite(s.err):
            lines.append(
                f"- {label}: slope {scale * s.slope:.3g}{unit} per unit ln k, no error "
                "(too few runs for residual degrees of freedom)."
            )
            continue
        lines.append(
            f"- {label}: d/d ln k = {scale * s.slope:.3g} ± {scale * s.err:.2g}{unit} "
            f"({s.dof} dof), i.e. {100 * s.slope * span / level:+.2g}% over the scanned "
            f"factor {max(levels) / min(levels):g} in k: "
            + ("within noise" if s.within_noise else "**beyond noise**")
            + f" (|slope| {'≤' if s.within_noise else '>'} t × s.e. = "
            f"{scale * s.half_width:.2g}{unit})."
        )
    lines.append(_duration_line(runs, levels))
    return (
        "A stiffer gauge should not change the mean drag.  Change with k (the slope "
        "against ln k in each packing, then their mean, judged on the packings' scatter "
        f"with packings - 1 dof; within noise = the {100 * LEVEL:.0f}% interval "
        "contains 0):\n\n" + "\n".join(line for line in lines if line)
    )


def _duration_line(runs: list[GaugeRun], levels: dict) -> str:
    """Whose time the releases last: the gauge's period (k^-1/2 at fixed mass) or the medium's."""
    good = [r for r in runs if np.isfinite(r.release_samples) and r.release_samples > 0]
    masses = {r.moving_mass for r in good}
    if len(good) < 3 or len({r.stiffness for r in good}) < 2 or len(masses) != 1:
        return ""
    s = _per_packing(
        np.log([r.stiffness for r in good]),
        np.log([r.release_samples for r in good]),
        [r.replica for r in good],
    )
    if not np.isfinite(s.half_width):
        return ""
    lo, hi = s.slope - s.half_width, s.slope + s.half_width
    gauge, medium = lo <= -0.5 <= hi, lo <= 0 <= hi
    reading = (
        "the gauge's period sets them"
        if gauge and not medium
        else "the medium sets them"
        if medium and not gauge
        else "both set part of them"
        if hi < 0 and lo > -0.5
        else "the scan cannot tell"
    )
    return (
        f"- median release duration ∝ k^{s.slope:.2f}, {100 * LEVEL:.0f}% [{lo:.2f}, {hi:.2f}] "
        "(log-log, packing by packing; at a fixed moving mass a duration set by the "
        f"gauge's period goes as k^-0.5, one set by the medium as k^0): {reading}."
    )


def _criterion() -> str:
    return (
        "Criterion of the verdicts: the paper reads k_eff as the chains' stiffness, which "
        "cannot depend on the gauge.  q is fitted packing by packing and averaged, its "
        "interval from the packings' scatter (the same packings at every k are blocks, not "
        "replicas, and their responses differ).  The paper's "
        "reading is q = 0: if q's 95% interval excludes 0, k_eff depends on the gauge "
        "(disagree; it follows the gauge when the interval also holds 1, in part when it "
        "excludes 1); if it contains 0 and excludes 1, it is independent of the gauge "
        "(agree); if it holds both, inconclusive.  A scan that changes the "
        "moving mass with the stiffness, or whose releases last fewer than 5 samples, is "
        "not judged.  The paper's k_eff is a slope of the peak rate over several speeds; "
        "with one speed per run it is the ratio peak / v."
    )


def k_eff_of(force: ArrayLike, dt: float, speed: float, kind: str = "release") -> float:
    """Return the paper's k_eff of one series: peak event rate over the drive speed.

    Parameters
    ----------
    force : (n,) array_like
        Gauge force [N].
    dt : float
        Sampling interval [s].
    speed : float
        Drive speed at the tracer [m/s], > 0.
    kind : {"release", "buildup"}
        Force drops (the paper's avalanches) or rises.

    Returns
    -------
    float
        :func:`analysis.avalanches.rate_peak` / ``speed`` [N/m]; NaN when there is no event.

    Examples
    --------
    >>> round(k_eff_of([0.0, 0.1, 0.2, 0.1, 0.0, 0.1], 0.01, 0.5, "buildup"), 9)
    20.0
    """
    av = avalanches.find_avalanches(force, dt, kind=kind)
    return avalanches.rate_peak(av) / speed if av.count else math.nan


def measure(point: RunPoint) -> GaugeRun:
    """Measure k_eff (releases and build-ups), <F>, std/<F> and releases per cm of one run.

    Parameters
    ----------
    point : RunPoint
        A finished point of the gauge sweep (its series has a known drive speed).

    Returns
    -------
    GaugeRun
    """
    s = point.series()
    if s.speed is None:
        raise InputError(f"{point.id}: the run file has no drive speed, k_eff needs one")
    mean = float(s.force.mean())
    drive_cm = 100 * s.duration * s.speed
    rel = point.releases()
    resampled = {}
    for m in COARSER:
        av = avalanches.find_avalanches(s.force[::m], s.dt * m, kind="release")
        k = avalanches.rate_peak(av) / s.speed if av.count else math.nan
        resampled[m] = (k, _median_samples(av, s.dt * m))
    return GaugeRun(
        point.id,
        _replica(point),
        point.scene.gauge.stiffness,
        {kind: k_eff_of(s.force, s.dt, s.speed, kind) for kind in KINDS},
        mean,
        float(s.force.std() / mean) if mean else math.nan,
        rel.count / drive_cm,
        _median_samples(rel, s.dt),
        point.scene.gauge.moving_mass,
        resampled,
    )


def _median_samples(av: avalanches.Avalanches, dt: float) -> float:
    """Median duration of ``av``'s events in samples of ``dt`` (NaN without events)."""
    return float(np.median(av.duration)) / dt if av.count else math.nan


def follows(ci: tuple[float, float]) -> str:
    """Classify an interval of q: ``"gauge"``, ``"medium"`` or ``"open"``.

    ``"gauge"`` when it contains 1 and not 0 (k_eff ~ k), ``"medium"`` when it contains 0 and
    not 1 (k_eff independent of k), ``"open"`` otherwise (both, or neither).

    Examples
    --------
    >>> follows((0.8, 1.1)), follows((-0.2, 0.3)), follows((-0.5, 1.5)), follows((0.3, 0.6))
    ('gauge', 'medium', 'open', 'open')
    """
    has1, has0 = ci[0] <= 1 <= ci[1], ci[0] <= 0 <= ci[1]
    return "gauge" if has1 and not has0 else "medium" if has0 and not has1 else "open"


def scan(points: list[RunPoint]) -> tuple[str, list[RunPoint], list[RunPoint]]:
    """(sweep, its points, its finished points) of the scan the section judges.

    The separated scan when it has finished points at two stiffnesses or more, else the
    shipped one.
    """
    for sweep in (SEPARATED_SWEEP, SWEEP):
        mine = [p for p in points if p.sweep == sweep]
        done = finished(mine)
        if len(by_value(done, STIFFNESS)) >= 2:
            return sweep, mine, done
    mine = [p for p in points if p.sweep in (SEPARATED_SWEEP, SWEEP)]
    return SWEEP, mine, finished(mine)


def section(points: list[RunPoint]) -> Section:
    """Build the gauge-stiffness part of the results page from the gauge scans' points.

    Parameters
    ----------
    points : list of RunPoint
        Points of any sweeps; those of the ``"gauge_stiffness"`` sweep are judged when it has
        run at two stiffnesses, else those of ``"gauge"``.

    Returns
    -------
    Section
        A table of k_eff, k_eff/k, <F>, std/<F> and releases per cm against k, the fit of q,
        k_eff re-read at coarser sampling, the figure ``keff_gauge`` and one verdict row per
        event kind.
    """
    sweep, mine, done = scan(points)
    levels = {k: [measure(p) for p in ps] for k, ps in by_value(done, STIFFNESS).items()}
    if len(levels) < 2:
        return _missing(mine, done, levels)
    fits = {kind: _fit(levels, kind) for kind in KINDS}
    runs = [r for rs in levels.values() for r in rs]
    paired = {kind: blocked_exponent(runs, kind) for kind in KINDS}
    problem = design_problem(runs)
    rows = tuple(_row(kind, fits[kind], paired[kind], problem, runs) for kind in KINDS)
    slopes = {
        name: _per_packing(
            np.log([r.stiffness for r in runs]),
            [getattr(r, name) for r in runs],
            [r.replica for r in runs],
        )
        for name in ("mean", "cv", "releases_per_cm")
    }
    body = "\n\n".join(
        [
            _conditions(sweep, mine, done),
            _table(levels),
            _fit_text(fits, paired, problem, runs),
            _sampling_text(runs, done[0].series()),
            _slope_text(slopes, runs, levels),
            _criterion(),
            _superseded(points) if sweep == SEPARATED_SWEEP else "",
        ]
    ).rstrip()
    return Section(TITLE, body, (("keff_gauge", _figure(levels, fits, paired, problem)),), rows)


def _sampling_text(runs: list[GaugeRun], series) -> str:
    dx = 1e3 * series.dt * series.speed  # [mm] of drive per sample
    parts = []
    for m in COARSER[1:]:
        r = sampling_ratio(runs, m)
        if not r.runs:
            continue
        lo, hi = r.interval
        parts.append(
            f"every {_ordinal(m)} sample ({m * dx:.3g} mm of drive; releases last "
            f"{r.release_samples:.2g} samples): k_eff = {r.ratio:.2f}"
            + (f", {100 * LEVEL:.0f}% [{lo:.2f}, {hi:.2f}]," if np.isfinite(lo) else "")
            + f" × its value at {dx:.3g} mm ({r.runs} runs, {r.packings} packings; "
            + ("**the sampling sets part of it**" if r.moves else "within noise")
            + ")"
        )
    if not parts:
        return "**Sampling.** No run has releases at two samplings: not measured."
    return (
        "**Sampling.** Each run re-read at coarser sampling (every m-th sample, as a slower "
        "logger would record it; the run is its own control), k_eff of releases over its "
        f"value at the run's own {dx:.3g} mm, averaged per packing, geometric mean and "
        "Student-t interval over the packings (the blocks); it moves with the sampling when "
        "the interval excludes 1: " + "; ".join(parts) + "."
    )


def _ordinal(m: int) -> str:
    return {1: "1st", 2: "2nd", 3: "3rd"}.get(m, f"{m}th")


def _superseded(points: list[RunPoint]) -> str:
    old = finished([p for p in points if p.sweep == SWEEP])
    if not old:
        return ""
    runs = [measure(p) for p in old]
    return (
        f"The shipped scan (`scenes/sweeps/gauge.toml`, {len(old)} runs) is superseded by "
        f"this one and not judged: {design_problem(runs) or 'no design problem found'}."
    )


def _replica(p: RunPoint) -> int:
    rep = p.record.get("replica")
    return int(rep) if rep is not None else p.scene.run.seed


def _fit(levels: dict[float, list[GaugeRun]], kind: str) -> PowerLawInterval | str:
    """Fit the power law of one kind, or say why there is none."""
    k, m = [], []
    for stiffness, runs in levels.items():
        mean, _ = mean_sem([v for r in runs if np.isfinite(v := r.k_eff[kind])])
        if np.isfinite(mean) and mean > 0:
            k.append(stiffness)
            m.append(mean)
    if len(k) < 3:
        return f"only {len(k)} stiffness value(s) with {kind}s; an interval of q needs 3"
    return stiffness_exponent(k, m)


def series_exponent(runs: list[GaugeRun], kind: str) -> float:
    """Return the q of a gauge in series with a fixed medium: the mean k_eff / k [-].

    With 1/k_eff = 1/k + 1/k_c, d ln k_eff / d ln k = k_eff / k, whatever k_c.

    Examples
    --------
    >>> runs = [GaugeRun("p", 0, k, {"release": 1 / (1 / k + 1 / 100.0)}, 1, 1, 1, 7)
    ...         for k in (1e3, 1e4)]
    >>> round(series_exponent(runs, "release"), 3)
    0.05
    """
    r = [x.k_eff[kind] / x.stiffness for x in runs if np.isfinite(x.k_eff[kind])]
    return float(np.mean(r)) if r else math.nan


def _finding(fit: Slope, series_q: float = math.nan) -> tuple[Verdict, str, str]:
    """(verdict, DEM text, interpretation sentence) of the packings-as-blocks fit of q."""
    q = fit.slope
    lo, hi = q - fit.half_width, q + fit.half_width
    qtext = f"q = {q:.2f}, {100 * LEVEL:.0f}% [{lo:.2f}, {hi:.2f}] (packing by packing)"
    kind = follows((lo, hi))
    if kind == "gauge":
        return (
            Verdict.DISAGREE,
            f"k_eff follows the gauge stiffness ({qtext}), so the DEM's "
            "k_eff is the gauge's, not the chains'",
            "The ramps are the gauge spring loaded at the drive speed, not a property of "
            "the medium.",
        )
    if kind == "medium":
        return (
            Verdict.AGREE,
            f"k_eff is independent of the gauge stiffness ({qtext}), so it is set by the medium",
            "With rigid disks that is the medium as simulated -- the disks' rearrangements "
            "and the contact solver's compliance -- not an elastic chain stiffness.  The "
            "solver's part was measured for releases (docs/accuracy.md, paper cell, fixed "
            "gauge): its iterations and step move k_eff by up to ~40 % with no trend, so 6 "
            "packings neither show the solver setting k_eff nor rule it out; for build-ups "
            "it is not measured.",
        )
    if lo <= 0 <= hi:
        return (
            Verdict.INCONCLUSIVE,
            f"k_eff ∝ k^q with {qtext}",
            "The interval contains both 0 and 1: the scan cannot tell.",
        )
    if lo > 1 or hi < 0:
        return (
            Verdict.DISAGREE,
            f"k_eff depends on the gauge stiffness ({qtext})",
            "The interval excludes 0, so k_eff is not the medium's alone, and lies outside "
            "[0, 1]: it changes with the gauge more than a spring in series with the gauge "
            "could make it, which neither reading explains.",
        )
    series = ""
    if np.isfinite(series_q):
        holds = lo <= series_q <= hi
        series = (
            f"  A gauge in series with a fixed medium stiffness (1/k_eff = 1/k + 1/k_c) would "
            f"give q = k_eff/k = {series_q:.3f} here, which the interval "
            + (
                "holds."
                if holds
                else "excludes: the gauge changes what the events are (how many, how long), "
                "not only how stiffly they are read."
            )
        )
    return (
        Verdict.DISAGREE,
        f"k_eff depends on the gauge stiffness in part ({qtext})",
        "The interval excludes 0 (the paper's reading: independent of the gauge) and 1 (the "
        "gauge's stiffness alone)." + series,
    )


def _p_value(fit: Slope, verdict: Verdict) -> tuple[float, str]:
    """p-value of the null the verdict rejects: q = 1 for "agree", q = 0 otherwise."""
    if not np.isfinite(fit.err) or fit.err <= 0:
        return math.nan, ""
    q0 = 1.0 if verdict == Verdict.AGREE else 0.0
    p = 2 * float(student_t.sf(abs(fit.slope - q0) / fit.err, fit.dof))
    return p, f"q = {q0:g}"


def _row(
    kind: str,
    fit: PowerLawInterval | str,
    paired: Slope | None,
    problem: str | None,
    runs: list[GaugeRun],
) -> Row:
    quantity = f"k_eff from {KIND_LABEL[kind]} against the gauge stiffness k"
    crit = (
        "Criterion: fit ln k_eff = c + q ln k in each packing and average q over the "
        f"packings (blocks); q's {100 * LEVEL:.0f}% Student-t interval on packings - 1 dof "
        "excluding 0 = depends on the gauge (disagree with the paper's reading; following it "
        "when the interval holds 1), containing 0 and not 1 = independent of the gauge "
        "(agree), containing both = inconclusive; "
        "judged only when the scan varies the stiffness alone and resolves the releases "
        f"(≥ {MIN_EVENT_SAMPLES} samples)."
    )
    if isinstance(fit, str) or paired is None:
        why = fit if isinstance(fit, str) else "too few runs with events"
        return Row(quantity, PAPER_CLAIM, "—", Verdict.INCONCLUSIVE, f"{why}. {crit}")
    verdict, dem, why = _finding(paired, series_exponent(runs, kind))
    p, null = _p_value(paired, verdict)
    if problem:
        return Row(
            quantity,
            PAPER_CLAIM,
            f"{problem.split(':')[0]}: q = {paired.slope:.2f}, {100 * LEVEL:.0f}% "
            f"[{paired.slope - paired.half_width:.2f}, {paired.slope + paired.half_width:.2f}]"
            " (packing by packing), not judged",
            Verdict.INCONCLUSIVE,
            f"Not judged: {problem}.  {SEPARATED}  {crit}",
            p,
            null,
        )
    return Row(quantity, PAPER_CLAIM, dem, verdict, f"{why} {crit}", p, null)


def _fit_text(
    fits: dict[str, PowerLawInterval | str],
    paired: dict[str, Slope | None],
    problem: str | None,
    runs: list[GaugeRun],
) -> str:
    lines = []
    for kind, fit in fits.items():
        if isinstance(fit, str) or paired[kind] is None:
            lines.append(f"- {KIND_LABEL[kind]}: no fit ({fit}).")
            continue
        verdict, dem, why = _finding(paired[kind], series_exponent(runs, kind))
        lo, hi = fit.exponent_ci
        lines.append(
            f"- {KIND_LABEL[kind]}: through the replica means k_eff = "
            f"{fit.fit.prefactor:.3g} N/m × (k / 1 N/m)^{fit.fit.exponent:.3f} "
            f"({100 * LEVEL:.0f}% [{lo:.2f}, {hi:.2f}], m - 2 dof); with the packings as "
            f"blocks {dem}"
            + (f" (**{verdict}**).  {why}" if not problem else " (not judged, below).")
        )
    d = [r.release_samples for r in runs if np.isfinite(r.release_samples)]
    short = bool(d) and float(np.median(d)) < MIN_EVENT_SAMPLES
    caveat = f"Releases last {_durations(runs)} sampling intervals (per run's median)" + (
        ": with events that short a rate is bounded by its size over one interval, so the "
        "sampling may set part of k_eff."
        if short
        else f", at least {MIN_EVENT_SAMPLES} in the median run: the sampling resolves them "
        "(what it still does to k_eff is measured below)."
    )
    if problem:
        caveat += f"  **Not judged**: {problem}.  {SEPARATED}"
    return (
        "Fit k_eff = A k^q, through the replica means (the figure's line) and packing by "
        "packing (the verdict's):\n\n" + "\n".join(lines) + "\n\n" + caveat
    )


def _figure(levels: dict[float, list[GaugeRun]], fits: dict, paired: dict, problem):
    fig, axes = figure(size=(5.5, 4.4))
    ax = axes[0, 0]
    k = np.array(list(levels))
    style = {"release": ("C0", "o", 0.96), "buildup": ("C1", "s", 1.04)}
    for kind in KINDS:
        color, marker, shift = style[kind]  # a small shift in k keeps the two kinds apart
        per_run = [(r.stiffness, r.k_eff[kind]) for rs in levels.values() for r in rs]
        ax.plot(
            [x * shift for x, _ in per_run],
            [y for _, y in per_run],
            marker,
            color=color,
            alpha=0.3,
            ms=4,
            ls="none",
            label=f"{KIND_LABEL[kind]}, each run",
        )
        stats = [mean_sem([v for r in levels[x] if np.isfinite(v := r.k_eff[kind])]) for x in k]
        ax.errorbar(
            k * shift,
            [s[0] for s in stats],
            [np.nan_to_num(s[1]) for s in stats],
            fmt=marker,
            color=color,
            capsize=3,
            label=f"{KIND_LABEL[kind]}, mean ± s.e.",
        )
        fit = fits[kind]
        if not isinstance(fit, str):
            grid = np.geomspace(k.min(), k.max(), 50)
            ax.plot(
                grid,
                fit.fit.prefactor * grid**fit.fit.exponent,
                "--",
                color=color,
                label=f"fit, q = {fit.fit.exponent:.2f} [{fit.exponent_ci[0]:.2f}, "
                f"{fit.exponent_ci[1]:.2f}]",
            )
    ax.plot(k, k, ":", color="k", label="k_eff = k (gauge alone)")
    ax.set(
        xscale="log",
        yscale="log",
        xlabel="gauge stiffness k [N/m]",
        ylabel="k_eff = peak dF/dt / v [N/m]",
        title="k_eff against the gauge stiffness (paper Eq. 2)",
    )
    open_fits = [
        kind
        for kind, f in paired.items()
        if problem or f is None or _finding(f)[0] == Verdict.INCONCLUSIVE
    ]
    if problem:
        note_on(ax, "not judged: " + problem.split(",")[0])
    elif open_fits:
        note_on(
            ax, "inconclusive fit: " + ", ".join(KIND_LABEL[x].split(" (")[0] for x in open_fits)
        )
    fig.legend(loc="outside lower center", ncol=2, fontsize=7)
    return fig
