"""The layout the code promises (README, CONTRIBUTING): floors, no circles, private names kept
private, long modules flagged.

Read from the source with :mod:`ast`, imports inside functions and under ``TYPE_CHECKING``
included: a lazy import is still a dependency, and a circle drawn only by type hints still
ties the modules into one.
"""

import ast
import warnings
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: Package -> its floor; a module may import only from its own floor or lower ones, and the two
#: producers on floor 2 know nothing of each other.
FLOORS = {"analysis": 1, "dem_cell": 2, "spring_model": 2, "experiments": 3, "dragcell": 4}
#: Above this a module is flagged, not failed: modules are cut by concept, not by length,
#: and a long one is a prompt to ask whether it holds two ideas.
WARN_LINES = 800


def _modules() -> dict[str, Path]:
    out = {}
    for package in FLOORS:
        for path in sorted((ROOT / package).rglob("*.py")):
            parts = path.relative_to(ROOT).with_suffix("").parts
            name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
            out[name] = path
    return out


MODULES = _modules()


def _from_base(package: str, node: ast.ImportFrom) -> str:
    """The absolute module a ``from ... import`` statement names (relative levels resolved)."""
    base = node.module or ""
    if node.level:
        up = package.split(".")[: len(package.split(".")) - node.level + 1]
        base = ".".join([*up, base] if base else up)
    return base


def _package(name: str, path: Path) -> str:
    return name if path.name == "__init__.py" else name.rpartition(".")[0]


def _imports(name: str, path: Path) -> set[str]:
    """Project modules that ``name`` imports (a package's submodule when one is named)."""
    package = _package(name, path)
    found = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = _from_base(package, node)
            # a name that is a submodule ties to it; any other name to the module it is in
            targets = [
                f"{base}.{alias.name}" if f"{base}.{alias.name}" in MODULES else base
                for alias in node.names
            ]
        else:
            continue
        for target in targets:
            while target and target not in MODULES:
                target = target.rpartition(".")[0]
            if target and target != name:
                found.add(target)
    return found


def _private(alias: str) -> bool:
    return alias.startswith("_") and not (alias.startswith("__") and alias.endswith("__"))


def _private_imports(name: str, path: Path) -> set[tuple[str, str, str]]:
    """(importer, module, name) of every underscore name ``name`` imports from another module.

    Both ``from .x import _y`` and ``from pkg.x import _y``, lazy imports included; dunder
    names (``__version__``) are public by convention. A private module imported whole
    (``from . import _validate``) is the package's own plumbing, not a private name of a
    sibling, and is left to review.
    """
    package = _package(name, path)
    found = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.ImportFrom):
            base = _from_base(package, node)
            for alias in node.names:
                if _private(alias.name) and f"{base}.{alias.name}" not in MODULES:
                    found.add((name, base, alias.name))
    return found


GRAPH = {name: _imports(name, path) for name, path in MODULES.items()}


def _floor(module: str) -> int:
    return FLOORS[module.split(".")[0]]


def test_the_floors_are_known():
    assert len(MODULES) > 50 and set(m.split(".")[0] for m in MODULES) == set(FLOORS)


@pytest.mark.parametrize("name", sorted(MODULES))
def test_no_import_runs_up_or_across(name):
    for target in GRAPH[name]:
        top, own = target.split(".")[0], name.split(".")[0]
        assert _floor(target) < _floor(name) or top == own, f"{name} imports {target}"


