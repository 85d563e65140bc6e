"""``dragcell gamma-c`` and ``dragcell plan``: decide the onset of <F>(gamma); size a sweep.

``dragcell gamma-c TABLE [TABLE ...] [--out DIR]`` fits every finished run of packing sweeps
(summary tables or sweep directories; the plate friction a factor, the seeds blocks) and
prints the verdicts on gamma_c, beta, the form of the law, "close to zero below gamma_c" and
the regime above the paper's range; with ``--out`` it writes ``onset.md`` and
``gamma_c_onset.png`` (``experiments.results.onset``). A plain table of (gamma, <F>) rows,
without seeds, is fitted as one block and said so. ``--network`` (a sweep directory whose
runs have contact snapshots, or the ``load_split.csv`` written before) adds the contact
network: the tracer's load split per gamma and the onset of strong chains spanning to a
ring, gamma_p, beside gamma_c (``experiments.results.causes``, ``analysis.percolation``).

``dragcell plan PILOT [PILOT ...] --design SWEEP.toml --seeds 3 5 10`` reads the finished
points of pilot sweeps (summary tables or sweep directories), fits the laws of <F>(gamma)
with the seeds as blocks and measures the scatter, simulates the candidate sweep file at
each number of seeds under two truths (the pilot's best transition law and its best smooth
law) and prints, per design, how often the results page's verdict on transition against
smooth would be "transition", "smooth" or inconclusive under each, the expected 95 %
half-widths on gamma_c and beta, and the cost in core-hours (``experiments.plan``). With
``--top-up`` the design's runs are added to the pilot's and analysed with them; a (gamma,
seed) the pilot has run is reused and not costed, and ``--seeds 0`` is the pilot as it is.
``--set`` changes the design's scene (``--set run.displacement_cm=83.5``: longer runs).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

#: Prefix of the figures written beside onset.md: the results page written into the same
#: directory (docs/results) draws its own onset.png and network.png from the runs it reads,
#: which are not the tables this command reads.
FIGURES = "gamma_c_"


def register(subparsers) -> None:
    """Add the ``gamma-c`` and ``plan`` subcommands to ``dragcell``'s subparsers."""
    g = subparsers.add_parser(
        "gamma-c",
        help="decide the onset of <F>(gamma): every run, seeds as blocks",
        description="Fit ln <F> of every finished run of packing sweeps with a free effect per "
        "seed (the plate friction a factor), rank the laws with and without a transition by "
        "AICc, and give gamma_c and beta by profile likelihood (one-sided where the data "
        "reach the edge), with a bootstrap over seeds.",
    )
    g.add_argument(
        "tables",
        nargs="+",
        type=Path,
        help="summary.csv files or sweep directories (or one plain CSV of gamma, <F> [N])",
    )
    g.add_argument(
        "--out", type=Path, help=f"write onset.md and {FIGURES}onset.png into this directory"
    )
    g.add_argument(
        "--network",
        type=Path,
        help="a sweep directory whose runs have contact snapshots (the load split is computed "
        "per run; with --out it is written to load_split.csv), or such a load_split.csv: the "
        "onset of strong chains spanning from the tracer to a ring, set beside gamma_c",
    )
    g.add_argument("--force", action="store_true", help="replace the files --out writes")
    g.add_argument(
        "--n-boot",
        type=int,
        default=200,
        help="seed-bootstrap resamples: 0 (none) or >= 40 (default 200)",
    )
    g.add_argument("--seed", type=int, default=0, help="seed of the bootstrap (default 0)")
    g.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    g.set_defaults(func=_run_gamma_c)

    p = subparsers.add_parser(
        "plan",
        help="predict what a packing sweep will decide, and its cost, from a pilot",
        description="Fit a pilot packing sweep (seeds as blocks), measure its scatter, and "
        "simulate a candidate sweep file at several numbers of seeds, drawn from the pilot's "
        "best transition law and from its best smooth law: how often the verdict on "
        "transition against smooth (the results page's, refits included) is decisive each "
        "way, the expected 95%% intervals on gamma_c and beta, the core-hours.",
    )
    p.add_argument("pilot", nargs="+", type=Path, help="summary.csv files or sweep directories")
    p.add_argument("--design", type=Path, required=True, help="the candidate sweep TOML file")
    p.add_argument(
        "--seeds", type=int, nargs="+", default=[3, 5, 10], help="seeds per gamma to try"
    )
    p.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a scene key of the design for every point (as dragcell sweep --set)",
    )
    p.add_argument(
        "--n-sim",
        type=int,
        default=100,
        help="synthetic sweeps per design and truth, >= 10 (default 100: fractions to "
        "+-5 %% or better, one binomial standard error)",
    )
    p.add_argument(
        "--law",
        choices=("offset_power_law", "power_law", "exp_power_law"),
        default=None,
        help="transition law to draw from (default: the best transition law on the pilot by "
        "AICc); the smooth truth is the best smooth law",
    )
    p.add_argument(
        "--gamma-c",
        type=float,
        default=None,
        help="draw with gamma_c moved here (the law refitted to the pilot around it)",
    )
    p.add_argument("--seed", type=int, default=0, help="seed of the synthetic sweeps (default 0)")
    p.add_argument(
        "--top-up",
        action="store_true",
        help="the design adds to the pilot's runs: analyse both as one experiment, reuse the "
        "(gamma, seed) points the pilot has run, cost only the new runs (--seeds 0: the "
        "pilot as it is)",
    )
    p.set_defaults(func=_run_plan)


