"""Which plate friction mu_b each loaded sweep ran at, and whether mu_b only scales a number.

The scene ships mu_b = 0.34 (the friction section's fit) and the programme's sweeps run
there; :func:`section` lists each loaded sweep's mu_b, read from its points' scenes, against
it.  The superseded pilots ran elsewhere (the packing, tracer and gauge pilots at the first
fit 0.39, the first rate study at 0.3); where the packing pilot and its repeat at 0.34
(``packing_mu``) are both loaded they share their seeds, so each (gamma, packing) is a
pair: :func:`paired_changes` measures how the summary statistics the rows rest on move with
mu_b (a seed-block bootstrap interval of the mean paired change), and :func:`section` then
states per row whether mu_b only scales its number or the row must be rerun.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from analysis.inference import cluster_bootstrap
from dem_cell.scene import load_scene
from experiments.comparison.run_points import RunPoint
from experiments.sweeps.grid import GAMMA

from .friction import PAPER_SCENE
from .section import Section, finished, md_table

#: Sweeps of the pair: the packing sweep at the first fit, its repeat at the refit.
BASE, REPEAT = "packing", "packing_mu"
#: Summary statistics compared pair by pair: name -> (label, value of one run's summary).
STATISTICS = {
    "ln_mean": ("ln <F>", lambda s: np.log(s["mean"])),
    "cv": ("std(F)/<F>", lambda s: s["std"] / s["mean"]),
    "psd_exponent": ("spectral exponent", lambda s: s["psd_exponent"]),
    "ln_dx_c": ("ln Δx_c", lambda s: np.log(s["correlation_length"])),
    "release_samples": (
        "mean release duration [samples]",
        lambda s: s["avalanches"]["mean_duration"] / s["dt"],
    ),
    "ln_k_eff": ("ln k_eff (releases)", lambda s: np.log(s["avalanches"]["rate_peak"])),
}


@dataclass(frozen=True)
class PairedChange:
    """Mean change of a statistic from the base mu_b to the repeat's, over pairs.

    Attributes
    ----------
    name, label : str
        Key of :data:`STATISTICS` and its label.
    change : float
        Mean over pairs of (repeat - base) [unit of the statistic].
    ci : tuple of float
        95 % interval, resampling whole packings (seeds) [unit of the statistic].
    pairs : int
        Pairs used [-].
    """

    name: str
    label: str
    change: float
    ci: tuple[float, float]
    pairs: int

    @property
    def unchanged(self) -> bool:
        """Whether the interval contains 0."""
        return bool(self.ci[0] <= 0 <= self.ci[1])


def paired_changes(base: list[RunPoint], repeat: list[RunPoint]) -> dict[str, PairedChange]:
    """Change of every :data:`STATISTICS` entry between paired runs (same gamma and seed)."""
    first = {(p.axis(GAMMA), p.record.get("seed")): p for p in base}
    out = {}
    for name, (label, get) in STATISTICS.items():
        diff, seeds = [], []
        for p in repeat:
            q = first.get((p.axis(GAMMA), p.record.get("seed")))
            if q is None:
                continue
            try:
                d = float(get(p.summary) - get(q.summary))
            except (KeyError, TypeError, ZeroDivisionError):
                continue
            if np.isfinite(d):
                diff.append(d), seeds.append(p.record.get("seed"))
        if len(diff) >= 3:
            est = cluster_bootstrap(diff, seeds, np.mean)
            out[name] = PairedChange(name, label, est.estimate, est.ci, len(diff))
    return out


def _mu(points: list[RunPoint], sweep: str) -> str:
    values = sorted({p.scene.friction.substrate for p in finished(points, sweep)})
    return ", ".join(f"{v:g}" for v in values) or "not run"


def _scales(ch: dict[str, PairedChange], name: str) -> str:
    c = ch.get(name)
    if c is None:
        return "not paired"
    word = "unchanged" if c.unchanged else "**changes**"
    return f"{c.label} {word} ({c.change:+.3g}, 95 % [{c.ci[0]:+.3g}, {c.ci[1]:+.3g}])"


def _rows(points: list[RunPoint], ch: dict[str, PairedChange]) -> list[list[str]]:
    pt = f"packing (mu_b = {_mu(points, BASE)}), tracer ({_mu(points, 'tracer')})"
    gauge = _mu(points, "gauge")
    return [
        [
            "γ_c, β, form of <F>(γ), <F> below γ_c",
            f"packing ({_mu(points, BASE)}) and packing_mu ({_mu(points, REPEAT)})",
            "both shown on the page",
            "no: both mu_b run",
        ],
        ["spectral exponent", pt, _scales(ch, "psd_exponent"), _rerun(ch, "psd_exponent")],
        [
            "tail of P(F/<F>), calibrated model (KS of F/<F>)",
            pt,
            _scales(ch, "cv") + " (the shape statistic every summary carries)",
            _rerun(ch, "cv"),
        ],
        [
            "avalanche size distribution",
            pt,
            "sizes over their run's mean: scale-free; " + _scales(ch, "cv"),
            _rerun(ch, "cv"),
        ],
        [
            "avalanche duration distribution",
            pt,
            _scales(ch, "release_samples") + ", a sub-sample shift",
            "no: not measurable at this sampling at either mu_b",
        ],
        ["correlation length Δx_c", pt, _scales(ch, "ln_dx_c"), _rerun(ch, "ln_dx_c")],
        [
            "growth of <F> with a (p), width and kurtosis against a",
            pt,
            "a ratio or log-slope: invariant if mu_b's factor does not depend on a; the pair "
            "shows it does not depend on γ (section above), across a it is not tested",
            "advised: tracer sweep at 0.34 (15 points, ~2.2 core-h)",
        ],
        [
            "growth of <F> with rate ω",
            "rate study (its mu_b read from its run files: the rate section)",
            "a ratio <F>(f)/<F>(1 mHz): invariant if mu_b's factor does not depend on ω; "
            "not tested",
            "advised: rate study at 0.34",
        ],
        [
            "k_eff against the gauge (both rows)",
            f"gauge (mu_b = {gauge})",
            _scales(ch, "ln_k_eff"),
            "the separating sweep (gauge_stiffness.toml) runs at 0.34",
        ],
        [
            "product form",
            pt,
            "prefactor scales; exponents as for p and the γ law",
            "with the tracer sweep",
        ],
    ]


def _rerun(ch: dict[str, PairedChange], name: str) -> str:
    c = ch.get(name)
    if c is None:
        return "not paired: rerun at 0.34 to know"
    return "no: mu_b does not move it at this resolution" if c.unchanged else "yes, at 0.34"


def _one_mu(points: list[RunPoint]) -> str:
    """Return, without the old pair, each loaded sweep's mu_b against the shipped one."""
    shipped = load_scene(PAPER_SCENE).friction.substrate
    rows, off = [], []
    for sweep in sorted({p.sweep for p in finished(points)}):
        mu = _mu(points, sweep)
        rows.append([f"`{sweep}`", mu, "yes" if mu == f"{shipped:g}" else "**no**"])
        if mu != f"{shipped:g}" and sweep != "friction":  # the fit scans mu_b by design
            off.append(sweep)
    head = (
        f"`scenes/paper.toml` ships mu_b = {shipped:g}.  The sweeps loaded and their plate "
        "friction (read from each point's scene):\n\n"
        + md_table(["sweep", "mu_b", "at the shipped value"], rows)
        if rows
        else f"`scenes/paper.toml` ships mu_b = {shipped:g}; no sweep is loaded."
    )
    tail = (
        "Rows resting on " + ", ".join(f"`{s}`" for s in off) + " ran at another mu_b: rerun "
        "them at the shipped value (docs/results/PROGRAMME.md)."
        if off
        else "Every row above rests on runs at the shipped value (the friction fit scans it), "
        "so no row needs mu_b's scale factor.  Whether mu_b only scales <F> was measured on "
        "the paired sweeps `packing.toml` (0.39) and `packing_mu.toml` (0.34); not loaded "
        "here (`dragcell sweep scenes/sweeps/packing.toml --out RUNS/packing --workers 2`, "
        "then `packing_mu.toml`)."
    )
    return (
        f"{head}\n\n{tail}  The rate study's plate friction is read from its run files "
        "(the rate section)."
    )


