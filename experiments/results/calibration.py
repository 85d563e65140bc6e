"""The paper's failure model (Sec. IV) calibrated on every DEM run, and run against it.

Geng & Behringer model the drag as n springs of stiffness k0 loaded at the drive speed that
fail at random thresholds g = f0 + excess (exponential in modification I) and reset to f0.
:func:`~.calibration_runs.calibrate_points` calibrates that model on the analysed series of
every finished point of the packing and tracer sweeps, one run at a time, exactly as
``dragcell calibrate --per-run`` does (:func:`spring_model.calibrate.calibrate`, default
options); a run whose calibration fails or comes out non-finite is kept, with the reason.
:func:`~.calibration_check.model_vs_dem` simulates the calibrated model like the DEM run (its
speed, sampling interval and duration: what ``dragcell calibrate --simulate`` does) and
measures the distances of :func:`analysis.compare.compare`; :func:`section` tabulates both.
The calibration of a run is in :mod:`~.calibration_runs`, the model against the DEM in
:mod:`~.calibration_check`, the figures in :mod:`~.calibration_figures`; this module builds the
section and the per-run table.
"""

from __future__ import annotations

import math

import numpy as np

from analysis.series import GF
from analysis.stats import mean_sem
from experiments.report.data import RunPoint
from experiments.report.verdicts import Row, Verdict

from .calibration_check import PAPER_MODEL, _check_row, _check_text, model_vs_dem
from .calibration_figures import _figure
from .calibration_runs import SWEEPS, RunCalibration, calibrate_point, calibrate_points
from .sections import Section, finished, md_table, progress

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
    rows = tuple(_check_row(c) for c in checks) or (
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
