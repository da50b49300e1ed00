"""Tests of basalseis.analysis.spectra: PSD normalisation, Lambda, f_mean, f_c, tau_p.

Each tolerance is justified where it is used. Sampling-error tolerances are
set at four or more standard deviations of the estimator, and the random
records come from fixed seeds, so the tests are deterministic.
"""
import math
import warnings

import numpy as np
import pytest
import scipy.signal
import xarray as xr
from hypothesis import given, settings
from hypothesis import strategies as st

from basalseis.analysis import spectra

FS = 1000.0  # Hz, sampling rate of the synthetic records


def make_run(force_y, sampling_rate=FS, **attrs):
    """A minimal run Dataset following the project's run convention."""
    n = len(force_y)
    force_y = np.asarray(force_y, dtype=float)
    variables = {
        name: ("time", values, {"units": "N", "long_name": f"basal force, {name[-1]} component"})
        for name, values in (("force_x", 0.3 * force_y + 1.0), ("force_y", force_y), ("force_z", -force_y))
    }
    return xr.Dataset(
        variables,
        coords={"time": ("time", np.arange(n) / sampling_rate, {"units": "s", "long_name": "time"})},
        attrs={"sampling_rate": sampling_rate, "plate_area": 0.04, "diameter": 5e-3, **attrs},
    )


def ornstein_uhlenbeck(n, tau, sampling_rate, rng, sigma=1.0):
    """Exact discretisation of an OU process (AR(1), stationary start)."""
    a = math.exp(-1.0 / (sampling_rate * tau))
    noise = rng.normal(0.0, sigma * math.sqrt(1.0 - a * a), n)
    x, _ = scipy.signal.lfilter([1.0], [1.0, -a], noise, zi=[a * rng.normal(0.0, sigma)])
    return x


# --------------------------------------------------------------------------
# PSD normalisation
# --------------------------------------------------------------------------
@settings(max_examples=60, deadline=None)
@given(n=st.integers(4, 3000), seed=st.integers(0, 2**32 - 1),
       mean=st.floats(-1e3, 1e3), scale=st.floats(1e-3, 1e3))
def test_parseval_periodogram(n, seed, mean, scale):
    x = mean + scale * np.random.default_rng(seed).normal(size=n)
    f, p = spectra.psd(x, FS)
    # Exact identity (rfft Parseval with the one-sided doubling); rounding of
    # a float64 FFT of <= 3000 points is ~1e-14 relative, so 1e-10 is safe.
    assert np.sum(p) * (f[1] - f[0]) == pytest.approx(np.var(x), rel=1e-10)
    assert f[0] == 0.0 and f[-1] <= FS / 2
    assert len(f) == n // 2 + 1


def test_psd_matches_seed_equation():
    # Seed Eq. (PSD): P = (N / fs) |F~|^2 with F~ = DFT / N (two-sided); the
    # one-sided PSD is twice that between 0 Hz and Nyquist. Exact to rounding.
    x = np.random.default_rng(1).normal(3.0, 1.0, 512)
    f, p = spectra.psd(x, FS)
    ft = np.fft.rfft(x - x.mean()) / x.size
    seed_two_sided = x.size / FS * np.abs(ft) ** 2
    np.testing.assert_allclose(p[1:-1], 2 * seed_two_sided[1:-1], rtol=1e-12)
    np.testing.assert_allclose(p[-1], seed_two_sided[-1], rtol=1e-12)


def test_welch_and_rms_levels_for_white_noise():
    # White noise of variance 1 has one-sided PSD S = 2 / fs. Welch averages
    # K ~ 63 Hann segments per bin, so the bin-averaged level over 2049 bins
    # has a relative error well below 1 %; 3 % is > 5 sigma.
    x = np.random.default_rng(2).normal(size=2**17)
    s = 2.0 / FS
    f, pw = spectra.psd(x, FS, method="welch", segment_duration=4.096)
    assert np.mean(pw[1:-1]) == pytest.approx(s, rel=0.03)
    assert np.sum(pw) * (f[1] - f[0]) == pytest.approx(np.var(x), rel=0.03)
    # The seed's RMS over segments: each segment periodogram is exponential
    # (chi^2, 2 dof) with mean S, so mean(P^2) = 2 S^2 -- same budget.
    _, pr = spectra.psd(x, FS, method="rms", segment_duration=4.096)
    assert np.mean(pr[1:-1] ** 2) == pytest.approx(2 * s**2, rel=0.05)


