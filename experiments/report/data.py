"""What a report is computed from: the points of one or more sweeps, grouped and fitted.

:func:`load_points` reads sweep output directories (:mod:`analysis.sweeps`);
:class:`ReportData` groups the finished points into *families* that vary along one control
parameter with everything else fixed (the drive rate omega, the packing fraction gamma, the
tracer diameter a), fits the paper's laws to them and builds the paper-vs-DEM
:func:`comparison` table.  Replicas (and equal parameter sets from different directories)
are averaged; the error of an average is the standard error over replicas, or for a single
run the batch-means error of the series (10 contiguous blocks).  A run that appears twice
(the same scene and seed in two directories) counts once.
"""

from __future__ import annotations

import json
import math
import warnings
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
from scipy.optimize import least_squares

from . import avalanches as av_mod
from . import fits
from .errors import InputError
from .io import read_series
from .series import ForceSeries
from .sweeps import SweepDir, drop_transient, read_declaration
from .tails import TailShape, tail_shape

RATE, GAMMA, SIZE = "drive.frequency_hz", "disks.packing_fraction", "tracer.diameter_cm"
#: Scene keys that do not change the physics of a point and so do not split families.
NEUTRAL = ("run.", "output.snapshot_interval_s", "output.checkpoint_interval_s")
#: The paper's numbers (Geng & Behringer, Secs. III-IV; Eq. for the product form).
PAPER = {"gamma_c": 0.645, "beta": 1.53, "psd_exponent": -2.0, "omega0": 5e-4,
         "f2": (22.802, 2.588), "f3": (2.502, 174.91, 1.529)}
#: Relative growth of <F> per decade of omega at omega0 in the paper's product form [-].
PAPER_RATE_PER_DECADE = PAPER["f2"][1] / (PAPER["f2"][0] + PAPER["f2"][1]
                                          * math.log10(PAPER["omega0"]))
#: Tolerances of the verdicts (the paper's own wording: "~ -2", "roughly exponential", ...).
TOL = {"psd_exponent": 0.3, "tail_cv": 0.2, "dx_c_factor": 2.0}
LABELS = {RATE: ("f", "Hz"), GAMMA: ("γ", ""), SIZE: ("a", "cm")}


@dataclass
class RunPoint:
    """One point of a sweep as the report sees it: its record and, lazily, its series."""

    sweep: str
    id: str
    status: str
    record: dict[str, Any]
    path: Path
    transient: float
    _cache: dict[str, Any] = field(default_factory=dict, repr=False)

    @property
    def scene(self) -> dict[str, dict[str, Any]]:
        """Full scene table (TOML units)."""
        return self.record.get("scene") or {}

    def value(self, key: str) -> Any:
        """Scene value of ``section.key``."""
        section, _, name = key.partition(".")
        return self.scene.get(section, {}).get(name)

    @property
    def summary(self) -> dict[str, Any]:
        """``RunSummary.to_dict()`` of the point (empty if it failed)."""
        return self.record.get("summary") or {}

    @property
    def mean_diameter(self) -> float:
        """Number-mean disk diameter [m]."""
        small, large = self.value("disks.diameters_cm") or (0.744, 0.876)
        frac = self.value("disks.fraction_small")
        frac = 0.5 if frac is None else frac
        return 1e-2 * (frac * small + (1 - frac) * large)

    def series(self) -> ForceSeries:
        """Return the analysed force series (start-up transient dropped), read once."""
        if "series" not in self._cache:
            self._cache["series"] = drop_transient(read_series(self.path), self.transient)
        return self._cache["series"]

    def releases(self) -> av_mod.Avalanches:
        """Return the paper's avalanches (force drops) of the analysed series."""
        if "releases" not in self._cache:
            s = self.series()
            self._cache["releases"] = av_mod.find_avalanches(s.force, s.dt)
        return self._cache["releases"]

    def stat(self, name: str) -> tuple[float, float]:
        """(value, error) of ``mean``, ``std`` [N] or ``mean_square`` [N^2] of this run.

        The error is the batch-means standard error over 10 contiguous blocks.
        """
        f = self.series().force
        blocks = np.array_split(f, 10)
        func = {"mean": np.mean, "std": np.std, "mean_square": lambda x: np.mean(x * x)}[name]
        values = np.array([func(b) for b in blocks])
        return float(func(f)), float(values.std(ddof=1) / math.sqrt(values.size))


