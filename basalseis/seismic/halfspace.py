"""Lamb's problem solved: surface step responses of a homogeneous elastic half-space.

The machinery under :class:`~basalseis.seismic.lamb.LambGreen` (the public
Green's function) and under :func:`~basalseis.seismic.rayleigh.rayleigh_constants`
(the N and ellipticity that :class:`~basalseis.seismic.rayleigh.RayleighGreen`
takes by default): ``_HalfSpace`` computes the step responses of a point force
on the surface by de Hoop's form of Cagniard's method and splits them into
closed-form singular parts and sampled remainders for the transfer function.
Both users import it from here, so neither needs the other. Nothing here is
public; see :mod:`basalseis.seismic.lamb` for the method and the references
(Johnson 1974, Kausel 2013).
"""
from __future__ import annotations

import math

import numpy as np
import scipy.optimize
import scipy.special

__all__ = []

# Lamb's problem: Gauss-Legendre nodes per slowness segment (per piece above b^2), nodes per time
# cell (and per piece of a cell split at an arrival), the span of the sampled
# response and of its analytic radial tail (both in Rayleigh travel times).
_LAMB_NODES = 64
# Largest ratio hi/lo of one piece of the slowness integral above b^2 (see ``remainders``).
_UPPER_RATIO = 32.0
_CELL_NODES = 4
_SPLIT_NODES = 8
_LAMB_WINDOW = 4
_LAMB_TAIL = 64
_LAMB_TAIL_TERMS = 8
_LAMB_MAX_CELLS = 2 ** 19
_LAMB_MAX_TAIL = 2 ** 21


# --------------------------------------------------------------------------
# Lamb's problem: the exact half-space response
# --------------------------------------------------------------------------
def _legendre_sin2(n):
    """Gauss-Legendre nodes on [0, pi/2] for the map u = lo + (hi - lo) sin^2(theta).

    The map makes square-root behaviour at either end of an interval smooth,
    so the rule converges fast for the slowness integrands of Lamb's problem.
    """
    x, w = np.polynomial.legendre.leggauss(n)
    theta = (x + 1.0) * np.pi / 4.0
    return np.sin(theta) ** 2, np.cos(theta) ** 2, 2.0 * np.sin(theta) * np.cos(theta) * w * np.pi / 4.0


