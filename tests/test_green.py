"""Tests of basalseis.seismic.green: Rayleigh, Lamb and empirical Green's functions, footprints."""
import math

import numpy as np
import pytest
import scipy.signal

from basalseis.seismic.green import (
    ARRIVAL_ENERGY_FRACTION,
    POISSON_ELLIPTICITY,
    EmpiricalGreen,
    Footprint,
    Green,
    LambGreen,
    RayleighGreen,
    footprint,
)

# A Poisson solid (nu = 1/4) used throughout the Lamb tests.
VS = 500.0
VP = math.sqrt(3.0) * VS
RHO = 2000.0
MU = RHO * VS ** 2
R = 200.0
CR_POISSON = math.sqrt(2.0 - 2.0 / math.sqrt(3.0))  # c_R / vs for nu = 1/4 (root of the Rayleigh cubic)


@pytest.fixture(scope="module")
def lamb():
    return LambGreen(R, VP, VS, RHO)


def _tsai_amplitude(f, r, v0=1295.0, xi=0.374, q0=20.0, eta=0.0, f0=1.0, rho=2650.0, n=1.0):
    """Tsai et al. (2012) Eq. (4) amplitude, written out independently."""
    vc = v0 * (f / f0) ** -xi
    vu = vc / (1 + xi)
    q = q0 * (f / f0) ** eta
    k = 2 * np.pi * f / vc
    return n * k / (8 * rho * vc * vu) * np.sqrt(2 / (np.pi * k * r)) * np.exp(-np.pi * f * r / (vu * q))


def _impulse(green, fs, n, motion, taper_hz=None, static=False):
    """Impulse response (3, n) from the transfer, optionally with a Gaussian spectral taper.

    ``static=True`` puts the 0-Hz limit back (the transfer is 0 there by convention), so that the
    periodic response of a half-space with a static offset has no constant floor.
    """
    f = np.fft.rfftfreq(n, 1 / fs)
    g = np.zeros((3, f.size), complex)
    g[:, 1:] = green.transfer(f[1:], motion)
    if static:
        g[:, 0] = green.transfer([1e-6 * f[1]], motion)[:, 0].real
    if taper_hz is not None:
        g *= np.exp(-(f / taper_hz) ** 2)
    return np.fft.irfft(g * fs, n)


# --------------------------------------------------------------------------
# RayleighGreen
# --------------------------------------------------------------------------
def test_rayleigh_amplitude_is_tsai_formula():
    f = np.array([0.5, 1.0, 3.0, 10.0, 40.0])
    g = RayleighGreen(600.0, n_vertical=0.8, azimuth=30.0)
    z, r_ = g.transfer(f, "Z"), g.transfer(f, "R")
    tsai = _tsai_amplitude(f, 600.0, n=0.8)
    # same arithmetic in another order: agreement to rounding (1e-12)
    np.testing.assert_allclose(np.abs(z[1]), tsai, rtol=1e-12)
    np.testing.assert_allclose(np.abs(r_[1]), POISSON_ELLIPTICITY * tsai, rtol=1e-12)
    # radial force part cos(az) Fx + sin(az) Fz, with N_h = N ellipticity by default
    c, s = math.cos(math.radians(30.0)), math.sin(math.radians(30.0))
    np.testing.assert_allclose(np.abs(z[0]), c * POISSON_ELLIPTICITY * tsai, rtol=1e-12)
    np.testing.assert_allclose(np.abs(z[2]), s * POISSON_ELLIPTICITY * tsai, rtol=1e-12)
    # reciprocity: Z per radial force equals R per vertical force
    np.testing.assert_allclose(z[0] / c, r_[1], rtol=1e-12)
    # without Love-wave parameters channel T is an error (it was a silent zero trace), nothing at 0 Hz
    with pytest.raises(ValueError, match="no Love waves.*love_v0"):
        g.transfer(f, "T")
    assert g.motions == ("Z", "R")
    assert np.all(g.transfer([0.0], "Z") == 0)


def test_rayleigh_defaults_come_from_the_poisson_ratio():
    # n_vertical and the ellipticity default to the half-space of poisson_ratio (0.25): Tsai's N from
    # Lamb's Rayleigh-pole residue, 0.6204 (test_lamb_rayleigh_constants), and sqrt(2 sqrt(3) - 3);
    # n_horizontal by reciprocity n_v * eps = 0.4226. The old default n_vertical = 1.0 is 4.15 dB louder.
    g = RayleighGreen(600.0)
    assert g.n_vertical == pytest.approx(_tsai_n_from_residue(VP, VS), rel=1e-9)
    assert g.ellipticity == pytest.approx(POISSON_ELLIPTICITY, rel=1e-12)
    assert g.n_horizontal == pytest.approx(g.n_vertical * POISSON_ELLIPTICITY, rel=1e-12)
    f = np.array([1.0, 10.0])
    old = RayleighGreen(600.0, n_vertical=1.0, ellipticity=POISSON_ELLIPTICITY)
    level = 20 * np.log10(np.abs(g.transfer(f)[1]) / np.abs(old.transfer(f)[1]))
    np.testing.assert_allclose(level, 20 * np.log10(0.6204032), atol=1e-6)  # -4.147 dB
    # another Poisson ratio gives LambGreen's constants of that ratio
    nu40 = RayleighGreen(600.0, poisson_ratio=0.4)
    lamb40 = LambGreen(100.0, VS * math.sqrt(2 * 0.6 / 0.2), VS, RHO)
    assert lamb40.poisson_ratio == pytest.approx(0.4, rel=1e-12)
    assert nu40.n_vertical == pytest.approx(lamb40.rayleigh_n, rel=1e-9)
    assert nu40.ellipticity == pytest.approx(lamb40.rayleigh_ellipticity, rel=1e-9)


