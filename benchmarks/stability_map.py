"""Stability map of the DEM: (time step x gauge stiffness) and (time step x iterations x packing).

Map A (gauge): the demo cell at damping ratio 0.5 (default) and 0, tracer started 0.1 mm off
its rest position (so the gauge rings), 1 s of drive at each (dt, k); the up-front check of
``load_scene`` (omega dt <= 0.5) is bypassed with ``dataclasses.replace`` to find where the
integration itself fails.  Recorded: the gauge deflection's envelope growth (last 0.2 s over
first 0.2 s) and the first failure monitor (:func:`dem_cell.observers.check`) that fires.

Map B (contacts): the demo cell driven for ``--drive-cm`` of plate displacement at each
(dt, iterations, packing fraction).  Recorded: max overlap / small diameter, kinetic energy
relative to the plate (max over the last half), the failure monitor that fires, and the static
substrate friction's creep: among the disks that the plate should hold at rest (plate-frame speed
below 1e-3 of the tracer's drive speed, no contact), the median plate-frame speed, and the
fraction of all disks exactly at rest (< 1e-9 m/s).

Writes ``OUT/stability_gauge.csv``, ``OUT/stability_contacts.csv`` and ``OUT/stability.png``.
Usage:  python benchmarks/stability_map.py [--out out/stability] [--only gauge|contacts]
(~2 min + ~4 min on one core).

``--scene scenes/paper.toml --grid paper`` runs the paper cell's design instead
(:data:`experiments.studies.paper_cell.STABILITY`, ``docs/stability.md``): map A as time step x
gauge stiffness (at the scene's moving mass) and time step x moving mass (at its stiffness),
map B as time step x iterations x packing fraction 0.40 .. 0.80, and with the 40 g gauge the
longer steps; one packing is prepared per packing fraction and reused.  It writes
``OUT/stability_<map>.csv`` per map and the figure of the stiffness and contact maps.
``--list`` prints the points and their estimated cost (dem_cell/cost.py) and exits.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import math
from pathlib import Path

import numpy as np

from dem_cell.loop import Simulation, initial_state
from dem_cell.observers import monitored
from dem_cell.scene import InstabilityError, SceneError, load_scene

SCENE = Path(__file__).resolve().parents[1] / "scenes" / "demo.toml"
GAUGE_DT = (2.5e-4, 5e-4, 1e-3, 2e-3, 4e-3, 8e-3)
GAUGE_K = (1e3, 1e4, 1e5, 1e6)
GAUGE_ZETA = (0.5, 0.0)
CONTACT_DT = (1e-3, 2e-3, 3e-3)
CONTACT_IT = (1, 2, 5, 20)
CONTACT_GAMMA = (0.70, 0.80)


class Probe:
    """Every ``period`` steps: gauge stretch, overlap, kinetic energy; runs the monitors."""

    def __init__(self, period: int):
        self.period, self.rows = period, []

    def __call__(self, sim: Simulation) -> None:
        """Record one sample and raise InstabilityError when a monitor fires."""
        _, stretch, ov, ke = monitored(sim)
        self.rows.append((sim.time, stretch, ov, ke))


def gauge_point(
    dt: float,
    k: float | None,
    zeta: float = 0.5,
    seconds: float = 1.0,
    *,
    scene_path: Path = SCENE,
    mass_g: float | None = None,
    state=None,
) -> dict:
    """One (dt, k or moving mass, damping ratio) point of map A (``state``: a prepared packing)."""
    base = load_scene(scene_path, ["output.snapshot_interval_s=0"])
    k = base.gauge.stiffness if k is None else k
    mass = base.gauge.moving_mass if mass_g is None else 1e-3 * mass_g
    scene = dataclasses.replace(
        base,
        solver=dataclasses.replace(base.solver, dt=dt),
        gauge=dataclasses.replace(base.gauge, stiffness=k, damping_ratio=zeta, moving_mass=mass),
    )
    state = initial_state(base) if state is None else state
    pos = state.position.copy()
    pos[-1, 1] += 1e-4  # ring the gauge (tangential direction at angle 0 is +y)
    sim = Simulation(scene, dataclasses.replace(state, position=pos))
    probe = Probe(max(1, round(0.005 / dt)))
    cause = ""
    try:
        sim.run(int(round(seconds / dt)), [probe])
    except InstabilityError as exc:
        cause = str(exc).split(" s ", 1)[-1]
    rows = np.array(probe.rows).reshape(-1, 4)
    w = max(1, rows.shape[0] // 5)
    # a blow-up before the second probe leaves nothing to compare: it grew without bound
    growth = (
        float(np.abs(rows[-w:, 1]).max() / max(np.abs(rows[:w, 1]).max(), 1e-300))
        if rows.shape[0] >= 2
        else math.inf
    )
    return {
        "dt_s": dt,
        "k_N_per_m": k,
        "moving_mass_g": 1e3 * mass,
        "damping_ratio": zeta,
        "omega_dt": 2 * math.pi * scene.gauge_resonance * dt,
        "growth": growth,
        "failed_at_s": sim.time if cause else math.nan,
        "cause": cause,
    }


def contact_point(
    dt: float,
    iterations: int,
    gamma: float,
    drive_cm: float,
    *,
    scene_path: Path = SCENE,
    extra: tuple[str, ...] = (),
    states: dict | None = None,
) -> dict:
    """One (dt, iterations, gamma) point of map B (``states``: packings by gamma, reused).

    A packing the preparation cannot reach, or a step the scene refuses, is a row with its
    one-line error as the cause (the failure mode "stalled preparation" or "refused").
    """
    try:
        scene = load_scene(
            scene_path,
            [
                *extra,
                f"solver.dt_s={dt}",
                f"solver.iterations={iterations}",
                f"disks.packing_fraction={gamma}",
                "output.snapshot_interval_s=0",
            ],
        )
        key = (gamma, scene.disks.count)
        if states is not None and key not in states:
            states[key] = initial_state(scene)
        sim = Simulation(scene, None if states is None else states[key])
    except SceneError as exc:
        return {
            "dt_s": dt,
            "iterations": iterations,
            "packing_fraction": gamma,
            "cause": f"refused before the run: {exc}",
        }
    probe = Probe(max(1, round(0.02 / dt)))
    steps = int(round(drive_cm / 100 / scene.speed / dt))
    cause = ""
    try:
        sim.run(steps, [probe])
    except InstabilityError as exc:
        cause = str(exc).split(" s ", 1)[-1]
    rows = np.array(probe.rows)
    b = sim.bodies()
    speed = np.hypot(*b.velocity[: scene.disks.count].T)
    held = speed < 1e-3 * scene.speed
    return {
        "dt_s": dt,
        "iterations": iterations,
        "packing_fraction": gamma,
        "max_overlap_per_d": float(rows[:, 2].max() / scene.disks.diameters[0]),
        "late_ke_J": float(rows[rows.shape[0] // 2 :, 3].max()),
        "creep_median_m_s": float(np.median(speed[held])) if held.any() else math.nan,
        "at_rest_fraction": float(np.mean(speed < 1e-9)),
        "failed_at_s": sim.time if cause else math.nan,
        "cause": cause,
    }


def write(rows: list[dict], path: Path) -> None:
    """CSV of one map."""
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)


def figure(gauge: list[dict], contacts: list[dict], path: Path) -> Path:
    """Map A (growth factor, failures crossed) and map B (max overlap per panel of gamma)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    zetas = sorted({r["damping_ratio"] for r in gauge}, reverse=True) or list(GAUGE_ZETA)
    gammas = sorted({r["packing_fraction"] for r in contacts}) or list(CONTACT_GAMMA)
    fig, axes = plt.subplots(
        1,
        len(zetas) + len(gammas),
        figsize=(5 * (len(zetas) + len(gammas)), 4.4),
        constrained_layout=True,
    )
    for ax, zeta in zip(axes, zetas, strict=False):
        sel = [r for r in gauge if r["damping_ratio"] == zeta]
        if not sel:
            continue
        x = np.array([r["dt_s"] for r in sel])
        y = np.array([r["k_N_per_m"] for r in sel])
        g = np.array([r["growth"] for r in sel])
        failed = np.array([bool(r.get("cause")) for r in sel])
        sc = ax.scatter(
            x, y, c=np.log10(np.clip(g, 1e-6, 1e6)), cmap="coolwarm", vmin=-3, vmax=3, s=80
        )
        ax.scatter(x[failed], y[failed], marker="x", color="k", s=80, label="monitor stopped run")
        kk = np.geomspace(y.min(), y.max(), 50)
        mass = 1e-3 * sel[0].get("moving_mass_g", 40.0) + 0.97e-3  # + the tracer's own disk
        f0 = np.sqrt(kk / mass) / (2 * np.pi)
        for c, ls in ((0.5, "-"), (2.0, "--")):
            ax.plot(c / (2 * np.pi * f0), kk, "k", ls=ls, lw=1, label=f"omega dt = {c:g}")
        fig.colorbar(sc, ax=ax, label="log10 gauge envelope growth in 1 s")
        ax.set(
            xscale="log",
            yscale="log",
            xlabel="dt [s]",
            ylabel="gauge k [N/m]",
            title=f"A: gauge, damping ratio {zeta:g} (mass {1e3 * mass:.3g} g)",
            xlim=(1.5e-4, 1.3e-2),
        )
        ax.legend(fontsize=7, loc="lower left")
    for ax, gamma in zip(axes[len(zetas) :], gammas, strict=False):
        sel = [r for r in contacts if r["packing_fraction"] == gamma and "max_overlap_per_d" in r]
        if not sel:
            continue
        x = np.array([r["dt_s"] for r in sel])
        y = np.array([r["iterations"] for r in sel])
        ov = np.array([r["max_overlap_per_d"] for r in sel])
        sc = ax.scatter(x, y, c=np.log10(ov), cmap="viridis", s=90, vmin=-4, vmax=-1)
        for r in sel:
            txt = f"{100 * r['max_overlap_per_d']:.2g}%"
            if r.get("cause"):
                txt += " STOP"
            ax.annotate(
                txt,
                (r["dt_s"], r["iterations"]),
                fontsize=7,
                xytext=(4, 4),
                textcoords="offset points",
            )
        fig.colorbar(sc, ax=ax, label="log10 max overlap / small diameter")
        ax.set(
            xscale="log",
            yscale="log",
            xlabel="dt [s]",
            ylabel="solver iterations",
            title=f"B: contacts, packing fraction {gamma:g}",
        )
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def paper_figure(out: Path) -> Path:
    """The paper cell's map: gauge failures (dt x stiffness, dt x mass) and overlap tables.

    Top: every gauge point as a dot, crossed where a monitor stopped the run, with the lines
    omega dt = 0.5 (the scene's refusal) and 2 (semi-implicit Euler's undamped limit).
    Bottom: the largest overlap per small diameter over (packing fraction, iterations), one
    table per time step, stopped runs marked.  (The envelope growth of the demo map is not
    drawn: in the paper cell the drive loads the 4 g gauge within the second, so its growth is
    the load's, not the ringing's.)
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    stiff = _read(out / "stability_gauge_stiffness.csv")
    mass = _read(out / "stability_gauge_mass.csv")
    contacts = _read(out / "stability_contacts.csv")
    dts = sorted({r["dt_s"] for r in contacts})
    fig, axes = plt.subplots(2, max(2, len(dts)), figsize=(11, 8), constrained_layout=True)
    for ax, rows, key, label in (
        (axes[0, 0], stiff, "k_N_per_m", "gauge k [N/m] (4 g)"),
        (axes[0, 1], mass, "moving_mass_g", "moving mass [g] (1000 N/m)"),
    ):
        for zeta, marker, shift in ((0.5, "o", 1.0), (0.0, "s", 1.08)):
            sel = [r for r in rows if r["damping_ratio"] == zeta]
            x = np.array([r["dt_s"] * shift for r in sel])
            y = np.array([r[key] for r in sel])
            bad = np.array([bool(r.get("cause")) for r in sel])
            ax.scatter(
                x[~bad],
                y[~bad],
                marker=marker,
                color="C0" if zeta else "C2",
                label=f"ran, damping ratio {zeta:g}",
            )
            ax.scatter(
                x[bad],
                y[bad],
                marker="x",
                s=90,
                color="C3",
                label=f"stopped, damping ratio {zeta:g}" if bad.any() else None,
            )
        vals = np.geomspace(min(r[key] for r in rows), max(r[key] for r in rows), 50)
        k = vals if key == "k_N_per_m" else np.full_like(vals, 1000.0)
        m = (4.0 if key == "k_N_per_m" else vals) * 1e-3 + 0.97e-3  # + the tracer's disk
        omega = np.sqrt(k / m)
        for c, ls in ((0.5, "-"), (2.0, "--")):
            ax.plot(c / omega, vals, "k", ls=ls, lw=1, label=f"omega dt = {c:g}")
        ax.set(
            xscale="log",
            yscale="log",
            xlabel="dt [s]",
            ylabel=label,
            title="A: the gauge, 1 s of drive per point",
        )
        ax.legend(fontsize=6)
    gammas = sorted({r["packing_fraction"] for r in contacts})
    its = sorted({r["iterations"] for r in contacts})
    for ax, dt in zip(axes[1], dts, strict=False):
        grid = np.full((len(its), len(gammas)), np.nan)
        for r in contacts:
            if r["dt_s"] == dt:
                i, j = its.index(r["iterations"]), gammas.index(r["packing_fraction"])
                grid[i, j] = r["max_overlap_per_d"]
                txt = f"{100 * r['max_overlap_per_d']:.2g}%" + (" STOP" if r.get("cause") else "")
                ax.text(j, i, txt, ha="center", va="center", fontsize=7, color="w")
        im = ax.imshow(
            np.log10(grid), origin="lower", cmap="viridis", vmin=-3.5, vmax=-1.3, aspect="auto"
        )
        ax.set(
            xticks=range(len(gammas)),
            xticklabels=[f"{g:g}" for g in gammas],
            yticks=range(len(its)),
            yticklabels=[f"{i:g}" for i in its],
            xlabel="packing fraction",
            ylabel="solver iterations",
            title=f"B: largest overlap / small d, dt = {1e3 * dt:g} ms, 1 cm",
        )
        fig.colorbar(im, ax=ax, label="log10 overlap / d (STOP at 0.05)")
    path = out / "stability_paper.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _read(path: Path) -> list[dict]:
    if not path.exists():
        return []
    with open(path) as fh:
        rows = list(csv.DictReader(fh))
    return [
        {k: (v if k == "cause" else float(v)) for k, v in r.items() if v not in ("", None)}
        for r in rows
    ]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("out/stability"))
    ap.add_argument("--only", choices=("gauge", "contacts"), default=None)
    ap.add_argument("--drive-cm", type=float, default=1.0)
    ap.add_argument("--scene", type=Path, default=SCENE, help="base scene (default the demo cell)")
    ap.add_argument("--grid", choices=("demo", "paper"), default="demo")
    ap.add_argument("--list", action="store_true", help="print the points and their cost, exit")
    ap.add_argument("--replot", action="store_true", help="redraw the figure from --out's CSVs")
    args = ap.parse_args()
    if args.replot:
        print("wrote", paper_figure(args.out) if args.grid == "paper" else demo_figure(args.out))
        return None
    if args.grid == "paper":
        return paper_grid(args)
    args.out.mkdir(parents=True, exist_ok=True)
    if args.only in (None, "gauge"):
        rows = []
        for zeta in GAUGE_ZETA:
            for dt in GAUGE_DT:
                for k in GAUGE_K:
                    rows.append(gauge_point(dt, k, zeta))
                    print(rows[-1], flush=True)
        write(rows, args.out / "stability_gauge.csv")
    if args.only in (None, "contacts"):
        rows = []
        for gamma in CONTACT_GAMMA:
            for dt in CONTACT_DT:
                for it in CONTACT_IT:
                    rows.append(contact_point(dt, it, gamma, args.drive_cm))
                    print(rows[-1], flush=True)
        write(rows, args.out / "stability_contacts.csv")
    print("wrote", demo_figure(args.out))


def demo_figure(out: Path) -> Path:
    """The demo map's figure from the CSVs in ``out``."""
    return figure(
        _read(out / "stability_gauge.csv"),
        _read(out / "stability_contacts.csv"),
        out / "stability.png",
    )


