"""Every snapshot of a run as one animation, the gauge force drawn below with a moving cursor.

A user watches a force chain build and fail while the force rises and drops.  Frames are the
force-network picture of :mod:`dem_cell.picture` or the polariscope image of
:mod:`dem_cell.polariscope`; GIFs go through Pillow (no system codec needed), MP4 through
ffmpeg when it is on ``PATH``.  The file is written under a temporary name and renamed when
complete, so a bad option or an interruption leaves nothing behind.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib import animation
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from analysis.atomic import replacing
from analysis.errors import InputError, require
from analysis.readers import open_run
from analysis.series import GF

from . import polariscope as pe
from .photoelastic import FRINGE_CONSTANT
from .picture import plot_cell, read_snapshot

#: Output suffixes and the matplotlib writer each needs.
WRITERS = {".gif": "pillow", ".mp4": "ffmpeg"}
#: Allowed frame rates [1/s].
FPS_RANGE = (0.1, 60.0)


@dataclass(frozen=True)
class Movie:
    """What :func:`write_movie` wrote.

    Parameters
    ----------
    path : Path
        The animation file.
    frames : int
        Number of frames, one per snapshot [1].
    cursor_times : (frames,) ndarray
        Time at which each frame's cursor stands on the force axis [s].
    writer : str
        matplotlib writer used (``pillow`` or ``ffmpeg``).
    """

    path: Path
    frames: int
    cursor_times: np.ndarray
    writer: str


def write_movie(
    run,
    out,
    *,
    photoelastic: bool = False,
    fps: float = 4.0,
    pixels: int = 600,
    fringe_constant: float = FRINGE_CONSTANT,
    progress: bool = False,
) -> Movie:
    """Animate every snapshot of ``run`` into ``out`` (``.gif`` or ``.mp4``).

    Parameters
    ----------
    run : path-like
        DEM run file (``.h5`` or ``.h5.part``).
    out : path-like
        Animation to write; the suffix picks the writer (:data:`WRITERS`).
    photoelastic : bool
        Frames are polariscope images instead of the force-network picture.
    fps : float
        Frames per second of the animation [1/s].
    pixels : int
        Side of a photoelastic frame's image [px].
    fringe_constant : float
        f_sigma of the photoelastic frames [N/m].
    progress : bool
        Show a progress bar on stderr.

    Returns
    -------
    Movie
        The file, its frame count and the cursor time of every frame.
    """
    out = Path(out)
    writer_name = _writer_name(out)
    require(
        FPS_RANGE[0] <= fps <= FPS_RANGE[1],
        f"--fps {fps:g} is out of range ({FPS_RANGE[0]:g}..{FPS_RANGE[1]:g})",
    )
    pe.check_options(None, pixels=pixels, fringe_constant=fringe_constant)
    count, times, force = _run_contents(run)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig, ax_cell, cursor = _layout(times, force)
    writer = animation.writers[writer_name](fps=fps)
    cursor_times = np.empty(count)
    with replacing(out) as tmp:
        with writer.saving(fig, str(tmp), dpi=100):
            for k in _progress(range(count), progress):
                data, attrs, cell = read_snapshot(run, k)
                _draw_frame(ax_cell, data, attrs, cell, photoelastic, pixels, fringe_constant)
                cursor.set_xdata([attrs["time"]] * 2)
                cursor_times[k] = cursor.get_xdata()[0]
                writer.grab_frame()
    return Movie(out, count, cursor_times, writer_name)


def _writer_name(out: Path) -> str:
    suffix = out.suffix.lower()
    require(suffix in WRITERS, f"--out {out}: unknown animation type (allowed: .gif, .mp4)")
    name = WRITERS[suffix]
    if not animation.writers.is_available(name):
        raise InputError(
            f"--out {out}: writing {suffix} needs {name} on PATH, which this "
            "machine lacks; use a .gif name (written with Pillow)"
        )
    return name


def _run_contents(run) -> tuple[int, np.ndarray, np.ndarray]:
    """Snapshot count, gauge times [s] and forces [N], after the checks of ``read_snapshot``."""
    read_snapshot(run, 0)  # one-line errors for a missing, foreign or snapshot-less file
    path = Path(run) if Path(run).exists() else Path(f"{run}.part")
    with open_run(path) as h5:
        count, times = int(h5["snapshots"].attrs["count"]), h5["series/time"][()]
        force = h5["series/force"][()]
    if times.size < 2 or not np.isfinite(times).all():
        raise InputError(
            f"{path}: its force series holds {times.size} valid samples; the movie's gauge "
            "panel needs at least 2 (is the run too short or damaged?)"
        )
    return count, times, force


def _layout(times: np.ndarray, force: np.ndarray):
    """Lay out the cell on top and the force series below; return the cursor line too."""
    fig = Figure(figsize=(6.4, 8.4), layout="constrained")
    FigureCanvasAgg(fig)
    ax_cell, ax_force = fig.subplots(2, 1, gridspec_kw={"height_ratios": [3.2, 1]})
    ax_force.plot(times, force / GF, lw=0.6, color="k")
    ax_force.set(xlabel="t [s]", ylabel="gauge force [gf]", xlim=(times[0], times[-1]))
    cursor = ax_force.axvline(times[0], color="tab:red", lw=1.2)
    return fig, ax_cell, cursor


def _draw_frame(ax, data, attrs, cell, photoelastic, pixels, fringe_constant) -> None:
    ax.clear()
    if photoelastic:
        image = pe.snapshot_image(data, cell, pixels=pixels, fringe_constant=fringe_constant)
        pe.plot_photoelastic(image, ax)
        ax.set_title(
            f"snapshot {attrs['index']}: t = {attrs['time']:.3g} s "
            f"(f_sigma = {fringe_constant:g} N/m)",
            fontsize=10,
        )
    else:
        plot_cell(data, attrs, cell, ax)


def _progress(frames, show: bool):
    from tqdm import tqdm

    return tqdm(frames, desc="frames", unit="frame", disable=not show, leave=False)
