"""Claims judged on one value per run, with the shared packings (seeds) as blocks.

The spectral exponent, the tails of P(F/<F>) and of the avalanches and the correlation length
Delta x_c are measured on every run of the packing and tracer sweeps.  Those runs are not
replicas of one condition: they differ in gamma or a, and the replicas of every condition are
the same few packings (seeds).  Each row here therefore

- gives one value per run (:class:`RunValue`: the value, the run's seed and its condition),
- states a centre over runs (the mean, or for a heavy-tailed quantity the median) with a
  95 % percentile interval that resamples whole seeds
  (:func:`analysis.inference.cluster_bootstrap`),
- shows the spread of the per-condition means beside it, and
- judges against a band around the paper's value whose origin is stated
  (:data:`~experiments.comparison.verdicts.TOL_ORIGIN`): agree when the interval lies inside the
  band, disagree when it lies outside, inconclusive otherwise, with the p-value of the null
  that the verdict rejects (for the page's family-wise rule).

Avalanche durations of a few samples are mostly the lattice of whole samples, so that row is
judged only when the events are resolved
(:data:`~experiments.comparison.verdicts.MIN_EVENT_SAMPLES`).
"""

from __future__ import annotations

import re
from collections import defaultdict
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from analysis.inference import ClusterEstimate, cluster_bootstrap
from analysis.tails import tail_shape

from .run_points import RunPoint
from .verdicts import MIN_EVENT_SAMPLES, TOL, TOL_ORIGIN, Row, Verdict


@dataclass(frozen=True)
class RunValue:
    """One run's value of a quantity, with what it shares with other runs.

    Attributes
    ----------
    value : float
        The quantity [its unit].
    seed : int
        The run's packing seed (runs of one seed are one block).
    condition : str
        The run's condition: sweep and point id without the replica suffix.
    """

    value: float
    seed: int
    condition: str


def run_values(points: list[RunPoint], getter: Callable[[RunPoint], float]) -> list[RunValue]:
    """``getter(point)`` of every point where it is finite, with its seed and condition."""
    out = []
    for p in points:
        v = getter(p)
        if v is not None and np.isfinite(v):
            seed = p.scene.run.seed
            condition = re.sub(r"_r\d+$", "", p.id)
            out.append(RunValue(float(v), seed, f"{p.sweep}:{condition}"))
    return out


def centre(values: list[RunValue], statistic=np.mean) -> ClusterEstimate:
    """Return the statistic over runs with its seed-block 95 % bootstrap interval.

    With a single seed there is no packing-to-packing scatter to resample: the runs are then
    the blocks, and :func:`_design` says that the interval lacks that scatter.
    """
    seeds = [v.seed for v in values]
    blocks = seeds if len(set(seeds)) > 1 else list(range(len(values)))
    return cluster_bootstrap([v.value for v in values], blocks, statistic, n_boot=2000)


def condition_means(values: list[RunValue]) -> np.ndarray:
    """Mean over replicas (seeds) of each condition, in order of the conditions' names."""
    groups: dict[str, list[float]] = defaultdict(list)
    for v in values:
        groups[v.condition].append(v.value)
    return np.array([np.mean(groups[c]) for c in sorted(groups)])


def judge(est: ClusterEstimate, lo: float, hi: float) -> tuple[Verdict, float, str]:
    """(verdict, p-value, null) of an estimate against the band [lo, hi].

    Agree when the interval lies inside the band, disagree when it lies wholly outside,
    inconclusive otherwise.  The p-value is that of the null the verdict would reject: "the
    centre lies outside the band" when the estimate is inside, "inside" when it is outside.
    """
    a, b = est.ci
    if not np.isfinite(a):
        return Verdict.INCONCLUSIVE, np.nan, ""
    if est.estimate < lo or est.estimate > hi:
        verdict = Verdict.DISAGREE if b < lo or a > hi else Verdict.INCONCLUSIVE
        return verdict, est.p_outside(lo, hi), f"the centre lies in [{lo:.3g}, {hi:.3g}]"
    verdict = Verdict.AGREE if lo <= a and b <= hi else Verdict.INCONCLUSIVE
    return verdict, est.p_inside(lo, hi), f"the centre lies outside [{lo:.3g}, {hi:.3g}]"


