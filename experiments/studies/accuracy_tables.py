"""The accuracy study's table written out: as CSV (SI units) and as Markdown."""

from __future__ import annotations

import csv
from pathlib import Path

from .accuracy_design import OBSERVABLES, REFERENCE


def write_csv(rows: list[dict], path: Path) -> Path:
    """Write the table (SI units; ``*_over_noise`` dimensionless)."""
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    return path


def markdown(rows: list[dict]) -> str:
    """Return the table as Markdown: family means, bias / noise (+- se) per observable."""
    head = (
        "| setting | seeds | CPU s / cm | cost | <F> [mN] | std [mN] | KS ratio | dx_c [mm] "
        "| exponent | overlap [um] | within noise |"
    )
    lines = [head, "|" + "---|" * 11]
    scale = {
        "mean": 1e3,
        "std": 1e3,
        "ks": 1.0,
        "dx_c": 1e3,
        "psd_exponent": 1.0,
        "mean_overlap": 1e6,
    }
    for r in rows:
        cells = [
            r["label"] + (f" ({r['overrides']})" if r["overrides"] else ""),
            str(r["seeds"]),
            f"{r['cost_s_per_cm']:.3g}",
            f"{r['cost_ratio']:.2f}",
        ]
        for k in OBSERVABLES:
            value = f"{scale[k] * r[k]:.3g}"
            if r["label"] != REFERENCE and k != "mean_overlap":
                mark = "" if r[f"{k}_ok"] else " **x**"
                value += f" ({r[f'{k}_err_over_noise']:.2f} +- {r[f'{k}_se_over_noise']:.2f}{mark})"
            elif k == "mean_overlap":
                value += f" ({r['mean_overlap_err_over_noise']:.2f} tol.)"
            cells.append(value)
        cells.append("yes" if r["within_noise"] else "no")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"
