"""Spectra of basal-force records: PSD, fluctuation Lambda, mean and corner frequency.

Every public function takes a force record as a 1-D NumPy array, a 1-D
:class:`xarray.DataArray` or a run :class:`xarray.Dataset`, together with the
sampling rate in Hz (``sampling_rate``; the old keyword ``sample_rate`` still
works, with a ``DeprecationWarning``). For a Dataset the variable is chosen with
``component=`` (``"force_y"`` unless told; ``"x"``, ``"y"``, ``"z"`` are
short for ``"force_x"`` ...), and ``sampling_rate=None`` takes
``ds.attrs["sampling_rate"]`` (``ds.attrs["sample_rate"]`` in records written
by earlier releases). A DataArray supplies its rate from the same attributes
or, failing that, from a uniform ``time`` coordinate in seconds.

The work is split the usual way: ``psd``, ``fluctuation``, ``mean_frequency``
and ``corner_frequency`` validate a record and compute its spectrum; the
``*_from_psd`` functions are the pure arithmetic on a spectrum that is already
known, so a caller with one PSD can derive every metric from it without
recomputing the FFT.

Conventions
-----------
PSDs are one-sided, in N^2/Hz, normalised so that

    sum_k P(f_k) * df = var(F)          (Parseval)

where the sum runs over every frequency bin from 0 to the Nyquist frequency,
``df`` is the bin spacing and ``var`` is the variance of the de-meaned record
(``numpy.var``, ddof = 0). For the default single periodogram this holds to
rounding error; for Welch averages it holds in expectation. "Integrals" of a
PSD in this module are that rectangle-rule sum over bin centres, which is what
makes Parseval exact; bins whose centre frequency lies in ``[fmin, fmax]`` are
included whole.

References
----------
.. [1] Zrelak, P., Breard, E. C. P., & Dufek, J. Basal force fluctuations and
   granular rheology: linking macroscopic descriptions of granular flows to bed
   forces with implications for monitoring signals. *JGR: Earth Surface*.
   Section "Wall Analyses", Eqs. (PSD), (Lambda), (FMEAN) and (tau_p).
.. [2] Welch, P. D. (1967). The use of fast Fourier transform for the
   estimation of power spectra: a method based on time averaging over short,
   modified periodograms. *IEEE Transactions on Audio and Electroacoustics*,
   15(2), 70-73.
.. [3] Percival, D. B., & Walden, A. T. (1993). *Spectral Analysis for
   Physical Applications*. Cambridge University Press.
"""
from __future__ import annotations

import math
import numbers
import warnings

import numpy as np
import scipy.fft
import scipy.ndimage
import scipy.signal
import xarray as xr
from .. import checks
from .._deprecation import renamed
from . import records

__all__ = [
    "one_sided_periodogram",
    "check_band",
    "segment_samples",
    "overlap_samples",
    "window_samples",
    "PSD_UNITS",
    "REFERENCE_DIAMETER",
    "REFERENCE_FMIN",
    "psd",
    "fluctuation",
    "fluctuation_from_psd",
    "fmin_for_diameter",
    "mean_frequency",
    "mean_frequency_from_psd",
    "corner_frequency",
    "corner_frequency_from_psd",
    "spectral_slope",
    "spectral_slope_from_psd",
    "resonance",
    "resonance_from_psd",
    "log_bin",
    "particle_timescale",
    "spectrogram",
    "record_error",
    "required_duration",
]

#: UDUNITS string of a force power spectral density.
PSD_UNITS = "N^2/Hz"

#: Grain diameter (m) at which the seed integrates Lambda from 1 Hz.
REFERENCE_DIAMETER = 5.0e-3
#: Lower integration bound (Hz) of Lambda for ``REFERENCE_DIAMETER`` grains.
REFERENCE_FMIN = 1.0

_METHODS = ("periodogram", "welch", "rms")
_DETRENDS = ("constant", "linear")
_DEFAULT_SEGMENTS = 8  # default segment length: record length / 8
_CORNER_SEGMENTS = 32  # corner_frequency's default: record length / 32


# --------------------------------------------------------------------------
# Input handling
# --------------------------------------------------------------------------
def segment_samples(n, fs, segment_duration):
    """Samples per segment from ``segment_duration`` (s); default n // 8."""
    if segment_duration is None:
        nperseg = n // _DEFAULT_SEGMENTS
        return nperseg if nperseg >= 8 else n
    duration = checks.positive(segment_duration, "segment_duration", "s")
    nperseg = int(round(duration * fs))
    if not 4 <= nperseg <= n:
        raise ValueError(
            f"segment_duration must lie in [{4 / fs:g}, {n / fs:g}] s "
            f"(4 samples to the whole record); got {duration:g} s"
        )
    return nperseg


def overlap_samples(nperseg, overlap):
    """Samples of overlap between segments from ``overlap`` (fraction)."""
    if isinstance(overlap, (bool, np.bool_)) or not isinstance(overlap, numbers.Real):
        raise TypeError(f"overlap must be a real fraction in [0, 1); got {overlap!r}")
    if not 0.0 <= float(overlap) < 1.0:
        raise ValueError(f"overlap must be a fraction in [0, 1); got {overlap!r}")
    return min(int(float(overlap) * nperseg), nperseg - 1)


def window_samples(window, n):
    """Window samples of length ``n`` from a scipy name/tuple or an array."""
    if isinstance(window, (str, tuple)):
        try:
            return scipy.signal.get_window(window, n, fftbins=True)
        except ValueError as exc:
            raise ValueError(f"window: {exc}") from None
    w = np.asarray(window, dtype=np.float64)
    if w.shape != (n,):
        raise ValueError(f"window must be a name or an array of length {n}; got shape {w.shape}")
    if not np.all(np.isfinite(w)) or not np.any(w):
        raise ValueError("window must be finite and not all zero")
    return w


def one_sided_periodogram(x, fs, w):
    """One-sided periodogram of the rows of ``x`` (time on the last axis).

    Parameters
    ----------
    x : numpy.ndarray of float64, shape (..., n)
        De-trended force samples (N).
    fs : float
        Sampling rate (Hz).
    w : numpy.ndarray of float64, shape (n,)
        Data window (dimensionless).

    Returns
    -------
    f : numpy.ndarray, shape (n // 2 + 1,)
        Frequencies k fs / n (Hz).
    p : numpy.ndarray, shape (..., n // 2 + 1)
        One-sided PSD (N^2/Hz): ``2 |X_k|^2 / (fs sum w^2)``, not doubled at
        0 Hz and (n even) at the Nyquist frequency.
    """
    n = x.shape[-1]
    spec = scipy.fft.rfft(x * w, axis=-1)
    p = spec.real**2 + spec.imag**2
    p *= 2.0 / (fs * float(np.dot(w, w)))
    p[..., 0] *= 0.5
    if n % 2 == 0:
        p[..., -1] *= 0.5
    return np.arange(p.shape[-1]) * fs / n, p


def _psd_rows(x, fs, method, window, segment_duration, overlap, detrend):
    """PSD along the last axis of ``x`` (1-D or 2-D); see :func:`psd`."""
    if method not in _METHODS:
        raise ValueError(f"method must be one of {_METHODS}; got {method!r}")
    if detrend not in _DETRENDS:
        raise ValueError(f"detrend must be one of {_DETRENDS}; got {detrend!r}")
    n = x.shape[-1]
    if method == "periodogram":
        if segment_duration is not None:
            raise ValueError("segment_duration applies to method='welch' or 'rms' only")
        w = window_samples("boxcar" if window is None else window, n)
        xd = scipy.signal.detrend(x, axis=-1, type=detrend)
        return one_sided_periodogram(xd, fs, w)
    nperseg = segment_samples(n, fs, segment_duration)
    noverlap = overlap_samples(nperseg, overlap)
    w = window_samples("hann" if window is None else window, nperseg)
    if method == "welch":
        f, p = scipy.signal.welch(
            x, fs=fs, window=w, nperseg=nperseg, noverlap=noverlap,
            detrend=detrend, scaling="density", axis=-1, average="mean",
        )
        return f, p
    f, _, sxx = scipy.signal.spectrogram(
        x, fs=fs, window=w, nperseg=nperseg, noverlap=noverlap,
        detrend=detrend, scaling="density", axis=-1, mode="psd",
    )
    return f, np.sqrt(np.mean(sxx**2, axis=-1))