def test_all_input_types_agree():
    rng = np.random.default_rng(3)
    x = 50.0 + rng.normal(size=1024)
    ds = make_run(x)
    da = ds["force_y"]
    da_attrs = xr.DataArray(x, dims="time", attrs={"sampling_rate": FS})
    ref = spectra.psd(x, FS)[1]
    for record in (ds, da_attrs):  # sample rate from Dataset / DataArray attrs: identical bits
        np.testing.assert_array_equal(spectra.psd(record)[1], ref)
        assert spectra.fluctuation(record) == spectra.fluctuation(x, FS)
        assert spectra.mean_frequency(record) == spectra.mean_frequency(x, FS)
    # From the time coordinate the rate carries the coordinate's rounding
    # (~1e-16 relative), hence 1e-12.
    np.testing.assert_allclose(spectra.psd(da)[1], ref, rtol=1e-12)
    assert spectra.mean_frequency(da) == pytest.approx(spectra.mean_frequency(x, FS), rel=1e-12)
    # component= picks another variable; "x" abbreviates "force_x".
    np.testing.assert_array_equal(spectra.psd(ds, component="x")[1], spectra.psd(0.3 * x + 1.0, FS)[1])
    np.testing.assert_array_equal(spectra.psd(ds, component="force_z")[1], spectra.psd(-x, FS)[1])
    # A DataArray with a component dimension is selected by label.
    stacked = xr.concat([ds["force_x"], ds["force_y"]], dim="component").assign_coords(component=["x", "y"])
    np.testing.assert_array_equal(spectra.psd(stacked, FS, component="y")[1], ref)


# --------------------------------------------------------------------------
# Lambda
# --------------------------------------------------------------------------
def test_lambda_white_noise():
    n, s, m = 2**16, 2.0, 10.0
    x = m + s * np.random.default_rng(4).normal(size=n)
    df = FS / n
    for fmin in (1.0, 10.0):  # the seed's Lambda_1 and Lambda_2
        k_min = math.ceil(fmin / df)
        band_fraction = 1.0 - (2 * k_min - 1) / n  # share of a flat PSD's bins in [fmin, Nyquist]
        expected = s**2 / m**2 * band_fraction
        # Sampling error: the sample variance has relative std sqrt(2/n)
        # = 0.55 %, the sample mean adds 0.16 %; 3 % is > 5 sigma.
        assert spectra.fluctuation(x, FS, fmin=fmin) == pytest.approx(expected, rel=0.03)
    # With fmin = 0 (DC still excluded) Lambda is var/mean^2 by Parseval,
    # to rounding error.
    assert spectra.fluctuation(x, FS, fmin=0.0) == pytest.approx(np.var(x) / np.mean(x) ** 2, rel=1e-10)


def test_lambda_band_is_additive():
    # Bands [0, 100] and (100, Nyquist] partition the bins, so the two Lambdas
    # add up to the full one up to rounding.
    x = 5.0 + np.random.default_rng(5).normal(size=4000)
    whole = spectra.fluctuation(x, FS, fmin=0.0)
    low = spectra.fluctuation(x, FS, fmin=0.0, fmax=100.0)
    high = spectra.fluctuation(x, FS, fmin=100.0 + 1e-6)
    assert low + high == pytest.approx(whole, rel=1e-12)


def test_fmin_for_diameter():
    # The seed's choices: 1 Hz for 5 mm grains, 10 Hz for 0.5 mm (exact arithmetic).
    assert spectra.fmin_for_diameter(5e-3) == pytest.approx(1.0, rel=1e-15)
    assert spectra.fmin_for_diameter(0.5e-3) == pytest.approx(10.0, rel=1e-15)
    np.testing.assert_allclose(spectra.fmin_for_diameter([5e-3, 1e-3]), [1.0, 5.0], rtol=1e-15)


