"""The scene: one frozen, validated description of a DEM run, loaded from TOML.

:func:`load_scene` is the only way in.  It reads a TOML file (``scenes/*.toml``), applies
``--set section.key=value`` overrides, checks every key once (type, finiteness, range and the
cross-field constraints) and converts to SI.  A TOML key that is not in SI names its unit
(``tracer.diameter_cm``); the :class:`Scene` fields are all SI (metres, kilograms, seconds,
newtons, radians).  Missing keys take the defaults of :data:`SCHEMA` (the paper's apparatus).
Errors are one line: file, field, value and the allowed range or a hint.
"""

from __future__ import annotations

import difflib
import math
import tomllib
import warnings
from dataclasses import dataclass, field
from enum import StrEnum
from importlib import resources
from pathlib import Path
from typing import Any

from analysis.errors import InputError

from .stability import OMEGA_DT_MAX, gauge_step

#: Largest packing fraction :func:`dem_cell.build.prepare_packing` reaches for every seed tried
#: (0.805-0.81 works for some seeds only; jamming of this mixture is at ~0.84).
MAX_PACKING_FRACTION = 0.80


class SceneError(InputError):
    """A scene file or override is malformed or out of range (one-line message)."""


class InstabilityError(SceneError):
    """The integration failed (overlap, escape, blow-up); the message names a setting that works."""


class KeyKind(StrEnum):
    """Type of a scene key's TOML value."""

    FLOAT = "float"
    INT = "int"
    BOOL = "bool"
    #: A list of floats (e.g. the two disk diameters).
    FLOATS = "floats"


@dataclass(frozen=True)
class Key:
    """Schema entry of one TOML key: field name, default, SI factor, kind and range."""

    name: str
    default: Any
    factor: float = 1.0
    kind: KeyKind = KeyKind.FLOAT
    lo: float = -math.inf
    hi: float = math.inf
    lo_open: bool = False
    hint: str = ""
    #: Added after runs were stored, with a default that reproduces them: a stored table
    #: without the key means its default, and at its default it is left out of fingerprints.
    late: bool = False


