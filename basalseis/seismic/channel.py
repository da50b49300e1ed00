"""Sources along a channel: line sources and a flow passing a station.

Debris flows and rivers run in channels. Their basal forces act over a strip
that can be kilometres long against a station tens to hundreds of metres
away, so the point Green's function of :mod:`basalseis.seismic.green` and the
footprint sums of :func:`~basalseis.seismic.green.footprint` (which would need
a strip of about 1e6 m, to leave out 1e-6 of the energy of a channel at 0.1 Hz
and 600 m)
are the wrong tools. Here the station PSD is the incoherent sum of point
responses along the channel (forces uncorrelated in space, the assumption of
:mod:`basalseis.analysis.upscale` and of Tsai et al. 2012, Eq. 5):

* :func:`line_source_psd` -- the ground PSD at a station ``distance`` m from
  a straight channel: infinite, or a segment of given length and offset.
* :func:`flow_force_psd` -- the basal force PSD per unit area of a flow of
  given inertial number and grain size, from the regime table or a run,
  upscaled by the footprint model (:func:`basalseis.analysis.upscale.scale_psd`).
* :func:`passing_psd` -- the station PSD over time while a flow front of
  given length, width and speed runs past (a model spectrogram), each part of
  the flow at its own distance and emission time.
* :func:`passing_flow` -- the same as an ObsPy Stream (Gaussian noise with
  that evolving PSD, through the instrument), and :func:`plot_passing`.

Geometry
--------
The channel is the x axis (x streamwise, the flow direction); the station
lies on the surface at perpendicular distance ``distance`` (r0) from it, on
the +z side, at the foot of the perpendicular x = 0. A point of the channel at
x is at r = sqrt(r0^2 + x^2) from the station; with x = r0 sinh(s), dx / r =
ds and r = r0 cosh(s), which turns Tsai's line integral into
int exp(-beta cosh s) ds, beta = 2 pi f r0 / (v_u Q) (their Eq. 5):

* infinite channel: 2 K_0(beta) exactly (Gradshteyn & Ryzhik 3.337.1 /
  Abramowitz & Stegun 9.6.24); Tsai et al. (2012) and eseis' ``model_bedload``
  and ``model_turbulence`` use the closed-form approximation
  chi(beta) = 2 ln(1 + 1/beta) e^(-2 beta) + (1 - e^(-beta)) e^(-beta)
  sqrt(2 pi / beta), which differs from 2 K_0 by -0.48 to +0.08 dB over
  0.1-20 Hz at 600 m (eseis' documentation example);
* a segment: adaptive quadrature (:func:`scipy.integrate.quad_vec`).

PSDs
----
All PSDs are one-sided (``sum P df`` = variance, as :mod:`basalseis.analysis.spectra`).
Tsai et al. (2012) and eseis write their level with the two-sided force PSD of
the impacts (the impulse rate times the squared impulse), so for the same
physical source basalseis' level is **twice** theirs (+3.01 dB); with eseis'
chi(beta) the difference is chi / (2 K_0) on top. See
``docs/seismic_conventions.md``.

References
----------
.. [1] Tsai, V. C., Minchew, B., Lamb, M. P., & Ampuero, J.-P. (2012). A
   physical model for seismic noise generation from sediment transport in
   rivers. *Geophysical Research Letters*, 39, L02404, Eqs. (4)-(5).
.. [2] Gimbert, F., Tsai, V. C., & Lamb, M. P. (2014). A physical model for
   seismic noise generation by turbulent flow in rivers. *JGR Earth Surface*,
   119, 2209-2238.
.. [3] Dietze, M. (2018). The R package 'eseis' -- a software toolbox for
   environmental seismology. *Earth Surface Dynamics*, 6, 669-686
   (``model_bedload``, ``model_turbulence``).
.. [4] Abramowitz, M., & Stegun, I. A. (1964). *Handbook of Mathematical
   Functions*, 9.6.24 (K_0 as an integral of exp(-x cosh t)).
.. [5] Zrelak, P., Breard, E. C. P., & Dufek, J. Basal force fluctuations and
   granular rheology. *JGR: Earth Surface*, Eq. (P_sc).
"""
from __future__ import annotations

import math
import numbers

import numpy as np
import scipy.integrate
import scipy.special
import xarray as xr

from .. import __version__, checks
from . import response as _response
from .base import _frequency
from .rayleigh import RayleighGreen

__all__ = ["line_source_psd", "flow_force_psd", "passing_psd", "passing_flow", "plot_passing"]

_DERIVATIVE = {"DISP": 0, "VEL": 1, "ACC": 2}
_OUTPUTS = ("DISP", "VEL", "ACC", "COUNTS")
#: beta cosh(s) beyond which exp(-beta cosh s) is below 1e-300: the end of an "infinite" s range.
_EXPONENT_LIMIT = 690.0


# --------------------------------------------------------------------------
# Input handling
# --------------------------------------------------------------------------
def _line_psd(frequency, force_psd):
    """Frequencies (Hz) and force PSDs per metre (3, n_f), N^2/(Hz m), validated."""
    from .synthesis import _force_psd

    f = _frequency(frequency)
    if f.size == 0:
        raise ValueError("f must hold at least one frequency (Hz)")
    return _force_psd(f, force_psd, name="force_psd_per_metre", unit="N^2/(Hz m)",
                      axes="x (along the channel), y (normal), z (across)")


def _output_gain(f, output, response):
    """|output per displacement|^2 at f: (2 pi f)^(2 d), or |H_disp|^2 of the instrument."""
    if output not in _OUTPUTS:
        raise ValueError(f"output must be one of {_OUTPUTS}; got {output!r}")
    if output == "COUNTS":
        if response is None:
            raise ValueError("output='COUNTS' needs a response (a sensor preset name, Sensor, Response or Inventory)")
        return np.abs(_response.evaluate(response, f, "DISP")) ** 2
    return (2.0 * np.pi * f) ** (2 * _DERIVATIVE[output])


