"""The scene: one frozen, validated description of a DEM run, loaded from TOML.

:func:`load_scene` is the only way in.  It reads a TOML file (``scenes/*.toml``), applies
``--set section.key=value`` overrides, checks every key once (type, finiteness, range, then the
cross-field constraints of :mod:`dem_cell.checks`) and converts to SI.  Each TOML section is a
frozen dataclass of :mod:`dem_cell.sections` whose fields are declared once (unit, default,
range, hint, meaning); :class:`Scene` nests them (``scene.tracer.diameter``, metres).
A TOML key that is not in SI names its unit (``tracer.diameter_cm``).  Missing keys take the
declared defaults (the paper's apparatus); ``docs/scene.md`` tabulates them all.  Errors are one
line: file, field, value and the allowed range or a hint.
"""

from __future__ import annotations

import math
import tomllib
import typing
import warnings
from dataclasses import dataclass, field, fields, replace
from importlib import resources
from pathlib import Path
from typing import Any

from . import checks
from .schema import Key, SceneError, check_names, convert, keys_of, read_toml, tabled
from .sections import (
    MAX_PACKING_FRACTION,
    Cell,
    Disks,
    Drive,
    Friction,
    Gauge,
    Output,
    Pin,
    Run,
    Solver,
    Tracer,
)


class InstabilityError(SceneError):
    """The integration failed (overlap, escape, blow-up); the message names a setting that works."""


@dataclass(frozen=True)
class Scene:
    """A validated DEM scene: one frozen section per TOML table, all quantities SI.

    Parameters
    ----------
    cell, disks, tracer, gauge, pin, drive, friction, solver, run, output
        The sections (:class:`Cell`, :class:`Disks`, ...), each documenting its fields.
        ``disks.count`` is derived from ``disks.packing_fraction`` unless given (and then
        sets it); with ``output.sample_displacement`` set, ``output.sample_interval`` is the
        whole number of steps nearest to it at this drive.
    source : str
        File the scene came from.
    table : dict
        The TOML table after overrides and defaults, for the run metadata.
    """

    cell: Cell = field(default_factory=Cell)
    disks: Disks = field(default_factory=Disks)
    tracer: Tracer = field(default_factory=Tracer)
    gauge: Gauge = field(default_factory=Gauge)
    pin: Pin = field(default_factory=Pin)
    drive: Drive = field(default_factory=Drive)
    friction: Friction = field(default_factory=Friction)
    solver: Solver = field(default_factory=Solver)
    run: Run = field(default_factory=Run)
    output: Output = field(default_factory=Output)
    source: str = "<scene>"
    table: dict = field(default_factory=dict, compare=False, repr=False)

    @property
    def speed(self) -> float:
        """Drive speed at the tracer radius, v = 2 pi f r_tracer [m/s]."""
        return 2 * math.pi * self.drive.frequency * self.tracer.radius

    @property
    def tracer_mass(self) -> float:
        """Dynamic mass of the tracer: its disk plus the gauge's moving mass [kg]."""
        return disk_mass(self.tracer.diameter / 2, self) + self.gauge.moving_mass

    @property
    def gauge_resonance(self) -> float:
        """Undamped gauge resonance sqrt(k/m)/(2 pi) [Hz]; spectral fits must stay below it."""
        return math.sqrt(self.gauge.stiffness / self.tracer_mass) / (2 * math.pi)

    @property
    def duration(self) -> float:
        """Simulated time of the whole run [s]."""
        if self.run.displacement > 0:
            return self.run.displacement / self.speed
        return self.run.revolutions / self.drive.frequency

    def steps(self, interval: float) -> int:
        """Return the number of time steps in ``interval`` seconds (at least one)."""
        return max(1, int(round(interval / self.solver.dt)))


#: Section name -> its dataclass, in the order of the :class:`Scene` fields.
SECTIONS: dict[str, type] = {
    f.name: typing.get_type_hints(Scene)[f.name]
    for f in fields(Scene)
    if f.name not in ("source", "table")
}
#: The TOML schema: section -> TOML key -> :class:`~dem_cell.schema.Key`.
SCHEMA: dict[str, dict[str, Key]] = {name: keys_of(cls) for name, cls in SECTIONS.items()}