_POS = dict(lo=0.0, lo_open=True)
#: The TOML schema: section -> key -> :class:`Key`.  Defaults are the paper's apparatus (Sec. II).
SCHEMA: dict[str, dict[str, Key]] = {
    "cell": {
        "inner_radius_cm": Key("inner_radius", 10.5, 1e-2, **_POS),
        "outer_radius_cm": Key("outer_radius", 25.4, 1e-2, **_POS),
        "ring_segments": Key(
            "ring_segments",
            0,
            kind=KeyKind.INT,
            lo=0,
            hi=100000,
            hint="0 = automatic (chord sagitta < 1e-4 of a small diameter)",
        ),
    },
    "disks": {
        "diameters_cm": Key("diameters", (0.744, 0.876), 1e-2, kind=KeyKind.FLOATS, **_POS),
        "fraction_small": Key("fraction_small", 0.5, lo=0.0, hi=1.0),
        "thickness_cm": Key("thickness", 0.66, 1e-2, **_POS),
        "density_kg_m3": Key("density", 1200.0, **_POS),
        "packing_fraction": Key(
            "packing_fraction", 0.754, lo=0.0, hi=MAX_PACKING_FRACTION, lo_open=True
        ),
        "count": Key(
            "count", 0, kind=KeyKind.INT, lo=0, hi=200000, hint="0 = derived from packing_fraction"
        ),
    },
    "tracer": {
        "diameter_cm": Key("tracer_diameter", 1.25, 1e-2, **_POS),
        "radius_cm": Key("tracer_radius", 17.95, 1e-2, **_POS),
        "angle_deg": Key("tracer_angle", 0.0, math.pi / 180, lo=-360, hi=360),
    },
    "gauge": {
        "stiffness_N_per_m": Key("gauge_stiffness", 1000.0, **_POS),
        "damping_ratio": Key("gauge_damping_ratio", 0.5, lo=0.0, hi=10.0),
        # 4 g: resonance 71 Hz (omega dt = 0.45 at dt = 1 ms), clear of the spectral band up to
        # the measured quasi-static rate (docs/rate.md); 40 g (24.9 Hz) before that study
        "moving_mass_g": Key("gauge_mass", 4.0, 1e-3, lo=0.0),
    },
    "pin": {
        "count": Key("pin_count", 1, kind=KeyKind.INT, lo=0, hi=16),
        "diameter_cm": Key("pin_diameter", 1.25, 1e-2, **_POS),
        "radius_cm": Key("pin_radius", 17.95, 1e-2, **_POS),
        "angle_deg": Key("pin_angle", 180.0, math.pi / 180, lo=-360, hi=360),
        "spacing_deg": Key("pin_spacing", 10.0, math.pi / 180, lo=0.0, hi=180.0),
    },
    "drive": {
        # the fastest rate with no shift detected by the rate study (paper cell, docs/rate.md)
        "frequency_hz": Key("frequency", 1e-2, **_POS, hi=10.0),
    },
    "friction": {
        "substrate": Key("mu_substrate", 0.3, lo=0.0, hi=2.0),
        "disk_disk": Key("mu_disk", 0.5, lo=0.0, hi=2.0),
        "disk_wall": Key("mu_wall", 0.5, lo=0.0, hi=2.0),
        "restitution": Key("restitution", 0.0, lo=0.0, hi=1.0),
        "gravity_m_s2": Key("gravity", 9.81, **_POS),
    },
    "solver": {
        # dt 1 ms with 20 iterations: the cheapest setting within the noise of one run on every
        # observable of the accuracy study (docs/accuracy.md)
        "dt_s": Key("dt", 1e-3, **_POS, hi=0.1),
        "iterations": Key("iterations", 20, kind=KeyKind.INT, lo=1, hi=10000),
        "slop_fraction": Key(
            "slop_fraction",
            1e-3,
            lo=0.0,
            hi=0.1,
            hint="allowed overlap before correction, in small diameters",
        ),
        "overlap_correction": Key(
            "overlap_correction",
            0.2,
            lo=0.0,
            hi=1.0,
            lo_open=True,
            hint="fraction of an overlap removed per step",
        ),
        "max_overlap_fraction": Key("max_overlap_fraction", 0.05, **_POS, hi=1.0),
        # idle disks leave the solver (dem_cell/freeze.py); off until it pays and is accurate
        # (docs/dem_cell.md, Performance)
        "freeze_idle": Key(
            "freeze_idle",
            False,
            kind=KeyKind.BOOL,
            late=True,
            hint="freeze disks at rest and unloaded far from tracer and pins",
        ),
        "freeze_radius_cm": Key(
            "freeze_radius",
            5.0,
            1e-2,
            **_POS,
            hi=1e3,
            late=True,
            hint="no disk this close to the tracer or a pin is frozen",
        ),
        "freeze_load": Key(
            "freeze_load",
            0.05,
            lo=0.0,
            hi=1.0,
            lo_open=True,
            late=True,
            hint="contact load, in units of the disk's plate friction mu_b m g, "
            "that keeps a disk in the solver or brings it back",
        ),
        "freeze_dwell_s": Key(
            "freeze_dwell",
            0.1,
            lo=0.0,
            hi=1e3,
            late=True,
            hint="time at rest and unloaded before a disk freezes",
        ),
        "freeze_check_steps": Key(
            "freeze_check_steps",
            10,
            kind=KeyKind.INT,
            lo=1,
            hi=10000,
            late=True,
            hint="steps between freeze and thaw decisions",
        ),
    },
    "run": {
        "seed": Key("seed", 1, kind=KeyKind.INT, lo=0, hi=2**63 - 1),
        "revolutions": Key("revolutions", 1.0, lo=0.0, hi=1e6),
        "displacement_cm": Key(
            "displacement",
            0.0,
            1e-2,
            lo=0.0,
            hi=1e9,
            hint="plate displacement at the tracer radius; > 0 overrides run.revolutions",
        ),
    },
    "output": {
        "sample_interval_s": Key("sample_interval", 0.02, **_POS),
        "sample_displacement_mm": Key(
            "sample_displacement",
            0.0,
            1e-3,
            lo=0.0,
            hi=1e6,
            hint="plate displacement at the tracer radius between "
            "samples; > 0 replaces sample_interval_s (a --set of "
            "either one switches to it)",
        ),
        "snapshot_interval_s": Key("snapshot_interval", 5.0, lo=0.0, hint="0 = no snapshots"),
        "checkpoint_interval_s": Key("checkpoint_interval", 20.0, **_POS),
    },
}


