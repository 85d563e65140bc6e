"""``dragcell results``: the paper's programme, from its sweep directories to ``docs/results/``.

:func:`write_results` reads the programme's sweeps (:data:`SWEEPS`: ``scenes/sweeps/*.toml``;
the packing family is the onset sweeps with ``packing_mu``,
:func:`~experiments.results.section.packing_family`) from one runs directory and the rate
study (``docs/rate.md``) from another, assembles one
:class:`~experiments.results.section.Section` per part of the programme, and writes::

    OUT/results.md              the page: the paper-vs-DEM table, every section, the cost of
                                each protocol and the commands that regenerate it
    OUT/<figure>.png            the sections' figures
    OUT/<sweep>-summary.csv     each sweep's summary table
    OUT/ageing/*.json           the slide-hold-slide results (``RUNS/ageing/*.json``)
    OUT/studies/*.csv           the paper-cell accuracy and ingredient tables
                                (``RUNS/studies/*.csv``), which annotate each row with the
                                settings and ingredients that move it beyond noise
    OUT/<table>.csv             the tables a section rests on (the model verdict's cache)
    OUT/report/                 the full sweep report (``dragcell report``) of the same runs

Everything is built in a temporary directory beside ``OUT`` and swapped in, so ``OUT`` holds
the previous results or the complete new ones.  Unfinished sweeps are shown as such: the page
always says how many points each number rests on, and a section with no data names the
command that measures it (``docs/results/PROGRAMME.md`` plans them).
"""

from __future__ import annotations

import math
import re
import shutil
from collections.abc import Callable
from dataclasses import replace
from datetime import UTC, datetime
from pathlib import Path

import numpy as np

from analysis.atomic import replacing_dir
from analysis.errors import InputError
from analysis.inference import holm
from experiments.comparison.claims import comparison
from experiments.comparison.families import ReportData
from experiments.comparison.run_points import RunPoint, load_points
from experiments.comparison.verdicts import Row, Verdict
from experiments.report.page import write_report
from experiments.sweeps.layout import Status, read_summary

from . import (
    calibration,
    causes,
    friction,
    gauge,
    long_runs,
    mu_b,
    mu_scale,
    onset,
    packing,
    rate,
    sensitivity,
    tracer,
)
from .section import Section, claim_families, md_table

#: The programme's sweeps, in page order: name -> what it measures.  ``packing`` (3 seeds at
#: mu_b = 0.39) and ``gauge`` are read where they exist but no longer needed (:data:`OPTIONAL`);
#: the onset sweep, its top-up and ``packing_mu`` are the page's packing family
#: (:func:`~experiments.results.section.packing_family`).
SWEEPS = {
    "friction": "mu_b fit",
    "packing": "gamma sweep (first mu_b fit, superseded)",
    "packing_mu": "gamma sweep at the shipped mu_b: 3 more packings of the family",
    "packing_onset": "gamma sweep through the onset: the packing family",
    "packing_onset_topup": "three more packings through the onset",
    "tracer": "tracer-size sweep",
    "gauge": "k_eff against the gauge (stiffness and mass together, superseded)",
    "gauge_stiffness": "k_eff against the gauge stiffness at a fixed moving mass",
    "long_runs": "three 120 cm runs: where <F> levels off",
}
#: The rate study at the shipped defaults (mu_b = 0.34, 4 g gauge): three rates over the top
#: 0.6 decade of the quasi-static range on 8 packings, the cheapest family found that tests the
#: paper's growth per decade with 90 % power (docs/results/PROGRAMME.md).
RATE_COMMAND = (
    "dragcell rate-study scenes/paper.toml --out RUNS/rate --rates 0.0025 0.005 0.01 "
    "--seeds 8 --jobs 2"
)
#: Sweeps no longer needed: their commands are not listed, and a missing one is not "not run"
#: (the first packing sweep at mu_b = 0.39, superseded by the packing family at the shipped
#: value; the gauge scan that changed the moving mass with the stiffness, superseded by
#: ``gauge_stiffness``).
OPTIONAL = ("packing", "gauge")
#: A section builder: the points of every sweep loaded -> its part of the page.
SectionBuilder = Callable[[list[RunPoint]], Section]


def claim_points(points: list[RunPoint]) -> list[RunPoint]:
    """Return the points the per-run claims and the sweep report rest on.

    The families of :func:`~experiments.results.section.claim_families` (the packing family
    inside the paper's range and the finished tracer sweep), one list.
    """
    return [p for mine in claim_families(points).values() for p in mine]