# --------------------------------------------------------------------------
# Mean frequency
# --------------------------------------------------------------------------
@pytest.mark.parametrize("cycles", [1, 37, 250, 511])
def test_mean_frequency_pure_tone(cycles):
    n = 1024
    t = np.arange(n) / FS
    tone = cycles * FS / n  # a whole number of cycles: all power in one bin
    x = 100.0 + 3.0 * np.sin(2 * np.pi * tone * t + 0.3)
    # Off-tone bins hold only FFT rounding (~1e-13 of the tone amplitude), so
    # f_mean equals the tone to ~1e-10 relative.
    assert spectra.mean_frequency(x, FS) == pytest.approx(tone, rel=1e-9)


def test_mean_frequency_off_bin_tone_with_taper():
    # A tone between bins leaks; a Hann-windowed Welch estimate confines the
    # leakage to a few bins either side, so f_mean is within 1 % of the tone
    # (the residual sidelobe weight at 1/f^3 decay is below 0.5 %).
    t = np.arange(2**14) / FS
    x = np.sin(2 * np.pi * 123.4 * t)
    assert spectra.mean_frequency(x, FS, method="welch") == pytest.approx(123.4, rel=0.01)


def test_mean_frequency_two_tones():
    # Eq. (FMEAN) weights amplitudes, not powers: tones of amplitude 1 and 3
    # at f1 and f2 give (f1 + 3 f2) / 4, exact to rounding.
    n = 2000
    t = np.arange(n) / FS
    f1, f2 = 50.0, 200.0
    x = np.cos(2 * np.pi * f1 * t) + 3 * np.cos(2 * np.pi * f2 * t)
    assert spectra.mean_frequency(x, FS) == pytest.approx((f1 + 3 * f2) / 4, rel=1e-9)


# --------------------------------------------------------------------------
# Corner frequency
# --------------------------------------------------------------------------
@pytest.mark.parametrize("corner", [3.0, 10.0, 37.0, 100.0])
def test_corner_of_lorentzian(corner):
    f = np.linspace(0.0, 1000.0, 200001)
    p = 2.5 / (1.0 + (f / corner) ** 2)
    # Noise-free input: the only error is log binning (10 per decade), the
    # 3-bin running mean and log-log interpolation, measured below 0.4 %;
    # 1 % leaves margin.
    assert spectra.corner_frequency_from_psd(f, p) == pytest.approx(corner, rel=0.01)


def test_corner_of_band_pass_spectrum():
    """A spectrum suppressed below f_a (as on a shear cell's plate, whose top
    plate holds the load constant on long time scales) and Lorentzian above:
    P = P0 x^2/(1 + x^2) / (1 + (f/f_c)^2), x = f/f_a.  The plateau is the
    decade around the peak (at sqrt(f_a f_c)); the lowest-decade rule would
    see the rising part and give NaN.  With three decades between f_a and
    f_c the plateau is within 1 % of P0 there and the corner within 2 % of
    f_c; with two decades the decade's mean is 0.95 P0, which moves the
    half-power point to f_c sqrt(1/0.475 - 1) = 1.05 f_c (pinned to 1 %)."""
    f = np.linspace(0.0, 3000.0, 600001)
    fc = 300.0
    for ratio, expected in ((1000.0, fc), (100.0, 1.05 * fc)):
        x = f / (fc / ratio)
        p = 2.5 * x**2 / (1 + x**2) / (1.0 + (f / fc) ** 2)
        assert spectra.corner_frequency_from_psd(f, p) == pytest.approx(expected, rel=0.02 if ratio > 500 else 0.01)


def test_corner_of_ornstein_uhlenbeck():
    tau = 1.0 / (2 * np.pi * 10.0)  # analytic corner 1/(2 pi tau) = 10 Hz
    n = 2**20
    x = 20.0 + ornstein_uhlenbeck(n, tau, FS, np.random.default_rng(6))
    # The AR(1) spectrum's half-power point at fs/fc = 100 is 10.03 Hz, 0.3 %
    # from the continuous corner. With 128 Welch segments the plateau (mean
    # of the ~10 PSD values in the lowest decade) has relative std about
    # 1/sqrt(10 * 128 * 0.7) = 3.5 % (measured 3.5 % over 30 seeds), and so
    # does f_c: 10 % is ~3 sigma, and this seed is fixed.
    fc = spectra.corner_frequency(x, FS, segment_duration=n / FS / 128)
    assert fc == pytest.approx(1.0 / (2 * np.pi * tau), rel=0.10)