# --------------------------------------------------------------------------
# PSD
# --------------------------------------------------------------------------
@renamed(sample_rate="sampling_rate")
def psd(force, sampling_rate=None, *, method="periodogram", window=None,
        segment_duration=None, overlap=0.5, detrend="constant", component="force_y"):
    r"""One-sided power spectral density of a force record.

    Parameters
    ----------
    force : array_like, xarray.DataArray or xarray.Dataset
        Force record (N), 1-D in time; a run Dataset uses ``component``.
    sampling_rate : float, optional
        Sampling rate (Hz), > 0. Taken from the xarray metadata when None.
    method : {"periodogram", "welch", "rms"}
        ``"periodogram"`` (default): one periodogram of the whole record, the
        seed's Eq. (PSD); Parseval holds exactly. ``"welch"``: mean of the
        periodograms of windowed, overlapping segments [2]_ (less scatter,
        coarser resolution; Parseval in expectation). ``"rms"``: root mean
        square of the same segment periodograms, the "RMS PSD" of the seed's
        figures. For Gaussian noise each segment periodogram is chi-squared
        with two degrees of freedom, so over many segments the RMS exceeds
        the mean (Welch) by sqrt(2) (sqrt(3) at 0 Hz and Nyquist, one degree
        of freedom). Over few it is less: with the defaults (15 segments) the
        ratio measured 1.36 in interior bins and about 1.6 at 0 Hz and
        Nyquist, as 15 independent segments give. Use it to compare with the
        seed's figures, not for absolute levels (a Lambda from it is about
        1.36 times too large).
    window : str, tuple or array_like, optional
        Data window (dimensionless), a :func:`scipy.signal.get_window` name or
        samples. Default ``"boxcar"`` for the periodogram, ``"hann"`` for the
        segment methods. The PSD is divided by ``sum(window**2)``, so any
        window preserves the expected variance.
    segment_duration : float, optional
        Segment length (s) for ``"welch"`` and ``"rms"``; default one eighth
        of the record. It sets the resolution df = 1 / segment_duration (Hz).
    overlap : float
        Fraction of a segment shared with the next, in [0, 1); default 0.5.
    detrend : {"constant", "linear"}
        Removed from the record (or each segment) before transforming:
        the mean (default) or a least-squares line (N). With ``"linear"``
        Parseval holds for the variance of the de-trended record.
    component : str
        Dataset variable, ``"force_y"`` by default; ``"x"``, ``"y"`` or
        ``"z"`` abbreviate ``"force_x"`` etc.

    Returns
    -------
    frequency : numpy.ndarray, shape (m,)
        Frequencies from 0 to at most the Nyquist frequency (Hz), uniform step df.
    power : numpy.ndarray, shape (m,)
        One-sided PSD (N^2/Hz). ``sum(power) * df == var(force)`` exactly
        for the boxcar periodogram (the default); for other windows and for
        ``"welch"`` in expectation only (one Hann periodogram of white noise
        gave 0.987 of the variance, one Welch estimate 0.999).

    Raises
    ------
    ValueError
        Non-positive ``sampling_rate``, a record that is not 1-D or holds NaNs,
        a segment longer than the record, or an unknown ``method``.
    TypeError
        Non-numeric ``force`` or ``sampling_rate``.

    Notes
    -----
    With :math:`X_k = \sum_n (F_n - \bar F) w_n e^{-2\pi i k n / N}` the
    periodogram is

    .. math:: P(f_k) = \frac{2 |X_k|^2}{f_s \sum_n w_n^2}, \quad f_k = k f_s / N,

    without the factor 2 at :math:`f_0 = 0` and, for even N, at the Nyquist
    frequency. The seed writes :math:`P = (N/\Delta f) |\tilde F|^2` with
    :math:`\Delta f` the sampling frequency; taking
    :math:`\tilde F_k = X_k / N` (the normalised DFT, boxcar window) that is
    :math:`|X_k|^2/(N f_s)`, the two-sided density. The one-sided PSD here
    is twice that at interior frequencies, and both integrate to the variance
    (Parseval): :math:`\sum_k P(f_k)\,\Delta f = \mathrm{var}(F)`, with
    :math:`\Delta f = f_s/N` the bin spacing. Published absolute levels
    often differ by exactly this factor of two.

    References
    ----------
    .. [1] Zrelak, Breard & Dufek, *JGR: Earth Surface*, Eq. (PSD).
    .. [2] Welch (1967), *IEEE Trans. Audio Electroacoust.* 15(2), 70-73.
    .. [3] Percival & Walden (1993), *Spectral Analysis for Physical
       Applications*, chapter 6 (periodogram, WOSA).
    """
    x, fs = records.force_series(force, sampling_rate, component)
    return _psd_rows(x, fs, method, window, segment_duration, overlap, detrend)


def _uniform_step(frequency, name="frequency"):
    """Bin spacing (Hz) of a uniform, increasing, non-negative frequency grid."""
    f = np.asarray(frequency, dtype=np.float64)
    if f.ndim != 1 or f.size < 2:
        raise ValueError(f"{name} must be a 1-D grid of at least 2 frequencies (Hz)")
    df = f[1] - f[0]
    if not np.isfinite(df) or df <= 0 or f[0] < 0:
        raise ValueError(f"{name} must start at >= 0 Hz and increase")
    if np.max(np.abs(np.diff(f) - df)) > 1e-6 * df:
        raise ValueError(f"{name} must be uniformly spaced (Hz)")
    return f, float(df)


def _check_power(power, frequency):
    p = np.asarray(power)
    if p.dtype.kind not in "iuf":
        raise TypeError(f"power must hold real numbers (N^2/Hz); got dtype {p.dtype}")
    p = p.astype(np.float64, copy=False)
    if p.shape != np.shape(frequency):
        raise ValueError(f"power must have the shape of frequency {np.shape(frequency)}; got {p.shape}")
    if not np.all(np.isfinite(p)) or np.any(p < 0):
        raise ValueError("power must be finite and non-negative (N^2/Hz)")
    return p


# --------------------------------------------------------------------------
# Lambda
# --------------------------------------------------------------------------
def fmin_for_diameter(diameter, *, reference_diameter=REFERENCE_DIAMETER, reference_fmin=REFERENCE_FMIN):
    r"""Size-dependent lower bound of the Lambda integral, fmin proportional to 1/d.

    The seed integrates Lambda from 1 Hz for 5 mm grains and from 10 Hz for
    0.5 mm grains because spectra shift to higher frequency in proportion to
    1/d at equal inertial number [1]_. This generalises the two choices to

    .. math:: f_{min} = f_{ref}\, d_{ref} / d .

    Parameters
    ----------
    diameter : float or array_like
        Grain diameter (m), > 0.
    reference_diameter : float
        Diameter (m) whose lower bound is ``reference_fmin``; default 5e-3 m.
    reference_fmin : float
        Lower bound (Hz) for ``reference_diameter``; default 1 Hz.

    Returns
    -------
    float or numpy.ndarray
        Lower integration bound (Hz): 1 Hz at 5 mm, 10 Hz at 0.5 mm.

    Examples
    --------
    >>> fmin_for_diameter(0.5e-3)
    10.0

    References
    ----------
    .. [1] Zrelak, Breard & Dufek, *JGR: Earth Surface*, Fig. Lambda_I(c)
       and the paragraph after Eq. (tau_p).
    """
    d = np.asarray(diameter, dtype=np.float64)
    if not np.all(np.isfinite(d)) or np.any(d <= 0):
        raise ValueError(f"diameter must be finite and > 0 m; got {diameter!r}")
    d_ref = checks.positive(reference_diameter, "reference_diameter", "m")
    f_ref = checks.positive(reference_fmin, "reference_fmin", "Hz")
    out = f_ref * d_ref / d
    return float(out) if out.ndim == 0 else out


