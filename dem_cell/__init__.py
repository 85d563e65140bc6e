"""pymunk discrete-element scene of the annular slow-drag cell (Geng & Behringer, Sec. II).

Typical use::

    from dem_cell import load_scene, run_scene
    scene = load_scene("scenes/paper.toml", ["tracer.diameter_cm=1.61"])
    path = run_scene(scene, "out/run.h5", progress=True)

or step by step with :class:`Simulation` and observers.  See ``docs/dem_cell.md``.
"""

from .chains import ForceChains, force_chains, particle_stress
from .contacts import Bodies, Contacts, Loads
from .loop import Simulation, State, initial_state
from .runner import run_scene
from .scene import InstabilityError, SceneError, load_scene, scene_from_table
from .sections import MAX_PACKING_FRACTION, Scene
from .timescales import (
    inertial_number,
    quasi_static_factor,
    substrate_froude_number,
    substrate_inertial_number,
)

__all__ = [
    "MAX_PACKING_FRACTION",
    "Bodies",
    "Contacts",
    "ForceChains",
    "InstabilityError",
    "Loads",
    "Scene",
    "SceneError",
    "Simulation",
    "State",
    "force_chains",
    "inertial_number",
    "initial_state",
    "load_scene",
    "particle_stress",
    "quasi_static_factor",
    "run_scene",
    "scene_from_table",
    "substrate_froude_number",
    "substrate_inertial_number",
]
