"""``dragcell report``: PNG figures and an ``index.html`` comparing sweep results with the paper.

:func:`write_report` reads one or more sweep output directories, draws every figure of
:data:`experiments.report.figures.FIGURES` the sweeps have the axes for (the others are listed with
the reason they were skipped), builds the paper-vs-DEM table of
:func:`experiments.comparison.claims.comparison` and writes::

    REPORT_DIR/index.html         the page: table, figures, notes, the list of points
    REPORT_DIR/<figure>.png       one image per drawn figure
    REPORT_DIR/summary-<k>.csv    a copy of each sweep's summary table (linked from the page)

The report is built in a temporary directory next to ``REPORT_DIR`` and renamed into place, so
``REPORT_DIR`` holds either the previous report or the complete new one.  The page needs no
network: images and links are relative, the style is inline.  A small script stamps
``data-images`` = ``loaded/total`` on ``<body>`` once the page has loaded (checked by the
browser test).
"""

from __future__ import annotations

import html
import shutil
import warnings
from datetime import UTC, datetime
from pathlib import Path

import numpy as np

from analysis.atomic import replacing_dir
from analysis.errors import InputError
from analysis.runfile import package_versions
from analysis.series import GF
from experiments.comparison.claims import comparison, conditions
from experiments.comparison.families import Onset, ReportData
from experiments.comparison.run_points import RunPoint, load_points
from experiments.comparison.verdicts import Row
from experiments.sweeps.grid import GAMMA, SIZE
from experiments.sweeps.layout import Status, SweepDir, read_declaration

from .figures import FIGURES
from .panels import Skip

#: Marker in the page's ``<meta name="generator">``; a directory holding it may be replaced.
GENERATOR = "dragcell report"
STYLE = """
body { font-family: sans-serif; max-width: 70em; margin: 1em auto; padding: 0 1em;
       color: #222; line-height: 1.4; }
table { border-collapse: collapse; margin: 1em 0; font-size: 0.9em; }
th, td { border: 1px solid #bbb; padding: 0.3em 0.5em; vertical-align: top; text-align: left; }
th { background: #eee; }
td.agree { background: #dff0d8; } td.disagree { background: #f2dede; }
td.not-measured { background: #f5f5f5; color: #666; } td.inconclusive { background: #fcf8e3; }
figure { margin: 1.5em 0; } figure img { max-width: 100%; border: 1px solid #ddd; }
figcaption { font-size: 0.9em; color: #444; } p.skipped { color: #666; font-size: 0.9em; }
"""
CHECK = """<script>
window.addEventListener("load", function () {
  var imgs = Array.prototype.slice.call(document.images);
  var ok = imgs.filter(function (i) { return i.complete && i.naturalWidth > 0; });
  imgs.forEach(function (i) { if (!(i.complete && i.naturalWidth > 0)) i.className = "broken"; });
  document.body.setAttribute("data-images", ok.length + "/" + imgs.length);
});
</script>"""


def write_report(
    dirs: list[str | Path],
    out: str | Path,
    *,
    force: bool = False,
    points: list[RunPoint] | None = None,
    onset: Onset | None = None,
) -> Path:
    """Write the report of the sweep directories ``dirs`` to ``out``; return ``out/index.html``.

    Parameters
    ----------
    dirs : list of path-like
        Sweep output directories (``dragcell sweep ... --out DIR``); their points are merged.
    out : path-like
        Report directory; refused if it holds anything but an earlier report, and that
        is replaced only with ``force`` (files a user added there are kept,
        :func:`analysis.atomic.replacing_dir`).
    force : bool
        Replace an earlier report.
    points : list of RunPoint, optional
        The points to report (default every point of ``dirs``): the results page passes its
        packing family inside the paper's range and the tracer sweep.
    onset : Onset, optional
        gamma_c and beta decided with the packings as blocks (the results page's onset
        section), used for r instead of the report's own fit
        (:class:`~experiments.comparison.families.ReportData`).

    Raises
    ------
    InputError
        A directory is not a sweep output, none has a finished point, or ``out`` is not ours.
    """
    out = Path(out)
    _check_out(out)
    if out.is_dir() and any(out.iterdir()) and not force:  # said before the figures are drawn
        raise InputError(f"--out {out}: holds an earlier report; add --force to replace it")
    decls = [read_declaration(d) for d in dirs]
    data = ReportData(load_points(dirs) if points is None else points, onset)
    with replacing_dir(out, force=force) as tmp:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # fit and band notes repeat per run
            drawn = _draw(data, tmp)
            rows = comparison(data)
            context = conditions(data)
        csvs = _copy_summaries(dirs, tmp)
        page = _page(decls, data, rows, drawn, csvs, context)
        (tmp / "index.html").write_text(page, encoding="utf-8")
    return out / "index.html"


def _check_out(out: Path) -> None:
    if out.exists() and not out.is_dir():
        raise InputError(f"--out {out}: exists and is not a directory")
    if out.is_dir() and any(out.iterdir()):
        index = out / "index.html"
        if not (index.exists() and GENERATOR in index.read_text(errors="replace")[:2000]):
            raise InputError(
                f"--out {out}: is not empty and holds no dragcell report; choose another directory"
            )