def test_love_waves_of_a_transverse_force():
    # channel T: -i N_L |G_0,L| exp(-i(k_L r - pi/4)) times the force's transverse part, with the Love
    # wave's own velocity law and Q in Tsai's Eq. (4) form (written out independently in _tsai_amplitude)
    g = RayleighGreen(600.0, azimuth=30.0, love_v0=1500.0, love_xi=0.3, love_q0=30.0, n_love=0.9)
    assert g.motions == ("Z", "R", "T")
    f = np.array([0.5, 2.0, 9.0, 40.0])
    t = g.transfer(f, "T")
    env = _tsai_amplitude(f, 600.0, v0=1500.0, xi=0.3, q0=30.0, n=0.9)
    c, s = math.cos(math.radians(30.0)), math.sin(math.radians(30.0))
    np.testing.assert_allclose(np.abs(t[0]), s * env, rtol=1e-12)  # transverse part of F_x: -sin(az)
    np.testing.assert_allclose(np.abs(t[2]), c * env, rtol=1e-12)  # of F_z: cos(az)
    assert np.all(t[1] == 0)  # a vertical force excites no Love waves
    k = 2 * np.pi * f / (1500.0 * f ** -0.3)
    np.testing.assert_allclose(t[2] / np.abs(t[2]), -1j * np.exp(-1j * (k * 600.0 - np.pi / 4)), atol=1e-12)
    np.testing.assert_allclose(t[0] / t[2], -s / c, rtol=1e-12)
    # the displacement along a force is -i x (positive envelope) for both wave types: compare the
    # downward force's downward motion, -Z
    z = g.transfer(f, "Z")[1]
    np.testing.assert_allclose((-z / np.abs(z)) / (t[2] / np.abs(t[2])),
                               np.exp(-1j * 600.0 * (2 * np.pi * f / (1295.0 * f ** -0.374) - k)), atol=1e-12)
    # Love group delay r (1 + xi_L) / v_L: the phase slope -d(phase)/d(omega) of the transfer
    fc, df = 5.0, 1e-4
    ph = np.unwrap(np.angle(g.transfer([fc - df, fc + df], "T")[2]))
    delay = -(ph[1] - ph[0]) / (2 * np.pi * 2 * df)
    assert delay == pytest.approx(600.0 * 1.3 / (1500.0 * fc ** -0.3), rel=1e-6)
    # a faster Love wave arrives first: without dispersion at r / love_v0, with it at its edge frequency
    fast = RayleighGreen(600.0, xi=0.0, love_v0=2000.0, love_xi=0.0)
    assert fast.first_arrival() == pytest.approx(600.0 / 2000.0, rel=1e-15)
    assert fast.first_arrival([3.0, 10.0]) == pytest.approx(0.3, rel=1e-15)
    assert RayleighGreen(600.0).first_arrival() == RayleighGreen(600.0, love_v0=500.0).first_arrival()
    # defaults of the Love law are the Rayleigh law's exponents and Q
    d = RayleighGreen(600.0, love_v0=1500.0)
    assert (d.love_xi, d.love_q0, d.love_eta, d.n_love) == (d.xi, d.q0, d.eta, 1.0)


def test_phase_velocity_law_warns_beyond_its_band():
    import warnings

    from basalseis.seismic.green import LAW_MIN_PHASE_VELOCITY, PhaseVelocityLawWarning

    g = RayleighGreen(100.0)
    # the default band ends where Tsai's law falls to 200 m/s: f = (1295 / 200)^(1 / 0.374) = 147.6 Hz
    assert g.law_max_frequency == pytest.approx((1295.0 / LAW_MIN_PHASE_VELOCITY) ** (1 / 0.374), rel=1e-12)
    assert g.law_max_frequency == pytest.approx(147.6, abs=0.05)
    with pytest.warns(PhaseVelocityLawWarning, match=r"up to 1000 Hz.*97\.78 m/s"):
        g.transfer([10.0, 1000.0])  # 1295 * 1000^-0.374 = 97.78 m/s
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        g.transfer([10.0, 1000.0])  # once per instance
        RayleighGreen(100.0).transfer([1.0, 125.0])  # a 250 Hz node's band: inside
        RayleighGreen(100.0, law_max_frequency=np.inf).transfer([1e3])
        RayleighGreen(100.0, xi=0.0).transfer([1e4])  # a constant velocity holds everywhere
    with pytest.warns(PhaseVelocityLawWarning, match="Love"):  # the slower law sets the band
        RayleighGreen(100.0, love_v0=900.0, love_xi=0.5).transfer([30.0])  # 900 * 30^-0.5 = 164 m/s


