"""Plain JSON data from numpy values, paths and tuples.

:func:`jsonable` turns results into strict JSON data (NaN and infinities become ``null``) for
reports, command output and sweep records.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np


def jsonable(obj: Any) -> Any:
    """Return ``obj`` as plain JSON data: NaN and infinities become ``None`` (JSON ``null``).

    ``json.dumps`` writes NaN as ``NaN``, which is not JSON; numpy scalars and arrays become
    numbers and lists, paths strings, tuples lists, dictionary keys strings.

    Examples
    --------
    >>> jsonable({"a": float("nan"), "b": (np.float64(1.5), np.int64(2)), 3: Path("x")})
    {'a': None, 'b': [1.5, 2], '3': 'x'}
    """
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple | np.ndarray):
        return [jsonable(v) for v in obj]
    if isinstance(obj, float | np.floating):
        return float(obj) if np.isfinite(obj) else None
    if isinstance(obj, np.integer | np.bool_):
        return obj.item()
    if isinstance(obj, Path):
        return str(obj)
    return obj