def _s_limits(lo, hi, r0, beta):
    """s = asinh(x / r0) at the ends; infinite ends cut where beta cosh s reaches _EXPONENT_LIMIT."""
    with np.errstate(divide="ignore"):
        top = np.arccosh(np.maximum(_EXPONENT_LIMIT / np.maximum(beta, 1e-300), 1.0))
    s_lo = np.where(np.isfinite(lo), np.arcsinh(np.where(np.isfinite(lo), lo, 0.0) / r0), -top)
    s_hi = np.where(np.isfinite(hi), np.arcsinh(np.where(np.isfinite(hi), hi, 0.0) / r0), top)
    return np.maximum(s_lo, -top), np.minimum(s_hi, top)


def _tsai_integrals(beta, s_lo, s_hi, horizontal, epsrel):
    """int exp(-beta cosh s) {1, tanh^2 s} ds over [s_lo, s_hi], element by element.

    Returns ``(i0, ix)``: i0 for vertical forces and the tanh^2 + sech^2 = 1
    split for horizontal ones (ix: the part of a force along the channel;
    i0 - ix: across it). ``horizontal=False`` skips ix (None). Each interval is
    split at s = 0, the integrand's peak, so that both pieces have it at an
    end, and both are mapped onto [0, 1] for one vector-valued adaptive
    quadrature.
    """
    beta, s_lo, s_hi = np.broadcast_arrays(*(np.asarray(a, dtype=np.float64) for a in (beta, s_lo, s_hi)))
    shape = beta.shape
    beta, s_lo, s_hi = beta.ravel(), s_lo.ravel(), s_hi.ravel()
    # the negative piece [s_lo, min(s_hi, 0)] and the positive one [max(s_lo, 0), s_hi], each from the peak side
    start = np.concatenate([np.minimum(s_hi, 0.0), np.maximum(s_lo, 0.0)])
    stop = np.concatenate([s_lo, s_hi])
    step = np.where(np.concatenate([s_lo < 0, s_hi > 0]), stop - start, 0.0)
    b2 = np.concatenate([beta, beta])
    n = beta.size

    def integrand(u):
        sv = start + step * u
        e = np.exp(-b2 * np.cosh(sv)) * np.abs(step)
        e = e[:n] + e[n:]
        if not horizontal:
            return e
        t = np.exp(-b2 * np.cosh(sv)) * np.abs(step) * np.tanh(sv) ** 2
        return np.concatenate([e, t[:n] + t[n:]])

    value, _ = scipy.integrate.quad_vec(integrand, 0.0, 1.0, epsrel=epsrel, epsabs=0.0, norm="max", limit=2000)
    if horizontal:
        return value[:n].reshape(shape), value[n:].reshape(shape)
    return value.reshape(shape), None


def _rayleigh_amplitude(green, f):
    """|G_0(r)|^2 r exp(alpha r) (m^3/N^2: the r- and Q-free part) and alpha (1/m) of a RayleighGreen at f > 0."""
    vc = green.v0 * (f / green.f0) ** (-green.xi)
    vu = vc / (1.0 + green.xi)
    q = green.q0 * (f / green.f0) ** green.eta
    k = 2.0 * np.pi * f / vc
    amplitude = (k / (8.0 * green.ground_density * vc * vu)) ** 2 * 2.0 / (np.pi * k)
    alpha = 2.0 * np.pi * f / (vu * q)
    return amplitude, alpha