def paper_points(scene_path: Path) -> list[tuple[str, dict]]:
    """Every point of the paper design as (map, keyword arguments of its point function)."""
    from experiments.studies.paper_cell import STABILITY

    out = []
    for name in ("gauge_stiffness", "gauge_mass"):
        grid = STABILITY[name]
        axis = "gauge.stiffness_N_per_m" if name == "gauge_stiffness" else "gauge.moving_mass_g"
        for zeta in grid["gauge.damping_ratio"]:
            for dt in grid["solver.dt_s"]:
                for v in grid[axis]:
                    kw = {"k": v} if name == "gauge_stiffness" else {"k": None, "mass_g": v}
                    out.append((name, {"dt": dt, "zeta": zeta, **kw}))
    for name in ("contacts", "contacts_heavy_gauge"):
        grid = STABILITY[name]
        extra = tuple(f"gauge.moving_mass_g={m:g}" for m in grid.get("gauge.moving_mass_g", ()))
        for gamma in grid["disks.packing_fraction"]:
            for dt in grid["solver.dt_s"]:
                for it in grid["solver.iterations"]:
                    out.append(
                        (
                            name,
                            {
                                "dt": dt,
                                "iterations": it,
                                "gamma": gamma,
                                "drive_cm": grid["drive_cm"],
                                "extra": extra,
                            },
                        )
                    )
    return out