@dataclass(frozen=True)
class Scene:
    """A validated DEM scene, all quantities SI.

    Parameters
    ----------
    inner_radius, outer_radius : float
        Radii of the fixed inner and outer rings [m].
    ring_segments : int
        Segments per ring polygon (0 = automatic).
    diameters : tuple of float
        Small and large disk diameters [m].
    fraction_small : float
        Number fraction of small disks [1].
    thickness, density : float
        Disk thickness [m] and material density [kg/m^3] (an assumption: polymer disks).
    packing_fraction : float
        Requested total disk area over annulus area [1] (the paper's global gamma).
    count : int
        Number of medium disks, derived from ``packing_fraction`` unless given [1].
    tracer_diameter, tracer_radius, tracer_angle : float
        Tracer diameter a [m], radial position [m] and polar angle [rad] in the lab frame.
    gauge_stiffness, gauge_damping_ratio, gauge_mass : float
        Gauge spring constant k [N/m], damping ratio [1] and moving mass added to the tracer [kg].
    pin_count, pin_diameter, pin_radius, pin_angle, pin_spacing : int, float, ...
        Stirring pins on the top plate: number, diameter [m], radial position [m], polar angle of
        the first pin [rad] and angular spacing between pins [rad].
    frequency : float
        Plate rotation frequency f [Hz]; the drive speed at the tracer is 2 pi f r_tracer.
    mu_substrate, mu_disk, mu_wall, restitution, gravity : float
        Friction with the plate, between disks (and with the tracer), with rings and pins [1];
        coefficient of restitution [1]; gravity [m/s^2] (sets only the plate friction).
    dt, iterations, slop_fraction, overlap_correction, max_overlap_fraction : float, int, ...
        Time step [s]; solver iterations; allowed overlap before correction [small diameters];
        fraction of overlap removed per step [1]; overlap [small diameters] that stops the run.
    freeze_idle, freeze_radius, freeze_load, freeze_dwell, freeze_check_steps : bool, float, ...
        Idle disks leave the solver (:mod:`dem_cell.freeze`); never within ``freeze_radius`` [m]
        of the tracer or a pin; a contact load above ``freeze_load`` [1] of the disk's plate
        friction keeps it in or brings it back; it freezes after ``freeze_dwell`` [s] at rest
        and unloaded; decisions every ``freeze_check_steps`` steps.
    seed : int
        Seed of the preparation.
    revolutions, displacement : float
        Run length, as plate revolutions or as plate displacement at the tracer radius [m].
    sample_interval, snapshot_interval, checkpoint_interval : float
        Simulated time between force samples, snapshots (0 = none) and checkpoints [s].  With
        ``sample_displacement`` set, ``sample_interval`` is derived from it: the whole number of
        steps nearest to ``sample_displacement / speed``.
    sample_displacement : float
        Plate displacement at the tracer radius between force samples [m] (0 = sample in time),
        so that runs at different rates take the same samples per disk diameter.
    source : str
        File the scene came from.
    table : dict
        The TOML table after overrides and defaults, for the run metadata.
    """

    inner_radius: float
    outer_radius: float
    ring_segments: int
    diameters: tuple[float, ...]
    fraction_small: float
    thickness: float
    density: float
    packing_fraction: float
    count: int
    tracer_diameter: float
    tracer_radius: float
    tracer_angle: float
    gauge_stiffness: float
    gauge_damping_ratio: float
    gauge_mass: float
    pin_count: int
    pin_diameter: float
    pin_radius: float
    pin_angle: float
    pin_spacing: float
    frequency: float
    mu_substrate: float
    mu_disk: float
    mu_wall: float
    restitution: float
    gravity: float
    dt: float
    iterations: int
    slop_fraction: float
    overlap_correction: float
    max_overlap_fraction: float
    freeze_idle: bool
    freeze_radius: float
    freeze_load: float
    freeze_dwell: float
    freeze_check_steps: int
    seed: int
    revolutions: float
    displacement: float
    sample_interval: float
    sample_displacement: float
    snapshot_interval: float
    checkpoint_interval: float
    source: str = "<scene>"
    table: dict = field(default_factory=dict, compare=False, repr=False)

    @property
    def speed(self) -> float:
        """Drive speed at the tracer radius, v = 2 pi f r_tracer [m/s]."""
        return 2 * math.pi * self.frequency * self.tracer_radius

    @property
    def gap(self) -> float:
        """Width of the annulus [m]."""
        return self.outer_radius - self.inner_radius

    @property
    def annulus_area(self) -> float:
        """Area between the rings, pi (R2^2 - R1^2) [m^2]."""
        return math.pi * (self.outer_radius**2 - self.inner_radius**2)

    @property
    def tracer_mass(self) -> float:
        """Dynamic mass of the tracer: its disk plus the gauge's moving mass [kg]."""
        return disk_mass(self.tracer_diameter / 2, self) + self.gauge_mass

    @property
    def gauge_resonance(self) -> float:
        """Undamped gauge resonance sqrt(k/m)/(2 pi) [Hz]; spectral fits must stay below it."""
        return math.sqrt(self.gauge_stiffness / self.tracer_mass) / (2 * math.pi)

    @property
    def duration(self) -> float:
        """Simulated time of the whole run [s]."""
        if self.displacement > 0:
            return self.displacement / self.speed
        return self.revolutions / self.frequency

    def steps(self, interval: float) -> int:
        """Return the number of time steps in ``interval`` seconds (at least one)."""
        return max(1, int(round(interval / self.dt)))