def check_band(fmin, fmax, nyquist):
    """Validate an integration band and return ``(fmin, fmax)`` in Hz."""
    if isinstance(fmin, (bool, np.bool_)) or not isinstance(fmin, numbers.Real):
        raise TypeError(f"fmin must be a real number in Hz; got {fmin!r}")
    fmin = float(fmin)
    if not np.isfinite(fmin) or fmin < 0:
        raise ValueError(f"fmin must be a finite frequency >= 0 Hz; got {fmin!r}")
    if fmax is None:
        fmax = nyquist
    else:
        fmax = checks.positive(fmax, "fmax", "Hz")
        if fmax > nyquist * (1 + 1e-12):
            raise ValueError(f"fmax must not exceed the Nyquist (highest) frequency {nyquist:g} Hz; got {fmax:g} Hz")
    if fmin >= fmax:
        raise ValueError(f"fmin must be below fmax ({fmax:g} Hz); got fmin = {fmin:g} Hz")
    return fmin, fmax


def fluctuation_from_psd(frequency, power, mean_force, fmin=REFERENCE_FMIN, fmax=None):
    r"""Lambda from a known PSD: band power over the squared mean force.

    Parameters
    ----------
    frequency : array_like, shape (m,)
        Uniform frequency grid from 0 or above (Hz), as returned by :func:`psd`.
    power : array_like, shape (m,)
        One-sided PSD (N^2/Hz).
    mean_force : float
        Time-averaged force <F> (N), non-zero.
    fmin : float
        Lower bound (Hz), >= 0; default 1 Hz. The zero frequency is never included.
    fmax : float, optional
        Upper bound (Hz), > fmin; default the highest frequency of the grid.

    Returns
    -------
    float
        Lambda (dimensionless): ``sum(P[fmin <= f <= fmax, f > 0]) * df / mean_force**2``.

    References
    ----------
    .. [1] Zrelak, Breard & Dufek, *JGR: Earth Surface*, Eq. (Lambda).
    """
    f, df = _uniform_step(frequency)
    p = _check_power(power, f)
    if isinstance(mean_force, (bool, np.bool_)) or not isinstance(mean_force, numbers.Real):
        raise TypeError(f"mean_force must be a real number in N; got {mean_force!r}")
    mean_force = float(mean_force)
    if not np.isfinite(mean_force) or mean_force == 0.0:
        raise ValueError(f"mean_force must be finite and non-zero (N); got {mean_force!r}")
    fmin, fmax = check_band(fmin, fmax, float(f[-1]))
    tol = 1e-9 * df  # bins whose centre sits on a band edge count as inside
    inside = (f >= fmin - tol) & (f <= fmax + tol) & (f > 0)
    return float(np.sum(p[inside]) * df / mean_force**2)


def _warn_fluctuation_about_zero(x, mean):
    """Warn when a record looks like a fluctuation about zero rather than a basal load.

    A plate's normal force presses one way (F_y >= 0 without cohesion), so its
    mean exceeds its standard deviation in every regime the seed covers
    (Lambda = var / <F>^2 < 1).  A record whose mean is below its standard
    deviation *and* that takes the other sign in more than 1 % of its
    samples had its mean removed (a detrended record, a seismogram), and
    Lambda then divides by a mean that is noise.
    """
    std = float(np.std(x))
    opposite = float(np.mean(np.sign(x) == -np.sign(mean)))
    if abs(mean) < std and opposite > 0.01:
        warnings.warn(f"force: its mean ({mean:.3g} N) is below its standard deviation ({std:.3g} N) and "
                      f"{100 * opposite:.0f} % of its samples have the other sign: it looks like a fluctuation "
                      f"about zero (mean removed?), so Lambda = var / mean^2 = {std**2 / mean**2:.3g} divides by "
                      f"noise; pass the record with its mean (the basal load)", RuntimeWarning, stacklevel=3)


@renamed(sample_rate="sampling_rate")
def fluctuation(force, sampling_rate=None, fmin=REFERENCE_FMIN, fmax=None, *, method="periodogram",
                component="force_y", **psd_options):
    r"""Non-dimensional force fluctuation Lambda of a force record.

    .. math:: \Lambda = \frac{\int_{f_{min}}^{f_{max}} P(f)\, df}{\langle F \rangle^2},

    the zero frequency always excluded [1]_. With the default periodogram
    and ``fmin = 0`` this is exactly var(F) / mean(F)^2.

    The seed's variants are one-liners:

    * Lambda_1: ``fluctuation(F, fs, fmin=1.0)``
    * Lambda_2: ``fluctuation(F, fs, fmin=10.0)``
    * size-dependent Lambda (1 Hz at 5 mm, 10 Hz at 0.5 mm):
      ``fluctuation(ds, fmin=fmin_for_diameter(ds.attrs["diameter"]))``

    Parameters
    ----------
    force : array_like, xarray.DataArray or xarray.Dataset
        Force record (N), 1-D in time; its mean must be non-zero (more than
        1e-12 of its largest magnitude).
    sampling_rate : float, optional
        Sampling rate (Hz), > 0; from the xarray metadata when None.
    fmin : float
        Lower bound of integration (Hz), >= 0 and < fmax; default 1 Hz.
    fmax : float, optional
        Upper bound (Hz), <= the Nyquist frequency; default the Nyquist frequency.
    method : {"periodogram", "welch", "rms"}
        PSD estimator, see :func:`psd`; default the full-record periodogram.
    component : str
        Dataset variable; default ``"force_y"``.
    **psd_options
        ``window``, ``segment_duration`` (s), ``overlap``, ``detrend``, passed to :func:`psd`.

    Returns
    -------
    float
        Lambda (dimensionless).

    Raises
    ------
    ValueError
        ``fmin >= fmax``, ``fmax`` above Nyquist, negative ``fmin``, a record
        with zero mean, or any input error of :func:`psd`.

    References
    ----------
    .. [1] Zrelak, Breard & Dufek, *JGR: Earth Surface*, Eq. (Lambda) and
       Fig. Lambda_I.
    """
    x, fs = records.force_series(force, sampling_rate, component)
    check_band(fmin, fmax, fs / 2)  # validate before the FFT
    mean = float(np.mean(x))
    if abs(mean) <= 1e-12 * float(np.max(np.abs(x))):
        raise ValueError("force has zero mean (to rounding), so Lambda, normalised by mean(force)^2, is undefined")
    _warn_fluctuation_about_zero(x, mean)
    f, p = _psd_rows(x, fs, method, psd_options.pop("window", None), psd_options.pop("segment_duration", None),
                     psd_options.pop("overlap", 0.5), psd_options.pop("detrend", "constant"))
    if psd_options:
        raise TypeError(f"unexpected keyword arguments {sorted(psd_options)}")
    if fmax is None:
        fmax = float(f[-1])
    return fluctuation_from_psd(f, p, mean, fmin, min(float(fmax), float(f[-1])))


