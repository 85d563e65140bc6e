"""Freezing idle disks (``solver.freeze_idle``) in the paper cell: speed, then accuracy.

``speed`` (default): the paper cell is driven ``--warmup-cm`` (steady drag), then one
simulation without freezing and one with it (``--set`` adds overrides to the latter) continue
from that same state.  Both first run ``--settle-s`` untimed, so the frozen set reaches its
steady size; then ``--rounds`` rounds of ``--steps`` steps alternate between them in this one
process, each with the sampler of a real run.  Printed per round: steps/s of both (CPU and
wall) and the fraction of disks frozen; then the median of the paired per-round ratios.  Also
the largest displacement of a disk frozen through a whole round (0 by construction).

``family OUT``: the accuracy check, run only if the speed pays: seeds 1..``--seeds`` of the
paper cell with and without freezing, ``--displacement-cm`` of drive each, the first
``--transient-cm`` dropped, judged on the rate study's observables
(:func:`experiments.studies.rate.observables`) by
:func:`experiments.studies.accuracy.table` against the runs
without freezing, in units of one run's noise (their seeds' spread).  The runs are a study
on the sweep engine (:mod:`experiments.studies.paired`), one at a time, into the sweep
directory ``OUT/runs``; finished ones are reused.  Writes ``OUT/freeze.md`` and
``OUT/freeze.csv``.

Usage: python benchmarks/dem_freeze.py [speed] [--steps 20] [--rounds 100] [--warmup-cm 2]
       python benchmarks/dem_freeze.py family OUT [--seeds 4] [--displacement-cm 14]
(speed: one core, ~3 min on a quiet one; family: ~8 runs of ~1.5 min each on a quiet core)
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from dem_cell.loop import Simulation
from dem_cell.observers import Sampler
from dem_cell.scene import load_scene
from experiments.studies import accuracy, paired, rate
from experiments.sweeps.execution import run_sweep

PAPER = Path(__file__).parents[1] / "scenes" / "paper.toml"
ON = ["solver.freeze_idle=true"]


class _Sink:
    def add_sample(self, **values):
        pass


def timed(sim: Simulation, steps: int) -> tuple[float, float]:
    """CPU and wall seconds of ``steps`` more steps of ``sim`` with a real run's sampler."""
    sampler = Sampler(sim.scene.steps(sim.scene.output.sample_interval), _Sink())
    cpu, wall = time.process_time(), time.perf_counter()
    sim.run(steps, [sampler])
    return time.process_time() - cpu, time.perf_counter() - wall


