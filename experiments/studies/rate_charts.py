"""The rate study's charts: bias against rate per observable, and the collapse of the spectra."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from analysis import spectra

from .rate import BAND, CHECK, OBSERVABLES, SEGMENT, TITLES


def chart(rows: list[dict], path: Path, title: str, fitted: dict | None = None) -> Path:
    """|bias| / noise against rate, one panel per observable, and the cost; returns ``path``.

    Filled markers: within noise on that observable; error bars: one standard error; the
    square: the lowest rate with the reference gauge (the gauge check); the dashed line:
    the 2-standard-error bound of the linear trend (:func:`trends`), where ``fitted`` is given.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(15, 9.5), constrained_layout=True)
    FigureCanvasAgg(fig)
    axes = fig.subplots(3, 4)
    study = sorted(
        (r for r in rows if not r["label"].endswith(CHECK)), key=lambda r: r["frequency_hz"]
    )
    check = [r for r in rows if r["label"].endswith(CHECK)]
    for ax, k in zip(axes.flat, OBSERVABLES, strict=False):
        for group, marker, colour in ((study, "o", "C0"), (check, "s", "C3")):
            for r in group:
                e, s = r[f"{k}_err_over_noise"], r[f"{k}_se_over_noise"]
                ax.errorbar(
                    1e3 * r["frequency_hz"],
                    e,
                    yerr=s,
                    fmt=marker,
                    color=colour,
                    mfc=colour if r[f"{k}_ok"] else "white",
                    ms=6,
                    capsize=2,
                )
        ax.plot(
            [1e3 * r["frequency_hz"] for r in study],
            [r[f"{k}_err_over_noise"] for r in study],
            color="C0",
            lw=0.8,
        )
        ax.axhline(1.0, color="0.5", lw=0.8, ls=":")
        if fitted and k in fitted:
            t, f0 = fitted[k], study[0]["frequency_hz"]
            grid = np.geomspace(f0, study[-1]["frequency_hz"], 50)
            ax.plot(
                1e3 * grid,
                (abs(t["slope"]) + 2 * t["slope_se"]) * (grid - f0) / t["noise"],
                "k--",
                lw=0.8,
            )
            ax.text(
                0.03,
                0.93,
                f"limit {1e3 * t['limit_hz']:.3g} mHz",
                transform=ax.transAxes,
                fontsize=8,
                va="top",
            )
        ax.set_xscale("log")
        ax.set_xlabel("plate frequency [mHz]")
        ax.set_ylabel(
            "tolerance units"
            if k == "mean_overlap"
            else "KS / KS between seeds"
            if k == "ks"
            else "|bias| / noise of one run"
        )
        extra = f", {BAND[0]:g}-{BAND[1]:g} cycles/d" if k == "psd_exponent" else ""
        ax.set_title(f"({chr(97 + OBSERVABLES.index(k))}) {TITLES[k]}{extra}", fontsize=10)
    ax = axes.flat[len(OBSERVABLES)]
    ax.plot(
        [1e3 * r["frequency_hz"] for r in study],
        [r["cost_s_per_cm"] for r in study],
        "o-",
        color="C0",
        label="study gauge",
    )
    for r in check:
        ax.plot(
            1e3 * r["frequency_hz"], r["cost_s_per_cm"], "s", color="C3", label="reference gauge"
        )
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("plate frequency [mHz]")
    ax.set_ylabel("CPU s per cm of drive")
    ax.set_title(f"({chr(97 + len(OBSERVABLES))}) cost", fontsize=10)
    ax.legend(fontsize=8, loc="upper right")
    ax = axes.flat[len(OBSERVABLES) + 1]
    ax.axis("off")
    ax.text(
        0.0,
        0.95,
        "circles: study gauge, against the lowest rate\n"
        "red square: lowest rate, reference gauge\nfilled: within the noise of one run\n"
        "dotted line: noise of one run (overlap: tolerance)\nerror bars: one standard error\n"
        "dashed: 2-se bound of the linear trend\n(limit: where it meets the noise)",
        va="top",
        fontsize=9,
        transform=ax.transAxes,
    )
    fig.suptitle(title)
    fig.savefig(path, dpi=100)
    return path


def collapse(runs: dict[str, dict[int, dict]], diameter: float, path: Path, title: str) -> Path:
    """Seed-averaged P(q) against cycles per diameter and P(F/<F>), one curve per family.

    In displacement units the spectra of two rates lie on one curve when the statistics are
    rate independent (the paper's Fig. 6b collapse); the band of the exponent is shaded.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(12, 4.8), constrained_layout=True)
    FigureCanvasAgg(fig)
    ax_s, ax_p = fig.subplots(1, 2)
    order = sorted(runs, key=lambda lab: (float(lab[1:].split("mHz")[0]), lab))
    colours = {lab: f"C{i}" for i, lab in enumerate(order)}
    edges = np.linspace(0.0, 5.0, 51)
    for lab in order:
        psd, freq, hist = [], None, []
        for r in runs[lab].values():
            dx = r["dt"] * r["speed"]
            nperseg = min(r["force"].size, max(16, int(round(SEGMENT / dx))))
            sp = spectra.power_spectrum(r["force"], dx, nperseg=nperseg)
            freq = sp.freq * diameter  # cycles per diameter
            psd.append(sp.psd / diameter)  # N^2 per (cycle per diameter)
            hist.append(np.histogram(r["force"] / r["force"].mean(), edges, density=True)[0])
        style = "--" if lab.endswith(CHECK) else "-"
        ax_s.loglog(
            freq[1:], np.mean(psd, axis=0)[1:], style, color=colours[lab], lw=1.2, label=lab
        )
        centre = 0.5 * (edges[1:] + edges[:-1])
        ax_p.semilogy(centre, np.mean(hist, axis=0), style, color=colours[lab], lw=1.2, label=lab)
    ax_s.axvspan(*BAND, color="0.9", zorder=0, label="exponent band")
    ax_s.set_xlabel("spatial frequency q [cycles per mean disk diameter]")
    ax_s.set_ylabel("P(q) [N$^2$ per cycle/d]")
    ax_s.set_title("(a) power spectrum in displacement units, seed mean", fontsize=10)
    ax_s.legend(fontsize=7, loc="lower left")
    ax_p.set_xlabel("F / <F>")
    ax_p.set_ylabel("P(F/<F>)")
    ax_p.set_title("(b) force distribution, seed mean", fontsize=10)
    ax_p.legend(fontsize=7, loc="upper right")
    fig.suptitle(title)
    fig.savefig(path, dpi=100)
    return path
