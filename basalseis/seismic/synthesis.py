"""Synthetic seismograms and station PSDs from basal forces.

A seismogram is the basal force convolved with a Green's function and an
instrument response (the seed's Eq. conv). In the frequency domain, with
F_c(f) = rfft(force_c) / fs the spectrum of force component c (N s) and
G_c(f) the Green's function's displacement transfer (m/N) for channel
``motion``,

    U(f) = sum_c G_c(f) F_c(f)                     ground displacement (m s),
    V(f) = 2 pi i f U(f),  A(f) = (2 pi i f)^2 U(f),
    C(f) = H(f) V(f)                               instrument output (counts s),

with H the velocity response (counts/(m/s), or V/(m/s) without a digitiser).

Conventions
-----------
* Forces are in N, on the axes of the run: ``force_x`` streamwise,
  ``force_y`` normal to the plate and positive pressing into the ground,
  ``force_z`` spanwise. A 1-D force is taken as ``force_y``.
* Static loads radiate nothing: each force component's mean is removed.
* PSDs are one-sided and Parseval-normalised as in :mod:`basalseis.analysis.spectra`,
  ``sum P(f_k) df = variance``; for uncorrelated force components the
  station PSD is ``sum_c |G_c|^2 S_c`` times ``(2 pi f)^2`` for velocity.
  Cross-spectra between force components are neglected by :func:`ground_psd`
  (they vanish when the components are independent); :func:`synthesize` keeps
  them, since it convolves the actual records.
* Units: m (``"DISP"``), m/s (``"VEL"``), m/s^2 (``"ACC"``), counts or the
  response's output unit (``"COUNTS"``).

Decimation
----------
The plate is sampled at about 100 kHz and a seismometer at 100-1000 Hz. The
convolution is done on the discrete Fourier grid of the whole record, where
the Green's function, the instrument and the anti-alias filter are all
multiplications, and the output is synthesised directly on the coarse grid:
the output record spans the same duration T = n / fs, its DFT bins are the
first ``n_out // 2 + 1`` bins of the input's (same spacing 1/T), and
``u = irfft(U * sampling_rate, n_out)``. This is exact band-limited
(Fourier) resampling. The anti-alias filter is zero-phase: flat (gain 1) up
to :data:`PASSBAND_FRACTION` = 0.8 of the output Nyquist frequency, then a
raised-cosine taper to 0 at Nyquist
(:func:`~basalseis.seismic.base.antialias_gain`), so nothing aliases and the
"usable band" is f <= 0.8 f_Nyquist. A real digitiser's causal FIR group
delay is not modelled. The ratio fs / sampling_rate must be a rational p / q
(e.g. 400 for 100 kHz -> 250 Hz); a periodic record is cut to a whole number
of p input samples, dropping less than one block.

By default (``periodic=True``) the record is taken as one period of a steady
flow: the convolution is circular, so the trace is stationary, has the
record's duration, and its PSD follows the forward model exactly. With
``periodic=False`` the flow starts at t = 0 and stops at the end of the
record; the record is zero-padded by ``coda`` seconds, so arrivals and
codas up to that long are not wrapped around. The default is the longer of
the record's own length and the Green's function's
:meth:`~basalseis.seismic.green.Green.last_arrival` in the output band (at
1 km a dispersive Rayleigh wave's velocity has all arrived 3.3 s after an
impulse).

References
----------
.. [1] Zrelak, P., Breard, E. C. P., & Dufek, J. Basal force fluctuations and
   granular rheology. *JGR: Earth Surface*, Eq. (conv) and Fig. SPGRM.
.. [2] Tsai, V. C., Minchew, B., Lamb, M. P., & Ampuero, J.-P. (2012). A
   physical model for seismic noise generation from sediment transport in
   rivers. *Geophysical Research Letters*, 39, L02404.
.. [3] Peterson, J. (1993). Observations and modeling of seismic background
   noise. U.S. Geological Survey Open-File Report 93-322.
.. [4] SEED Reference Manual v2.4, appendix A (channel naming), and FDSN
   Source Identifiers v1.0 (band codes).
.. [5] Oppenheim, A. V., & Schafer, R. W. (2010). *Discrete-Time Signal
   Processing* (3rd ed.), sections 4.6 (sampling-rate change) and 7.2
   (window design).
"""
from __future__ import annotations

import fractions
import numbers
import re
import warnings

import numpy as np
import scipy.fft
import xarray as xr

from .. import __version__, checks
from .._deprecation import renamed, sampling_rate_of
from ..analysis import records, spectra
from . import response as _response
from .base import PASSBAND_FRACTION, antialias_gain, response_end

__all__ = [
    "OUTPUTS",
    "PASSBAND_FRACTION",
    "GROUND_PSD_UNITS",
    "UNITS",
    "band_code",
    "channel_code",
    "synthesize",
    "inventory",
    "ground_psd",
    "detectability",
    "noise_models",
    "evolving_spectrogram",
]

#: Output quantities of :func:`synthesize` and :func:`ground_psd`.
OUTPUTS = ("DISP", "VEL", "ACC", "COUNTS")
#: UDUNITS strings of the outputs (COUNTS: the response's output unit).
UNITS = {"DISP": "m", "VEL": "m s-1", "ACC": "m s-2", "COUNTS": "count"}
#: UDUNITS strings of the one-sided PSDs of the outputs.
#: Units of a station's PSD per output (the force PSD's are ``spectra.PSD_UNITS``).
GROUND_PSD_UNITS = {"DISP": "m2 Hz-1", "VEL": "m2 s-2 Hz-1", "ACC": "m2 s-4 Hz-1", "COUNTS": "count2 Hz-1"}
_SEED_UNITS = {"DISP": "M", "VEL": "M/S", "ACC": "M/S**2"}
_DERIVATIVE = {"DISP": 0, "VEL": 1, "ACC": 2}
_MOTIONS = ("Z", "R", "T")
_COMPONENTS = ("x", "y", "z")
_BROADBAND_PERIOD = 10.0  # s: corner periods at or above it take the broadband band codes
_CODE_LIMITS = {"network": 2, "station": 5, "location": 2, "channel": 3}
_CODE_PATTERN = re.compile(r"^[A-Z0-9]*$")


# --------------------------------------------------------------------------
# Input handling
# --------------------------------------------------------------------------
def _component_of_name(name):
    """Component letter from a DataArray name such as 'force_x' or 'field_force_z'; None otherwise."""
    match = re.search(r"(?:^|_)force_([xyz])$", str(name or ""))
    return match.group(1) if match else None