def test_corner_undefined_for_white_noise():
    x = np.random.default_rng(7).normal(size=2**14)
    with pytest.warns(RuntimeWarning, match="corner"):
        assert math.isnan(spectra.corner_frequency(x, FS))


def test_log_bin_preserves_linear_psd():
    # The bin value is the mean of its members at their mean frequency, so a
    # PSD linear in f is reproduced exactly (to rounding).
    f = np.arange(0, 5001) * 0.1
    c, p = spectra.log_bin(f, 2.0 + 3.0 * f, bins_per_decade=7)
    np.testing.assert_allclose(p, 2.0 + 3.0 * c, rtol=1e-12)
    assert np.all(np.diff(c) > 0) and c[0] == pytest.approx(0.1)


# --------------------------------------------------------------------------
# Scaling laws (property-based)
# --------------------------------------------------------------------------
scales = st.floats(1e-3, 1e3).flatmap(lambda v: st.sampled_from([v, -v]))


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), c=scales)
def test_scaling_laws(seed, c):
    x = 10.0 + np.random.default_rng(seed).normal(size=777)
    # Multiplying F by c multiplies every FFT coefficient by c: P scales by
    # c^2 and Lambda, f_mean are invariant, up to float64 rounding (~1e-14
    # relative per operation over < 1000 terms); 1e-10 is a generous bound.
    f, p = spectra.psd(x, FS)
    _, pc = spectra.psd(c * x, FS)
    np.testing.assert_allclose(pc, c**2 * p, rtol=1e-10, atol=1e-10 * c**2 * p.max())
    assert spectra.fluctuation(c * x, FS) == pytest.approx(spectra.fluctuation(x, FS), rel=1e-10)
    assert spectra.mean_frequency(c * x, FS) == pytest.approx(spectra.mean_frequency(x, FS), rel=1e-10)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), offset=st.floats(-1e3, 1e3))
def test_psd_invariant_to_offset(seed, offset):
    # The mean is removed before transforming, so adding a constant changes
    # nothing but rounding (relative to the fluctuation, offsets <= 1e3
    # cost < 1e-12).
    x = np.random.default_rng(seed).normal(size=500)
    _, p = spectra.psd(x, FS)
    _, po = spectra.psd(x + offset, FS)
    np.testing.assert_allclose(po[1:], p[1:], rtol=1e-8, atol=1e-12 * p.max())


# --------------------------------------------------------------------------
# Particle time scale and spectrogram
# --------------------------------------------------------------------------
def test_particle_timescale():
    d, kn, rho = 5e-3, 1e6, 2500.0
    expected = math.sqrt(rho * d**3 / kn)  # Eq. (tau_p) rearranged: 1.7678e-5 s
    assert spectra.particle_timescale(d, kn, rho) == pytest.approx(expected, rel=1e-14)
    assert expected == pytest.approx(1.7677669529663688e-05, rel=1e-12)
    mass = rho * math.pi * d**3 / 6
    assert expected == pytest.approx(math.sqrt(6 / math.pi) * math.sqrt(mass / kn), rel=1e-14)
    # tau_p scales as d^(3/2) at fixed kn and as d at kn proportional to d.
    np.testing.assert_allclose(spectra.particle_timescale(np.array([d, d / 10]), np.array([kn, kn / 10]), rho),
                               [expected, expected / 10], rtol=1e-14)
    ds = make_run(np.ones(8), kn=kn, density=rho)
    assert spectra.particle_timescale(ds) == pytest.approx(expected, rel=1e-14)