def load_points(dirs: list[str | Path]) -> list[RunPoint]:
    """Every declared point of the sweep directories ``dirs`` (finished or not)."""
    out = []
    for root in dirs:
        decl = read_declaration(root)
        layout = SweepDir(Path(root))
        for p in decl["points"]:
            rec = layout.read_record(p["point"])
            status = "pending" if rec is None else rec.get("status", "pending")
            if status == "ok" and not layout.run_file(p["point"]).exists():
                status = "pending"
            record = rec or {"scene": p.get("scene"), "params": p["params"]}
            out.append(RunPoint(decl["name"], p["point"], status, record,
                                layout.run_file(p["point"]), decl.get("transient_m", 0.0)))
    return out


@dataclass
class Family:
    """Finished points that differ only along ``axis`` (and in seed / run length)."""

    axis: str
    members: dict[float, list[RunPoint]]

    @property
    def values(self) -> np.ndarray:
        """Distinct axis values, ascending (scene-file units)."""
        return np.array(sorted(self.members))

    @property
    def points(self) -> list[RunPoint]:
        """One representative point per axis value (the first replica)."""
        return [self.members[v][0] for v in sorted(self.members)]

    def fixed(self, key: str) -> Any:
        """Value of another key, shared by the whole family."""
        return next(iter(self.members.values()))[0].value(key)

    def label(self, *keys: str) -> str:
        """E.g. ``a = 0.744 cm, γ = 0.754`` for the given keys."""
        return ", ".join(_fmt(k, self.fixed(k)) for k in keys if k != self.axis)

    def stat(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        """Replica-averaged ``mean`` / ``std`` / ``mean_square`` per value, with errors [SI]."""
        out = [_combine([p.stat(name) for p in self.members[v]]) for v in sorted(self.members)]
        return np.array([o[0] for o in out]), np.array([o[1] for o in out])

    def summary(self, getter) -> tuple[np.ndarray, np.ndarray]:
        """Replica-averaged summary quantity ``getter(point)`` per value, with its error."""
        out = []
        for v in sorted(self.members):
            x = np.array([getter(p) for p in self.members[v]], dtype=float)
            x = x[np.isfinite(x)]
            out.append((x.mean() if x.size else np.nan,
                        x.std(ddof=1) / math.sqrt(x.size) if x.size > 1 else np.nan))
        return np.array([o[0] for o in out]), np.array([o[1] for o in out])


@dataclass(frozen=True)
class Row:
    """One row of the paper-vs-DEM table."""

    quantity: str
    paper: str
    dem: str
    verdict: str  # "agree" | "disagree" | "inconclusive" | "not measured"
    note: str


@dataclass(frozen=True)
class ProductFit:
    """F = K (a / a_ref)^p (1 + b log10(omega / omega_ref)) (1 + d r^beta) fitted to the DEM.

    Attributes
    ----------
    params : dict
        ``K`` [N], ``p``, ``b``, ``d``, ``beta`` [-] (factors whose axis is missing are fixed:
        p = 0, b = 0 or d = 0).
    errors : dict
        Standard errors from the Jacobian of the relative residuals.
    a_ref, omega_ref, gamma_c : float
        Reference diameter [cm], rate [Hz] and the gamma_c [-] that defines r.
    points : list of RunPoint
        The points fitted (gamma > gamma_c).
    rms : float
        Root mean square relative residual [-].
    fitted : tuple of str
        The factors that were fitted (``"a"``, ``"omega"``, ``"r"``).
    """

    params: dict[str, float]
    errors: dict[str, float]
    a_ref: float
    omega_ref: float
    gamma_c: float
    points: list
    rms: float
    fitted: tuple[str, ...]

    def predict(self, a, omega, r) -> np.ndarray:
        """Return the fitted <F> [N] at diameters a [cm], rates omega [Hz], reduced r [-]."""
        return _product(self.params, np.asarray(a, float) / self.a_ref,
                        np.log10(np.asarray(omega, float) / self.omega_ref), np.asarray(r, float))


class ReportData:
    """The finished points of the sweeps, their families and the fits the report shows."""

    def __init__(self, points: list[RunPoint]):
        self.all = points
        self.ok = _unique([p for p in points if p.status == "ok"])
        if not self.ok:
            raise InputError("no finished point in the sweep directories (run 'dragcell sweep' "
                             "first, or look at summary.csv for the errors)")

    def families(self, axis: str, min_values: int = 2) -> list[Family]:
        """Families along ``axis`` with at least ``min_values`` distinct values, largest first."""
        groups: dict[tuple, dict[float, list[RunPoint]]] = {}
        for p in self.ok:
            groups.setdefault(_key(p, axis), {}).setdefault(p.value(axis), []).append(p)
        fams = [Family(axis, m) for m in groups.values() if len(m) >= min_values]
        return sorted(fams, key=lambda f: (-len(f.members), -sum(map(len, f.members.values())),
                                           str(f.label(RATE, GAMMA, SIZE))))

    def family(self, axis: str, min_values: int = 2) -> Family | None:
        """Return the largest family along ``axis`` (``None`` if there is none)."""
        fams = self.families(axis, min_values)
        return fams[0] if fams else None

    @cached_property
    def gamma_fit(self) -> fits.GammaCFit | None:
        """The paper's linear + power-law fit of <F>(gamma) on the largest gamma family.

        Weighted by the batch-means errors of the runs' mean forces.
        """
        fam = self.family(GAMMA, 6)
        if fam is None:
            return None
        pts = [p for v in fam.values for p in fam.members[v]]
        g = np.array([p.value(GAMMA) for p in pts])
        f, err = np.array([p.stat("mean") for p in pts]).T
        sigma = err if np.all(np.isfinite(err) & (err > 0)) else None
        try:
            return fits.gamma_c_fit(g, f, sigma=sigma, n_boot=200)
        except InputError:
            return None

    @property
    def gamma_c(self) -> float:
        """gamma_c of the DEM fit, else the paper's."""
        return self.gamma_fit.gamma_c if self.gamma_fit else PAPER["gamma_c"]

    @cached_property
    def mean_square_law(self) -> fits.PowerLaw | None:
        """Power law of <F^2> against r above gamma_c (paper Fig. 20)."""
        fam = self.family(GAMMA, 6)
        if fam is None or self.gamma_fit is None:
            return None
        ms, _ = fam.stat("mean_square")
        r = fits.reduced_packing(fam.values, self.gamma_c)
        keep = r > 0
        if keep.sum() < 3:
            return None
        return fits.power_law_fit(r[keep], ms[keep])

    @cached_property
    def rate_slopes(self) -> list[tuple[Family, float, float]]:
        """Per rate family (>= 3 rates): d<F>/<F> per decade of omega and its error."""
        out = []
        for fam in self.families(RATE, 3):
            mean, err = fam.stat("mean")
            sigma = err if np.all(np.isfinite(err) & (err > 0)) else None
            lf = fits.log_fit(fam.values, mean, sigma)
            scale = math.log(10) / float(np.mean(mean))
            out.append((fam, lf.b * scale, lf.b_err * scale))
        return out

    @cached_property
    def size_exponents(self) -> list[tuple[Family, fits.PowerLaw]]:
        """Per tracer-size family (>= 3 sizes): the power law <F> ~ a^p."""
        out = []
        for fam in self.families(SIZE, 3):
            mean, _ = fam.stat("mean")
            if np.all(mean > 0):
                out.append((fam, fits.power_law_fit(fam.values, mean)))
        return out

    @cached_property
    def force_tails(self) -> list[TailShape]:
        """Excess-CV tail shape of F/<F> above 1 for every finished point."""
        out = []
        for p in self.ok:
            s = p.series()
            mean = float(s.force.mean())
            tc = p.summary.get("correlation_time")
            block = max(1, int(round(tc / s.dt))) if tc else 1
            if mean > 0:
                out.append(tail_shape(s.force / mean, threshold=1.0, block=block))
        return out

    def event_tail(self, quantity: str) -> TailShape:
        """Excess-CV tail of avalanche ``size`` or ``duration`` over its mean, pooled."""
        pooled = [getattr(av, quantity) / getattr(av, quantity).mean()
                  for av in (p.releases() for p in self.ok) if av.count >= 2]
        if not pooled:
            return TailShape(1.0, 0, math.nan, math.nan, math.nan)
        return tail_shape(np.concatenate(pooled), threshold=1.0)

    @cached_property
    def product_fit(self) -> ProductFit | None:
        """The paper's product form, fitted to every finished point above gamma_c."""
        return _fit_product(self.ok, self.gamma_c, self)


def _unique(points: list[RunPoint]) -> list[RunPoint]:
    """Drop repeats of a run: equal scenes, seed included (e.g. in two sweeps), are one run."""
    seen, out = set(), []
    for p in points:
        key = json.dumps(p.scene, sort_keys=True)
        if key not in seen:
            seen.add(key)
            out.append(p)
    return out


def _product(p: dict[str, float], a_rel, log_w, r) -> np.ndarray:
    return (p["K"] * a_rel ** p["p"] * (1 + p["b"] * log_w)
            * (1 + p["d"] * np.clip(r, 0, None) ** p["beta"]))


def _fit_product(points: list[RunPoint], gamma_c: float, data: ReportData) -> ProductFit | None:
    above = [p for p in points if p.value(GAMMA) > gamma_c and p.stat("mean")[0] > 0]
    if len(above) < 4:
        return None
    a = np.array([p.value(SIZE) for p in above])
    w = np.array([p.value(RATE) for p in above])
    r = fits.reduced_packing(np.array([p.value(GAMMA) for p in above]), gamma_c)
    f = np.array([p.stat("mean")[0] for p in above])
    a_ref = 1.25 if 1.25 in a else float(np.median(a))
    values, counts = np.unique(w, return_counts=True)
    w_ref = PAPER["omega0"] if PAPER["omega0"] in w else float(values[np.argmax(counts)])
    fitted = tuple(name for name, x in (("a", a), ("omega", w), ("r", r))
                   if np.unique(x).size >= (3 if name == "r" else 2)
                   and (name != "r" or data.gamma_fit is not None))
    names = ["K", *(["p"] if "a" in fitted else []), *(["b"] if "omega" in fitted else []),
             *(["d", "beta"] if "r" in fitted else [])]
    if len(above) < len(names) + 1:
        return None
    base = {"K": float(np.median(f)), "p": 0.0, "b": 0.0, "d": 0.0, "beta": 1.0}
    x0 = [base[n] if n != "d" else 1.0 for n in names]
    args = (a / a_ref, np.log10(w / w_ref), r)

    def resid(z):
        return np.log(np.clip(_product({**base, **dict(zip(names, z, strict=True))}, *args),
                              1e-300, None)) - np.log(f)

    lo = [1e-12 if n in ("K", "d") else (-0.99 / max(1e-9, np.abs(args[1]).max()) if n == "b"
                                         else (0.05 if n == "beta" else -10)) for n in names]
    hi = [np.inf if n in ("K", "d") else (0.99 / max(1e-9, np.abs(args[1]).max()) if n == "b"
                                          else 10) for n in names]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = least_squares(resid, np.clip(x0, lo, hi), bounds=(lo, hi))
    params = {**base, **dict(zip(names, map(float, res.x), strict=True))}
    dof = max(1, len(f) - len(names))
    try:
        cov = np.linalg.pinv(res.jac.T @ res.jac) * float(res.fun @ res.fun) / dof
        errs = np.sqrt(np.clip(np.diag(cov), 0, None))
    except np.linalg.LinAlgError:
        errs = np.full(len(names), np.nan)
    errors = {n: (float(e) if n != "K" else float(e * params["K"])) for n, e in zip(names, errs,
                                                                                     strict=True)}
    return ProductFit(params, errors, a_ref, w_ref, gamma_c, above,
                      float(np.sqrt(np.mean(res.fun ** 2))), fitted)


def _key(p: RunPoint, axis: str) -> tuple:
    items = []
    for section, keys in sorted(p.scene.items()):
        for name, value in sorted(keys.items()):
            dotted = f"{section}.{name}"
            if dotted == axis or any(dotted.startswith(n) for n in NEUTRAL):
                continue
            items.append((dotted, tuple(value) if isinstance(value, list) else value))
    return tuple(items)


def _combine(stats: list[tuple[float, float]]) -> tuple[float, float]:
    values = np.array([s[0] for s in stats])
    if values.size > 1:
        return float(values.mean()), float(values.std(ddof=1) / math.sqrt(values.size))
    return float(values[0]), float(stats[0][1])


def _fmt(key: str, value: Any) -> str:
    sym, unit = LABELS.get(key, (key, ""))
    return f"{sym} = {value:g}{' ' + unit if unit else ''}" if isinstance(value, int | float) \
        else f"{sym} = {value}"


def _pm(value: float, err: float, digits: int = 3) -> str:
    if not np.isfinite(value):
        return "n/a"
    if not np.isfinite(err):
        return f"{value:.{digits}g}"
    return f"{value:.{digits}g} ± {err:.2g}"


def value_range(values, digits: int = 3) -> str:
    """Return ``"lo–hi"`` of ``values`` to ``digits`` significant digits, one value if equal.

    Examples
    --------
    >>> value_range([4.931, 4.934]), value_range([4.9, 5.1])
    ('4.93', '4.9–5.1')
    """
    lo, hi = f"{min(values):.{digits}g}", f"{max(values):.{digits}g}"
    return lo if lo == hi else f"{lo}–{hi}"


def _mean_sem(values) -> tuple[float, float, int]:
    x = np.asarray([v for v in values if v is not None and np.isfinite(v)], dtype=float)
    if x.size == 0:
        return math.nan, math.nan, 0
    sem = x.std(ddof=1) / math.sqrt(x.size) if x.size > 1 else math.nan
    return float(x.mean()), float(sem), int(x.size)


def conditions(data: ReportData) -> str:
    """One sentence on the runs behind the numbers: cell, run length, inertial number."""
    gaps = sorted({p.value("cell.outer_radius_cm") - p.value("cell.inner_radius_cm")
                   for p in data.ok})
    drive = [(p.series().duration * p.series().speed) / p.mean_diameter for p in data.ok]
    factor = [(p.record.get("metadata") or {}).get("quasi_static_factor") for p in data.ok]
    factor = [i for i in factor if i is not None and np.isfinite(i)]
    text = (f"These {len(data.ok)} runs: annulus gap {', '.join(f'{g:.3g}' for g in gaps)} cm "
            f"(paper: 14.9 cm); analysed drive {value_range(drive)} disk diameters per run")
    if factor:
        slow = sum(i <= 1.0 for i in factor)
        text += (f"; {slow} of {len(factor)} runs inside the measured quasi-static range "
                 f"(drive up to {max(factor):.2g}x its limit, docs/rate.md)")
    return text + ".  Short runs and narrow cells make every DEM number noisy and can shift it."


def comparison(data: ReportData) -> list[Row]:
    """Build the paper-vs-DEM table: one :class:`Row` per claim of the paper."""
    return [_row_gamma_c(data), _row_beta(data), _row_spectrum(data), _row_force_tail(data),
            _row_event_tail(data, "size"), _row_event_tail(data, "duration"), _row_dx_c(data),
            _row_mean_square(data), _row_size(data), _row_rate(data), _row_product(data)]


def _absent(quantity: str, paper: str, why: str) -> Row:
    return Row(quantity, paper, "—", "not measured", why)


def gamma_fit_problem(g: fits.GammaCFit) -> str | None:
    """Why the gamma_c fit cannot decide (``None`` when it can): degenerate or too uncertain."""
    if min(abs(g.beta - b) / b for b in fits.BETA_RANGE) < 0.02:
        return (f"the fit put β at its search bound ({g.beta:.2g}): the data show no power-law "
                "onset (a jump, or a straight line)")
    widths = (g.gamma_c_ci[1] - g.gamma_c_ci[0], g.beta_ci[1] - g.beta_ci[0])
    if not np.all(np.isfinite(widths)):
        return "no bootstrap interval (too few packing fractions)"
    if widths[0] > 0.1 or widths[1] > 2:
        return (f"the bootstrap intervals are too wide (γ_c: {widths[0]:.2g}, β: {widths[1]:.2g})"
                " to decide")
    return None


def _row_gamma_c(d: ReportData) -> Row:
    q, paper = "critical packing fraction γ_c", "0.645"
    g = d.gamma_fit
    if g is None:
        return _absent(q, paper, "needs a packing-fraction axis with ≥ 6 values")
    lo, hi = g.gamma_c_ci
    ok = lo <= PAPER["gamma_c"] <= hi
    note = (f"linear-then-power-law fit of <F>(γ), 95% bootstrap interval [{lo:.3g}, {hi:.3g}]; "
            "agree when it contains 0.645 and the fit is conclusive.")
    if not ok:
        note += (" The DEM's γ is the exact global area fraction of a uniform packing in its "
                 "own cell; the paper's γ is a global value for a non-uniform medium, and "
                 "frictional disks need γ near random loose packing to hold chains.")
    return _fit_row(q, paper, f"{g.gamma_c:.3g} [{lo:.3g}, {hi:.3g}]", ok, note, g)


def _row_beta(d: ReportData) -> Row:
    q, paper = "exponent β of <F> ~ (γ − γ_c)^β", "1.53"
    g = d.gamma_fit
    if g is None:
        return _absent(q, paper, "needs a packing-fraction axis with ≥ 6 values")
    lo, hi = g.beta_ci
    ok = lo <= PAPER["beta"] <= hi
    return _fit_row(q, paper, f"{g.beta:.3g} [{lo:.3g}, {hi:.3g}]", ok,
                    "same fit, 95% bootstrap interval; agree when it contains 1.53 and the fit "
                    "is conclusive.", g)


def _fit_row(q: str, paper: str, dem: str, ok: bool, note: str, g: fits.GammaCFit) -> Row:
    problem = gamma_fit_problem(g)
    if problem:
        return Row(q, paper, dem, "inconclusive", f"{note} Inconclusive: {problem}.")
    return Row(q, paper, dem, _verdict(ok), note)


def _row_spectrum(d: ReportData) -> Row:
    q, paper = "spectral exponent (log-log slope of P(f) at high f)", "≈ −2"
    m, sem, n = _mean_sem(p.summary.get("psd_exponent") for p in d.ok)
    if n == 0:
        return _absent(q, paper, "no spectral fit succeeded")
    ok = abs(m - PAPER["psd_exponent"]) <= max(2 * sem if np.isfinite(sem) else 0,
                                               TOL["psd_exponent"])
    return Row(q, paper, f"{_pm(m, sem)} (mean of {n} runs)", _verdict(ok),
               f"agree within ±{TOL['psd_exponent']} or 2 standard errors.  Above the gauge "
               "resonance the slope is the gauge's, not the medium's.")


def _row_force_tail(d: ReportData) -> Row:
    q, paper = "tail of P(F/<F>)", "exponential"
    m, sem, n = _mean_sem(t.cv for t in d.force_tails)
    if n == 0:
        return _absent(q, paper, "no run with enough samples above <F>")
    return _tail_row(q, paper, m, sem, f"mean over {n} runs of the excess CV above <F> "
                     "(block bootstrap over correlation times)")


def _row_event_tail(d: ReportData, quantity: str) -> Row:
    q = f"avalanche {quantity} distribution"
    t = d.event_tail(quantity)
    if not np.isfinite(t.cv):
        return _absent(q, "exponential", "too few avalanches")
    note = f"excess CV above the mean of {t.count} pooled events scaled by their run's mean"
    if quantity == "duration":
        note += ("; durations are whole numbers of samples, which pulls the CV of short "
                 "events below 1")
    return _tail_row(q, "exponential", t.cv, t.cv_err, note)


def _tail_row(q: str, paper: str, cv: float, err: float, how: str) -> Row:
    ok = abs(cv - 1) <= max(TOL["tail_cv"], 2 * err if np.isfinite(err) else 0)
    shape = "exponential" if ok else ("lighter than exponential" if cv < 1
                                      else "heavier than exponential")
    note = (f"{how}; 1 for an exponential tail, 0.76 for a Gaussian; agree within "
            f"±{TOL['tail_cv']} or 2 standard errors.")
    if not ok:
        note += " " + (CAUSES["light"] if cv < 1 else CAUSES["heavy"])
    return Row(q, f"{paper} (excess CV = 1)", f"CV = {_pm(cv, err)}: {shape}", _verdict(ok),
               note)


def _row_dx_c(d: ReportData) -> Row:
    q, paper = "correlation length Δx_c = v t_c", "≈ one disk diameter (0.81 cm)"
    m, sem, n = _mean_sem(p.summary.get("correlation_length") for p in d.ok)
    if n == 0:
        return _absent(q, paper, "no correlation time could be fitted")
    diam = float(np.mean([p.mean_diameter for p in d.ok]))
    ok = diam / TOL["dx_c_factor"] <= m <= diam * TOL["dx_c_factor"]
    note = (f"agree within a factor {TOL['dx_c_factor']:g} of the mean disk diameter "
            f"({100 * diam:.3g} cm).")
    if not ok and m < diam:
        note += " " + CAUSES["short_dx"]
    return Row(q, paper, f"{_pm(100 * m, 100 * sem)} cm = {m / diam:.2g} diameters "
               f"(mean of {n} runs)", _verdict(ok), note)


def _row_mean_square(d: ReportData) -> Row:
    q, paper = "exponent of <F²> ~ r^x", f"≈ 2β = {2 * PAPER['beta']:.3g}"
    law, g = d.mean_square_law, d.gamma_fit
    if law is None or g is None:
        return _absent(q, paper, "needs ≥ 3 packing fractions above the fitted γ_c")
    problem = gamma_fit_problem(g)
    if problem:
        return Row(q, paper, f"{_pm(law.exponent, law.exponent_err)}", "inconclusive",
                   f"compared with the DEM's 2β, but the γ_c fit is inconclusive: {problem}.")
    beta_err = (g.beta_ci[1] - g.beta_ci[0]) / (2 * 1.96) if np.isfinite(g.beta_ci[0]) \
        else math.nan
    tol = 2 * math.hypot(law.exponent_err if np.isfinite(law.exponent_err) else 0,
                         2 * beta_err if np.isfinite(beta_err) else 0)
    ok = abs(law.exponent - 2 * g.beta) <= tol
    return Row(q, paper, f"{_pm(law.exponent, law.exponent_err)} (2β of the DEM = "
               f"{2 * g.beta:.3g})", _verdict(ok),
               "power law of <F²> against r = (γ − γ_c)/γ_c above the DEM's γ_c; agree when it "
               "is within 2 standard errors of twice the DEM's β.")


def _row_size(d: ReportData) -> Row:
    q, paper = "growth of <F> with tracer diameter a", "faster than linear (nonlinear)"
    laws = d.size_exponents
    if not laws:
        return _absent(q, paper, "needs ≥ 3 tracer diameters at fixed rate and γ")
    p, err = _weighted([law.exponent for _, law in laws], [law.exponent_err for _, law in laws])
    ok = np.isfinite(err) and p - 2 * err > 1 or not np.isfinite(err) and p > 1.2
    note = ("power-law fit of <F>(a) per rate; agree when the exponent exceeds 1 by more "
            "than 2 standard errors.")
    if not ok:
        note += " " + CAUSES["size"]
    return Row(q, paper, f"<F> ~ a^{_pm(p, err)} ({len(laws)} families)", _verdict(ok), note)


def _row_rate(d: ReportData) -> Row:
    q = "growth of <F> with rate ω"
    paper = f"logarithmic, {PAPER_RATE_PER_DECADE:.2f} <F> per decade"
    slopes = d.rate_slopes
    if not slopes:
        return _absent(q, paper, "needs ≥ 3 rates at fixed a and γ")
    s, err = _weighted([x[1] for x in slopes], [x[2] for x in slopes])
    grows = np.isfinite(err) and s - 2 * err > 0
    ok = grows and abs(s - PAPER_RATE_PER_DECADE) <= 2 * err
    beyond = max((p.record.get("metadata") or {}).get("quasi_static_factor") or 0
                 for fam, _, _ in slopes for p in fam.points)
    note = ("fit <F> = A + B ln ω per (a, γ), B ln 10 / <F> averaged over families; agree when "
            "it is above 0 and within 2 standard errors of the paper's value.")
    if not grows:
        note += (" The DEM's contacts are rate independent (Coulomb friction, no ageing or "
                 "viscoelastic relaxation), so in quasi-static flow its statistics depend on "
                 "the displacement only; the paper traces its logarithmic growth to slow "
                 "relaxation of the force-chain network, which the DEM does not have.")
    elif beyond > 1.0:
        note += (f" The fastest runs drive {beyond:.2g}x beyond the measured quasi-static "
                 "range: growth there is inertial, not the slow relaxation the paper invokes.")
    return Row(q, paper, f"{_pm(s, err, 2)} <F> per decade ({len(slopes)} families)",
               _verdict(ok), note)


def _row_product(d: ReportData) -> Row:
    q = "product form F = f1(a) f2(ω) f3(r)"
    a, b = PAPER["f2"]
    c, dd, beta = PAPER["f3"]
    paper = (f"f2 ∝ {a} + {b} log ω ({PAPER_RATE_PER_DECADE:.2f} per decade at 5e-4 Hz), "
             f"f3 ∝ {c} + {dd} r^{beta}")
    fit = d.product_fit
    if fit is None or "r" not in fit.fitted:
        return _absent(q, paper, "needs points above γ_c along at least the packing-fraction "
                       "axis and one more")
    pr, er = fit.params, fit.errors
    parts = [f"f3 ∝ 1 + {pr['d']:.3g} r^{_pm(pr['beta'], er.get('beta', math.nan))}"]
    if "omega" in fit.fitted:
        parts.insert(0, f"f2 ∝ 1 + ({_pm(pr['b'], er['b'], 2)}) log10(ω/{fit.omega_ref:.3g} Hz)")
    if "a" in fit.fitted:
        parts.insert(0, f"f1 ∝ a^{_pm(pr['p'], er['p'], 2)}")
    ok = all(abs(pr[n] - ref) <= 2 * er.get(n, 0) for n, ref in
             (("beta", beta), *((("b", PAPER_RATE_PER_DECADE),) if "omega" in fit.fitted
                                else ())))
    dem = "; ".join(parts) + f" (rms misfit {100 * fit.rms:.2g}%, {len(fit.points)} runs)"
    note = ("least squares on ln F of every run above the DEM's γ_c; agree when the rate "
            "coefficient and the exponent of f3 are within 2 standard errors of the paper's.")
    problem = gamma_fit_problem(d.gamma_fit) if d.gamma_fit else "no γ_c fit"
    if problem:
        return Row(q, paper, dem, "inconclusive", f"{note} Inconclusive: r needs γ_c, and "
                   f"{problem}.")
    return Row(q, paper, dem, _verdict(ok), note)


#: Possible causes of a disagreement, stated as such (none of them is tested by the report).
CAUSES = {
    "light": "Possible causes (not tested here): the gauge force sums several contacts at once, "
             "which narrows P(F/<F>), and a few diameters of drive per run sample few chain "
             "failures, which cuts the tail short.",
    "heavy": "Possible causes (not tested here): many tiny drops from the gauge's own ringing "
             "(its resonance is close to the sampling rate) next to rare chain failures make "
             "the scaled distribution broader than exponential.",
    "short_dx": "Possible cause (not tested here): the exponential fit to the start of C(t) "
                "follows the fast decay of gauge ringing and collisions, which a slow gauge "
                "would not resolve, rather than chain rearrangements.",
    "size": "Possible cause (not tested here): in a narrow annulus a large tracer leaves few "
            "disks beside it, so the medium passes it in a confined channel.",
}


def _weighted(values, errors) -> tuple[float, float]:
    v, e = np.asarray(values, float), np.asarray(errors, float)
    good = np.isfinite(e) & (e > 0)
    if good.all():
        w = 1 / e ** 2
        return float((w * v).sum() / w.sum()), float(1 / math.sqrt(w.sum()))
    return float(v.mean()), float(v.std(ddof=1) / math.sqrt(v.size)) if v.size > 1 else math.nan


def _verdict(ok: bool) -> str:
    return "agree" if ok else "disagree"
