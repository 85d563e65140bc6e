"""The paper's numbers the report compares the DEM with (Geng & Behringer, Secs. III-IV)."""

from __future__ import annotations

import math

#: The paper's numbers (Geng & Behringer, Secs. III-IV; Eq. for the product form).
PAPER = {
    "gamma_c": 0.645,
    "beta": 1.53,
    "psd_exponent": -2.0,
    "omega0": 5e-4,
    # the rotation rates explored (Sec. III.A: 6.33e-6 <= omega <= 8.67e-4 Hz)
    "omega_range": (6.33e-6, 8.67e-4),
    "f2": (22.802, 2.588),
    "f3": (2.502, 174.91, 1.529),
}
#: Relative growth of <F> per decade of omega at omega0 in the paper's product form [-].
PAPER_RATE_PER_DECADE = PAPER["f2"][1] / (
    PAPER["f2"][0] + PAPER["f2"][1] * math.log10(PAPER["omega0"])
)
