"""Green's functions from the force plate to a seismic station.

A Green's function here is the ground displacement at a station per unit force
applied by the flow on the ground surface. Every class is a :class:`Green` and
offers the same two things: ``transfer(frequency, motion)``, the complex
displacement transfer function in m/N (for PSD forward models and, through an
inverse FFT, for time series), ``first_arrival()``, the earliest time at
which energy reaches the station, and ``last_arrival(max_frequency)``, the time
by which it has all arrived (:func:`response_end`, which sizes the padding of
a transient synthesis).

* :class:`RayleighGreen` -- the far-field Rayleigh-wave model of Tsai et al.
  (2012) with power-law dispersion and attenuation, the model of eseis'
  ``model_bedload`` and of Gimbert et al. (2014), with optional Love waves
  for the transverse channel; its N and ellipticity default to those of a
  half-space of given Poisson ratio (:func:`rayleigh_constants`). The
  parameters are mapped to Tsai's, Gimbert's and eseis' names in
  ``docs/seismic_conventions.md``. It is implemented in
  :mod:`basalseis.seismic.rayleigh` and re-exported here.
* :class:`LambGreen` -- the exact response of a homogeneous elastic half-space
  to a point force on its surface (Lamb's problem): P, S and Rayleigh waves and
  the near field, for any Poisson ratio in [0, 1/2). It is implemented in
  :mod:`basalseis.seismic.lamb` and re-exported here.
* :class:`EmpiricalGreen` -- a measured impulse response (an ObsPy Trace), as
  Allstadt et al. (2020) obtained from impacts of known impulse.
* :class:`Footprint` and :func:`footprint` -- a footprint that is not small
  against the distance, as a sum of sub-areas each at its own distance and
  azimuth.

This is the public module of the Green's functions. The base class
:class:`Green` and :func:`response_end` live in :mod:`basalseis.seismic.base`,
below every Green's function and the synthesis, and are re-exported here; this
module imports the implementations, none of which imports it.

Conventions
-----------
Axes are those of the run (see ``basalseis.scenes.simulation``): x streamwise, y
normal to the plate, z spanwise. The flow pushes on the ground with the basal
force, so the Green's function is driven by the *plate force*:

* row 0 of ``transfer``: ``force_x``, the streamwise (horizontal) force, N;
* row 1: ``force_y``, the plate-normal force, positive *pressing into the
  ground* (a downward force on the ground surface), N;
* row 2: ``force_z``, the spanwise (horizontal) force, N.

The station lies on the surface at ``distance`` (m) from the source and at
``azimuth`` (degrees) measured from +x towards +z. Its channels are

* ``"Z"``: vertical displacement, positive **up**;
* ``"R"``: radial displacement, positive **away from the source**;
* ``"T"``: transverse displacement, positive towards azimuth + 90 degrees
  (the direction -sin(az) x + cos(az) z).

A horizontal force is split into its radial part ``cos(az) F_x + sin(az) F_z``
(which excites Rayleigh waves) and its transverse part
``-sin(az) F_x + cos(az) F_z`` (which excites SH/Love waves).

Fourier convention (numpy's): the force spectrum is
``F_c(f) = np.fft.rfft(force_c) / fs`` (forward sign exp(-2 pi i f t), N s),
the displacement spectrum is ``U(f) = sum_c transfer[c] * F_c(f)`` (m s) and
``u(t) = np.fft.irfft(U * fs)`` (m). With this sign a wave that travels to the
station in time tau carries the factor exp(-2 pi i f tau); the opposite sign
is the classic bug that makes a response acausal. At f = 0 every transfer
function is zero: a static load radiates nothing, and the force's mean is
removed before synthesis.

References
----------
.. [1] Tsai, V. C., Minchew, B., Lamb, M. P., & Ampuero, J.-P. (2012). A
   physical model for seismic noise generation from sediment transport in
   rivers. *Geophysical Research Letters*, 39, L02404.
.. [2] Gimbert, F., Tsai, V. C., & Lamb, M. P. (2014). A physical model for
   seismic noise generation by turbulent flow in rivers. *Journal of
   Geophysical Research: Earth Surface*, 119, 2209-2238.
.. [3] Pekeris, C. L. (1955). The seismic surface pulse. *Proceedings of the
   National Academy of Sciences*, 41(7), 469-480.
.. [4] Chao, C. C. (1960). Dynamical response of an elastic half-space to
   tangential surface loadings. *Journal of Applied Mechanics*, 27, 559-567.
.. [5] Johnson, L. R. (1974). Green's function for Lamb's problem.
   *Geophysical Journal of the Royal Astronomical Society*, 37, 99-131.
.. [6] Kausel, E. (2013). Lamb's problem at its simplest. *Proceedings of the
   Royal Society A*, 469, 20120462.
.. [7] Aki, K., & Richards, P. G. (2002). *Quantitative Seismology* (2nd ed.).
   University Science Books. Sections 2.3 (reciprocity) and 7.4 (surface-wave
   Green's functions).
.. [8] Allstadt, K. E., Farin, M., Iverson, R. M., Obryk, M. K., Kean, J. W.,
   Tsai, V. C., Rapstine, T. D., & Logan, M. (2020). Measuring basal force
   fluctuations of debris flows using seismic recordings and empirical Green's
   functions. *Journal of Geophysical Research: Earth Surface*, 125,
   e2020JF005590.
"""
from __future__ import annotations

