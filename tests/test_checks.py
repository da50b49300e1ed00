"""basalseis.checks: one place for the checks of numbers, and the records input layer."""
import math

import numpy as np
import pytest
import xarray as xr

from basalseis import checks
from basalseis.analysis import records


@pytest.mark.parametrize("value", [1, 1.5, np.float32(2.0), np.int64(3)])
def test_number_accepts_python_and_numpy_reals(value):
    assert checks.number(value, "x", "m", above=0.0) == float(value)
    assert isinstance(checks.number(value, "x"), float)


@pytest.mark.parametrize("value", ["1", None, True, np.bool_(False), [1.0], 1j])
def test_number_refuses_other_types_with_a_type_error(value):
    with pytest.raises(TypeError, match=r"^distance must be a real number \(m\); got"):
        checks.number(value, "distance", "m")


@pytest.mark.parametrize("value, bounds, message", [
    (0.0, {"above": 0.0}, "distance must be a finite number > 0 m; got 0.0"),
    (-1.0, {"at_least": 0.0}, "distance must be a finite number >= 0 m; got -1.0"),
    (1.0, {"below": 1.0}, "distance must be a finite number < 1 m; got 1.0"),
    (2.0, {"at_least": 0.0, "at_most": 1.0}, "distance must be a finite number >= 0 and <= 1 m; got 2.0"),
    (math.nan, {}, "distance must be a finite number m; got nan"),
    (math.inf, {"above": 0.0}, "distance must be a finite number > 0 m; got inf"),
])
def test_number_names_the_parameter_its_unit_and_its_range(value, bounds, message):
    with pytest.raises(ValueError) as info:
        checks.number(value, "distance", "m", **bounds)
    assert str(info.value) == message


def test_number_takes_the_bounds_themselves_as_inclusive_or_not():
    assert checks.number(0.0, "x", at_least=0.0) == 0.0
    assert checks.number(1.0, "x", at_most=1.0) == 1.0
    with pytest.raises(ValueError):
        checks.number(0.0, "x", above=0.0)
    with pytest.raises(ValueError):
        checks.number(1.0, "x", below=1.0)


def test_infinity_only_where_allowed():
    assert checks.number(math.inf, "q0", above=0.0, allow_inf=True) == math.inf
    with pytest.raises(ValueError, match=r"inf allowed"):
        checks.number(math.nan, "q0", above=0.0, allow_inf=True)
    with pytest.raises(ValueError):
        checks.positive(math.inf, "q0")


def test_integer_refuses_floats_and_bools_and_checks_the_range():
    assert checks.integer(np.int32(4), "blocks", at_least=1) == 4
    for bad in (2.0, True, "2"):
        with pytest.raises(TypeError, match="blocks must be an integer"):
            checks.integer(bad, "blocks")
    with pytest.raises(ValueError, match=r"blocks must be an integer >= 1; got 0"):
        checks.integer(0, "blocks", at_least=1)


def test_the_library_checks_speak_the_same_way():
    """Three rooms, one message: a shear cell's pressure, a Green's function's distance,
    a spectrum's sampling rate."""
    from basalseis.analysis import spectra
    from basalseis.scenes import shear_cell
    from basalseis.seismic import RayleighGreen

    with pytest.raises(ValueError, match=r"pressure must be a finite number > 0 Pa; got -1"):
        shear_cell(pressure=-1.0)
    with pytest.raises(ValueError, match=r"distance must be a finite number > 0 m; got 0"):
        RayleighGreen(distance=0.0)
    with pytest.raises(ValueError, match=r"sampling_rate must be a finite number > 0 Hz; got -5"):
        spectra.psd(np.ones(16), -5.0)


def test_force_series_reads_a_dataset_a_dataarray_and_an_array():
    x = np.sin(np.arange(64.0))
    ds = xr.Dataset({"force_y": ("time", x), "force_x": ("time", 2 * x)},
                    coords={"time": np.arange(64) / 1000.0})
    got, fs = records.force_series(ds, None)
    assert np.array_equal(got, x) and fs == pytest.approx(1000.0)
    got, fs = records.force_series(ds, None, component="x")
    assert np.array_equal(got, 2 * x)
    got, fs = records.force_series(ds["force_y"], None)
    assert fs == pytest.approx(1000.0)
    got, fs = records.force_series(x, 250.0)
    assert fs == 250.0
    with pytest.raises(ValueError, match="contradicts the record's time coordinate"):
        records.force_series(ds, 500.0)
    with pytest.raises(ValueError, match="component: the Dataset has no variable 'force_q'"):
        records.force_series(ds, None, component="force_q")
    with pytest.raises(ValueError, match="sampling_rate is required"):
        records.force_series(x, None)
    assert records.component_name("z") == "force_z" and records.component_letter("force_z") == "z"