def _forces(force, force_sampling_rate):
    """Any accepted force input as ``(x, fs, given)``.

    Returns
    -------
    x : numpy.ndarray, shape (3, n)
        Force components x, y, z (N), zero where not given.
    fs : float
        Sampling rate (Hz).
    given : tuple of str
        The component letters that were supplied.
    """
    if force_sampling_rate is not None:  # named as synthesize's argument, not the trace's sampling_rate
        force_sampling_rate = checks.positive(force_sampling_rate, "force_sampling_rate", "Hz")
    series = {}
    if isinstance(force, xr.Dataset):
        present = [c for c in _COMPONENTS if f"force_{c}" in force.data_vars]
        if not present:
            raise ValueError(f"force: the Dataset has none of force_x, force_y, force_z; it has "
                             f"{sorted(map(str, force.data_vars))}")
        for c in present:
            series[c], fs = records.force_series(force, force_sampling_rate, c, name="force")
    elif isinstance(force, xr.DataArray):
        if "component" in force.dims:
            if force.ndim != 2:
                raise ValueError(f"force: a DataArray with a component dimension must be (time, component); "
                                 f"got dims {force.dims}")
            labels = [str(c) for c in np.atleast_1d(force["component"].values)] if "component" in force.coords else []
            present = [c for c in _COMPONENTS if c in labels]
            if not present:
                raise ValueError(f"force: the DataArray's components {labels} include none of 'x', 'y', 'z'")
            for c in present:
                series[c], fs = records.force_series(force, force_sampling_rate, c, name="force")
        else:
            letter = _component_of_name(force.name) or "y"
            series[letter], fs = records.force_series(force, force_sampling_rate, name="force")
    else:
        arr = np.asarray(force)
        if arr.dtype.kind not in "iuf":
            raise TypeError(f"force must hold real numbers (N); got dtype {arr.dtype}")
        if force_sampling_rate is None:
            raise ValueError("force_sampling_rate is required (Hz, > 0) for a NumPy force array")
        if arr.ndim == 1:
            series["y"], fs = records.force_series(arr, force_sampling_rate, name="force")
        elif arr.ndim == 2 and arr.shape[1] == 3:
            for i, c in enumerate(_COMPONENTS):
                series[c], fs = records.force_series(arr[:, i], force_sampling_rate, name="force")
        else:
            hint = " (transpose it: force.T)" if arr.ndim == 2 and arr.shape[0] == 3 else ""
            raise ValueError(f"force must have shape (n,) for force_y or (n, 3) for force_x, force_y, force_z "
                             f"(N); got shape {arr.shape}{hint}")
    lengths = {c: r.size for c, r in series.items()}
    if len(set(lengths.values())) != 1:
        raise ValueError(f"force: the components differ in length {lengths}")
    n = next(iter(lengths.values()))
    x = np.zeros((3, n))
    for i, c in enumerate(_COMPONENTS):
        if c in series:
            x[i] = series[c]
    return x, fs, tuple(series)


def _check_green(green):
    """Check that ``green`` looks like a Green's function (transfer method, distance >= 0)."""
    if not callable(getattr(green, "transfer", None)):
        raise TypeError(f"green must be a Green's function with a transfer(frequency, motion) method "
                        f"(basalseis.seismic.green); got {type(green).__name__}")
    distance = getattr(green, "distance", None)
    if distance is not None and not (np.isfinite(distance) and distance >= 0):
        raise ValueError(f"green.distance must be a finite distance >= 0 m; got {distance!r}")


def _check_green_band(green, top, what):
    """Warn when a measured Green's function ends below the band asked for.

    An :class:`~basalseis.seismic.green.EmpiricalGreen` is known up to its
    trace's Nyquist frequency and is zero above it; a synthesis or PSD reaching
    higher would hold zeros there that are not the ground's.
    """
    rate = getattr(green, "sampling_rate", None)
    if rate is None or not np.isfinite(rate):
        return
    nyquist = 0.5 * float(rate)
    if top > nyquist * (1 + 1e-9):
        warnings.warn(f"green: the measured Green's function is sampled at {float(rate):g} Hz, so it is known "
                      f"to {nyquist:g} Hz only, but {what} reaches {top:g} Hz: above {nyquist:g} Hz the result "
                      f"is zero, not the ground's motion (measure the Green's function at a higher rate, or "
                      f"stay below {nyquist:g} Hz)", UserWarning, stacklevel=3)


def _check_stage_rates(resp, sampling_rate):
    """Warn when a response's decimation chain ends at another sampling rate than the trace's.

    The output rate is that of the last stage that records one: its input rate over its
    decimation factor. (A preset without a digitiser has no such stage.)"""
    rate = None
    for stage in resp.response_stages:
        given = getattr(stage, "decimation_input_sample_rate", None)
        if given is not None:
            rate = float(given) / float(getattr(stage, "decimation_factor", None) or 1)
    if rate is not None and abs(rate - sampling_rate) > 1e-9 * sampling_rate:
        warnings.warn(f"response: its decimation stages end at {rate:g} Hz, the trace is made at "
                      f"{sampling_rate:g} Hz; the attached response keeps its stages as given (build it "
                      f"with instrument_response(..., sampling_rate={sampling_rate:g}))", stacklevel=3)


def _last_arrival(green, max_frequency, min_frequency, derivative):
    """When the response has all arrived, s: ``green.last_arrival`` if it has one, else
    :func:`basalseis.seismic.green.response_end` from its transfer function."""
    method = getattr(green, "last_arrival", None)
    if callable(method):
        return float(method(max_frequency, min_frequency=min_frequency, derivative=derivative))
    return response_end(green, max_frequency, min_frequency, derivative)


def _transfer(green, frequency, motion):
    """Green's displacement transfer (m/N), shape (3, n_freq), zero at 0 Hz."""
    f = np.asarray(frequency, dtype=np.float64)
    out = np.zeros((3, f.size), dtype=np.complex128)
    positive = f > 0
    if np.any(positive):
        rows = np.asarray(green.transfer(f[positive], motion=motion))
        if rows.shape != (3, int(positive.sum())):
            raise ValueError(f"green.transfer(frequency, motion={motion!r}) must return shape (3, n_freq) = "
                             f"(3, {int(positive.sum())}); got {rows.shape}")
        if not np.all(np.isfinite(rows)):
            raise ValueError(f"green.transfer returned non-finite values for motion {motion!r}")
        out[:, positive] = rows
    return out


def _motions(components):
    if not isinstance(components, str) or not components or any(c not in _MOTIONS for c in components) \
            or len(set(components)) != len(components):
        raise ValueError(f"components must be a string of distinct letters from 'Z', 'R', 'T' (e.g. 'Z' or 'ZRT'); "
                         f"got {components!r}")
    return tuple(components)


