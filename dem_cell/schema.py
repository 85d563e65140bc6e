"""Declared TOML keys: one declaration per key gives the field, its unit, default, range and hint.

A section of a scene is a frozen dataclass whose fields are declared with :func:`key`:
``diameter: float = key(1.25, "cm", doc="tracer diameter a", lo=0.0, lo_open=True)``.  The
TOML name is the field name with its unit appended (``diameter_cm``), the field holds SI
(metres), and from the same declaration :func:`keys_of` builds the :class:`Key` that
:func:`convert` checks a TOML value against, :func:`check_names` suggests a spelling from,
:func:`documented` writes the section's numpydoc from and :func:`markdown` tabulates for
``docs/scene.md``.  Nothing here knows about the drag cell: the sections live in
:mod:`dem_cell.scene`.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import tomllib
from dataclasses import dataclass
from enum import StrEnum
from pathlib import Path
from typing import Any

from analysis.errors import InputError


class KeyKind(StrEnum):
    """Type of a key's TOML value."""

    FLOAT = "float"
    INT = "int"
    BOOL = "bool"
    #: A list of floats (e.g. the two disk diameters).
    FLOATS = "floats"


#: Unit suffix of a TOML name -> (factor to SI, SI unit).  A key without a suffix is in SI or
#: dimensionless.
UNITS: dict[str, tuple[float, str]] = {
    "cm": (1e-2, "m"),
    "mm": (1e-3, "m"),
    "deg": (math.pi / 180, "rad"),
    "g": (1e-3, "kg"),
    "s": (1.0, "s"),
    "hz": (1.0, "Hz"),
    "N_per_m": (1.0, "N/m"),
    "kg_m3": (1.0, "kg/m^3"),
    "m_s2": (1.0, "m/s^2"),
}

#: Range of a quantity that must be positive: ``key(1.0, "cm", **POSITIVE)``.
POSITIVE = dict(lo=0.0, lo_open=True)

_META = "dragcell.key"


class SceneError(InputError):
    """A scene or sweep file, or an override, is malformed or out of range (one-line message)."""


@dataclass(frozen=True)
class Key:
    """One declared key: its field, TOML name, default (TOML units), SI factor, kind and range."""

    name: str
    toml: str
    default: Any
    factor: float = 1.0
    unit: str = "1"
    kind: KeyKind = KeyKind.FLOAT
    lo: float = -math.inf
    hi: float = math.inf
    lo_open: bool = False
    hint: str = ""
    doc: str = ""
    #: Added after runs were stored, with a default that reproduces them: a stored table
    #: without the key means its default, and at its default it is left out of fingerprints.
    late: bool = False


def key(
    default: Any,
    unit: str = "",
    *,
    doc: str = "",
    lo: float = -math.inf,
    hi: float = math.inf,
    lo_open: bool = False,
    hint: str = "",
    late: bool = False,
    toml: str = "",
) -> Any:
    """Declare a section field: its TOML default, unit suffix (a key of :data:`UNITS`) and range.

    The kind follows the default (bool, int, float or a tuple of floats); the field's own
    default is the SI value, so a section built with no arguments is the declared default.
    ``hint`` is added to the range in error messages; ``doc`` (the hint if not given) is the
    key's meaning in the reference table.  ``toml`` is the TOML name before its unit suffix
    when it is not the field's name: a field renamed for clarity keeps the key that scene
    files, stored runs and fingerprints use.
    """
    doc = doc or hint
    if not doc:
        raise ValueError("a key needs a doc or a hint")
    if unit and unit not in UNITS:
        raise ValueError(f"unit {unit!r} is not one of {', '.join(UNITS)}")
    factor, si = UNITS.get(unit, (1.0, "1"))
    kind = _kind(default)
    if kind == KeyKind.FLOAT:
        si_default = default * factor
    elif kind == KeyKind.FLOATS:
        si_default = tuple(v * factor for v in default)
    else:
        si_default = default
    spec = dict(
        default=default,
        factor=factor,
        unit=si,
        suffix=unit,
        kind=kind,
        lo=lo,
        hi=hi,
        lo_open=lo_open,
        hint=hint,
        doc=doc,
        late=late,
        stem=toml,
    )
    return dataclasses.field(default=si_default, metadata={_META: spec})


def keys_of(section: type) -> dict[str, Key]:
    """Return the :class:`Key` of every declared field of ``section``, by TOML name."""
    out = {}
    for f in dataclasses.fields(section):
        if _META not in f.metadata:
            continue
        spec = dict(f.metadata[_META])
        suffix, stem = spec.pop("suffix"), spec.pop("stem") or f.name
        toml = f"{stem}_{suffix}" if suffix else stem
        out[toml] = Key(f.name, toml, **spec)
    return out