#: Section builders of the points, in page order (the rate study's section, which reads its
#: own directory, is placed fifth: "not measured" with its command when none is given).
SECTIONS: tuple[SectionBuilder, ...] = (
    friction.section,
    long_runs.section,
    packing.section,
    mu_scale.section,
    onset.section,
    mu_b.section,
    tracer.section,
    gauge.section,
    calibration.section,
    causes.section,
    causes.tail_section,
)
#: The sweeps each section's data come from, for the command a section with none names.
MEASURED_BY: dict[SectionBuilder, tuple[str, ...]] = {
    friction.section: ("friction",),
    long_runs.section: ("long_runs",),
    tracer.section: ("tracer",),
    gauge.section: ("gauge_stiffness",),
    calibration.section: ("packing_onset", "packing_onset_topup", "packing_mu", "tracer"),
}
#: Quantities of :func:`experiments.comparison.claims.comparison` that a section measures better.
REPLACED = (
    "critical packing fraction γ_c",
    "exponent β of <F> ~ (γ − γ_c)^β",
    "growth of <F> with tracer diameter a",
    "growth of <F> with rate ω",
)
#: Family-wise error rate of the page's rule over its tests (Holm) [-].
FAMILY_ALPHA = 0.05
#: Marker line of a results page; a directory holding it may be replaced.
GENERATOR = "<!-- generated by dragcell results -->"


def write_results(
    runs: str | Path,
    out: str | Path,
    rate_dir: str | Path | None = None,
    *,
    sections: tuple[SectionBuilder, ...] = SECTIONS,
    force: bool = False,
) -> Path:
    """Write the programme's results page; return ``OUT/results.md``.

    Parameters
    ----------
    runs : path-like
        Directory holding the sweep output directories named as in :data:`SWEEPS` (missing
        ones are reported as not run).
    out : path-like
        Output directory; refused if it exists and is not a results directory, and an
        earlier results directory is replaced only with ``force`` (files a user added there
        are kept, an edited ``results.md`` is replaced with a warning:
        :func:`analysis.atomic.replacing_dir`).
    rate_dir : path-like, optional
        The rate study's output directory (``dragcell rate-study``), for the rate section.
    sections : tuple of callable
        Section builders, each taking the loaded points and returning a
        :class:`~experiments.results.section.Section` (default :data:`SECTIONS`).
    force : bool
        Replace an earlier results directory.
    """
    runs, out = Path(runs), Path(out)
    if not runs.is_dir():
        raise InputError(f"{runs}: no such runs directory")
    if out.exists() and not (out / "results.md").is_file():
        raise InputError(f"{out} exists and is not a results directory; choose another --out")
    if out.exists() and GENERATOR not in (out / "results.md").read_text():
        raise InputError(f"{out}/results.md was not written by dragcell results; not replaced")
    if out.exists() and not force:  # said before the sections are computed
        raise InputError(f"--out {out}: holds earlier results; add --force to replace them")
    dirs = {name: runs / name for name in SWEEPS if (runs / name / "sweep.json").is_file()}
    points = load_points(list(dirs.values())) if dirs else []
    built = [measure_with(build(points), MEASURED_BY.get(build, ())) for build in sections]
    ageing = sorted((runs / causes.AGEING_DIR).glob("*.json"))
    built.append(causes.ageing_section(ageing))
    studies = sensitivity.read_studies(runs)
    built.insert(
        min(4, len(built)),
        rate.section(Path(rate_dir)) if rate_dir is not None else rate.not_run(RATE_COMMAND),
    )
    with replacing_dir(out, force=force) as tmp:
        for section in built:
            for stem, fig in section.figures:
                fig.savefig(tmp / f"{stem}.png", dpi=110)
            for name, text in section.tables:
                (tmp / name).write_text(text)
        for name, root in dirs.items():
            shutil.copyfile(root / "summary.csv", tmp / f"{name}-summary.csv")
        for sub, paths in (
            (causes.AGEING_DIR, ageing),
            (sensitivity.STUDIES_DIR, sorted((runs / sensitivity.STUDIES_DIR).glob("*.csv"))),
        ):
            if paths:
                (tmp / sub).mkdir()
                for path in paths:
                    shutil.copyfile(path, tmp / sub / path.name)
        mine = claim_points(points)
        if mine:
            write_report(
                sorted({dirs[p.sweep] for p in mine}),
                tmp / "report",
                points=mine,
                onset=onset.reference(points),
            )
        (tmp / "results.md").write_text(_page(built, points, dirs, runs, rate_dir, studies))
    return out / "results.md"