import math
import numbers

import numpy as np

from .. import checks
from .._deprecation import renamed
from .base import ARRIVAL_ENERGY_FRACTION, MOTIONS, Green, _dtft, _frequency, _motion, response_end
from .lamb import LambGreen
from .rayleigh import (
    DEFAULT_POISSON_RATIO,
    LAW_MIN_PHASE_VELOCITY,
    POISSON_ELLIPTICITY,
    PhaseVelocityLawWarning,
    RayleighGreen,
    rayleigh_constants,
)

__all__ = [
    "MOTIONS",
    "POISSON_ELLIPTICITY",
    "DEFAULT_POISSON_RATIO",
    "LAW_MIN_PHASE_VELOCITY",
    "PhaseVelocityLawWarning",
    "rayleigh_constants",
    "ARRIVAL_ENERGY_FRACTION",
    "response_end",
    "Green",
    "RayleighGreen",
    "LambGreen",
    "EmpiricalGreen",
    "Footprint",
    "footprint",
]

#: Units of an :class:`EmpiricalGreen` record and the power of 2 pi i f that turns displacement into them.
_OUTPUTS = {"DISP": 0, "VEL": 1, "ACC": 2}


# --------------------------------------------------------------------------
# Measured impulse responses
# --------------------------------------------------------------------------
class EmpiricalGreen(Green):
    """A measured impulse response (empirical Green's function).

    The ground motion recorded at the station after an impulse of known size
    at the source, as Allstadt et al. (2020) [8]_ measured with impacts of
    known momentum. ``transfer`` is its Fourier transform per unit impulse.

    Parameters
    ----------
    trace : obspy.Trace or obspy.Stream
        The recorded motion with the instrument response removed, one trace
        per channel (all at one sampling rate). The last letter of each
        channel code (Z, R or T) names its motion, unless ``motion`` is given
        for a single trace; rotate N/E records to R/T first.
    component : {"x", "y", "z"}
        Direction of the impulse in plate axes: "y" (default) is a vertical
        impact, positive into the ground; "x", "z" are horizontal.
    impulse : float
        The impulse delivered, N s (e.g. mass times change of velocity of a
        dropped block), non-zero; its sign is that of the force along
        ``component``.
    output : {"DISP", "VEL", "ACC"}
        What the trace holds: displacement (m), velocity (m/s) or
        acceleration (m/s^2). Velocity and acceleration are integrated in the
        frequency domain (divided by 2 pi i f once or twice).
    origin : obspy.UTCDateTime, optional
        Time of the impulse; default the start of the (first) trace.
    distance : float, optional
        Source-station distance, m; default ``trace.stats.distance`` where
        present, else None (unknown).
    azimuth : float
        Station azimuth, degrees from +x towards +z (metadata only).
    motion : {"Z", "R", "T"}, optional
        Channel of a single trace whose code does not end in Z, R or T.

    Notes
    -----
    With h_n the samples (per unit impulse) at t_n = t_0 + n dt after the
    impulse, ``transfer = sum_n h_n exp(-2 pi i f t_n) dt`` (m/N), which for a
    trace built as ``Green.impulse_response`` gives back the original transfer
    exactly on its FFT grid. Above the trace's Nyquist frequency the transfer
    is zero (the measurement is band-limited). Rows of force components other
    than ``component`` are zero: one impact says nothing about the response to
    the others. Asking for a channel that was not measured is a ValueError.

    References
    ----------
    .. [8] Allstadt, K. E., et al. (2020). Measuring basal force fluctuations
       of debris flows using seismic recordings and empirical Green's
       functions. *JGR Earth Surface*, 125, e2020JF005590.
    """

    def __init__(self, trace, *, component="y", impulse=1.0, output="DISP", origin=None, distance=None,
                 azimuth=0.0, motion=None):
        from obspy import Stream, Trace, UTCDateTime

        if isinstance(trace, Trace):
            traces = [trace]
        elif isinstance(trace, Stream):
            traces = list(trace)
        else:
            raise TypeError(f"trace must be an obspy Trace or Stream; got {type(trace).__name__}")
        if not traces:
            raise ValueError("trace: the Stream is empty")
        if component not in ("x", "y", "z"):
            raise ValueError(f"component must be 'x', 'y' or 'z' (the force direction in plate axes); "
                             f"got {component!r}")
        self.component = component
        self.impulse = checks.number(impulse, "impulse", "N s")
        if self.impulse == 0.0:
            raise ValueError("impulse must be a non-zero impulse in N s; got 0.0")
        if output not in _OUTPUTS:
            raise ValueError(f"output must be one of {tuple(_OUTPUTS)} (m, m/s, m/s^2); got {output!r}")
        self.output = output
        if motion is not None and len(traces) != 1:
            raise ValueError("motion can only be given for a single trace; name the channels of a Stream Z, R, T")
        self.sampling_rate = float(traces[0].stats.sampling_rate)
        origin = traces[0].stats.starttime if origin is None else UTCDateTime(origin)
        self.origin = origin
        self._data = {}
        for tr in traces:
            letter = _motion(motion) if motion is not None else tr.stats.channel[-1:].upper()
            if letter not in MOTIONS:
                raise ValueError(f"trace {tr.id}: channel {tr.stats.channel!r} does not end in Z, R or T; rotate "
                                 f"it or pass motion=")
            if letter in self._data:
                raise ValueError(f"trace: two traces for channel {letter!r}")
            if float(tr.stats.sampling_rate) != self.sampling_rate:
                raise ValueError("trace: all traces must share one sampling rate")
            data = np.asarray(tr.data, dtype=np.float64)
            if data.size < 2 or not np.all(np.isfinite(data)):
                raise ValueError(f"trace {tr.id}: needs at least 2 finite samples")
            self._data[letter] = (data / self.impulse, float(tr.stats.starttime - origin))
        if distance is None:
            distance = traces[0].stats.get("distance", None)
        self.distance = None if distance is None else checks.number(distance, "distance", "m", at_least=0.0)
        self.azimuth = checks.number(azimuth, "azimuth", "degrees")

    @property
    def motions(self):
        """Channels measured, a tuple of "Z", "R", "T"."""
        return tuple(m for m in MOTIONS if m in self._data)

    def transfer(self, frequency, motion="Z"):
        """Complex displacement transfer function, m/N, shape (3, n_freq).

        The Fourier transform (numpy's sign) of the measured displacement per
        unit impulse, in the row of ``component``; other rows zero. Zero at
        f = 0 and above the trace's Nyquist frequency.

        Parameters
        ----------
        frequency : array_like
            Frequencies, Hz, >= 0.
        motion : {"Z", "R", "T"}
            Station channel; must be one of :attr:`motions`.

        Returns
        -------
        numpy.ndarray
            Complex128, shape (3, n_freq), m/N.
        """
        f = _frequency(frequency)
        motion = _motion(motion)
        if motion not in self._data:
            raise ValueError(f"motion {motion!r} was not measured; this EmpiricalGreen holds {self.motions}")
        data, start = self._data[motion]
        dt = 1.0 / self.sampling_rate
        out = np.zeros((3, f.size), dtype=np.complex128)
        band = (f > 0) & (f <= 0.5 * self.sampling_rate)
        fb = f[band]
        g = _dtft(data, dt, fb) * dt * np.exp(-2j * np.pi * fb * start)
        g = g / (2j * np.pi * fb) ** _OUTPUTS[self.output]
        out["xyz".index(self.component), band] = g
        return out

    def first_arrival(self, fraction=None):
        """Time after the impulse at which the record's energy first exceeds ``fraction`` of its total, s.

        Parameters
        ----------
        fraction : float, optional
            Fraction of the summed squared samples (over all channels'
            records, as stored); default :data:`ARRIVAL_ENERGY_FRACTION`.
            Noise before the arrival makes this earlier, never later.
        """
        fraction = ARRIVAL_ENERGY_FRACTION if fraction is None else \
            checks.number(fraction, "fraction", "", above=0.0, below=1.0)
        times = []
        for data, start in self._data.values():
            energy = np.cumsum(data ** 2)
            k = int(np.searchsorted(energy, fraction * energy[-1], side="right"))
            times.append(start + min(k, data.size - 1) / self.sampling_rate)
        return float(min(times))

    def last_arrival(self, max_frequency, min_frequency=None, derivative=0):
        """End of the longest recorded response, s after the impulse (see :meth:`Green.last_arrival`).

        Parameters and returns as :meth:`Green.last_arrival`; the band does not matter here.
        """
        checks.number(max_frequency, "max_frequency", "Hz", above=0.0)
        return float(max(start + data.size / self.sampling_rate for data, start in self._data.values()))

    def __repr__(self):
        return (f"EmpiricalGreen(motions={self.motions!r}, component={self.component!r}, impulse={self.impulse!r}, "
                f"sampling_rate={self.sampling_rate!r}, distance={self.distance!r}, azimuth={self.azimuth!r})")