def test_rayleigh_phase_and_retrograde_ellipse():
    g = RayleighGreen(800.0, xi=0.0, q0=np.inf)
    f = np.array([2.0, 7.0])
    k = 2 * np.pi * f / 1295.0
    z, r_ = g.transfer(f, "Z")[1], g.transfer(f, "R")[1]
    # Z per downward force: +i |G| exp(-i(kr - pi/4)) (far field of Lamb's +i C H0^(2)(kr))
    np.testing.assert_allclose(z / np.abs(z), 1j * np.exp(-1j * (k * 800.0 - np.pi / 4)), atol=1e-12)
    # R = i eps Z: with exp(+2 pi i f t) in the inverse transform, u_R = -eps sin(theta), u_Z = cos(theta):
    # at the top of the ellipse the ground moves back towards the source (retrograde)
    np.testing.assert_allclose(r_ / z, 1j * POISSON_ELLIPTICITY, rtol=1e-12)


def test_rayleigh_causality():
    g = RayleighGreen(1000.0)
    fs, n = 200.0, 2 ** 16
    t = np.arange(n) / fs
    first = g.first_arrival()
    h = _impulse(g, fs, n, "Z")
    for row in (0, 1):
        e = h[row] ** 2
        # the energy-fraction definition of first_arrival puts 1e-6 of the energy below it; Tsai's
        # acausal constant-Q pulse width r/(2 v_u Q) ~ 0.03 s adds a little: demand < 1e-3
        assert e[t < first].sum() / e.sum() < 1e-3
        # nothing wrapped to negative times (the end of the window): the acausal-FFT-sign bug
        assert e[t > n / fs / 2].sum() / e.sum() < 1e-3
    # the same check catches the wrong sign: conj(transfer) puts the energy at negative times
    f = np.fft.rfftfreq(n, 1 / fs)
    bad = np.fft.irfft(np.conj(np.concatenate([[0], g.transfer(f[1:], "Z")[1]])) * fs, n)
    assert (bad[t > n / fs / 2] ** 2).sum() / (bad ** 2).sum() > 0.99


@pytest.mark.parametrize("kwargs", [{}, {"xi": 0.0}, {"xi": 0.05, "eta": 0.5}, {"xi": -0.3}])
def test_rayleigh_last_arrival_bounds_the_energy(kwargs):
    """After last_arrival (band 2-125 Hz, velocity) at most ARRIVAL_ENERGY_FRACTION
    (1e-6) of the impulse response's energy arrives, checked on a 16x longer
    window than response_end needed, with synthesis' own anti-alias taper and the
    same low cut (1.5e-6 allowed: the two windows resolve the low cut
    differently); a time 10 % earlier lets more through. Dispersion (either sign
    of xi), the constant-Q pulse's t^-3 energy tail and the band edge all set it:
    at 1 km it is 3.33 s (default) and 1.72 s (xi = 0, group arrival 0.77 s)."""
    from basalseis.seismic.base import antialias_gain

    g = RayleighGreen(1000.0, **kwargs)
    last = g.last_arrival(125.0, min_frequency=2.0, derivative=1)
    fs, n = 250.0, 2 ** 16
    f = np.fft.rfftfreq(n, 1 / fs)[1:]
    weight = antialias_gain(f, fs) * 2j * np.pi * f * 0.5 * (1 - np.cos(np.pi * np.clip(f - 1.0, 0, 1)))
    energy = np.zeros(n)
    for motion in g.motions:  # Z and R: channel T has no Love waves without love_v0 (it was a zero row)
        rows = np.concatenate([np.zeros((3, 1)), g.transfer(f, motion) * weight], axis=1)
        energy += (np.fft.irfft(rows, n, axis=1) ** 2).sum(axis=0)
    t = np.arange(n) / fs
    causal = t < n / fs / 2
    after = energy[causal & (t >= last)].sum() / energy.sum()
    assert after <= 1.5e-6
    assert energy[causal & (t >= 0.9 * last)].sum() / energy.sum() > after
    assert last > g.first_arrival() if kwargs.get("xi", 0.374) >= 0 else last > 1.0


def test_last_arrival_of_the_other_responses():
    """Lamb: 4 r / c_R; any object with a transfer function goes through
    response_end (a pure delay of 0.4 s through a 2-125 Hz band reads
    1.56 s: the delay plus the low cut's own ringing); bad bands name the
    parameter."""
    from basalseis.seismic.green import response_end

    lamb = LambGreen(1000.0, vp=2000.0, vs=1155.0, density=2650.0)
    assert lamb.last_arrival(100.0) == pytest.approx(4000.0 / lamb.rayleigh_velocity, rel=1e-15)

    class Delay:
        def transfer(self, frequency, motion="Z"):
            return np.exp(-2j * np.pi * np.asarray(frequency) * 0.4)[None, :] * np.ones((3, 1))

    assert 0.4 < response_end(Delay(), 125.0, 2.0) < 2.5
    with pytest.raises(ValueError, match="max_frequency"):
        response_end(Delay(), -1.0)
    with pytest.raises(ValueError, match="min_frequency"):
        response_end(Delay(), 125.0, 200.0)
    with pytest.raises(ValueError, match="derivative"):
        response_end(Delay(), 125.0, 2.0, derivative=3)