def _output(output, response):
    if output not in OUTPUTS:
        raise ValueError(f"output must be one of {OUTPUTS}; got {output!r}")
    if output == "COUNTS" and response is None:
        raise ValueError("output='COUNTS' needs a response (a sensor preset name, Sensor, Response or Inventory)")
    return output


def _green_label(green):
    """Description of a Green's function for provenance: its repr, or its class, distance and azimuth."""
    if type(green).__repr__ is not object.__repr__:
        return repr(green)
    parts = []
    for key in ("distance", "azimuth"):
        value = getattr(green, key, None)
        if isinstance(value, numbers.Real):
            parts.append(f"{key}={float(value):g}")
    return f"{type(green).__name__}({', '.join(parts)})"


# --------------------------------------------------------------------------
# Channel codes
# --------------------------------------------------------------------------
def band_code(sampling_rate, corner_period=None):
    """SEED band code from the sampling rate and the sensor's corner period.

    Parameters
    ----------
    sampling_rate : float
        Samples per second (Hz), > 0.
    corner_period : float, optional
        Long-period corner of the sensor (s); None for ideal ground motion,
        which has no corner and takes the broadband codes.

    Returns
    -------
    str
        One letter: J (>= 5000 Hz), F/G (1000-5000), C/D (250-1000),
        H/E (80-250), B/S (10-80), each pair broadband (corner >= 10 s) /
        short period; M (1-10 Hz), L (1 Hz), V, U, W (0.001-1 Hz).

    References
    ----------
    .. [1] SEED Reference Manual v2.4, appendix A; FDSN Source Identifiers
       v1.0, "Band code".
    """
    sr = checks.positive(sampling_rate, "sampling_rate", "Hz")
    broadband = corner_period is None or float(corner_period) >= _BROADBAND_PERIOD
    for lower, wide, short in ((5000.0, "J", "J"), (1000.0, "F", "G"), (250.0, "C", "D"), (80.0, "H", "E"),
                               (10.0, "B", "S")):
        if sr >= lower:
            return wide if broadband else short
    if sr > 1.0 + 1e-9:
        return "M"
    if sr >= 1.0 - 1e-9:
        return "L"
    for lower, code in ((0.1, "V"), (0.01, "U"), (0.001, "W")):
        if sr >= lower:
            return code
    raise ValueError(f"sampling_rate {sr:g} Hz is below the band codes this module knows (>= 0.001 Hz)")


def _instrument(response):
    """``(instrument_code, corner_period_s, label, sensor_or_None)`` of a response argument."""
    if response is None:
        return "H", None, "none (ground motion)", None
    if isinstance(response, str) and response in _response.SENSORS:
        response = _response.SENSORS[response]
    if isinstance(response, _response.Sensor):
        return response.instrument_code, response.corner_period, response.name, response
    resp = _response.instrument_response(response)
    stages = resp.response_stages
    key = str(stages[0].description or "").split(":")[0] if stages else ""
    if key in _response.SENSORS:  # a preset's response, e.g. with a digitiser stage
        preset = _response.SENSORS[key]
        return preset.instrument_code, preset.corner_period, key, preset
    units = (resp.instrument_sensitivity.input_units or "").upper()
    code = "N" if units in ("M/S**2", "M/S/S", "M/(S**2)") else "H"
    low, _ = _response.passband(resp)
    return code, 1.0 / low, "user response", None


def channel_code(sampling_rate, response=None, motion="Z", output=None):
    """Three-letter SEED channel code: band, source (instrument), orientation.

    The code says what a trace *holds* (FDSN Source Identifiers v1.0,
    "Channel codes"): a trace of ideal ground motion -- ``output`` "DISP",
    "VEL" or "ACC", whatever sensor is named -- carries no instrument and
    takes the seismometer code of its observable equivalent (basalseis' choice:
    the document deprecates the synthetic code X and names no replacement):
    ``H`` for displacement or velocity, ``N``
    (accelerometer) for acceleration, with a broadband band code (no
    corner). Only the instrument's own output (``output`` "COUNTS" or None)
    takes the sensor's codes: ``P`` (geophone) or ``H`` (high-gain
    seismometer) for presets and responses built from them (recognised by
    their first stage's description), ``H`` or ``N`` for another response
    with a velocity or acceleration input, its corner period taken as 1 /
    (the lower -3 dB edge of its pass band).

    Parameters
    ----------
    sampling_rate : float
        Samples per second (Hz).
    response : str, Sensor, obspy Response or Inventory, optional
        The instrument; None for ideal ground motion.
    motion : {"Z", "R", "T"}
        Orientation (subsource) code: up, radial, transverse.
    output : {"DISP", "VEL", "ACC", "COUNTS"}, optional
        What the trace holds; None (default) is the instrument's output (the
        ground motion itself when ``response`` is None).

    Returns
    -------
    str
        E.g. ``"DPZ"`` for a 5 Hz geophone's counts at 250 Hz, ``"HHZ"`` for a
        120 s broadband at 100 Hz, ``"CHZ"`` for ground velocity at 250 Hz
        (with or without a sensor named) and ``"CNZ"`` for ground
        acceleration (CHANGELOG.md, 2026-12-21, for the codes of earlier
        versions).

    References
    ----------
    .. [1] SEED Reference Manual v2.4, appendix A.
    .. [2] FDSN Source Identifiers v1.0, "Channel codes": band codes, source
       codes of seismometers (H, L, M, N, P), the deprecated X and Y.
    """
    if motion not in _MOTIONS:
        raise ValueError(f"motion must be one of {_MOTIONS}; got {motion!r}")
    if output is not None and output not in OUTPUTS:
        raise ValueError(f"output must be one of {OUTPUTS} or None; got {output!r}")
    if output in _DERIVATIVE or response is None:
        source = "N" if output == "ACC" else "H"
        return band_code(sampling_rate, None) + source + motion
    instrument, corner, _, _ = _instrument(response)
    return band_code(sampling_rate, corner) + instrument + motion


def _check_codes(network, station, location, channel):
    """Validate SEED codes against miniSEED 2 limits (ObsPy would truncate silently)."""
    for name, value in (("network", network), ("station", station), ("location", location), ("channel", channel)):
        if not isinstance(value, str):
            raise TypeError(f"{name} code must be a str; got {value!r}")
        limit = _CODE_LIMITS[name]
        if len(value) > limit:
            raise ValueError(f"{name} code {value!r} has {len(value)} characters; miniSEED allows at most {limit}")
        if not _CODE_PATTERN.match(value):
            raise ValueError(f"{name} code {value!r} may hold only upper-case letters A-Z and digits 0-9")
    if not network or not station:
        raise ValueError("network and station codes must not be empty")
    if len(channel) != 3:
        raise ValueError(f"channel code {channel!r} must have exactly 3 characters")