# --------------------------------------------------------------------------
# Mean frequency
# --------------------------------------------------------------------------
def mean_frequency_from_psd(frequency, power):
    r"""Amplitude-weighted mean frequency of a known PSD, DC excluded.

    .. math:: \bar f = \frac{\sum_{f_i > 0} A(f_i) f_i}{\sum_{f_i > 0} A(f_i)},
       \quad A = \sqrt{P}.

    Parameters
    ----------
    frequency : array_like, shape (m,)
        Frequency grid (Hz), >= 0.
    power : array_like, shape (m,)
        One-sided PSD (N^2/Hz).

    Returns
    -------
    float
        Mean frequency (Hz).

    Notes
    -----
    The amplitude spectrum of the seed's Eq. (FMEAN) is proportional to
    sqrt(P) at every interior frequency; at the Nyquist frequency (even
    record length) sqrt(P) gives the bin a weight 1/sqrt(2) of |F~|, an
    O(1/N) difference.

    References
    ----------
    .. [1] Zrelak, Breard & Dufek, *JGR: Earth Surface*, Eq. (FMEAN).
    .. [2] Vinningland et al. (2007) and Farin et al. (2015), cited there.
    """
    f = np.asarray(frequency, dtype=np.float64)
    p = _check_power(power, f)
    positive = f > 0
    amplitude = np.sqrt(p[positive])
    total = float(np.sum(amplitude))
    if total == 0.0:
        raise ValueError("force does not fluctuate (zero power above 0 Hz), so its mean frequency is undefined")
    return float(np.dot(amplitude, f[positive]) / total)


@renamed(sample_rate="sampling_rate")
def mean_frequency(force, sampling_rate=None, *, method="periodogram", component="force_y", **psd_options):
    r"""Amplitude-weighted mean frequency of a force record (seed Eq. FMEAN).

    Parameters
    ----------
    force : array_like, xarray.DataArray or xarray.Dataset
        Force record (N), 1-D in time.
    sampling_rate : float, optional
        Sampling rate (Hz), > 0; from the xarray metadata when None.
    method : {"periodogram", "welch", "rms"}
        PSD estimator, see :func:`psd`; default the full-record periodogram,
        whose square root is the seed's discrete amplitude spectrum.
    component : str
        Dataset variable; default ``"force_y"``.
    **psd_options
        ``window``, ``segment_duration`` (s), ``overlap``, ``detrend``, passed to :func:`psd`.

    Returns
    -------
    float
        Mean frequency f_mean (Hz), weights |F~(f)| over f > 0.

    Notes
    -----
    Because the weights are amplitudes rather than powers, leakage from a
    tone that does not complete a whole number of cycles decays only as
    1/|f - f_tone| and biases f_mean; a tapered window
    (``method="welch"``) reduces that.

    References
    ----------
    .. [1] Zrelak, Breard & Dufek, *JGR: Earth Surface*, Eq. (FMEAN).
    """
    x, fs = records.force_series(force, sampling_rate, component)
    f, p = _psd_rows(x, fs, method, psd_options.pop("window", None), psd_options.pop("segment_duration", None),
                     psd_options.pop("overlap", 0.5), psd_options.pop("detrend", "constant"))
    if psd_options:
        raise TypeError(f"unexpected keyword arguments {sorted(psd_options)}")
    return mean_frequency_from_psd(f, p)


# --------------------------------------------------------------------------
# Corner frequency
# --------------------------------------------------------------------------
def log_bin(frequency, power, bins_per_decade=10):
    """Average a PSD in logarithmically spaced frequency bins (0 Hz dropped).

    Parameters
    ----------
    frequency : array_like, shape (m,)
        Frequencies (Hz), >= 0, increasing.
    power : array_like, shape (m,)
        PSD (N^2/Hz).
    bins_per_decade : int
        Number of bins per factor of ten in frequency, >= 1; default 10.

    Returns
    -------
    centre : numpy.ndarray, shape (b,)
        Arithmetic mean of the frequencies in each non-empty bin (Hz).
    mean_power : numpy.ndarray, shape (b,)
        Mean of the PSD values in each non-empty bin (N^2/Hz).

    Notes
    -----
    Bin edges are ``f1 * 10**((j - 0.5) / bins_per_decade)`` with ``f1`` the
    lowest positive frequency, so ``f1`` sits mid-bin. Placing the centre at
    the members' mean frequency makes the bin mean exact for a PSD that is
    linear in f across the bin.
    """
    if isinstance(bins_per_decade, (bool, np.bool_)) or not isinstance(bins_per_decade, numbers.Integral):
        raise TypeError(f"bins_per_decade must be an integer >= 1; got {bins_per_decade!r}")
    if bins_per_decade < 1:
        raise ValueError(f"bins_per_decade must be >= 1; got {bins_per_decade}")
    f = np.asarray(frequency, dtype=np.float64)
    p = _check_power(power, f)
    if f.ndim != 1 or np.any(np.diff(f) <= 0) or not np.all(np.isfinite(f)):
        raise ValueError("frequency must be a finite, strictly increasing 1-D grid (Hz)")
    keep = f > 0
    f, p = f[keep], p[keep]
    if f.size == 0:
        raise ValueError("frequency has no positive values (Hz)")
    index = np.floor(np.log10(f / f[0]) * bins_per_decade + 0.5).astype(np.int64)
    counts = np.bincount(index)
    filled = counts > 0
    centre = np.bincount(index, weights=f)[filled] / counts[filled]
    mean_power = np.bincount(index, weights=p)[filled] / counts[filled]
    return centre, mean_power