def test_no_import_circle():
    # Tarjan's strongly connected components: every component must be a single module; a
    # package's __init__ gathering its modules' names is not a circle unless a module of the
    # package imports the package back
    index, low, stack, on, circles = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in GRAPH[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                circles.append(sorted(component))

    for v in sorted(GRAPH):
        if v not in index:
            visit(v)
    assert circles == []


@pytest.mark.parametrize("name", sorted(MODULES))
def test_no_private_name_is_imported_across_modules(name):
    # what a sibling needs is public with a docstring, or the two modules were one concept
    found = _private_imports(name, MODULES[name])
    assert not found, f"{name} imports private names: {sorted(found)}"


def test_the_private_rule_sees_both_import_forms(tmp_path):
    # the rule itself against a known answer: relative and absolute forms found, dunders not
    path = tmp_path / "m.py"
    path.write_text(
        "from .fits import _xy, line\nfrom analysis.series import _cut, __all__\n"
        "def f():\n    from ..dem_cell.scene import _late\n"
    )
    assert _private_imports("analysis.m", path) == {
        ("analysis.m", "analysis.fits", "_xy"),
        ("analysis.m", "analysis.series", "_cut"),
        ("analysis.m", "dem_cell.scene", "_late"),
    }


def test_analysis_names_no_scene_key():
    # floor 1 knows no producer's scene: which keys make a DEM scene is dem_cell's data
    # (dem_cell.runfile.SCENE_IDENTITY), handed to the pipeline by the caller
    from dem_cell.sections import SCHEMA

    keys = {f"{section}.{name}" for section, names in SCHEMA.items() for name in names}
    found = sorted(
        (name, k)
        for name, path in MODULES.items()
        if name.split(".")[0] == "analysis"
        for k in keys
        if k in path.read_text()
    )
    assert found == []


#: The modules that open HDF5 files: the one reader of run files, and the two writers (the
#: writer of the finished layout and the DEM's, which also reads back its own pieces to resume).
H5_OPENERS = {"analysis.readers", "analysis.runfile", "dem_cell.writers"}


def test_run_files_are_read_in_one_module():
    # every other module goes through analysis.readers.open_run, so a bad, foreign or
    # half-written file is refused by the same one-line errors everywhere
    found = sorted(
        name
        for name, path in MODULES.items()
        for node in ast.walk(ast.parse(path.read_text()))
        if isinstance(node, ast.Call)
        and isinstance(node.func, ast.Attribute)
        and node.func.attr == "File"
        and isinstance(node.func.value, ast.Name)
        and node.func.value.id == "h5py"
        and name not in H5_OPENERS
    )
    assert found == []


@pytest.mark.parametrize("name", sorted(MODULES))
def test_long_modules_are_flagged(name):
    lines = len(MODULES[name].read_text().splitlines())
    if lines > WARN_LINES:
        warnings.warn(f"{name}: {lines} lines; does it hold one concept?", stacklevel=1)


#: Floors inside ``experiments`` (CONTRIBUTING): the sweeps at the bottom; the data read from
#: them (the points, families, fits and verdicts of :mod:`experiments.comparison`, the sweep
#: planner, the per-run calibration table); the pages and studies built on that data; the
#: results page, which also embeds the sweep report, on top.  Units on one floor know nothing
#: of each other.
EXPERIMENTS_FLOORS = {
    "experiments.sweeps": 1,
    "experiments.comparison": 2,
    "experiments.plan": 2,
    "experiments.calibration_table": 2,
    "experiments.report": 3,
    "experiments.studies": 3,
    "experiments.results": 4,
}


def _experiments_unit(module: str) -> str | None:
    """The unit of :data:`EXPERIMENTS_FLOORS` that ``module`` belongs to (None: the package)."""
    return next((u for u in EXPERIMENTS_FLOORS if module == u or module.startswith(u + ".")), None)


@pytest.mark.parametrize("name", sorted(m for m in MODULES if m.startswith("experiments.")))
def test_no_import_runs_up_or_across_inside_experiments(name):
    unit = _experiments_unit(name)
    assert unit is not None, f"{name}: on no floor of EXPERIMENTS_FLOORS"
    for target in GRAPH[name]:
        other = _experiments_unit(target) if target.startswith("experiments") else None
        if other is None or other == unit:
            continue
        assert EXPERIMENTS_FLOORS[other] < EXPERIMENTS_FLOORS[unit], f"{name} imports {target}"