@pytest.mark.filterwarnings("ignore::basalseis.seismic.green.PhaseVelocityLawWarning")  # it samples to 200 Hz
def test_rayleigh_first_arrival_energy_fraction():
    g = RayleighGreen(1000.0)
    p, q = 1 + 5 * 0.374, 1 + 0.374
    f = np.linspace(1e-4, 200.0, 400001)
    energy = np.abs(g.transfer(f, "Z")[1]) ** 2
    cumulative = np.cumsum(energy) / energy.sum()
    f_edge = f[np.searchsorted(cumulative, ARRIVAL_ENERGY_FRACTION)]
    # numerical quantile of |G|^2 vs the incomplete-gamma inversion, to the grid's 5e-4 Hz (0.1 %)
    assert g.first_arrival() == pytest.approx(g.first_arrival(frequency=f_edge), rel=2e-3)
    assert p > 0 and q > 0
    assert RayleighGreen(1000.0, xi=0.0).first_arrival() == pytest.approx(1000.0 / 1295.0, rel=1e-15)
    assert RayleighGreen(1000.0, q0=np.inf).first_arrival() == 0.0
    # xi <= -0.4: |G|^2 ~ f^(1 + 5 xi) holds unbounded energy at low frequencies, no
    # fraction of it is defined, and the bound 0 comes back (it raised or gave inf); just
    # above -0.4 the edge frequency underflows to 0 Hz and the same bound is returned
    for xi in (-0.4, -0.4 + 1e-12, -0.5, -0.9):
        assert RayleighGreen(1000.0, xi=xi).first_arrival() == 0.0
    early = RayleighGreen(1000.0, xi=-0.3).first_arrival()
    assert 0.0 < early < 1000.0 / 1295.0  # fast high frequencies arrive before r / v0
    assert g.first_arrival(frequency=[1.0, 5.0]) == pytest.approx(1000.0 * 1.374 / 1295.0, rel=1e-14)


@pytest.mark.parametrize("fc", [1.0, 5.0])
def test_rayleigh_group_delay(fc):
    r = 3000.0
    g = RayleighGreen(r)
    fs, n = 100.0, 2 ** 17
    t = np.arange(n) / fs
    t0, sigma = 200.0, 0.02 * fc  # a Gaussian packet of spectral width sigma (Hz)
    force = np.exp(-0.5 * ((t - t0) * 2 * np.pi * sigma) ** 2) * np.cos(2 * np.pi * fc * (t - t0))
    f = np.fft.rfftfreq(n, 1 / fs)
    spectrum = np.fft.rfft(force) / fs
    u_spec = np.zeros(f.size, complex)
    u_spec[1:] = g.transfer(f[1:], "Z")[1] * spectrum[1:]
    u = np.fft.irfft(u_spec * fs, n)
    envelope = np.abs(scipy.signal.hilbert(u))
    k = int(np.argmax(envelope))
    y0, y1, y2 = envelope[k - 1:k + 2]
    peak = t[k] + 0.5 * (y0 - y2) / (y0 - 2 * y1 + y2) / fs
    expected = r / g.group_velocity(fc)[0]
    # the packet's centroid frequency moves by sigma^2 d ln|G|/df (about 2e-3 fc here), which shifts
    # the group delay by xi times that; 1e-3 relative covers it
    assert peak - t0 == pytest.approx(expected, rel=1e-3)


# --------------------------------------------------------------------------
# LambGreen
# --------------------------------------------------------------------------
def _tsai_n_from_residue(vp, vs):
    """N from the Rayleigh-pole residue of the frequency-wavenumber integral (independent of green.py).

    Z per downward force ~ i k_R nu_p ks^2 / (2 mu |R'(k_R)|) H0^(2)(k_R r), R(k) = (2k^2-ks^2)^2 - 4k^2 nu_p nu_s;
    Tsai's N k/(8 rho c^2) sqrt(2/(pi k r)) matches it for N = 4 (c_R/vs)^2 nu_p ks^2 / |R'(k_R)| (omega = 1).
    """
    ks, kp = 1 / vs, 1 / vp
    cr = CR_POISSON * vs
    kr = 1 / cr

    def rayleigh(k):
        return (2 * k * k - ks * ks) ** 2 - 4 * k * k * np.sqrt(k * k - kp * kp) * np.sqrt(k * k - ks * ks)

    h = 1e-6 * kr
    derivative = (rayleigh(kr + h) - rayleigh(kr - h)) / (2 * h)
    return 4 * (cr / vs) ** 2 * np.sqrt(kr * kr - kp * kp) * ks ** 2 / abs(derivative)


def test_lamb_rayleigh_constants(lamb):
    assert lamb.poisson_ratio == pytest.approx(0.25, rel=1e-14)
    assert lamb.rayleigh_velocity / VS == pytest.approx(CR_POISSON, rel=1e-13)
    assert lamb.rayleigh_velocity / VS == pytest.approx(0.9194, abs=5e-5)
    assert lamb.rayleigh_ellipticity == pytest.approx(POISSON_ELLIPTICITY, rel=1e-12)
    assert POISSON_ELLIPTICITY == pytest.approx(0.681, abs=5e-4)
    # finite-difference derivative of the Rayleigh function: ~1e-9
    assert lamb.rayleigh_n == pytest.approx(_tsai_n_from_residue(VP, VS), rel=1e-7)
    assert lamb.rayleigh_n == pytest.approx(0.6204, abs=1e-4)


