"""How the command line prints a run's analysis and the fits across runs, for a person to read."""

from __future__ import annotations

from analysis.pipeline import RunSummary
from analysis.series import G_STANDARD


def _gf(newtons: float) -> str:
    return f"{newtons:.4g} N ({newtons / (G_STANDARD * 1e-3):.4g} gf)"


def human_summary(s: RunSummary) -> str:
    """Describe one run's summary: forces in N and gf, spectrum, correlation, events."""
    speed = "unknown" if s.speed is None else f"{s.speed:.4g} m/s"
    dxc = "n/a (speed unknown)" if s.correlation_length is None else f"{s.correlation_length:.4g} m"
    lines = [
        f"{s.label}  [{s.source}; {s.n_samples} samples, dt = {s.dt:.4g} s, v = {speed}]",
        f"  <F> = {_gf(s.mean)}   std = {_gf(s.std)}   std/<F> = {s.std / s.mean:.3g}"
        if s.mean
        else f"  <F> = {_gf(s.mean)}   std = {_gf(s.std)}",
        f"  spectrum: d ln P/d ln f = {s.psd_exponent:.3f} +- {s.psd_exponent_err:.3f} "
        f"over {s.psd_band[0]:.3g}-{s.psd_band[1]:.3g} Hz"
        + ("" if s.psd_band_note is None else " (default band widened: see the warning)"),
        f"  correlation: t_c = {s.correlation_time:.4g} +- {s.correlation_time_err:.2g} s, "
        f"dx_c = {dxc}",
    ]
    for name, ev in (("avalanches", s.avalanches), ("build-ups", s.buildups)):
        lines.append(
            f"  {name}: {ev.count}, mean size {ev.mean_size:.4g} N, mean duration "
            f"{ev.mean_duration:.4g} s, rate peak {ev.rate_peak:.4g} N/s"
        )
    lines.append(
        f"  start-up left out: {100 * s.transient:.3g} cm of drive ({s.transient_samples} "
        "samples; --transient-cm sets it)"
        if s.transient_samples
        else "  start-up left out: none (--transient-cm sets it)"
    )
    return "\n".join(lines)


def human_fits(out: dict) -> str:
    """Describe the fits across runs of :func:`analysis.pipeline.report` (k_eff, <F>(ln v))."""

    def fmt(key):
        val, err = out.get(key), out.get(f"{key}_err")
        if val is None:
            return "n/a (needs series at >= 2 known speeds)"
        return f"{val:.4g} +- {err:.2g} N/m" if err is not None else f"{val:.4g} N/m"

    if out.get("refused"):
        return f"fits across runs (k_eff, <F> against ln v): none, since {out['refused']}"
    lines = [f"k_eff (releases) = {fmt('k_eff')}", f"k_eff (build-ups) = {fmt('k_eff_buildup')}"]
    lf = out.get("mean_vs_log_speed")
    if lf:

        def pm(err):  # a fit through exactly as many points as parameters has no error
            return "" if err is None else f" (+- {err:.2g})"

        lines.append(
            f"<F> = {lf['a']:.4g}{pm(lf.get('a_err'))} {lf['b']:+.4g}{pm(lf.get('b_err'))} "
            "ln v  [N, v in m/s]"
        )
    return "\n".join(lines)