# --------------------------------------------------------------------------
# Line sources
# --------------------------------------------------------------------------
def line_source_psd(f, force_psd_per_metre, distance, length=None, offset=0.0, output="VEL", *, response=None,
                    green_class=RayleighGreen, epsrel=1e-9, **green_parameters):
    r"""Ground PSD at a station ``distance`` m from a straight channel: the incoherent line integral.

    .. math::

        S_u(f) = \int_{x_1}^{x_2} \Big[ |G_{Zy}(r)|^2 S_y
                 + |G_{ZR}(r)|^2 \big(\tfrac{x^2}{r^2} S_x + \tfrac{r_0^2}{r^2} S_z\big) \Big] dx,
        \quad r = \sqrt{r_0^2 + x^2},

    the vertical ground displacement PSD (times (2 pi f)^2 per derivative of
    ``output``), with S_c the one-sided force PSD per metre of channel of
    component c, uncorrelated between components and along the channel. For
    the Rayleigh waves of Tsai et al. (2012) (:class:`RayleighGreen`, Eq. 4),
    |G(r)|^2 r e^(alpha r) does not depend on r, and with x = r0 sinh(s) the
    integral is that of Tsai's Eq. (5),

    .. math::

        S_u = N_v^2 |G_0(r_0)|^2 r_0 e^{\beta} \; S_y \int e^{-\beta\cosh s}\,ds
              + \ldots, \qquad \beta = \frac{2\pi f r_0}{v_u Q},

    which over an infinite channel is exactly :math:`2K_0(\beta)`. A segment
    is integrated adaptively (:func:`scipy.integrate.quad_vec`, relative error
    ``epsrel``). Another ``green_class`` (:class:`~basalseis.seismic.green.LambGreen`,
    or a subclass) is integrated numerically from its ``transfer`` at each
    node (finite segments only: without attenuation the infinite integral
    diverges).

    Parameters
    ----------
    f : array_like, shape (n_f,)
        Frequencies, Hz, >= 0 (the PSD is 0 at 0 Hz).
    force_psd_per_metre : array_like, shape (n_f,) or (3, n_f)
        One-sided basal force PSD per metre of channel, N^2/(Hz m): of the
        normal force ``force_y`` alone, or of ``force_x`` (along the channel),
        ``force_y``, ``force_z`` (across it). For a flow of width W with force
        PSD per area S_A (N^2/(Hz m^2)), W S_A.
    distance : float
        Perpendicular station-channel distance r0, m, > 0.
    length : float, optional
        Length of the source segment, m, > 0; None (default): an infinite
        channel.
    offset : float
        Position of the segment's centre along the channel, m, measured from
        the foot of the perpendicular in the flow direction (0: the segment is
        centred in front of the station). Ignored for an infinite channel.
    output : {"VEL", "DISP", "ACC", "COUNTS"}
        Ground velocity ((m/s)^2/Hz), displacement (m^2/Hz), acceleration
        ((m/s^2)^2/Hz), or the instrument's output (counts^2/Hz, needs
        ``response``).
    response : str, Sensor, obspy Response or Inventory, optional
        Instrument for ``output="COUNTS"``.
    green_class : type
        Green's function class taking ``distance`` and ``azimuth``
        (:class:`RayleighGreen`, default, in closed form; others numerically).
    epsrel : float
        Relative tolerance of the adaptive quadrature, in (0, 1).
    **green_parameters
        Passed to ``green_class`` (for :class:`RayleighGreen`: ``v0``, ``xi``,
        ``q0``, ``eta``, ``f0``, ``ground_density``, ``n_vertical``,
        ``n_horizontal``, ``poisson_ratio``; eseis' ``v_0``, ``x_0``,
        ``q_0``, ``e_0``, ``f_0``, ``r_s``, ``n_0``).

    Returns
    -------
    numpy.ndarray, shape (n_f,)
        One-sided PSD of the vertical (Z) channel in the unit of ``output``.

    Raises
    ------
    ValueError
        Bad shapes or ranges (named), an infinite channel without attenuation
        (``q0 = inf``: the integral diverges) or with a ``green_class`` other
        than :class:`RayleighGreen`.

    Notes
    -----
    **Against eseis.** ``model_bedload`` (Tsai et al. 2012) and
    ``model_turbulence`` (Gimbert et al. 2014) evaluate the same infinite
    line integral with the closed form chi(beta) instead of 2 K_0(beta)
    (-0.48 to +0.08 dB over 0.1-20 Hz at r0 = 600 m), and write the level
    with a two-sided force PSD: for the same impacts this function is
    2 * 2 K_0(beta) / chi(beta) times eseis (``tests/test_line_source.py``
    checks it on eseis' documentation example). Note also eseis' N: ``n_0 =
    1`` in its bedload example, where :class:`RayleighGreen` defaults to the
    half-space's 0.6204.

    References
    ----------
    .. [1] Tsai et al. (2012), *GRL* 39, L02404, Eqs. (4)-(5).
    .. [3] Dietze (2018), *Earth Surf. Dynam.* 6, 669-686.
    .. [4] Abramowitz & Stegun (1964), 9.6.24.
    """
    freq, s = _line_psd(f, force_psd_per_metre)
    r0 = checks.number(distance, "distance", "m", above=0.0)
    offset = checks.number(offset, "offset", "m")
    epsrel = checks.number(epsrel, "epsrel", "(dimensionless)", above=0.0, below=1.0)
    if length is None:
        lo, hi = -math.inf, math.inf
    else:
        length = checks.number(length, "length", "m", above=0.0)
        lo, hi = offset - length / 2.0, offset + length / 2.0
    if not (isinstance(green_class, type) and hasattr(green_class, "transfer")):
        raise TypeError(f"green_class must be a Green's function class (RayleighGreen, LambGreen); got {green_class!r}")
    out = np.zeros(freq.size)
    positive = freq > 0
    fp, sp = freq[positive], s[:, positive]
    if fp.size:
        gain = _output_gain(fp, output, response)
        horizontal = bool(np.any(sp[0] > 0) or np.any(sp[2] > 0))
        if green_class is RayleighGreen:
            green = RayleighGreen(r0, **green_parameters)
            if length is None and not np.isfinite(green.q0):
                raise ValueError("length=None (an infinite channel) needs attenuation: with q0 = inf the line "
                                 "integral diverges (as ln of the channel length); give a finite length")
            green._check_law(fp)
            amplitude, alpha = _rayleigh_amplitude(green, fp)
            beta = alpha * r0
            s_lo, s_hi = _s_limits(np.full(fp.size, lo), np.full(fp.size, hi), r0, beta)
            if length is None and not horizontal:
                i0, ix = 2.0 * scipy.special.k0(beta), None
            else:
                i0, ix = _tsai_integrals(beta, s_lo, s_hi, horizontal, epsrel)
                if length is None:
                    i0 = 2.0 * scipy.special.k0(beta)
            # |G(r)|^2 dx = amplitude exp(-alpha r) / r dx = amplitude exp(-beta cosh s) ds
            power = green.n_vertical ** 2 * sp[1] * i0
            if horizontal:
                power = power + green.n_horizontal ** 2 * (sp[0] * ix + sp[2] * (i0 - ix))
            out[positive] = amplitude * power * gain
        else:
            if length is None:
                raise ValueError(f"length=None (an infinite channel) is done in closed form for RayleighGreen only; "
                                 f"give a finite length for {green_class.__name__}")
            out[positive] = _numeric_line(green_class, green_parameters, fp, sp, r0, lo, hi, epsrel) * gain
    return out


def _numeric_line(green_class, green_parameters, f, s, r0, lo, hi, epsrel):
    """int |G_Z|^2 (force-weighted) dx over [lo, hi] from green_class's transfer at each node (m^2/Hz)."""
    s_lo, s_hi = math.asinh(lo / r0), math.asinh(hi / r0)

    def integrand(u):
        sv = s_lo + (s_hi - s_lo) * u
        r = r0 * math.cosh(sv)
        # the radial row at azimuth 0 is the Z response to a force pointing at the station
        rows = np.asarray(green_class(distance=r, azimuth=0.0, **green_parameters).transfer(f, "Z"))
        radial2, vertical2 = np.abs(rows[0]) ** 2, np.abs(rows[1]) ** 2
        t2 = math.tanh(sv) ** 2
        return (vertical2 * s[1] + radial2 * (t2 * s[0] + (1.0 - t2) * s[2])) * r * (s_hi - s_lo)

    value, _ = scipy.integrate.quad_vec(integrand, 0.0, 1.0, epsrel=epsrel, epsabs=0.0, norm="max", limit=2000)
    return value