def test_spectrogram():
    n = 2**14
    x = 5.0 + np.random.default_rng(8).normal(size=n)
    ds = make_run(x)
    spec = spectra.spectrogram(ds, segment_duration=0.256)
    assert spec.dims == ("frequency", "time")
    assert spec.attrs["units"] == "N^2/Hz" and spec.attrs["long_name"]
    assert spec["frequency"].attrs["units"] == "Hz" and spec["time"].attrs["units"] == "s"
    assert spec.sizes["frequency"] == 129
    # Segments of the Welch estimate, averaged: the same numbers exactly.
    _, pw = spectra.psd(x, FS, method="welch", segment_duration=0.256)
    np.testing.assert_allclose(spec.mean("time").values, pw, rtol=1e-12)
    assert np.all(np.diff(spec["time"].values) > 0)


# --------------------------------------------------------------------------
# Bad input
# --------------------------------------------------------------------------
GOOD = 10.0 + np.random.default_rng(9).normal(size=256)


@pytest.mark.parametrize("rate", [-1.0, 0.0, float("nan"), float("inf")])
def test_bad_sampling_rate_value(rate):
    with pytest.raises(ValueError, match="sampling_rate"):
        spectra.psd(GOOD, rate)


@pytest.mark.parametrize("rate", ["1000", True, None])
def test_bad_sampling_rate_type(rate):
    with pytest.raises((TypeError, ValueError), match="sampling_rate"):
        spectra.psd(GOOD, rate)


@pytest.mark.parametrize(
    "call, error, match",
    [
        (lambda: spectra.psd(np.ones((4, 64)), FS), ValueError, "one-dimensional"),
        (lambda: spectra.psd(np.r_[GOOD, np.nan], FS), ValueError, "NaN"),
        (lambda: spectra.psd(np.r_[GOOD, np.inf], FS), ValueError, "NaN or infinite"),
        (lambda: spectra.psd(GOOD + 1j, FS), TypeError, "force"),
        (lambda: spectra.psd(np.array(["a", "b", "c", "d"]), FS), TypeError, "force"),
        (lambda: spectra.psd(GOOD[:3], FS), ValueError, "at least 4"),
        (lambda: spectra.psd(GOOD, FS, method="fft"), ValueError, "method"),
        (lambda: spectra.psd(GOOD, FS, method="welch", segment_duration=10.0), ValueError, "segment_duration"),
        (lambda: spectra.psd(GOOD, FS, method="welch", overlap=1.0), ValueError, "overlap"),
        (lambda: spectra.psd(GOOD, FS, detrend="quadratic"), ValueError, "detrend"),
        (lambda: spectra.fluctuation(GOOD, FS, fmin=100.0, fmax=50.0), ValueError, "fmin"),
        (lambda: spectra.fluctuation(GOOD, FS, fmin=500.0), ValueError, "fmin"),
        (lambda: spectra.fluctuation(GOOD, FS, fmin=-1.0), ValueError, "fmin"),
        (lambda: spectra.fluctuation(GOOD, FS, fmax=600.0), ValueError, "fmax"),
        (lambda: spectra.fluctuation(GOOD - GOOD.mean(), FS), ValueError, "zero mean"),
        (lambda: spectra.fluctuation(GOOD, FS, windw="hann"), TypeError, "windw"),
        (lambda: spectra.mean_frequency(np.full(64, 3.0), FS), ValueError, "fluctuate"),
        (lambda: spectra.psd(make_run(GOOD), component="force_w"), ValueError, "component"),
        (lambda: spectra.psd(make_run(GOOD).assign_attrs(sampling_rate=-5.0)), ValueError, "sampling_rate"),
        (lambda: spectra.psd(xr.DataArray(GOOD, dims="time")), ValueError, "sampling_rate"),
        (lambda: spectra.fmin_for_diameter(-5e-3), ValueError, "diameter"),
        (lambda: spectra.particle_timescale(0.0, 1e6, 2500.0), ValueError, "diameter"),
        (lambda: spectra.particle_timescale(5e-3, -1.0, 2500.0), ValueError, "kn"),
        (lambda: spectra.particle_timescale(5e-3, 1e6, float("nan")), ValueError, "density"),
        (lambda: spectra.corner_frequency(GOOD, FS, fraction=1.5), ValueError, "fraction"),
        (lambda: spectra.corner_frequency(GOOD, FS, smooth=2), ValueError, "smooth"),
        (lambda: spectra.corner_frequency(GOOD, FS, plateau_band=(5.0, 1.0)), ValueError, "plateau_band"),
        (lambda: spectra.log_bin([0.0, 1.0], [1.0, 1.0], bins_per_decade=0), ValueError, "bins_per_decade"),
    ],
)
def test_bad_input(call, error, match):
    with pytest.raises(error, match=match):
        call()


