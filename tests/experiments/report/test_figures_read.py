"""The report's figures as a reader sees them: keys, titles, ticks, units and markers.

Every figure is drawn as the report draws it (``FigureSpec.draw``) from the synthetic sweeps
of ``conftest.py`` and then read back from the rendered matplotlib objects.
"""

from __future__ import annotations

import itertools

import matplotlib.colors as mcolors
import numpy as np
import pytest
from matplotlib.container import ErrorbarContainer
from matplotlib.lines import Line2D

from experiments.comparison.families import ReportData
from experiments.comparison.run_points import load_points
from experiments.report.figures import FIGURES
from experiments.report.panels import Skip

SPECS = {spec.name: spec for spec in FIGURES if spec.name != "network"}  # no DEM snapshots


@pytest.fixture(scope="module")
def drawn(synthetic_sweeps):
    """Every figure of the full synthetic report, rendered once."""
    data = ReportData(load_points(synthetic_sweeps))
    out = {}
    for name, spec in SPECS.items():
        fig = spec.draw(data)
        fig.canvas.draw()
        out[name] = fig
    return out


@pytest.fixture(scope="module")
def two_rates(synthetic_sweeps):
    """Only the first and last rate of the small tracer: a rate sweep of two points."""
    pts = [
        p
        for p in load_points(synthetic_sweeps[1:2])
        if p.axis("tracer.diameter_cm") == 0.744 and p.scene.drive.frequency in (1.25e-4, 2e-3)
    ]
    assert len(pts) == 2
    return ReportData(pts)


def curves(ax) -> list[str]:
    """Labels of the labelled data curves of ``ax`` (lines and error-bar plots)."""
    bars = [c for c in ax.containers if isinstance(c, ErrorbarContainer)]
    in_bars = {id(c.lines[0]) for c in bars}
    lines = [
        ln.get_label()
        for ln in ax.get_lines()
        if not ln.get_label().startswith("_") and id(ln) not in in_bars
    ]
    return lines + [c.get_label() for c in bars if not c.get_label().startswith("_")]


def legend_texts(fig) -> list[list[str]]:
    legends = [ax.get_legend() for ax in fig.axes] + list(fig.legends)
    return [[t.get_text() for t in leg.get_texts()] for leg in legends if leg is not None]


@pytest.mark.parametrize("name", sorted(SPECS))
def test_every_key_names_as_many_entries_as_curves(drawn, name):
    fig = drawn[name]
    for ax in fig.axes:
        if ax.get_legend() is not None:
            assert len(ax.get_legend().get_texts()) == len(curves(ax)), ax
    # a panel without a key draws only curves that a key of the figure names
    keyed = set(itertools.chain(*legend_texts(fig)))
    for ax in fig.axes:
        assert set(curves(ax)) <= keyed, (name, set(curves(ax)) - keyed)


class TestTitlesFromTheData:
    def test_captions_promise_no_count(self):
        # a count in a caption is a bound ("up to three"), unless the figure needs that many
        # values to be drawn at all (the network: a packing axis with >= 3 values)
        for spec in FIGURES:
            if "three" in spec.caption and spec.name != "network":
                assert "up to three" in spec.caption, spec.caption
        assert "tracer size" not in SPECS["mean_rate"].caption.split("one curve per")[1][:12]

    def test_two_rates_are_titled_two(self, two_rates):
        fig = SPECS["series_rate"].draw(two_rates)
        assert len(fig.axes) == 2
        assert fig.get_suptitle().startswith("force series at 2 drive rates, a = 0.744 cm")
        try:
            hist = SPECS["size_duration"].draw(two_rates)
        except Skip:
            pytest.fail("two rates with thousands of avalanches each must be drawn")
        assert "at 2 drive rates" in hist.get_suptitle()

    def test_three_of_five_rates_say_so(self, drawn):
        title = drawn["series_rate"].get_suptitle()
        assert title.startswith("force series at 3 drive rates (first, middle, last of 5)")


@pytest.mark.parametrize("name", sorted(SPECS))
def test_log_axis_tick_labels_do_not_overlap(drawn, name):
    fig = drawn[name]
    renderer = fig.canvas.get_renderer()
    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            if axis.get_scale() != "log":
                continue
            boxes = [
                t.get_window_extent(renderer)
                for t in axis.get_ticklabels(minor=False) + axis.get_ticklabels(minor=True)
                if t.get_visible() and t.get_text()
            ]
            for a, b in itertools.combinations(boxes, 2):
                assert not a.overlaps(b), (name, ax.get_xlabel() or ax.get_ylabel())


@pytest.mark.parametrize("name", ["pdf_rate", "avalanches", "pdf_gamma", "pdf_all"])
def test_empty_bins_draw_no_line_to_the_axis(drawn, name):
    for ax in drawn[name].axes:
        if ax.get_yscale() == "log":
            for ln in ax.get_lines():
                y = np.asarray(ln.get_ydata(), dtype=float)
                assert np.all(y[np.isfinite(y)] > 0), name


@pytest.mark.parametrize("name", sorted(SPECS))
def test_forces_are_in_grams_force(drawn, name):
    for ax in drawn[name].axes:
        for label in (ax.get_xlabel(), ax.get_ylabel()):
            assert "[N" not in label and "N/s]" not in label and "1/N" not in label, label


def test_rates_and_packing_fractions_are_told_apart(drawn):
    ax = drawn["pdf_all"].axes[0]
    lines = [ln for ln in ax.get_lines() if not ln.get_label().startswith(("_", "exp"))]
    rate = [ln for ln in lines if ln.get_label().startswith("f =")]
    gamma = [ln for ln in lines if ln.get_label().startswith("γ =")]
    assert len(rate) == 5 and len(gamma) >= 13  # the packing sweep, and 0.754 of the others
    assert {ln.get_marker() for ln in rate} == {"o"} and {ln.get_marker() for ln in gamma} == {"s"}
    assert {ln.get_linestyle() for ln in rate} == {"-"}
    assert {ln.get_linestyle() for ln in gamma} == {"--"}
    # open markers: the face is white, not the line's colour
    assert all(mcolors.to_hex(ln.get_markerfacecolor()) == "#ffffff" for ln in gamma)
    hexes = mcolors.to_hex
    assert all(hexes(ln.get_markerfacecolor()) == hexes(ln.get_color()) for ln in rate)
    colours = lambda ls: {hexes(ln.get_color()) for ln in ls}  # noqa: E731
    assert not colours(rate) & colours(gamma)
    assert all(isinstance(ln, Line2D) for ln in lines)
