"""The calibrated failure model against the DEM, one condition at a time (issue 22).

A condition is the replicas (packings) of the onset sweep and its top-up at one packing
fraction (:data:`VERDICT_GAMMAS`).  :func:`judge_condition` calibrates the model of Sec. IV by
simulation on all of a condition's replicas, reads its series through their gauge and judges
them against the distances between the replicas themselves
(:func:`analysis.compare.replica_verdict`); :func:`holm_statistics` holds the family-wise
rule over every statistic and condition, and the variants of the model class are tried where
modification I fails.  :func:`verdict_part` is the page's part of it, rebuilt from the run
files or, without them, from the committed tables (:data:`VERDICT_TABLE`,
:data:`VERDICT_CURVES`) that :func:`verdict_table` and :func:`curves_table` write.
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

import analysis
import spring_model
from analysis import avalanches, spectra
from analysis.compare import DISTANCES, replica_verdict
from analysis.gauge import Gauge
from analysis.inference import holm
from analysis.series import GF, ForceSeries
from experiments.comparison.run_points import RunPoint
from experiments.comparison.verdicts import Row, Verdict
from experiments.sweeps.grid import GAMMA
from spring_model.simulated import Variant, calibrate_by_simulation, simulate_like

from .section import (
    figure,
    finished,
    md_table,
)

#: The paper's claim the verdict judges.
PAPER_MODEL = (
    "the failure model with exponential thresholds reproduces P(F/<F>), the "
    "spectrum and the avalanche distributions (Sec. IV)"
)


# --- The verdict per condition: the model calibrated by simulation on a condition's replicas,
# judged against the distances between those replicas (issue 22, items 4 and 5) -------------

#: The sweeps whose runs are the conditions: the onset sweep and its top-up (shipped defaults:
#: paper cell, mu_b = 0.34, tracer 1.25 cm, 10 mHz); their replicas at one gamma are one
#: condition.
VERDICT_SWEEPS = ("packing_onset", "packing_onset_topup")
#: Packing fractions judged [-]: just above the onset (0.56, 8 packings with the top-up), the
#: bend of <F>(gamma) (0.64, 8), the steep part (0.70, 5) and the paper's reference point
#: (0.76 ~ 0.754, 5).  Below the onset (<F> ~ 10 gf, sub-sample releases) there is no force
#: network for chains to describe.
VERDICT_GAMMAS = (0.56, 0.64, 0.70, 0.76)
#: Model series simulated per replica for the verdict (new seeds): with 5 replicas, 10 model
#: series give C(15, 5) = 3003 relabellings, so the permutation p-value resolves 1/2000.
MODEL_PER_REPLICA = 2
#: Seed of the calibration's common random numbers, and offset of the verdict's model series.
VERDICT_SEED, VERDICT_OFFSET = 0, 1000
#: Family-wise error rate of the verdict over its statistics and conditions [-].
VERDICT_ALPHA = 0.05
VERDICT_NULL = "the calibrated model's series are exchangeable with the replicas"
#: The file the verdicts are cached in (beside the page), and its curves for the figure.
VERDICT_TABLE, VERDICT_CURVES = "model_verdict.csv", "model_verdict_curves.csv"


@dataclass(frozen=True)
class ConditionVerdict:
    """The model calibrated by simulation on one condition's replicas, and judged against them.

    Attributes
    ----------
    gamma : float
        Packing fraction of the condition [-].
    points : tuple of str
        ``sweep/point`` of each replica.
    variant : str
        The model class fitted (:attr:`spring_model.simulated.Variant.label`).
    parameters : dict of str -> (float, float, float)
        ``n`` [1], ``k_eff`` [N/m], ``mean_excess`` [N], ``f0`` [N]: value and 95 % interval.
    objective : float
        Q of the fit at its best [1] (the number of summaries matched for a model that fits).
    z_scores : dict of str -> float
        Per summary, (model - DEM) over its standard error at the best fit [1].
    distances : dict of str -> dict
        Per distance of :data:`analysis.compare.DISTANCES`: ``replica_median``,
        ``replica_max`` (over replica pairs), ``model_median`` (model series to replicas),
        ``rank`` and the permutation ``pvalue`` of :func:`analysis.compare.replica_verdict`.
    setting : dict of str -> float
        How the replicas were read, which the model copies: ``dt_s`` [s], ``speed_m_s``
        [m/s], ``samples`` (of the shortest replica), ``gauge_mass_kg`` [kg],
        ``gauge_stiffness_N_m`` [N/m], ``gauge_damping_ratio`` [1].
    notes : dict of str -> str
        The fit's notes (bounds active, too short a series).
    """

    gamma: float
    points: tuple[str, ...]
    variant: str
    parameters: dict[str, tuple[float, float, float]]
    objective: float
    z_scores: dict[str, float]
    distances: dict[str, dict[str, float]]
    setting: dict[str, float] = field(default_factory=dict)
    notes: dict[str, str] = field(default_factory=dict)

    @property
    def pvalue(self) -> float:
        """The condition's p-value over its distances: Bonferroni, 7 x the smallest [-]."""
        p = [d["pvalue"] for d in self.distances.values() if np.isfinite(d["pvalue"])]
        return min(1.0, len(self.distances) * min(p)) if p else math.nan

    def worst(self) -> tuple[str, float]:
        """Return the distance with the smallest p-value, and its model/replica median ratio.

        Ties (p at the permutation floor) go to the largest ratio: the farthest miss.
        """

        def ratio(k: str) -> float:
            d = self.distances[k]
            return d["model_median"] / d["replica_median"] if d["replica_median"] else math.inf

        def key(k: str) -> tuple[float, float]:
            return (float(np.nan_to_num(self.distances[k]["pvalue"], nan=2.0)), -ratio(k))

        name = min(self.distances, key=key)
        return name, ratio(name)