def corner_frequency_from_psd(frequency, power, *, fraction=0.5, bins_per_decade=10, smooth=3,
                              plateau_band=None):
    r"""Corner frequency of a known PSD: where it first falls below half its plateau.

    The algorithm, which defines the terms:

    1. *Log-binning*: the PSD is averaged in ``bins_per_decade`` logarithmic
       bins (:func:`log_bin`), 0 Hz excluded.
    2. *Smoothing*: a centred running mean over ``smooth`` adjacent bins
       (edges repeat the end bins).
    3. *Plateau*: the **mean of the PSD values** (unbinned, unsmoothed)
       at the positive frequencies inside ``plateau_band``. By default the
       band follows the shape of the spectrum. Let ``f_peak`` be the centre
       of the bin where the smoothed, binned PSD is largest and ``f1`` the
       lowest positive frequency of the grid:

       * low-pass spectrum, ``f_peak <= 10 f1`` (a Lorentzian, an
         Ornstein-Uhlenbeck force): the lowest resolved decade ``[f1, 10 f1]``;
       * band-pass spectrum, ``f_peak > 10 f1`` (power suppressed at low
         frequency, as on the plate of a shear cell whose top plate holds
         the load at ``pressure * area`` on long time scales): the decade
         centred on the peak, ``[f_peak / sqrt(10), f_peak sqrt(10)]``.

       Its relative precision is about 1/sqrt(number of independent PSD
       estimates in the band): about 1/sqrt(10 K) for a Welch PSD of K
       segments.
    4. *Corner*: scanning upward from the first bin above ``f_peak`` (from
       the lowest bin when ``plateau_band`` is given), the first bin whose
       smoothed value is below ``fraction * plateau``; f_c is found by
       linear interpolation in log f - log P between it and the bin before.
       Starting at the peak keeps a spectrum that still rises in its lowest
       bins from being read as "below the plateau already".

    For a Lorentzian :math:`P = P_0 / (1 + (f/f_c)^2)` the plateau, averaged
    over [f1, 10 f1], already includes some of the fall, so f_c comes out
    high: measured on exact Lorentzians at 10 bins per decade, by 4.4 % at
    f_c = 30 f1, 0.7 % at 100 f1 and -0.2 % (binning) at 300 f1.  Keep f_c
    above about 100 f1 for a 1 % estimate.

    Parameters
    ----------
    frequency : array_like, shape (m,)
        Frequency grid (Hz), >= 0, increasing.
    power : array_like, shape (m,)
        PSD (N^2/Hz).
    fraction : float
        Level relative to the plateau that defines the corner, in (0, 1); default 0.5.
    bins_per_decade : int
        Logarithmic bins per decade, >= 1; default 10.
    smooth : int
        Width of the running mean in bins (odd, >= 1); default 3; 1 disables it.
    plateau_band : tuple of float, optional
        ``(low, high)`` frequencies (Hz) whose PSD values define the plateau;
        default chosen from the spectrum's shape (step 3).

    Returns
    -------
    float
        Corner frequency f_c (Hz); NaN, with a RuntimeWarning, when the
        smoothed PSD never falls below ``fraction * plateau`` (e.g. white
        noise) or is below it already in the lowest bin.

    References
    ----------
    .. [1] Zrelak, Breard & Dufek, *JGR: Earth Surface*, Fig. F_TIME(f):
       "the frequency at which the signal has dropped below 50 % of the mean power".
    """
    if isinstance(fraction, (bool, np.bool_)) or not isinstance(fraction, numbers.Real):
        raise TypeError(f"fraction must be a real number in (0, 1); got {fraction!r}")
    if not 0.0 < float(fraction) < 1.0:
        raise ValueError(f"fraction must lie in (0, 1); got {fraction!r}")
    if isinstance(smooth, (bool, np.bool_)) or not isinstance(smooth, numbers.Integral):
        raise TypeError(f"smooth must be an odd integer >= 1; got {smooth!r}")
    if smooth < 1 or smooth % 2 == 0:
        raise ValueError(f"smooth must be an odd integer >= 1; got {smooth}")
    centre, level = log_bin(frequency, power, bins_per_decade)
    if smooth > 1:
        level = scipy.ndimage.uniform_filter1d(level, size=int(smooth), mode="nearest")
    f_all = np.asarray(frequency, dtype=np.float64)
    p_all = np.asarray(power, dtype=np.float64)
    f_low = float(f_all[f_all > 0][0])
    start = 0
    if plateau_band is None:
        peak = int(np.argmax(level))
        start = peak + 1
        if centre[peak] <= 10.0 * f_low:
            band = (f_low, 10.0 * f_low)
        else:
            band = (centre[peak] / math.sqrt(10.0), centre[peak] * math.sqrt(10.0))
    else:
        try:
            band = (float(plateau_band[0]), float(plateau_band[1]))
        except (TypeError, IndexError, ValueError):
            raise TypeError(f"plateau_band must be a pair (low, high) in Hz; got {plateau_band!r}") from None
        if not (np.isfinite(band[0]) and np.isfinite(band[1]) and 0 <= band[0] < band[1]):
            raise ValueError(f"plateau_band must satisfy 0 <= low < high (Hz); got {plateau_band!r}")
    tol = 1e-9 * band[1]
    in_band = (f_all > 0) & (f_all >= band[0] - tol) & (f_all <= band[1] + tol)
    if not np.any(in_band):
        raise ValueError(f"plateau_band {band} Hz contains no positive frequency of the spectrum")
    plateau = float(np.mean(p_all[in_band]))
    if plateau <= 0:
        raise ValueError("the PSD is zero on its plateau, so no corner frequency exists")
    threshold = float(fraction) * plateau
    below = np.flatnonzero(level[start:] < threshold) + start
    if below.size == 0:
        warnings.warn("the PSD never falls below fraction * plateau: corner frequency undefined (NaN)",
                      RuntimeWarning, stacklevel=2)
        return float("nan")
    i = int(below[0])
    if i == 0:
        warnings.warn("the PSD is below fraction * plateau already in its lowest bin: corner not resolved (NaN)",
                      RuntimeWarning, stacklevel=2)
        return float("nan")
    x0, x1 = np.log(centre[i - 1]), np.log(centre[i])
    y0, y1, yt = np.log(level[i - 1]), np.log(level[i]), np.log(threshold)
    if level[i] == 0:
        return float(centre[i])
    return float(np.exp(x0 + (yt - y0) * (x1 - x0) / (y1 - y0)))


@renamed(sample_rate="sampling_rate")
def corner_frequency(force, sampling_rate=None, *, method="welch", segment_duration=None, component="force_y",
                     fraction=0.5, bins_per_decade=10, smooth=3, plateau_band=None, **psd_options):
    r"""Corner frequency of a force record: where its PSD falls below half its plateau.

    Computes the PSD with :func:`psd` (Welch by default) and applies
    :func:`corner_frequency_from_psd`, whose docstring defines the log
    binning, smoothing, plateau (the lowest resolved decade, or the decade
    around the peak of a band-pass spectrum)
    and crossing precisely. For an Ornstein-Uhlenbeck force with correlation
    time tau the result is the Lorentzian corner 1 / (2 pi tau).

    Parameters
    ----------
    force : array_like, xarray.DataArray or xarray.Dataset
        Force record (N), 1-D in time.
    sampling_rate : float, optional
        Sampling rate (Hz), > 0; from the xarray metadata when None.
    method : {"welch", "periodogram", "rms"}
        PSD estimator; default Welch with Hann-windowed segments overlapping
        by half.
    segment_duration : float, optional
        Welch segment length (s); default **1/32 of the record** (63
        segments), not the 1/8 of :func:`psd`: the plateau then has a
        relative precision of about 1/sqrt(10 * 63), 4 %, at the price of a
        lowest frequency f1 = 32 / record duration. f_c must lie well above
        10 f1: at f_c = 31 f1 a Lorentzian reads 4 % high without noise and
        6 +- 1 % high over 30 noisy (AR(1)) records.
    component : str
        Dataset variable; default ``"force_y"``.
    fraction : float
        Level relative to the plateau, in (0, 1); default 0.5.
    bins_per_decade : int
        Logarithmic bins per decade, >= 1; default 10.
    smooth : int
        Running-mean width in bins, odd, >= 1; default 3.
    plateau_band : tuple of float, optional
        ``(low, high)`` (Hz) defining the plateau; default from the
        spectrum's shape, see :func:`corner_frequency_from_psd`.
    **psd_options
        ``window``, ``segment_duration`` (s), ``overlap``, ``detrend``, passed to :func:`psd`.

    Returns
    -------
    float
        Corner frequency f_c (Hz), or NaN (with a RuntimeWarning) when undefined.

    References
    ----------
    .. [1] Zrelak, Breard & Dufek, *JGR: Earth Surface*, Fig. F_TIME(f).
    .. [2] Uhlenbeck, G. E., & Ornstein, L. S. (1930). On the theory of the
       Brownian motion. *Physical Review*, 36, 823-841.
    """
    x, fs = records.force_series(force, sampling_rate, component)
    if segment_duration is None and method != "periodogram":
        nperseg = x.size // _CORNER_SEGMENTS
        segment_duration = (nperseg if nperseg >= 8 else x.size) / fs
    f, p = _psd_rows(x, fs, method, psd_options.pop("window", None), segment_duration,
                     psd_options.pop("overlap", 0.5), psd_options.pop("detrend", "constant"))
    if psd_options:
        raise TypeError(f"unexpected keyword arguments {sorted(psd_options)}")
    return corner_frequency_from_psd(f, p, fraction=fraction, bins_per_decade=bins_per_decade, smooth=smooth,
                                     plateau_band=plateau_band)