def section(points: list[RunPoint]) -> Section:
    """Return the section listing each row's mu_b and what mu_b does to it."""
    title = "Three values of mu_b behind one page"
    ch = paired_changes(finished(points, BASE), finished(points, REPEAT))
    if not ch:
        return Section("The plate friction behind each sweep", _one_mu(points))
    rows = _rows(points, ch)
    stats = md_table(
        ["statistic", "pairs", "change 0.39 → 0.34", "95 % (seeds as blocks)", "mu_b moves it"],
        [
            [
                c.label,
                str(c.pairs),
                f"{c.change:+.3g}",
                f"[{c.ci[0]:+.3g}, {c.ci[1]:+.3g}]",
                "no" if c.unchanged else "**yes**",
            ]
            for c in ch.values()
        ],
    )
    body = (
        f"The packing sweep ran at mu_b = {_mu(points, 'packing')}, its repeat at "
        f"{_mu(points, 'packing_mu')}; `scenes/paper.toml` ships "
        f"{load_scene(PAPER_SCENE).friction.substrate:g} (the friction section).  "
        "The packing sweep and its repeat at the refit share their seeds, so each "
        "(γ, packing) is a pair: the change of each summary statistic from one mu_b to the "
        "other, mean over pairs with a 95 % interval that resamples whole packings (a "
        "statistic is moved by mu_b when the interval excludes 0):\n\n"
        + stats
        + "\n\nPer row of the table above, the sweep it rests on, what mu_b does to its "
        "number, and whether it must be rerun at the shipped 0.34:\n\n"
        + md_table(["row", "rests on", "what mu_b does", "rerun at 0.34"], rows)
    )
    return Section(title, body)