def speed(args: argparse.Namespace) -> None:
    off = load_scene(PAPER)
    on = load_scene(PAPER, [*ON, *args.set])
    warm = Simulation(off)
    warm.run(int(args.warmup_cm / 100 / (off.speed * off.solver.dt)))
    state = warm.state()
    sims = {"off": Simulation(off, state), "on": Simulation(on, state)}
    settle = off.steps(args.settle_s)
    for sim in sims.values():
        sim.run(settle)
    # not physics: the settled frozen set kept as it is, no decisions -- what freezing would
    # give if deciding cost nothing and no disk ever had to wake
    sims["fixed"] = Simulation(
        replace(on, solver=replace(on.solver, freeze_check_steps=10**9)), sims["on"].state()
    )
    print(
        f"paper cell, {off.disks.count} disks, {1e3 * off.drive.frequency:g} mHz, "
        f"dt {off.solver.dt:g} s, "
        f"{off.solver.iterations} it.; warm-up {args.warmup_cm:g} cm, settle {settle} steps; "
        f"freezing: {' '.join([*ON, *args.set])}; {args.rounds} turns of {args.steps} steps "
        "each, in alternation",
        flush=True,
    )
    cpu = {k: np.zeros(args.rounds) for k in sims}
    wall = {k: np.zeros(args.rounds) for k in sims}
    frozen = np.zeros(args.rounds)
    for r in range(args.rounds):
        for name, sim in sims.items():
            cpu[name][r], wall[name][r] = timed(sim, args.steps)
        frozen[r] = sims["on"].frozen.mean()
    blocks = max(1, args.rounds // 10)
    print(
        f"steps/s without freezing: {args.steps * args.rounds / cpu['off'].sum():.0f} CPU, "
        f"{args.steps * args.rounds / wall['off'].sum():.0f} wall"
    )
    for name, label in (
        ("on", "with freezing"),
        ("fixed", "frozen set held, no decisions (not physics)"),
    ):
        for kind, data in (("CPU", cpu), ("wall", wall)):
            whole = data["off"].sum() / data[name].sum()
            per = [
                a.sum() / b.sum()
                for a, b in zip(
                    np.array_split(data["off"], blocks),
                    np.array_split(data[name], blocks),
                    strict=True,
                )
            ]
            q = np.percentile(per, [25, 50, 75])
            print(
                f"  {label:44s} steps/s ratio ({kind:4s}) {whole:.3f}; {blocks} blocks: "
                f"median {q[1]:.3f}, quartiles {q[0]:.3f}-{q[2]:.3f}",
                flush=True,
            )
    kept, moved = still_frozen(sims["on"], 200)
    print(
        f"fraction of disks frozen: {frozen.mean():.3f} (first turn {frozen[0]:.3f}, last "
        f"{frozen[-1]:.3f}); {kept} disks frozen at every decision of 200 more steps moved "
        f"at most {moved:.3g} m"
    )


class _Tracker:
    """Disks frozen at every freezing decision seen (period: the decision interval)."""

    def __init__(self, sim: Simulation):
        self.period, self.kept = sim.scene.solver.freeze_check_steps, sim.frozen

    def __call__(self, sim: Simulation) -> None:
        self.kept &= sim.frozen


def still_frozen(sim: Simulation, steps: int) -> tuple[int, float]:
    """Disks frozen throughout ``steps`` more steps, and their largest displacement [m]."""
    before = sim.state()
    track = _Tracker(sim)
    sim.run(steps, [track])
    moved = np.abs(sim.state().position[:-1] - before.position[:-1])[track.kept]
    return int(track.kept.sum()), float(moved.max(initial=0.0))


def family(args: argparse.Namespace) -> None:
    fams = {"off": [], "on": [*ON, *args.set]}
    common = [f"output.sample_displacement_mm={rate.SAMPLE_MM:g}"]
    scene = load_scene(PAPER, common)
    snap = scene.steps(0.01 / scene.speed) * scene.solver.dt  # a snapshot per cm, as the rate study
    plan = [*common, f"output.snapshot_interval_s={snap!r}"]
    plan.append(f"run.displacement_cm={args.displacement_cm}")
    study = paired.study_sweep(
        "freeze", PAPER, paired.settings(fams, range(1, args.seeds + 1), plan)
    )
    run_sweep(study, args.out / "runs", workers=1, progress="lines")
    runs = paired.read_families(args.out / "runs", args.transient_cm / 100, rate.observe).runs
    rows = accuracy.table(
        runs,
        scene.disks.diameters[0],
        reference="off",
        noise_family="off",
        statistical=rate.STATISTICAL,
        cost_base="off",
        overrides=fams,
    )
    accuracy.write_csv(rows, args.out / "freeze.csv")
    text = markdown(rows, args)
    (args.out / "freeze.md").write_text(text)
    print(text)


def markdown(rows: list[dict], args: argparse.Namespace) -> str:
    """Per observable: the two family means and the paired bias in one run's noise."""
    on = next(r for r in rows if r["label"] == "on")
    off = next(r for r in rows if r["label"] == "off")
    scale, unit = rate.DISPLAY_SCALE, rate.DISPLAY_UNIT
    lines = [
        f"Paper cell, seeds 1-{args.seeds}, {args.displacement_cm:g} cm each, first "
        f"{args.transient_cm:g} cm dropped; freezing: {' '.join([*ON, *args.set])}.",
        "",
        "| observable | without | with | bias / noise (+- se) | within noise |",
        "|---|---|---|---|---|",
    ]
    for k in rate.OBSERVABLES:
        name = rate.TITLES[k] + (f" [{unit[k]}]" if k in unit else "")
        if k == "mean_overlap":
            judged = f"{on['mean_overlap_err_over_noise']:.2f} tol."
        elif k == "ks":
            judged = f"{on['ks_err_over_noise']:.2f} +- {on['ks_se_over_noise']:.2f} (KS ratio)"
        else:
            judged = f"{on[f'{k}_bias'] / on[f'{k}_noise']:+.2f} +- {on[f'{k}_se_over_noise']:.2f}"
        x = scale.get(k, 1.0)
        lines.append(
            f"| {name} | {x * off[k]:.4g} | {x * on[k]:.4g} | {judged} | "
            f"{'yes' if on[f'{k}_ok'] else '**no**'} |"
        )
    lines += [
        "",
        f"CPU s per cm: without {off['cost_s_per_cm']:.3g}, with "
        f"{on['cost_s_per_cm']:.3g} (ratio {off['cost_s_per_cm'] / on['cost_s_per_cm']:.3f})"
        f"; within noise on every observable: {'yes' if on['within_noise'] else 'no'}",
    ]
    return "\n".join(lines) + "\n"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="command")
    sp = sub.add_parser("speed")
    fp = sub.add_parser("family")
    fp.add_argument("out", type=Path)
    fp.add_argument("--seeds", type=int, default=4)
    fp.add_argument("--displacement-cm", type=float, default=rate.DISPLACEMENT_CM)
    fp.add_argument("--transient-cm", type=float, default=rate.TRANSIENT_CM)
    for p in (ap, sp, fp):
        p.add_argument(
            "--set",
            nargs="*",
            default=[],
            metavar="SECTION.KEY=VALUE",
            help="overrides of the freezing runs (default none)",
        )
    for p in (ap, sp):
        p.add_argument("--steps", type=int, default=20)
        p.add_argument("--rounds", type=int, default=100)
        p.add_argument("--warmup-cm", type=float, default=2.0)
        p.add_argument("--settle-s", type=float, default=0.5)
    args = ap.parse_args()
    if args.command == "family":
        family(args)
    else:
        speed(args)


if __name__ == "__main__":
    main()
