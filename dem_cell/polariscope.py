"""A snapshot as the lab sees it through the polariscope: the whole picture, shown and saved.

:func:`snapshot_image` renders one stored snapshot with :func:`dem_cell.photoelastic.render` and
paints in what the physics leaves out (the ring walls, the pins, the tracer's outline);
:func:`cell_window` and :func:`tracer_window` frame it, :func:`plot_photoelastic` shows it,
:func:`save_photoelastic` writes it as PNG (``dragcell show --photoelastic``) and
:func:`check_options` checks the options of that command.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from analysis.atomic import replacing
from analysis.errors import InputError, require

from .photoelastic import FRINGE_CONSTANT, WHITE_LIGHT, Photoelastic, render, rim_loads

if TYPE_CHECKING:  # matplotlib loads only when something is drawn
    from matplotlib.axes import Axes

#: Allowed image sizes [px] (square images).
PIXEL_RANGE = (16, 4096)
#: Radial width [m] of the ring walls drawn around the annulus.
RING_WIDTH = 4e-3
#: Grey levels of the ring walls and the pins; RGB of the tracer's outline.
RING_GREY, PIN_GREY, TRACER_EDGE = 0.3, 0.55, (0.0, 0.75, 1.0)


def cell_window(cell: dict) -> tuple[float, float, float, float]:
    """Return a square [m] around the outer ring that holds the whole cell and its walls."""
    half = cell["outer_radius"] + 1.5 * RING_WIDTH
    return (-half, half, -half, half)


def tracer_window(data: dict, radius: float) -> tuple[float, float, float, float]:
    """Return a square of half-width ``radius`` [m] centred on the tracer (the last body)."""
    x, y = data["position"][-1]
    return (x - radius, x + radius, y - radius, y + radius)


def snapshot_image(
    data: dict,
    cell: dict,
    *,
    window=None,
    pixels: int = 1200,
    fringe_constant: float = FRINGE_CONSTANT,
    colour: bool = False,
) -> Photoelastic:
    """Render one snapshot (from :func:`~dem_cell.picture.read_snapshot`) as the lab sees it.

    Parameters
    ----------
    data, cell : dict
        Snapshot datasets and cell geometry; ``cell["thickness"]`` is the disk thickness [m].
    window : tuple of float, optional
        ``(x_min, x_max, y_min, y_max)`` [m]; default :func:`cell_window`.
    pixels : int
        Image side [px].
    fringe_constant : float
        f_sigma [N/m].
    colour : bool
        White light as three wavelengths (:data:`WHITE_LIGHT`) instead of monochrome.

    Returns
    -------
    Photoelastic
        An RGB image: disks from their stored contact forces (the tracer too, outlined in
        blue), ring walls and pins in grey, the plate black.
    """
    window = cell_window(cell) if window is None else window
    loads = rim_loads(
        data["contact_body_a"],
        data["contact_body_b"],
        data["contact_normal"],
        data["contact_force"],
    )
    pe = render(
        data["position"],
        data["radius"],
        loads,
        thickness=cell["thickness"],
        window=window,
        pixels=pixels,
        fringe_constant=fringe_constant,
        wavelengths=WHITE_LIGHT if colour else None,
    )
    rgb = pe.image if colour else np.repeat(pe.image[..., None], 3, axis=2)
    _draw_lab(rgb, pe, data, cell)
    return Photoelastic(rgb, pe.extent, pe.owner, fringe_constant)


def _draw_lab(rgb: np.ndarray, pe: Photoelastic, data: dict, cell: dict) -> None:
    """Paint the rings, pins and the tracer's outline into ``rgb`` (in place)."""
    x0, x1, y0, y1 = pe.extent
    n = rgb.shape[0]
    h = (x1 - x0) / n
    x = x0 + (np.arange(n) + 0.5) * h
    y = (y1 - (np.arange(n) + 0.5) * h)[:, None]
    r = np.hypot(x, y)
    inner, outer = cell["inner_radius"], cell["outer_radius"]
    rgb[((r > inner - RING_WIDTH) & (r < inner)) | ((r > outer) & (r < outer + RING_WIDTH))] = (
        RING_GREY
    )
    for px, py, pr in cell["pins"]:
        rgb[np.hypot(x - px, y - py) < pr] = PIN_GREY
    (tx, ty), tr = data["position"][-1], data["radius"][-1]
    dist = np.hypot(x - tx, y - ty)
    rgb[(dist < tr) & (dist > tr - max(1.5 * h, 0.02 * tr))] = TRACER_EDGE


