"""The accuracy study's chart: |bias| / noise against cost per observable, Pareto front joined."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .accuracy_design import BAND, CHECK, OBSERVABLES, OVERLAP_TOLERANCE, REFERENCE, pareto


def chart(rows: list[dict], out: Path, title: str) -> Path:
    """|bias| / noise against cost, one panel per observable, front joined; returns path.

    Filled markers: within noise on that observable; error bars: one standard error.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.ticker import NullFormatter

    rows = [r for r in rows if r["label"] != REFERENCE]
    fig = Figure(figsize=(13, 7.5), constrained_layout=True)
    FigureCanvasAgg(fig)
    axes = fig.subplots(2, 3)
    cost = np.array([r["cost_s_per_cm"] for r in rows])
    colours = {"default": "C3", CHECK: "C2"}
    for ax, k in zip(axes.flat, OBSERVABLES, strict=True):
        err = np.array([r[f"{k}_err_over_noise"] for r in rows])
        se = np.array([r[f"{k}_se_over_noise"] for r in rows])
        front = pareto(cost, np.nan_to_num(err, nan=np.inf))
        for r, c, e, s in zip(rows, cost, err, se, strict=True):
            col = colours.get(r["label"], "C0")
            ax.errorbar(
                c,
                e,
                yerr=s,
                fmt="o",
                color=col,
                mfc=col if r[f"{k}_ok"] else "white",
                ms=6,
                capsize=2,
            )
            ax.annotate(r["label"], (c, e), fontsize=7, xytext=(3, 3), textcoords="offset points")
        order = np.argsort(cost[front])
        ax.plot(cost[front][order], err[front][order], "k--", lw=1, label="Pareto front")
        ax.axhline(
            1.0,
            color="0.5",
            lw=0.8,
            ls=":",
            label="tolerance" if k == "mean_overlap" else "noise of one run",
        )
        ax.set_xscale("log")
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_xlabel("cost [CPU s per cm of plate displacement]")
        ylabel = {
            "ks": "KS to reference / KS between reference seeds",
            "mean_overlap": f"mean overlap / {OVERLAP_TOLERANCE:g} d",
        }
        ax.set_ylabel(ylabel.get(k, f"|bias| / noise of one run ({k})"))
        ax.set_title(k + (f", band {BAND[0]:g}-{BAND[1]:g} Hz" if k == "psd_exponent" else ""))
        ax.legend(fontsize=7)
    fig.suptitle(title + "\nred: default, green: reference refined; filled: within noise")
    path = out / "accuracy.png"
    fig.savefig(path, dpi=110)
    return path
