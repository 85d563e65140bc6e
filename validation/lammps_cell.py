"""Cross-check of the demo cell against LAMMPS (GRANULAR package, soft-sphere DEM).

Same geometry, disks (the DEM's prepared packing of seed 1), friction coefficients, drive and
gauge as ``scenes/demo.toml``, in the *lab* frame:

- disks: ``pair_style gran/hooke/history`` (linear spring-dashpot with tangential history and
  Coulomb friction mu = 0.5), kn = ``--kn`` N/m, kt = 2/7 kn, gamma_n near critical (e ~ 0);
- rings: ``fix wall/gran/region`` on two cylinders, mu = 0.5; the pin: a frozen disk;
- plate: per-disk Coulomb friction of the slip u = v - Omega z x r, regularised as
  ``-mu_b m g u / sqrt(|u|^2 + u0^2)`` with u0 = 1 % of the drive speed (``fix addforce`` with
  atom-style variables).  The plate's *torque* on a spinning disk is not modelled;
- gauge: the tracer (41 g: its disk + the gauge's moving mass, no spin) on ``fix spring
  tether`` k = 1000 N/m to its rest point, and ``fix viscous`` c = 2 zeta sqrt(k m), zeta = 0.5;
  the recorded force is k times the tangential deflection.

Needs ``pip install .[validation]`` (lammps, mpich) and ``LD_LIBRARY_PATH=<venv>/lib``.
Usage:  LD_LIBRARY_PATH=.venv/lib python validation/lammps_cell.py --out out/lammps
Writes ``OUT/lammps.npz`` (time [s], force [N]), ``OUT/in.lammps`` (the input used) and prints
<F>, std(F) against the DEM default family over the same displacement window.
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

import numpy as np

MU_B, MU, G, ZETA, K_GAUGE, MASS_GAUGE = 0.3, 0.5, 9.81, 0.5, 1000.0, 0.040


def packing():
    """Return the DEM's scene and prepared packing (seed 1 of scenes/demo.toml)."""
    from dem_cell.loop import initial_state
    from dem_cell.scene import load_scene

    scene = load_scene(Path(__file__).resolve().parents[1] / "scenes" / "demo.toml")
    return scene, initial_state(scene)


def script(scene, state, kn: float, dt: float) -> list[str]:
    """Return the LAMMPS commands (also written to in.lammps)."""
    from dem_cell.sections import disk_mass

    n = scene.disks.count
    m = disk_mass(state.radii, scene)
    m_eff = 0.5 * float(m.mean())
    gamma_n = 2 * math.sqrt(kn / m_eff)  # ~critical: restitution ~ 0 as in the pymunk scene
    om = 2 * math.pi * scene.drive.frequency
    u0 = 0.01 * scene.speed
    xt, yt = (
        scene.tracer.orbit_radius * math.cos(scene.tracer.angle),
        scene.tracer.orbit_radius * math.sin(scene.tracer.angle),
    )
    r_out = scene.cell.outer_radius
    lines = [
        "units si",
        "dimension 2",
        "atom_style sphere",
        "boundary f f p",
        "atom_modify map array",
        "comm_modify vel yes",
        "newton off",
        f"region box block {-r_out - 0.01} {r_out + 0.01} {-r_out - 0.01} {r_out + 0.01}"
        " -0.01 0.01",
        "create_box 3 box",
    ]
    for i in range(n):
        x, y = state.position[i]
        lines.append(f"create_atoms 1 single {x:.17g} {y:.17g} 0")
    lines.append(f"create_atoms 2 single {xt:.17g} {yt:.17g} 0")
    px, py = (
        scene.pin.orbit_radius * math.cos(scene.pin.angle),
        scene.pin.orbit_radius * math.sin(scene.pin.angle),
    )
    lines.append(f"create_atoms 3 single {px:.17g} {py:.17g} 0")
    for i in range(n):
        lines += [
            f"set atom {i + 1} diameter {2 * state.radii[i]:.17g}",
            f"set atom {i + 1} mass {m[i]:.17g}",
        ]
    lines += [
        f"set atom {n + 1} diameter {scene.tracer.diameter:.17g}",
        f"set atom {n + 1} mass {scene.tracer_mass:.17g}",
        f"set atom {n + 2} diameter {scene.pin.diameter:.17g}",
        f"set atom {n + 2} mass 1.0",
        "group disks type 1",
        "group tracer type 2",
        "group pin type 3",
        f"pair_style gran/hooke/history {kn} NULL {gamma_n:.6g} NULL {MU} 1",
        "pair_coeff * *",
        "neighbor 0.002 bin",
        "neigh_modify delay 0 exclude type 3 3",
        f"region outer cylinder z 0 0 {scene.cell.outer_radius} -1 1 side in",
        f"region inner cylinder z 0 0 {scene.cell.inner_radius} -1 1 side out",
        f"fix wo disks wall/gran/region hooke/history {kn} NULL {gamma_n:.6g} NULL {MU} 1"
        " region outer",
        f"fix wi disks wall/gran/region hooke/history {kn} NULL {gamma_n:.6g} NULL {MU} 1"
        " region inner",
        "fix nve disks nve/sphere",
        "fix nvt tracer nve",
        "fix 2d all enforce2d",
        f"variable ux atom vx+{om:.17g}*y",
        f"variable uy atom vy-{om:.17g}*x",
        f"variable un atom sqrt(v_ux^2+v_uy^2+{u0 * u0:.17g})",
        f"variable fx atom -{MU_B * G:.17g}*mass*v_ux/v_un",
        f"variable fy atom -{MU_B * G:.17g}*mass*v_uy/v_un",
        "fix plate disks addforce v_fx v_fy 0.0",
        f"fix gauge tracer spring tether {K_GAUGE} {xt:.17g} {yt:.17g} NULL 0.0",
        f"fix damp tracer viscous {2 * ZETA * math.sqrt(K_GAUGE * scene.tracer_mass):.6g}",
        f"timestep {dt}",
        "thermo 0",
    ]
    return lines