def condition_series(points: list[RunPoint], gamma: float) -> tuple[list[str], list[ForceSeries]]:
    """Return the finished replicas of one gamma in :data:`VERDICT_SWEEPS` (ids, series)."""
    mine = [
        p
        for p in finished(points)
        if p.sweep in VERDICT_SWEEPS and abs(float(p.axis(GAMMA)) - gamma) < 1e-9
    ]
    mine.sort(key=lambda p: (VERDICT_SWEEPS.index(p.sweep), p.record.get("replica", 0)))
    return [f"{p.sweep}/{p.id}" for p in mine], [p.series() for p in mine]


def judge_condition(
    gamma: float,
    ids: list[str],
    series: list[ForceSeries],
    *,
    variant: Variant | None = None,
    seed: int = VERDICT_SEED,
    gauge: Gauge | None = None,
    exclude: tuple[str, ...] = (),
) -> tuple[ConditionVerdict, list[ForceSeries]]:
    """Calibrate the model by simulation on a condition's replicas and judge it against them.

    Parameters
    ----------
    gamma : float
        Packing fraction of the condition [-] (a label).
    ids : list of str
        Names of the replicas.
    series : list of ForceSeries
        Their analysed series [N] (>= 3; DEM runs, whose stored gauge the model is read
        through).
    variant : spring_model.simulated.Variant, optional
        Model class (default: exponential thresholds, no decay).
    seed : int
        Seed of the fit's common random numbers; the verdict's model series use
        ``seed + VERDICT_OFFSET`` onwards, seeds the fit never saw.
    gauge : analysis.gauge.Gauge, optional
        The gauge the model is read through; default that stored in a DEM run (none for
        other series: the bare sum).
    exclude : tuple of str
        Summaries left out of the fit (:func:`spring_model.simulated.calibrate_by_simulation`);
        the verdict still judges every distance.  The variant's label says so.

    Returns
    -------
    (ConditionVerdict, list of ForceSeries)
        The verdict, and the model series it judged (:data:`MODEL_PER_REPLICA` per replica).
    """
    if gauge is None and series[0].source == "dem":
        gauge = Gauge.from_parameters(series[0].parameters, ids[0])
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", RuntimeWarning)
        fit = calibrate_by_simulation(
            series, gauge=gauge, seed=seed, variant=variant, exclude=exclude
        )
    like = simulate_like(fit, series * MODEL_PER_REPLICA, gauge=gauge, seed=seed + VERDICT_OFFSET)
    v = replica_verdict(series, like)
    distances = {
        k: {
            "replica_median": float(np.median(v.replica[k])),
            "replica_max": float(np.max(v.replica[k])),
            "model_median": float(np.median(v.model[k])),
            "rank": v.rank[k],
            "pvalue": v.pvalue[k],
        }
        for k in DISTANCES
    }
    notes = dict(fit.notes)
    if caught:
        notes["warnings"] = "; ".join(sorted({str(w.message) for w in caught}))
    params = {k: (p.value, *p.interval) for k, p in fit.parameters.items()}
    setting = {
        "dt_s": series[0].dt,
        "speed_m_s": float(series[0].speed),
        "samples": min(s.force.size for s in series),
        **{
            f"gauge_{k}": math.nan if gauge is None else getattr(gauge, a)
            for k, a in (
                ("mass_kg", "mass"),
                ("stiffness_N_m", "stiffness"),
                ("damping_ratio", "damping_ratio"),
            )
        },
    }
    label = fit.variant.label + _without(exclude)
    out = ConditionVerdict(
        gamma,
        tuple(ids),
        label,
        params,
        fit.objective,
        fit.z_scores,
        distances,
        setting,
        notes,
    )
    return out, like


def _without(exclude: tuple[str, ...]) -> str:
    if not exclude:
        return ""
    return ", fit without " + (
        "durations" if set(exclude) == set(DURATIONS) else ", ".join(exclude)
    )