def _draw(data: ReportData, tmp: Path) -> list[tuple]:
    """Render every figure; return (spec, file name or None, skip reason) in paper order."""
    out = []
    for spec in FIGURES:
        try:
            fig = spec.draw(data)
        except (Skip, InputError, np.linalg.LinAlgError) as exc:
            out.append((spec, None, str(exc)))
            continue
        name = f"{spec.name}.png"
        fig.savefig(tmp / name, dpi=110)
        out.append((spec, name, ""))
    return out


def _copy_summaries(dirs, tmp: Path) -> list[tuple[str, str]]:
    out = []
    for k, d in enumerate(dirs):
        src = SweepDir(Path(d)).summary
        if src.exists():
            name = f"summary-{k}.csv"
            shutil.copyfile(src, tmp / name)
            out.append((read_declaration(d)["name"], name))
    return out


def _page(decls, data: ReportData, rows: list[Row], drawn, csvs, context: str) -> str:
    e = html.escape
    counts = {
        s: sum(p.status == s for p in data.all) for s in (Status.OK, Status.FAILED, Status.PENDING)
    }
    sweeps = "".join(
        f"<li><b>{e(d['name'])}</b>: {e(d.get('description', ''))} ({len(d['points'])} points)</li>"
        for d in decls
    )
    links = " ".join(
        f'<a href="{e(name)}">{e(label)} summary table (CSV)</a>' for label, name in csvs
    )
    parts = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        f'<meta name="generator" content="{GENERATOR} {e(package_versions()["dragcell"])}">',
        "<title>Virtual slow drag: DEM against Geng &amp; Behringer</title>",
        f"<style>{STYLE}</style></head><body>",
        "<h1>Virtual slow-drag experiment: DEM against Geng &amp; Behringer</h1>",
        f"<p>Generated {datetime.now(UTC):%Y-%m-%d %H:%M} UTC from {len(data.all)} points "
        f"({counts[Status.OK]} finished, {counts[Status.FAILED]} failed, "
        f"{counts[Status.PENDING]} not run) of:"
        f"</p><ul>{sweeps}</ul><p>{links}</p>",
        '<p><a href="#comparison">Paper vs DEM</a> · <a href="#figures">Figures</a> · '
        '<a href="#points">Points</a></p>',
        '<h2 id="comparison">Paper vs DEM</h2>',
        f"<p>{e(context)}</p>",
        _table(rows),
        "<p>Errors are standard errors (between replicas, or batch means of one run) unless an "
        "interval is given.  Forces in the figures are in grams-force (gf = 9.80665 mN), as in "
        "the paper; DEM rates f are plate frequencies, the counterpart of the paper's ω.</p>",
        '<h2 id="figures">Figures</h2>',
        *(_figure_html(*item) for item in drawn),
        '<h2 id="points">Points</h2>',
        _points_table(data),
        CHECK,
        "</body></html>",
    ]
    return "\n".join(parts) + "\n"


def _table(rows: list[Row]) -> str:
    e = html.escape
    body = "".join(
        f"<tr><td>{e(r.quantity)}</td><td>{e(r.paper)}</td><td>{e(r.dem)}</td>"
        f'<td class="{r.verdict.replace(" ", "-")}">{e(r.verdict)}</td>'
        f"<td>{e(r.note)}</td></tr>"
        for r in rows
    )
    return (
        '<table id="comparison-table"><thead><tr><th>quantity</th><th>paper</th>'
        "<th>DEM (uncertainty)</th><th>verdict</th><th>criterion and notes</th></tr>"
        f"</thead><tbody>{body}</tbody></table>"
    )


def _figure_html(spec, name: str | None, reason: str) -> str:
    e = html.escape
    if name is None:
        return (
            f'<p class="skipped" id="fig-{spec.name}">{e(spec.paper)} ({e(spec.caption)}): '
            f"not drawn — {e(reason)}.</p>"
        )
    return (
        f'<figure id="fig-{spec.name}"><img src="{e(name)}" alt="{e(spec.caption)}">'
        f"<figcaption>DEM counterpart of the paper's {e(spec.paper)}: {e(spec.caption)}."
        "</figcaption></figure>"
    )


def _points_table(data: ReportData) -> str:
    e = html.escape
    rows = []
    for p in data.all:
        meta = p.record.get("metadata") or {}
        mean = p.summary.get("mean")
        factor = meta.get("quasi_static_factor")
        rows.append(
            f"<tr><td>{e(p.sweep)}</td><td>{e(p.id)}</td><td>{e(p.status)}</td>"
            f"<td>{p.axis(GAMMA)}</td><td>{p.axis(SIZE)}</td><td>{p.scene.drive.frequency}</td>"
            f"<td>{'' if mean is None else f'{mean / GF:.3g}'}</td>"
            f"<td>{'' if factor is None else f'{factor:.2g}'}</td>"
            f"<td>{e(p.record.get('error') or '')}</td></tr>"
        )
    return (
        '<table id="points-table"><thead><tr><th>sweep</th><th>point</th><th>status</th>'
        "<th>γ</th><th>a [cm]</th><th>f [Hz]</th><th>&lt;F&gt; [gf]</th>"
        "<th>drive / quasi-static limit</th><th>error</th></tr></thead><tbody>"
        + "".join(rows)
        + "</tbody></table>"
    )