def test_dataset_without_sampling_rate_needs_one():
    ds = make_run(GOOD).drop_vars("time")
    del ds.attrs["sampling_rate"]
    with pytest.raises(ValueError, match="sampling_rate"):
        spectra.psd(ds)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        spectra.psd(ds, FS)  # given explicitly it works, silently


# --------------------------------------------------------------------------
# Error against record length
# --------------------------------------------------------------------------
def test_record_error_white_noise_lambda():
    """For white noise of variance s^2 on a mean m, Lambda over a T-long
    segment (fmin = 0) is the segment variance over m^2, whose standard
    deviation is (s/m)^2 sqrt(2 / (n_T - 1)) for a Gaussian record
    (variance of a sample variance).  The spread over M segments estimates it
    with relative precision 1/sqrt(2 (M - 1)): with M >= 16, 5 such standard
    errors is under 90 %, so a 50 % tolerance is four-plus sigma at M = 64."""
    rng = np.random.default_rng(11)
    n, m, s = 2**16, 10.0, 0.5
    x = m + s * rng.standard_normal(n)
    err = spectra.record_error(x, FS, durations=[1.024, 0.256], fmin=0.0)
    for T in err["duration"].values:
        nT = int(round(T * FS))
        expected = (s / m) ** 2 * math.sqrt(2.0 / (nT - 1))
        row = err.sel(duration=T)
        assert int(row.n_segments) == n // nT
        assert float(row.fluctuation_spread) == pytest.approx(expected, rel=0.5 if n // nT < 64 else 0.25)
        # white noise has no power missing below 1/T: the bias is pure noise
        assert abs(float(row.fluctuation_bias)) < 4 * expected / math.sqrt(n // nT)


def test_record_error_falls_as_inverse_sqrt_duration():
    """For an OU force the random error of Lambda falls as T^-1/2 (an average
    over ~T f_c independent periodogram bins): the spreads at T and 4 T differ
    by a factor 2.  Each spread has relative precision 1/sqrt(2 (M - 1)) with
    M = 64 and 16 segments (9 % and 18 %), so the ratio is known to about
    20 %; the 50 % tolerance is 2.5 of those (fixed seed: deterministic), and
    required_duration inverts its fit exactly."""
    rng = np.random.default_rng(5)
    fs = 1e4
    x = 100.0 + ornstein_uhlenbeck(2**18, 2e-3, fs, rng, sigma=5.0)
    err = spectra.record_error(x, fs, durations=[0.4096, 1.6384], fmin=0.0)
    ratio = float(err.fluctuation_spread[0] / err.fluctuation_spread[1])
    assert ratio == pytest.approx(2.0, rel=0.5)
    t10 = spectra.required_duration(err, "fluctuation", 0.1)
    c = float(np.exp(np.mean(np.log(err.fluctuation_spread.values * np.sqrt(err.duration.values)))))
    assert c / math.sqrt(t10) == pytest.approx(0.1 * err.attrs["fluctuation"], rel=1e-12)
    assert err["fluctuation_relative_error"].attrs["units"] == "1"


def test_record_error_lambda_bias_below_one_over_t():
    """A slow 2 Hz oscillation carries power below 1 / T for T = 0.25 s, which
    a segment cannot resolve: its Lambda from fmin = 1 Hz misses it, so the
    bias is negative and equals (almost all of) the tone's share
    (a^2 / 2) / m^2."""
    fs = 1000.0
    t = np.arange(2**14) / fs
    m, a = 10.0, 1.0
    x = m + a * np.sin(2 * np.pi * 2.0 * t)
    err = spectra.record_error(x, fs, durations=[0.25], fmin=1.0)
    assert float(err.fluctuation_bias[0]) < -0.7 * (a**2 / 2) / m**2


@pytest.mark.parametrize("kwargs, match", [
    ({"durations": [-1.0]}, "durations"),
    ({"durations": [100.0]}, "durations must be <="),
    ({"min_segments": 1}, "min_segments"),
])
def test_record_error_bad_input(kwargs, match):
    with pytest.raises(ValueError, match=match):
        spectra.record_error(np.ones(4096) + np.arange(4096) % 3, FS, **kwargs)


def test_required_duration_bad_input():
    err = spectra.record_error(1.0 + np.random.default_rng(0).random(4096), FS)
    with pytest.raises(ValueError, match="metric"):
        spectra.required_duration(err, "lambda")
    with pytest.raises(ValueError, match="relative_error"):
        spectra.required_duration(err, "fluctuation", 2.0)


# --------------------------------------------------------------------------
# Integration: real DEM records (seed Fig. F_TIME d, Fig. Lambda_I)
# --------------------------------------------------------------------------
@pytest.fixture(scope="module")
def dem_records():
    """Two small dry shear cells (8 d x 8 d x 10 d, 5 mm, P = 2000 Pa) at
    global inertial numbers I = V d / (H sqrt(P / rho_s)) of 1e-2 and 1e-1,
    50 ms at 100 kHz each.  dt = t_col / 10 (MFiX's smallest) and two
    stationarity blocks keep the pair near a minute; the trends below are
    large against what those choices change (benchmarks/record_length.py
    measured the same cells over 2 s)."""
    from basalseis import scenes, simulate

    runs = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # small-domain and steady-state warnings
        for inertial in (1e-2, 1e-1):
            velocity = inertial * math.sqrt(2000.0 / 1050.0) * 10
            cell = scenes.shear_cell(size=(8, 8), height=10, wall_velocity=velocity, seed=1, dt_factor=10)
            runs[inertial] = simulate(cell, duration=0.05, sampling_rate=100e3, max_blocks=2)
    return runs


def test_dem_metrics_rise_with_inertial_number(dem_records):
    """f_mean rises with I (seed Fig. F_TIME d) and so does Lambda below
    I ~ 0.1 (Fig. Lambda_I).  Over 2 s the same cells (on relief 0.5,
    docs/validation/record_length.md) gave f_mean = 6.98 and
    9.98 kHz and Lambda_1 = 0.052 and 0.18; 50 ms records scatter by about
    5 % in f_mean and 30 % in Lambda (spectra.record_error on those records),
    so a rise by 20 % in f_mean and by a factor 2 in Lambda is a safe floor
    for the measured 1.45 and 6.  f_c must be resolved (finite) and lie
    between the record's lowest resolved band and Nyquist."""
    low, high = dem_records[1e-2], dem_records[1e-1]
    fm = [spectra.mean_frequency(r) for r in (low, high)]
    lam = [spectra.fluctuation(r, fmin=spectra.fmin_for_diameter(r.attrs["diameter"])) for r in (low, high)]
    assert fm[1] > 1.2 * fm[0]
    assert lam[1] > 2.0 * lam[0]
    for r in (low, high):
        fc = spectra.corner_frequency(r)
        assert 32 / 0.05 < fc < 50e3
        # the plate force is the seed's scale: mean F_y = P A + grain weight within 5 %
        weight = r.attrs["n_grains"] * r.attrs["material_density"] * math.pi / 6 * r.attrs["diameter"] ** 3 * 9.81
        assert float(r.force_y.mean()) == pytest.approx(2000.0 * r.attrs["plate_area"] + weight, rel=0.05)


# --------------------------------------------------------------------------
# spectral_slope and resonance
# --------------------------------------------------------------------------
def test_spectral_slope_of_exact_power_law():
    """P = c f^beta has slope beta in any band (log bins of a power law are a power law)."""
    f = np.arange(0, 5001, 2.0)
    for beta in (-2.0, -0.5, 1.0):
        p = np.zeros_like(f)
        p[1:] = 3.0 * f[1:] ** beta
        slope, stderr = spectra.spectral_slope_from_psd(f, p, 2.0, 100.0)
        # the bin mean of f^beta over a log bin is c' * centre^beta only to O(bin width^2)
        # for beta != 0, 1: 10 bins per decade give < 0.01 in slope
        assert slope == pytest.approx(beta, abs=0.01)
        assert stderr < 0.01


def test_spectral_slope_of_shaped_noise():
    """Gaussian noise shaped to f^-2 below 1 kHz: the fitted slope below 100 Hz is -2 within 4 standard errors."""
    rng = np.random.default_rng(5)
    fs, n = 10e3, 2 ** 16
    spectrum = np.fft.rfft(rng.standard_normal(n))
    f = np.fft.rfftfreq(n, 1 / fs)
    shape = np.ones_like(f)
    shape[1:] = (f[1:] / 1e3) ** -1.0           # amplitude f^-1 -> power f^-2
    x = np.fft.irfft(spectrum * shape, n) + 50.0
    slope, stderr = spectra.spectral_slope(x, fs, fmax=100.0)
    assert abs(slope + 2.0) < max(4 * stderr, 0.05)
    white, _ = spectra.spectral_slope(rng.standard_normal(n) + 5, fs, fmax=100.0)
    assert abs(white) < 0.15   # a flat spectrum is not called red


def test_spectral_slope_refuses_a_band_without_bins():
    f = np.arange(0, 101, 1.0)
    with pytest.raises(ValueError, match="at least two"):
        spectra.spectral_slope_from_psd(f, np.ones_like(f), 50.0, 51.0)
    with pytest.raises(ValueError, match="fmax"):
        spectra.spectral_slope_from_psd(f, np.ones_like(f), 1.0, -1.0)


def _ar2(rng, n, fs, f0, q):
    """An AR(2) resonance at f0 with half-power bandwidth f0 / q (poles at r e^{+-i theta})."""
    from scipy import signal
    r = 1.0 - math.pi * (f0 / q) / fs
    theta = 2 * math.pi * f0 / fs
    a = [1.0, -2 * r * math.cos(theta), r * r]
    return signal.lfilter([1.0], a, rng.standard_normal(n)), a


def test_resonance_of_a_driven_oscillator():
    """f_0 and Q of a white-noise-driven AR(2) resonator against its exact PSD's peak and half-power points."""
    from scipy import signal
    rng = np.random.default_rng(3)
    fs, f0, q = 100e3, 1000.0, 10.0
    x, a = _ar2(rng, 2 ** 21, fs, f0, q)
    # the exact PSD's peak and half-power bandwidth, on a 0.05 Hz grid
    w, h = signal.freqz([1.0], a, worN=np.arange(500.0, 1500.0, 0.05), fs=fs)
    power = np.abs(h) ** 2
    k = np.argmax(power)
    above = w[power >= power[k] / 2]
    exact_f0, exact_q = w[k], w[k] / (above[-1] - above[0])
    peak, quality, prominence = spectra.resonance(x + 100.0, fs, 100.0, 10e3, segment_duration=0.05)
    # Welch resolution 20 Hz against a 100 Hz bandwidth: the Hann window widens the
    # peak by about (1.5 * 20 / 100)^2 / 2 ~ 5 % in bandwidth; 63 segments scatter the
    # half-power points by a few Hz
    assert peak == pytest.approx(exact_f0, rel=0.01)
    assert quality == pytest.approx(exact_q, rel=0.1)
    assert prominence > 20
    flat, _, flat_prominence = spectra.resonance(rng.standard_normal(2 ** 18) + 5, fs, 100.0, 10e3)
    assert flat_prominence < 3   # white noise has no resonance to speak of


def test_resonance_band_checks():
    f = np.arange(0, 100, 1.0)
    with pytest.raises(ValueError, match="fmin must be < fmax"):
        spectra.resonance_from_psd(f, np.ones_like(f), 50.0, 10.0)
    with pytest.raises(ValueError, match="three or more"):
        spectra.resonance_from_psd(f, np.ones_like(f), 10.0, 10.5)