def holm_statistics(verdicts: list[ConditionVerdict]) -> dict[tuple[float, str], float]:
    """Holm-adjusted p-value of every (condition, distance) of one family of verdicts [-].

    The family is every statistic of every condition judged, so that a model that is one more
    replica everywhere is rejected anywhere with probability <= the level (any dependence).
    """
    keys = [(v.gamma, k) for v in verdicts for k in v.distances]
    p = [v.distances[k]["pvalue"] for v in verdicts for k in v.distances]
    finite = [i for i, x in enumerate(p) if np.isfinite(x)]
    adjusted = dict.fromkeys(keys, math.nan)
    if finite:
        h = holm([p[i] for i in finite], VERDICT_ALPHA)
        adjusted.update({keys[i]: float(a) for i, a in zip(finite, h.adjusted, strict=True)})
    return adjusted


def verdict_curves(gamma: float, dem: list[ForceSeries], model: list[ForceSeries]) -> list[dict]:
    """Return the figure's curves of one condition: DEM replicas' band and the model's line.

    Panels (``panel``): ``pdf`` P(F/<F>) against F/<F>; ``psd`` the variance-normalised,
    rate-collapsed spectrum v P/Var F [m] against f/v [1/m]; ``size`` the release sizes'
    survival P(S/<F> > x); ``duration`` the release durations' survival P(D >= x) against x
    in samples.  The model's line pools its series (its expected curve).
    """
    rows = []
    for panel, (x, of) in _curve_panels(dem[0]).items():
        d = np.array([of([s]) for s in dem])
        m = of(model)
        for i, xi in enumerate(x):
            col = d[:, i]
            ok = col[np.isfinite(col)]
            lo, mid, hi = (
                (float(ok.min()), float(np.median(ok)), float(ok.max()))
                if ok.size
                else (math.nan,) * 3
            )
            rows.append(
                {
                    "gamma": gamma,
                    "panel": panel,
                    "x": float(xi),
                    "dem_min": lo,
                    "dem_median": mid,
                    "dem_max": hi,
                    "model": float(m[i]),
                }
            )
    return rows


def _curve_panels(ref: ForceSeries) -> dict:
    """Per panel: the x grid and a function of a list of series (pooled) -> curve on it."""
    f_edges = np.linspace(0.0, 4.0, 41)
    spec = spectra.power_spectrum(ref.force, ref.dt)
    xf = spec.freq[1:] / ref.speed
    x_edges = np.geomspace(xf[0], xf[-1] * (1 + 1e-9), 21)
    s_grid = np.geomspace(0.01, 2.0, 30)
    d_grid = np.arange(1, 16)

    def pdf(ss):
        x = np.concatenate([s.force / s.force.mean() for s in ss])
        return np.histogram(x, f_edges, density=True)[0]

    def psd(ss):
        y = np.mean([_psd(s) for s in ss], axis=0)
        idx = np.digitize(xf, x_edges) - 1
        return np.array([y[idx == i].mean() if (idx == i).any() else math.nan for i in range(20)])

    def releases(ss, grid, scale):
        x = np.concatenate([scale(s) for s in ss])
        return np.array([np.mean(x >= g) if x.size else math.nan for g in grid])

    def size(s):
        return avalanches.find_avalanches(s.force, s.dt).size / s.force.mean()

    def duration(s):
        return avalanches.find_avalanches(s.force, s.dt).duration / s.dt + 1e-6

    return {
        "pdf": (0.5 * (f_edges[1:] + f_edges[:-1]), pdf),
        "psd": (np.sqrt(x_edges[1:] * x_edges[:-1]), psd),
        "size": (s_grid, lambda ss: releases(ss, s_grid, size)),
        "duration": (d_grid, lambda ss: releases(ss, d_grid, duration)),
    }


def _psd(s: ForceSeries) -> np.ndarray:
    spec = spectra.power_spectrum(s.force, s.dt)
    return (s.speed * spec.psd / s.force.var())[1:]