def _interval(est: ClusterEstimate, digits: int = 3) -> str:
    a, b = est.ci
    return f"{est.estimate:.{digits}g}, 95 % [{a:.{digits}g}, {b:.{digits}g}]"


def _design(values: list[RunValue], est: ClusterEstimate) -> str:
    cm = condition_means(values)
    packings = len({v.seed for v in values})
    blocks = (
        f"{packings} packings"
        if packings > 1
        else "1 packing: the runs resampled, without packing-to-packing scatter"
    )
    return (
        f"{est.count} runs, {cm.size} conditions, {blocks}; condition means "
        f"{cm.min():.3g}–{cm.max():.3g}"
    )


HOW = (
    "Interval: percentile bootstrap resampling whole packings (seeds), which the runs at "
    "different γ and a share, so the runs are not counted as independent replicas (with a "
    "handful of packings such an interval is, if anything, too narrow)."
)


def spectrum_row(points: list[RunPoint]) -> Row:
    """Judge the high-frequency log-log slope of the spectrum against the paper's ≈ −2."""
    q, paper = "spectral exponent (log-log slope of P(f) at high f)", "≈ −2"
    vals = run_values(points, lambda p: p.summary.get("psd_exponent"))
    if len(vals) < 2:
        return Row(q, paper, "—", Verdict.NOT_MEASURED, "no spectral fit succeeded")
    est = centre(vals)
    tol = TOL["psd_exponent"]
    verdict, p, null = judge(est, -2 - tol, -2 + tol)
    return Row(
        q,
        paper,
        f"mean {_interval(est)} ({_design(vals, est)})",
        verdict,
        f"agree when the interval lies inside −2 ± {tol} ({TOL_ORIGIN['psd_exponent']}), "
        f"disagree when outside.  {HOW}  Above the gauge resonance the slope is the gauge's, "
        "not the medium's.",
        p,
        null,
    )


def tail_cv(values: np.ndarray) -> float:
    """Excess CV of ``values / mean`` above 1 (its bootstrap error is not used here)."""
    if values.size < 2 or not values.mean() > 0:
        return np.nan
    return tail_shape(values / values.mean(), threshold=1.0, n_boot=2).cv


def tail_row(q: str, vals: list[RunValue], how: str, causes: dict[str, str]) -> Row:
    """Judge an excess CV (1 = exponential) from per-run tail CVs."""
    paper = "exponential (excess CV = 1)"
    if len(vals) < 2:
        return Row(q, paper, "—", Verdict.NOT_MEASURED, "too few runs with a tail")
    est = centre(vals)
    tol = TOL["tail_cv"]
    verdict, p, null = judge(est, 1 - tol, 1 + tol)
    shape = {
        Verdict.AGREE: "exponential",
        Verdict.INCONCLUSIVE: "undecided",
    }.get(verdict, "lighter than exponential" if est.estimate < 1 else "heavier than exponential")
    note = (
        f"{how}; 1 for an exponential tail, 0.76 for a Gaussian; agree when the interval lies "
        f"inside 1 ± {tol} ({TOL_ORIGIN['tail_cv']}), disagree when outside.  {HOW}"
    )
    if verdict == Verdict.DISAGREE:
        note += " " + causes["light" if est.estimate < 1 else "heavy"]
    return Row(
        q, paper, f"CV = {_interval(est)}: {shape} ({_design(vals, est)})", verdict, note, p, null
    )


def force_tail_row(points: list[RunPoint], causes: dict[str, str]) -> Row:
    """Judge the tail of P(F/<F>) from the per-run excess CV of F/<F> above 1."""
    how = "mean over runs of each run's excess CV of F/<F> above 1"
    vals = run_values(points, lambda p: tail_cv(p.series().force))
    return tail_row("tail of P(F/<F>)", vals, how, causes)