def disk_mass(radius, scene: Scene):
    """Mass [kg] of a disk of radius ``radius`` [m] (a float or an array of them)."""
    return scene.disks.density * scene.disks.thickness * math.pi * radius**2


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
    _, table = read_toml(path)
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
    check_names(table, SCHEMA, source)
    sections: dict[str, Any] = {}
    full: dict[str, dict[str, Any]] = {}
    for section, keys in SCHEMA.items():
        given = table.get(section, {})
        full[section] = {}
        values = {}
        for name, spec in keys.items():
            raw = given.get(name, spec.default)
            full[section][name] = tabled(raw)
            values[spec.name] = convert(raw, spec, f"{source}: {section}.{name}")
        sections[section] = SECTIONS[section](**values)
    scene = Scene(**sections, source=source, table=full)
    checks.check_geometry(scene)
    scene = _derive_count(scene)
    scene = _derive_sampling(scene)
    checks.check_numerics(scene)
    return scene


def comparable_table(table: dict) -> dict:
    """Return the scene table without its late keys left at their defaults (``Key.late``).

    Two tables are the same scene when these agree: a run stored before a late key existed
    compares equal to one that leaves it at its default.
    """
    return {
        section: {
            name: value
            for name, value in keys.items()
            if not (
                name in SCHEMA.get(section, {})
                and SCHEMA[section][name].late
                and value == tabled(SCHEMA[section][name].default)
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
        for name, spec in keys.items():
            if (section, name) in skip:
                continue
            missing = tabled(spec.default) if spec.late else None
            was = old.get(section, {}).get(name, missing)
            now = new.get(section, {}).get(name, missing)
            if was != now:
                return section, name, was, now
    return None


def _apply_override(table: dict, item: str, path: Path) -> None:
    where = f"{path}: --set {item!r}"
    if "=" not in item or "." not in item.split("=", 1)[0]:
        raise SceneError(f"{where} is not of the form section.key=value")
    dotted, text = item.split("=", 1)
    section, name = (s.strip() for s in dotted.split(".", 1))
    try:
        value = tomllib.loads(f"v = {text.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        value = text.strip()
    check_names({section: {name: value}}, SCHEMA, f"{path}: --set")
    table.setdefault(section, {})[name] = value
    # the last sampling override decides: an interval samples in time, a displacement in drive
    if (section, name) == ("output", "sample_interval_s"):
        table["output"]["sample_displacement_mm"] = 0.0
    elif (section, name) == ("output", "sample_displacement_mm"):
        table["output"].pop("sample_interval_s", None)


#: Relative mismatch between the asked and the realised displacement per sample that warns.
SAMPLE_DISPLACEMENT_TOLERANCE = 0.01


def _derive_sampling(scene: Scene) -> Scene:
    """Sample interval from ``output.sample_displacement_mm``: a whole number of steps."""
    asked = scene.output.sample_displacement
    if not asked:
        return scene
    per_step = scene.speed * scene.solver.dt
    steps = max(1, round(asked / per_step))
    realised = steps * per_step
    if abs(realised - asked) > SAMPLE_DISPLACEMENT_TOLERANCE * asked:
        warnings.warn(
            f"{scene.source}: output.sample_displacement_mm = "
            f"{1e3 * asked:g} is {steps} step(s) of "
            f"{1e3 * per_step:.3g} mm at this drive; sampling every "
            f"{1e3 * realised:.3g} mm",
            stacklevel=4,
        )
    return replace(scene, output=replace(scene.output, sample_interval=steps * scene.solver.dt))


def _derive_count(scene: Scene) -> Scene:
    disks = scene.disks
    d_small, d_large = disks.diameters
    mean_area = (
        math.pi / 4 * (disks.fraction_small * d_small**2 + (1 - disks.fraction_small) * d_large**2)
    )
    if disks.count:
        gamma = disks.count * mean_area / scene.cell.annulus_area
        if gamma > MAX_PACKING_FRACTION:
            raise SceneError(
                f"{scene.source}: disks.count = {disks.count} gives packing "
                f"fraction {gamma:.3f} > {MAX_PACKING_FRACTION} (the largest the "
                "preparation reaches)"
            )
        return replace(scene, disks=replace(disks, packing_fraction=gamma))
    count = int(round(disks.packing_fraction * scene.cell.annulus_area / mean_area))
    if count < 1:
        raise SceneError(
            f"{scene.source}: disks.packing_fraction = {disks.packing_fraction} "
            "gives no disk in this cell"
        )
    return replace(scene, disks=replace(disks, count=count))
