"""The paper-vs-DEM table's vocabulary: what a verdict and a row are, and their tolerances.

:class:`Verdict` is what a row says of a claim ("agree", "disagree", "inconclusive", "not
measured"), :class:`Row` one row of the table, :data:`TOL` the tolerances of the verdicts,
:data:`TOL_ORIGIN` where each comes from, and :func:`value_range` the ``"lo–hi"`` text of a
range; the rows themselves, claim by claim, are built in :mod:`~experiments.comparison.claims`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import StrEnum

#: Tolerances of the verdicts.  The paper states no uncertainty for "~ -2", "exponential" or
#: "about one diameter", so each is a convention, and :data:`TOL_ORIGIN` says which.
TOL = {"psd_exponent": 0.3, "tail_cv": 0.12, "dx_c_factor": 2.0}
#: Where each tolerance of :data:`TOL` comes from, as the page states it.
TOL_ORIGIN = {
    "psd_exponent": "a convention: the paper writes ≈ −2 with no uncertainty",
    "tail_cv": "a convention: half the distance from the exponential's excess CV (1) to the "
    "Gaussian's (0.76), so the nearer of the two laws decides",
    "dx_c_factor": "a convention: the paper writes 'about one diameter' with no uncertainty",
}
#: Events shorter than this many sampling intervals are not resolved: a duration of 2-3
#: samples is mostly the lattice of whole samples, and a rate peak is bounded by size / dt.
MIN_EVENT_SAMPLES = 5


class Verdict(StrEnum):
    """What a row of the table says of the paper's claim (equal to, and written as, its text)."""

    AGREE = "agree"
    DISAGREE = "disagree"
    INCONCLUSIVE = "inconclusive"
    NOT_MEASURED = "not measured"


@dataclass(frozen=True)
class Row:
    """One row of the paper-vs-DEM table.

    ``p_value`` is the p-value of the null hypothesis that the row's decisive verdict rejects
    (``null`` names it), for the family-wise rule of the page; NaN when the row is not a test
    (a model ranking, a composite criterion, or nothing measured).
    """

    quantity: str
    paper: str
    dem: str
    verdict: Verdict
    note: str
    p_value: float = field(default=math.nan)
    null: str = ""


def value_range(values, digits: int = 3) -> str:
    """Return ``"lo–hi"`` of ``values`` to ``digits`` significant digits, one value if equal.

    Examples
    --------
    >>> value_range([4.931, 4.934]), value_range([4.9, 5.1])
    ('4.93', '4.9–5.1')
    """
    lo, hi = f"{min(values):.{digits}g}", f"{max(values):.{digits}g}"
    return lo if lo == hi else f"{lo}–{hi}"
