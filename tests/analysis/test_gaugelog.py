"""Gauge logs read by column name and unit; what cannot be read is refused in one line."""

from __future__ import annotations

import numpy as np
import pytest

from analysis.errors import InputError
from analysis.gaugelog import GRID_TOLERANCE, LogFormat, column_unit, read_gauge_log
from analysis.series import GF

N = 64
#: A series with a known mean: 10 gf + a sine of amplitude 1 gf, an integer number of periods
#: over the log (so its mean is exactly 10 gf up to rounding).
FORCE_GF = 10 + np.sin(2 * np.pi * 4 * np.arange(N) / N)


def write(tmp_path, header, rows, name="log.csv"):
    path = tmp_path / name
    path.write_text((header + "\n" if header else "") + "\n".join(rows) + "\n")
    return path


def logger_export(tmp_path, dt_ms=2.0, jitter=None):
    """The issue's logger export: an index, time in ms, force in gf."""
    t = dt_ms * np.arange(N) + (0 if jitter is None else jitter)
    rows = [f"{k},{t[k]:.6f},{FORCE_GF[k]:.9f}" for k in range(N)]
    return write(tmp_path, "sample,time_ms,force_gf", rows)


class TestColumnUnit:
    @pytest.mark.parametrize(
        "cell, quantity, expected",
        [
            ("time_s", "time", (True, "s")),
            ("time_us", "time", (True, "us")),
            ("Time (ms)", "time", (True, "ms")),
            ("force_mN", "force", (True, "mN")),
            ("force", "force", (True, None)),
            ("force_lb", "force", (False, None)),  # an unknown unit is not guessed
            ("sample", "time", (False, None)),
            ("time_stamp", "time", (False, None)),
        ],
    )
    def test_names(self, cell, quantity, expected):
        assert column_unit(cell, quantity) == expected