def point_cost(scene_path: Path, kw: dict) -> float:
    """Estimated core-hours of one point (steps exact, throughput of dem_cell/cost.py)."""
    from dem_cell.cost import iteration_factor, steps_per_second

    base = load_scene(scene_path)
    if "iterations" in kw:
        gamma_disks = base.disks.count * kw["gamma"] / base.disks.packing_fraction
        steps = kw["drive_cm"] / 100 / base.speed / kw["dt"]
        rate = steps_per_second(gamma_disks) / iteration_factor(kw["iterations"])
    else:
        steps = 1.0 / kw["dt"]  # one second of drive
        rate = steps_per_second(base.disks.count) / iteration_factor(base.solver.iterations)
    return steps / rate / 3600


def paper_grid(args) -> None:
    """Run (or ``--list``) the paper cell's stability design into ``args.out``."""
    import warnings

    points = paper_points(args.scene)
    if args.list:
        total = 0.0
        for name, kw in points:
            c = point_cost(args.scene, kw)
            total += c
            print(f"{name}\t{kw}\t~{c:.2g} core-h")
        print(
            f"total\t{len(points)} points, ~{total:.2g} core-hours (estimate; one packing "
            "preparation per packing fraction, ~4 CPU s each in the paper cell, not counted)"
        )
        return
    args.out.mkdir(parents=True, exist_ok=True)
    states: dict = {}
    base_state = None
    rows: dict[str, list[dict]] = {}
    for name, kw in points:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            if "iterations" in kw:
                row = contact_point(scene_path=args.scene, states=states, **kw)
            else:
                if base_state is None:
                    base_state = initial_state(load_scene(args.scene))
                row = gauge_point(scene_path=args.scene, state=base_state, **kw)
        rows.setdefault(name, []).append(row)
        print(name, row, flush=True)
    for name, rs in rows.items():
        keys = list(dict.fromkeys(k for r in rs for k in r))
        write([{k: r.get(k, "") for k in keys} for r in rs], args.out / f"stability_{name}.csv")
    print("wrote", paper_figure(args.out))


if __name__ == "__main__":
    main()
