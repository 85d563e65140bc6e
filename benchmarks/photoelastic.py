"""Wall time of a photoelastic image of the paper's full cell (2443 disks, 1200 x 1200 px).

The cell is synthetic, so the script needs no long DEM run: the paper scene's disk count and
bidisperse radii on a triangular lattice of the mean diameter in the annulus, each
disk loaded by 2-7 random rim forces -- a snapshot of the demo cell after 2 cm of drive has 2.9
loads per disk and at most 6 on one disk, so the load axis (padded to the most any disk carries)
is at least as long as a real one.  Prints the
best of ``--repeat`` runs for the monochrome render, the full lab picture (rings, pins,
tracer), the white-light (three-wavelength) picture and a 3 cm crop around the tracer at the
same pixel count.

Usage: python benchmarks/photoelastic.py [--pixels 1200] [--repeat 3]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from dem_cell.photoelastic import render, rim_loads
from dem_cell.polariscope import cell_window, snapshot_image, tracer_window
from dem_cell.scene import load_scene


def synthetic_snapshot(rng: np.random.Generator) -> tuple[dict, dict]:
    """Paper-cell geometry with random rim loads, in the layout of ``read_snapshot``."""
    scene = load_scene(Path(__file__).parents[1] / "scenes" / "paper.toml", [])
    step = float(np.mean(scene.disks.diameters))
    line = np.arange(-scene.cell.outer_radius, scene.cell.outer_radius, step)
    rows = np.arange(-scene.cell.outer_radius, scene.cell.outer_radius, step * np.sqrt(3) / 2)
    x = np.concatenate([line + (k % 2) * step / 2 for k in range(rows.size)])
    y = np.repeat(rows, line.size)
    r = np.hypot(x, y)
    fits = (r > scene.cell.inner_radius + step / 2) & (r < scene.cell.outer_radius - step / 2)
    pick = rng.choice(np.flatnonzero(fits), scene.disks.count + 1, replace=False)
    pos = np.column_stack([x[pick], y[pick]])
    radius = rng.choice(np.array(scene.disks.diameters) / 2, scene.disks.count + 1)
    per = rng.integers(2, 8, scene.disks.count + 1)
    body = np.repeat(np.arange(scene.disks.count + 1), per)
    angle = rng.uniform(0, 2 * np.pi, body.size)
    normal = -np.column_stack([np.cos(angle), np.sin(angle)])  # disk = body b: load at -normal
    force = (0.5 * rng.random(body.size))[:, None] * normal
    data = {
        "position": pos,
        "radius": radius,
        "contact_body_a": np.full(body.size, -1),
        "contact_body_b": body,
        "contact_normal": normal,
        "contact_force": force,
    }
    cell = {
        "inner_radius": scene.cell.inner_radius,
        "outer_radius": scene.cell.outer_radius,
        "pins": np.zeros((0, 3)),
        "thickness": scene.disks.thickness,
    }
    return data, cell


def best(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pixels", type=int, default=1200)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    data, cell = synthetic_snapshot(np.random.default_rng(0))
    n = args.pixels
    loads = rim_loads(
        data["contact_body_a"],
        data["contact_body_b"],
        data["contact_normal"],
        data["contact_force"],
    )
    kmax = np.bincount(loads.body).max()
    print(
        f"{data['position'].shape[0] - 1} disks and the tracer, {loads.body.size} rim loads "
        f"(<= {kmax} per disk), {n} x {n} px, best of {args.repeat}"
    )
    cases = {
        "render (monochrome intensity)": lambda: render(
            data["position"],
            data["radius"],
            loads,
            thickness=cell["thickness"],
            window=cell_window(cell),
            pixels=n,
        ),
        "snapshot_image (lab picture)": lambda: snapshot_image(data, cell, pixels=n),
        "snapshot_image --colour": lambda: snapshot_image(data, cell, pixels=n, colour=True),
        "3 cm crop around the tracer": lambda: snapshot_image(
            data, cell, pixels=n, window=tracer_window(data, 0.03)
        ),
    }
    for name, fn in cases.items():
        print(f"  {name:32s} {best(fn, args.repeat):6.2f} s")


if __name__ == "__main__":
    main()