def documented(section: type) -> type:
    """Append a numpydoc ``Attributes`` block, written from the declarations, to the docstring."""
    lines = ["", "Attributes", "----------"]
    for spec in keys_of(section).values():
        lines.append(f"{spec.name} : {spec.kind.value}")
        unit = "" if spec.unit == "1" else f" [{spec.unit}]"
        lines.append(f"    {spec.doc[0].upper()}{spec.doc[1:]}{unit}; TOML ``{spec.toml}``.")
    section.__doc__ = (section.__doc__ or "").rstrip() + "\n" + "\n".join(f"    {x}" for x in lines)
    return section


#: Largest scene or sweep file read [bytes]; the shipped ones are a few kB.
MAX_TOML_BYTES = 1_000_000


def read_toml(path: Path, what: str = "scene") -> tuple[str, dict]:
    """Return the text and the table of a TOML file, or raise a one-line :class:`SceneError`.

    Only a regular file of at most :data:`MAX_TOML_BYTES` is read (not ``/dev/zero``, a pipe,
    or a data file given by mistake).
    """
    try:
        size = path.stat().st_size
        if path.is_file() and size > MAX_TOML_BYTES:
            raise SceneError(
                f"{path}: {size / 1e6:.3g} MB is no {what} file (at most "
                f"{MAX_TOML_BYTES // 1000} kB of TOML)"
            )
        if path.exists() and not path.is_file() and not path.is_dir():
            raise SceneError(f"{path}: not a regular file (a device or a pipe?), not a {what} file")
        text = path.read_text(encoding="utf-8")  # TOML is UTF-8 whatever the locale
        return text, tomllib.loads(text)
    except FileNotFoundError:
        raise SceneError(f"{path}: no such {what} file") from None
    except IsADirectoryError:
        raise SceneError(f"{path}: is a directory, not a {what} file") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise SceneError(f"{path}: not valid TOML ({exc})") from None


def did_you_mean(word: str, options, section: str | None = None) -> str:
    """Return ' (did you mean ...?)' for the closest option, else ' (allowed: ...)'."""
    close = difflib.get_close_matches(word, list(options), n=1, cutoff=0.5)
    if close:
        name = f"{section}.{close[0]}" if section else close[0]
        return f" (did you mean '{name}'?)"
    return f" (allowed: {', '.join(options)})"


def check_names(table: dict, schema: dict[str, dict[str, Key]], source: str) -> None:
    """Refuse an unknown section or key of ``table``, suggesting the closest declared name."""
    for section, keys in table.items():
        if section not in schema:
            raise SceneError(
                f"{source}: unknown section [{section}]{did_you_mean(section, schema)}"
            )
        if not isinstance(keys, dict):
            raise SceneError(f"{source}: [{section}] must be a table of keys, got {keys!r}")
        for name in keys:
            if name not in schema[section]:
                raise SceneError(
                    f"{source}: unknown key '{section}.{name}'"
                    f"{did_you_mean(name, schema[section], section)}"
                )


def convert(raw: Any, spec: Key, where: str) -> Any:
    """Check a TOML value against its key and return it in SI; ``where`` starts the error."""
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


def tabled(value: Any) -> Any:
    """Return a default as TOML holds it (a tuple becomes a list)."""
    return list(value) if isinstance(value, tuple) else value


def markdown(schema: dict[str, dict[str, Key]]) -> str:
    """Return the reference table of every key (``docs/scene.md``), from the declarations."""
    rows = [
        "| key | default | SI field [unit] | allowed | meaning |",
        "|---|---|---|---|---|",
    ]
    for section, keys in schema.items():
        for spec in keys.values():
            default = tabled(spec.default)
            default = str(default).lower() if isinstance(default, bool) else f"{default}"
            allowed = "true, false" if spec.kind == KeyKind.BOOL else _bounds(spec)
            meaning = spec.doc + (f"; {spec.hint}" if spec.hint not in ("", spec.doc) else "")
            rows.append(
                f"| `{section}.{spec.toml}` | {default} | `{section}.{spec.name}` [{spec.unit}] "
                f"| {allowed} | {meaning} |"
            )
    return "\n".join(rows) + "\n"


def _kind(default: Any) -> KeyKind:
    if isinstance(default, bool):  # before int: a bool is an int
        return KeyKind.BOOL
    if isinstance(default, int):
        return KeyKind.INT
    return KeyKind.FLOATS if isinstance(default, tuple) else KeyKind.FLOAT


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


def _bounds(spec: Key) -> str:
    hi = f"{spec.hi:g}]" if math.isfinite(spec.hi) else "inf)"
    return f"{'(' if spec.lo_open else '['}{spec.lo:g}, {hi}"


def _allowed(spec: Key) -> str:
    return f" (allowed {_bounds(spec)}{'; ' + spec.hint if spec.hint else ''})"