#: The release-duration summaries, which no model class of the paper reproduces (its chains
#: fail at an instant, so a gauge-read release lasts one sample where the DEM's last 2-3).
DURATIONS = ("mean release duration [samples]", "fraction of 1-sample releases")
#: The model classes tried beside modification I where it fails (issue 22, item 5), each with
#: the summaries its fit leaves out, on :data:`VARIANT_GAMMAS`: a gamma law of shape 0.5
#: (heavier-tailed thresholds: the DEM's P(F/<F>) is wider than the fit's), chains absent
#: for one mean loading time after each failure (the number of chains fluctuates), the
#: decaying threshold of modification II at the paper's t0 = 10^5 time steps, and the
#: exponential and the absent chains again, fitted without the durations.
VARIANTS: tuple[tuple[Variant, tuple[str, ...]], ...] = (
    (Variant("gamma", 0.5), ()),
    (Variant("exponential", 1.0, None, 1.0), ()),
    (Variant("exponential", 1.0, 1e5), ()),
    (Variant(), DURATIONS),
    (Variant("exponential", 1.0, None, 1.0), DURATIONS),
)
#: The condition the variants are tried on: the paper's reference point (0.754).
VARIANT_GAMMAS = (0.76,)
#: Where the committed verdict tables live (``dragcell results --out docs/results`` rewrites
#: them from the run files; without the run files the section reads them back from here).
CACHE = Path(__file__).resolve().parents[2] / "docs" / "results"
#: Short column names of the distances of :data:`analysis.compare.DISTANCES`.
SHORT = dict(
    zip(
        DISTANCES,
        ("ks_force", "spectral", "ks_size", "ks_duration", "dxc", "mean", "std"),
        strict=True,
    )
)


Conditions = dict[float, tuple[list[str], list[ForceSeries]]]


def conditions_of(points: list[RunPoint]) -> Conditions:
    """Return the replicas (ids, series) of every gamma the verdict judges."""
    return {g: condition_series(points, g) for g in sorted({*VERDICT_GAMMAS, *VARIANT_GAMMAS})}


def judge_conditions(conditions: Conditions) -> tuple[list[ConditionVerdict], list[dict]]:
    """Judge every condition of :data:`VERDICT_GAMMAS`, then the variants on :data:`VARIANT_GAMMAS`.

    A condition with fewer than 3 finished replicas is left out (the verdict needs 3).
    Returns the verdicts (modification I first, in gamma order, then the variants) and the
    figure's curves of modification I.
    """
    out, curves = [], []
    for k, (variant, exclude) in enumerate(((Variant(), ()), *VARIANTS)):
        for gamma in VARIANT_GAMMAS if k else VERDICT_GAMMAS:
            ids, series = conditions.get(gamma, ([], []))
            if len(series) < 3:
                continue
            v, like = judge_condition(gamma, ids, series, variant=variant, exclude=exclude)
            out.append(v)
            if not k:
                curves += verdict_curves(gamma, series, like)
    return out, curves


#: The code the verdict is computed by: a change in any of its files changes the digest.
_CODE = (Path(analysis.__file__).parent, Path(spring_model.__file__).parent, Path(__file__))
_DIGEST = "# Inputs digest: "


def inputs_digest(conditions: Conditions) -> str:
    """SHA-256 (16 hex digits) of everything the verdict is computed from.

    The replicas' names, analysed series (samples, times, speed, the parameters that made
    them) and the source of ``analysis``, ``spring_model`` and this module: two builds with
    the same digest compute the same tables, so a table carrying it need not be recomputed.
    """
    h = hashlib.sha256()
    files = sorted(q for c in _CODE for q in ([c] if c.is_file() else c.rglob("*.py")))
    for q in files:
        h.update(q.read_bytes())
    for gamma, (ids, series) in sorted(conditions.items()):
        h.update(repr(gamma).encode())
        for name, s in zip(ids, series, strict=True):
            h.update(name.encode())
            h.update(s.force.tobytes())
            h.update(s.time.tobytes())
            meta = json.dumps([s.speed, s.source, s.parameters], sort_keys=True, default=str)
            h.update(meta.encode())
    return h.hexdigest()[:16]


def table_digest(text: str) -> str | None:
    """Return the inputs digest a verdict table carries in its header (None without one)."""
    for line in text.splitlines():
        if line.startswith(_DIGEST):
            return line[len(_DIGEST) :].split()[0]
        if not line.startswith("#"):
            break
    return None


def cached_or_judged(
    conditions: Conditions, cache: Path
) -> tuple[list[ConditionVerdict], list[dict], str, bool]:
    """Return the verdicts and curves of ``conditions``, read from ``cache`` if made from them.

    The tables in ``cache`` are reused only when their inputs digest equals
    :func:`inputs_digest` of ``conditions`` (same runs, same code); otherwise every
    condition is judged afresh (~20 CPU-min for the onset sweeps).  Returns (verdicts,
    curves, digest, whether the cache was used).
    """
    digest = inputs_digest(conditions)
    stored = read_tables(cache)
    if stored is not None and stored[2] == digest:
        return *stored, True
    verdicts, curves = judge_conditions(conditions)
    return verdicts, curves, digest, False


def read_tables(cache: Path) -> tuple[list[ConditionVerdict], list[dict], str] | None:
    """Return the verdicts, curves and inputs digest stored in ``cache`` (None if absent).

    The digest is the one both tables carry, ``""`` when they carry none or disagree (two
    tables written from different inputs are no cache of either).
    """
    table, curve_file = cache / VERDICT_TABLE, cache / VERDICT_CURVES
    if not (table.is_file() and curve_file.is_file()):
        return None
    text, curves = table.read_text(), curve_file.read_text()
    digest = table_digest(text) or ""
    if table_digest(curves) != digest:
        digest = ""
    return read_verdict_table(text), read_curves(curves), digest