# --------------------------------------------------------------------------
# The flow's basal force per unit area
# --------------------------------------------------------------------------
def _loglog(f_new, f_known, p_known):
    """Log-log interpolation; held flat beyond the known range (white extrapolation)."""
    keep = (f_known > 0) & np.isfinite(p_known) & (p_known > 0)
    if not np.any(keep):
        raise ValueError("the force spectrum has no positive, finite values to interpolate")
    fk, pk = f_known[keep], p_known[keep]
    order = np.argsort(fk)
    fk, pk = fk[order], pk[order]
    out = np.zeros(np.shape(f_new))
    positive = f_new > 0
    out[positive] = 10.0 ** np.interp(np.log10(f_new[positive]), np.log10(fk), np.log10(pk))
    return out, float(fk[0]), float(fk[-1])


def flow_force_psd(frequency, inertial_number=None, diameter=None, *, normal_stress=None, table=None, run=None,
                   scene="shear_cell", component="force_y"):
    r"""Basal normal-force PSD per unit area of a flow, N^2/(Hz m^2), from the regime table or a run.

    From the regime table (:func:`basalseis.regimes.table.load_table`): the
    rows of ``scene`` whose grain diameter is closest to ``diameter`` (within a
    factor 1.5), their tabulated spectra ``psd`` (the force PSD over <F>^2,
    Hz^-1, seed Eq. PSD) interpolated linearly in log10 I between the two
    rows that bracket ``inertial_number`` and log-log in frequency, times
    <F>^2 = (normal_stress * plate_area)^2, then scaled from the plate to one
    square metre by the footprint model, seed Eq. (P_sc) through
    :func:`basalseis.analysis.upscale.scale_psd` (PSD proportional to area, forces
    uncorrelated in space). From a run: its periodogram
    (:func:`basalseis.analysis.spectra.psd`), log-binned (10 per decade), scaled the
    same way from its ``plate_area``.

    Parameters
    ----------
    frequency : array_like, shape (n_f,)
        Frequencies, Hz, >= 0.
    inertial_number : float, optional
        I of the flow (dimensionless, > 0), inside the table's range for the
        grain size; with ``run``, default its ``attrs["inertial_number"]``.
    diameter : float, optional
        Grain diameter d, m (> 0); required with the table.
    normal_stress : float, optional
        Basal normal stress of the flow, Pa (> 0), e.g. rho_bulk g h cos(theta)
        (about 4e4 Pa for 2 m of debris at 2000 kg/m^3). The spectrum is
        scaled as its square (Lambda and the spectral shape held at their
        values at the same I). The frequency axis is not rescaled: at a fixed
        I the shear rate grows as sqrt(normal_stress), and a spectrum set by
        the grains' inertia rather than by their contact stiffness would move
        up in frequency by that factor (from 2300 to 4e4 Pa: 4.2x, about
        -9 dB in 10-50 Hz of the shipped table's rising spectra); which time
        scale holds is not measured here. Default: that of the table rows
        (their mean force over plate area, about 2300 Pa in the shipped table)
        or of the run.
    table : xarray.Dataset, str or path, optional
        Regime table; default the shipped one.
    run : xarray.Dataset, optional
        A steady run Dataset (``force_y``, attrs ``sampling_rate``,
        ``plate_area``) to use instead of the table.
    scene : str
        Table rows to use: ``"shear_cell"`` (default) or ``"inclined_chute"``.
    component : str
        Force variable of a run (``"force_y"``).

    Returns
    -------
    xarray.DataArray, dim "frequency"
        ``force_psd_per_area``, N2 Hz-1 m-2, one-sided. Attributes:
        ``inertial_number``, ``diameter``, ``normal_stress`` (Pa), ``source``,
        ``table_frequency_range`` (Hz: below it the spectrum is held at its
        lowest bin's value, white; above, at its highest) and
        ``uncorrelated_forcing_assumption`` (``"violated"`` at I <= 0.26,
        where :class:`~basalseis.analysis.upscale.UncorrelatedForcingWarning` is issued;
        ``"unmeasured"`` above; ``"unchecked"`` when I is unknown:
        :func:`~basalseis.analysis.upscale.forcing_assumption`).

    Raises
    ------
    ValueError
        ``inertial_number`` outside the table's range for that grain size
        (the range is named), no rows near ``diameter`` (the table's diameters
        are named), or bad values.

    References
    ----------
    .. [5] Zrelak, Breard & Dufek, *JGR: Earth Surface*, Eqs. (PSD) and (P_sc).
    """
    from ..analysis import spectra, upscale
    from ..regimes import table as regime_table

    f = _frequency(frequency)
    if run is not None:
        if not isinstance(run, xr.Dataset):
            raise TypeError(f"run must be a run xarray Dataset; got {type(run).__name__}")
        area = checks.number(run.attrs.get("plate_area", float("nan")), "run.attrs['plate_area']", "m^2", above=0.0)
        if inertial_number is None:
            inertial_number = run.attrs.get("inertial_number")
        frequencies, power = spectra.psd(run, component=component)
        centre, mean = spectra.log_bin(frequencies, power, 10)
        plate, lo, hi = _loglog(f, centre, mean)
        mean_force = float(run[component].mean())
        source = f"run (plate {area:g} m^2, {run.sizes['time']} samples)"
        diameter = run.attrs.get("diameter", diameter)
    else:
        inertial = checks.number(inertial_number, "inertial_number", "(dimensionless)", above=0.0)
        d = checks.number(diameter, "diameter", "m", above=0.0)
        tab = regime_table.load_table(table)
        rows = regime_table.scene_rows(tab, scene)
        sizes = np.asarray(rows["diameter"].values, dtype=np.float64)
        nearest = sizes[np.argmin(np.abs(np.log(sizes / d)))]
        if abs(math.log(nearest / d)) > math.log(1.5):
            raise ValueError(f"diameter {d:g} m: the regime table's {scene} rows have grains of "
                             f"{sorted(set(np.round(sizes, 9).tolist()))} m; choose one within a factor 1.5")
        rows = rows.isel(run=np.flatnonzero(np.isclose(sizes, nearest)))
        values = np.asarray(rows["inertial_number"].values, dtype=np.float64)
        order = np.argsort(values)
        rows, values = rows.isel(run=order), values[order]
        if not values[0] <= inertial <= values[-1]:
            raise ValueError(f"inertial_number {inertial:g} is outside the regime table's range for "
                             f"{scene} rows of d = {nearest:g} m: {values[0]:.3g} to {values[-1]:.3g}")
        k = int(np.clip(np.searchsorted(values, inertial), 1, values.size - 1))
        weight = 0.0 if values[k] == values[k - 1] else (
            (math.log10(inertial) - math.log10(values[k - 1])) / (math.log10(values[k]) - math.log10(values[k - 1])))
        centres = np.asarray(rows["frequency"].values, dtype=np.float64)
        psd = np.asarray(rows["psd"].values, dtype=np.float64)
        filled = np.asarray(rows["psd_bandwidth"].values) > 0
        both = filled[k - 1] & filled[k] & (psd[k - 1] > 0) & (psd[k] > 0)
        log_p = (1.0 - weight) * np.log10(np.where(both, psd[k - 1], 1.0)) + weight * np.log10(
            np.where(both, psd[k], 1.0))
        normalised, lo, hi = _loglog(f, centres[both], np.where(both, 10.0 ** log_p, np.nan)[both])
        area = float(np.asarray(rows["plate_area"].values)[k])
        mean_force = float(10.0 ** ((1.0 - weight) * np.log10(float(rows["mean_force"][k - 1]))
                                    + weight * np.log10(float(rows["mean_force"][k]))))
        plate = normalised * mean_force ** 2
        source = (f"regime table ({scene}, d = {nearest:g} m): rows at I = {values[k - 1]:.3g} and "
                  f"{values[k]:.3g}, log-log interpolated")
        diameter = nearest
    stress = mean_force / area
    if normal_stress is not None:
        target = checks.number(normal_stress, "normal_stress", "Pa", above=0.0)
        plate = plate * (target / stress) ** 2
        stress = target
    inertial = None if inertial_number is None else float(inertial_number)
    # the footprint model (Eq. P_sc) from the plate to 1 m^2; on a DataArray it reports its assumption
    scaled = upscale.scale_psd(xr.DataArray(plate, dims=("frequency",)), area, 1.0, inertial_number=inertial)
    per_area = np.asarray(scaled.values)
    status = scaled.attrs.get("uncorrelated_forcing_assumption", "unchecked")
    return xr.DataArray(
        per_area, dims=("frequency",),
        coords={"frequency": ("frequency", f, {"units": "Hz", "long_name": "frequency"})},
        name="force_psd_per_area",
        attrs={"units": "N2 Hz-1 m-2", "long_name": "one-sided basal normal-force PSD per unit area",
               "inertial_number": float("nan") if inertial is None else inertial,
               "diameter": float("nan") if diameter is None else float(diameter), "normal_stress": float(stress),
               "source": source, "table_frequency_range": np.array([lo, hi]),
               "uncorrelated_forcing_assumption": status,
               "history": f"basalseis {__version__} seismic.flow_force_psd: {source}; x <F>^2, "
                          f"upscale.scale_psd to 1 m^2 (Eq. P_sc)"})


