"""A picture of the cell at one snapshot: disks, tracer, pins and the force network.

Drawn like the paper's photoelastic image (Fig. 1c): dark background, grey disks, and every
contact force as a bright line between the centres of the two touching bodies (to the contact
point for a wall) whose width is proportional to the normal force; force-chain members (Peters
et al. criterion, :mod:`dem_cell.chains`) are outlined in colour.  A key beside the cell names
the colours and gives the line width of three forces, and an arrow in the inner ring shows
the direction the plate drags the medium (+theta, counter-clockwise).
"""

from __future__ import annotations

import json
from pathlib import Path

import h5py
import numpy as np
from matplotlib.axes import Axes
from matplotlib.collections import EllipseCollection, LineCollection
from matplotlib.patches import Circle

from analysis.atomic import replacing
from analysis.errors import InputError
from analysis.readers import open_run
from analysis.runfile import partial_path
from analysis.series import GF

#: Line width [points] of the largest contact force.
MAX_WIDTH = 3.0
#: Colours of the picture (RGBA): disks are filled and outlined so they stand out on black.
DISK_FACE, DISK_EDGE = (0.20, 0.20, 0.24, 1.0), (0.62, 0.62, 0.70, 1.0)
CHAIN_EDGE, TRACER, PIN, RING = (0.95, 0.55, 0.1, 1.0), "deepskyblue", "silver", "silver"


#: Snapshot datasets the pictures (force network, polariscope) are drawn from.
DRAWN = (
    "position",
    "radius",
    "chain",
    "contact_body_a",
    "contact_body_b",
    "contact_point",
    "contact_normal",
    "contact_force",
    "contact_normal_force",
)


def read_snapshot(path, index: int | None = None) -> tuple[dict[str, np.ndarray], dict, dict]:
    """Snapshot ``index`` (default: the last) of a run file: (datasets, attrs, cell info).

    The cell info holds the ``/cell`` attributes, ``pins`` and the disk ``thickness`` [m].
    """
    path = Path(path)
    target = path if path.exists() else partial_path(path)
    if not target.exists():
        raise InputError(f"{path}: no such run file")
    if not h5py.is_hdf5(target):
        raise InputError(f"{target}: not an HDF5 run file")
    with open_run(target) as h5:
        if "snapshots" not in h5 or "cell" not in h5:
            raise InputError(f"{target}: not a DEM run (no /snapshots or /cell group)")
        count = int(h5["snapshots"].attrs.get("count", 0))
        if count == 0:
            raise InputError(
                f"{target}: has no snapshots (output.snapshot_interval_s = 0 or "
                "the run was too short)"
            )
        k = count - 1 if index is None else index
        if not -count <= k < count:
            raise InputError(
                f"--snapshot {index} is out of range (the run has {count}: 0..{count - 1})"
            )
        name = f"{k % count:05d}"
        if name not in h5["snapshots"]:
            raise InputError(f"{target}: snapshot {name} is missing (count says {count})")
        grp = h5["snapshots"][name]
        missing = sorted(set(DRAWN) - set(grp))
        if missing:
            raise InputError(
                f"{target}: snapshot {name} has no {', '.join(missing)} (not a snapshot "
                "written by dragcell run); nothing to draw"
            )
        data = {name: grp[name][()] for name in grp}
        attrs = dict(grp.attrs) | {"index": k % count}
        cell = dict(h5["cell"].attrs) | {"pins": h5["cell/pins"][()], "thickness": _thickness(h5)}
    return data, attrs, cell


def _thickness(h5: h5py.File) -> float:
    """Disk thickness [m] from the stored scene (its schema default if the key is absent)."""
    from .sections import SCHEMA

    key = SCHEMA["disks"]["thickness_cm"]
    disks = json.loads(h5.attrs.get("parameters", "{}")).get("scene", {}).get("disks", {})
    return float(disks.get("thickness_cm", key.default)) * key.factor


