"""Writing run files: never over a file another process is writing, never over a result."""

import h5py
import numpy as np
import pytest

from analysis.errors import InputError
from analysis.readers import read_series
from analysis.runfile import partial_path, write_series
from analysis.series import ForceSeries


def _series(level=1.0):
    return ForceSeries(np.arange(32.0), np.full(32, level), None, "model", {})


class TestWriteSeries:
    def test_a_part_held_by_a_live_writer_is_not_truncated(self, tmp_path):
        out = tmp_path / "run.h5"
        with h5py.File(partial_path(out), "w") as held:  # HDF5 holds its flock while open
            held["keep"] = np.arange(3)
            held.flush()
            with pytest.raises(InputError, match=r"run.h5.part: being written by another"):
                write_series(out, _series())
            np.testing.assert_array_equal(held["keep"][()], [0, 1, 2])
        assert not out.exists()

    def test_a_leftover_part_of_a_killed_writer_is_replaced(self, tmp_path):
        out = tmp_path / "run.h5"
        partial_path(out).write_bytes(b"\x89HDF\r\n torn")
        write_series(out, _series())
        assert read_series(out).force.size == 32 and not partial_path(out).exists()

    def test_an_existing_result_is_kept_unless_forced(self, tmp_path):
        out = tmp_path / "run.h5"
        write_series(out, _series(1.0))
        with pytest.raises(
            InputError,
            match=r"run.h5: exists; choose another name or add "
            r"--force",
        ):
            write_series(out, _series(2.0))
        assert read_series(out).force[0] == 1.0 and not partial_path(out).exists()
        write_series(out, _series(2.0), force=True)
        assert read_series(out).force[0] == 2.0