# --------------------------------------------------------------------------
# A flow passing a station
# --------------------------------------------------------------------------
def _per_area(force_psd_per_area, f):
    """The force PSD per area (N^2/(Hz m^2)) on the frequencies f: a DataArray is interpolated log-log."""
    if isinstance(force_psd_per_area, xr.DataArray) and "frequency" in force_psd_per_area.coords:
        known = np.asarray(force_psd_per_area["frequency"].values, dtype=np.float64)
        values = np.asarray(force_psd_per_area.values, dtype=np.float64)
        if values.shape != known.shape:
            raise ValueError("force_psd_per_area must be 1-D along 'frequency' (N^2/(Hz m^2))")
        if known.shape == f.shape and np.allclose(known, f, rtol=1e-12, atol=0.0):
            out = values
        else:
            out = _loglog(f, known, values)[0]
    else:
        out = np.asarray(force_psd_per_area, dtype=np.float64)
        if out.shape != f.shape:
            raise ValueError(f"force_psd_per_area must be a DataArray over 'frequency' or an array of shape "
                             f"{f.shape} (N^2/(Hz m^2)); got shape {out.shape}")
    if not np.all(np.isfinite(out)) or np.any(out < 0):
        raise ValueError("force_psd_per_area must be finite and >= 0 (N^2/(Hz m^2))")
    return out


def _geometry(length, width, speed, distance, front_start, duration):
    length = checks.number(length, "length", "m", above=0.0)
    width = checks.number(width, "width", "m", above=0.0)
    speed = checks.number(speed, "speed", "m/s", above=0.0)
    r0 = checks.number(distance, "distance", "m", above=0.0)
    if width >= r0:
        raise ValueError(f"width ({width:g} m) must be below distance ({r0:g} m): the flow is taken as a line at "
                         f"the channel's centre, which needs the station well outside it")
    start = -0.5 * speed * duration if front_start is None else checks.number(front_start, "front_start", "m")
    return length, width, speed, r0, start