#: How a condition's replicas were read, as :attr:`ConditionVerdict.setting` keys (SI).
SETTING_KEYS = (
    "dt_s",
    "speed_m_s",
    "samples",
    "gauge_mass_kg",
    "gauge_stiffness_N_m",
    "gauge_damping_ratio",
)
_PER_DISTANCE = ("replica_median", "replica_max", "model_median", "rank", "pvalue")
_TABLE_HEAD = (
    "# The failure model calibrated by simulation on each condition's DEM replicas and judged "
    "against the replicas' own distances (experiments.results.model_verdict, dragcell results).\n"
    "# Runs: sweeps packing_onset (5 packings) and packing_onset_topup (3 more, gamma 0.46-0.66)"
    " at the shipped defaults (scenes/paper.toml: paper cell, mu_b 0.34, tracer 1.25 cm, "
    "10 mHz), the first 3.5 cm of drive dropped; the model read through each run's gauge "
    "(gauge_*) and sampled like it (dt_s, speed_m_s).\n"
    "# Units: gamma [-]; n [1]; k_eff [N/m]; mean_excess, f0 [N]; *_lo/*_hi the 95 % interval;"
    " objective Q [1]; distances: KS [-], spectral [decades], dxc/mean/std |ln ratio| [-]; "
    "*_p the permutation p-value [-]; z_scores per summary [standard errors].\n"
    f"# Parameters: calibration seed {VERDICT_SEED}; {MODEL_PER_REPLICA} model series per "
    f"replica from seed {VERDICT_SEED + VERDICT_OFFSET}; family-wise level {VERDICT_ALPHA} "
    "(Holm over every statistic and condition of one variant).\n"
)


def verdict_table(verdicts: list[ConditionVerdict], digest: str = "") -> str:
    """Return the verdicts as CSV text, its units and parameters in ``#`` lines above.

    ``digest`` (:func:`inputs_digest` of the conditions judged) is written in the header,
    so a later build from the same runs and code can read the table instead of recomputing.
    """
    rows = []
    for v in verdicts:
        row = {"gamma": v.gamma, "variant": v.variant, "replicas": len(v.points)}
        row["points"] = " ".join(v.points)
        row.update({k: v.setting.get(k, math.nan) for k in SETTING_KEYS})
        for name, (value, lo, hi) in v.parameters.items():
            row.update({name: value, f"{name}_lo": lo, f"{name}_hi": hi})
        row["objective"] = v.objective
        for name, d in v.distances.items():
            row.update({f"{SHORT[name]}_{k}": d[k] for k in _PER_DISTANCE})
        row["z_scores"] = "; ".join(f"{k}={z:.4g}" for k, z in v.z_scores.items())
        row["notes"] = " | ".join(f"{k}: {t}" for k, t in v.notes.items())
        rows.append(row)
    return _table_text(_TABLE_HEAD + _digest_line(digest), rows)


def read_verdict_table(text: str) -> list[ConditionVerdict]:
    """Read :func:`verdict_table`'s CSV text back into verdicts."""
    out = []
    for row in _table_rows(text):
        params = {
            k: tuple(float(row[f"{k}{s}"]) for s in ("", "_lo", "_hi"))
            for k in ("n", "k_eff", "mean_excess", "f0")
        }
        distances = {
            name: {k: float(row[f"{short}_{k}"]) for k in _PER_DISTANCE}
            for name, short in SHORT.items()
        }
        z = dict(kv.rsplit("=", 1) for kv in row["z_scores"].split("; ") if kv)
        notes = dict(t.split(": ", 1) for t in row["notes"].split(" | ") if t)
        out.append(
            ConditionVerdict(
                float(row["gamma"]),
                tuple(row["points"].split()),
                row["variant"],
                params,
                float(row["objective"]),
                {k: float(x) for k, x in z.items()},
                distances,
                {k: float(row[k]) for k in SETTING_KEYS},
                notes,
            )
        )
    return out


def curves_table(curves: list[dict], digest: str = "") -> str:
    """Return the figure's curves (:func:`verdict_curves`) as CSV text with its units."""
    head = (
        "# The verdict figure's curves (experiments.results.model_verdict.verdict_curves), "
        "modification I: per gamma and panel, the DEM replicas' min, median and max, and the "
        "calibrated model's line (its series pooled).\n"
        "# Panels and units: pdf P(F/<F>) [1] at x = F/<F> [1]; psd v P / Var F [m] at "
        "x = f/v [1/m]; size P(S/<F> >= x) [1] at x = S/<F> [1]; duration P(D >= x) [1] at "
        "x = D in samples [1].\n"
    )
    return _table_text(head + _digest_line(digest), curves)


