"""Far-field surface waves with power-law dispersion (Tsai et al. 2012): :class:`RayleighGreen`.

The model of Tsai et al. (2012), eseis' ``model_bedload`` and Gimbert et al.
(2014), with optional Love waves for the transverse channel. Its N and
ellipticity default to those of a homogeneous half-space of given Poisson
ratio, :func:`rayleigh_constants`, computed from the Rayleigh-pole residue of
Lamb's problem (:mod:`basalseis.seismic.halfspace`). The parameters are
mapped to Tsai's, Gimbert's and eseis' names in ``docs/seismic_conventions.md``;
the conventions (force rows, channel signs, Fourier sign) are those of
:mod:`basalseis.seismic.green`, which re-exports everything here.
"""
from __future__ import annotations

import functools
import math
import warnings

import numpy as np
import scipy.special

from .. import checks
from .base import ARRIVAL_ENERGY_FRACTION, MOTIONS, Green, _frequency, _motion
from .halfspace import _HalfSpace

__all__ = [
    "POISSON_ELLIPTICITY",
    "DEFAULT_POISSON_RATIO",
    "LAW_MIN_PHASE_VELOCITY",
    "PhaseVelocityLawWarning",
    "rayleigh_constants",
    "RayleighGreen",
]

#: H/V amplitude ratio of the fundamental Rayleigh wave on the surface of a
#: Poisson solid (nu = 1/4, vp = sqrt(3) vs): sqrt(2 sqrt(3) - 3) = 0.68125.
POISSON_ELLIPTICITY = math.sqrt(2.0 * math.sqrt(3.0) - 3.0)

#: Poisson ratio of the medium that sets RayleighGreen's defaults (a Poisson solid).
DEFAULT_POISSON_RATIO = 0.25

#: Slowest phase velocity, m/s, that :class:`RayleighGreen` takes a dispersive power law to reach
#: before it stops holding: about that of loose near-surface soil (shear velocities of 100-300 m/s).
#: Tsai's law (1295 m/s at 1 Hz, xi = 0.374) reaches it at 147.6 Hz (232 m/s at 100 Hz, 98 m/s at
#: 1 kHz), so its default band ends at 147.6 Hz: above the 125 Hz Nyquist frequency of a 250 Hz node.
LAW_MIN_PHASE_VELOCITY = 200.0


class PhaseVelocityLawWarning(UserWarning):
    """A power-law phase velocity is used above the band in which it is taken to hold."""


def rayleigh_constants(poisson_ratio=DEFAULT_POISSON_RATIO):
    """Tsai's N, the H/V ellipticity and c_R / v_s of a homogeneous half-space of Poisson ratio nu.

    The far field of Lamb's exact solution (Rayleigh-pole residue, see
    :attr:`basalseis.seismic.lamb.LambGreen.rayleigh_n`) written in the form
    of Tsai et al. (2012), Eq. (4): N = 4 (c_R/v_s)^2 nu_p k_s^2 / |dR/dk| at
    the Rayleigh root, frequency and scale independent, and the surface H/V
    amplitude ratio (2 k^2 - k_s^2) / (2 k nu_p) (Aki & Richards 2002,
    section 7.4).

    Parameters
    ----------
    poisson_ratio : float
        nu, dimensionless, in [0, 0.5); 0.25 (a Poisson solid, vp = sqrt(3) vs).

    Returns
    -------
    dict
        ``n_vertical`` (0.6204 for nu = 1/4), ``ellipticity`` (0.68125) and
        ``velocity_ratio`` c_R / v_s (0.9194), all dimensionless.
    """
    nu = checks.number(poisson_ratio, "poisson_ratio", "(dimensionless)", at_least=0.0, below=0.5)
    return dict(_rayleigh_constants(nu))


@functools.lru_cache(maxsize=64)
def _rayleigh_constants(nu):
    vp = math.sqrt(2.0 * (1.0 - nu) / (1.0 - 2.0 * nu))
    space = _HalfSpace(vp, 1.0, 1.0, 1.0)
    return (("n_vertical", space.rayleigh_n), ("ellipticity", space.ellipticity),
            ("velocity_ratio", 1.0 / space.gamma))