def passing_psd(force_psd_per_area, frequency, time, *, length, width, speed, distance, front_start=None,
                output="VEL", response=None, epsrel=1e-7, **green_parameters):
    r"""Station PSD over time while a flow passes: the model spectrogram.

    The flow covers the channel (the x axis) from its front x_f(t) =
    ``front_start`` + ``speed`` t back over ``length``, across ``width``, and
    presses on it with the force PSD per area S_A(f). At station time t the
    Rayleigh waves arriving at frequency f left each point x of the channel
    at t - r(x) / v_u(f) (their group delay), so the covered points are those
    with x_f(t - r/v_u) - L <= x <= x_f(t - r/v_u). Since x + c r(x),
    c = U / v_u < 1, increases with x, the limits solve
    x + c sqrt(r0^2 + x^2) = y in closed form,
    x = (y - c sqrt(y^2 + (1 - c^2) r0^2)) / (1 - c^2), with y = x_f(t) and
    x_f(t) - L; between them :func:`line_source_psd`'s integral (Tsai et al.
    2012, Eq. 5) with force PSD per metre W S_A. There is no Doppler shift:
    the forces act at fixed points of the bed, uncorrelated in space. The
    width's spread of distances is neglected (the flow is a line at the
    channel's centre, W < r0): against a strip of width W the line reads
    +0.0, +0.1, +0.65 and +1.15 dB low at 10, 50, 100 and 125 Hz for W = 10 m
    and r0 = 100 m (tutorial 08's geometry), more for W near r0.  Only the
    basal normal force is modelled (the table holds ``force_y``): the basal
    shear force, about mu^2 S_y with mu ~ 0.4-0.6, would add about 0.3-0.6 dB
    on Z through N_h^2 / N_v^2 = 0.46.

    Parameters
    ----------
    force_psd_per_area : xarray.DataArray or array_like
        One-sided basal normal-force PSD per unit area, N^2/(Hz m^2)
        (:func:`flow_force_psd`), over ``frequency`` or interpolated log-log
        from its own ``frequency`` coordinate.
    frequency : array_like, shape (n_f,)
        Frequencies, Hz, >= 0.
    time : array_like, shape (n_t,)
        Station times, s (t = 0 when the front is at ``front_start``).
    length, width : float
        Length along the channel and width across it of the flow, m, > 0.
    speed : float
        Speed of the flow (front and body), m/s, > 0, below the group velocity.
    distance : float
        Perpendicular station-channel distance r0, m, > ``width``.
    front_start : float
        Position of the front at t = 0 along the channel, m from the foot of
        the perpendicular (negative: upstream); default
        ``-speed * (time[-1] - time[0]) / 2 - speed * time[0]``, so the front
        passes the station in the middle of ``time``.
    output : {"VEL", "DISP", "ACC", "COUNTS"}
        Station quantity (``"COUNTS"`` needs ``response``).
    response : str, Sensor, obspy Response or Inventory, optional
        Instrument for ``output="COUNTS"``.
    epsrel : float
        Relative tolerance of the adaptive quadrature.
    **green_parameters
        :class:`RayleighGreen` parameters (``v0``, ``xi``, ``q0``, ...).

    Returns
    -------
    xarray.DataArray, dims ("frequency", "time")
        One-sided PSD of the vertical channel in the unit of ``output``
        (m2 s-2 Hz-1 for velocity); coordinate ``front_position`` (m) along
        time; attrs with the geometry and a ``history``.

    References
    ----------
    .. [1] Tsai et al. (2012), *GRL* 39, L02404, Eqs. (4)-(5).
    """
    f = _frequency(frequency)
    t = np.atleast_1d(np.asarray(time, dtype=np.float64))
    if t.ndim != 1 or t.size == 0 or not np.all(np.isfinite(t)):
        raise ValueError("time must be a non-empty 1-D array of finite times (s)")
    span = float(t[-1] - t[0]) if t.size > 1 else 0.0
    length, width, speed, r0, start = _geometry(length, width, speed, distance, front_start, span)
    if front_start is None:
        start = -0.5 * speed * span - speed * float(t[0])
    s_area = _per_area(force_psd_per_area, f)
    green = RayleighGreen(r0, **green_parameters)
    out = np.zeros((f.size, t.size))
    positive = f > 0
    fp = f[positive]
    if fp.size:
        green._check_law(fp)
        gain = _output_gain(fp, output, response)
        amplitude, alpha = _rayleigh_amplitude(green, fp)
        c = speed / green.group_velocity(fp)
        if np.any(c >= 1.0):
            raise ValueError(f"speed ({speed:g} m/s) must be below the Rayleigh group velocity "
                             f"({float(green.group_velocity(fp).min()):.4g} m/s at {float(fp.max()):g} Hz)")
        front = start + speed * t  # (n_t,)
        cc = c[:, None]

        def inverse(y):
            return (y - cc * np.sqrt(y * y + (1.0 - cc * cc) * r0 * r0)) / (1.0 - cc * cc)

        x_hi = inverse(front[None, :])
        x_lo = inverse(front[None, :] - length)
        beta = np.broadcast_to((alpha * r0)[:, None], x_hi.shape)
        i0, _ = _tsai_integrals(beta, np.arcsinh(x_lo / r0), np.arcsinh(x_hi / r0), False, epsrel)
        out[positive] = (amplitude * green.n_vertical ** 2 * width * s_area[positive] * gain)[:, None] * i0
    units = {"DISP": "m2 Hz-1", "VEL": "m2 s-2 Hz-1", "ACC": "m2 s-4 Hz-1", "COUNTS": "count2 Hz-1"}[output]
    return xr.DataArray(
        out, dims=("frequency", "time"), name="passing_psd",
        coords={"frequency": ("frequency", f, {"units": "Hz", "long_name": "frequency"}),
                "time": ("time", t, {"units": "s", "long_name": "time"}),
                "front_position": ("time", start + speed * t,
                                   {"units": "m", "long_name": "flow front position along the channel"})},
        attrs={"units": units, "long_name": f"ground {output.lower()} PSD, Z channel, flow passing the station",
               "length": length, "width": width, "speed": speed, "distance": r0, "front_start": start,
               "green": repr(green),
               "history": f"basalseis {__version__} seismic.passing_psd: incoherent line integral (Tsai et al. "
                          f"2012 Eq. 5) over the flow's retarded extent"})