def _digest_line(digest: str) -> str:
    if not digest:
        return ""
    return (
        f"{_DIGEST}{digest} (the runs' series and the code that judged them; "
        "experiments.results.model_verdict.inputs_digest)\n"
    )


def read_curves(text: str) -> list[dict]:
    """Read :func:`curves_table`'s CSV text back."""
    return [
        {k: (v if k == "panel" else float(v)) for k, v in row.items()} for row in _table_rows(text)
    ]


def _table_text(head: str, rows: list[dict]) -> str:
    buf = io.StringIO()
    buf.write(head)
    if rows:
        writer = csv.DictWriter(buf, fieldnames=list(rows[0]), lineterminator="\n")
        writer.writeheader()
        writer.writerows(
            {k: (f"{x:.6g}" if isinstance(x, float) else x) for k, x in r.items()} for r in rows
        )
    return buf.getvalue()


def _table_rows(text: str) -> list[dict]:
    return list(csv.DictReader(line for line in text.splitlines() if not line.startswith("#")))


def verdict_part(points: list[RunPoint], cache: Path):
    """Return the verdict per condition: body, figures, rows and tables for the page."""
    head = "### The calibrated model against the DEM's own noise, per condition"
    loaded = [p for p in finished(points) if p.sweep in VERDICT_SWEEPS]
    digest = ""
    if loaded:
        verdicts, curves, digest, reused = cached_or_judged(conditions_of(points), cache)
        how = (
            "read from the tables computed from these same runs by this same code"
            if reused
            else "computed from them"
        )
        source = (
            f"From the run files of {', '.join(VERDICT_SWEEPS)} ({len(loaded)} finished runs "
            f"loaded; inputs digest `{digest}`), {how}; the tables are written beside this "
            f"page as `{VERDICT_TABLE}` and `{VERDICT_CURVES}`."
        )
    elif (stored := read_tables(cache)) is not None:
        verdicts, curves, digest = stored
        source = (
            f"No run of {', '.join(VERDICT_SWEEPS)} is loaded: read from the committed "
            f"`docs/results/{VERDICT_TABLE}` and `{VERDICT_CURVES}` (written by "
            "`dragcell results` from those runs; the tables carry their units and parameters)."
        )
    else:
        verdicts, curves, source = [], [], ""
    main = [v for v in verdicts if v.variant == Variant().label]
    if not main:
        why = f"no condition of {', '.join(VERDICT_SWEEPS)} with >= 3 finished replicas loaded"
        row = Row(_QUANTITY, PAPER_MODEL, "—", Verdict.NOT_MEASURED, why)
        return f"{head}\n\nNot measured: {why}.", (), (row,), ()
    adjusted = holm_statistics(main)
    parts = [head, _VERDICT_HOW + "  " + source, _parameter_table(main)]
    parts += [_distance_table(main, adjusted), _failing_text(main, adjusted)]
    others = [v for v in verdicts if v.variant != Variant().label]
    if others:
        parts.append(_variant_text(main, others))
    rows = tuple(_verdict_row(v, adjusted) for v in main)
    figures = (("model_verdict", _verdict_figure(curves, main)),) if curves else ()
    tables = (
        (VERDICT_TABLE, verdict_table(verdicts, digest)),
        (VERDICT_CURVES, curves_table(curves, digest)),
    )
    return "\n\n".join(parts), figures, rows, tables


_QUANTITY = "calibrated failure model against the DEM's replicas"
_VERDICT_HOW = (
    "Each condition is one packing fraction of the shipped cell (mu_b = 0.34, tracer 1.25 cm, "
    "10 mHz), its replicas the onset sweep's 5 packings and, at γ ≤ 0.66, the top-up's 3 "
    "more.  The failure model of modification I (exponential thresholds above f0) is "
    "calibrated by simulation on all replicas of the condition together "
    "(`spring_model.simulated.calibrate_by_simulation`: the model read through the runs' own "
    "gauge and sampled every 0.09 mm like them; 18 summaries of the pipeline matched -- <F>, "
    "std(F), quantiles of F/<F>, the spectrum in 5 bands, release rate, sizes and durations, "
    "dx_c; f0 ≥ 0 a bound, never a clip; 95 % intervals, n's from its sandwich error, those "
    "of k_eff, m and f0 joined over n's interval, coverage 36/36 measured on model truth).  "
    f"Then {MODEL_PER_REPLICA} new model series per replica (seeds the fit never used) are "
    "judged by `analysis.compare.replica_verdict`: for each of 7 distances (KS of F/<F>, "
    "spectral distance, KS of release sizes over their mean and of durations, |ln| ratios of "
    "dx_c, <F> and std(F)) a permutation test of the null that the model's series are "
    "exchangeable with the replicas, on the energy statistic (mean model-to-replica distance "
    "minus the mean of the within-group means; 2000 relabellings, so p resolves 1/2000).  "
    "**Criterion**: family-wise 5 % over every statistic and condition -- Holm over the "
    "7 x (conditions) p-values; a condition is reproduced when none of its statistics is "
    "rejected.  **Uncertainty**: the replicas' own distances rest on 10 pairs (5 replicas) "
    "or 28 (8); the model is fitted on the very replicas it is judged against, which favours "
    "it, so a rejection is robust and a pass provisional; durations are compared in whole "
    "samples of the same instrument on both sides (releases last 2-3 samples), so they "
    "test the gauge-read shape, not the chains' own release time.  Forces in gf "
    "(1 gf = 9.80665 mN)."
)