def _run_gamma_c(args: argparse.Namespace) -> int:
    from analysis.atomic import replacing
    from analysis.errors import InputError, require
    from analysis.jsondata import jsonable
    from analysis.onset import ROBUST_LOWEST, enough, onset_analysis
    from analysis.percolation import span_onset
    from experiments.results.causes import network
    from experiments.results.onset import onset_section, packings

    require(
        args.n_boot == 0 or 40 <= args.n_boot <= 100_000,
        f"--n-boot {args.n_boot} must be 0 (none) or >= 40 (at most 100000): a 95 % percentile "
        "interval needs at least one resample beyond each 2.5 % tail",
    )
    runs, note = _runs(args.tables)
    if args.out is not None:
        names = ["onset.md", f"{FIGURES}onset.png"]
        if args.network is not None:
            names += [f"{FIGURES}network.png"]
            names += ["load_split.csv"] if args.network.is_dir() else []
        for name in names:
            if (args.out / name).exists() and not args.force:
                raise InputError(f"{args.out / name}: exists (use --force to replace it)")
    blocks = packings(runs)
    why = enough(blocks)
    if why is not None:
        raise InputError(f"{', '.join(map(str, args.tables))}: {why}")
    analysis = onset_analysis(blocks, n_boot=args.n_boot, seed=args.seed)
    section = onset_section(runs, analysis=analysis, lowest=ROBUST_LOWEST)
    split = _split(args.network) if args.network is not None else None
    net_text, net_fig, span = "", None, None
    if split is not None:
        span = span_onset(
            split.gamma, split.seed, split.spanning, split.snapshots, n_boot=args.n_boot
        )
        net_text, net_fig = network(split, gamma_c=analysis.gamma_c, onset=span)
    if args.json:
        data = _json(analysis, note)
        if span is not None:
            data["gamma_p"] = jsonable(_json_interval(span.gamma_p))
        print(json.dumps(data, indent=2))
    else:
        for row in section.rows:
            print(f"{row.quantity}: {row.dem}  [{row.verdict}]")
        if net_text:
            print(net_text.rsplit("\n\n", 1)[-1].replace("**", ""))
        if note:
            print(note)
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        words = ["dragcell gamma-c", *map(str, args.tables)]
        if args.network is not None:
            words += ["--network", str(args.network)]
        command = " ".join([*words, "--out", str(args.out)])
        network_md = ""
        if split is not None:
            if args.network.is_dir():
                split.write(args.out / "load_split.csv", f"the runs of {args.network}")
            network_md = (
                "## The contact network: where the drag goes, and when chains span\n\n"
                "Per run, the load split of its contact snapshots after the start-up "
                "(`dem_cell.load_paths`; table `load_split.csv`): mean ± se over the packings "
                f"at each γ.\n\n{net_text}\n\n![network]({FIGURES}network.png)\n\n"
            )
        text = (
            f"<!-- generated by: {command} -->\n\n# {section.title}\n\n{section.body}\n\n"
            f"![onset]({FIGURES}onset.png)\n\n{network_md}Regenerate: `{command}`.\n"
        )
        with replacing(args.out / "onset.md") as tmp:
            tmp.write_text(text)
        figures = [*section.figures, *((("network", net_fig),) if net_fig is not None else ())]
        for stem, fig in figures:
            with replacing(args.out / f"{FIGURES}{stem}.png") as tmp:
                fig.savefig(tmp, dpi=130, format="png")
        print(f"wrote {args.out / 'onset.md'}")
    return 0