def test_lamb_arrival_times(lamb):
    tp, ts, tr = R / VP, R / VS, R / (CR_POISSON * VS)
    assert lamb.arrival_times() == pytest.approx({"P": tp, "S": ts, "Rayleigh": tr}, rel=1e-13)
    assert lamb.first_arrival() == pytest.approx(tp, rel=1e-15)
    eps = 1e-6
    z = lamb.step_response([tp * (1 - eps), tp * (1 + eps), tp * (1 + 2 * eps)], "Z")[1]
    # P: nothing before, a linear onset after (S ~ (t - tP)), and it is upward for a downward force
    assert z[0] == 0.0 and z[1] > 0
    assert z[2] / z[1] == pytest.approx(2.0, rel=1e-3)
    # S: the transverse response to a transverse force jumps by exactly 1/(2 pi mu r) (Chao's SH front)
    t_ = lamb.step_response([ts * (1 - eps), ts * (1 + eps)], "T")
    jump = (t_[2, 1] - t_[2, 0]) / math.cos(0.0)
    assert jump == pytest.approx(1 / (2 * np.pi * MU * R), rel=1e-3)  # 1e-6 of t_S either side: O(1e-3) drift
    # Rayleigh: Z grows as K (gamma^2 - T^2)^-1/2 from below (T = t/r, gamma = 1/c_R). The far field of
    # exactly this singularity is Tsai's wave with N = 4 pi rho r K c_R^3, so K follows from the residue N
    gamma = 1 / (CR_POISSON * VS)
    k_expected = _tsai_n_from_residue(VP, VS) / (4 * np.pi * RHO * R * (CR_POISSON * VS) ** 3)
    d = 1e-8  # relative distance from t_R; corrections are O(sqrt(d)) = 1e-4
    z = lamb.step_response([tr * (1 - d)], "Z")[1, 0]
    assert z * gamma * np.sqrt(1 - (1 - d) ** 2) == pytest.approx(k_expected, rel=1e-3)
    # R per downward force: singular as (t - t_R)^-1/2 from above, towards the source
    d = np.array([1e-6, 1e-8])
    r_ = lamb.step_response(tr * (1 + d), "R")[1]
    ratio = r_ * np.sqrt(d)
    assert ratio[1] < 0 and ratio[0] / ratio[1] == pytest.approx(1.0, rel=1e-2)  # O(sqrt(d)) = 1e-3
    # the vertical singularity is the only one: |Z| peaks at t_R on a fine grid
    t = np.linspace(0.5 * tr, 1.5 * tr, 20001)
    z = lamb.step_response(t, "Z")[1]
    assert abs(t[np.argmax(z)] - tr) <= t[1] - t[0]


def test_lamb_statics(lamb):
    nu = 0.25
    late = lamb.step_response([1.01 * R / lamb.rayleigh_velocity, 30 * R / VS], "Z")
    radial = lamb.step_response([30 * R / VS], "R")
    transverse = lamb.step_response([30 * R / VS], "T")
    boussinesq_z = -(1 - nu) / (2 * np.pi * MU * R)  # downward for a downward load
    boussinesq_r = -(1 - 2 * nu) / (4 * np.pi * MU * R)  # towards the load
    # Pekeris: for nu = 1/4 the vertical displacement is static as soon as the Rayleigh wave has passed
    np.testing.assert_allclose(late[1], boussinesq_z, rtol=1e-7)
    # reciprocity: Z per radial force = R per vertical force; Cerruti's R along and T across the force
    # the R response to a vertical force settles slowly, as (t_S/t)^2 / 2 ~ 6e-4 at 30 t_S
    np.testing.assert_allclose(late[0, 1], boussinesq_r, rtol=2e-3)
    np.testing.assert_allclose(radial[1], boussinesq_r, rtol=2e-3)
    np.testing.assert_allclose(radial[0], 1 / (2 * np.pi * MU * R), rtol=1e-7)
    np.testing.assert_allclose(transverse[2], (1 - nu) / (2 * np.pi * MU * R), rtol=1e-7)
    # the transfer tends to the same statics at low frequency (kr = 2 pi 1e-3: corrections ~1e-3)
    f = [1e-3 * lamb.rayleigh_velocity / R]
    np.testing.assert_allclose(lamb.transfer(f, "Z")[1].real, boussinesq_z, rtol=2e-3)
    np.testing.assert_allclose(lamb.transfer(f, "T")[2].real, (1 - nu) / (2 * np.pi * MU * R), rtol=2e-3)


@pytest.mark.parametrize("vp_over_vs", [1.5, 2.0, 3.0])
def test_lamb_statics_any_poisson_ratio(vp_over_vs):
    g = LambGreen(50.0, vp_over_vs * 300.0, 300.0, 1800.0)
    nu, mu = g.poisson_ratio, 1800.0 * 300.0 ** 2
    s = g.step_response([40 * 50.0 / 300.0], "Z")
    x = g.step_response([40 * 50.0 / 300.0], "R")
    y = g.step_response([40 * 50.0 / 300.0], "T")
    unit = 1 / (2 * np.pi * mu * 50.0)
    np.testing.assert_allclose(s[1], -(1 - nu) * unit, rtol=1e-6)  # Boussinesq
    np.testing.assert_allclose(x[1], -(1 - 2 * nu) * unit / 2, rtol=2e-3)  # radial tail ~ (1/40)^2
    np.testing.assert_allclose(x[0], unit, rtol=1e-6)  # Cerruti
    np.testing.assert_allclose(y[2], (1 - nu) * unit, rtol=1e-6)


