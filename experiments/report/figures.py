"""The report's figures: DEM counterparts of the paper's experimental figures (Figs. 1c-20).

Each ``fig_*`` function takes a :class:`~experiments.comparison.families.ReportData` and returns a
matplotlib :class:`~matplotlib.figure.Figure` (Agg canvas, no pyplot), or raises
:class:`~experiments.report.panels.Skip` naming what the sweeps lack.  :data:`FIGURES` lists them
with the paper figure they mirror, in the paper's order (figure numbers follow the order of the
paper's figure environments); they are drawn in :mod:`~.rate_figures` (along the drive rate),
:mod:`~.packing_figures` (along the packing fraction) and :mod:`~.size_figures` (the tracer size
and the product form), with what they share in :mod:`~.panels`.
Forces are drawn in grams-force, as in the paper, and labelled so.  Draw a figure with
:meth:`FigureSpec.draw <experiments.report.panels.FigureSpec.draw>`, which also tidies its log axes.
"""

from __future__ import annotations

from .packing_figures import (
    fig_mean_gamma,
    fig_mean_square,
    fig_network,
    fig_pdf_all,
    fig_pdf_gamma,
    fig_series_gamma,
    fig_spectra_gamma,
)
from .panels import FigureSpec
from .rate_figures import (
    fig_avalanche_means,
    fig_avalanche_rates,
    fig_avalanches,
    fig_correlation,
    fig_mean_rate,
    fig_pdf_rate,
    fig_series_rate,
    fig_size_duration,
    fig_spectra_rate,
)
from .size_figures import fig_mean_size, fig_product

FIGURES = [
    FigureSpec(
        "network",
        "Fig. 1c",
        "force network of the cell at three packing fractions "
        "(line width ∝ contact normal force; force-chain members outlined), and the "
        "densest as a dark-field polariscope shows it",
        fig_network,
    ),
    FigureSpec(
        "series_rate",
        "Fig. 2",
        "force time series at up to three drive rates (the first, middle and last)",
        fig_series_rate,
    ),
    FigureSpec(
        "mean_rate",
        "Figs. 3, 4",
        "<F> and std(F) against the rate, linear and log-lin, one curve per rate family "
        "(its tracer size a and packing fraction γ in the legend)",
        fig_mean_rate,
    ),
    FigureSpec(
        "pdf_rate",
        "Fig. 5",
        "P(F) and the collapse P(F/<F>) across rates, smallest and largest tracer",
        fig_pdf_rate,
    ),
    FigureSpec(
        "spectra_rate",
        "Fig. 6",
        "power spectra across rates and their collapse ω₀P against f/ω₀",
        fig_spectra_rate,
    ),
    FigureSpec(
        "correlation",
        "Fig. 7",
        "C(t) across rates and its collapse C(Δx), Δx = v t",
        fig_correlation,
    ),
    FigureSpec(
        "avalanches",
        "Fig. 9",
        "avalanche size and duration distributions, raw and scaled by their means (log-lin)",
        fig_avalanches,
    ),
    FigureSpec(
        "avalanche_means",
        "Fig. 10",
        "mean avalanche size and duration, and their ratio, against the rate",
        fig_avalanche_means,
    ),
    FigureSpec(
        "size_duration",
        "Fig. 11",
        "2D size-duration histograms at up to three drive rates with ≥ 5 avalanches",
        fig_size_duration,
    ),
    FigureSpec(
        "avalanche_rates",
        "Fig. 12",
        "avalanche-rate distributions and k_eff from their peaks",
        fig_avalanche_rates,
    ),
    FigureSpec(
        "series_gamma",
        "Fig. 13",
        "force time series at up to three packing fractions (the first, middle and last)",
        fig_series_gamma,
    ),
    FigureSpec(
        "mean_gamma",
        "Fig. 14",
        "<F>(γ) with the fitted γ_c, and <F> − F_c against r on log-log axes",
        fig_mean_gamma,
    ),
    FigureSpec("pdf_gamma", "Fig. 15", "P(F) and P(F/<F>) across packing fractions", fig_pdf_gamma),
    FigureSpec(
        "pdf_all",
        "Fig. 16",
        "P(F/<F>) across rates (filled circles, solid lines) and packing fractions (open "
        "squares, dashed lines) together",
        fig_pdf_all,
    ),
    FigureSpec(
        "product",
        "Fig. 17",
        "the product form F = f1(a) f2(ω) f3(r) fitted to every run above γ_c, and each factor",
        fig_product,
    ),
    FigureSpec(
        "mean_size", "Fig. 18", "<F> against the tracer diameter at each rate", fig_mean_size
    ),
    FigureSpec(
        "spectra_gamma",
        "Fig. 19",
        "power spectra across packing fractions and their collapse P/<F²>",
        fig_spectra_gamma,
    ),
    FigureSpec(
        "mean_square", "Fig. 20", "<F²> against the reduced packing fraction", fig_mean_square
    ),
]