def disk_mass(radius, scene: Scene):
    """Mass [kg] of a disk of radius ``radius`` [m] (a float or an array of them)."""
    return scene.density * scene.thickness * math.pi * radius**2


def default_scene_path() -> Path:
    """Return the path of the small scene shipped in the package (``default.toml``)."""
    return Path(str(resources.files("dem_cell") / "default.toml"))


def load_scene(
    path: str | Path | None = None, overrides: list[str] | tuple[str, ...] = ()
) -> Scene:
    """Read, override, validate and convert a TOML scene.

    Parameters
    ----------
    path : path-like or None
        TOML file; ``None`` takes the packaged default scene.
    overrides : list of str
        ``section.key=value`` strings (``--set``); the value is parsed as TOML, so
        ``tracer.diameter_cm=1.61`` and ``disks.diameters_cm=[0.744, 0.876]`` both work.

    Raises
    ------
    SceneError
        One line naming the file, the field, the value and the allowed range or a hint.
    """
    path = Path(path) if path is not None else default_scene_path()
    table = _read_toml(path)
    given = table.get("output", {})
    if (
        isinstance(given, dict)
        and given.get("sample_displacement_mm")
        and ("sample_interval_s" in given)
    ):
        raise SceneError(
            f"{path}: output.sample_interval_s and output.sample_displacement_mm "
            "are both set; keep one (output.sample_displacement_mm = 0 samples "
            "in time)"
        )
    for item in overrides:
        _apply_override(table, item, path)
    return scene_from_table(table, str(path))