def measure_with(section: Section, sweeps: tuple[str, ...]) -> Section:
    """Give a section with no data the commands that measure it, if it names none.

    A section that is not measured yet says so in a paragraph of its own (``Not
    measured...``); the page adds the ``dragcell sweep`` commands of ``sweeps`` (in order)
    when its text names no command.
    """
    body = section.body
    empty = any(par.startswith("Not measured") for par in body.split("\n\n"))
    if not sweeps or "dragcell " in body or not empty:
        return section
    commands = " then ".join(
        f"`dragcell sweep scenes/sweeps/{s}.toml --out RUNS/{s} --workers 2`" for s in sweeps
    )
    return replace(section, body=f"{body}\n\nMeasure it with {commands}.")


def table_rows(sections: list[Section], points: list[RunPoint]) -> list[Row]:
    """Return the paper-vs-DEM table: the sections' rows, then the sweep report's other claims.

    A cause a section measured (:attr:`Section.causes`) replaces the untested one in the notes.
    """
    rows = [r for s in sections for r in s.rows]
    mine = claim_points(points)
    if not mine:
        return rows
    taken = {r.quantity for r in rows} | set(REPLACED)
    data = ReportData(mine, onset.reference(points))
    measured = dict(c for s in sections for c in s.causes)
    return rows + [r for r in comparison(data, measured) if r.quantity not in taken]


def _page(sections, points, dirs, runs, rate_dir, studies=()) -> str:
    rows = sensitivity.annotate(table_rows(sections, points), list(studies))
    table = md_table(
        ["claim", "paper", "DEM", "verdict", "criterion / note"],
        [[r.quantity, r.paper, r.dem, f"**{r.verdict}**", r.note] for r in rows],
    )
    stamp = datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC")
    parts = [
        GENERATOR,
        "# The paper's experiments in the paper's cell",
        "Geng & Behringer, *Slow Drag in 2D Granular Media*, run as virtual experiments on the "
        "DEM in the paper's own cell (rings 10.5 / 25.4 cm, ~2400 bidisperse disks, tracer at "
        "r = 17.95 cm) at the measured quasi-static rate (docs/rate.md).  Every verdict states "
        f"its criterion; a number resting on unfinished sweeps says so.  Generated {stamp}.",
        "## In short",
        summary_text(rows),
        "## Paper against DEM",
        table,
        "## Many comparisons: the family-wise rule",
        family_text(rows),
        *(
            f"## {s.title}\n\n{s.body}"
            + "".join(f"\n\n![{stem}]({stem}.png)" for stem, _ in s.figures)
            for s in sections
        ),
        "## Cost and how to regenerate",
        _cost(points, dirs),
        _commands(runs, rate_dir),
    ]
    return "\n\n".join(parts) + "\n"


def family_text(rows: list[Row], alpha: float = FAMILY_ALPHA) -> str:
    """Return the page's family-wise rule: Holm over the rows that are tests, and what survives.

    A row is a test when it carries the p-value of the null its verdict rests on
    (:attr:`Row.p_value`); the rest (model rankings, composite criteria, nothing measured) are
    listed as outside the family.  A decisive verdict that rests on rejecting its null stands
    when the Holm-adjusted p-value is at most ``alpha``; otherwise it reads inconclusive under
    the rule.
    """
    tests = [r for r in rows if np.isfinite(r.p_value)]
    if not tests:
        return "No row carries a p-value: no family to correct."
    h = holm([r.p_value for r in tests], alpha)
    table = []
    for r, adj in zip(tests, h.adjusted, strict=True):
        decisive = r.verdict in (Verdict.AGREE, Verdict.DISAGREE) and r.null
        under = (
            ("stands" if adj <= alpha else "**inconclusive under Holm**")
            if decisive
            else f"{r.verdict} (rejects nothing)"
        )
        table.append(
            [r.quantity, f"{r.verdict}", r.null or "—", f"{r.p_value:.2g}", f"{adj:.2g}", under]
        )
    outside = [r.quantity for r in rows if not np.isfinite(r.p_value)]
    fallen = sum(row[-1].startswith("**") for row in table)
    return (
        f"{len(tests)} rows are tests, each at 5 % on its own.  The page's family-wise rule is "
        f"Holm's step-down correction over them (`analysis.inference.holm`, family-wise error "
        f"{100 * alpha:g} %, valid under any dependence between the rows, which share runs): "
        "a verdict that rests on rejecting its null stands when its adjusted p-value is at "
        f"most {alpha:g}.  {fallen} of them {'falls' if fallen == 1 else 'fall'} to "
        "inconclusive under the rule.  p-values: "
        "Student t for fitted slopes and means over packings, the seed-block bootstrap for the "
        "centres over runs (resolution 1/2000, so the smallest reads ~0.001).\n\n"
        + md_table(["claim", "verdict", "null rejected", "p", "Holm p", "under Holm"], table)
        + "\n\nOutside the family (not a test of one null: a model ranking by AICc, a "
        "composite of several criteria, or nothing measured): " + "; ".join(outside) + "."
    )