def plot_cell(
    data: dict[str, np.ndarray],
    attrs: dict,
    cell: dict,
    ax: Axes | None = None,
    *,
    key: bool = False,
) -> Axes:
    """Draw one snapshot (as returned by :func:`read_snapshot`) on ``ax``; return it.

    With ``key``, a legend right of the axes names the colours and gives the line widths of
    three normal forces (``dragcell show``; panels and movie frames have no room for it).
    """
    if ax is None:
        ax = _figure().subplots()
    ax.set_facecolor("black")
    pos, radius, n = data["position"], data["radius"], data["position"].shape[0] - 1
    chain = data["chain"] >= 0
    edges = np.where(chain[:, None], CHAIN_EDGE, DISK_EDGE)
    ax.add_collection(
        EllipseCollection(
            2 * radius[:n],
            2 * radius[:n],
            0,
            units="xy",
            offsets=pos[:n],
            offset_transform=ax.transData,
            facecolors=DISK_FACE,
            edgecolors=edges[:n],
            linewidths=np.where(chain[:n], 0.9, 0.5),
        )
    )
    ax.add_patch(Circle(pos[n], radius[n], color=TRACER, zorder=3))
    for x, y, r in cell["pins"]:
        ax.add_patch(Circle((x, y), r, color=PIN, zorder=3))
    for r in (cell["inner_radius"], cell["outer_radius"]):
        ax.add_patch(Circle((0, 0), r, fill=False, color=RING, linewidth=1.5))
    lines, top = _force_lines(data)
    ax.add_collection(lines)
    _drive_arrow(ax, cell["inner_radius"])
    lim = 1.03 * cell["outer_radius"]
    ax.set(
        xlim=(-lim, lim),
        ylim=(-lim, lim),
        aspect="equal",
        xlabel="x [m]",
        ylabel="y [m]",
        title=f"snapshot {attrs['index']}: t = {attrs['time']:.3g} s, "
        f"{int(attrs['chain_count'])} force chains",
    )
    if key:
        ax.legend(
            handles=_key(top),
            loc="upper left",
            bbox_to_anchor=(1.02, 1.0),
            facecolor="black",
            edgecolor=RING,
            labelcolor="white",
            fontsize=8,
        )
    return ax


def _key(top: float) -> list:
    """Legend handles: what each colour is, and the line width of three normal forces."""
    from matplotlib.lines import Line2D

    def disk(face, edge, label, size=9):
        return Line2D([], [], ls="none", marker="o", ms=size, mfc=face, mec=edge, label=label)

    handles = [
        disk(TRACER, TRACER, "tracer (on the force gauge)", 11),
        disk(PIN, PIN, "pin"),
        disk(DISK_FACE, DISK_EDGE, "disk"),
        disk(DISK_FACE, CHAIN_EDGE, "force-chain member"),
    ]
    for share in (1.0, 0.5, 0.2):  # widths are proportional to the normal force
        handles.append(
            Line2D(
                [],
                [],
                color="white",
                lw=MAX_WIDTH * share,
                label=f"contact force {share * top / GF:.3g} gf",
            )
        )
    return handles


def _drive_arrow(ax: Axes, inner_radius: float) -> None:
    """Draw a counter-clockwise arc in the inner ring: the plate drives the medium (+theta)."""
    from matplotlib.patches import FancyArrowPatch

    r = 0.6 * inner_radius
    ends = [(r * np.cos(a), r * np.sin(a)) for a in np.radians((-70.0, 70.0))]
    ax.add_patch(
        FancyArrowPatch(
            *ends,
            connectionstyle="arc3,rad=0.55",
            arrowstyle="-|>",
            mutation_scale=14,
            color="white",
            lw=1.5,
            zorder=5,
        )
    )
    ax.text(
        -0.25 * r, 0, "drive\n(+θ)", color="white", ha="center", va="center", fontsize=8, zorder=5
    )


def _force_lines(data: dict[str, np.ndarray]) -> tuple[LineCollection, float]:
    """Return the contact forces as lines, and the normal force [N] drawn ``MAX_WIDTH`` wide."""
    a, b = data["contact_body_a"], data["contact_body_b"]
    fn = np.clip(data["contact_normal_force"], 0, None)
    pos, point = data["position"], data["contact_point"]
    start = np.where((a >= 0)[:, None], pos[np.clip(a, 0, None)], point)
    end = np.where((b >= 0)[:, None], pos[np.clip(b, 0, None)], point)
    top = fn.max() if fn.size and fn.max() > 0 else 1.0
    width = MAX_WIDTH * fn / top
    keep = width > 0.02
    return LineCollection(
        np.stack([start, end], axis=1)[keep],
        linewidths=width[keep],
        colors="white",
        capstyle="round",
        zorder=4,
    ), float(top)


def save_picture(path, out, index: int | None = None) -> Path:
    """Render snapshot ``index`` of run ``path`` to the image file ``out``; return ``out``."""
    data, attrs, cell = read_snapshot(path, index)
    fig = _figure()
    ax = fig.subplots()
    plot_cell(data, attrs, cell, ax, key=True)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    try:
        with replacing(out) as tmp:  # under the run lock of ``out``, whole or not at all
            fig.savefig(tmp, dpi=150, bbox_inches="tight", format=out.suffix[1:] or None)
    except ValueError as exc:  # unknown image format
        raise InputError(f"--out {out}: {exc}") from None
    return out


def _figure():
    """Return an 8 x 8 inch figure on its own Agg canvas (no pyplot, no global backend)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8, 8))
    FigureCanvasAgg(fig)
    return fig
