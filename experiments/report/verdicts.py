"""The paper-vs-DEM table's vocabulary: what a verdict and a row are, and their tolerances.

:class:`Verdict` is what a row says of a claim ("agree", "disagree", "inconclusive", "not
measured"), :class:`Row` one row of the table, :data:`TOL` the tolerances of the verdicts and
:func:`value_range` the ``"lo–hi"`` text of a range; the rows themselves, claim by claim, are
built in :mod:`~experiments.report.claims`.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum

#: Tolerances of the verdicts (the paper's own wording: "~ -2", "roughly exponential", ...).
TOL = {"psd_exponent": 0.3, "tail_cv": 0.2, "dx_c_factor": 2.0}


class Verdict(StrEnum):
    """What a row of the table says of the paper's claim (equal to, and written as, its text)."""

    AGREE = "agree"
    DISAGREE = "disagree"
    INCONCLUSIVE = "inconclusive"
    NOT_MEASURED = "not measured"


@dataclass(frozen=True)
class Row:
    """One row of the paper-vs-DEM table."""

    quantity: str
    paper: str
    dem: str
    verdict: Verdict
    note: str


def value_range(values, digits: int = 3) -> str:
    """Return ``"lo–hi"`` of ``values`` to ``digits`` significant digits, one value if equal.

    Examples
    --------
    >>> value_range([4.931, 4.934]), value_range([4.9, 5.1])
    ('4.93', '4.9–5.1')
    """
    lo, hi = f"{min(values):.{digits}g}", f"{max(values):.{digits}g}"
    return lo if lo == hi else f"{lo}–{hi}"