def _split(path: Path):
    """Return the load split per run of a sweep directory, or of a table written before."""
    from analysis.errors import InputError
    from experiments.comparison.run_points import load_points
    from experiments.results.causes import read_split, split_runs

    if path.is_dir():
        if not (path / "sweep.json").is_file():
            raise InputError(f"--network {path}: not a sweep directory (no sweep.json)")
        split = split_runs(load_points([path]))
    elif path.is_file():
        split = read_split(path)
    else:
        raise InputError(f"--network {path}: no such directory or table")
    if split.n == 0:
        raise InputError(f"--network {path}: no finished run with contact snapshots")
    return split


def _json(a, note: str) -> dict:
    """Return the onset analysis as plain data (null where an interval end is open)."""
    from analysis.jsondata import jsonable

    return jsonable(
        {
            "verdict": a.verdict,
            "preference": a.preference,
            "transition_delta": a.transition_delta,
            "law": a.law,
            "gamma_c": _json_interval(a.gamma_c),
            "beta": _json_interval(a.beta),
            "boot_gamma_c": list(a.boot_gamma_c),
            "boot_beta": list(a.boot_beta),
            "laws": {f.law: {"theta": f.theta, "delta_aicc": a.delta(f.law)} for f in a.fits},
            "packings": a.n,
            "seeds": a.n_blocks,
            "criterion": a.criterion,
            "note": note or None,
        }
    )


def _json_interval(iv) -> dict:
    """Return an interval as plain data (null where an end is open)."""
    return {
        "estimate": iv.estimate,
        "lo": None if iv.open_lo else iv.lo,
        "hi": None if iv.open_hi else iv.hi,
        "bound": iv.bound,
        "text": iv.text(),
    }


def _runs(paths):
    """Return the runs of sweep tables, or a plain (gamma, <F>) table as one block (and a note)."""
    import csv

    import numpy as np

    from analysis.readers import read_table
    from experiments.results.onset import PackingRuns, read_runs

    first = paths[0]
    table = first / "summary.csv" if first.is_dir() else first
    header = []
    if table.is_file():
        with open(table, newline="") as fh:
            header = next(csv.reader(fh), [])
    if "seed" in header or len(paths) > 1:
        return read_runs(paths), ""
    cols = read_table(table, min_columns=2)
    n = cols[0].size
    runs = PackingRuns(cols[0], cols[1], np.full(n, "0"), np.zeros(n), np.full(n, table.stem))
    return runs, (
        f"{table}: no seed column, so every row is one packing of one block: replicas that "
        "share packings across gamma are treated as independent (give the sweep's summary "
        "table to block them)"
    )


def _run_plan(args: argparse.Namespace) -> int:
    import time

    from analysis.errors import require
    from experiments.plan import plan, read_pilot
    from experiments.sweeps.file import load_sweep

    require(10 <= args.n_sim <= 10_000, f"--n-sim = {args.n_sim}: allowed 10 .. 10000")
    least = 0 if args.top_up else 2
    require(all(least <= s <= 1000 for s in args.seeds), f"--seeds: each {least} .. 1000")
    if args.gamma_c is not None:
        require(0.0 < args.gamma_c < 1.0, f"--gamma-c = {args.gamma_c}: allowed (0, 1)")
    pilot = read_pilot(args.pilot)
    design = load_sweep(args.design, args.overrides)
    start = time.process_time()
    result = plan(
        pilot,
        design,
        args.seeds,
        n_sim=args.n_sim,
        law=args.law,
        gamma_c=args.gamma_c,
        seed=args.seed,
        top_up=args.top_up,
    )
    print(_text(result, design, time.process_time() - start))
    return 0