# --------------------------------------------------------------------------
# Log-log slope and resonances
# --------------------------------------------------------------------------
def spectral_slope_from_psd(frequency, power, fmin=None, fmax=None, *, bins_per_decade=10):
    r"""Log-log slope of a known PSD over a band: least squares of log10 P on log10 f.

    The PSD is first averaged in logarithmic bins (:func:`log_bin`), so each
    decade weighs the same in the fit however many periodogram bins it holds;
    the fit is ordinary least squares of ``log10(mean power)`` on
    ``log10(bin centre)`` over the bins whose centre lies in ``[fmin, fmax]``.
    A PSD ``P = c f^beta`` gives ``beta`` exactly.  A red spectrum (power
    falling with frequency, the seed's low-I spectra) has a negative slope.

    Parameters
    ----------
    frequency : array_like, shape (m,)
        Frequency grid (Hz), >= 0, increasing.
    power : array_like, shape (m,)
        One-sided PSD (N^2/Hz).
    fmin, fmax : float, optional
        Band (Hz); default the lowest positive frequency and the highest.
    bins_per_decade : int
        Logarithmic bins per decade, >= 1; default 10.

    Returns
    -------
    slope : float
        d log10 P / d log10 f (dimensionless).
    stderr : float
        Its standard error from the fit's residuals (NaN with fewer than
        three bins).

    Raises
    ------
    ValueError
        Fewer than two log bins with positive power in the band.
    """
    f = np.asarray(frequency, dtype=np.float64)
    centre, mean_power = log_bin(f, power, bins_per_decade)
    lo = centre[0] if fmin is None else checks.positive(fmin, "fmin", "Hz")
    hi = centre[-1] if fmax is None else checks.positive(fmax, "fmax", "Hz")
    keep = (centre >= lo) & (centre <= hi) & (mean_power > 0)
    if np.count_nonzero(keep) < 2:
        raise ValueError(f"the band {lo:g}-{hi:g} Hz holds {np.count_nonzero(keep)} log bin(s) with power; "
                         f"a slope needs at least two (lengthen the record or widen the band)")
    x, y = np.log10(centre[keep]), np.log10(mean_power[keep])
    (slope, intercept), *_ = np.linalg.lstsq(np.column_stack([x, np.ones_like(x)]), y, rcond=None)
    if x.size < 3:
        return float(slope), math.nan
    residual = y - (slope * x + intercept)
    stderr = math.sqrt(float(residual @ residual) / (x.size - 2) / float(np.sum((x - x.mean()) ** 2)))
    return float(slope), stderr


@renamed(sample_rate="sampling_rate")
def spectral_slope(force, sampling_rate=None, fmin=None, fmax=100.0, *, component="force_y", method="periodogram",
                   bins_per_decade=10, **psd_options):
    """Log-log slope of a force record's PSD over a band (default up to 100 Hz).

    Computes the PSD with :func:`psd` and applies
    :func:`spectral_slope_from_psd`.  The default band, from the lowest
    resolved frequency to 100 Hz, is the seismic band the seed calls red at
    low I (power falling with frequency: a negative slope).

    Parameters
    ----------
    force : array_like, xarray.DataArray or xarray.Dataset
        Force record (N), 1-D in time.
    sampling_rate : float, optional
        Sampling rate (Hz), > 0; from the xarray metadata when None.
    fmin, fmax : float, optional
        Band (Hz); default the lowest positive frequency of the PSD to 100 Hz.
    component : str
        Dataset variable; default ``"force_y"``.
    method : {"periodogram", "welch", "rms"}
        PSD estimator, see :func:`psd`.
    bins_per_decade : int
        Logarithmic bins per decade of the fit, >= 1; default 10.
    **psd_options
        ``window``, ``segment_duration`` (s), ``overlap``, ``detrend``, passed to :func:`psd`.

    Returns
    -------
    slope, stderr : float
        See :func:`spectral_slope_from_psd`.
    """
    x, fs = records.force_series(force, sampling_rate, component)
    f, p = _psd_rows(x, fs, method, psd_options.pop("window", None), psd_options.pop("segment_duration", None),
                     psd_options.pop("overlap", 0.5), psd_options.pop("detrend", "constant"))
    if psd_options:
        raise TypeError(f"unexpected keyword arguments {sorted(psd_options)}")
    return spectral_slope_from_psd(f, p, fmin, fmax, bins_per_decade=bins_per_decade)


def _half_power_crossing(f, p, k, half, step):
    """Frequency where p falls below ``half`` walking from bin k by ``step`` (linear in f), or NaN."""
    j = k
    while 0 <= j + step < f.size:
        if p[j + step] < half:
            a, b = p[j], p[j + step]
            return float(f[j] + (half - a) / (b - a) * (f[j + step] - f[j]))
        j += step
    return math.nan


def resonance_from_psd(frequency, power, fmin, fmax):
    r"""Frequency, quality factor and prominence of the highest peak of a known PSD in a band.

    The peak is the largest PSD value among the bins in ``[fmin, fmax]``,
    refined by a parabola through the log power of it and its two
    neighbours.  The quality factor is ``Q = f_0 / (f_+ - f_-)``, with
    ``f_-`` and ``f_+`` the half-power points on either side (linear
    interpolation between bins; they may lie outside the band).  For a
    lightly damped oscillator driven by white noise this is the oscillator's
    Q (half-power bandwidth; e.g. Thomson & Dahleh, *Theory of Vibration
    with Applications*, ch. 3).

    Parameters
    ----------
    frequency : array_like, shape (m,)
        Uniform frequency grid (Hz), >= 0, increasing.
    power : array_like, shape (m,)
        One-sided PSD (N^2/Hz); smooth it first (Welch segments), since a
        raw periodogram's chi-square scatter breaks the half-power points.
    fmin, fmax : float
        Band searched for the peak (Hz), 0 <= fmin < fmax.

    Returns
    -------
    frequency : float
        Peak frequency f_0 (Hz).
    q : float
        Quality factor (dimensionless); NaN where a half-power point is not
        reached within the spectrum.
    prominence : float
        Peak power over the median power of the band (dimensionless); a
        broadband spectrum without a resonance gives a few.

    Raises
    ------
    ValueError
        A band with fewer than three bins.
    """
    f = np.asarray(frequency, dtype=np.float64)
    p = _check_power(power, f)
    lo = checks.positive(fmin, "fmin", "Hz") if fmin else 0.0
    hi = checks.positive(fmax, "fmax", "Hz")
    if not lo < hi:
        raise ValueError(f"fmin must be < fmax; got fmin={fmin!r} Hz, fmax={fmax!r} Hz")
    band = np.flatnonzero((f >= lo) & (f <= hi))
    if band.size < 3:
        raise ValueError(f"the band {lo:g}-{hi:g} Hz holds {band.size} PSD bin(s); a peak needs three or more")
    k = int(band[np.argmax(p[band])])
    peak = float(f[k])
    if 0 < k < f.size - 1 and np.all(p[k - 1:k + 2] > 0):
        a, b, c = np.log(p[k - 1:k + 2])
        if a - 2 * b + c < 0:
            peak += 0.5 * (a - c) / (a - 2 * b + c) * (f[k + 1] - f[k])
    half = 0.5 * p[k]
    lower = _half_power_crossing(f, p, k, half, -1)
    upper = _half_power_crossing(f, p, k, half, +1)
    q = peak / (upper - lower) if math.isfinite(lower) and math.isfinite(upper) else math.nan
    median = float(np.median(p[band]))
    return peak, float(q), float(p[k] / median) if median > 0 else math.inf


