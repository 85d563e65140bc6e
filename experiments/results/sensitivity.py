"""Which numerical setting and which ingredient could move a verdict beyond noise.

The paper-cell accuracy study and ingredient table (``dragcell accuracy scenes/paper.toml
--design paper`` / ``--design ingredients``, docs/accuracy.md, docs/ingredients.md) judge each
setting's paired bias on the page's observables against one run's noise (``{obs}_ok`` in their
CSV tables).  :func:`annotate` adds to each verdict row of the page the settings and
ingredients whose bias on the observables that row rests on is not shown within that noise
(the studies' flag: a bias beyond it, or one too uncertain to place below it), or says that
none of those tested is flagged.  The tables are read from ``RUNS/studies/NAME.csv`` (NAME the
study: ``accuracy``, ``ingredients``) by :func:`read_studies`; without them a row is left as
it is.  :data:`OBSERVABLES` maps a row to its observables by the start of its quantity.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass, replace
from pathlib import Path

from analysis.errors import InputError
from experiments.comparison.verdicts import Row
from experiments.studies.paper_cell import TITLES

#: Where the page's runs directory keeps the studies' tables.
STUDIES_DIR = "studies"
#: Where each study is read: what it measured, and why a flag may not be a bias.
DOCS = {"accuracy": "docs/accuracy.md", "ingredients": "docs/ingredients.md"}
#: A row's quantity (its start) -> the study observables its number rests on.
OBSERVABLES: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("critical packing fraction", ("mean",)),
    ("exponent β", ("mean",)),
    ("form of <F>", ("mean",)),
    ("<F> close to zero", ("mean",)),
    ("growth of <F> with rate", ("mean",)),
    ("exponent p of <F>", ("mean",)),
    ("exponent of <F²>", ("mean", "std")),
    ("product form", ("mean",)),
    ("width std(F)/<F>", ("mean", "std")),
    ("Gaussianity of P(F/<F>)", ("tail_cv", "ks")),
    ("tail of P(F/<F>)", ("tail_cv", "ks")),
    ("k_eff", ("ln_k_eff",)),
    ("spectral exponent", ("psd_exponent",)),
    ("avalanche size", ("release_size", "release_size_cv")),
    ("avalanche duration", ("release_length",)),
    ("correlation length", ("ln_dx_c",)),
    (
        "calibrated failure model",
        ("mean", "std", "tail_cv", "ks", "release_size", "release_length", "ln_dx_c"),
    ),
)


@dataclass(frozen=True)
class Study:
    """One study table: each setting's label and the observables it moves beyond noise.

    Attributes
    ----------
    name : str
        ``accuracy`` or ``ingredients`` (the file's stem).
    moved : dict of str -> frozenset of str
        Setting label -> observables whose ``{obs}_ok`` is false.
    observables : frozenset of str
        The observables the table judges.
    """

    name: str
    moved: dict[str, frozenset[str]]
    observables: frozenset[str]


def read_study(path: Path) -> Study:
    """Read one study CSV (``label`` and ``{obs}_ok`` columns); refuse anything else."""
    try:
        with open(path, newline="") as fh:
            rows = list(csv.DictReader(fh))
    except OSError as exc:
        raise InputError(f"{path}: cannot read the study table ({exc})") from None
    if not rows or "label" not in rows[0]:
        raise InputError(f"{path}: not a study table (no 'label' column)")
    obs = frozenset(k[: -len("_ok")] for k in rows[0] if k.endswith("_ok") and k != "within_noise")
    if not obs:
        raise InputError(f"{path}: not a study table (no '<observable>_ok' column)")
    moved = {r["label"]: frozenset(k for k in obs if r[f"{k}_ok"] != "True") for r in rows}
    return Study(Path(path).stem, moved, obs)


def read_studies(runs: Path) -> list[Study]:
    """Read the study tables under ``runs/studies/`` (none if the directory is absent)."""
    return [read_study(p) for p in sorted((Path(runs) / STUDIES_DIR).glob("*.csv"))]


def observables_of(quantity: str) -> tuple[str, ...]:
    """Return the study observables a row's quantity rests on (empty when it maps to none)."""
    return next((obs for start, obs in OBSERVABLES if quantity.startswith(start)), ())


def sensitivity_text(quantity: str, studies: list[Study]) -> str:
    """Say in one sentence which settings and ingredients move a row's observables.

    Examples
    --------
    >>> s = Study("ingredients", {"default": frozenset(), "no_pin": frozenset({"mean"})},
    ...           frozenset({"mean", "std"}))
    >>> print(sensitivity_text("exponent p of <F> ~ a^p", [s]))
    Not shown within one run's noise on <F> [mN]: ingredients (docs/ingredients.md): no_pin.
    >>> sensitivity_text("spectral exponent (log-log slope)", [s])
    ''
    """
    wanted = observables_of(quantity)
    parts, tested = [], False
    for study in studies:
        judged = [k for k in wanted if k in study.observables]
        if not judged:
            continue
        tested = True
        labels = [lab for lab, moved in study.moved.items() if moved & set(judged)]
        if labels:
            where = f" ({DOCS[study.name]})" if study.name in DOCS else ""
            parts.append(f"{study.name}{where}: {', '.join(labels)}")
    if not tested:
        return ""
    names = ", ".join(TITLES.get(k, k) for k in wanted)
    if not parts:
        return (
            f"No tested setting or ingredient is flagged on {names} (each within one run's "
            "noise, or a bias too small to resolve)."
        )
    return f"Not shown within one run's noise on {names}: " + "; ".join(parts) + "."


def annotate(rows: list[Row], studies: list[Study]) -> list[Row]:
    """Return ``rows`` with the sentence of :func:`sensitivity_text` appended to each note."""
    out = []
    for r in rows:
        text = sensitivity_text(r.quantity, studies)
        out.append(replace(r, note=f"{r.note}  {text}".strip()) if text else r)
    return out
