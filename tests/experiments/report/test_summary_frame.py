"""``summary.csv`` to a pandas DataFrame: one row per point, the report's numbers, units."""

from __future__ import annotations

import numpy as np
import pytest

from analysis.errors import InputError
from experiments.comparison.run_points import load_points
from experiments.sweeps.layout import summary_frame


def test_one_row_per_point_with_the_reports_means(synthetic_sweeps):
    rate = synthetic_sweeps[1]
    df = summary_frame(rate)
    points = load_points([rate])
    assert len(df) == len(points) == 10  # 2 tracer sizes x 5 rates
    means = {p.id: p.summary["mean"] for p in points}  # what each point recorded
    np.testing.assert_allclose([df.loc[k, "mean"] for k in means], list(means.values()))
    assert df.attrs["units"]["mean"] == "N" and df.attrs["units"]["correlation_length"] == "m"
    assert df["drive.frequency_hz"].dtype == float
    assert summary_frame(rate / "summary.csv").equals(df)


def test_a_directory_without_a_summary_is_refused(tmp_path):
    with pytest.raises(InputError, match="no summary.csv"):
        summary_frame(tmp_path)
