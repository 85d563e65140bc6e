"""The loaders to pandas and xarray: named dimensions, the units the file stores, same samples."""

from __future__ import annotations

import h5py
import numpy as np
import pytest

from analysis.frames import to_dataframe, to_dataset
from analysis.runfile import RunWriter

SPEED = 2.0e-3  # m/s


@pytest.fixture
def run_file(tmp_path):
    """A run with an extra column in J, as DEM runs store kinetic energy."""
    w = RunWriter(
        tmp_path / "run.h5",
        source="dem",
        parameters={"seed": 3},
        columns={"time": "s", "force": "N", "kinetic_energy": "J"},
        speed=SPEED,
    )
    t = 0.25 + 0.01 * np.arange(100)
    w.append(time=t, force=0.02 + 0.001 * np.sin(t), kinetic_energy=np.full(100, 1e-6))
    return w.close()


class TestToDataset:
    def test_named_dimension_coordinates_and_units(self, run_file):
        ds = to_dataset(run_file)
        assert ds.force.dims == ("time",) and "phony_dim_0" not in ds.dims
        assert ds.force.attrs["units"] == "N" and ds.kinetic_energy.attrs["units"] == "J"
        assert ds.time.attrs["units"] == "s" and ds.displacement.attrs["units"] == "m"
        # the displacement is the medium's, x = v t, exactly
        np.testing.assert_allclose(ds.displacement, SPEED * ds.time, rtol=1e-15)
        assert ds.attrs["source"] == "dem" and ds.attrs["speed"] == SPEED

    def test_the_samples_are_the_files(self, run_file, tmp_path):
        ds = to_dataset(run_file)
        with h5py.File(run_file) as h5:
            np.testing.assert_array_equal(ds.force.values, h5["series/force"][()])
            np.testing.assert_array_equal(ds.time.values, h5["series/time"][()])
        ds.to_netcdf(tmp_path / "run.nc")  # attrs are netCDF-writable (parameters as JSON)

    def test_an_unknown_speed_gives_no_displacement(self, tmp_path):
        path = tmp_path / "log.csv"
        path.write_text("time_s,force\n" + "".join(f"{0.1 * k},{1 + k % 3}\n" for k in range(40)))
        ds = to_dataset(path, force_unit="gf")
        assert "displacement" not in ds.coords
        np.testing.assert_allclose(ds.force[:3], np.array([1, 2, 3]) * 9.80665e-3)


class TestToDataframe:
    def test_index_columns_and_units(self, run_file):
        df = to_dataframe(run_file)
        assert df.index.name == "time"
        assert list(df.columns) == ["force", "kinetic_energy", "displacement"]
        assert df.attrs["units"] == {
            "time": "s",
            "force": "N",
            "kinetic_energy": "J",
            "displacement": "m",
        }
        np.testing.assert_allclose(df["displacement"], SPEED * df.index.to_numpy())

    def test_a_series_read_from_a_file_keeps_its_units(self, run_file):
        from analysis.readers import read_series

        df = to_dataframe(read_series(run_file), speed=1e-3)
        assert df.attrs["units"]["kinetic_energy"] == "J" and df.attrs["speed"] == 1e-3