def _text(result, design, cpu_s: float) -> str:
    from analysis.onset import DECISIVE_DELTA, ROBUST_LOWEST

    t, sc, pi = result.truth, result.scatter, result.pilot
    sm, ssc = result.smooth_truth, result.smooth_scatter
    n = result.rows[0].power.n_sim

    def law(fit) -> str:
        return f"{fit.law} ({', '.join(f'{k} = {v:.4g}' for k, v in fit.theta.items())})"

    lines = [
        f"pilot: {pi.n_runs} runs -> {pi.runs.n} packings, {len(pi.runs.blocks)} seeds, "
        f"{pi.length_cm:.1f} cm analysed per run ({', '.join(pi.sources)})",
        f"truth T (transition): {law(t)}",
        f"truth S (smooth): {law(sm)}",
        f"scatter of ln <F>: packing {sc.packing_sd:.3f} (T) / {ssc.packing_sd:.3f} (S), run "
        f"{sc.run_sd:.3f} at {sc.length_cm:.0f} cm (falls as 1/length), seeds {sc.seed_sd:.3f} "
        "(removed as blocks)",
        f"design: {design.source}, {result.gamma.size} gamma <= 0.785 fitted "
        f"({result.gamma.min():.3g} .. {result.gamma.max():.3g}), {result.length_cm:.1f} cm "
        f"analysed per run; cost = the sweep's cost model x {result.cost_factor:.2f} "
        "(the pilot's measured / modelled, per gamma)",
        *(
            [
                f"top-up: the design's runs added to the pilot's {pi.runs.n} packings and "
                "analysed with them; a (gamma, seed) the pilot has run is reused; runs and "
                "core-h are the new runs'"
            ]
            if result.top_up
            else []
        ),
        f"verdict: the results page's on transition against smooth -- every candidate law, "
        f"decisive beyond ΔAICc {DECISIVE_DELTA:g}, and the same preference in the refits from "
        f"{', '.join(f'{g:.2f}' for g in ROBUST_LOWEST)}; the seed bootstrap (the second judge "
        "of gamma_c and beta) is not simulated",
        "",
        "                          truth T: transition          truth S: smooth",
        "seeds  runs  core-h   'trans'  'smooth'  incon.   'trans'  'smooth'  incon."
        "  gamma_c +-95%  closed  beta +-95%  target",
    ]
    for r in result.rows:
        p, q = r.power, r.smooth
        lines.append(
            f"{r.seeds:5d}  {r.points:4d}  {r.core_hours:6.1f}   {p.transition:7.0%}  "
            f"{p.smooth:8.0%}  {p.inconclusive:6.0%}   {q.transition:7.0%}  {q.smooth:8.0%}  "
            f"{q.inconclusive:6.0%}  {p.gamma_c_half_width:13.4f}  {p.gamma_c_closed:6.0%}  "
            f"{p.beta_half_width:10.3f}  {p.target:6.0%}"
        )
        lines.append(
            "       decisive per fit range, 'trans' / 'smooth' under T | under S: "
            + "; ".join(
                f"from {g0:.2f}: {a:.0%} / {b:.0%} | {c:.0%} / {d:.0%}"
                for (g0, a, b), (_, c, d) in zip(p.ranges, q.ranges, strict=True)
            )
        )
    lines.append(
        f"({n} synthetic sweeps per design and truth: each fraction to +-{50 / n**0.5:.0f} % "
        f"or better (one binomial standard error), 0 % meaning < {300 / n:.0f} % at 95 %; "
        "half-widths are medians over the sweeps of truth T whose interval closed inside the "
        f"data; target: 'transition' with gamma_c to +-0.02 at 95 %; {cpu_s:.0f} CPU s)"
    )
    return "\n".join(lines)
