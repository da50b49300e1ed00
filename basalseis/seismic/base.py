"""The common interface of the Green's functions and the pieces they share.

Every Green's function of :mod:`basalseis.seismic.green` (the public module,
which re-exports everything here and describes the conventions: force rows,
channel signs, numpy's Fourier sign) derives from :class:`Green`. This module
sits below all the others of :mod:`basalseis.seismic`, so that the Green's
functions and the synthesis can share it without importing one another:

* :class:`Green` -- the abstract base class: ``transfer``, ``first_arrival``,
  ``last_arrival`` and ``impulse_response``.
* :func:`response_end` -- when an impulse's response has arrived, from any
  transfer function (the padding of a transient synthesis).
* :func:`antialias_gain` -- the zero-phase anti-alias gain of
  :func:`basalseis.seismic.synthesize`, which :func:`response_end` applies
  too, so that both see the same band.
* Argument checks of frequency arrays and motion letters (``_frequency``,
  ``_motion``; numbers are checked by :mod:`basalseis.checks`) and the
  discrete-time Fourier transform ``_dtft``.
"""
from __future__ import annotations

import abc
import math
import numbers
import warnings

import numpy as np
import scipy.signal
from .. import checks

__all__ = [
    "MOTIONS",
    "ARRIVAL_ENERGY_FRACTION",
    "PASSBAND_FRACTION",
    "antialias_gain",
    "response_end",
    "Green",
]

#: Station channels: vertical (up), radial (away from the source), transverse.
MOTIONS = ("Z", "R", "T")

#: Fraction of a response's energy that may arrive before ``first_arrival``
#: where that time is defined by an energy criterion.
ARRIVAL_ENERGY_FRACTION = 1e-6

#: Fraction of the output Nyquist frequency up to which the anti-alias filter is flat.
PASSBAND_FRACTION = 0.8


# --------------------------------------------------------------------------
# Input handling
# --------------------------------------------------------------------------
def _frequency(frequency):
    """Frequencies (Hz) as a 1-D float array, checked finite and >= 0."""
    try:
        f = np.asarray(frequency, dtype=np.float64)
    except (TypeError, ValueError):
        raise TypeError(f"frequency must be an array of real numbers in Hz; got {frequency!r}") from None
    if f.ndim > 1:
        raise ValueError(f"frequency must be a scalar or a 1-D array in Hz; got shape {f.shape}")
    f = np.atleast_1d(f)
    if f.size and not (np.all(np.isfinite(f)) and f.min() >= 0.0):
        raise ValueError(f"frequency must be finite and >= 0 Hz; got values from {np.nanmin(f):g} to {np.nanmax(f):g}")
    return f


def _motion(motion):
    """Check that ``motion`` is one of :data:`MOTIONS`."""
    if not isinstance(motion, str):
        raise TypeError(f"motion must be one of {MOTIONS} (a str); got {motion!r}")
    if motion not in MOTIONS:
        raise ValueError(f"motion must be one of {MOTIONS} ('Z' up, 'R' radial, 'T' transverse); got {motion!r}")
    return motion