@pytest.mark.parametrize("vp_over_vs", [math.sqrt(3.0), 2.5])
def test_lamb_horizontal_steps_stay_static_at_late_times(vp_over_vs):
    # Chao (1960): after the Rayleigh wave, R per radial and T per transverse force sit at Cerruti's
    # statics. A single 64-node slowness rule over [b^2, T^2] drifted from them (1 % at 150 t_R, 7-10 %
    # at 200 t_R, 40-100x by 1000 t_R); on geometric pieces the values stay within 3.1e-7 of them up to
    # 3000 t_R (measured: the floor is rounding in the pole subtraction, which grows as T^2), so 1e-6.
    g = LambGreen(R, vp_over_vs * VS, VS, RHO)
    nu, unit = g.poisson_ratio, 1 / (2 * np.pi * MU * R)
    t = np.array([150.0, 200.0, 1000.0, 3000.0]) * R / g.rayleigh_velocity
    np.testing.assert_allclose(g.step_response(t, "R")[0], unit, rtol=1e-6)
    np.testing.assert_allclose(g.step_response(t, "T")[2], (1 - nu) * unit, rtol=1e-6)
    np.testing.assert_allclose(g.step_response(t, "Z")[1], -(1 - nu) * unit, rtol=1e-6)  # Boussinesq
    # the cross term settles as (t_S/t)^2: within 1e-4 of Boussinesq's radial value by 150 t_R
    np.testing.assert_allclose(g.step_response(t, "R")[1], -(1 - 2 * nu) * unit / 2, rtol=1e-4)


def test_lamb_module_imports_in_a_fresh_interpreter():
    # green.py's docstring sends users to basalseis.seismic.lamb; importing it first used to fail with a
    # circular import (green.py imported LambGreen from lamb at its end, while lamb was half made)
    import subprocess
    import sys

    for statement in ("import basalseis.seismic.lamb as m; m.LambGreen",
                      "from basalseis.seismic.green import LambGreen",
                      "from basalseis.seismic import LambGreen"):
        done = subprocess.run([sys.executable, "-c", statement], capture_output=True, text=True, timeout=120)
        assert done.returncode == 0, done.stderr[-1500:]


def test_lamb_matches_rayleigh_model_far_field(lamb):
    tr = R / lamb.rayleigh_velocity
    f = np.linspace(80, 240, 81) / tr  # k r from 500 to 1500
    rayleigh = lamb.rayleigh_equivalent()
    # the N the test derives from the residue, not the module's own
    assert rayleigh.n_vertical == pytest.approx(_tsai_n_from_residue(VP, VS), rel=1e-7)
    exact_z, model_z = lamb.transfer(f, "Z"), rayleigh.transfer(f, "Z")
    exact_r, model_r = lamb.transfer(f, "R"), rayleigh.transfer(f, "R")
    # vertical force -> Z and -> R (= radial force -> Z): the body waves left out of the Rayleigh model
    # fall off as (k r)^-3/2 against it and are below 0.2 % (Z) and 0.5 % (R) at k r > 500
    for exact, model, tol in ((exact_z[1], model_z[1], 5e-3), (exact_r[1], model_r[1], 1e-2),
                              (exact_z[0], model_z[0], 1e-2)):
        ratio = exact / model
        assert np.max(np.abs(np.abs(ratio) - 1)) < tol
        assert np.max(np.abs(np.angle(ratio))) < tol  # polarity and phase agree
    # radial force -> R: the S wave decays only as (k r)^-1 against the Rayleigh wave; 3 % here
    ratio = exact_r[0] / model_r[0]
    assert np.max(np.abs(np.abs(ratio) - 1)) < 3e-2 and np.max(np.abs(np.angle(ratio))) < 3e-2


def test_lamb_polarity_downward_force(lamb):
    tp, tr = R / VP, R / lamb.rayleigh_velocity
    z = lamb.step_response([1.05 * tp, 0.999 * tr, 1.001 * tr], "Z")[1]
    # a downward step of force: first motion up, an upward heave before t_R, pushed down after
    assert z[0] > 0 and z[1] > 0 and z[2] < 0
    # and the Rayleigh model's sign is Lamb's: +i in Z per downward force
    f = np.array([50.0, 100.0]) / tr
    ratio = lamb.transfer(f, "Z")[1] / (1j * np.abs(lamb.rayleigh_equivalent().transfer(f, "Z")[1])
                                       * np.exp(-1j * (2 * np.pi * f * tr - np.pi / 4)))
    assert np.all(np.abs(np.angle(ratio)) < 1e-2)