def _frames(n, hop):
    """Frame starts (samples) of a sqrt-Hann overlap-add with 50 % overlap covering 0..n."""
    return np.arange(-hop, n + hop, hop)


def passing_flow(force_psd_per_area, *, length, width, speed, distance, duration, sampling_rate=250.0,
                 response="geophone-5hz", output="COUNTS", digitizer_gain=2**23 / 2.5, front_start=None,
                 time_step=1.0, seed=0, network="XX", station="BSL01", location="", starttime=None,
                 **green_parameters):
    r"""Synthetic seismogram (ObsPy Stream) of a flow front passing a station.

    The ground velocity is Gaussian noise whose PSD evolves as
    :func:`passing_psd`: frames of ``2 time_step`` seconds, each a periodic
    Gaussian record with the PSD at the frame's centre time (random phases,
    chi-square amplitudes: ``X_k = sqrt(N fs S_k / 4) (a + i b)``, a, b
    standard normal, so that ``E|X_k|^2 = N fs S_k / 2``), windowed by
    sqrt-Hann and overlap-added at 50 %: the squared windows sum to one, so
    the expected PSD at each time is the time interpolation of the model's.
    The instrument (``output="COUNTS"``) is applied to the whole record in the
    frequency domain.

    Parameters
    ----------
    force_psd_per_area : xarray.DataArray or array_like
        Basal normal-force PSD per area, N^2/(Hz m^2) (:func:`flow_force_psd`),
        interpolated log-log onto the frames' frequencies.
    length, width, speed, distance, front_start, **green_parameters
        As :func:`passing_psd` (m, m, m/s, m, m); by default the front passes
        the station at ``duration / 2``.
    duration : float
        Record length, s, > 0.
    sampling_rate : float
        Samples per second, Hz (250).
    response : str, Sensor, obspy Response or Inventory, optional
        Instrument (default the 5 Hz geophone preset); None for ground motion.
    output : {"COUNTS", "VEL", "DISP", "ACC"}
        The instrument's output (counts, default; volts with
        ``digitizer_gain=None``) or ideal ground motion (m/s, m, m/s^2).
    digitizer_gain : float, optional
        Counts per volt of a preset's digitiser (default 2^23 / 2.5, 24 bits
        over +-2.5 V); None: volts.
    time_step : float
        Hop between frames, s (> 0, 1 s): the time resolution of the PSD's
        evolution and 1 / (2 time_step) its frequency resolution.
    seed : int
        Seed of the random phases (``numpy.random.default_rng``).
    network, station, location : str
        SEED codes (validated as :func:`~basalseis.seismic.synthesize` does).
    starttime : obspy.UTCDateTime or str, optional
        Time of the first sample (default UTCDateTime(0)).

    Returns
    -------
    obspy.Stream
        One trace, channel Z, code per :func:`~basalseis.seismic.synthesis.channel_code`
        for what it holds (``DPZ`` for a geophone's counts at 250 Hz, ``CHZ``
        for ground velocity); ``stats.processing`` and ``stats.basalseis``
        (output, units, geometry) record how it was made; with ``"COUNTS"``,
        ``stats.response``. :func:`~basalseis.seismic.synthesis.inventory`
        makes its StationXML.

    References
    ----------
    .. [1] Tsai et al. (2012), *GRL* 39, L02404.
    .. [2] SEED Reference Manual v2.4, appendix A; FDSN Source Identifiers v1.0.
    """
    from obspy import Stream, Trace, UTCDateTime
    from obspy.core.util import AttribDict

    from . import synthesis

    duration = checks.number(duration, "duration", "s", above=0.0)
    sr = checks.number(sampling_rate, "sampling_rate", "Hz", above=0.0)
    step = checks.number(time_step, "time_step", "s", above=0.0)
    if output not in _OUTPUTS:
        raise ValueError(f"output must be one of {_OUTPUTS}; got {output!r}")
    if output == "COUNTS" and response is None:
        raise ValueError("output='COUNTS' needs a response (a sensor preset name, Sensor, Response or Inventory)")
    if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, numbers.Integral):
        raise TypeError(f"seed must be an integer; got {seed!r}")
    hop = int(round(step * sr))
    n = int(round(duration * sr))
    if hop < 4 or n < 2 * hop:
        raise ValueError(f"duration ({duration:g} s) must hold at least two time steps of >= 4 samples "
                         f"(time_step = {step:g} s at {sr:g} Hz)")
    code = synthesis.channel_code(sr, response, "Z", output)
    synthesis._check_codes(network, station, location, code)
    frame = 2 * hop
    f = np.fft.rfftfreq(frame, 1.0 / sr)
    starts = _frames(n, hop)
    centres = (starts + hop) / sr
    _, _, _, r0, start = _geometry(length, width, speed, distance, front_start, duration)
    psd = passing_psd(force_psd_per_area, f, centres, length=length, width=width, speed=speed, distance=distance,
                      front_start=start, output="VEL", **green_parameters)
    rng = np.random.default_rng(seed)
    window = np.sin(np.pi * (np.arange(frame) + 0.5) / frame)  # sqrt-Hann: window^2 sums to 1 at 50 % overlap
    velocity = np.zeros(n + 3 * frame)
    offset = frame  # samples of padding before t = 0
    values = psd.values
    for j, s0 in enumerate(starts):
        amplitude = np.sqrt(frame * sr * values[:, j] / 4.0)
        spectrum = amplitude * (rng.standard_normal(f.size) + 1j * rng.standard_normal(f.size))
        spectrum[0] = 0.0
        if frame % 2 == 0:
            # the real Nyquist bin: a one-sided periodogram does not double it, so E X^2 = N fs S
            spectrum[-1] = amplitude[-1] * 2.0 * rng.standard_normal()
        piece = np.fft.irfft(spectrum, frame) * window
        velocity[offset + s0:offset + s0 + frame] += piece
    velocity = velocity[offset:offset + n]
    motion = velocity
    resp, units = None, {"VEL": "M/S", "DISP": "M", "ACC": "M/S**2"}.get(output)
    full = np.fft.rfftfreq(n, 1.0 / sr)
    spectrum = np.fft.rfft(velocity)
    if output == "COUNTS":
        resp = _response.instrument_response(response, digitizer_gain=digitizer_gain, sampling_rate=sr) \
            if isinstance(response, (str, _response.Sensor)) else _response.instrument_response(response)
        motion = np.fft.irfft(spectrum * _response.evaluate(resp, full, "VEL"), n)
        units = resp.instrument_sensitivity.output_units
    elif output != "VEL":
        power = _DERIVATIVE[output] - 1
        with np.errstate(divide="ignore", invalid="ignore"):
            factor = np.where(full > 0, (2j * np.pi * np.where(full > 0, full, 1.0)) ** power, 0.0)
        motion = np.fft.irfft(spectrum * factor, n)
    trace = Trace(data=np.ascontiguousarray(motion, dtype=np.float64))
    stats = trace.stats
    stats.network, stats.station, stats.location, stats.channel = network, station, location, code
    stats.sampling_rate = sr
    stats.starttime = UTCDateTime(0) if starttime is None else UTCDateTime(starttime)
    geometry = (f"flow {length:g} m x {width:g} m at {speed:g} m/s, channel at {r0:g} m, front at {start:g} m "
                f"at t = 0")
    sensor_label = synthesis._instrument(response)[2]
    stats.processing = [
        f"basalseis {__version__} passing_flow: {geometry}; basal force PSD per area "
        f"{getattr(force_psd_per_area, 'attrs', {}).get('source', 'given')}",
        f"basalseis: evolving PSD by seismic.passing_psd (Tsai et al. 2012 Eq. 5 over the retarded extent), "
        f"{psd.attrs['green']}",
        f"basalseis: Gaussian noise, sqrt-Hann overlap-add of {frame}-sample frames every {hop} samples, seed {seed}",
        f"basalseis: output {output} ({units})" + (f", instrument response {sensor_label} applied"
                                                  if output == "COUNTS" else ""),
    ]
    stats.basalseis = AttribDict({"output": output, "units": units, "green": psd.attrs["green"],
                                  "sensor": sensor_label, "motion": "Z", "azimuth": 90.0,
                                  "force_sampling_rate": sr, "periodic": False, "length": length,
                                  "source_sample_rate": sr,  # force_sampling_rate's old name; goes later
                                  "width": width, "speed": speed, "distance": r0, "front_start": start})
    if resp is not None:
        stats.response = resp
    return Stream([trace])


