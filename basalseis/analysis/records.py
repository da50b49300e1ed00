"""The record as input: a force series and its sampling rate from whatever the user holds.

Every analysis function of basalseis takes a force record in any of the forms
a user has at hand and turns it into ``(x, sampling_rate)`` here:

* a run :class:`xarray.Dataset` (``basalseis.simulate``'s output, or a netCDF
  record opened with xarray), with ``component=`` choosing the variable
  (``"force_y"``, or the letter ``"y"``);
* an :class:`xarray.DataArray`, with a ``component`` dimension or without;
* a plain 1-D array, with the sampling rate given.

The sampling rate comes from the argument, else the ``sampling_rate`` attribute
(or ``sample_rate``, its old name, in records written by earlier releases),
else a uniform ``time`` coordinate (:func:`sampling_rate_of` reads the
attribute of either name); an explicit rate must agree with the
coordinate (1e-6 relative).  The series must be 1-D, real, finite and at
least 4 samples long; each failure is a ``TypeError`` or ``ValueError`` that
names the parameter.
"""
import numbers

import numpy as np
import xarray as xr

from .. import checks
from .._deprecation import renamed, sampling_rate_of

__all__ = ["force_series", "component_name", "component_letter", "sampling_rate_of", "sampling_rate_from_time"]


def component_name(component):
    """Variable name for ``component`` ("y" -> "force_y"; names pass through)."""
    if not isinstance(component, str):
        raise TypeError(f"component must be a str such as 'force_y' or 'y'; got {component!r}")
    if component in ("x", "y", "z"):
        return f"force_{component}"
    return component


def component_letter(component):
    """Component letter for ``component`` ("force_y" -> "y")."""
    name = component_name(component)
    if name.startswith("force_") and name[6:] in ("x", "y", "z"):
        return name[6:]
    return name


def sampling_rate_from_time(da):
    """Sampling rate (Hz) from a uniform ``time`` coordinate, or None."""
    if "time" not in da.coords or da["time"].size < 2:
        return None
    t = np.asarray(da["time"].values)
    if t.dtype.kind in "mM":  # datetime64 or timedelta64
        dt = np.diff(t) / np.timedelta64(1, "s")
    elif t.dtype.kind in "iuf":
        dt = np.diff(t.astype(np.float64))
    else:
        return None
    step = float(np.median(dt))
    if not np.isfinite(step) or step <= 0 or np.max(np.abs(dt - step)) > 1e-6 * step:
        return None
    return dt.size / float(np.sum(dt))  # the mean step rounds least


def _check_rate_against_time(sampling_rate, da):
    """An explicit ``sampling_rate`` must agree with a uniform time coordinate (1e-6 relative)."""
    from_time = sampling_rate_from_time(da)
    if from_time is None or isinstance(sampling_rate, (bool, np.bool_)) or not isinstance(sampling_rate, numbers.Real):
        return
    if abs(float(sampling_rate) - from_time) > 1e-6 * from_time:
        raise ValueError(f"sampling_rate={sampling_rate!r} Hz contradicts the record's time coordinate "
                         f"({from_time:.9g} Hz); leave sampling_rate out to use the coordinate's, or fix one of "
                         f"them")


def _as_array(data, name):
    """Validate a 1-D, finite, real series and return it as float64."""
    arr = np.asarray(data)
    if arr.dtype.kind not in "iuf":
        raise TypeError(f"{name} must hold real numbers (force in N); got dtype {arr.dtype}")
    if arr.ndim != 1:
        raise ValueError(
            f"{name} must be one-dimensional (a single time series); got shape {arr.shape}. "
            "Pass a run Dataset whole and choose the variable with component=."
        )
    if arr.size < 4:
        raise ValueError(f"{name} must have at least 4 samples; got {arr.size}")
    finite = np.isfinite(arr)
    if not finite.all():
        raise ValueError(
            f"{name} contains {arr.size - int(finite.sum())} NaN or infinite values; "
            "spectra need a complete, finite record"
        )
    return arr.astype(np.float64, copy=False)


@renamed(sample_rate="sampling_rate")
def force_series(force, sampling_rate, component="force_y", name="force"):
    """Turn any accepted input into ``(x, fs)``.

    Parameters
    ----------
    force : array_like, xarray.DataArray or xarray.Dataset
        Force record (N).
    sampling_rate : float or None
        Sampling rate (Hz); None takes it from the xarray metadata
        (``attrs["sampling_rate"]``, or the old ``attrs["sample_rate"]``, or a
        uniform ``time`` coordinate).
    component : str
        Dataset variable (or DataArray ``component`` label) to use.
    name : str
        Parameter name used in error messages.

    Returns
    -------
    x : numpy.ndarray of float64, shape (n,)
        The force samples (N).
    fs : float
        Sampling rate (Hz).
    """
    if isinstance(force, xr.Dataset):
        var = component_name(component)
        if var not in force.data_vars:
            raise ValueError(
                f"component: the Dataset has no variable {var!r}; "
                f"it has {sorted(map(str, force.data_vars))}"
            )
        da = force[var]
        if sampling_rate is None:
            sampling_rate = sampling_rate_of(force.attrs)
            if sampling_rate is None:
                sampling_rate = sampling_rate_from_time(da)
        else:
            _check_rate_against_time(sampling_rate, da)
        data = da.values
    elif isinstance(force, xr.DataArray):
        da = force
        if "component" in da.dims:
            letter = component_letter(component)
            labels = [str(c) for c in np.atleast_1d(da["component"].values)] if "component" in da.coords else []
            if letter not in labels:
                raise ValueError(f"component: {letter!r} is not among the DataArray's components {labels}")
            da = da.sel(component=letter)
        if sampling_rate is None:
            sampling_rate = sampling_rate_of(force.attrs)
            if sampling_rate is None:
                sampling_rate = sampling_rate_from_time(da)
        else:
            _check_rate_against_time(sampling_rate, da)
        data = da.values
    else:
        data = force
    if sampling_rate is None:
        raise ValueError(
            "sampling_rate is required (Hz, > 0): it was not given and could not be read "
            "from attrs['sampling_rate'] (or the old attrs['sample_rate']) or a uniform 'time' coordinate"
        )
    fs = checks.positive(sampling_rate, "sampling_rate", "Hz")
    return _as_array(data, name), fs