def test_lamb_causality(lamb):
    tr = R / lamb.rayleigh_velocity
    fs, n = 64 / tr, 4096
    t = np.arange(n) / fs
    taper = fs / 8  # Gaussian taper exp(-(f/taper)^2): time spread sigma = 1/(sqrt(2) pi taper)
    margin = 5 / (np.sqrt(2) * np.pi * taper)
    for motion, row in (("Z", 1), ("R", 1), ("R", 0), ("T", 2)):
        h = _impulse(lamb, fs, n, motion, taper, static=True)[row]
        e = h ** 2
        assert e[t < lamb.first_arrival() - margin].sum() / e.sum() < 1e-6
        assert e[t > n / fs / 2].sum() / e.sum() < 1e-6


def test_lamb_transfer_converged(lamb):
    tr = R / lamb.rayleigh_velocity
    f = np.geomspace(0.05, 20, 40) / tr
    fine = LambGreen(R, VP, VS, RHO, oversampling=32)
    for motion, rows in (("Z", [0, 1]), ("R", [0, 1]), ("T", [2])):
        a, b = lamb.transfer(f, motion)[rows], fine.transfer(f, motion)[rows]
        # aliasing of the sampled remainder at the default oversampling: < 1e-4
        assert np.max(np.abs(a - b) / np.abs(b)) < 1e-4
    # a non-uniform frequency set (direct DTFT) and a uniform one (chirp z) agree
    uniform = np.linspace(0.1, 10, 50) / tr
    rng = np.random.default_rng(0)
    scrambled = rng.permutation(uniform)
    np.testing.assert_allclose(lamb.transfer(scrambled, "Z")[:, np.argsort(scrambled)],
                               lamb.transfer(uniform, "Z"), rtol=1e-9)


# --------------------------------------------------------------------------
# EmpiricalGreen
# --------------------------------------------------------------------------
def test_empirical_round_trip():
    from obspy import Trace, UTCDateTime

    g = RayleighGreen(300.0)
    fs, n = 250.0, 4096
    h = g.impulse_response(fs, n, "Z")
    f = np.fft.rfftfreq(n, 1 / fs)[1:-1]  # irfft drops the imaginary part of the Nyquist bin
    start = UTCDateTime(2024, 1, 1)
    tr = Trace(h[1] * 3.0, header={"sampling_rate": fs, "channel": "HHZ", "starttime": start})
    emp = EmpiricalGreen(tr, impulse=3.0, distance=300.0)
    np.testing.assert_allclose(emp.transfer(f, "Z")[1], g.transfer(f, "Z")[1], rtol=1e-9, atol=1e-12 * np.abs(
        g.transfer(f, "Z")[1]).max())
    assert np.all(emp.transfer(f, "Z")[[0, 2]] == 0)
    # velocity record, impulse 0.5 s before the trace starts
    vel = np.fft.irfft(np.concatenate([[0], 2j * np.pi * f * g.transfer(f, "Z")[1], [0]]) * fs, n)
    tr = Trace(vel, header={"sampling_rate": fs, "channel": "HHZ", "starttime": start})
    emp = EmpiricalGreen(tr, output="VEL", origin=start - 0.5)
    np.testing.assert_allclose(emp.transfer(f, "Z")[1], g.transfer(f, "Z")[1] * np.exp(-2j * np.pi * f * 0.5),
                               rtol=1e-9, atol=1e-12 * np.abs(g.transfer(f, "Z")[1]).max())
    # nothing above the trace's Nyquist frequency; first arrival near the model's
    assert np.all(emp.transfer([fs], "Z") == 0)
    # first arrival: the first sample past the energy fraction, in s after the impulse
    pulse = np.zeros(1000)
    pulse[300:310] = 1.0
    emp = EmpiricalGreen(Trace(pulse, header={"sampling_rate": fs, "channel": "BHZ", "starttime": start}),
                         origin=start - 2.0)
    assert emp.first_arrival() == pytest.approx(2.0 + 300 / fs, abs=1e-12)


# --------------------------------------------------------------------------
# Footprints
# --------------------------------------------------------------------------
def test_tiny_footprint_is_the_point_green():
    f = np.array([1.0, 5.0, 20.0])
    point = RayleighGreen(500.0, azimuth=20.0)
    fp = footprint(RayleighGreen, 0.25, 500.0, n=4, azimuth=20.0)
    assert isinstance(fp, Footprint) and len(fp.greens) == 16
    k = 2 * np.pi * f / point.phase_velocity(f)
    side = 0.5
    # phase spread over the footprint: 1 - <exp(i k xi)> ~ (k side)^2 / 24; plus (side / r) geometry
    bound = (k * side) ** 2 / 12 + 2 * side / 500.0
    for motion in ("Z", "R"):
        a, b = fp.transfer(f, motion), point.transfer(f, motion)
        assert np.all(np.abs(a[1] / b[1] - 1) < bound)
    assert fp.first_arrival() == pytest.approx(point.first_arrival(), rel=1e-3)