# --------------------------------------------------------------------------
# Synthesis
# --------------------------------------------------------------------------
def _rate_ratio(fs, sr):
    """``(p, q)`` with fs / sr = p / q in lowest terms."""
    ratio = fractions.Fraction(fs).limit_denominator(10**6) / fractions.Fraction(sr).limit_denominator(10**6)
    ratio = ratio.limit_denominator(10**6)
    if abs(float(ratio) - fs / sr) > 1e-12 * fs / sr:
        raise ValueError(f"sampling_rate {sr:g} Hz: the ratio of source rate to sampling rate ({fs / sr!r}) is not "
                         "a ratio of integers below 1e6")
    return ratio.numerator, ratio.denominator


@renamed(sample_rate="force_sampling_rate")
def synthesize(force, force_sampling_rate, green, response=None, output="VEL", network="XX", station="BSL01",
               location="", sampling_rate=250.0, starttime=None, *, components="Z", periodic=True, coda=None):
    """Synthetic seismogram of a basal force record at a station.

    Parameters
    ----------
    force : array_like, xarray.DataArray or xarray.Dataset
        Basal force (N). A NumPy array of shape (n,) is ``force_y`` (normal,
        positive pressing into the ground); shape (n, 3) holds ``force_x``,
        ``force_y``, ``force_z``. A run Dataset (:func:`basalseis.simulate`)
        contributes whichever of ``force_x/y/z`` it has; a 1-D DataArray
        (e.g. :func:`basalseis.analysis.upscale.field_force`) is the component its name
        ends in (``..._force_x``), else ``force_y``; a DataArray with a
        ``component`` dimension gives x, y and z. Means are removed.
    force_sampling_rate : float or None
        Sampling rate of ``force`` (Hz), e.g. 100e3; None takes it from
        ``attrs["sampling_rate"]`` (``attrs["sample_rate"]`` in records of
        earlier releases) or a uniform ``time`` coordinate (s).  The old
        keyword ``sample_rate`` still works, with a ``DeprecationWarning``;
        ``sampling_rate`` is the trace's rate, as in ObsPy.
    green : basalseis.seismic.green.Green
        Path from the plate to the station: ``green.transfer(f, motion)``
        gives the displacement per unit force (m/N) for each component.
    response : str, Sensor, obspy Response or Inventory, optional
        Instrument (a key of :data:`basalseis.seismic.response.SENSORS`, or
        any :func:`~basalseis.seismic.response.instrument_response`
        input). It is applied, and names the channel, only for
        ``output="COUNTS"``; with a physical output it is recorded in
        ``stats.basalseis["sensor"]`` only.
    output : {"VEL", "DISP", "ACC", "COUNTS"}
        Ground velocity (m/s), displacement (m), acceleration (m/s^2), or the
        instrument's output (counts with a digitiser stage, V without).
        Physical outputs are true ground motion, free of the instrument.
    network, station, location : str
        SEED codes, at most 2, 5 and 2 upper-case letters or digits
        (validated: ObsPy truncates longer codes silently in miniSEED).
        Default ``XX`` (the FDSN test network), ``BSL01``, empty.
    sampling_rate : float
        Output sampling rate (Hz), the trace's ``stats.sampling_rate``, at
        most ``force_sampling_rate``; default 250 Hz,
        a nodal geophone's.
    starttime : obspy.UTCDateTime or str, optional
        Time of the first sample, which is the time of the first force
        sample; default 1970-01-01T00:00:00 (UTCDateTime(0)).
    components : str
        Channels to synthesise, from ``"Z"`` (up), ``"R"`` (radial) and
        ``"T"`` (transverse); default ``"Z"``.
    periodic : bool
        True (default): the record is one period of a steady flow (circular
        convolution, stationary output of the record's duration). False: the
        flow starts at 0 and stops at the end; the trace is ``coda`` longer.
    coda : float, optional
        With ``periodic=False``, zero padding after the record (s), >= 0;
        default the longer of the record's duration and
        ``green.last_arrival(sampling_rate / 2, 1 / record duration,
        derivative of the output)`` (or
        :func:`basalseis.seismic.green.response_end` for a Green's function
        without that method), an upper estimate of the time by which the
        response has arrived (a shorter ``coda`` warns: the late arrivals
        wrap onto the trace's start).

    Returns
    -------
    obspy.Stream
        One Trace per component, float64 data in the unit of ``output``,
        channel codes from :func:`channel_code` for what the trace holds
        (``DPZ`` for a 5 Hz geophone's ``"COUNTS"`` at 250 Hz; ``CHZ`` for
        ground displacement or velocity and ``CNZ`` for acceleration at 250 Hz,
        whatever sensor is named). ``stats.processing``
        records how the trace was made; ``stats.basalseis`` holds the output,
        units, Green's function and sensor; with ``"COUNTS"``
        ``stats.response`` holds the response, so ``st.remove_response()``
        works without an inventory. ``st.write("x.mseed", format="MSEED")``
        writes it (FLOAT64 encoding).

    Raises
    ------
    ValueError
        A force of the wrong shape, with NaNs or too short; ``sampling_rate``
        above the source rate or not a rational fraction of it; an unknown
        ``output`` or sensor (the known ones are listed); ``"COUNTS"`` without
        a response; or an over-long or ill-formed SEED code.

    Notes
    -----
    See the module docstring for the equations and the anti-alias and
    decimation scheme: the spectrum is multiplied by the Green's function,
    the instrument (``"COUNTS"``), a zero-phase anti-alias taper (flat to 0.8
    of the output Nyquist frequency) and synthesised on the output grid.

    References
    ----------
    .. [1] Zrelak, Breard & Dufek, *JGR: Earth Surface*, Eq. (conv).
    .. [2] SEED Reference Manual v2.4, appendix A (channel codes).
    """
    from obspy import Stream, Trace, UTCDateTime
    from obspy.core.util import AttribDict

    x, fs, given = _forces(force, force_sampling_rate)
    _check_green(green)
    motions = _motions(components)
    output = _output(output, response)
    sr = checks.positive(sampling_rate, "sampling_rate", "Hz")
    if sr > fs * (1 + 1e-12):
        raise ValueError(f"sampling_rate ({sr:g} Hz) must not exceed the force's sampling rate ({fs:g} Hz)")
    _check_green_band(green, PASSBAND_FRACTION * 0.5 * sr, f"the trace's pass band at sampling_rate={sr:g} Hz")
    _, _, sensor_label, _ = _instrument(response)
    codes = [channel_code(sr, response, m, output) for m in motions]
    for code in codes:
        _check_codes(network, station, location, code)
    start = UTCDateTime(0) if starttime is None else UTCDateTime(starttime)
    p, q = _rate_ratio(fs, sr)
    n = x.shape[1]
    if periodic:
        if coda is not None:
            raise ValueError("coda applies to periodic=False only")
        if n < p:
            raise ValueError(f"force: the record ({n} samples) is shorter than one resampling block of {p} samples "
                             f"({p / fs:g} s) for {fs:g} Hz -> {sr:g} Hz")
        n_in = (n // p) * p
        x = x[:, :n_in]
    else:
        # the band the trace resolves, for the output's derivative (counts: a velocity sensor)
        latest = _last_arrival(green, 0.5 * sr, min(fs / n, 0.25 * sr), _DERIVATIVE.get(output, 1))
        if coda is None:
            pad = max(n, int(np.ceil(latest * fs)))
        else:
            if isinstance(coda, (bool, np.bool_)) or not isinstance(coda, numbers.Real) or not (
                    np.isfinite(coda) and coda >= 0):
                raise ValueError(f"coda must be a finite duration >= 0 s; got {coda!r}")
            pad = int(round(float(coda) * fs))
            if pad < latest * fs:
                warnings.warn(f"coda ({float(coda):g} s) is shorter than the response's last arrival "
                              f"({latest:.3g} s, an upper estimate by green.last_arrival or response_end): arrivals after "
                              f"the trace's end wrap "
                              f"onto its start; pass coda >= {latest:.3g} or leave it at its default",
                              stacklevel=2)
        n_in = -(-(n + pad) // p) * p
    n_out = n_in // p * q
    if n_out < 8:
        raise ValueError(f"force: the record gives only {n_out} output samples at {sr:g} Hz; at least 8 are needed")
    x = x - x.mean(axis=1, keepdims=True)
    n_bins = n_out // 2 + 1
    spectrum = np.zeros((3, n_bins), dtype=np.complex128)
    for i, c in enumerate(_COMPONENTS):
        if c in given:
            spectrum[i] = scipy.fft.rfft(x[i], n=n_in)[:n_bins] / fs  # N s
    f = np.arange(n_bins) * (sr / n_out)
    gain = antialias_gain(f, sr)
    if output == "COUNTS":
        resp = _response.instrument_response(response)
        _check_stage_rates(resp, sr)
        gain = gain * _response.evaluate(resp, f, "DISP")  # counts per m
        out_units = resp.instrument_sensitivity.output_units
    else:
        resp = None
        gain = gain * (2j * np.pi * f) ** _DERIVATIVE[output]
        out_units = _SEED_UNITS[output]
    kept = "all" if not periodic else f"{n_in} of {n}"
    stream = Stream()
    for motion, code in zip(motions, codes):
        transfer = _transfer(green, f, motion)
        displacement = np.einsum("cf,cf->f", transfer, spectrum)  # m s
        data = scipy.fft.irfft(displacement * gain * sr, n=n_out)
        trace = Trace(data=np.ascontiguousarray(data, dtype=np.float64))
        stats = trace.stats
        stats.network, stats.station, stats.location, stats.channel = network, station, location, code
        stats.sampling_rate = sr
        stats.starttime = start
        stats.processing = [
            f"basalseis {__version__} synthesize: force components {','.join(given)} (N) at {fs:g} Hz, "
            f"{kept} samples, means removed",
            f"basalseis: {'circular' if periodic else 'zero-padded linear'} convolution with "
            f"{_green_label(green)}, motion {motion}, displacement transfer (m/N)",
            f"basalseis: zero-phase anti-alias taper flat to {PASSBAND_FRACTION:g} x Nyquist, Fourier resampling "
            f"{fs:g} Hz -> {sr:g} Hz",
            f"basalseis: output {output} ({out_units})"
            + (f", instrument response {sensor_label} applied" if output == "COUNTS" else ""),
        ]
        stats.basalseis = AttribDict({
            "output": output, "units": out_units, "green": _green_label(green), "sensor": sensor_label,
            "motion": motion, "force_sampling_rate": fs, "periodic": bool(periodic),
            "source_sample_rate": fs,  # the old name of force_sampling_rate; goes in a later release
            "azimuth": float(getattr(green, "azimuth", 0.0) or 0.0),
        })
        if resp is not None:
            stats.response = resp
        stream.append(trace)
    return stream


# --------------------------------------------------------------------------
# StationXML
# --------------------------------------------------------------------------
def _unit_response(units):
    """A flat, unit-gain response for data already in ground-motion units."""
    from obspy.core.inventory.response import InstrumentSensitivity, PolesZerosResponseStage, Response

    stage = PolesZerosResponseStage(
        stage_sequence_number=1, stage_gain=1.0, stage_gain_frequency=1.0, input_units=units, output_units=units,
        pz_transfer_function_type="LAPLACE (RADIANS/SECOND)", normalization_frequency=1.0, zeros=[], poles=[],
        normalization_factor=1.0, description="synthetic ground motion: identity")
    return Response(instrument_sensitivity=InstrumentSensitivity(value=1.0, frequency=1.0, input_units=units,
                                                                 output_units=units),
                    response_stages=[stage])


def inventory(stream, *, latitude=0.0, longitude=0.0, elevation=0.0, depth=0.0, flow_azimuth=0.0):
    """StationXML inventory matching a synthetic stream, marked as synthetic.

    Parameters
    ----------
    stream : obspy.Stream
        Output of :func:`synthesize`.
    latitude, longitude : float
        Station coordinates (degrees); default 0.
    elevation : float
        Station elevation (m); default 0.
    depth : float
        Sensor depth below the surface (m); default 0.
    flow_azimuth : float
        Geographic azimuth of the flow direction +x (degrees clockwise from
        north). The radial channel points along ``flow_azimuth +
        green.azimuth`` (the Green's azimuth is measured from +x towards +z,
        clockwise seen from above since y is up), the transverse channel
        90 degrees clockwise from it.

    Returns
    -------
    obspy.Inventory
        One network, station and channel per trace. A channel's response is
        the instrument's (``"COUNTS"`` traces) or a unit-gain identity in the
        trace's ground-motion unit, so ``remove_response`` is exact either
        way. Network, station and channel carry a comment saying the data are
        synthetic and how they were made (the trace's ``stats.processing``).

    Raises
    ------
    ValueError
        A stream that :func:`synthesize` did not make (no ``stats.basalseis``).

    References
    ----------
    .. [1] FDSN StationXML schema 1.2: ``Comment``, ``Channel`` (azimuth
       clockwise from north, dip -90 for up) and ``Response``.
    """
    from obspy import Inventory
    from obspy.core.inventory import Channel, Comment, Network, Site, Station

    networks = {}
    for trace in stream:
        info = trace.stats.get("basalseis")
        if info is None:
            raise ValueError(f"stream: trace {trace.id} has no stats.basalseis; pass a stream made by synthesize")
        _check_codes(trace.stats.network, trace.stats.station, trace.stats.location, trace.stats.channel)
        how = "; ".join(trace.stats.get("processing", []))
        note = (f"SYNTHETIC DATA, not a recording: made by basalseis {__version__} from a granular-flow (DEM) "
                f"basal force. {how}")
        net = networks.get(trace.stats.network)
        if net is None:
            net = Network(code=trace.stats.network, description="basalseis synthetic seismograms",
                          comments=[Comment(value="Synthetic data made by basalseis; not a recording.")])
            networks[trace.stats.network] = net
        sta = next((s for s in net.stations if s.code == trace.stats.station), None)
        if sta is None:
            sta = Station(code=trace.stats.station, latitude=latitude, longitude=longitude, elevation=elevation,
                          site=Site(name="basalseis synthetic station"), creation_date=trace.stats.starttime,
                          start_date=trace.stats.starttime,
                          comments=[Comment(value=f"Synthetic station at {info['green']} from the flow.")])
            net.stations.append(sta)
        motion = info["motion"]
        radial = (float(flow_azimuth) + info["azimuth"]) % 360.0
        azimuth, dip = {"Z": (0.0, -90.0), "R": (radial, 0.0), "T": ((radial + 90.0) % 360.0, 0.0)}[motion]
        resp = trace.stats.response if "response" in trace.stats else _unit_response(info["units"])
        sta.channels.append(Channel(
            code=trace.stats.channel, location_code=trace.stats.location, latitude=latitude, longitude=longitude,
            elevation=elevation, depth=depth, azimuth=azimuth, dip=dip, sample_rate=trace.stats.sampling_rate,
            start_date=trace.stats.starttime, end_date=trace.stats.endtime, response=resp,
            comments=[Comment(value=note)], types=["GEOPHYSICAL"]))
    return Inventory(networks=list(networks.values()), source=f"basalseis {__version__}")


# --------------------------------------------------------------------------
# PSD forward model
# --------------------------------------------------------------------------
def _force_psd(frequency, force_psd, name="force_psd", unit="N^2/Hz", axes="x, y, z"):
    """Frequencies (Hz) and force PSDs (3, n_f) in ``unit``, validated; ``name`` and ``axes`` for messages."""
    f = np.asarray(frequency.values if isinstance(frequency, xr.DataArray) else frequency, dtype=np.float64)
    if f.ndim != 1 or f.size == 0 or not np.all(np.isfinite(f)) or np.any(f < 0):
        raise ValueError("f must be a non-empty 1-D array of frequencies >= 0 (Hz)")
    s = np.asarray(force_psd.values if isinstance(force_psd, xr.DataArray) else force_psd)
    if s.dtype.kind not in "iuf":
        raise TypeError(f"{name} must hold real numbers ({unit}); got dtype {s.dtype}")
    s = s.astype(np.float64)
    if s.shape == f.shape:
        s = np.stack([np.zeros_like(s), s, np.zeros_like(s)])
    elif s.shape != (3, f.size):
        raise ValueError(f"{name} must have shape (n_f,) for force_y or (3, n_f) for {axes}, with n_f = "
                         f"{f.size} ({unit}); got {s.shape}")
    if not np.all(np.isfinite(s)) or np.any(s < 0):
        raise ValueError(f"{name} must be finite and >= 0 ({unit})")
    return f, s


def ground_psd(f, force_psd, green, response=None, output="VEL", *, motion="Z"):
    r"""Station PSD from a force PSD, without time series (the PSD forward model).

    .. math:: S_u(f) = \sum_c |G_c(f)|^2 S_{F_c}(f), \quad
       S_v = (2\pi f)^2 S_u, \quad S_a = (2\pi f)^4 S_u, \quad
       S_{counts} = |H_v(f)|^2 S_v,

    the force components taken as uncorrelated. For a Tsai et al. (2012)
    Rayleigh Green's function this is their :math:`(2\pi f)^2 |G|^2 S_F`.

    Parameters
    ----------
    f : array_like, shape (n_f,)
        Frequencies (Hz), >= 0.
    force_psd : array_like, shape (n_f,) or (3, n_f)
        One-sided force PSD (N^2/Hz), normalised as
        :func:`basalseis.analysis.spectra.psd`: of ``force_y`` alone, or of
        ``force_x``, ``force_y``, ``force_z``. Scale a plate's PSD to a
        footprint with :func:`basalseis.analysis.upscale.scale_psd` first.
    green : basalseis.seismic.green.Green
        Path to the station (m/N).
    response : str, Sensor, obspy Response or Inventory, optional
        Instrument, used for ``output="COUNTS"`` only.
    output : {"VEL", "DISP", "ACC", "COUNTS"}
        Station quantity.
    motion : {"Z", "R", "T"}
        Channel.

    Returns
    -------
    numpy.ndarray, shape (n_f,)
        One-sided PSD in m^2/Hz (``"DISP"``), (m/s)^2/Hz (``"VEL"``),
        (m/s^2)^2/Hz (``"ACC"``) or counts^2/Hz (``"COUNTS"``); 0 at 0 Hz. The
        PSD of a trace from :func:`synthesize`, estimated with
        :func:`basalseis.analysis.spectra.psd`, converges to it below 0.8 Nyquist.

    References
    ----------
    .. [1] Tsai et al. (2012), *GRL* 39, L02404, Eq. (3)-(5).
    """
    freq, s = _force_psd(f, force_psd)
    _check_green(green)
    _check_green_band(green, float(np.max(freq)), "the frequency grid")
    output = _output(output, response)
    if motion not in _MOTIONS:
        raise ValueError(f"motion must be one of {_MOTIONS}; got {motion!r}")
    transfer = _transfer(green, freq, motion)
    displacement = np.einsum("cf,cf->f", np.abs(transfer) ** 2, s)
    omega2 = (2.0 * np.pi * freq) ** 2
    if output == "COUNTS":
        return displacement * np.abs(_response.evaluate(response, freq, "DISP")) ** 2
    return displacement * omega2 ** _DERIVATIVE[output]


def noise_models(frequency, *, extrapolate=True):
    """Peterson (1993) low- and high-noise models on a frequency grid.

    Parameters
    ----------
    frequency : array_like
        Frequencies (Hz), > 0.
    extrapolate : bool
        The models are defined for periods 0.1-100 000 s (f <= 10 Hz). True
        (default) holds their 0.1 s values above 10 Hz (a flat acceleration
        PSD, an assumption: site noise at high frequency is very site
        dependent); False gives NaN there. Below 1e-5 Hz: NaN.

    Returns
    -------
    nlnm, nhnm : numpy.ndarray
        One-sided acceleration PSD (dB re 1 (m/s^2)^2/Hz), linear in log
        period between the tabulated points (ObsPy's tables).

    References
    ----------
    .. [1] Peterson, J. (1993). Observations and modeling of seismic
       background noise. USGS Open-File Report 93-322.
    """
    from obspy.signal.spectral_estimation import get_nhnm, get_nlnm

    f = np.asarray(frequency, dtype=np.float64)
    if not np.all(np.isfinite(f)) or np.any(f <= 0):
        raise ValueError("frequency must be finite and > 0 (Hz)")
    period = 1.0 / f
    out = []
    for table in (get_nlnm(), get_nhnm()):
        order = np.argsort(table[0])
        log_t, db = np.log10(table[0][order]), table[1][order]
        value = np.interp(np.log10(period), log_t, db, left=np.nan, right=np.nan)
        if extrapolate:
            value = np.where(period < 10.0 ** log_t[0], db[0], value)
        out.append(value)
    return out[0], out[1]


def detectability(f, force_psd, green, sensor="geophone-5hz", *, sampling_rate=None, motion="Z",
                  band_fraction=2.0**-0.5, extrapolate_noise=True):
    """Can a sensor see this flow? The station PSD against Peterson's noise models in the sensor's band.

    The ground-acceleration PSD from :func:`ground_psd` is compared, frequency
    by frequency, with the Peterson (1993) new low- and high-noise models
    (NLNM, NHNM). A frequency counts as detectable when it lies inside the
    sensor's usable band and the signal exceeds the noise model. The band runs
    from where the velocity response first reaches ``band_fraction`` of its
    sensitivity (a geophone's natural frequency for the default -3 dB at
    h = 0.707) to the anti-alias pass band, 0.8 of the Nyquist frequency of
    ``sampling_rate``. Instrument self-noise is not modelled, so below the
    band edge the verdict is "not in band" rather than "below noise".

    Parameters
    ----------
    f : array_like, shape (n_f,)
        Frequencies (Hz); 0 Hz is dropped.
    force_psd : array_like, shape (n_f,) or (3, n_f)
        One-sided force PSD (N^2/Hz) of the footprint (see :func:`ground_psd`).
    green : basalseis.seismic.green.Green
        Path to the station (m/N).
    sensor : str, Sensor, obspy Response or Inventory
        Instrument; default the 5 Hz nodal geophone.
    sampling_rate : float, optional
        Sampling rate (Hz); default the preset's (250 Hz for a geophone),
        250 Hz for other responses.
    motion : {"Z", "R", "T"}
        Channel.
    band_fraction : float
        Response level, relative to the sensitivity, that bounds the band.
    extrapolate_noise : bool
        Hold the noise models flat above 10 Hz (see :func:`noise_models`).

    Returns
    -------
    xarray.Dataset, dim "frequency"
        ``signal_psd`` (m2 s-4 Hz-1) and ``signal_db`` (dB re 1 (m/s^2)^2/Hz),
        ``nlnm_db`` and ``nhnm_db`` (same unit), ``relative_response_db``
        (|H| / sensitivity, dB), ``in_band``, ``above_nlnm``,
        ``above_nhnm`` (1 where in band and above that model, else 0) and
        ``snr_nhnm_db``. Attributes: ``band_low``, ``band_high`` (Hz),
        ``detectable_nlnm``, ``detectable_nhnm`` (1 if any frequency is),
        ``max_snr_nhnm_db`` (dB, in band), ``sensor``, ``green`` and ``history``.

    References
    ----------
    .. [1] Peterson (1993), USGS Open-File Report 93-322.
    .. [2] Zrelak, Breard & Dufek, *JGR: Earth Surface*, section "Towards
       real-scaled geophysical flows": whether 5 Hz nodes can detect flows
       at I < 1e-2.
    """
    freq, s = _force_psd(f, force_psd)
    keep = freq > 0
    freq, s = freq[keep], s[:, keep]
    if freq.size == 0:
        raise ValueError("f has no positive frequency (Hz)")
    _, _, label, preset = _instrument(sensor)
    resp = _response.instrument_response(sensor)
    if sampling_rate is None:
        sampling_rate = preset.sampling_rate if preset is not None else 250.0
    sr = checks.positive(sampling_rate, "sampling_rate", "Hz")
    low, _ = _response.passband(resp, fraction=band_fraction)
    high = PASSBAND_FRACTION * 0.5 * sr
    acc = ground_psd(freq, s, green, output="ACC", motion=motion)
    with np.errstate(divide="ignore"):
        signal_db = 10.0 * np.log10(acc)
    nlnm, nhnm = noise_models(freq, extrapolate=extrapolate_noise)
    relative = np.abs(_response.evaluate(resp, freq, "VEL")) / resp.instrument_sensitivity.value
    in_band = (freq >= low) & (freq <= high)
    with np.errstate(invalid="ignore"):
        above_low = in_band & (signal_db > nlnm)
        above_high = in_band & (signal_db > nhnm)
        snr = signal_db - nhnm
    snr_in_band = snr[in_band & np.isfinite(snr)]
    coords = {"frequency": ("frequency", freq, {"units": "Hz", "long_name": "frequency"})}
    db_unit = "dB re 1 (m/s^2)^2/Hz"

    def var(values, units, long_name):
        return ("frequency", values, {"units": units, "long_name": long_name})

    return xr.Dataset(
        {
            "signal_psd": var(acc, "m2 s-4 Hz-1", f"ground acceleration PSD, {motion} channel"),
            "signal_db": var(signal_db, db_unit, f"ground acceleration PSD, {motion} channel"),
            "nlnm_db": var(nlnm, db_unit, "Peterson new low noise model"),
            "nhnm_db": var(nhnm, db_unit, "Peterson new high noise model"),
            "relative_response_db": var(20.0 * np.log10(np.maximum(relative, 1e-300)), "dB",
                                        "sensor velocity response relative to its sensitivity"),
            "in_band": var(in_band.astype(np.int8), "1", "inside the sensor's usable band"),
            "above_nlnm": var(above_low.astype(np.int8), "1", "in band and above the NLNM"),
            "above_nhnm": var(above_high.astype(np.int8), "1", "in band and above the NHNM"),
            "snr_nhnm_db": var(snr, "dB", "signal minus NHNM"),
        },
        coords=coords,
        attrs={
            "sensor": label,
            "green": _green_label(green),
            "motion": motion,
            "sampling_rate": sr,
            "band_low": low,
            "band_high": high,
            "band_fraction": float(band_fraction),
            "detectable_nlnm": int(above_low.any()),
            "detectable_nhnm": int(above_high.any()),
            "max_snr_nhnm_db": float(snr_in_band.max()) if snr_in_band.size else float("nan"),
            "noise_extrapolated_above_hz": 10.0 if extrapolate_noise else float("nan"),
            "history": f"basalseis {__version__} seismic.detectability: ground_psd vs Peterson (1993) NLNM/NHNM",
        },
    )


# --------------------------------------------------------------------------
# Evolving-flow spectrogram (seed Fig. SPGRM c)
# --------------------------------------------------------------------------
def evolving_spectrogram(runs, footprint_area=4.0, *, green=None, response=None, output="VEL", motion="Z",
                         segment_duration=None, component="force_y"):
    """The seed's idealised evolving flow: steady runs at increasing I, stacked in time.

    Each run's spectrogram (:func:`basalseis.analysis.spectra.spectrogram`) is
    scaled from its plate to ``footprint_area`` (seed Eq. P_sc,
    :func:`basalseis.analysis.upscale.scale_psd`), optionally carried to a station with
    :func:`ground_psd`, and the runs are laid end to end in order of
    increasing inertial number. Every column is a steady flow: the "time"
    axis is a sequence of states, not a transient.

    Parameters
    ----------
    runs : sequence of xarray.Dataset
        Run Datasets with the ``component`` force (N) and attrs
        ``sampling_rate`` (Hz, the same for all), ``plate_area`` (m^2) and
        ``inertial_number``.
    footprint_area : float
        Footprint A_p (m^2), > 0; default 4 m^2, the seed's.
    green : basalseis.seismic.green.Green, optional
        With it, the columns are station PSDs (``output``, ``motion``); the
        plate-normal force is taken as the only component.
    response, output, motion
        As in :func:`ground_psd`.
    segment_duration : float, optional
        Segment length (s); default one eighth of the shortest run.
    component : str
        Force variable; default ``"force_y"``.

    Returns
    -------
    xarray.DataArray, dims ("frequency", "time")
        One-sided PSD in N^2/Hz (no ``green``) or the station unit of
        ``output``. ``time`` (s) runs through the runs end to end;
        coordinates ``inertial_number`` and ``run`` (index in ``runs``) along
        it. A run with I <= 0.26 violates the uncorrelated-forcing assumption
        of the scaling (:func:`~basalseis.analysis.upscale.forcing_assumption`);
        one :class:`~basalseis.analysis.upscale.UncorrelatedForcingWarning`
        names them and ``attrs["uncorrelated_forcing_assumption"]`` says so.

    References
    ----------
    .. [1] Zrelak, Breard & Dufek, *JGR: Earth Surface*, Fig. SPGRM(c), Eq. (P_sc).
    """
    from ..analysis import upscale

    if isinstance(runs, xr.Dataset) or not all(isinstance(r, xr.Dataset) for r in runs) or len(runs) == 0:
        raise TypeError("runs must be a non-empty sequence of run xarray Datasets")
    area = upscale._area(footprint_area, "footprint_area")
    missing = [i for i, r in enumerate(runs) if "inertial_number" not in r.attrs or "plate_area" not in r.attrs]
    if missing:
        raise ValueError(f"runs {missing} lack attrs['inertial_number'] or attrs['plate_area'] (m^2)")
    rates = {float(sampling_rate_of(r.attrs, float("nan"))) for r in runs}
    if len(rates) != 1 or not np.isfinite(next(iter(rates))):
        raise ValueError(f"runs must share attrs['sampling_rate'] (Hz); got {sorted(rates)}")
    fs = next(iter(rates))
    if segment_duration is None:
        segment_duration = min(r.sizes["time"] for r in runs) / fs / 8.0
    order = sorted(range(len(runs)), key=lambda i: float(runs[i].attrs["inertial_number"]))
    columns, times, inertia, index = [], [], [], []
    offset = 0.0
    violated = []
    for i in order:
        run = runs[i]
        spec = spectra.spectrogram(run, segment_duration=segment_duration, component=component)
        ratio = area / float(run.attrs["plate_area"])
        value = np.asarray(spec.values) * ratio
        if upscale.assumption_status(float(run.attrs["inertial_number"])) == "violated":
            violated.append(i)
        t = np.asarray(spec["time"].values)
        t = t - t[0] + spec.attrs["segment_duration"] / 2.0
        columns.append(value)
        times.append(t + offset)
        inertia.append(np.full(t.size, float(run.attrs["inertial_number"])))
        index.append(np.full(t.size, i))
        offset += run.sizes["time"] / fs
        freq = np.asarray(spec["frequency"].values)
    values = np.concatenate(columns, axis=1)
    units, long_name = spectra.PSD_UNITS, f"power spectral density of {records.component_name(component)}"
    if green is not None:
        transfer_scale = ground_psd(freq, np.ones_like(freq), green, response=response, output=output, motion=motion)
        values = values * transfer_scale[:, None]
        units = GROUND_PSD_UNITS[output]
        long_name = f"ground {output.lower()} PSD, {motion} channel"
    if violated:
        warnings.warn(upscale.UncorrelatedForcingWarning(
            f"runs {violated} have inertial numbers at or below {upscale.CORRELATED_UP_TO_INERTIAL_NUMBER}, where "
            "the plates measure basal forces correlated in space, so the area scaling to the footprint (Eq. P_sc) "
            f"assumes an independence they lack: {upscale.MEASURED_UNDERESTIMATE} (docs/validation/upscaling.md)"),
            stacklevel=2)
    return xr.DataArray(
        values,
        dims=("frequency", "time"),
        coords={
            "frequency": ("frequency", freq, {"units": "Hz", "long_name": "frequency"}),
            "time": ("time", np.concatenate(times), {"units": "s", "long_name": "idealised flow time"}),
            "inertial_number": ("time", np.concatenate(inertia), {"units": "1", "long_name": "inertial number"}),
            "run": ("time", np.concatenate(index), {"units": "1", "long_name": "run index"}),
        },
        name="evolving_psd",
        attrs={
            "units": units,
            "long_name": long_name,
            "footprint_area": area,
            "segment_duration": float(segment_duration),
            "uncorrelated_forcing_assumption": "violated" if violated else "unmeasured",
            "history": (f"basalseis {__version__} seismic.evolving_spectrogram: steady runs sorted by I, PSD x "
                        f"footprint/plate area (Eq. P_sc)" + (f", through {_green_label(green)}" if green else "")),
        },
    )


def __getattr__(name):
    if name == "PSD_UNITS":  # the old name of GROUND_PSD_UNITS, for one release
        from .._deprecation import warn_renamed

        warn_renamed("basalseis.seismic.synthesis", "PSD_UNITS", "GROUND_PSD_UNITS", stacklevel=2)
        return GROUND_PSD_UNITS
    raise AttributeError(f"module 'basalseis.seismic.synthesis' has no attribute {name!r}")
