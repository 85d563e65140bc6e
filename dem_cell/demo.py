"""A short DEM run for ``dragcell demo``: the packaged small scene, a minute or so of wall time."""

from __future__ import annotations

from pathlib import Path

from .runner import run_scene
from .scene import load_scene

#: File name of the demo run inside ``out_dir``.
DEMO_FILE = "dem_demo.h5"
#: The demo samples every 6 steps (0.0675 mm of drive) rather than the scene's 0.09 mm (8
#: steps): its ~1.8 mm correlation length then spans ~26 samples instead of ~20, enough for
#: the default spectral band, from 4 corners up to Nyquist/4, to span its factor 4
#: (analysis.spectra.default_band); at 0.09 mm the corner came 3 % too high and warned.
SAMPLING = ("output.sample_displacement_mm=0.0675",)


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