#: A row's condition suffix, e.g. " (γ = 0.56)": rows that differ only in it are one claim.
_CONDITION = re.compile(r" \((?:γ|a|ω) = [^)]*\)$")


def summary_text(rows: list[Row], alpha: float = FAMILY_ALPHA) -> str:
    """Return the verdicts counted and the claims the DEM contradicts, in a few lines.

    Rows of one claim at several conditions (``... (γ = 0.56)``) are one bullet; each says
    whether it stands under the page's family-wise rule (:func:`family_text`).
    """
    counts = {v: sum(r.verdict == v for r in rows) for v in Verdict}
    tested = [v for v in Verdict if counts[v]]
    head = f"Of {len(rows)} claims of the paper: " + ", ".join(f"{counts[v]} {v}" for v in tested)
    tests = [r for r in rows if np.isfinite(r.p_value)]
    adjusted = (
        dict(
            zip(
                (r.quantity for r in tests),
                holm([r.p_value for r in tests], alpha).adjusted,
                strict=True,
            )
        )
        if tests
        else {}
    )
    claims: dict[str, list[Row]] = {}
    for r in rows:
        if r.verdict == Verdict.DISAGREE:
            claims.setdefault(_CONDITION.sub("", r.quantity), []).append(r)
    against = []
    for claim, rs in claims.items():
        holds = [adjusted.get(r.quantity, math.nan) <= alpha for r in rs]
        rule = (
            "stands under Holm"
            if all(holds)
            else "outside the family-wise rule (not a test of one null)"
            if not any(r.quantity in adjusted for r in rs)
            else "inconclusive under Holm"
            if not any(holds)
            else f"{sum(holds)} of {len(rs)} stand under Holm"
        )
        if len(rs) == 1:
            dem = f"DEM {rs[0].dem}"
        else:
            where = [_CONDITION.search(r.quantity).group(0).strip(" ()") for r in rs]
            judged = sum(_CONDITION.sub("", r.quantity) == claim for r in rows)
            dem = f"at {len(rs)} of {judged} conditions; " + "; ".join(
                f"{w}: {r.dem}" for w, r in zip(where, rs, strict=True)
            )
        against.append(f"- **{claim}** ({rule}): {dem} (paper: {rs[0].paper})")
    return (
        head
        + ".  Each verdict's criterion is in the table below; each disagreement's section says "
        "what was measured about its cause, and a cause not measured is said to be untested."
        + ("\n\nWhere the DEM disagrees:\n\n" + "\n".join(against) if against else "")
    )


def _cost(points: list[RunPoint], dirs: dict[str, Path]) -> str:
    rows = []
    for name, what in SWEEPS.items():
        if name not in dirs:
            if name not in OPTIONAL:
                rows.append([name, what, "not run", "—"])
            continue
        summary = read_summary(dirs[name] / "summary.csv")
        done = [r for r in summary if r["status"] == Status.OK]
        hours = sum(float(r["wall_time_s"] or 0) for r in done) / 3600
        rows.append([name, what, f"{len(done)} of {len(summary)}", f"{hours:.2f}"])
    return (
        "Core-hours are the finished points' wall time on this 2-core machine (one point "
        "per core); `dragcell sweep FILE --list` prints the estimate before a run, and "
        "docs/results/PROGRAMME.md plans what is missing.\n\n"
        + md_table(["sweep", "measures", "points finished", "core-hours"], rows)
    )


def _commands(runs: Path, rate_dir) -> str:
    lines = [
        f"dragcell sweep scenes/sweeps/{n}.toml --out {runs}/{n} --workers 2"
        for n in SWEEPS
        if n not in OPTIONAL
    ]
    holds = " ".join(f"{h:g}" for h in causes.PAPER_PROTOCOL["holds"])
    lines += [
        f"dragcell slide-hold-slide scenes/paper.toml --set run.seed={k} --holds {holds} "
        f"--slide-s {causes.PAPER_PROTOCOL['slide']:g} --window-s "
        f"{causes.PAPER_PROTOCOL['window']:g} --out {runs}/{causes.AGEING_DIR}/seed{k}.json"
        for k in (1, 2)
    ]
    lines.append(RATE_COMMAND.replace("RUNS/rate", str(rate_dir or f"{runs}/rate")))
    lines.append(f"dragcell results {runs} --out docs/results --rate {rate_dir or f'{runs}/rate'}")
    return (
        "Sweeps resume: rerunning a command continues where it stopped.  The order and the "
        "cost of each are in docs/results/PROGRAMME.md.\n\n```\n" + "\n".join(lines) + "\n```"
    )