def _interval(p: tuple[float, float, float], scale: float = 1.0, fmt: str = ".3g") -> str:
    value, lo, hi = (x * scale for x in p)
    return f"{value:{fmt}} [{lo:{fmt}}, {hi:{fmt}}]"


def _parameter_table(main: list[ConditionVerdict]) -> str:
    rows = []
    for v in main:
        p = v.parameters
        z = sorted(v.z_scores.items(), key=lambda kv: -abs(kv[1]))[:2]
        rows.append(
            [
                f"{v.gamma:g}",
                str(len(v.points)),
                _interval(p["n"], fmt=".4g"),
                _interval(p["k_eff"]),
                _interval(p["f0"], 1 / GF, ".2g"),
                _interval(p["mean_excess"], 1 / GF),
                f"{v.objective:.3g}",
                "; ".join(f"{k} {x:+.1f}" for k, x in z),
            ]
        )
    return "Calibrated parameters (value [95 % interval]):\n\n" + md_table(
        [
            "γ",
            "replicas",
            "n",
            "k_eff [N/m]",
            "f0 [gf]",
            "mean excess m [gf]",
            "Q (18 summaries)",
            "largest misfits [s.e.]",
        ],
        rows,
    )


def _distance_table(main: list[ConditionVerdict], adjusted: dict) -> str:
    rows = []
    for v in main:
        for name, d in v.distances.items():
            a = adjusted[(v.gamma, name)]
            rows.append(
                [
                    f"{v.gamma:g}",
                    name,
                    f"{d['replica_median']:.3g} [{d['replica_max']:.3g}]",
                    f"{d['model_median']:.3g}",
                    "yes" if d["model_median"] <= d["replica_max"] else "no",
                    f"{d['rank']:.2f}",
                    f"{d['pvalue']:.2g}",
                    f"{a:.2g}",
                    "n/a" if not np.isfinite(a) else "**fails**" if a <= VERDICT_ALPHA else "pass",
                ]
            )
    return (
        "Each distance: between replica pairs (median [max]), from the model's series to the "
        "replicas (median), whether that median lies within the replica pairs' range, the "
        "fraction of replica pairs closer than it (rank; ~0.5 for one more replica), the "
        "permutation p-value and its Holm-adjusted value.  The energy statistic also counts "
        "the model's own spread: its series share one parameter set, where the replicas are "
        "different packings, so a model inside the replicas' range but tighter than them is "
        "still told apart (a rejection with 'yes' beside it is of that kind):\n\n"
        + md_table(
            ["γ", "distance", "replicas", "model", "within", "rank", "p", "Holm p", ""], rows
        )
    )


def _failing_text(main: list[ConditionVerdict], adjusted: dict) -> str:
    lines = []
    for v in main:
        failed = [k for k in v.distances if adjusted[(v.gamma, k)] <= VERDICT_ALPHA]
        if not failed:
            lines.append(f"- γ = {v.gamma:g}: **reproduced** (no statistic rejected).")
            continue
        worst = ", ".join(
            f"{k} {v.distances[k]['model_median']:.3g} against replicas' "
            f"{v.distances[k]['replica_median']:.3g} (max {v.distances[k]['replica_max']:.3g})"
            for k in failed
        )
        lines.append(f"- γ = {v.gamma:g}: **not reproduced**: {worst}.")
    return "At the best fit:\n\n" + "\n".join(lines)