def compare(npz: Path, accuracy_dir: Path, transient_cm: float = 1.0) -> dict:
    """LAMMPS observables against the DEM's default seeds of ``dragcell accuracy``."""
    from experiments.studies import accuracy, paired

    d = np.load(npz)
    speed = 2 * math.pi * 0.0025 * 0.0675  # scenes/demo.toml drive at the tracer
    f = d["force"][d["time"] * speed > transient_cm / 100]
    lam = accuracy.observables(f, float(d["time"][1] - d["time"][0]), speed)
    reps = paired.read_families(accuracy_dir, transient_cm / 100, accuracy.observe).runs["default"]
    out = {
        "lammps": lam,
        "lammps_cpu_s_per_cm": float(d["cpu_s"]) / (100 * d["time"][-1] * speed),
        "ks_to_dem": [accuracy.ks(f, p["force"]) for p in reps.values()],
        "dem_family": accuracy.family_stats(reps),
    }
    for k, v in lam.items():
        m, e = out["dem_family"][k]
        sd = e * math.sqrt(len(reps))  # single-run spread over the DEM seeds
        print(
            f"{k:>13}: LAMMPS {v:.4g}   DEM {m:.4g} +- {e:.2g} (single-run spread {sd:.2g})"
            f"  -> {(v - m) / math.hypot(sd, e):+.1f} sigma"
        )
    print(f"KS(LAMMPS, DEM seed) = {np.round(out['ks_to_dem'], 3).tolist()}")
    return out


def main() -> None:
    """Run LAMMPS on the demo cell (or, with --compare, compare a finished run with the DEM)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("out/lammps"))
    ap.add_argument("--kn", type=float, default=5e3, help="normal contact stiffness [N/m]")
    ap.add_argument("--dt", type=float, default=3e-5, help="time step [s]")
    ap.add_argument("--displacement-cm", type=float, default=2.0)
    ap.add_argument("--sample", type=float, default=0.02, help="sample interval [s]")
    ap.add_argument(
        "--compare",
        type=Path,
        default=None,
        metavar="ACCURACY_DIR",
        help="compare an existing OUT/lammps.npz with the DEM default seeds there",
    )
    args = ap.parse_args()
    if args.compare is not None:
        compare(args.out / "lammps.npz", args.compare)
        return
    from lammps import lammps

    scene, state = packing()
    args.out.mkdir(parents=True, exist_ok=True)
    lines = script(scene, state, args.kn, args.dt)
    (args.out / "in.lammps").write_text("\n".join(lines) + "\n")
    lmp = lammps(cmdargs=["-log", "none", "-screen", "none"])
    for line in lines:
        lmp.command(line)
    every = int(round(args.sample / args.dt))
    n_samples = int(args.displacement_cm / 100 / scene.speed / args.sample)
    yt = scene.tracer.orbit_radius * math.sin(scene.tracer.angle)
    times, force = [], []
    start = time.process_time()
    for k in range(n_samples):
        lmp.command(f"run {every} pre no post no")
        x = lmp.numpy.extract_atom("x")
        ids = lmp.numpy.extract_atom("id")  # local order is re-sorted: find the tracer by id
        i = int(np.flatnonzero(ids[: lmp.extract_global("nlocal")] == scene.disks.count + 1)[0])
        times.append((k + 1) * every * args.dt)
        force.append(K_GAUGE * (float(x[i, 1]) - yt))
        if k % 50 == 0:
            print(
                f"t = {times[-1]:.2f} s  F = {1e3 * force[-1]:.1f} mN  "
                f"CPU {time.process_time() - start:.0f} s",
                flush=True,
            )
    cpu = time.process_time() - start
    np.savez(
        args.out / "lammps.npz",
        time=np.array(times),
        force=np.array(force),
        cpu_s=cpu,
        kn=args.kn,
        dt=args.dt,
    )
    print(f"CPU {cpu:.0f} s for {times[-1]:.1f} simulated s ({cpu / times[-1]:.1f} CPU s per s)")


if __name__ == "__main__":
    main()