# --------------------------------------------------------------------------
# Extended footprints
# --------------------------------------------------------------------------
class Footprint(Green):
    """A force spread over several sub-areas: a weighted sum of Green's functions.

    Parameters
    ----------
    greens : sequence of Green
        One Green's function per sub-area, each with its own distance and
        azimuth.
    weights : array_like, optional
        Fraction of the total force that each sub-area carries (default
        equal, 1/n each).
    distance : float, optional
        Centre distance, m (metadata; default the weighted mean distance).
    azimuth : float, optional
        Azimuth of the station from the footprint centre, degrees (metadata;
        default that of the first sub-area).

    Notes
    -----
    :meth:`transfer` is ``sum_j w_j G_j``: every sub-area carries the same
    force record scaled by w_j, in phase (coherent forcing). Where the
    footprint is small against the wavelength this is the point Green's
    function; where it is not, the phases of the sub-areas spread and the sum
    averages down (the footprint's array factor). For forces uncorrelated in
    space -- the assumption of ``basalseis.analysis.upscale`` -- the station PSD adds
    in power instead: use :meth:`power`.
    """

    def __init__(self, greens, weights=None, *, distance=None, azimuth=None):
        greens = list(greens)
        if not greens or not all(isinstance(g, Green) for g in greens):
            raise TypeError("greens must be a non-empty sequence of Green's functions (basalseis.seismic.green)")
        if weights is None:
            weights = np.full(len(greens), 1.0 / len(greens))
        weights = np.asarray(weights, dtype=np.float64)
        if weights.shape != (len(greens),) or not np.all(np.isfinite(weights)):
            raise ValueError(f"weights must be {len(greens)} finite numbers (one per Green's function)")
        self.greens, self.weights = greens, weights
        if distance is None:
            known = [g.distance for g in greens]
            distance = float(np.dot(weights, known) / weights.sum()) if None not in known else None
        self.distance = None if distance is None else checks.number(distance, "distance", "m", at_least=0.0)
        self.azimuth = checks.number(greens[0].azimuth if azimuth is None else azimuth, "azimuth", "degrees")

    def transfer(self, frequency, motion="Z"):
        """Coherent sum ``sum_j w_j G_j.transfer``, m/N, shape (3, n_freq).

        Rows, channels and Fourier convention as :meth:`Green.transfer`. Each
        channel is that of the sub-area's own source-station geometry, so R and
        T are relative to each sub-area; for a footprint small against its
        distance they coincide with those of the centre.
        """
        f = _frequency(frequency)
        motion = _motion(motion)
        out = np.zeros((3, f.size), dtype=np.complex128)
        for w, g in zip(self.weights, self.greens):
            out += w * g.transfer(f, motion)
        return out

    def power(self, frequency, motion="Z"):
        """Incoherent sum ``sum_j w_j |G_j|^2``, m^2/N^2, shape (3, n_freq).

        The station displacement PSD per unit force PSD (both one-sided) when
        each sub-area carries an independent force whose PSD is the fraction
        w_j of the total: PSD_u(f) = sum_c power[c] * PSD_F,c(f).
        """
        f = _frequency(frequency)
        motion = _motion(motion)
        out = np.zeros((3, f.size))
        for w, g in zip(self.weights, self.greens):
            out += w * np.abs(g.transfer(f, motion)) ** 2
        return out

    @property
    def motions(self):
        """Channels that every sub-area's Green's function models."""
        return tuple(m for m in MOTIONS if all(m in g.motions for g in self.greens))

    def first_arrival(self):
        """Earliest first arrival among the sub-areas, s."""
        return float(min(g.first_arrival() for g in self.greens))

    def __repr__(self):
        return f"Footprint({len(self.greens)} sub-areas, distance={self.distance!r}, azimuth={self.azimuth!r})"