def plot_photoelastic(pe: Photoelastic, ax: Axes) -> Axes:
    """Show a rendered image on ``ax`` in metres; return ``ax``."""
    ax.imshow(np.clip(pe.image, 0, 1), extent=pe.extent, origin="upper", interpolation="none")
    ax.set(aspect="equal", xlabel="x [m]", ylabel="y [m]")
    return ax


def save_photoelastic(
    path,
    out,
    index: int | None = None,
    *,
    pixels: int = 1200,
    fringe_constant: float = FRINGE_CONSTANT,
    around: str | None = None,
    radius_cm: float | None = None,
    colour: bool = False,
) -> Path:
    """Render snapshot ``index`` of run ``path`` to the PNG ``out`` (N x N pixels); return it.

    Bad options raise :class:`~analysis.errors.InputError` naming the option and its range, and
    nothing is written; the image goes to a temporary name first, then is renamed.
    """
    from matplotlib.image import imsave

    from .picture import read_snapshot

    out = Path(out)
    check_options(
        out, pixels=pixels, fringe_constant=fringe_constant, around=around, radius_cm=radius_cm
    )
    data, attrs, cell = read_snapshot(path, index)
    window = None if around is None else tracer_window(data, radius_cm / 100)
    pe = snapshot_image(
        data, cell, window=window, pixels=pixels, fringe_constant=fringe_constant, colour=colour
    )
    out.parent.mkdir(parents=True, exist_ok=True)
    with replacing(out) as tmp:
        imsave(
            tmp,
            np.clip(pe.image, 0, 1),
            format="png",
            metadata={
                "Description": f"dragcell photoelastic image: snapshot {attrs['index']}, "
                f"t = {attrs['time']:.6g} s, f_sigma = {fringe_constant:g} N/m, "
                f"extent [m] = {tuple(round(v, 6) for v in pe.extent)}"
            },
        )
    return out


def check_options(
    out: Path | None,
    *,
    pixels: int,
    fringe_constant: float,
    around: str | None = None,
    radius_cm: float | None = None,
) -> None:
    """One-line :class:`~analysis.errors.InputError` for a bad ``show --photoelastic`` option."""
    lo, hi = PIXEL_RANGE
    require(lo <= pixels <= hi, f"--pixels {pixels} is out of range ({lo}..{hi})")
    require(
        bool(np.isfinite(fringe_constant)) and fringe_constant > 0,
        f"--fringe-constant {fringe_constant:g} must be a positive number [N/m] "
        f"(default {FRINGE_CONSTANT:g})",
    )
    require(around in (None, "tracer"), f"--around {around!r} is unknown (allowed: tracer)")
    if around is not None:
        require(radius_cm is not None, "--around tracer needs --radius-cm R (0 < R <= 100 cm)")
        require(
            bool(np.isfinite(radius_cm)) and 0 < radius_cm <= 100,
            f"--radius-cm {radius_cm:g} is out of range (0 < R <= 100 cm)",
        )
    elif radius_cm is not None:
        raise InputError("--radius-cm needs --around tracer")
    if out is not None:
        require(
            out.suffix.lower() == ".png",
            f"--out {out}: a photoelastic image is written as PNG (use a .png name)",
        )
