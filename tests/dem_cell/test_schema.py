"""One declaration per scene key: TOML names, SI defaults, the generated docs, `dragcell keys`."""

import dataclasses
import math
from pathlib import Path

import pytest

from dem_cell.scene import scene_from_table
from dem_cell.schema import UNITS, KeyKind, key, keys_of, markdown
from dem_cell.sections import SCHEMA, SECTIONS, Scene
from dragcell.cli import main

DOCS = Path(__file__).resolve().parents[2] / "docs" / "scene.md"
#: Filled from other keys by scene_from_table (disks.count from packing_fraction, the sample
#: interval from sample_displacement when that is set), so a bare section cannot know them.
DERIVED = {("disks", "count"), ("disks", "packing_fraction"), ("output", "sample_interval")}
#: Fields renamed for clarity that keep the TOML name of stored runs (``key(toml=...)``): the
#: tracer's and the pins' position on their orbit, not the size of the disk.
RENAMED = {("tracer", "orbit_radius"): "radius", ("pin", "orbit_radius"): "radius"}


class TestDeclarations:
    def test_toml_name_is_field_and_unit(self):
        for section, keys in SCHEMA.items():
            for toml, spec in keys.items():
                stem = RENAMED.get((section, spec.name), spec.name)
                suffix = toml[len(stem) + 1 :]
                assert toml == stem or (toml.startswith(stem + "_") and suffix in UNITS)
                assert spec.factor == UNITS.get(suffix, (1.0, "1"))[0], (section, toml)

    def test_a_renamed_field_keeps_its_toml_key(self):
        # the scene file, the stored table (so the fingerprints) and the errors still say
        # radius_cm; only the Python field is orbit_radius: 12 cm in the file is 0.12 m there
        scene = scene_from_table({"tracer": {"radius_cm": 12.0}, "pin": {"radius_cm": 20.0}})
        assert (scene.tracer.orbit_radius, scene.pin.orbit_radius) == pytest.approx((0.12, 0.2))
        assert scene.table["tracer"]["radius_cm"] == 12.0
        assert "orbit_radius_cm" not in SCHEMA["tracer"] and "radius_cm" in SCHEMA["pin"]

    def test_disk_radius_is_half_the_diameter(self):
        # the size, apart from the position: a 1.61 cm tracer is 0.805 cm across its centre
        scene = scene_from_table({"tracer": {"diameter_cm": 1.61}, "pin": {"diameter_cm": 2.0}})
        assert scene.tracer.disk_radius == pytest.approx(0.00805, rel=1e-15)
        assert scene.pin.disk_radius == pytest.approx(0.01, rel=1e-15)

    def test_section_defaults_are_the_paper_apparatus_in_si(self):
        # Sec. II of the paper, in SI: disks 0.744 / 0.876 cm, rings 10.5 / 25.4 cm, tracer at
        # 17.95 cm; the pin on the far side (180 deg); exact to float rounding of cm -> m
        scene = Scene()
        assert scene.disks.diameters == pytest.approx((0.00744, 0.00876), rel=1e-15)
        assert (scene.cell.inner_radius, scene.cell.outer_radius) == pytest.approx((0.105, 0.254))
        assert scene.tracer.orbit_radius == pytest.approx(0.1795, rel=1e-15)
        assert scene.pin.angle == pytest.approx(math.pi, rel=1e-15)
        assert scene.gauge.moving_mass == pytest.approx(4e-3, rel=1e-15)

    def test_bare_sections_equal_the_sections_read_from_an_empty_table(self):
        # two routes to a default: the field's SI default, and the TOML default converted on
        # read; every key not derived from others must agree exactly
        read, bare = scene_from_table({}), Scene()
        for section in SECTIONS:
            for f in dataclasses.fields(getattr(bare, section)):
                if (section, f.name) not in DERIVED:
                    assert getattr(getattr(read, section), f.name) == getattr(
                        getattr(bare, section), f.name
                    ), (section, f.name)

    def test_every_field_is_documented_with_its_unit(self):
        for section, cls in SECTIONS.items():
            for spec in keys_of(cls).values():
                assert f"{spec.name} : {spec.kind.value}" in cls.__doc__, (section, spec.name)
                assert spec.unit == "1" or f"[{spec.unit}]" in cls.__doc__

    def test_kind_follows_the_default(self):
        @dataclasses.dataclass(frozen=True)
        class Probe:
            flag: bool = key(False, doc="a flag")
            n: int = key(3, doc="a count")
            x: float = key(2.0, "mm", doc="a length")
            pair: tuple = key((1.0, 2.0), "cm", doc="two lengths")

        kinds = {k: s.kind for k, s in keys_of(Probe).items()}
        assert kinds == {
            "flag": KeyKind.BOOL,
            "n": KeyKind.INT,
            "x_mm": KeyKind.FLOAT,
            "pair_cm": KeyKind.FLOATS,
        }
        assert Probe().x == pytest.approx(2e-3) and Probe().pair == pytest.approx((0.01, 0.02))

    def test_a_declaration_needs_a_known_unit_and_a_meaning(self):
        with pytest.raises(ValueError, match="unit 'inch'"):
            key(1.0, "inch", doc="a length")
        with pytest.raises(ValueError, match="doc or a hint"):
            key(1.0)


class TestReferenceTable:
    def test_docs_page_is_the_generated_table(self):
        assert DOCS.read_text().endswith(markdown(SCHEMA)), "regenerate with `dragcell keys`"

    def test_keys_command_prints_one_section(self, capsys):
        assert main(["keys", "tracer"]) == 0
        out = capsys.readouterr().out.splitlines()
        assert [line.split("|")[1].strip() for line in out[2:]] == [
            f"`tracer.{k}`" for k in SCHEMA["tracer"]
        ]

    def test_keys_command_refuses_an_unknown_section(self, capsys):
        assert main(["keys", "trace"]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "did you mean 'tracer'?" in err
