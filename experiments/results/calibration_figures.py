"""The figures of the calibration section: the model's parameters against a sweep's axis.

:func:`_figure` (``calibration_gamma`` / ``calibration_a``) draws n, k_eff = n k0 and the
threshold scale (f0 and the mean excess) of every usable calibration against the packing
fraction or the tracer diameter, each replica and the mean ± standard error.
"""

from __future__ import annotations

import numpy as np

from analysis.series import GF
from analysis.stats import mean_sem

from .calibration_runs import RunCalibration
from .sections import figure


def _figure(cals: list[RunCalibration], sym: str, unit: str):
    fig, axes = figure(1, 3, size=(11, 3.9))
    good = [c for c in cals if c.ok]
    values = sorted({c.axis for c in good})
    xlabel = f"{'packing fraction' if sym == 'γ' else 'tracer diameter'} {sym}" + (
        f" [{unit}]" if unit else ""
    )
    panels = [
        ("(a) effective springs n", "n [-]", [("n", lambda c: c.calibration.n, "C0", "o", 1.0)]),
        (
            "(b) collective stiffness k_eff = n k0",
            "k_eff [N/m]",
            [("k_eff", lambda c: c.calibration.k_eff, "C1", "s", 1.0)],
        ),
        (
            "(c) threshold scale",
            "force [gf]",
            [
                ("reset force f0", lambda c: c.calibration.f0, "C2", "^", 1 / GF),
                ("mean excess m", lambda c: c.mean_excess[0], "C3", "v", 1 / GF),
            ],
        ),
    ]
    for ax, (title, ylabel, series) in zip(axes[0], panels, strict=True):
        for name, get, color, marker, scale in series:
            ax.plot(
                [c.axis for c in good],
                [scale * get(c) for c in good],
                marker,
                color=color,
                alpha=0.3,
                ms=4,
                ls="none",
                label=f"{name}, each replica",
            )
            stats = [mean_sem([scale * get(c) for c in good if c.axis == v]) for v in values]
            ax.errorbar(
                values,
                [s[0] for s in stats],
                [np.nan_to_num(s[1]) for s in stats],
                fmt=marker + "-",
                color=color,
                capsize=3,
                lw=1,
                label=f"{name}, mean ± s.e.",
            )
        ys = [scale * get(c) for _, get, _, _, scale in series for c in good]
        if min(ys) > 0 and max(ys) / min(ys) > 10:  # decades of range: show them evenly
            ax.set_yscale("log")
        ax.set(title=title, xlabel=xlabel, ylabel=ylabel)
    fig.legend(loc="outside lower center", ncol=4, fontsize=7)
    return fig