def _variant_text(main: list[ConditionVerdict], others: list[ConditionVerdict]) -> str:
    base = {v.gamma: v for v in main}
    groups: dict[str, list[ConditionVerdict]] = {}
    for v in others:
        groups.setdefault(v.variant, []).append(v)
    shared = sorted({v.gamma for v in others} & set(base))
    groups = {Variant().label: [base[g] for g in shared], **groups}
    rows = []
    for g in shared:
        d = base[g].distances
        rows.append(
            [f"DEM replica pairs (median [max]), γ = {g:g}", "—", "—", "—"]
            + [f"{d[k]['replica_median']:.2g} [{d[k]['replica_max']:.2g}]" for k in DISTANCES]
            + ["—"]
        )
    for label, group in groups.items():
        adjusted = holm_statistics(group)
        for v in group:
            failed = [k for k in v.distances if adjusted[(v.gamma, k)] <= VERDICT_ALPHA]
            z = sorted(v.z_scores.items(), key=lambda kv: -abs(kv[1]))[:2]
            rows.append(
                [
                    f"{label}, γ = {v.gamma:g}",
                    f"{v.objective:.3g}",
                    f"{v.parameters['n'][0]:.0f}, {v.parameters['f0'][0] / GF:.2g} gf",
                    "; ".join(f"{k} {x:+.0f}" for k, x in z),
                ]
                + [f"{v.distances[k]['model_median']:.2g}" for k in DISTANCES]
                + [str(len(failed))]
            )
    return (
        "**Variants** (issue 22, item 5), each calibrated and judged alike: a "
        "gamma-distributed threshold excess of shape 0.5 (heavier tails than the exponential's "
        "shape 1), chains absent for one mean loading time after each failure before a new one "
        "forms (chains removed and added: the number carrying force fluctuates), the decaying "
        "threshold of modification II (multiplicative, tau1 one sample) at the paper's "
        "t0 = 10^5 samples, and the exponential and the absent chains fitted without the two "
        "release-duration summaries (so that the statistic no variant reproduces does not pull "
        "the others; their Q then sums 16 summaries, not 18).  Per model class: Q, n and f0, "
        "the two largest misfits of the 18 summaries at its best fit (standard errors), the "
        "median distance of its series to the replicas, and how many of the 7 distances "
        "Holm rejects (within the class's conditions):\n\n"
        + md_table(
            ["model class", "Q", "n, f0", "largest misfits [s.e.]", *DISTANCES, "rejected"],
            rows,
        )
    )


def _verdict_row(v: ConditionVerdict, adjusted: dict) -> Row:
    failed = [k for k in v.distances if adjusted[(v.gamma, k)] <= VERDICT_ALPHA]
    name, ratio = v.worst()
    p = v.parameters
    dem = (
        f"n {p['n'][0]:.0f} [{p['n'][1]:.0f}, {p['n'][2]:.0f}], f0 {p['f0'][0] / GF:.2g} gf; "
        f"worst {name}: model {v.distances[name]['model_median']:.2g} against replicas "
        f"{v.distances[name]['replica_median']:.2g}"
    )
    note = (
        f"{len(v.points)} replicas; model distances against replica-to-replica distances, "
        "Holm over every statistic and condition at 5 % (section text); "
        + (
            f"rejected: {', '.join(failed)}"
            if failed
            else "no statistic rejected (provisional: fitted on these replicas)"
        )
    )
    return Row(
        f"{_QUANTITY} (γ = {v.gamma:g})",
        PAPER_MODEL,
        dem,
        Verdict.DISAGREE if failed else Verdict.AGREE,
        note + ".",
        v.pvalue,
        VERDICT_NULL,
    )


_PANELS = (
    ("pdf", "F/<F> [1]", "P(F/<F>) [1]", "linear", "log"),
    ("psd", "f/v [1/m]", "v P / Var F [m]", "log", "log"),
    ("size", "release size / <F> [1]", "P(size/<F> ≥ x) [1]", "log", "log"),
    ("duration", "release duration [samples]", "P(duration ≥ x) [1]", "linear", "log"),
)


def _verdict_figure(curves: list[dict], main: list[ConditionVerdict]):
    gammas = [v.gamma for v in main if any(c["gamma"] == v.gamma for c in curves)]
    fig, axes = figure(len(gammas), 4, size=(13, 2.9 * len(gammas) + 0.6))
    for r, gamma in enumerate(gammas):
        for c, (panel, xl, yl, xs, ys) in enumerate(_PANELS):
            ax = axes[r, c]
            here = [x for x in curves if x["gamma"] == gamma and x["panel"] == panel]
            x = np.array([h["x"] for h in here])
            get = {
                k: np.array([h[k] for h in here])
                for k in ("dem_min", "dem_median", "dem_max", "model")
            }
            if ys == "log":  # empty bins are left out of a log axis
                for k, y in get.items():
                    get[k] = np.where(y > 0, y, np.nan)
            ax.fill_between(
                x,
                get["dem_min"],
                get["dem_max"],
                color="C0",
                alpha=0.25,
                lw=0,
                label="DEM replicas (min–max)",
            )
            ax.plot(x, get["dem_median"], color="C0", lw=0.8, alpha=0.6, label="DEM median")
            ax.plot(x, get["model"], color="C3", lw=1.6, label="calibrated model")
            ax.set(xscale=xs, yscale=ys, xlabel=xl, ylabel=yl)
            ax.set_title(f"({'abcdefghijklmnopqrstuvwxyz'[4 * r + c]}) γ = {gamma:g}", fontsize=9)
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=3, fontsize=8)
    return fig