# --------------------------------------------------------------------------
# Tsai et al. (2012): far-field Rayleigh waves
# --------------------------------------------------------------------------
class RayleighGreen(Green):
    r"""Far-field surface waves with power-law dispersion (Tsai et al. 2012), Rayleigh and Love.

    The model of Tsai et al. (2012) [1]_, also used by Gimbert et al. (2014)
    [2]_ and eseis' ``model_bedload``/``model_turbulence``: phase velocity
    :math:`v_c = v_0 (f/f_0)^{-\xi}`, group velocity :math:`v_u = v_c/(1+\xi)`,
    quality factor :math:`Q = q_0 (f/f_0)^{\eta}`, wavenumber
    :math:`k = 2\pi f/v_c` and amplitude

    .. math::

        |G_0| = \frac{k}{8 \rho_g v_c v_u} \sqrt{\frac{2}{\pi k r}}
                \exp\!\left(-\frac{\pi f r}{v_u Q}\right),

    the vertical response to a vertical force of Tsai's Eq. (4) is
    :math:`N_v |G_0|`. With Love-wave parameters, the transverse response to
    the transverse part of a horizontal force is the same form with the Love
    wave's own velocity, dispersion and Q, times ``n_love``.

    Parameters
    ----------
    distance : float
        Source-station distance r, m, > 0.
    v0 : float
        Rayleigh phase velocity at ``f0``, m/s (Tsai: 1295 m/s; eseis ``v_0``).
    xi : float
        Dispersion exponent, > -1 (Tsai: 0.374; eseis ``x_0`` or ``p_0``; 0 is
        non-dispersive).
    q0 : float
        Quality factor at ``f0``, > 0; ``numpy.inf`` switches attenuation off
        (Tsai: 20; eseis ``q_0``).
    eta : float
        Exponent of the frequency dependence of Q (Tsai: 0; eseis ``e_0``).
    f0 : float
        Reference frequency of the power laws, Hz (1 Hz; eseis ``f_0``).
    ground_density : float
        Density of the ground rho_g, kg/m^3 (2650), not that of the grains.
    n_vertical : float, optional
        N_v, the order-one factor of the vertical-force-to-Z response (eseis
        ``n_0[1]``, Gimbert et al.'s N_11). Default: the exact value of a
        homogeneous half-space of ``poisson_ratio``,
        :func:`rayleigh_constants` (0.6204 for nu = 1/4, from the Rayleigh-pole
        residue of Lamb's problem). Pass ``n_vertical=1.0`` for Tsai's example
        value (+4.15 dB against 0.6204) and for eseis' examples, which use
        ``n_0 = 1`` (docs/seismic_conventions.md).
    n_horizontal : float, optional
        N_h, the same factor for the radial-force-to-Z response (eseis
        ``n_0[2]``; Gimbert et al. 2014 use 0.8 for their N_21). Default
        ``n_vertical * ellipticity`` (0.4227 for nu = 1/4), the value
        reciprocity requires in a homogeneous half-space (the Z response to a
        radial force equals the R response to a vertical force).
    ellipticity : float, optional
        H/V amplitude ratio of the Rayleigh wave at the surface, > 0, taken as
        frequency independent. Default: that of a half-space of
        ``poisson_ratio`` (:data:`POISSON_ELLIPTICITY` = 0.68125 =
        sqrt(2 sqrt(3) - 3) for nu = 1/4).
    poisson_ratio : float
        Poisson ratio of the medium, in [0, 0.5), that sets the defaults of
        ``n_vertical`` and ``ellipticity`` (0.25).
    azimuth : float
        Station azimuth, degrees from +x towards +z.
    love_v0 : float, optional
        Love-wave phase velocity at ``f0``, m/s, > 0. Without it the model has
        no Love waves and asking for channel "T" is a ValueError (a homogeneous
        half-space has none; they need a slower layer over faster ground,
        with phase velocities between the two shear velocities).
    love_xi : float, optional
        Love-wave dispersion exponent, > -1; default ``xi``.
    love_q0 : float, optional
        Love-wave quality factor at ``f0``, > 0 or inf; default ``q0``.
    love_eta : float, optional
        Exponent of the Love-wave Q's frequency dependence; default ``eta``.
    n_love : float
        N_L, the order-one factor of the transverse-force-to-T response (1.0).
    law_max_frequency : float, optional
        Top of the band in which the power laws are taken to hold, Hz. Default:
        where the slower of the (dispersive, xi > 0) Rayleigh and Love laws
        falls to :data:`LAW_MIN_PHASE_VELOCITY` = 200 m/s, 147.6 Hz for Tsai's
        law (which gives 232 m/s at 100 Hz and 98 m/s at 1 kHz); infinite for
        laws that do not slow down with frequency (xi <= 0). Asking for the
        transfer above it issues one :class:`PhaseVelocityLawWarning` per
        instance, giving the phase velocity reached. ``numpy.inf`` silences it.

    Notes
    -----
    With :math:`G_0 = |G_0| \exp(-i(k r - \pi/4))` (the far-field phase of the
    Hankel function :math:`H_0^{(2)}(kr)`, causal under numpy's sign), the
    transfer functions are

    ============================  =====================================
    downward force -> Z (up)      :math:`+i\,N_v\,G_0`
    downward force -> R           :math:`i\epsilon \cdot i N_v G_0 = -\epsilon N_v G_0`
    radial force -> Z             :math:`-N_h G_0`
    radial force -> R             :math:`i\epsilon \cdot (-N_h G_0)`
    transverse force -> T         :math:`-i\,N_L\,G_{0,L}` (with Love parameters)
    vertical or radial -> T       0
    ============================  =====================================

    The factor +i on the vertical response is the far-field limit of Lamb's
    exact solution: a downward point force on a half-space gives the upward
    displacement :math:`+i C H_0^{(2)}(k_R r)` (C > 0) from the Rayleigh pole
    (:class:`~basalseis.seismic.lamb.LambGreen` checks this). In the time
    domain, a downward step of force lifts the ground before the Rayleigh
    arrival and leaves it pushed down after it. The phase of a power-law
    ground is taken to be that of a homogeneous one.

    Radial over vertical displacement is :math:`i\epsilon` whatever the
    source: the radial motion leads the vertical by 90 degrees, which with
    numpy's sign is the retrograde ellipse of a Rayleigh wave on the surface
    (at the top of the ellipse the ground moves back towards the source) [7]_.
    The radial-force excitation is :math:`i N_h/N_v` times the vertical one,
    so that with the default ``n_horizontal`` the radial-force-to-Z response
    equals the vertical-force-to-R response, as reciprocity requires [7]_.

    **Love waves.** A mode of a layered medium excited by a surface force has
    the far field :math:`A\, l_1(0)^2 H_0^{(2)}(k_L r)` times the force's
    transverse part (Aki & Richards 2002, Eq. 7.148, their
    :math:`e^{-i\omega t}` convention conjugated to numpy's): the same
    :math:`k/(8\rho v_c v_u)\sqrt{2/(\pi k r)}` form as the Rayleigh wave,
    with an order-one factor N_L for the eigenfunction's normalisation. The
    displacement along the force is :math:`-i` times a positive real
    envelope, as for the Rayleigh wave along its force (the downward force's
    downward motion is :math:`-i N_v G_0`). Love waves are excited only by
    the transverse part ``-sin(az) F_x + cos(az) F_z``.

    Tsai's constant-Q attenuation carries no causal (Kramers-Kronig)
    dispersion of its own, so the model is causal only to within about the
    attenuation pulse width r / (2 v_u Q); see :meth:`first_arrival`.

    References
    ----------
    .. [1] Tsai, V. C., Minchew, B., Lamb, M. P., & Ampuero, J.-P. (2012).
       *Geophysical Research Letters*, 39, L02404, Eqs. (3)-(5).
    .. [2] Gimbert, F., Tsai, V. C., & Lamb, M. P. (2014). *JGR Earth Surface*,
       119, 2209-2238, Eq. (36) (the N_ij).
    .. [7] Aki, K., & Richards, P. G. (2002). *Quantitative Seismology*,
       sections 2.3 and 7.4, Eqs. (7.144)-(7.149).
    """

    def __init__(self, distance, v0=1295.0, xi=0.374, q0=20.0, eta=0.0, f0=1.0, ground_density=2650.0,
                 n_vertical=None, n_horizontal=None, *, ellipticity=None, poisson_ratio=DEFAULT_POISSON_RATIO,
                 azimuth=0.0, love_v0=None, love_xi=None, love_q0=None, love_eta=None, n_love=1.0,
                 law_max_frequency=None):
        self.distance = checks.number(distance, "distance", "m", above=0.0)
        self.v0 = checks.number(v0, "v0", "m/s", above=0.0)
        self.xi = checks.number(xi, "xi", "(dimensionless)", above=-1.0)
        self.q0 = checks.number(q0, "q0", "(dimensionless)", above=0.0, allow_inf=True)
        self.eta = checks.number(eta, "eta", "(dimensionless)")
        self.f0 = checks.number(f0, "f0", "Hz", above=0.0)
        self.ground_density = checks.number(ground_density, "ground_density", "kg/m^3", above=0.0)
        self.poisson_ratio = checks.number(poisson_ratio, "poisson_ratio", "(dimensionless)", at_least=0.0, below=0.5)
        half_space = dict(_rayleigh_constants(self.poisson_ratio))
        if n_vertical is None:
            n_vertical = half_space["n_vertical"]
        self.n_vertical = checks.number(n_vertical, "n_vertical", "(dimensionless)", at_least=0.0)
        if ellipticity is None:
            ellipticity = half_space["ellipticity"]
        self.ellipticity = checks.number(ellipticity, "ellipticity", "(dimensionless H/V ratio)", above=0.0)
        if n_horizontal is None:
            n_horizontal = self.n_vertical * self.ellipticity
        self.n_horizontal = checks.number(n_horizontal, "n_horizontal", "(dimensionless)", at_least=0.0)
        self.azimuth = checks.number(azimuth, "azimuth", "degrees")
        self.love_v0 = None if love_v0 is None else checks.number(love_v0, "love_v0", "m/s", above=0.0)
        self.love_xi = self.xi if love_xi is None else checks.number(love_xi, "love_xi", "(dimensionless)", above=-1.0)
        self.love_q0 = self.q0 if love_q0 is None else \
            checks.number(love_q0, "love_q0", "(dimensionless)", above=0.0, allow_inf=True)
        self.love_eta = self.eta if love_eta is None else checks.number(love_eta, "love_eta", "(dimensionless)")
        self.n_love = checks.number(n_love, "n_love", "(dimensionless)", at_least=0.0)
        if law_max_frequency is None:
            tops = [self.f0 * (v / LAW_MIN_PHASE_VELOCITY) ** (1.0 / x) if x > 0 else math.inf
                    for v, x in ((self.v0, self.xi), (self.love_v0, self.love_xi)) if v is not None]
            law_max_frequency = min(tops)
        self.law_max_frequency = checks.number(law_max_frequency, "law_max_frequency", "Hz", at_least=0.0,
                                               allow_inf=True)
        self._warned = False

    @property
    def motions(self):
        """Channels modelled: ("Z", "R"), and "T" when Love waves are (``love_v0`` given)."""
        return MOTIONS if self.love_v0 is not None else ("Z", "R")

    def phase_velocity(self, frequency):
        """Rayleigh phase velocity v_c = v0 (f/f0)^-xi, m/s, at ``frequency`` (Hz, > 0)."""
        f = _frequency(frequency)
        return self.v0 * (f / self.f0) ** (-self.xi)

    def group_velocity(self, frequency):
        """Rayleigh group velocity v_u = v_c / (1 + xi), m/s, at ``frequency`` (Hz, > 0)."""
        return self.phase_velocity(frequency) / (1.0 + self.xi)

    def love_phase_velocity(self, frequency):
        """Love phase velocity love_v0 (f/f0)^-love_xi, m/s (a ValueError without ``love_v0``)."""
        self._need_love()
        f = _frequency(frequency)
        return self.love_v0 * (f / self.f0) ** (-self.love_xi)

    def _need_love(self):
        if self.love_v0 is None:
            raise ValueError("motion 'T': this RayleighGreen has no Love waves (a homogeneous half-space has none); "
                             "give love_v0 (m/s, > 0, the Love phase velocity at f0) and optionally love_xi, "
                             "love_q0, love_eta and n_love, or synthesise components 'Z' and 'R' only")

    def _check_law(self, f):
        if not self._warned and f.size and f.max() > self.law_max_frequency:
            self._warned = True
            top = float(f.max())
            warnings.warn(PhaseVelocityLawWarning(
                f"RayleighGreen: the power-law phase velocity v0 (f/f0)^-xi is used up to {top:g} Hz, above "
                f"law_max_frequency = {self.law_max_frequency:g} Hz, where it falls to "
                f"{float(self.phase_velocity(top)[0]):.4g} m/s (Rayleigh)"
                + ("" if self.love_v0 is None else f" and {float(self.love_phase_velocity(top)[0]):.4g} m/s (Love)")
                + "; raise law_max_frequency if the law holds there"), stacklevel=4)

    @staticmethod
    def _envelope(f, r, v0, xi, q0, eta, f0, rho):
        """|G_0| exp(-i(kr - pi/4)) of Tsai's Eq. (4) with N = 1 at f > 0 (m/N)."""
        vc = v0 * (f / f0) ** (-xi)
        vu = vc / (1.0 + xi)
        q = q0 * (f / f0) ** eta
        k = 2.0 * np.pi * f / vc
        amplitude = k / (8.0 * rho * vc * vu) * np.sqrt(2.0 / (np.pi * k * r))
        amplitude = amplitude * np.exp(-np.pi * f * r / (vu * q))
        return amplitude * np.exp(-1j * (k * r - np.pi / 4.0))

    def _base(self, f):
        """G_0 = |G_0| exp(-i(kr - pi/4)) for N = 1 at f > 0 (m/N), Rayleigh."""
        return self._envelope(f, self.distance, self.v0, self.xi, self.q0, self.eta, self.f0, self.ground_density)

    def _love_base(self, f):
        """The same for the Love wave (m/N)."""
        return self._envelope(f, self.distance, self.love_v0, self.love_xi, self.love_q0, self.love_eta, self.f0,
                              self.ground_density)

    def transfer(self, frequency, motion="Z"):
        """Complex displacement transfer function, m/N, shape (3, n_freq).

        Row c is the displacement in channel ``motion`` ("Z" up, "R" radial
        away from the source, "T" transverse) per unit plate-force component c
        (0 ``force_x``, 1 ``force_y`` positive into the ground, 2 ``force_z``),
        in numpy's Fourier convention (see :mod:`basalseis.seismic.green`). Zero at
        f = 0. Channel "T" holds the Love wave of the transverse force and
        needs ``love_v0`` (a ValueError otherwise).

        Parameters
        ----------
        frequency : array_like
            Frequencies, Hz, >= 0.
        motion : {"Z", "R", "T"}
            Station channel.

        Returns
        -------
        numpy.ndarray
            Complex128, shape (3, n_freq), m/N.

        Raises
        ------
        ValueError
            ``motion="T"`` without Love-wave parameters.

        Warns
        -----
        PhaseVelocityLawWarning
            Once per instance, for frequencies above ``law_max_frequency``.
        """
        f = _frequency(frequency)
        motion = _motion(motion)
        if motion == "T":
            self._need_love()
        self._check_law(f)
        positive = f > 0
        base = np.zeros(f.size, dtype=np.complex128)
        if motion == "T":
            base[positive] = self._love_base(f[positive])
            transverse = -1j * self.n_love * base
            zero = np.zeros_like(base)
            return self._rows(motion, zero, zero, zero, zero, transverse)
        base[positive] = self._base(f[positive])
        ellipse = 1j * self.ellipticity  # R / Z at the station, any source
        vertical_z = 1j * self.n_vertical * base
        radial_z = -self.n_horizontal * base
        return self._rows(motion, vertical_z, ellipse * vertical_z, radial_z, ellipse * radial_z,
                          np.zeros_like(base))

    def first_arrival(self, frequency=None):
        """Earliest group arrival of energy at the station, s.

        Parameters
        ----------
        frequency : float or array_like, optional
            Frequencies of interest, Hz (> 0). If given, the earliest group
            arrival ``r / v_u(f)`` among them.

        Returns
        -------
        float
            Time, s. Without ``frequency``: ``r / v0`` when ``xi`` = 0 (all
            frequencies travel together). With dispersion, low frequencies
            arrive first (xi > 0), so this is the group arrival of the
            frequency below which the impulse response carries the fraction
            :data:`ARRIVAL_ENERGY_FRACTION` of its energy (above which, for
            xi < 0). That fraction is exact for this model's spectrum
            |G|^2 = K f^p exp(-c f^q), p = 1 + 5 xi, q = 1 + xi - eta: it is the
            regularised incomplete gamma function P((p + 1)/q, c F^q). Without
            attenuation (q0 = inf, or q <= 0) the energy is unbounded, some of
            it arrives arbitrarily early, and 0.0 is returned. So it is for
            xi <= -0.4 (p + 1 <= 0, whatever eta): the energy diverges at low
            frequencies and no fraction of it is defined.  Just above -0.4
            the fraction's edge frequency falls towards 0 Hz and its arrival
            grows without bound; where it is not finite, 0.0 is returned
            too.  0.0 is a lower bound by convention, not a limit. With
            Love waves (``love_v0``), the earlier of the Rayleigh and Love
            arrivals, each from its own law.

        Notes
        -----
        The model is causal only to within the attenuation pulse width
        r / (2 v_u Q) (its Q carries no causal dispersion), so energy of that
        order spreads around each group arrival.
        """
        r = self.distance
        if frequency is not None:
            f = _frequency(frequency)
            if f.size == 0 or f.min() <= 0:
                raise ValueError("frequency must hold frequencies > 0 Hz")
            arrival = float(np.min(r / self.group_velocity(f)))
            if self.love_v0 is not None:
                love = self.love_phase_velocity(f) / (1.0 + self.love_xi)
                arrival = min(arrival, float(np.min(r / love)))
            return arrival
        arrival = self._edge_arrival(self.v0, self.xi, self.q0, self.eta)
        if self.love_v0 is not None:  # the Love wave may be the faster (then it sets the first arrival)
            arrival = min(arrival, self._edge_arrival(self.love_v0, self.love_xi, self.love_q0, self.love_eta))
        return arrival

    def _edge_arrival(self, v0, xi, q0, eta):
        """Group arrival of the energy-fraction edge frequency of one wave type's law, s (see first_arrival)."""
        r = self.distance
        if xi == 0.0:
            return r / v0
        p = 1.0 + 5.0 * xi
        q = 1.0 + xi - eta
        c = 2.0 * np.pi * r * (1.0 + xi) / (v0 * q0 * self.f0 ** (xi - eta))
        if not (q > 0 and c > 0 and p + 1.0 > 0):
            return 0.0
        fraction = ARRIVAL_ENERGY_FRACTION if xi > 0 else 1.0 - ARRIVAL_ENERGY_FRACTION
        with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
            f_edge = (scipy.special.gammaincinv((p + 1.0) / q, fraction) / c) ** (1.0 / q)
            if not (np.isfinite(f_edge) and f_edge > 0):
                return 0.0
            arrival = float(r * (1.0 + xi) / (v0 * (f_edge / self.f0) ** (-xi)))
        return arrival if np.isfinite(arrival) else 0.0

    def __repr__(self):
        return (f"RayleighGreen(distance={self.distance!r}, v0={self.v0!r}, xi={self.xi!r}, q0={self.q0!r}, "
                f"eta={self.eta!r}, f0={self.f0!r}, ground_density={self.ground_density!r}, "
                f"n_vertical={self.n_vertical!r}, n_horizontal={self.n_horizontal!r}, "
                f"ellipticity={self.ellipticity!r}, azimuth={self.azimuth!r}"
                + ("" if self.love_v0 is None else f", love_v0={self.love_v0!r}, love_xi={self.love_xi!r}, "
                   f"love_q0={self.love_q0!r}, love_eta={self.love_eta!r}, n_love={self.n_love!r}") + ")")
