"""The rate study's Markdown tables: the families, the quasi-static range and the trends."""

from __future__ import annotations

from .rate import BAND, CHECK, DISPLAY_SCALE, DISPLAY_UNIT, OBSERVABLES, STATISTICAL, TITLES


def range_markdown(rows: list[dict]) -> str:
    """Return :func:`quasi_static_range` as Markdown: shift at f* +- se [noise units].

    Marks: none = resolved below the noise; (?) = not detected, but a shift of one run's noise
    not excluded; **x** = a shift beyond the noise detected.
    """
    keys = [k for k in STATISTICAL if f"bound_{k}" in rows[0]]
    lines = [
        "| top rate f* [mHz] | " + " | ".join(TITLES[k] for k in keys) + " | within |",
        "|---|" + "---|" * (len(keys) + 1),
    ]
    for r in rows:
        cells = [
            f"{r[f'shift_{k}']:+.2f} +- {r[f'se_{k}']:.2f}"
            + ("" if r[f"resolved_{k}"] else " (?)" if r[f"ok_{k}"] else " **x**")
            for k in keys
        ]
        verdict = "resolved" if r["resolved"] else "not detected" if r["within"] else "**no**"
        lines.append(f"| {1e3 * r['frequency_hz']:g} | " + " | ".join(cells) + f" | {verdict} |")
    return "\n".join(lines) + "\n"


def markdown(rows: list[dict]) -> str:
    """One column per family, one line per observable: mean and |bias| / noise (+- se)."""
    scale, unit = DISPLAY_SCALE, DISPLAY_UNIT
    order = sorted(rows, key=lambda r: (r["frequency_hz"], not r["label"].endswith(CHECK)))
    lines = ["| | " + " | ".join(r["label"] for r in order) + " |", "|---|" + "---|" * len(order)]

    def line(name, cells):
        lines.append(f"| {name} | " + " | ".join(cells) + " |")

    line(
        "gauge f0 [Hz] / band top [Hz]",
        [f"{r['gauge_resonance_hz']:.3g} / {r['band_top_hz']:.3g}" for r in order],
    )
    line("I / I_b", [f"{r['inertial_number']:.2g} / {r['substrate_number']:.2g}" for r in order])
    line(
        "CPU s per cm (speed-up)",
        [f"{r['cost_s_per_cm']:.3g} ({r['speedup']:.1f}x)" for r in order],
    )
    for k in OBSERVABLES:
        cells = []
        for r in order:
            value = f"{scale.get(k, 1.0) * r[k]:.3g}"
            if k == "mean_overlap":
                value += f" ({r['mean_overlap_err_over_noise']:.2f} tol.)"
            elif not r["is_reference"]:
                mark = "" if r[f"{k}_ok"] else " **x**"
                value += f" ({r[f'{k}_err_over_noise']:.2f} +- {r[f'{k}_se_over_noise']:.2f}{mark})"
            cells.append(value)
        name = TITLES[k] + (f" [{unit[k]}]" if k in unit else "")
        if k == "psd_exponent":
            name += f", {BAND[0]:g}-{BAND[1]:g} cycles/d"
        line(name, cells)
    line("within noise", ["yes" if r["within_noise"] else "no" for r in order])
    return "\n".join(lines) + "\n"


def trend_markdown(fitted: dict[str, dict[str, float]]) -> str:
    """Return the trends as Markdown: slope per 10 mHz in noise units, the rate each allows."""
    lines = [
        "| observable | trend per 10 mHz [noise units] | 2-se bound | rate limit [mHz] |",
        "|---|---|---|---|",
    ]
    for k, t in fitted.items():
        per = 1e-2 / t["noise"]
        lines.append(
            f"| {TITLES[k]} | {t['slope'] * per:+.2f} +- {t['slope_se'] * per:.2f} | "
            f"{(abs(t['slope']) + 2 * t['slope_se']) * per:.2f} | "
            f"{1e3 * t['limit_hz']:.3g} |"
        )
    low = min(fitted.values(), key=lambda t: t["limit_hz"])
    name = next(k for k, t in fitted.items() if t is low)
    lines.append(f"\nMeasured limit: {1e3 * low['limit_hz']:.3g} mHz (set by {TITLES[name]}).\n")
    return "\n".join(lines) + "\n"
