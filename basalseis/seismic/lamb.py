"""Lamb's problem: the exact response of a homogeneous elastic half-space to a
point force on its surface (P, S and Rayleigh waves), :class:`LambGreen`.

:mod:`basalseis.seismic.green` re-exports it beside the other Green's
functions and holds the conventions; the base class is
:class:`basalseis.seismic.base.Green` and the half-space solution itself
(Cagniard-de Hoop step responses, [5] Johnson 1974, [6] Kausel 2013) is in
:mod:`basalseis.seismic.halfspace`.
"""
from __future__ import annotations

import math

import numpy as np

from .. import checks
from .base import Green, _dtft, _frequency, _motion
from .halfspace import _LAMB_MAX_CELLS, _LAMB_WINDOW, _HalfSpace
from .rayleigh import RayleighGreen

__all__ = ["LambGreen"]


class LambGreen(Green):
    r"""Exact response of a homogeneous elastic half-space (Lamb's problem).

    The surface displacement at distance r from a point force on the surface
    of a homogeneous, isotropic, elastic half-space: P, S and Rayleigh waves
    and the near field, for any Poisson ratio 0 <= nu < 1/2. Used to fix the
    polarity and the N of :class:`RayleighGreen`, and for stations close to
    the flow.

    Parameters
    ----------
    distance : float
        Source-station distance r, m, > 0.
    vp, vs : float
        P- and S-wave speeds, m/s, with vp >= sqrt(2) vs (Poisson ratio >= 0).
    density : float
        Density of the ground, kg/m^3.
    azimuth : float
        Station azimuth, degrees from +x towards +z.
    oversampling : float
        The body-wave remainder (below) is sampled at ``2 * oversampling``
        times the highest frequency asked of :meth:`transfer`, >= 2 (8).

    Notes
    -----
    **Method.** The step (Heaviside) responses are computed exactly by de
    Hoop's form of Cagniard's method [5]_: each is a finite integral over the
    squared horizontal slowness, with the Rayleigh pole taken in closed form
    (see ``_HalfSpace`` in :mod:`basalseis.seismic.halfspace`). Four responses
    exist: Z and R per downward force (Pekeris 1955 [3]_ for nu = 1/4), and R
    per radial and T per transverse horizontal force (Chao 1960 [4]_). The Z
    response to a horizontal force is by reciprocity the R response to a
    vertical force [7]_. As t -> infinity they reach the static solutions of
    Boussinesq and Cerruti.

    **Transfer function.** ``transfer`` is the Fourier transform of the
    impulse response (the time derivative of the step response). Each step
    response is split into a singular part -- the inverse-square-root
    Rayleigh singularity at t_R = r/c_R and the SH jump at t_S -- whose
    transform is known in closed form (Bessel, Struve and Hankel functions),
    and an analytic remainder. The remainder is averaged over cells of a
    uniform grid at ``2 * oversampling * f_max`` (at least 16 cells per
    t_R), spanning 4 t_R (64 t_R, or 2**21 cells, for the slowly settling
    R response to a vertical force, from its 1/t^2 series), and
    differenced; the DTFT of that sequence is divided by its sinc^2 droop.
    What is left beyond the span is added as one final step to the static
    value. The remaining error is aliasing of the remainder, below 1e-4 of
    the response at the default oversampling. No taper is applied. At
    f = 0 the transfer is set to 0 (the static load radiates nothing); as
    f -> 0 it tends to the static Boussinesq/Cerruti values.

    **Signs.** Z is up, R away from the source. A downward step of force lifts
    the surface: the P wave arrives with upward motion, the Rayleigh wave is
    preceded by an upward heave that is singular at t_R, after which the
    ground sits at the (downward) static value. In the far field the Z
    response to a downward force is +i C H_0^(2)(k_R r) with C > 0, the phase
    :class:`RayleighGreen` uses.

    References
    ----------
    .. [3] Pekeris, C. L. (1955). The seismic surface pulse. *PNAS*, 41,
       469-480.
    .. [4] Chao, C. C. (1960). *Journal of Applied Mechanics*, 27, 559-567.
    .. [5] Johnson, L. R. (1974). Green's function for Lamb's problem.
       *Geophys. J. R. astr. Soc.*, 37, 99-131.
    .. [6] Kausel, E. (2013). Lamb's problem at its simplest. *Proc. R. Soc.
       A*, 469, 20120462.
    .. [7] Aki, K., & Richards, P. G. (2002). *Quantitative Seismology*,
       section 2.3.
    """

    def __init__(self, distance, vp, vs, density, *, azimuth=0.0, oversampling=8.0):
        self.distance = checks.number(distance, "distance", "m", above=0.0)
        self.vs = checks.number(vs, "vs", "m/s", above=0.0)
        self.vp = checks.number(vp, "vp", "m/s", above=0.0)
        if self.vp < math.sqrt(2.0) * self.vs * (1.0 - 1e-12):
            raise ValueError(f"vp must be >= sqrt(2) vs = {math.sqrt(2.0) * self.vs:g} m/s (Poisson ratio >= 0, "
                             f"the range LambGreen supports); got vp = {self.vp:g} m/s")
        self.density = checks.number(density, "density", "kg/m^3", above=0.0)
        self.azimuth = checks.number(azimuth, "azimuth", "degrees")
        self.oversampling = checks.number(oversampling, "oversampling", "(dimensionless)", at_least=2.0)
        self._space = _HalfSpace(self.vp, self.vs, self.density, self.distance)

    @property
    def poisson_ratio(self):
        """Poisson ratio nu = (vp^2 - 2 vs^2) / (2 (vp^2 - vs^2)), dimensionless."""
        return self._space.nu

    @property
    def rayleigh_velocity(self):
        """Rayleigh-wave speed c_R, m/s (0.9194 vs for nu = 1/4)."""
        return 1.0 / self._space.gamma

    @property
    def rayleigh_ellipticity(self):
        """H/V amplitude ratio of the Rayleigh wave, (2 k^2 - ks^2) / (2 k nu_p); 0.68125 for nu = 1/4."""
        return self._space.ellipticity

    @property
    def rayleigh_n(self):
        r"""Tsai's N that makes :class:`RayleighGreen` equal this half-space's Rayleigh wave.

        The Rayleigh-pole residue of the exact solution gives, in the far
        field, Z per downward force :math:`i C H_0^{(2)}(k_R r)` with
        :math:`C = k_R \nu_p k_s^2 / (2\mu |\partial_k R(k_R)|)`,
        :math:`\nu_p = \sqrt{k_R^2 - k_p^2}` and
        :math:`R(k) = (2k^2 - k_s^2)^2 - 4k^2\nu_p\nu_s`. Tsai's amplitude
        :math:`N k/(8\rho c_R^2)\sqrt{2/(\pi k r)}` matches it for
        :math:`N = 8\rho c_R^2 C/k_R = 4 (c_R/v_s)^2 \nu_p k_s^2/|\partial_k R|`,
        which is frequency independent: 0.6204 for nu = 1/4.
        """
        return self._space.rayleigh_n

    def rayleigh_equivalent(self, **overrides):
        """The :class:`RayleighGreen` of this half-space's Rayleigh wave.

        Non-dispersive (xi = 0) at c_R, no attenuation (q0 = inf), with
        ``n_vertical`` = :attr:`rayleigh_n`, ``ellipticity`` =
        :attr:`rayleigh_ellipticity` and the ground density; keywords override.
        """
        kwargs = dict(v0=self.rayleigh_velocity, xi=0.0, q0=np.inf, ground_density=self.density,
                      n_vertical=self.rayleigh_n, ellipticity=self.rayleigh_ellipticity, azimuth=self.azimuth)
        kwargs.update(overrides)
        return RayleighGreen(self.distance, **kwargs)

    def arrival_times(self):
        """Arrival times of the P, S and Rayleigh waves, s: r/vp, r/vs, r/c_R (a dict)."""
        r = self.distance
        return {"P": r / self.vp, "S": r / self.vs, "Rayleigh": r / self.rayleigh_velocity}

    def first_arrival(self):
        """Arrival time of the P wave, r / vp, s: the response is exactly zero before it."""
        return self.distance / self.vp

    def last_arrival(self, max_frequency, min_frequency=None, derivative=0):
        """Four times the Rayleigh arrival, 4 r / c_R, s (see :meth:`Green.last_arrival`).

        After the Rayleigh pulse the step response relaxes to its static
        value: at once for a vertical force seen on Z and a radial one on R
        (Pekeris' exact result), and slowly, about as (t c_R / r)^-2, for the
        cross terms (radial force on Z, vertical force on R). Of their static
        offset, 16-27 % remains at 2 r / c_R, 3-6 % at 4 r / c_R and 1-2 %
        at 6 r / c_R (measured with :meth:`step_response` for Poisson ratios
        0.25 and 0.40), whatever the band. The impulse response's energy after
        4 r / c_R, band-limited to 125 Hz as :func:`response_end` does it, is
        below 1e-8 of its total. (:func:`response_end` would give the same
        bound, at the cost of evaluating the Lamb transfer on a long grid.)

        Parameters and returns as :meth:`Green.last_arrival`.
        """
        checks.number(max_frequency, "max_frequency", "Hz", above=0.0)
        return 4.0 * self.distance / self.rayleigh_velocity

    def step_response(self, time, motion="Z"):
        """Exact displacement per unit step of force, m/N, shape (3, n_time).

        Parameters
        ----------
        time : array_like
            Times after the force is switched on, s.
        motion : {"Z", "R", "T"}
            Station channel (Z up, R away from the source, T transverse).

        Returns
        -------
        numpy.ndarray
            Float64, shape (3, n_time): row c is the displacement (m) per
            newton of a force component c (rows as in :meth:`transfer`) that
            steps from 0 to 1 N at t = 0. Zero before the P arrival; infinite
            at the Rayleigh arrival t_R for Z (from below) and R (from above).
        """
        motion = _motion(motion)
        t = np.atleast_1d(np.asarray(time, dtype=np.float64))
        if t.ndim != 1 or not np.all(np.isfinite(t)):
            raise ValueError("time must be a finite scalar or 1-D array in s")
        steps = self._space.steps(np.maximum(t, 0.0) / self.distance)
        steps[:, t <= 0] = 0.0
        vz, vr, hr, tt = steps
        return self._rows(motion, vz, vr, vr, hr, tt)

    def transfer(self, frequency, motion="Z"):
        """Complex displacement transfer function, m/N, shape (3, n_freq).

        Row c is the displacement in channel ``motion`` ("Z" up, "R" radial
        away from the source, "T" transverse) per unit plate-force component c
        (0 ``force_x``, 1 ``force_y`` positive into the ground, 2 ``force_z``),
        in numpy's Fourier convention (see the module docstring): the Fourier
        transform of the exact impulse response. Zero at f = 0.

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
        """
        f = _frequency(frequency)
        motion = _motion(motion)
        parts = np.zeros((4, f.size), dtype=np.complex128)
        positive = f > 0
        if np.any(positive):
            fp = f[positive]
            space = self._space
            tau = space.gamma * self.distance
            wanted = 2.0 * self.oversampling * fp.max() * tau
            cells = 2 ** max(4, math.ceil(math.log2(wanted)))
            if cells * _LAMB_WINDOW > _LAMB_MAX_CELLS:
                raise ValueError(f"frequency: {fp.max():g} Hz at {self.distance:g} m needs {cells * _LAMB_WINDOW} "
                                 f"time cells (limit {_LAMB_MAX_CELLS}); lower the frequency range or use "
                                 f"RayleighGreen for distant stations")
            dt, sequences = space.sampled(cells)
            droop = np.sinc(fp * dt) ** 2
            sampled = np.stack([_dtft(h, dt, fp) for h in sequences]) / droop
            parts[:, positive] = space._singular_transfers(2.0 * np.pi * fp) + sampled
        vz, vr, hr, tt = parts
        return self._rows(motion, vz, vr, vr, hr, tt)

    def __repr__(self):
        return (f"LambGreen(distance={self.distance!r}, vp={self.vp!r}, vs={self.vs!r}, density={self.density!r}, "
                f"azimuth={self.azimuth!r})")