class TestReadGaugeLog:
    def test_the_issues_logger_export_is_read_by_name(self, tmp_path):
        # Before: the first two columns (index, ms) were read as time [s] and force, giving
        # dt = 1 s and <F> = the mean of the time stamps.  Truth: dt = 2 ms, <F> = 10 gf.
        s = read_gauge_log(logger_export(tmp_path), fmt=LogFormat(force_unit="gf"))
        assert s.dt == pytest.approx(2e-3, rel=1e-12)
        assert s.force.mean() == pytest.approx(10 * GF, rel=1e-9)
        assert s.parameters["time_column"] == "time_ms"
        assert s.parameters["force_unit"] == "gf"

    @pytest.mark.parametrize(
        "header, factor",
        [("time_s,force_N", 1.0), ("time_us,force_mN", 1e-3), ("time,force", GF)],
    )
    def test_units_of_the_header(self, tmp_path, header, factor):
        t_unit = {"time_s": 1.0, "time_us": 1e-6, "time": 1.0}[header.split(",")[0]]
        rows = [f"{3 * k},{FORCE_GF[k]:.17g}" for k in range(N)]
        s = read_gauge_log(write(tmp_path, header, rows))
        assert s.dt == pytest.approx(3 * t_unit, rel=1e-12)
        assert s.force.mean() == pytest.approx(10 * factor, rel=1e-9)

    def test_chosen_columns_with_their_units(self, tmp_path):
        rows = [f"x{k},{0.5 * k},{FORCE_GF[k]:.17g}" for k in range(N)]
        path = write(tmp_path, "label,elapsed,load", rows)
        s = read_gauge_log(path, fmt=LogFormat("elapsed", "load", time_unit="ms", force_unit="mN"))
        assert s.dt == pytest.approx(0.5e-3, rel=1e-12)
        assert s.force.mean() == pytest.approx(10e-3, rel=1e-9)

    @pytest.mark.parametrize(
        "header, fmt, match",
        [
            ("sample,elapsed,force_gf", LogFormat(), "sample, elapsed, force_gf"),
            ("sample,elapsed,force_gf", LogFormat(), "no time column; accepted are time"),
            ("time_s,force_gf,force_N", LogFormat(), "more than one force column"),
            ("time_s,force", LogFormat(time_column="t"), "--time-column 't' is not in"),
        ],
    )
    def test_an_unmappable_header_is_refused(self, tmp_path, header, fmt, match):
        rows = [f"{k},{k},{k}" for k in range(N)]
        with pytest.raises(InputError, match=match) as err:
            read_gauge_log(write(tmp_path, header, rows), fmt=fmt)
        assert "\n" not in str(err.value)

    def test_a_unit_contradicting_the_header_is_refused(self, tmp_path):
        with pytest.raises(InputError, match="'force_gf' is in gf but --force-unit N"):
            read_gauge_log(logger_export(tmp_path), fmt=LogFormat(force_unit="N"))
        with pytest.raises(InputError, match="'time_ms' is in ms but --time-unit s"):
            read_gauge_log(logger_export(tmp_path), fmt=LogFormat(time_unit="s"))

    def test_headerless_two_columns_are_time_and_force(self, tmp_path):
        path = write(tmp_path, None, [f"{0.1 * k:.17g} {FORCE_GF[k]:.17g}" for k in range(N)])
        s = read_gauge_log(path, fmt=LogFormat(force_unit="N"))
        assert s.dt == pytest.approx(0.1) and s.force.mean() == pytest.approx(10.0, rel=1e-9)

    def test_headerless_three_columns_are_refused(self, tmp_path):
        path = write(tmp_path, None, [f"{k},{2 * k},{FORCE_GF[k]:.17g}" for k in range(N)])
        with pytest.raises(InputError, match="no header line and 3 columns"):
            read_gauge_log(path)

    def test_time_that_does_not_increase_names_the_line(self, tmp_path):
        rows = [f"{k if k != 20 else 18},{FORCE_GF[k]:.17g}" for k in range(N)]
        # line 1 is the header, so sample 20 is on line 22
        with pytest.raises(InputError, match="line 22: .* is not after line 21"):
            read_gauge_log(write(tmp_path, "time_s,force", rows))

    def test_stamps_within_the_tolerance_are_put_on_their_grid(self, tmp_path):
        # Jitter of 0.4 GRID_TOLERANCE of a step: accepted, on the exact grid t_0 + k dt.
        jitter = 0.4 * GRID_TOLERANCE * 2.0 * np.random.default_rng(1).uniform(-1, 1, N)
        s = read_gauge_log(logger_export(tmp_path, jitter=jitter))
        assert np.ptp(np.diff(s.time)) < 1e-12
        assert 0 < s.parameters["time_grid_deviation"] <= GRID_TOLERANCE

    def test_a_gap_is_refused_naming_its_line_unless_resampling_is_asked(self, tmp_path):
        t = np.arange(N + 1, dtype=float)
        t = np.delete(t, 30)  # sample 30 missing: the step 29 -> 31 is two steps
        rows = [f"{t[k]:.17g},{FORCE_GF[k]:.17g}" for k in range(N)]
        path = write(tmp_path, "time_s,force", rows)
        with pytest.raises(InputError, match="line 32: .* off the uniform grid.*--resample"):
            read_gauge_log(path)
        with pytest.raises(InputError, match="too long to resample"):
            read_gauge_log(path, fmt=LogFormat(resample=True))

    def test_jitter_beyond_the_tolerance_is_resampled_when_asked(self, tmp_path):
        jitter = 0.1 * np.random.default_rng(2).uniform(-1, 1, N)  # 5 % of the 2 ms step
        path = logger_export(tmp_path, jitter=jitter)
        with pytest.raises(InputError, match="off the uniform grid"):
            read_gauge_log(path)
        s = read_gauge_log(path, fmt=LogFormat(resample=True))
        assert s.parameters["resampled"] and np.ptp(np.diff(s.time)) < 1e-12