def _dtft(samples, dt, frequency):
    """Discrete-time Fourier transform ``sum_n x_n exp(-2 pi i f n dt)``.

    Parameters
    ----------
    samples : numpy.ndarray
        Sequence x_n, shape (n,) or (rows, n).
    dt : float
        Sample interval, s.
    frequency : numpy.ndarray
        Frequencies, Hz, shape (m,).

    Returns
    -------
    numpy.ndarray
        Complex, shape (m,) or (rows, m), in the units of ``samples``.

    Notes
    -----
    A uniform grid f_k = f_0 + k df (the usual case: the bins of an FFT) is
    done with the chirp z-transform in O((n + m) log(n + m)) operations; other
    frequencies by the direct sum, in blocks.
    """
    x = np.asarray(samples)
    f = np.asarray(frequency, dtype=np.float64)
    if f.size == 0:
        return np.zeros(x.shape[:-1] + (0,), dtype=np.complex128)
    if f.size >= 3:
        step = np.diff(f)
        uniform = step[0] > 0 and np.allclose(step, step[0], rtol=1e-9, atol=0.0)
    else:
        uniform = False
    if uniform:
        w = np.exp(-2j * np.pi * step[0] * dt)
        a = np.exp(2j * np.pi * f[0] * dt)
        return scipy.signal.czt(x, m=f.size, w=w, a=a, axis=-1)
    out = np.empty(x.shape[:-1] + (f.size,), dtype=np.complex128)
    n = np.arange(x.shape[-1])
    block = max(1, 2 ** 22 // max(1, x.shape[-1]))
    for start in range(0, f.size, block):
        phase = np.exp(-2j * np.pi * dt * np.outer(n, f[start:start + block]))
        out[..., start:start + block] = x @ phase
    return out


# --------------------------------------------------------------------------
# The common interface
# --------------------------------------------------------------------------
def antialias_gain(frequency, sampling_rate):
    """Zero-phase anti-alias gain of a trace sampled at ``sampling_rate``.

    The filter of :func:`basalseis.seismic.synthesize`: gain 1 up to
    :data:`PASSBAND_FRACTION` (0.8) of the Nyquist frequency, then a raised
    cosine down to 0 at Nyquist and 0 above it, so nothing aliases when the
    force's spectrum is resampled onto the output grid. :func:`response_end`
    band-limits with it too, so that the time it finds is that of the
    synthesised response.

    Parameters
    ----------
    frequency : array_like
        Frequencies, Hz (>= 0).
    sampling_rate : float
        Output sampling rate, Hz (> 0); the Nyquist frequency is half of it.

    Returns
    -------
    numpy.ndarray
        Real gain in [0, 1], dimensionless, of the shape of ``frequency``.
    """
    nyquist = 0.5 * sampling_rate
    edge = PASSBAND_FRACTION * nyquist
    x = np.clip((np.asarray(frequency) - edge) / (nyquist - edge), 0.0, 1.0)
    return 0.5 * (1.0 + np.cos(np.pi * x))


def response_end(green, max_frequency, min_frequency=None, derivative=0):
    """Time by which an impulse's response has arrived at the station, s after the impulse.

    Energy criterion, computed numerically from ``green.transfer`` (so it
    works for any Green's function, duck-typed ones included): the impulse
    response of the chosen ``derivative`` (0 displacement, 1 velocity, 2
    acceleration), summed over the three force components and the Z, R and T
    channels, band-limited the way the synthesis does it
    (:func:`antialias_gain`: flat to 0.8 ``max_frequency``, raised cosine to 0
    at ``max_frequency``) and cut below
    ``min_frequency`` (raised cosine from 0 at min_frequency / 2), is sampled at
    ``2 max_frequency`` on a window that starts at 4 / ``min_frequency`` and
    doubles (up to 2^22 samples) until its third quarter, where late energy
    wrapped round would show, holds at most half of
    :data:`ARRIVAL_ENERGY_FRACTION` of the total (the last quarter holds
    negative times: a constant-Q model's acausal precursor is not late). The
    result is the time after which the rest of that fraction arrives.

    This covers dispersion (xi of either sign), the long Lorentzian tails of
    a constant-Q pulse (its energy falls only as t^-3) and a band's edge.
    Measured for RayleighGreen at 1 km, band 2-125 Hz: 3.24 s (displacement)
    and 3.33 s (velocity) with the default xi = 0.374, 2.56 and 1.72 s
    without dispersion, where the group arrival alone is 0.77 s and the
    constant-Q pulse's tail makes the rest. It is an upper estimate: the low
    cut rings for about 2 / min_frequency itself (a pure 0.4 s delay reads
    1.56 s with min_frequency = 2 Hz), which the synthesis, without that
    cut, does not. Subtracting that ringing would cut a dispersive response
    short (tried: errors of 0.3-0.8 of the peak).

    Parameters
    ----------
    green : Green or any object with ``transfer(frequency, motion)``
        The response, m/N.
    max_frequency : float
        Top of the band, Hz (> 0).
    min_frequency : float, optional
        Bottom of the band, Hz, in (0, max_frequency); default
        ``max_frequency / 1e4``. It sets the first window, 4 / min_frequency.
        The cut matters for displacement: the far-field Rayleigh model's
        |G|^2 ~ f^(1 + 5 xi) at low f gives an impulse response whose energy
        falls only as t^-(1 + 5 xi), so without a bottom to the band no window
        holds it. :func:`~basalseis.seismic.synthesize` passes the record's
        lowest frequency, 1 / its duration.
    derivative : {0, 1, 2}
        Output: displacement, velocity or acceleration.

    Returns
    -------
    float
        Time, s (>= 0). If 2^22 samples do not hold the response, the window's
        half length (a warning says so).
    """
    f_max = checks.number(max_frequency, "max_frequency", "Hz", above=0.0)
    f_min = f_max * 1e-4 if min_frequency is None else checks.number(min_frequency, "min_frequency", "Hz", above=0.0)
    if f_min >= f_max:
        raise ValueError(f"min_frequency ({f_min:g} Hz) must be below max_frequency ({f_max:g} Hz)")
    if derivative not in (0, 1, 2):
        raise ValueError(f"derivative must be 0, 1 or 2; got {derivative!r}")

    fs = 2.0 * f_max
    n = 2 ** max(6, int(math.ceil(math.log2(4.0 * fs / f_min))))
    limit = 2 ** 22
    while True:
        f = np.fft.rfftfreq(n, 1.0 / fs)[1:]
        taper = antialias_gain(f, fs) * 0.5 * (1.0 - np.cos(np.pi * np.clip(2.0 * f / f_min - 1.0, 0, 1)))
        weight = taper * (2j * np.pi * f) ** derivative
        energy = np.zeros(n)
        for motion in getattr(green, "motions", MOTIONS):  # the channels it models (RayleighGreen: T with Love waves)
            rows = np.asarray(green.transfer(f, motion)) * weight[None, :]
            spectrum = np.concatenate([np.zeros((3, 1), complex), rows], axis=1)
            energy += np.sum(np.fft.irfft(spectrum, n, axis=1) ** 2, axis=0)
        total = float(energy.sum())
        if total <= 0.0:
            return 0.0
        # the third quarter of the window: late energy wrapped round lands here;
        # the last quarter holds negative times (a constant-Q model's acausal
        # precursor, about 1e-5 of the energy for RayleighGreen, is no late arrival)
        late = float(energy[n // 2:3 * n // 4].sum())
        if late <= 0.5 * ARRIVAL_ENERGY_FRACTION * total or n >= limit:
            break
        n *= 2
    if late > 0.5 * ARRIVAL_ENERGY_FRACTION * total:
        warnings.warn(f"response_end: {late / total:.2g} of the response's energy is still in the third quarter "
                      f"of a {n / fs:g} s window; returning {0.5 * n / fs:g} s", stacklevel=2)
        return 0.5 * n / fs
    causal = energy[:n // 2]
    after = np.cumsum(causal[::-1])[::-1]  # energy from each sample to the window's middle
    done = after <= ARRIVAL_ENERGY_FRACTION * total - late
    if not done.any():
        return 0.5 * n / fs
    return float(int(np.argmax(done)) / fs)


class Green(abc.ABC):
    """Base class: the displacement at a station per unit basal force.

    Attributes
    ----------
    distance : float
        Source-station distance, m (for footprints: the centre distance).
    azimuth : float
        Station azimuth, degrees, measured from the flow direction +x towards
        +z (default 0: the station lies downstream).

    Notes
    -----
    Subclasses implement :meth:`transfer` and :meth:`first_arrival`. The
    conventions (force rows, channel signs, Fourier sign) are those of
    :mod:`basalseis.seismic.green`.
    """

    distance: float = None
    azimuth: float = 0.0

    @property
    def motions(self):
        """Channels this Green's function models, a tuple from "Z", "R", "T" (all three here)."""
        return MOTIONS

    @abc.abstractmethod
    def transfer(self, frequency, motion="Z"):
        """Complex displacement transfer function, m/N, shape (3, n_freq).

        Row c is the ground displacement in channel ``motion`` ("Z" up, "R"
        radial away from the source, "T" transverse) per unit force
        component c of the basalseis plate force (0: ``force_x`` streamwise,
        1: ``force_y`` plate-normal, positive pressing into the ground, i.e. a
        downward force on the ground; 2: ``force_z`` spanwise). With
        ``F_c(f) = np.fft.rfft(force_c) / fs``, the displacement spectrum is
        ``U(f) = sum_c transfer[c] * F_c(f)`` and ``u(t) = np.fft.irfft(U * fs)``.

        Parameters
        ----------
        frequency : array_like
            Frequencies, Hz, >= 0. The transfer is zero at f = 0.
        motion : {"Z", "R", "T"}
            Station channel.

        Returns
        -------
        numpy.ndarray
            Complex128, shape (3, n_freq), m/N.
        """

    @abc.abstractmethod
    def first_arrival(self):
        """Earliest arrival time of energy at the station, s after the force."""

    def last_arrival(self, max_frequency, min_frequency=None, derivative=0):
        """Time by which the response to an impulse has arrived, s after the impulse.

        See :func:`response_end`, which this calls: used to size the zero
        padding of a transient synthesis (:func:`basalseis.seismic.synthesize`
        with ``periodic=False``).

        Parameters
        ----------
        max_frequency : float
            Top of the band, Hz (> 0): the output's Nyquist frequency.
        min_frequency : float, optional
            Bottom of the band, Hz (> 0, below ``max_frequency``); default
            ``max_frequency / 1e4``.
        derivative : {0, 1, 2}
            Displacement, velocity or acceleration.

        Returns
        -------
        float
            Time, s.
        """
        return response_end(self, max_frequency, min_frequency, derivative)

    def impulse_response(self, sampling_rate, n_samples, motion="Z"):
        """Displacement per unit impulse, sampled, from the transfer function.

        Parameters
        ----------
        sampling_rate : float
            Sampling rate, Hz.
        n_samples : int
            Number of samples; the response is periodic with period
            ``n_samples / sampling_rate`` s (it is the inverse FFT of the
            transfer on that grid), so choose it longer than the response.
        motion : {"Z", "R", "T"}
            Station channel.

        Returns
        -------
        numpy.ndarray
            Float64, shape (3, n_samples): row c is the displacement (m) at
            t_k = k / sampling_rate per unit impulse (N s) of force component
            c delivered at t = 0, i.e. m/(N s).
        """
        fs = checks.number(sampling_rate, "sampling_rate", "Hz", above=0.0)
        if isinstance(n_samples, (bool, np.bool_)) or not isinstance(n_samples, numbers.Integral) or n_samples < 2:
            raise ValueError(f"n_samples must be an integer >= 2; got {n_samples!r}")
        f = np.fft.rfftfreq(int(n_samples), 1.0 / fs)
        g = np.zeros((3, f.size), dtype=np.complex128)
        g[:, 1:] = self.transfer(f[1:], motion)
        return np.fft.irfft(g * fs, n=int(n_samples), axis=-1)

    def _rows(self, motion, vertical_z, vertical_r, radial_z, radial_r, transverse_t):
        """Assemble the (3, n) transfer from the source-frame responses.

        ``vertical_*``: Z or R displacement per unit downward force;
        ``radial_*``: per unit horizontal force pointing at the station;
        ``transverse_t``: T displacement per unit horizontal force along T.
        """
        az = math.radians(self.azimuth)
        c, s = math.cos(az), math.sin(az)
        zero = np.zeros_like(vertical_z)
        if motion == "Z":
            return np.stack([c * radial_z, vertical_z, s * radial_z])
        if motion == "R":
            return np.stack([c * radial_r, vertical_r, s * radial_r])
        return np.stack([-s * transverse_t, zero, c * transverse_t])

    def __repr__(self):
        return f"{type(self).__name__}(distance={self.distance!r}, azimuth={self.azimuth!r})"