def test_large_footprint_averages_like_its_array_factor():
    d, length, n = 5000.0, 100.0, 20
    f = np.linspace(0.5, 20.0, 60)
    point = RayleighGreen(d, q0=np.inf)
    # a line footprint along the path: each cell is at d - x_j exactly, so the coherent sum is
    # G(d) times the discrete array factor sum_j exp(i k x_j)/n, up to sqrt(d/(d-x)) spreading (< 1 %)
    fp = footprint(RayleighGreen, (length, 1e-6), d, n=(n, 1), q0=np.inf)
    k = 2 * np.pi * f / point.phase_velocity(f)
    x = (np.arange(n) + 0.5) * length / n - length / 2
    array_factor = np.exp(1j * np.outer(k, x)).mean(axis=1)
    ratio = fp.transfer(f, "Z")[1] / point.transfer(f, "Z")[1]
    assert np.max(np.abs(ratio - array_factor)) < 1e-2
    # short waves decorrelate across the footprint: the coherent sum falls well below the point value
    # (beyond the second null, kL > 4 pi, |array factor|^2 <= 1/(2 pi)^2)
    assert np.mean(np.abs(ratio[k * length > 4 * np.pi]) ** 2) < 0.05
    # while the incoherent power of uncorrelated forcing stays at the point value
    power = fp.power(f, "Z")[1] / np.abs(point.transfer(f, "Z")[1]) ** 2
    np.testing.assert_allclose(power, 1.0, rtol=2e-2)


# --------------------------------------------------------------------------
# Bad input
# --------------------------------------------------------------------------
@pytest.mark.parametrize("make, exc, words", [
    (lambda: RayleighGreen(-1.0), ValueError, ["distance", "> 0", "m"]),
    (lambda: RayleighGreen("far"), TypeError, ["distance"]),
    (lambda: RayleighGreen(100.0, q0=0.0), ValueError, ["q0", "> 0"]),
    (lambda: RayleighGreen(100.0, xi=-1.0), ValueError, ["xi", "> -1"]),
    (lambda: RayleighGreen(100.0, ground_density=np.nan), ValueError, ["ground_density", "kg/m^3"]),
    (lambda: RayleighGreen(100.0, ellipticity=0.0), ValueError, ["ellipticity"]),
    (lambda: LambGreen(0.0, 1000.0, 500.0, 2000.0), ValueError, ["distance", "> 0"]),
    (lambda: LambGreen(10.0, 600.0, 500.0, 2000.0), ValueError, ["vp", "sqrt(2) vs", "Poisson"]),
    (lambda: LambGreen(10.0, 1000.0, 500.0, True), TypeError, ["density"]),
    (lambda: RayleighGreen(100.0).transfer([-1.0, 2.0]), ValueError, ["frequency", ">= 0 Hz"]),
    (lambda: RayleighGreen(100.0).transfer([np.inf]), ValueError, ["frequency", "finite"]),
    (lambda: RayleighGreen(100.0).transfer([[1.0]]), ValueError, ["frequency", "1-D"]),
    (lambda: RayleighGreen(100.0).transfer([1.0], motion="N"), ValueError, ["motion", "'Z'", "'R'", "'T'"]),
    (lambda: RayleighGreen(100.0).transfer([1.0], motion=3), TypeError, ["motion"]),
    (lambda: RayleighGreen(100.0, poisson_ratio=0.5), ValueError, ["poisson_ratio", "< 0.5"]),
    (lambda: RayleighGreen(100.0, love_v0=-1.0), ValueError, ["love_v0", "m/s"]),
    (lambda: RayleighGreen(100.0, love_v0=900.0, love_xi=-2.0), ValueError, ["love_xi", "> -1"]),
    (lambda: RayleighGreen(100.0).transfer([1.0], motion="T"), ValueError, ["Love", "love_v0"]),
    (lambda: footprint(RayleighGreen, 100.0, 4.0), ValueError, ["centre_distance", "inside"]),
    (lambda: footprint(RayleighGreen, -1.0, 400.0), ValueError, ["area", "m^2"]),
    (lambda: footprint(RayleighGreen, 1.0, 400.0, n=0), ValueError, ["n", ">= 1"]),
    (lambda: footprint(EmpiricalGreen, 1.0, 400.0), TypeError, ["green_class"]),
    (lambda: Footprint([1.0]), TypeError, ["greens"]),
])
def test_bad_input(make, exc, words):
    with pytest.raises(exc) as info:
        make()
    for word in words:
        assert word in str(info.value)


def test_bad_empirical_input():
    from obspy import Stream, Trace

    tr = Trace(np.ones(10), header={"sampling_rate": 100.0, "channel": "HHN"})
    with pytest.raises(ValueError, match="does not end in Z, R or T"):
        EmpiricalGreen(tr)
    with pytest.raises(ValueError, match="not measured"):
        EmpiricalGreen(tr, motion="Z").transfer([1.0], "R")
    with pytest.raises(ValueError, match="impulse"):
        EmpiricalGreen(tr, motion="Z", impulse=0.0)
    with pytest.raises(ValueError, match="output"):
        EmpiricalGreen(tr, motion="Z", output="COUNTS")
    with pytest.raises(ValueError, match="component"):
        EmpiricalGreen(tr, motion="Z", component="w")
    with pytest.raises(TypeError, match="Trace or Stream"):
        EmpiricalGreen(np.ones(10))
    with pytest.raises(ValueError, match="empty"):
        EmpiricalGreen(Stream())


def test_base_class_is_abstract():
    with pytest.raises(TypeError, match="abstract"):
        Green()
    with pytest.raises(ValueError, match="n_samples"):
        RayleighGreen(10.0).impulse_response(100.0, 1)