@renamed(sample_rate="sampling_rate")
def resonance(force, sampling_rate=None, fmin=100.0, fmax=10e3, *, component="force_y", segment_duration=None,
              **psd_options):
    """Frequency, Q and prominence of the strongest resonance of a force record in a band.

    Computes a Welch PSD (Hann segments overlapping by half; default segment
    1/16 of the record) and applies :func:`resonance_from_psd`.  The default
    band, 100 Hz to 10 kHz, holds the compression mode of a shear cell's top
    plate on its bed (near 1 kHz for a 10 d bed of 5 mm grains;
    docs/scenes.md, "The top plate and its mode").

    Parameters
    ----------
    force : array_like, xarray.DataArray or xarray.Dataset
        Force record (N), 1-D in time.
    sampling_rate : float, optional
        Sampling rate (Hz), > 0; from the xarray metadata when None.
    fmin, fmax : float
        Band searched (Hz); default 100 Hz to 10 kHz.
    component : str
        Dataset variable; default ``"force_y"``.
    segment_duration : float, optional
        Welch segment length (s); default 1/16 of the record (frequency
        resolution 16 / duration).
    **psd_options
        ``window``, ``overlap``, ``detrend``, passed to :func:`psd`.

    Returns
    -------
    frequency, q, prominence : float
        See :func:`resonance_from_psd`.
    """
    x, fs = records.force_series(force, sampling_rate, component)
    if segment_duration is None:
        segment_duration = max(8, x.size // 16) / fs
    f, p = _psd_rows(x, fs, "welch", psd_options.pop("window", None), segment_duration,
                     psd_options.pop("overlap", 0.5), psd_options.pop("detrend", "constant"))
    if psd_options:
        raise TypeError(f"unexpected keyword arguments {sorted(psd_options)}")
    return resonance_from_psd(f, p, fmin, fmax)


# --------------------------------------------------------------------------
# Particle time scale
# --------------------------------------------------------------------------
def particle_timescale(diameter, kn=None, density=None):
    r"""Particle deformation time scale tau_p (seed Eq. tau_p).

    .. math:: \tau_p = \frac{d}{\sqrt{k_n / (\rho_s d)}} = \sqrt{\rho_s d^3 / k_n}.

    It equals sqrt(6/pi) sqrt(m/k_n) for a sphere of mass m, so it is of the
    order of the contact duration. ``f_mean * tau_p`` collapses the two
    grain sizes of the seed onto one curve of I.

    Parameters
    ----------
    diameter : float, array_like or xarray.Dataset
        Grain diameter d (m), > 0. A run Dataset supplies ``diameter``,
        ``kn`` and ``density`` from its attrs.
    kn : float or array_like
        Normal contact stiffness k_n (N/m), > 0.
    density : float or array_like
        Grain density rho_s (kg/m^3), > 0.

    Returns
    -------
    float or numpy.ndarray
        tau_p (s), broadcast over the inputs.

    Examples
    --------
    >>> round(particle_timescale(5e-3, 1e6, 2500.0), 9)
    1.7678e-05

    References
    ----------
    .. [1] Zrelak, Breard & Dufek, *JGR: Earth Surface*, Eq. (tau_p).
    """
    if isinstance(diameter, xr.Dataset):
        attrs = diameter.attrs
        missing = [k for k in ("diameter", "kn", "density") if k not in attrs]
        if missing:
            raise ValueError(f"diameter: the Dataset lacks attrs {missing} needed for tau_p")
        kn = attrs["kn"] if kn is None else kn
        density = attrs["density"] if density is None else density
        diameter = attrs["diameter"]
    if kn is None or density is None:
        raise TypeError("particle_timescale needs kn (N/m) and density (kg/m^3)")
    values = {}
    for name, value, unit in (("diameter", diameter, "m"), ("kn", kn, "N/m"), ("density", density, "kg/m^3")):
        arr = np.asarray(value)
        if arr.dtype.kind not in "iuf":
            raise TypeError(f"{name} must be a real number in {unit}; got {value!r}")
        arr = arr.astype(np.float64)
        if not np.all(np.isfinite(arr)) or np.any(arr <= 0):
            raise ValueError(f"{name} must be finite and > 0 {unit}; got {value!r}")
        values[name] = arr
    d = values["diameter"]
    tau = d / np.sqrt(values["kn"] / (values["density"] * d))
    return float(tau) if tau.ndim == 0 else tau


# --------------------------------------------------------------------------
# Spectrogram
# --------------------------------------------------------------------------
@renamed(sample_rate="sampling_rate")
def spectrogram(force, sampling_rate=None, *, segment_duration=None, overlap=0.5, window="hann",
                detrend="constant", component="force_y"):
    """Spectrogram of a force record: the PSD of successive segments.

    Parameters
    ----------
    force : array_like, xarray.DataArray or xarray.Dataset
        Force record (N), 1-D in time.
    sampling_rate : float, optional
        Sampling rate (Hz), > 0; from the xarray metadata when None.
    segment_duration : float, optional
        Segment length (s); default 1/32 of the record (at least 8 samples).
    overlap : float
        Fraction of a segment shared with the next, in [0, 1); default 0.5.
    window : str, tuple or array_like
        Data window (dimensionless); default ``"hann"``.
    detrend : {"constant", "linear"}
        Removed from each segment before transforming (N).
    component : str
        Dataset variable; default ``"force_y"``.

    Returns
    -------
    xarray.DataArray, dims ("frequency", "time")
        One-sided PSD of each segment (N^2/Hz), normalised as :func:`psd`
        (each column integrates to its segment's variance in expectation).
        ``time`` is the segment centre (s) from the start of the record (plus
        the first value of a numeric ``time`` coordinate, where there is one).

    References
    ----------
    .. [1] Zrelak, Breard & Dufek, *JGR: Earth Surface*, Fig. SPGRM(c).
    .. [2] Welch (1967), *IEEE Trans. Audio Electroacoust.* 15(2), 70-73.
    """
    x, fs = records.force_series(force, sampling_rate, component)
    if detrend not in _DETRENDS:
        raise ValueError(f"detrend must be one of {_DETRENDS}; got {detrend!r}")
    n = x.size
    if segment_duration is None:
        nperseg = max(min(n, 8), n // 32)
    else:
        nperseg = segment_samples(n, fs, segment_duration)
    noverlap = overlap_samples(nperseg, overlap)
    w = window_samples(window, nperseg)
    f, t, sxx = scipy.signal.spectrogram(x, fs=fs, window=w, nperseg=nperseg, noverlap=noverlap,
                                         detrend=detrend, scaling="density", mode="psd")
    t0 = 0.0
    if isinstance(force, (xr.Dataset, xr.DataArray)) and "time" in force.coords:
        first = np.asarray(force["time"].values)[:1]
        if first.size and first.dtype.kind in "iuf":
            t0 = float(first[0])
    name = records.component_name(component) if isinstance(force, xr.Dataset) else (getattr(force, "name", None) or "force")
    return xr.DataArray(
        sxx,
        dims=("frequency", "time"),
        coords={
            "frequency": ("frequency", f, {"units": "Hz", "long_name": "frequency"}),
            "time": ("time", t + t0, {"units": "s", "long_name": "time"}),
        },
        name=f"psd_{name}",
        attrs={
            "units": PSD_UNITS,
            "long_name": "power spectral density",
            "sampling_rate": fs,
            "segment_duration": nperseg / fs,
            "overlap": noverlap / nperseg,
            "history": "basalseis.analysis.spectra.spectrogram: one-sided Welch-normalised segment periodograms",
        },
    )


# --------------------------------------------------------------------------
# Error against record length
# --------------------------------------------------------------------------
_METRICS = ("fluctuation", "mean_frequency", "corner_frequency")
_METRIC_UNITS = {"fluctuation": "1", "mean_frequency": "Hz", "corner_frequency": "Hz"}


def _segment_metrics(x, fs, fmin, fmax):
    """Lambda, f_mean and f_c of one segment; NaN where undefined."""
    mean = float(np.mean(x))
    f, p = _psd_rows(x, fs, "periodogram", None, None, 0.5, "constant")
    out = np.full(3, np.nan)
    top = f[-1] if fmax is None else min(float(fmax), float(f[-1]))
    if fmin < top and mean != 0.0:
        out[0] = fluctuation_from_psd(f, p, mean, fmin, top)
    if np.any(p[1:] > 0):
        out[1] = mean_frequency_from_psd(f, p)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        try:
            out[2] = corner_frequency(x, fs)
        except ValueError:
            pass
    return out


@renamed(sample_rate="sampling_rate")
def record_error(force, sampling_rate=None, durations=None, *, fmin=REFERENCE_FMIN, fmax=None,
                 component="force_y", min_segments=4):
    r"""Error of Lambda, f_mean and f_c against record length, from independent segments.

    The record is cut into ``M = floor(T_total / T)`` non-overlapping
    segments of each duration ``T``; every segment is analysed as if it were
    the whole record (Lambda and f_mean from its periodogram, f_c from
    :func:`corner_frequency`'s default Welch estimate). For each ``T`` the
    result holds

    * ``<metric>_spread``: the standard deviation of the segment values
      (ddof = 1) -- the random error of a record of duration ``T``;
    * ``<metric>_bias``: mean of the segment values minus the value from the
      whole record -- the systematic error of a short record. For Lambda it
      is mostly the power between ``fmin`` and ``1/T`` that a segment of
      length ``T`` cannot resolve (its lowest non-zero frequency is
      ``1/T``), so it is negative when ``T < 1/fmin``;
    * ``<metric>_error``: ``sqrt(spread^2 + bias^2)``, the rms error of one
      record of duration ``T`` against a record ``T_total`` long;
    * ``<metric>_relative_error``: that error over the whole-record value.

    These are the numbers behind "how long a record does a given accuracy
    cost": use :func:`required_duration` to extrapolate. The whole record
    is the reference, so errors for ``T`` near ``T_total`` are
    underestimated; ``min_segments`` keeps ``T <= T_total / 4`` by default.

    Parameters
    ----------
    force : array_like, xarray.DataArray or xarray.Dataset
        Force record (N), 1-D in time, ideally from a steady flow.
    sampling_rate : float, optional
        Sampling rate (Hz), > 0; from the xarray metadata when None.
    durations : array_like of float, optional
        Segment durations T (s); default ``T_total / 2^k`` for
        ``k = 2, 3, ...`` while a segment holds at least 256 samples (at
        most 8 durations).
    fmin, fmax : float, optional
        Lambda's band (Hz), as in :func:`fluctuation`; default 1 Hz to Nyquist.
    component : str
        Dataset variable; default ``"force_y"``.
    min_segments : int
        Smallest number of segments, >= 2; durations longer than
        ``T_total / min_segments`` are rejected. Default 4.

    Returns
    -------
    xarray.Dataset, dim ``duration`` (s)
        Variables ``n_segments`` and, for each metric in ``fluctuation``
        (dimensionless), ``mean_frequency`` (Hz), ``corner_frequency`` (Hz):
        ``<metric>_spread``, ``<metric>_bias``, ``<metric>_error`` and
        ``<metric>_relative_error``; the whole-record values in attributes
        ``<metric>``, plus ``record_duration`` (s), ``fmin`` and ``fmax`` (Hz).

    Notes
    -----
    Independent segments assume the force decorrelates within a segment;
    for a steady granular flow that holds for ``T`` much longer than the
    inverse corner frequency. For a stationary record the random part of
    the error falls as ``T^-1/2`` (Percival & Walden 1993, ch. 6, for
    averaged periodogram estimates; f_mean and Lambda are integrals of the
    periodogram, hence averages over its bins) -- :func:`required_duration`
    uses this.

    References
    ----------
    .. [1] Zrelak, Breard & Dufek, *JGR: Earth Surface*, Eqs. (Lambda), (FMEAN).
    .. [2] Percival, D. B., & Walden, A. T. (1993). *Spectral Analysis for
       Physical Applications*. Cambridge University Press.
    """
    x, fs = records.force_series(force, sampling_rate, component)
    n = x.size
    if isinstance(min_segments, bool) or not isinstance(min_segments, numbers.Integral) or min_segments < 2:
        raise ValueError(f"min_segments must be an integer >= 2, got {min_segments!r}")
    total = n / fs
    if durations is None:
        durations = [total / 2**k for k in range(2, 10) if n // 2**k >= 256]
        if not durations:
            raise ValueError(f"force: a record of {n} samples is too short for segment statistics "
                             f"(needs >= {4 * 256})")
    durations = np.atleast_1d(np.asarray(durations, dtype=np.float64))
    if durations.ndim != 1 or not np.all(np.isfinite(durations)) or np.any(durations <= 0):
        raise ValueError("durations must be positive finite segment lengths (s)")
    if np.any(durations > total / min_segments * (1 + 1e-9)):
        raise ValueError(f"durations must be <= record duration / min_segments = "
                         f"{total / min_segments:.6g} s; got max {durations.max():.6g} s")
    full = _segment_metrics(x, fs, fmin, fmax)
    rows = np.full((durations.size, 3, 3), np.nan)  # duration, metric, (spread, bias, error)
    counts = np.zeros(durations.size, dtype=np.int64)
    for k, T in enumerate(durations):
        m = int(round(T * fs))
        if m < 8:
            raise ValueError(f"durations: {T:.3g} s holds fewer than 8 samples at {fs:g} Hz")
        nseg = n // m
        counts[k] = nseg
        values = np.array([_segment_metrics(x[i * m:(i + 1) * m], fs, fmin, fmax) for i in range(nseg)])
        for j in range(3):
            v = values[:, j]
            v = v[np.isfinite(v)]
            if v.size >= 2:
                spread = float(np.std(v, ddof=1))
                bias = float(np.mean(v) - full[j])
                rows[k, j] = (spread, bias, math.hypot(spread, bias))
    data = {"n_segments": ("duration", counts, {"units": "1", "long_name": "number of independent segments"})}
    for j, name in enumerate(_METRICS):
        unit = _METRIC_UNITS[name]
        label = name.replace("_", " ")
        data[f"{name}_spread"] = ("duration", rows[:, j, 0],
                                  {"units": unit, "long_name": f"standard deviation of {label} over segments"})
        data[f"{name}_bias"] = ("duration", rows[:, j, 1],
                                {"units": unit, "long_name": f"mean segment {label} minus whole-record value"})
        data[f"{name}_error"] = ("duration", rows[:, j, 2],
                                 {"units": unit, "long_name": f"rms error of {label} from one record"})
        data[f"{name}_relative_error"] = ("duration", rows[:, j, 2] / abs(full[j]),
                                          {"units": "1", "long_name": f"relative rms error of {label}"})
    attrs = {name: float(full[j]) for j, name in enumerate(_METRICS)}
    attrs.update(record_duration=total, fmin=float(fmin), fmax=float(fs / 2 if fmax is None else fmax),
                 sampling_rate=fs,
                 history="basalseis.analysis.spectra.record_error: independent non-overlapping segments")
    return xr.Dataset(data, coords={"duration": ("duration", durations, {"units": "s",
                                                                            "long_name": "record duration"})},
                      attrs=attrs)


def required_duration(errors, metric="fluctuation", relative_error=0.1):
    r"""Record duration (s) that gives ``metric`` a chosen relative random error.

    Fits ``spread = C T^-1/2`` to the segment spreads of
    :func:`record_error` (least squares in log space, slope fixed at -1/2,
    i.e. ``C`` is the geometric mean of ``spread * sqrt(T)``) and solves
    ``C T^-1/2 = relative_error * |value|``. The bias of short records is
    not extrapolated: check ``<metric>_bias`` at the durations you consider.

    Parameters
    ----------
    errors : xarray.Dataset
        Output of :func:`record_error`.
    metric : {"fluctuation", "mean_frequency", "corner_frequency"}
        Which metric.
    relative_error : float
        Target relative error (dimensionless), in (0, 1).

    Returns
    -------
    float
        Duration T (s); NaN when no spread is finite.
    """
    if metric not in _METRICS:
        raise ValueError(f"metric must be one of {_METRICS}, got {metric!r}")
    if not 0.0 < float(relative_error) < 1.0:
        raise ValueError(f"relative_error must be in (0, 1), got {relative_error!r}")
    spread = np.asarray(errors[f"{metric}_spread"].values, dtype=np.float64)
    T = np.asarray(errors["duration"].values, dtype=np.float64)
    ok = np.isfinite(spread) & (spread > 0)
    if not np.any(ok):
        return float("nan")
    c = float(np.exp(np.mean(np.log(spread[ok] * np.sqrt(T[ok])))))
    return (c / (float(relative_error) * abs(errors.attrs[metric]))) ** 2
