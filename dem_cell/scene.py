"""Loading a scene: one frozen, validated description of a DEM run, read from TOML.

:func:`load_scene` is the only way in to a :class:`~dem_cell.sections.Scene`.  It reads a TOML
file (``scenes/*.toml``), applies ``--set section.key=value`` overrides, checks every key once
(type, finiteness, range, then the cross-field constraints of :mod:`dem_cell.checks`) and
converts to SI.  Each TOML section is a frozen dataclass of :mod:`dem_cell.sections` whose
fields are declared once (unit, default, range, hint, meaning); the scene nests them
(``scene.tracer.diameter``, metres).  A TOML key that is not in SI names its unit
(``tracer.diameter_cm``).  Missing keys take the declared defaults (the paper's apparatus);
``docs/scene.md`` tabulates them all.  Errors are one line: file, field, value and the allowed
range or a hint.
"""

from __future__ import annotations

import math
import tomllib
import warnings
from dataclasses import replace
from importlib import resources
from pathlib import Path
from typing import Any

from . import checks
from .schema import SceneError, check_names, convert, read_toml, tabled
from .sections import MAX_PACKING_FRACTION, SCHEMA, SECTIONS, Scene
from .shipped import is_scene_name, scene_path


class InstabilityError(SceneError):
    """The integration failed (overlap, escape, blow-up); the message names a setting that works."""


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
        TOML file, or the name of a shipped scene (``"paper"``, ``"demo"``, ``"tiny"``: the
        files of ``scenes/``, :func:`dem_cell.shipped.shipped_scenes`); ``None`` takes the
        packaged default scene.
    overrides : list of str
        ``section.key=value`` strings (``--set``); the value is parsed as TOML, so
        ``tracer.diameter_cm=1.61`` and ``disks.diameters_cm=[0.744, 0.876]`` both work.

    Raises
    ------
    SceneError
        One line naming the file, the field, the value and the allowed range or a hint.
    """
    if path is None:
        path = default_scene_path()
    elif is_scene_name(path):
        path = scene_path(str(path))
    path = Path(path)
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
    if not isinstance(table.setdefault(section, {}), dict):
        raise SceneError(
            f"{path}: {section} = {table[section]!r} is not a section (write [{section}] "
            f"with its keys, e.g. {dotted.strip()} = ...)"
        )
    table[section][name] = value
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