def scene_from_table(table: dict, source: str = "<scene>") -> Scene:
    """Validate a nested dict shaped like a scene TOML file and build the :class:`Scene`."""
    _check_keys(table, source)
    values: dict[str, Any] = {}
    full: dict[str, dict[str, Any]] = {}
    for section, keys in SCHEMA.items():
        given = table.get(section, {})
        full[section] = {}
        for key, spec in keys.items():
            raw = given.get(key, spec.default)
            full[section][key] = list(raw) if isinstance(raw, tuple) else raw
            values[spec.name] = _convert(raw, spec, f"{source}: {section}.{key}")
    scene = Scene(**values, source=source, table=full)
    _check_geometry(scene)
    scene = _derive_count(scene)
    scene = _derive_sampling(scene)
    _check_numerics(scene)
    return scene


def comparable_table(table: dict) -> dict:
    """Return the scene table without its late keys left at their defaults (``Key.late``).

    Two tables are the same scene when these agree: a run stored before a late key existed
    compares equal to one that leaves it at its default.
    """
    return {
        section: {
            key: value
            for key, value in keys.items()
            if not (
                SCHEMA.get(section, {}).get(key, Key("", None)).late
                and value == _tabled(SCHEMA[section][key].default)
            )
        }
        for section, keys in table.items()
    }


def first_difference(old: dict, new: dict, skip=frozenset()) -> tuple[str, str, Any, Any] | None:
    """Return the first schema key (section, key, old value, new value) two tables differ in.

    A late key missing from a table (stored before it existed) counts as its default; any
    other missing key as None.  Keys in ``skip`` ((section, key) pairs) are not compared.
    """
    for section, keys in SCHEMA.items():
        for key, spec in keys.items():
            if (section, key) in skip:
                continue
            missing = _tabled(spec.default) if spec.late else None
            was = old.get(section, {}).get(key, missing)
            now = new.get(section, {}).get(key, missing)
            if was != now:
                return section, key, was, now
    return None


def _tabled(value: Any) -> Any:
    return list(value) if isinstance(value, tuple) else value


def _read_toml(path: Path) -> dict:
    try:
        with open(path, "rb") as fh:
            return tomllib.load(fh)
    except FileNotFoundError:
        raise SceneError(f"{path}: no such scene file") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise SceneError(f"{path}: not valid TOML ({exc})") from None
    except IsADirectoryError:
        raise SceneError(f"{path}: is a directory, not a scene file") from None


