"""pymunk discrete-element scene of the annular slow-drag cell (Geng & Behringer, Sec. II).

Typical use::

    from dem_cell import load_scene, run_scene
    scene = load_scene("scenes/paper.toml", ["tracer.diameter_cm=1.61"])
    path = run_scene(scene, "out/run.h5", progress=True)

or step by step with :class:`Simulation` and observers.  See ``docs/dem_cell.md``.
"""

import lazy_loader

# The names load on first use: importing one submodule does not import them all, so the
# command line and the processes it spawns start without the whole scientific stack.
__getattr__, __dir__, __all__ = lazy_loader.attach(
    __name__,
    submod_attrs={
        "chains": ["ForceChains", "force_chains", "particle_stress"],
        "contacts": ["Bodies", "Contacts", "Loads"],
        "loop": ["Simulation", "State", "initial_state"],
        "runner": ["run_scene"],
        "scene": ["InstabilityError", "SceneError", "load_scene", "scene_from_table"],
        "sections": ["MAX_PACKING_FRACTION", "Scene"],
        "timescales": [
            "inertial_number",
            "quasi_static_factor",
            "substrate_froude_number",
            "substrate_inertial_number",
        ],
    },
)
