"""The failure model's section of the results page, and its calibration on every DEM run.

Geng & Behringer model the drag as n springs of stiffness k0 loaded at the drive speed that
fail at random thresholds g = f0 + excess (exponential in modification I) and reset to f0.
:func:`section` is the page's part: first the verdict per condition
(:mod:`~experiments.results.model_verdict`), then the moment estimator on each run of the
packing and tracer families (:data:`FAMILIES`), the start of the fit, not a model.
:func:`calibrate_points` calibrates each run exactly as ``dragcell calibrate --per-run``
does (:func:`spring_model.calibrate.calibrate`, default options); a run whose calibration
fails or comes out non-finite is kept, with the reason (:class:`RunCalibration`), and
:func:`calibration_table` gives the per-run rows.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from analysis.series import GF
from analysis.stats import mean_sem
from experiments.comparison.run_points import RunPoint
from experiments.sweeps.grid import GAMMA, SIZE
from spring_model.calibrate import Calibration, calibrate

from .model_verdict import CACHE, verdict_part
from .section import (
    GRID_GAMMA,
    PACKING_FAMILIES,
    Section,
    by_value,
    claim_families,
    family_progress,
    figure,
    md_table,
    packing_family,
    progress,
)

#: The families calibrated per run and their axis: scene key, symbol, unit, figure stem.  The
#: packing family is the page's (:func:`~experiments.results.section.packing_family`) inside
#: the paper's range; the tracer family is the tracer sweep.
FAMILIES = {
    "packing": (GAMMA, "γ", "", "calibration_gamma"),
    "tracer": (SIZE, "a", "cm", "calibration_a"),
}


@dataclass(frozen=True)
class RunCalibration:
    """The model calibrated on one DEM run (or why it could not be).

    Attributes
    ----------
    family : str
        The family of :data:`FAMILIES` the run belongs to (``packing`` or ``tracer``).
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
        Empty when the calibration is finite; else why not (the exception, or the fields
        that are not finite).
    """

    family: str
    sweep: str
    point: str
    replica: int
    axis: float
    calibration: Calibration | None
    problem: str = ""

    @property
    def ok(self) -> bool:
        """Whether the calibration is finite (n, k_eff, f0, law); a model also needs f0 >= 0."""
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


def calibrate_point(point: RunPoint, family: str | None = None) -> RunCalibration:
    """Calibrate the failure model on one finished point's analysed series.

    Parameters
    ----------
    point : RunPoint
        A finished point; its series (transient dropped) must know its drive speed.
    family : str, optional
        The family of :data:`FAMILIES` whose axis is recorded (default: the point's sweep if
        it names one, else ``packing``).

    Returns
    -------
    RunCalibration
        Never raises for a bad run: the exception's type and message are in ``problem``.
    """
    family = family or (point.sweep if point.sweep in FAMILIES else "packing")
    rep = point.record.get("replica")
    value = point.axis(FAMILIES[family][0])
    head = dict(
        family=family,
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
    """Calibrate every finished point of the packing and tracer families (family, axis order)."""
    out = []
    for name, mine in claim_families(points).items():
        for _, group in by_value(mine, FAMILIES[name][0]).items():
            out += [calibrate_point(p, name) for p in group]
    return out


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


def section(points: list[RunPoint], cache: Path | None = None) -> Section:
    """Build the failure-model part of the results page.

    Parameters
    ----------
    points : list of RunPoint
        Points of any sweeps.  The conditions of
        :func:`~experiments.results.model_verdict.verdict_part` are judged; the runs of the
        packing and tracer families get the per-run moment calibration
        (:func:`calibrate_points`).
    cache : path-like, optional
        Directory holding the committed verdict tables, read when no run of a condition is
        loaded (default :data:`~experiments.results.model_verdict.CACHE`, the committed
        ``docs/results``), so the page can be rebuilt without the run files.

    Returns
    -------
    Section
        The verdict per condition (parameters with 95 % intervals, each distance against the
        replicas', the variants' best distances), its figure ``model_verdict`` and tables, one
        row per condition; then the per-run moment calibrations, demoted to the fit's start.
    """
    body, figures, rows, tables = verdict_part(points, CACHE if cache is None else Path(cache))
    run_body, run_figures = _per_run_part(points)
    return Section(TITLE, body + "\n\n" + run_body, figures + run_figures, rows, tables)


def _per_run_part(points: list[RunPoint]) -> tuple[str, tuple]:
    """Return the moment estimator on each packing and tracer run (the fit's start)."""
    cals = calibrate_points(points)
    _, sweeps = packing_family(points)
    loaded = {p.sweep for p in points}
    # nothing finished yet: say how far the first family with a point loaded has come
    sweeps = sweeps or next(
        (tuple(s for s in f if s in loaded) for f in PACKING_FAMILIES if loaded & set(f)), ()
    )
    tracer = "tracer: " + (
        progress(points, "tracer") if any(p.sweep == "tracer" for p in points) else "not loaded"
    )
    packing = family_progress(points, sweeps) if sweeps else "packing: not loaded"
    status = f"{packing} (γ {GRID_GAMMA[0]}-{GRID_GAMMA[1]}, the paper's range); {tracer}"
    head = "### The moment estimator per run (the start of the fit, not a model)"
    if not cals:
        return f"{head}\n\nNo finished packing or tracer point ({status}).", ()
    parts, figures = [head, f"Runs: {status}.  " + _how()], []
    for name, (_, sym, unit, stem) in FAMILIES.items():
        mine = [c for c in cals if c.family == name]
        if mine:
            parts.append(_level_table(name, mine, sym, unit))
            if len({c.axis for c in mine if c.ok}) >= 2:
                figures.append((stem, _figure(mine, sym, unit)))
    parts += [_failures(cals), _f0_note(cals), _csv_block(cals)]
    return "\n\n".join(parts), tuple(figures)


def _flat(c: RunCalibration) -> dict:
    gamma = c.axis if c.family == "packing" else math.nan
    row = {
        "family": c.family,
        "sweep": c.sweep,
        "point": c.point,
        "replica": c.replica,
        "gamma": gamma,
        "a_cm": c.axis if c.family == "tracer" else math.nan,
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


def _level_table(family: str, cals: list[RunCalibration], sym: str, unit: str) -> str:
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
                f"{sum(c.calibration.f0 >= 0 for c in good)}/{len(here)}",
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
    return (
        f"**{family} family** (replica means ± s.e. of the finite calibrations; finite ones and "
        "those with f0 ≥ 0, a model, over runs):\n\n"
    ) + md_table(
        [
            head,
            "finite",
            "f0 ≥ 0",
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
    models = sum(c.ok and c.calibration.f0 >= 0 for c in cals)
    head = (
        f"{len(cals) - len(bad)} of {len(cals)} moment calibrations are finite (n and "
        f"k_eff > 0); {models} of them have f0 ≥ 0 and so define a model (a finite one with "
        "f0 < 0 defines none, and is never clipped to 0)."
    )
    if not bad:
        return head
    lines = [f"- {c.sweep} `{c.point}`: {c.problem}" for c in bad]
    return f"{head}  Not finite:\n\n" + "\n".join(lines)


def _f0_note(cals: list[RunCalibration]) -> str:
    """Say how often the reset force came out negative, and what that does to the model."""
    good = [c.calibration for c in cals if c.ok]
    neg = [c for c in good if c.f0 < 0]
    if not neg:
        return "Every finite moment calibration has f0 ≥ 0."
    clear = sum(c.f0 < -2 * c.f0_err for c in neg)
    return (
        f"f0 < 0 in {len(neg)} of {len(good)} finite moment calibrations ({clear} by more "
        "than two standard errors).  A negative reset force has no meaning in the model: "
        "`Calibration.model` refuses it (raising it to 0 would keep n and the threshold "
        "excess m but not the DEM's <F> = n (f0 + m)), so these runs have no model from the "
        "moment estimator; the verdict above fits f0 ≥ 0 as a constraint.  With exponential "
        "thresholds the model's std(F)/<F> is at most 1/sqrt(n) (at f0 = 0); f0 < 0 is the "
        "estimator's way of fitting a DEM series whose std(F)/<F> exceeds 1/sqrt(n) for the "
        "n that its correlation length and k_eff imply."
    )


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