def plot_passing(psd, stream=None, *, band=(5.0, 50.0), figsize=(8.0, 6.5)):
    """Figure of a passing flow: the model spectrogram, the trace's spectrogram and the band power.

    Parameters
    ----------
    psd : xarray.DataArray
        :func:`passing_psd` (frequency, time), its unit in ``attrs["units"]``.
    stream : obspy.Stream, optional
        :func:`passing_flow`'s record: its spectrogram (Welch segments of
        2 s, 50 % overlap) is drawn below, in its own unit.
    band : (float, float)
        Band (Hz) whose power (the PSD integrated over it, dB) is drawn
        against time in the last panel.
    figsize : (float, float)
        Figure size, inches.

    Returns
    -------
    matplotlib.figure.Figure
        Axes labelled ``long name [units]``; time in s, frequency in Hz.
    """
    import scipy.signal
    from matplotlib.figure import Figure

    panels = 3 if stream is not None else 2
    fig = Figure(figsize=figsize, constrained_layout=True)
    axes = fig.subplots(panels, 1, sharex=True)
    f, t = psd["frequency"].values, psd["time"].values
    keep = f > 0
    unit = psd.attrs.get("units", "")
    with np.errstate(divide="ignore"):
        db = 10.0 * np.log10(psd.values[keep])
    mesh = axes[0].pcolormesh(t, f[keep], db, shading="auto", cmap="magma", vmin=np.nanmax(db) - 60)
    axes[0].set_yscale("log")
    axes[0].set_ylabel("Frequency [Hz]")
    axes[0].set_title("model: ground PSD as the flow passes")
    fig.colorbar(mesh, ax=axes[0], label=f"PSD [dB re 1 {unit}]")
    lo, hi = float(band[0]), float(band[1])
    inside = (f >= lo) & (f <= hi)
    df = np.gradient(f)
    with np.errstate(divide="ignore"):
        power_db = 10.0 * np.log10(np.sum(psd.values[inside] * df[inside, None], axis=0))
    axes[-1].plot(t, power_db, color="k", label="model")
    if stream is not None:
        tr = stream[0]
        sr = tr.stats.sampling_rate
        nper = int(2 * sr)
        fs, ts, sxx = scipy.signal.spectrogram(tr.data, fs=sr, nperseg=nper, noverlap=nper // 2, scaling="density")
        with np.errstate(divide="ignore"):
            sdb = 10.0 * np.log10(sxx[1:])
        units = tr.stats.basalseis["units"] if "basalseis" in tr.stats else ""
        mesh = axes[1].pcolormesh(ts, fs[1:], sdb, shading="auto", cmap="magma", vmin=np.nanmax(sdb) - 60)
        axes[1].set_yscale("log")
        axes[1].set_ylabel("Frequency [Hz]")
        axes[1].set_title(f"record {tr.id}")
        fig.colorbar(mesh, ax=axes[1], label=f"PSD [dB re 1 ({units})^2/Hz]")
    axes[-1].set_ylabel(f"Power {lo:g}-{hi:g} Hz [dB re 1 {unit.replace(' Hz-1', '')}]")
    axes[-1].set_xlabel("Time [s]")
    axes[-1].legend(loc="best")
    return fig