def _apply_override(table: dict, item: str, path: Path) -> None:
    where = f"{path}: --set {item!r}"
    if "=" not in item or "." not in item.split("=", 1)[0]:
        raise SceneError(f"{where} is not of the form section.key=value")
    dotted, text = item.split("=", 1)
    section, key = (s.strip() for s in dotted.split(".", 1))
    try:
        value = tomllib.loads(f"v = {text.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        value = text.strip()
    _check_keys({section: {key: value}}, f"{path}: --set")
    table.setdefault(section, {})[key] = value
    # the last sampling override decides: an interval samples in time, a displacement in drive
    if (section, key) == ("output", "sample_interval_s"):
        table["output"]["sample_displacement_mm"] = 0.0
    elif (section, key) == ("output", "sample_displacement_mm"):
        table["output"].pop("sample_interval_s", None)


def _check_keys(table: dict, source: str) -> None:
    for section, keys in table.items():
        if section not in SCHEMA:
            hint = did_you_mean(section, SCHEMA)
            raise SceneError(f"{source}: unknown section [{section}]{hint}")
        if not isinstance(keys, dict):
            raise SceneError(f"{source}: [{section}] must be a table of keys, got {keys!r}")
        for key in keys:
            if key not in SCHEMA[section]:
                raise SceneError(
                    f"{source}: unknown key '{section}.{key}'"
                    f"{did_you_mean(key, SCHEMA[section], section)}"
                )


def did_you_mean(word: str, options, section: str | None = None) -> str:
    """Return ' (did you mean ...?)' for the closest option, else ' (allowed: ...)'."""
    close = difflib.get_close_matches(word, list(options), n=1, cutoff=0.5)
    if close:
        name = f"{section}.{close[0]}" if section else close[0]
        return f" (did you mean '{name}'?)"
    return f" (allowed: {', '.join(options)})"


def _convert(raw: Any, spec: Key, where: str) -> Any:
    if spec.kind == KeyKind.FLOATS:
        if not isinstance(raw, list | tuple) or len(raw) != 2:
            raise SceneError(f"{where} = {raw!r} must be a list of two numbers [small, large]")
        vals = tuple(_number(v, spec, where) * spec.factor for v in raw)
        if vals[0] > vals[1]:
            raise SceneError(f"{where} = {list(raw)} must list the small diameter first")
        return vals
    if spec.kind == KeyKind.BOOL:
        if not isinstance(raw, bool):
            raise SceneError(f"{where} = {raw!r} must be true or false")
        return raw
    if spec.kind == KeyKind.INT:
        if isinstance(raw, bool) or not isinstance(raw, int):
            raise SceneError(f"{where} = {raw!r} must be an integer in [{spec.lo:g}, {spec.hi:g}]")
        _range(raw, spec, where)
        return raw
    return _number(raw, spec, where) * spec.factor


def _number(raw: Any, spec: Key, where: str) -> float:
    if isinstance(raw, bool) or not isinstance(raw, int | float):
        raise SceneError(f"{where} = {raw!r} must be a number{_allowed(spec)}")
    if not math.isfinite(raw):
        raise SceneError(f"{where} = {raw} must be finite{_allowed(spec)}")
    _range(raw, spec, where)
    return float(raw)


def _range(raw: float, spec: Key, where: str) -> None:
    low_bad = raw <= spec.lo if spec.lo_open else raw < spec.lo
    if low_bad or raw > spec.hi:
        raise SceneError(f"{where} = {raw!r} is out of range{_allowed(spec)}")


def _allowed(spec: Key) -> str:
    lo = "(" if spec.lo_open else "["
    text = f" {lo}{spec.lo:g}, {spec.hi:g}]"
    return f" (allowed{text}{'; ' + spec.hint if spec.hint else ''})"


def _derive_count(scene: Scene) -> Scene:
    d_small, d_large = scene.diameters
    mean_area = (
        math.pi / 4 * (scene.fraction_small * d_small**2 + (1 - scene.fraction_small) * d_large**2)
    )
    if scene.count:
        gamma = scene.count * mean_area / scene.annulus_area
        if gamma > MAX_PACKING_FRACTION:
            raise SceneError(
                f"{scene.source}: disks.count = {scene.count} gives packing "
                f"fraction {gamma:.3f} > {MAX_PACKING_FRACTION} (the largest the "
                "preparation reaches)"
            )
        from dataclasses import replace

        return replace(scene, packing_fraction=gamma)
    count = int(round(scene.packing_fraction * scene.annulus_area / mean_area))
    if count < 1:
        raise SceneError(
            f"{scene.source}: disks.packing_fraction = {scene.packing_fraction} "
            "gives no disk in this cell"
        )
    from dataclasses import replace

    return replace(scene, count=count)


#: Relative mismatch between the asked and the realised displacement per sample that warns.
SAMPLE_DISPLACEMENT_TOLERANCE = 0.01


def _derive_sampling(scene: Scene) -> Scene:
    """Sample interval from ``output.sample_displacement_mm``: a whole number of steps."""
    if not scene.sample_displacement:
        return scene
    from dataclasses import replace

    per_step = scene.speed * scene.dt
    steps = max(1, round(scene.sample_displacement / per_step))
    realised = steps * per_step
    if abs(realised - scene.sample_displacement) > (
        SAMPLE_DISPLACEMENT_TOLERANCE * scene.sample_displacement
    ):
        warnings.warn(
            f"{scene.source}: output.sample_displacement_mm = "
            f"{1e3 * scene.sample_displacement:g} is {steps} step(s) of "
            f"{1e3 * per_step:.3g} mm at this drive; sampling every "
            f"{1e3 * realised:.3g} mm",
            stacklevel=4,
        )
    return replace(scene, sample_interval=steps * scene.dt)


def _check_geometry(s: Scene) -> None:
    src = s.source
    cm = 100.0
    if s.inner_radius >= s.outer_radius:
        raise SceneError(
            f"{src}: cell.inner_radius_cm = {s.inner_radius * cm:g} must be smaller "
            f"than cell.outer_radius_cm = {s.outer_radius * cm:g}"
        )
    if s.gap < 3 * s.diameters[1]:
        raise SceneError(
            f"{src}: the annulus gap ({s.gap * cm:.3g} cm) must hold at least 3 "
            f"large disks ({3 * s.diameters[1] * cm:.3g} cm)"
        )
    if s.tracer_diameter >= s.gap:
        raise SceneError(
            f"{src}: tracer.diameter_cm = {s.tracer_diameter * cm:g} is wider than "
            f"the annulus gap ({s.gap * cm:.3g} cm)"
        )
    half = s.tracer_diameter / 2
    if not (s.inner_radius + half < s.tracer_radius < s.outer_radius - half):
        raise SceneError(
            f"{src}: tracer.radius_cm = {s.tracer_radius * cm:g} puts the tracer "
            f"outside the annulus (allowed ({(s.inner_radius + half) * cm:.4g}, "
            f"{(s.outer_radius - half) * cm:.4g}) cm for this diameter)"
        )
    if s.pin_count:
        _check_pins(s)


def check_passage(s: Scene) -> None:
    """Refuse a tracer or pins leaving no room for a small disk to pass on either side.

    Checked where a packing is prepared, not in :func:`load_scene`: a sweep of model points
    may declare any tracer size, and only the DEM needs the medium to flow past it.
    """
    _check_passage(s, "tracer", s.tracer_radius, s.tracer_diameter)
    if s.pin_count:
        _check_passage(s, "pin", s.pin_radius, s.pin_diameter)


def _check_passage(s: Scene, name: str, radius: float, diameter: float) -> None:
    cm = 100.0
    inside = radius - diameter / 2 - s.inner_radius
    outside = s.outer_radius - radius - diameter / 2
    if max(inside, outside) < s.diameters[0]:
        raise SceneError(
            f"{s.source}: {name}.diameter_cm = {diameter * cm:g} at {name}."
            f"radius_cm = {radius * cm:g} leaves free widths of {inside * cm:.3g} "
            f"and {outside * cm:.3g} cm beside it, less than a small disk "
            f"({s.diameters[0] * cm:.3g} cm): the medium cannot pass it"
        )


def _check_pins(s: Scene) -> None:
    from .geometry import pin_centres  # shared with the builder

    src, cm, half = s.source, 100.0, s.pin_diameter / 2
    if s.pin_diameter >= s.gap or not (
        s.inner_radius + half < s.pin_radius < s.outer_radius - half
    ):
        raise SceneError(
            f"{src}: pin.radius_cm = {s.pin_radius * cm:g} with pin.diameter_cm = "
            f"{s.pin_diameter * cm:g} does not fit in the annulus "
            f"({s.inner_radius * cm:g}-{s.outer_radius * cm:g} cm)"
        )
    centres = pin_centres(s)
    tracer = (
        s.tracer_radius * math.cos(s.tracer_angle),
        s.tracer_radius * math.sin(s.tracer_angle),
    )
    for k, (x, y) in enumerate(centres):
        if math.dist((x, y), tracer) < half + s.tracer_diameter / 2 + s.diameters[1]:
            raise SceneError(
                f"{src}: pin {k} (pin.angle_deg = {math.degrees(s.pin_angle):g}) "
                "is within a disk diameter of the tracer; move it to the far side"
            )
        for x2, y2 in centres[:k]:
            if math.dist((x, y), (x2, y2)) < s.pin_diameter:
                raise SceneError(
                    f"{src}: pin.spacing_deg = {math.degrees(s.pin_spacing):g} "
                    "makes the pins overlap"
                )


#: Largest step count of one run (weeks of CPU time at the speeds pymunk reaches here).
MAX_STEPS = 1e10
#: Largest sample count of one run (each column is held in memory when the run is merged).
MAX_SAMPLES = 1e8


def _check_counts(s: Scene) -> None:
    steps, samples = s.duration / s.dt, s.duration / s.sample_interval
    if steps > MAX_STEPS:
        raise SceneError(
            f"{s.source}: solver.dt_s = {s.dt:g} gives {steps:.3g} steps for this "
            f"{s.duration:.3g} s run (more than {MAX_STEPS:.0e}, weeks of CPU time); "
            "raise solver.dt_s or shorten the run"
        )
    if samples > MAX_SAMPLES:
        raise SceneError(
            f"{s.source}: output.sample_interval_s = {s.sample_interval:g} gives "
            f"{samples:.3g} samples (more than {MAX_SAMPLES:.0e}); raise it"
        )
    if round(samples) < 16:  # the runner would otherwise stretch the run to 16 samples
        raise SceneError(
            f"{s.source}: output.sample_interval_s = {s.sample_interval:g} gives "
            f"{samples:.3g} samples over the {s.duration:.3g} s run, fewer than the "
            f"16 a force series needs; use output.sample_interval_s <= "
            f"{s.duration / 16:.3g} or a longer run"
        )


def _check_numerics(s: Scene) -> None:
    src = s.source
    step = gauge_step(s.gauge_resonance, s.dt)
    if not step.stable:
        raise SceneError(
            f"{src}: solver.dt_s = {s.dt:g} is too large for the gauge (resonance "
            f"{s.gauge_resonance:.3g} Hz, omega*dt = {step.omega_dt:.2f} > "
            f"{OMEGA_DT_MAX:g}); use solver.dt_s <= {step.safe_dt:.2g} or a "
            "softer/heavier gauge"
        )
    edge = 2 * math.pi * s.frequency * s.outer_radius  # fastest plate speed, at the outer ring
    if edge * s.dt > 0.01 * s.diameters[0]:
        raise SceneError(
            f"{src}: the plate moves {edge * s.dt / s.diameters[0]:.3f} small "
            f"diameters per step at the outer ring (> 0.01); lower solver.dt_s below "
            f"{0.01 * s.diameters[0] / edge:.2g} or drive.frequency_hz"
        )
    if s.duration <= 0:
        raise SceneError(
            f"{src}: run.revolutions = 0 and run.displacement_cm = 0 give an empty "
            "run; set one of them > 0"
        )
    if s.mu_disk == 0 and s.mu_wall > 0:
        raise SceneError(
            f"{src}: friction.disk_wall = {s.mu_wall:g} needs friction.disk_disk > 0 "
            "(pymunk multiplies per-shape friction values)"
        )
    _check_counts(s)
    if s.freeze_idle:
        _check_freeze(s)
    for name in ("sample_interval", "snapshot_interval", "checkpoint_interval"):
        value = getattr(s, name)
        if value and value < s.dt:
            raise SceneError(
                f"{src}: output.{name}_s = {value:g} is shorter than solver.dt_s = {s.dt:g}"
            )
        if value and abs(value / s.dt - round(value / s.dt)) > 1e-6 * value / s.dt:
            warnings.warn(
                f"{src}: output.{name}_s = {value:g} is not a multiple of the step; "
                f"using {s.steps(value) * s.dt:g} s",
                stacklevel=3,
            )


def _check_freeze(s: Scene) -> None:
    """Pins and rings pass through a frozen disk: the tracer and pins must wake it in time."""
    reach = max(s.tracer_diameter, s.pin_diameter if s.pin_count else 0.0) / 2 + s.diameters[1]
    # the pins cross the plate at the drive speed of their radius between two decisions
    travel = 2 * math.pi * s.frequency * max(s.tracer_radius, s.pin_radius) * s.dt
    least = reach + travel * s.freeze_check_steps
    if s.freeze_radius < least:
        raise SceneError(
            f"{s.source}: solver.freeze_radius_cm = {100 * s.freeze_radius:g} "
            f"would let a pin reach a frozen disk (pins and rings pass through "
            f"frozen disks); use >= {100 * least:.3g}"
        )