def release_samples(p: RunPoint) -> float:
    """Median release duration of a run in sampling intervals [-] (NaN without releases).

    Read from the run's own releases: the median, since a few long releases carry the mean
    of a distribution whose typical event is a sample or two (the gauge section's rule too).
    """
    d = p.releases().duration
    return float(np.median(d) / p.series().dt) if d.size else np.nan


def event_tail_row(points: list[RunPoint], quantity: str, causes: dict[str, str]) -> Row:
    """Judge the tail of the avalanche ``size`` or ``duration`` distribution, per run."""
    q = f"avalanche {quantity} distribution"
    if quantity == "duration":
        unresolved = unresolved_durations(points)
        if unresolved:
            dem, note = unresolved
            return Row(q, "exponential (excess CV = 1)", dem, Verdict.NOT_MEASURED, note)
    vals = run_values(points, lambda p: tail_cv(getattr(p.releases(), quantity)))
    how = f"mean over runs of each run's excess CV of release {quantity} / its mean above 1"
    return tail_row(q, vals, how, causes)


def unresolved_durations(points: list[RunPoint]) -> tuple[str, str] | None:
    """(DEM text, note) when the releases are not resolved in time, else ``None``.

    Resolved when the median over runs of each run's median release duration
    (:func:`release_samples`) is at least ``MIN_EVENT_SAMPLES`` sampling intervals; a set of
    runs with no release at all is not resolved either.
    """
    d = np.array([v for p in points if np.isfinite(v := release_samples(p))])
    if d.size == 0:
        return ("—", "no run has a release: no duration to judge.")
    if np.median(d) >= MIN_EVENT_SAMPLES:
        return None
    return (
        f"not measurable at this sampling: releases last {np.median(d):.2g} samples "
        f"(median over {d.size} runs of each run's median; "
        f"{int((d >= MIN_EVENT_SAMPLES).sum())} of "
        f"{d.size} runs ≥ {MIN_EVENT_SAMPLES})",
        f"a duration is a whole number of samples; with events {np.min(d):.2g}–"
        f"{np.max(d):.2g} samples long its distribution is mostly that lattice, so its tail "
        f"is not judged.  Criterion: judged when the median run's median release lasts ≥ "
        f"{MIN_EVENT_SAMPLES} samples; measuring it needs a sampling interval "
        f"{MIN_EVENT_SAMPLES / np.median(d):.2g}x shorter or less (the release sizes are "
        "sums of drops and are judged).",
    )


def dx_c_row(points: list[RunPoint], causes: dict[str, str]) -> Row:
    """Delta x_c against the paper's 'about one diameter': the median over runs, in diameters."""
    q, paper = "correlation length Δx_c = v t_c", "≈ one disk diameter (0.81 cm)"
    vals = run_values(
        points,
        lambda p: (p.summary.get("correlation_length") or np.nan) / p.mean_diameter,
    )
    if len(vals) < 2:
        return Row(q, paper, "—", Verdict.NOT_MEASURED, "no correlation time could be fitted")
    est = centre(vals, np.median)
    f = TOL["dx_c_factor"]
    verdict, p, null = judge(est, 1 / f, f)
    x = np.array([v.value for v in vals])
    diam = float(np.mean([pt.mean_diameter for pt in points]))
    note = (
        "The paper's 'about one diameter' is compared to the median over runs of Δx_c / d "
        f"(d = {100 * diam:.3g} cm, the number-mean diameter): Δx_c is heavy-tailed over runs "
        f"(mean {x.mean():.2g} d, geometric mean {np.exp(np.log(x).mean()):.2g} d, "
        f"{int((x > 0.5).sum())} of {x.size} runs above 0.5 d), so the mean is carried by a "
        f"few runs.  Criterion: agree when the interval lies inside [1/{f:g}, {f:g}] "
        f"diameters ({TOL_ORIGIN['dx_c_factor']}), disagree when outside.  {HOW}"
    )
    if verdict == Verdict.DISAGREE and est.estimate < 1:
        note += " " + causes["short_dx"]
    return Row(
        q,
        paper,
        f"median {_interval(est, 2)} diameters ({_design(vals, est)})",
        verdict,
        note,
        p,
        null,
    )
