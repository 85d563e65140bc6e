"""The cell's fixed geometry: where the pins stand and how finely the rings are segmented.

Shared by the scene's checks (:mod:`dem_cell.scene`), the drive that builds the rings and pins
(:mod:`dem_cell.drive`), the packing preparation and the run files' stored cell.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from .sections import Scene


def pin_centres(scene: Scene) -> list[tuple[float, float]]:
    """Lab-frame centres [m] of the pins: ``pin_count`` pins ``pin_spacing`` apart."""
    out = []
    for k in range(scene.pin.count):
        phi = scene.pin.angle + (k - (scene.pin.count - 1) / 2) * scene.pin.spacing
        out.append((scene.pin.orbit_radius * math.cos(phi), scene.pin.orbit_radius * math.sin(phi)))
    return out


def ring_segments(scene: Scene) -> int:
    """Segments per ring: the chord sagitta stays below 1e-3 of a small diameter."""
    if scene.cell.ring_segments:
        return scene.cell.ring_segments
    vertex = scene.cell.outer_radius + scene.disks.diameters[0] / 2
    n = math.pi * math.sqrt(vertex / (2e-3 * scene.disks.diameters[0]))
    return max(64, int(math.ceil(n)))


def ring_sagitta(scene: Scene) -> float:
    """Largest radial deviation of the ring faces from the true circles [m] (outer ring)."""
    vertex = scene.cell.outer_radius + scene.disks.diameters[0] / 2
    return vertex * (1 - math.cos(math.pi / ring_segments(scene)))
