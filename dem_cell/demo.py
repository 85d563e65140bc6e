"""A short DEM run for ``dragcell demo``: the packaged small scene, a minute or so of wall time.

:func:`run_demo` runs the packaged default scene (``dem_cell/default.toml``), sampled a little
more finely than the scene (:data:`SAMPLING`), into the demo folder;
:func:`save_demo_picture` draws its last snapshot through the polariscope with the tracer and
pin labelled, a true scale bar (:data:`SCALE_BAR`) and the caption of
:func:`picture_caption`.
"""

from __future__ import annotations

from pathlib import Path

from analysis.atomic import replacing

from .runner import run_scene
from .scene import load_scene

#: File name of the demo run inside ``out_dir``.
DEMO_FILE = "dem_demo.h5"
#: The demo samples every 6 steps (0.0675 mm of drive) rather than the scene's 0.09 mm (8
#: steps): its ~1.8 mm correlation length then spans ~26 samples instead of ~20, enough for
#: the default spectral band, from 4 corners up to Nyquist/4, to span its factor 4
#: (analysis.spectra.default_band); at 0.09 mm the corner came 3 % too high and warned.
SAMPLING = ("output.sample_displacement_mm=0.0675",)
#: Length of the scale bar of the demo picture [m].
SCALE_BAR = 0.05


def run_demo(
    out_dir, *, progress: bool = False, overrides: tuple[str, ...] = (), force: bool = False
) -> Path:
    """Run the packaged default scene (``dem_cell/default.toml``) into ``out_dir``.

    It is sampled a little finer than the scene file says (:data:`SAMPLING`).

    Parameters
    ----------
    out_dir : path-like
        Directory for ``dem_demo.h5`` (created; an old demo file there is replaced only with
        ``force``).
    progress : bool
        Show a progress bar.
    overrides : tuple of str
        ``section.key=value`` overrides of the default scene (after :data:`SAMPLING`).
    force : bool
        Replace an earlier ``dem_demo.h5``.

    Returns
    -------
    Path
        The complete HDF5 run file, readable by :func:`analysis.readers.read_series`.
    """
    out = Path(out_dir) / DEMO_FILE
    out.parent.mkdir(parents=True, exist_ok=True)
    scene = load_scene(None, [*SAMPLING, *overrides])
    return run_scene(scene, out, progress=progress, force=force)


def picture_caption(attrs: dict, cell: dict) -> str:
    """Return the caption of the demo picture: what each shape is, and the scale."""
    return (
        f"The demo cell at t = {attrs['time']:.3g} s (snapshot {attrs['index']}) through a "
        "dark-field circular polariscope: bright fringes are stressed disks, so the lines of "
        "light are the force chains.  Dark grey rings: the fixed walls "
        f"(r = {100 * cell['inner_radius']:.3g} and {100 * cell['outer_radius']:.3g} cm).  "
        "Light grey disk: the stirring pin, fixed in the lab like the tracer.  Blue outline: "
        "the tracer on the force gauge, whose force the series records.  The plate under the "
        f"disks turns counter-clockwise.  Scale bar {100 * SCALE_BAR:g} cm."
    )


def save_demo_picture(path, out) -> tuple[Path, str]:
    """Draw the last snapshot of the demo run ``path`` with labels, a scale bar and a caption.

    Returns
    -------
    (Path, str)
        The PNG written to ``out`` (through a temporary name) and its caption.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from mpl_toolkits.axes_grid1.anchored_artists import AnchoredSizeBar

    from .picture import read_snapshot
    from .polariscope import plot_photoelastic, snapshot_image

    data, attrs, cell = read_snapshot(path)
    fig = Figure(figsize=(6.4, 7.4), layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    plot_photoelastic(snapshot_image(data, cell, pixels=800), ax)
    ax.set_axis_off()
    arrow = dict(color="white", fontsize=9, arrowprops=dict(arrowstyle="->", color="white"))
    (px, py, pr) = cell["pins"][0]
    ax.annotate("pin", (px, py + pr), (px, py + 4 * pr), ha="center", **arrow)
    (tx, ty), tr = data["position"][-1], data["radius"][-1]
    ax.annotate("tracer (gauge)", (tx, ty - tr), (tx, ty - 4 * tr), ha="center", **arrow)
    bar = AnchoredSizeBar(
        ax.transData, SCALE_BAR, f"{100 * SCALE_BAR:g} cm", "lower right", color="white",
        frameon=False, size_vertical=SCALE_BAR / 40, pad=0.4,
    )  # fmt: skip
    ax.add_artist(bar)
    caption = picture_caption(attrs, cell)
    fig.text(0.02, 0.01, _wrap(caption, 95), fontsize=8, va="bottom", ha="left")
    fig.get_layout_engine().set(rect=(0, 0.14, 1, 0.86))  # room for the caption below
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    with replacing(out) as tmp:
        fig.savefig(tmp, dpi=130)
    return out, caption


def _wrap(text: str, width: int) -> str:
    import textwrap

    return "\n".join(textwrap.wrap(text, width))