class _HalfSpace:
    """Surface-to-surface step responses of Lamb's problem (Cagniard-de Hoop).

    All quantities use slownesses: a = 1/vp, b = 1/vs, gamma = 1/c_R, and the
    reduced time T = t / r (s/m). For a step (Heaviside) point force on the
    surface of the half-space, the surface displacement at distance r is an
    integral over u = (horizontal slowness)^2 from a^2 to T^2 with the Abel
    kernel 1 / sqrt(T^2 - u) (de Hoop's form of Cagniard's method; Johnson 1974,
    Kausel 2013):

        vertical force, Z:  -b^2/(2 pi^2 mu r) int Im F(u) du / sqrt(T^2 - u)
        vertical force, R:   T/(2 pi^2 mu r)   int Im E(u) du / sqrt(T^2 - u)
        radial force,  R:   1/(2 pi^2 mu r)   int Im[(T^2/u)(X - Y) + Y] ...
        transverse,    T:   1/(2 pi^2 mu r)   int Im[(T^2/u)(Y - X) + X] ...

    with eta_a = sqrt(a^2 - u), eta_b = sqrt(b^2 - u) taken at u + i0,
    D = (b^2 - 2u)^2 + 4 u eta_a eta_b (the Rayleigh function), F = eta_a / D,
    E = ((b^2 - 2u) - 2 eta_a eta_b) / D, X = b^2 eta_b / D and Y = 1 / eta_b.
    D vanishes at u = gamma^2: Im F and Im X have a principal-value pole
    there, integrated in closed form (``_pt``); Im E has a delta function
    instead. The Y terms integrate in closed form. The regular rest is done by
    Gauss-Legendre quadrature on [a^2, b^2] and on [b^2, T^2], the latter cut
    into geometric pieces of ratio at most ``_UPPER_RATIO`` (32), so the rule
    keeps its resolution near b^2 however late T is: the step responses stay
    within 1e-6 of the Boussinesq and Cerruti statics to 3000 t_R (a single
    64-node rule over [b^2, T^2] drifts by 1 % at 150 t_R). Within the
    sampled window (4 t_R) the span holds one piece.

    For the transfer function, each response is split into a singular part
    with a closed-form Fourier transform (the Rayleigh-wave singularity at
    T = gamma, and the SH jump at T = b) and an analytic remainder, which is
    sampled (``remainders``).
    """

    def __init__(self, vp, vs, density, distance):
        self.vp, self.vs, self.density, self.r = vp, vs, density, distance
        self.mu = density * vs ** 2
        self.nu = (vp ** 2 - 2.0 * vs ** 2) / (2.0 * (vp ** 2 - vs ** 2))
        a2, b2 = 1.0 / vp ** 2, 1.0 / vs ** 2
        self.a2, self.b2 = a2, b2
        self.ta, self.tb = 1.0 / vp, 1.0 / vs  # reduced arrival times of P and S, s/m

        def rayleigh(u):
            return (b2 - 2.0 * u) ** 2 - 4.0 * u * math.sqrt(u - a2) * math.sqrt(u - b2)

        # D > 0 just above b^2 and ~ 2u(a^2 - b^2) < 0 for large u; c_R > 0.87 vs for nu >= 0.
        g2 = scipy.optimize.brentq(rayleigh, b2 * (1.0 + 1e-12), 2.0 * b2, xtol=1e-16 * b2, rtol=1e-15)
        self.g2 = g2
        self.gamma = math.sqrt(g2)
        sa, sb = math.sqrt(g2 - a2), math.sqrt(g2 - b2)
        d_rayleigh = -4.0 * (b2 - 2.0 * g2) - 4.0 * sa * sb - 2.0 * g2 * (sb / sa + sa / sb)  # dD/du < 0
        self.pole_f = -sa / d_rayleigh             # Im F ~ pole_f / (u - gamma^2)
        self.pole_x = -b2 * sb / d_rayleigh        # Im X ~ pole_x / (u - gamma^2)
        numerator_e = b2 - 2.0 * g2 + 2.0 * sa * sb
        self.delta_e = -math.pi * numerator_e / d_rayleigh  # Im E contains delta_e * delta(u - gamma^2)
        c = 1.0 / (2.0 * math.pi ** 2 * self.mu * distance)
        self.c = c
        # Coefficients of the singular parts (m/N); see _singular_steps.
        self.k_z = math.pi * c * b2 * self.pole_f
        self.k_r = c * self.delta_e
        self.k_1 = -math.pi * c * self.pole_x
        self.k_2 = -math.pi * c * self.pole_x
        self.k_sh = math.pi * c
        self.ellipticity = (2.0 * g2 - b2) / (2.0 * self.gamma * sa)
        # Far field of k_z times the Z transform below: Z = +i C H0^(2)(k_R r), C = (pi r k_z / 2) omega.
        # Tsai's amplitude N k_R/(8 rho c_R^2) sqrt(2/(pi k_R r)) equals it for N = 4 pi rho r k_z c_R^3.
        self.rayleigh_n = 4.0 * math.pi * density * distance * self.k_z / self.gamma ** 3
        static = 1.0 / (2.0 * math.pi * self.mu * distance)
        self.static = {
            "vz": -(1.0 - self.nu) * static,               # Boussinesq, Z up
            "vr": -(1.0 - 2.0 * self.nu) * static / 2.0,    # Boussinesq, towards the load
            "hr": static,                                   # Cerruti, along the force
            "tt": (1.0 - self.nu) * static,                 # Cerruti, across the force
        }
        self._u_lo, self._u_hi, self._u_w = _legendre_sin2(_LAMB_NODES)
        self._cache = {}

    # -- slowness integrals ------------------------------------------------
    def _segment(self, lo, hi, top):
        """Nodes u and weights for int_lo^hi g(u) du / sqrt(top - u), shapes (n, M)."""
        lo = np.asarray(lo, dtype=np.float64)[:, None]
        hi = np.asarray(hi, dtype=np.float64)[:, None]
        top = np.asarray(top, dtype=np.float64)[:, None]
        span = hi - lo
        u = lo + span * self._u_lo
        weight = span * self._u_w / np.sqrt((top - hi) + span * self._u_hi)
        return u, weight

    def _pt(self, t):
        """P(T) + pi / sqrt(gamma^2 - T^2) for T < gamma, P(T) after: analytic in T.

        P(T) = PV int_{a^2}^{T^2} du / ((u - gamma^2) sqrt(T^2 - u)), the pole part.
        """
        t2 = t * t
        d = self.g2 - t2
        v = t2 - self.a2
        out = np.empty_like(t)
        before = v <= 0.0
        out[before] = np.pi / np.sqrt(d[before])
        after = ~before
        z = d[after] / v[after]
        phi = np.empty_like(z)
        small = np.abs(z) < 1e-4
        zs = z[small]
        phi[small] = 1.0 - zs / 3.0 + zs ** 2 / 5.0 - zs ** 3 / 7.0
        pos = (z > 0) & ~small
        phi[pos] = np.arctan(np.sqrt(z[pos])) / np.sqrt(z[pos])
        neg = (z < 0) & ~small
        phi[neg] = np.arctanh(np.sqrt(-z[neg])) / np.sqrt(-z[neg])
        out[after] = 2.0 / np.sqrt(v[after]) * phi
        return out

    def _kernels_lower(self, u):
        """Im F, Im E, Im X on a^2 <= u <= b^2 (complex Rayleigh function)."""
        eta_a = -1j * np.sqrt(u - self.a2)
        eta_b = np.sqrt(np.maximum(self.b2 - u, 0.0)) + 0j
        d = (self.b2 - 2.0 * u) ** 2 + 4.0 * u * eta_a * eta_b
        return (eta_a / d).imag, (((self.b2 - 2.0 * u) - 2.0 * eta_a * eta_b) / d).imag, (self.b2 * eta_b / d).imag

    def _kernels_upper(self, u):
        """Im F, Im X on u > b^2 (real Rayleigh function; Im E is zero there)."""
        sa = np.sqrt(u - self.a2)
        sb = np.sqrt(u - self.b2)
        d = (self.b2 - 2.0 * u) ** 2 - 4.0 * u * sa * sb
        return -sa / d, -self.b2 * sb / d

    def remainders(self, t):
        """Analytic remainders of the four step responses, m/N, shape (4, n).

        Rows: Z per downward force, R per downward force, R per radial force,
        T per transverse force, each minus its singular part (see
        ``_singular_steps``), at reduced times ``t`` (s/m, >= 0).
        """
        t = np.asarray(t, dtype=np.float64)
        t2 = t * t
        q = np.zeros((4, t.size))
        live = t > self.ta
        if np.any(live):
            tl, tl2 = t[live], t2[live]
            g2 = self.g2
            # [a^2, min(T^2, b^2)]: complex kernels
            u, w = self._segment(np.full(tl.size, self.a2), np.minimum(tl2, self.b2), tl2)
            im_f, im_e, im_x = self._kernels_lower(u)
            ratio = tl2[:, None] / u
            wide = tl2[:, None] / g2
            pole = 1.0 / (u - g2)
            q[0, live] = np.sum(w * (im_f - self.pole_f * pole), axis=1)
            q[1, live] = np.sum(w * im_e, axis=1)
            q[2, live] = np.sum(w * (ratio * im_x - self.pole_x * wide * pole), axis=1)
            q[3, live] = np.sum(w * ((1.0 - ratio) * im_x - self.pole_x * (1.0 - wide) * pole), axis=1)
            # [b^2, T^2]: real kernels, on geometric pieces of ratio at most _UPPER_RATIO (the integrand
            # lives near b^2 while the span grows as T^2: one fixed rule over the whole span drifts, by
            # 1 % at 150 t_R and 40-100x the static value by 1000 t_R, for the horizontal forces)
            upper = tl2 > self.b2
            if np.any(upper):
                idx = np.flatnonzero(live)[upper]
                tu2 = tl2[upper]
                ratio_top = tu2 / self.b2
                pieces = np.maximum(1, np.ceil(np.log(ratio_top) / math.log(_UPPER_RATIO) - 1e-12)).astype(int)
                for count in np.unique(pieces):
                    sel = pieces == count
                    top2, where = tu2[sel], idx[sel]
                    step = ratio_top[sel] ** (1.0 / count)
                    for k in range(count):
                        lo_k = self.b2 * step ** k
                        hi_k = top2 if k == count - 1 else self.b2 * step ** (k + 1)
                        u, w = self._segment(lo_k, hi_k, top2)
                        im_f, im_x = self._kernels_upper(u)
                        ratio = top2[:, None] / u
                        wide = top2[:, None] / g2
                        pole = 1.0 / (u - g2)
                        q[0, where] += np.sum(w * (im_f - self.pole_f * pole), axis=1)
                        q[2, where] += np.sum(w * (ratio * im_x - self.pole_x * wide * pole), axis=1)
                        q[3, where] += np.sum(w * ((1.0 - ratio) * im_x - self.pole_x * (1.0 - wide) * pole),
                                              axis=1)
        pt = self._pt(t)
        after_s = t > self.tb
        ramp = np.where(after_s, np.pi * (t / self.tb - 1.0), 0.0)
        c, b2, g2 = self.c, self.b2, self.g2
        out = np.empty((4, t.size))
        out[0] = -c * b2 * (q[0] + self.pole_f * pt - np.pi * self.pole_f / self.gamma)
        out[1] = c * t * q[1]
        out[2] = c * (q[2] + self.pole_x * (t2 / g2) * pt - ramp)
        out[3] = c * (q[3] + self.pole_x * ((g2 - t2) / g2) * pt - np.pi * self.pole_x / self.gamma + ramp)
        return out

    def _singular_steps(self, t):
        """Singular parts of the four step responses, m/N, shape (4, n).

        Z: k_z [1(T<gamma) / sqrt(gamma^2 - T^2) - 1/gamma];
        R (vertical force): k_r 1(T>gamma) T / sqrt(T^2 - gamma^2);
        R (radial force): k_1 1(T<gamma) (T/gamma)^2 / sqrt(gamma^2 - T^2);
        T: k_2 [1(T<gamma) sqrt(gamma^2 - T^2) - gamma] / gamma^2 + k_sh 1(T > b).
        """
        t = np.asarray(t, dtype=np.float64)
        g2, gamma = self.g2, self.gamma
        before = t < gamma
        with np.errstate(divide="ignore", invalid="ignore"):
            inv_before = np.where(before, 1.0 / np.sqrt(np.where(before, g2 - t * t, 1.0)), 0.0)
            inv_after = np.where(~before, 1.0 / np.sqrt(np.where(~before, t * t - g2, 1.0)), 0.0)
        root = np.where(before, np.sqrt(np.abs(g2 - t * t)), 0.0)
        out = np.empty((4, t.size))
        out[0] = self.k_z * (inv_before - 1.0 / gamma)
        out[1] = self.k_r * t * inv_after
        out[2] = self.k_1 * (t * t / g2) * inv_before
        out[3] = self.k_2 * (root - gamma) / g2 + self.k_sh * (t > self.tb)
        return out

    def steps(self, t):
        """The four exact step responses (m/N) at reduced times ``t`` (s/m), shape (4, n)."""
        t = np.asarray(t, dtype=np.float64)
        out = self.remainders(t) + self._singular_steps(t)
        out[:, t <= self.ta] = 0.0  # nothing before the P wave (the parts cancel there)
        return out

    def _singular_transfers(self, omega):
        """Fourier transforms (times i omega) of the singular parts, m/N, shape (4, n).

        Closed forms (x = omega tau_R, tau_R = gamma r; H_n Struve functions):
        int_0^tau e^{-i w t} / sqrt(tau^2 - t^2) dt = (pi/2)(J0(x) - i H0(x)),
        int_tau^inf e^{-i w t} / sqrt(t^2 - tau^2) dt = -(i pi/2) H0^(2)(x),
        and their moments in t (Abramowitz & Stegun 9.1.20-24, 12.1.7).
        """
        r, gamma = self.r, self.gamma
        x = omega * gamma * r
        jh0 = scipy.special.j0(x) - 1j * scipy.special.struve(0, x)
        jh1 = scipy.special.j1(x) - 1j * scipy.special.struve(1, x)
        half = 1j * omega * r * np.pi / 2.0
        out = np.empty((4, omega.size), dtype=np.complex128)
        out[0] = self.k_z * (half * jh0 - 1.0 / gamma)
        out[1] = self.k_r * (-0.5j * np.pi * x * scipy.special.hankel2(1, x))
        out[2] = self.k_1 * half * (jh0 - jh1 / x)
        out[3] = self.k_2 * (half * jh1 / x - 1.0 / gamma) + self.k_sh * np.exp(-1j * omega * self.tb * r)
        return out

    # -- sampled remainder -------------------------------------------------
    def _cell_averages(self, edges):
        """Averages of the remainders over the cells [edges[n], edges[n+1]], shape (4, n)."""
        lo, hi = edges[:-1], edges[1:]
        x, w = np.polynomial.legendre.leggauss(_CELL_NODES)
        s_lo, s_hi, s_w = _legendre_sin2(_SPLIT_NODES)
        nodes, weights, cells = [], [], []
        split = np.zeros(lo.size, dtype=bool)
        for kink in (self.ta, self.tb):
            split |= (lo < kink) & (hi > kink)
        plain = np.flatnonzero(~split)
        half = 0.5 * (hi[plain] - lo[plain])
        nodes.append((0.5 * (lo[plain] + hi[plain]))[:, None] + half[:, None] * x)
        weights.append(half[:, None] * w / (2.0 * half[:, None]))
        cells.append(np.repeat(plain, x.size))
        for n in np.flatnonzero(split):
            points = sorted({lo[n], hi[n], *(k for k in (self.ta, self.tb) if lo[n] < k < hi[n])})
            for p0, p1 in zip(points[:-1], points[1:]):
                nodes.append((p0 + (p1 - p0) * s_lo)[None, :])
                weights.append(((p1 - p0) * s_w / (hi[n] - lo[n]))[None, :])
                cells.append(np.full(s_lo.size, n))
        nodes = np.concatenate([a.ravel() for a in nodes])
        weights = np.concatenate([a.ravel() for a in weights])
        cells = np.concatenate(cells)
        out = np.zeros((4, lo.size))
        block = 8192
        for start in range(0, nodes.size, block):
            sl = slice(start, start + block)
            values = self.remainders(nodes[sl]) * weights[sl]
            for row in range(4):
                out[row] += np.bincount(cells[sl], weights=values[row], minlength=lo.size)
        return out

    def _radial_tail(self, edges):
        """Cell averages of the vertical-force R remainder beyond the window, from its 1/T^2 series.

        For T > b, T int_{a^2}^{b^2} Im E du / sqrt(T^2 - u) = sum_k c_k m_k T^(-2k),
        c_k = binom(2k, k) / 4^k, m_k = int Im E u^k du.
        """
        lo_, hi_, w_ = _legendre_sin2(_LAMB_NODES)
        u = self.a2 + (self.b2 - self.a2) * lo_
        weight = (self.b2 - self.a2) * w_
        im_e = self._kernels_lower(u)[1]
        lo, hi = edges[:-1], edges[1:]
        total = np.zeros(lo.size)
        for k in range(_LAMB_TAIL_TERMS):
            moment = np.sum(weight * im_e * u ** k)
            coeff = math.comb(2 * k, k) / 4.0 ** k * moment
            if k == 0:
                total += coeff
            else:
                total += coeff * (hi ** (1 - 2 * k) - lo ** (1 - 2 * k)) / ((1 - 2 * k) * (hi - lo))
        return self.c * total

    def sampled(self, cells_per_rayleigh):
        """Discrete impulse responses of the remainders (m/N per sample) on a uniform grid.

        The grid has ``cells_per_rayleigh`` cells per Rayleigh travel time. The
        sequence h_n = A_n - A_(n-1) (A_n: the remainder's average over cell n,
        A_-1 = 0) is the exact discrete system from a force held constant over
        each cell to the cell-averaged displacement; its DTFT equals the
        continuous transfer times sinc^2(f dt) up to aliasing. The last entry
        carries the step from the final cell to the static value.

        Returns
        -------
        dt : float
            Sample interval, s.
        sequences : list of numpy.ndarray
            Four 1-D arrays (Z, R per vertical force; R per radial force;
            T per transverse force).
        """
        key = int(cells_per_rayleigh)
        if key in self._cache:
            return self._cache[key]
        dT = self.gamma / key
        n_window = _LAMB_WINDOW * key
        averages = self._cell_averages(np.arange(n_window + 1) * dT)
        finals = np.array([
            self.static["vz"] + self.k_z / self.gamma,
            self.static["vr"] - self.k_r,
            self.static["hr"],
            self.static["tt"] + self.k_2 / self.gamma - self.k_sh,
        ])
        sequences = []
        for row in range(4):
            a = averages[row]
            n_tail = min(_LAMB_TAIL * key, _LAMB_MAX_TAIL)
            if row == 1 and n_tail > n_window:
                a = np.concatenate([a, self._radial_tail(np.arange(n_window, n_tail + 1) * dT)])
            sequences.append(np.diff(np.concatenate([[0.0], a, [finals[row]]])))
        result = (dT * self.r, sequences)
        self._cache[key] = result
        return result