@renamed(area="footprint_area")
def footprint(green_class, footprint_area, centre_distance, n=8, *, azimuth=0.0, **kwargs):
    """Green's function of a rectangular footprint, summed over n x n sub-areas.

    Parameters
    ----------
    green_class : type
        A Green's function class taking ``distance`` and ``azimuth``
        (:class:`RayleighGreen`, :class:`LambGreen`).
    footprint_area : float or (float, float)
        Footprint footprint_area, m^2 (a square aligned with x and z), or its
        (length along x, width along z) in m.
    centre_distance : float
        Distance from the footprint centre to the station, m; the station
        must lie outside the footprint.
    n : int or (int, int)
        Sub-areas per side (along x, along z); choose them smaller than a
        quarter of the shortest wavelength of interest (8).
    azimuth : float
        Azimuth of the station from the centre, degrees from +x towards +z.
    **kwargs
        Passed to ``green_class`` (velocities, density, ...).

    Returns
    -------
    Footprint
        Sub-footprint_area (i, j) is the rectangle centred at x_i, z_j (the grid of cell
        centres); it carries the force fraction 1/(n_x n_z) and has its own
        distance and azimuth to the station. ``Footprint.transfer`` is the
        coherent sum, ``Footprint.power`` the incoherent one.
    """
    if not (isinstance(green_class, type) and issubclass(green_class, Green)) or green_class in (
            Green, Footprint, EmpiricalGreen):
        raise TypeError(f"green_class must be a Green's function class that takes distance and azimuth "
                        f"(RayleighGreen, LambGreen); got {green_class!r}")
    if isinstance(footprint_area, (tuple, list, np.ndarray)):
        if len(footprint_area) != 2:
            raise ValueError(f"footprint_area must be an footprint_area in m^2 or (length, width) in m; got {footprint_area!r}")
        length = checks.number(footprint_area[0], "footprint_area[0] (length along x)", "m", above=0.0)
        width = checks.number(footprint_area[1], "footprint_area[1] (width along z)", "m", above=0.0)
    else:
        length = width = math.sqrt(checks.number(footprint_area, "footprint_area", "m^2", above=0.0))
    counts = n if isinstance(n, (tuple, list)) else (n, n)
    if len(counts) != 2 or any(isinstance(c, (bool, np.bool_)) or not isinstance(c, numbers.Integral) or c < 1
                               for c in counts):
        raise ValueError(f"n must be an integer >= 1 or a pair of them (sub-areas along x, z); got {n!r}")
    nx, nz = int(counts[0]), int(counts[1])
    centre_distance = checks.number(centre_distance, "centre_distance", "m", above=0.0)
    azimuth = checks.number(azimuth, "azimuth", "degrees")
    az = math.radians(azimuth)
    sx, sz = centre_distance * math.cos(az), centre_distance * math.sin(az)
    if abs(sx) <= length / 2 and abs(sz) <= width / 2:
        raise ValueError(f"centre_distance ({centre_distance:g} m at azimuth {azimuth:g} deg) puts the station inside "
                         f"the {length:g} m x {width:g} m footprint; it must lie outside")
    xs = (np.arange(nx) + 0.5) * (length / nx) - length / 2
    zs = (np.arange(nz) + 0.5) * (width / nz) - width / 2
    greens = []
    for x in xs:
        for z in zs:
            dx, dz = sx - x, sz - z
            greens.append(green_class(distance=math.hypot(dx, dz), azimuth=math.degrees(math.atan2(dz, dx)), **kwargs))
    return Footprint(greens, distance=centre_distance, azimuth=azimuth)
