"""Run a scene to an HDF5 file: fresh or resumed, with checkpoints and a progress bar.

Checkpoints fall every ``checkpoint_interval`` (rounded up to whole samples) from step 0.  At
each one the buffered samples and the state are committed (:mod:`dem_cell.writers`: a kill at
any moment leaves the last checkpoint intact), and the simulation is
rebuilt from that state -- exactly what ``--resume`` does after an interruption, so a resumed run
reproduces an uninterrupted one bit for bit (same library versions and BLAS kernel).
"""

from __future__ import annotations

import math
import time
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from analysis.series import GF

from .loop import Simulation, initial_state
from .observers import Sampler, Snapshotter
from .scene import SceneError
from .sections import Scene
from .timescales import (
    inertial_number,
    quasi_static_factor,
    quasi_static_warning,
    substrate_froude_number,
    substrate_inertial_number,
)
from .writers import DemWriter


def run_scene(
    scene: Scene,
    out,
    *,
    resume: bool = False,
    progress: bool = False,
    stop_after: int | None = None,
    force: bool = False,
) -> Path:
    """Run ``scene`` and write ``out`` (HDF5); return the path written.

    Parameters
    ----------
    scene : Scene
        The validated scene (its ``seed`` seeds the preparation).
    out : path-like
        Final run file; data go to ``out.part`` until the run completes.
    resume : bool
        Continue an interrupted run from its last committed checkpoint (the scene must match
        but for its length); a run already complete under ``out`` is returned as it is.
    progress : bool
        Show a tqdm bar (revolutions, displacement, force, ETA).
    stop_after : int, optional
        Stop (as if interrupted) after this many checkpoints; for tests of ``--resume``.
    force : bool
        Start over although an unfinished run is there, and replace an existing ``out``.

    Returns
    -------
    Path
        ``out`` when the run completed, ``out.part`` when it was stopped.

    Raises
    ------
    SceneError
        Bad resume request, or an unprepareable packing (then no file is left behind).
    InstabilityError
        The integration failed; data up to the last checkpoint stay in ``out.part``.
    """
    out = Path(out)
    text = quasi_static_warning(scene)  # a-priori: said before the run, not after it
    if text:
        warnings.warn(text, stacklevel=2)
    writer = DemWriter(out, scene, resume=resume, force=force)
    if writer.finished:
        return out
    try:
        state, wall0 = _start(writer, scene)
    except BaseException:
        if writer.resumable:
            writer.close(complete=False)
        else:
            writer.abort()
        raise
    return _loop(writer, scene, state, wall0, 0, progress, stop_after)


def _start(writer: DemWriter, scene: Scene):
    if writer.resumable:
        state, counters = writer.checkpoint()
        if state.step > total_steps(scene):  # it would end longer than asked
            done = 100 * state.step * scene.solver.dt * scene.speed
            raise SceneError(
                f"{writer.head}: --resume asks for "
                f"{100 * scene.duration * scene.speed:.3g} "
                f"cm of drive but the run has done {done:.3g} cm; resume with "
                f"run.displacement_cm >= {done:.3g}"
            )
        return state, counters.wall_time
    state = initial_state(scene)
    writer.write_cell(state)
    writer.write_checkpoint(state, 0.0)
    return state, 0.0


def _loop(writer, scene, state, wall0, n_ck, progress, stop_after) -> Path:
    sample = scene.steps(scene.output.sample_interval)
    every = sample * max(1, math.ceil(scene.steps(scene.output.checkpoint_interval) / sample))
    total = total_steps(scene)
    bar = _bar(scene, total, state.step) if progress else None
    started, steps0 = time.perf_counter(), state.step
    observers: list[Any] = [Sampler(sample, writer, bar and _updater(bar, scene))]
    if scene.output.snapshot_interval > 0:
        observers.append(Snapshotter(scene.steps(scene.output.snapshot_interval), writer))
    sim = Simulation(scene, state)
    try:
        while sim.step < total:
            sim.run(min(every - sim.step % every, total - sim.step), observers)
            state = sim.state()
            writer.write_checkpoint(state, wall0 + time.perf_counter() - started)
            n_ck += 1
            if stop_after is not None and n_ck >= stop_after and sim.step < total:
                return writer.close(complete=False)
            sim = Simulation(scene, state)  # exactly what --resume continues from
    except BaseException:
        writer.close(complete=False)
        raise
    finally:
        if bar is not None:
            bar.close()
    wall = wall0 + time.perf_counter() - started
    meta = metadata(
        writer,
        scene,
        sim.step,
        wall,
        (sim.step - steps0) / max(time.perf_counter() - started, 1e-9),
    )
    return writer.close(complete=True, metadata=meta)


def total_steps(scene: Scene) -> int:
    """Return the steps of the whole run: its duration rounded to whole samples (16 or more)."""
    sample = scene.steps(scene.output.sample_interval)
    return sample * max(16, int(round(scene.duration / scene.solver.dt / sample)))


def metadata(
    writer: DemWriter, scene: Scene, steps: int, wall: float, rate: float
) -> dict[str, Any]:
    """Run diagnostics; warns when the gauge was too soft for the mean drag."""
    force = writer.samples("force")
    mean = float(force.mean()) if force.size else math.nan
    deflection = abs(mean) / scene.gauge.stiffness / scene.disks.diameters[0]
    meta = {
        "wall_time_s": wall,
        "steps": steps,
        "steps_per_second": rate,
        "simulated_time_s": steps * scene.solver.dt,
        "count": scene.disks.count,
        "packing_fraction": scene.disks.packing_fraction,
        "mean_force_N": mean,
        "std_force_N": float(force.std()) if force.size else math.nan,
        "inertial_number": inertial_number(scene, mean),
        "substrate_inertial_number": substrate_inertial_number(scene),
        "substrate_froude_number": substrate_froude_number(scene),
        "quasi_static_factor": quasi_static_factor(scene),
        "max_overlap_m": float(np.max(writer.samples("max_overlap"), initial=0.0)),
        "gauge_deflection_per_small_diameter": deflection,
        "gauge_resonance_hz": scene.gauge_resonance,
    }
    if deflection > 0.02:
        warnings.warn(
            f"{scene.source}: mean gauge deflection is {100 * deflection:.2g}% of a "
            "small diameter (> 2%); raise gauge.stiffness_N_per_m",
            stacklevel=3,
        )
    return meta


def _bar(scene: Scene, total: int, done: int):
    from tqdm import tqdm

    revs = total * scene.solver.dt * scene.drive.frequency
    return tqdm(
        total=revs,
        initial=done * scene.solver.dt * scene.drive.frequency,
        unit="rev",
        bar_format="{l_bar}{bar}| {n:.3f}/{total:.3f} rev [{elapsed}<{remaining}{postfix}]",
        dynamic_ncols=True,
    )


def _updater(bar, scene: Scene):
    state = {"last": bar.n}

    def update(sim: Simulation, force: float) -> None:
        rev = sim.step * scene.solver.dt * scene.drive.frequency
        if rev - state["last"] > 1e-3 * bar.total or sim.step % 50 == 0:
            bar.update(rev - state["last"])
            state["last"] = rev
            bar.set_postfix_str(
                f"x = {100 * scene.speed * sim.time:.1f} cm, F = {force / GF:.1f} gf",
                refresh=False,
            )

    return update
