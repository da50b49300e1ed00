"""Tests of basalseis.seismic.synthesis: seismograms, StationXML, PSD forward model, detectability.

Green's functions here are small stand-ins written in the test (a pure delay
and gain; Tsai et al.'s 2012 Rayleigh formula), plus the package's
RayleighGreen when basalseis.seismic.green exists. Random records come from
fixed seeds; statistical tolerances are worked out next to each test.
"""
import importlib.util
import math
import warnings

import numpy as np
import pytest
import scipy.fft
import xarray as xr
from obspy import UTCDateTime, read, read_inventory
from obspy.signal.spectral_estimation import get_nhnm, get_nlnm

from basalseis.analysis import spectra, upscale
from basalseis.seismic import response, synthesis
from basalseis.seismic.synthesis import detectability, ground_psd, inventory, synthesize

HAS_GREEN = importlib.util.find_spec("basalseis.seismic.green") is not None


class DelayGreen:
    """u_Z(f) = sum_c gain_c F_c(f) exp(-2 pi i f delay): a pure delay and gain per force component."""

    def __init__(self, delay=0.05, gains=(0.2e-9, 1e-9, -0.3e-9), distance=50.0, azimuth=0.0):
        self.delay, self.gains, self.distance, self.azimuth = delay, np.asarray(gains), distance, azimuth

    def transfer(self, frequency, motion="Z"):
        f = np.asarray(frequency, dtype=float)
        phase = np.exp(-2j * np.pi * f * self.delay)
        scale = {"Z": 1.0, "R": 0.5, "T": 0.25}[motion]
        return scale * self.gains[:, None] * phase[None, :]

    def first_arrival(self):
        return self.delay

    def last_arrival(self, max_frequency, min_frequency=None, derivative=0):
        return self.delay


class TsaiGreen:
    """Tsai et al. (2012) vertical Rayleigh response to a vertical point force, written inline.

    |G| = N k / (8 rho v_c v_u) sqrt(2 / (pi k r)) exp(-pi f r / (v_u Q)), v_c = v_c0 (f / 1 Hz)^-xi,
    v_u = v_c / (1 + xi), k = 2 pi f / v_c, with eseis' constants; phase: the propagation delay r / v_c.
    """

    def __init__(self, distance=100.0, azimuth=0.0, rho=2650.0, vc0=1295.0, xi=0.374, q0=20.0, n=1.0):
        self.distance, self.azimuth, self.rho, self.vc0, self.xi, self.q0, self.n = (
            distance, azimuth, rho, vc0, xi, q0, n)

    def magnitude(self, f):
        vc = self.vc0 * f ** -self.xi
        vu = vc / (1 + self.xi)
        k = 2 * np.pi * f / vc
        return (self.n * k / (8 * self.rho * vc * vu) * np.sqrt(2 / (np.pi * k * self.distance))
                * np.exp(-np.pi * f * self.distance / (vu * self.q0)))

    def transfer(self, frequency, motion="Z"):
        f = np.asarray(frequency, dtype=float)
        out = np.zeros((3, f.size), dtype=complex)
        if motion == "Z":
            out[1] = self.magnitude(f) * np.exp(-2j * np.pi * f * self.distance / (self.vc0 * f ** -self.xi))
        return out

    def first_arrival(self):
        return self.distance / self.vc0


def greens():
    out = [pytest.param(TsaiGreen(100.0), id="tsai-inline")]
    if HAS_GREEN:
        from basalseis.seismic.green import RayleighGreen

        out.append(pytest.param(RayleighGreen(distance=100.0), id="RayleighGreen"))
    return out


def make_run(n=20000, fs=100e3, seed=0, plate_area=0.04, **attrs):
    rng = np.random.default_rng(seed)
    data = {f"force_{c}": ("time", m + s * rng.normal(size=n), {"units": "N"})
            for c, m, s in (("x", 2.0, 0.3), ("y", 10.0, 1.0), ("z", 0.0, 0.2))}
    return xr.Dataset(data, coords={"time": ("time", (1 + np.arange(n)) / fs, {"units": "s"})},
                      attrs={"sampling_rate": fs, "plate_area": plate_area, **attrs})


# --------------------------------------------------------------------------
# The PSD forward model
# --------------------------------------------------------------------------
@pytest.mark.parametrize("green", greens())
def test_white_force_psd_agrees_with_forward_model(green):
    # 1000 s of white force at 4 kHz -> 250 Hz. Circular synthesis of Gaussian white noise makes
    # every output bin's periodogram over its expectation an independent Exp(1) variable, so the
    # mean over an octave of N bins has relative sd 1/sqrt(N); the narrowest octave (1-2 Hz) holds
    # 1000 bins: sd 3.2 %, and 0.5 dB (12.2 %) is 3.9 sd.
    fs, duration, sigma = 4000.0, 1000.0, 50.0
    force = np.random.default_rng(11).normal(0.0, sigma, int(fs * duration))
    trace = synthesize(force, fs, green, sampling_rate=250.0)[0]
    f, measured = spectra.psd(trace.data, trace.stats.sampling_rate)
    white = np.full(f.size, 2.0 * sigma**2 / fs)  # one-sided PSD of white noise, N^2/Hz
    expected = ground_psd(f, white, green)
    if isinstance(green, TsaiGreen):  # the forward model is Tsai's (2 pi f)^2 |G|^2 S_F
        assert np.allclose(expected[1:], (2 * np.pi * f[1:]) ** 2 * green.magnitude(f[1:]) ** 2 * white[1:])
    usable = 0.8 * 125.0
    edges = [1.0, 2.0, 4.0, 8.0, 16.0, 32.0, 64.0, usable]
    for lo, hi in zip(edges[:-1], edges[1:]):
        band = (f >= lo) & (f < hi)
        assert abs(10 * np.log10(measured[band].sum() / expected[band].sum())) < 0.5, (lo, hi)


def test_psd_convention_is_spectra_psd():
    # Bin by bin, the periodogram of the trace (spectra.psd, one-sided, Parseval-normalised) equals
    # ground_psd of the force's periodogram (same function): the two conventions are the same
    # factor for factor, exact below the anti-alias taper.
    fs, n = 20000.0, 200000
    force = np.random.default_rng(3).normal(0.0, 5.0, n)
    green = TsaiGreen(80.0)
    for output in ("DISP", "VEL", "ACC"):
        trace = synthesize(force, fs, green, output=output, sampling_rate=200.0)[0]
        f, p_trace = spectra.psd(trace.data, 200.0)
        f_force, p_force = spectra.psd(force, fs)
        predicted = ground_psd(f, p_force[: f.size], green, output=output)
        assert np.allclose(f, f_force[: f.size])
        passband = (f > 0) & (f <= 80.0)
        # rounding of the FFTs is relative to the largest bins, hence the absolute floor
        assert np.allclose(p_trace[passband], predicted[passband], rtol=1e-9, atol=1e-12 * predicted.max())
        # Parseval on the trace: the PSD integrates to its variance
        assert p_trace.sum() * (f[1] - f[0]) == pytest.approx(np.var(trace.data), rel=1e-12)


def test_ground_psd_sums_uncorrelated_components_and_applies_the_instrument():
    f = np.linspace(0.0, 100.0, 101)
    green = DelayGreen()
    s = np.vstack([np.full(f.size, 1.0), np.full(f.size, 2.0), np.full(f.size, 3.0)])
    disp = ground_psd(f, s, green, output="DISP")
    assert np.allclose(disp[1:], np.sum(green.gains**2 * np.array([1.0, 2.0, 3.0])))
    vel = ground_psd(f, s, green, output="VEL")
    acc = ground_psd(f, s, green, output="ACC")
    assert np.allclose(vel, (2 * np.pi * f) ** 2 * disp)
    assert np.allclose(acc, (2 * np.pi * f) ** 4 * disp)
    counts = ground_psd(f, s, green, response="l4c-1hz", output="COUNTS")
    assert np.allclose(counts, np.abs(response.evaluate("l4c-1hz", f)) ** 2 * vel, rtol=1e-12)
    assert disp[0] == 0.0
    with pytest.raises(ValueError, match=r"\(n_f,\) for force_y or \(3, n_f\)"):
        ground_psd(f, s[:2], green)


# --------------------------------------------------------------------------
# Time series
# --------------------------------------------------------------------------
def test_delay_green_gives_the_delayed_scaled_force():
    # A band-limited force (two sines, whole periods in the record) through a pure delay and gain:
    # u(t) = sum_c g_c F_c(t - delay), exact to rounding in circular synthesis.
    fs, sr, n = 50000.0, 250.0, 50000
    t = np.arange(n) / fs
    freqs = np.array([3.0, 17.0])
    force = np.stack([np.sin(2 * np.pi * freqs[0] * t), 2 * np.cos(2 * np.pi * freqs[1] * t),
                      0.5 * np.sin(2 * np.pi * freqs[1] * t)], axis=1)
    green = DelayGreen(delay=0.0372)
    st = synthesize(force, fs, green, output="DISP", sampling_rate=sr, components="ZRT")
    tau = np.arange(st[0].stats.npts) / sr - green.delay
    g = green.gains
    z = g[0] * np.sin(2 * np.pi * 3 * tau) + 2 * g[1] * np.cos(2 * np.pi * 17 * tau) \
        + 0.5 * g[2] * np.sin(2 * np.pi * 17 * tau)
    assert np.allclose(st.select(channel="??Z")[0].data, z, atol=1e-12 * np.abs(z).max())
    assert np.allclose(st.select(channel="??R")[0].data, 0.5 * z, atol=1e-12 * np.abs(z).max())
    vel = synthesize(force, fs, green, output="VEL", sampling_rate=sr)[0].data
    dz = 2 * np.pi * (3 * g[0] * np.cos(2 * np.pi * 3 * tau) - 34 * g[1] * np.sin(2 * np.pi * 17 * tau)
                      + 17 * 0.5 * g[2] * np.cos(2 * np.pi * 17 * tau))
    assert np.allclose(vel, dz, atol=1e-12 * np.abs(dz).max())


def test_outputs_are_derivatives_of_each_other():
    run = make_run(n=40000, fs=20000.0)
    green = TsaiGreen(50.0)
    disp, vel, acc = (synthesize(run, None, green, output=o, sampling_rate=500.0)[0].data for o in ("DISP", "VEL", "ACC"))
    n = disp.size
    iw = 2j * np.pi * np.arange(n // 2 + 1) * 500.0 / n
    assert np.allclose(scipy.fft.rfft(vel), iw * scipy.fft.rfft(disp), atol=1e-9 * np.abs(scipy.fft.rfft(vel)).max())
    assert np.allclose(scipy.fft.rfft(acc), iw * scipy.fft.rfft(vel), atol=1e-9 * np.abs(scipy.fft.rfft(acc)).max())


def test_transient_mode_starts_the_flow_at_zero():
    # A smooth pulse at 0.2 s through a 0.5 s delay, no periodic wrap: the displacement peaks at 0.7 s
    # and the trace is the record plus the coda long.
    fs, n = 10000.0, 10000
    t = np.arange(n) / fs
    pulse = np.exp(-0.5 * ((t - 0.2) / 0.02) ** 2)
    green = DelayGreen(delay=0.5, gains=(0.0, 1e-9, 0.0))
    st = synthesize(pulse, fs, green, output="DISP", sampling_rate=250.0, periodic=False, coda=1.0)
    trace = st[0]
    assert trace.stats.npts == 500
    peak = np.argmax(trace.data) / 250.0
    assert peak == pytest.approx(0.7, abs=1 / 250.0)
    assert trace.stats.basalseis["periodic"] is False
    with pytest.raises(ValueError, match="coda applies to periodic=False"):
        synthesize(pulse, fs, green, coda=1.0)


def test_inputs_dataset_dataarray_array_agree():
    run = make_run(n=20000, fs=100e3)
    green = DelayGreen()
    from_ds = synthesize(run, None, green)[0].data
    array = np.stack([run[f"force_{c}"].values for c in "xyz"], axis=1)
    from_array = synthesize(array, 100e3, green)[0].data
    assert np.array_equal(from_ds, from_array)
    # a run without attrs: the rate comes from the time coordinate
    bare = run.copy()
    bare.attrs = {}
    assert np.allclose(synthesize(bare, None, green)[0].data, from_ds, rtol=1e-9)
    # a DataArray with a component dimension
    stacked = xr.DataArray(array, dims=("time", "component"), coords={"component": ["x", "y", "z"]},
                           attrs={"sampling_rate": 100e3})
    assert np.array_equal(synthesize(stacked, None, green)[0].data, from_ds)
    # a field force (1-D DataArray named field_force_y) is the normal component
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", upscale.UncorrelatedForcingWarning)
        field = upscale.field_force(run, 4.0, seed=1)
    one = synthesize(field, None, green)[0].data
    assert np.array_equal(one, synthesize(field.values, 100e3, green)[0].data)
    only_x = synthesize(run["force_x"], None, green)[0].data  # named force_x: the x component
    assert np.allclose(only_x, synthesize(np.c_[run["force_x"].values, 0 * array[:, :2]], 100e3, green)[0].data)


def test_stats_carry_codes_and_provenance():
    run = make_run()
    st = synthesize(run, None, TsaiGreen(100.0), response="geophone-5hz", network="SY", station="FLOW1",
                    location="00", starttime="2026-01-01T00:00:00")
    tr = st[0]
    # VEL holds ground velocity in m/s, not a geophone's output: the code is that of ideal ground motion
    # (FDSN source code H of the observable equivalent), not DPZ (it was, with an identity response)
    assert tr.id == "SY.FLOW1.00.CHZ"
    assert tr.stats.starttime == UTCDateTime(2026, 1, 1)
    assert tr.stats.sampling_rate == 250.0
    text = " ".join(tr.stats.processing)
    assert "TsaiGreen(distance=100, azimuth=0)" in text and "anti-alias" in text and "100000 Hz -> 250 Hz" in text
    assert tr.stats.basalseis["units"] == "M/S"
    assert "response" not in tr.stats  # VEL is ground motion, free of the instrument


@pytest.mark.parametrize("sensor, rate, code", [
    ("geophone-5hz", 250.0, "DPZ"), ("geophone-4.5hz", 500.0, "DPZ"), ("l22-2hz", 200.0, "EHZ"),
    ("l4c-1hz", 100.0, "EHZ"), ("trillium-compact-120s", 100.0, "HHZ"), ("trillium-compact-120s", 40.0, "BHZ"),
    # ideal ground motion: FDSN source code H (the seismometer it stands for), broadband bands; not source
    # code X ("derived or generated"), which FDSN Source Identifiers v1.0 deprecates
    (None, 250.0, "CHZ"), (None, 100.0, "HHZ"), ("geophone-5hz", 1000.0, "GPZ"), ("geophone-5hz", 50.0, "SPZ"),
])
def test_channel_codes_follow_the_seed_table(sensor, rate, code):
    assert synthesis.channel_code(rate, sensor) == code


@pytest.mark.parametrize("output, code", [("COUNTS", "DPZ"), (None, "DPZ"), ("VEL", "CHZ"), ("DISP", "CHZ"),
                                          ("ACC", "CNZ")])
def test_channel_code_labels_what_the_trace_holds(output, code):
    assert synthesis.channel_code(250.0, "geophone-5hz", "Z", output) == code
    assert synthesis.channel_code(250.0, None, "T", "ACC") == "CNT"
    if output is not None:  # synthesize names its traces the same way
        st = synthesize(make_run(), None, TsaiGreen(100.0), response="geophone-5hz", output=output)
        assert st[0].stats.channel == code


def test_channel_code_of_responses():
    resp = response.instrument_response("geophone-5hz", digitizer_gain=1e6, sampling_rate=250.0)
    assert synthesis.channel_code(250.0, resp, "R") == "DPR"  # recognised as the preset
    user = response.paz_response([-0.1 + 0.1j, -0.1 - 0.1j], [0j, 0j], 1000.0, 1.0)
    assert synthesis.channel_code(100.0, user) == "HHZ"  # corner at ~0.02 Hz: broadband
    assert [synthesis.band_code(r) for r in (5000.0, 2.0, 1.0, 0.1)] == ["J", "M", "L", "V"]


# --------------------------------------------------------------------------
# miniSEED and StationXML
# --------------------------------------------------------------------------
def test_miniseed_round_trip_is_identical(tmp_path):
    run = make_run()
    st = synthesize(run, None, DelayGreen(), components="ZRT", network="XX", station="BSL01", location="01")
    path = tmp_path / "x.mseed"
    st.write(str(path), format="MSEED")
    back = read(str(path))
    assert len(back) == 3
    for a, b in zip(st, back):
        assert a.id == b.id
        assert a.stats.starttime == b.stats.starttime and a.stats.sampling_rate == b.stats.sampling_rate
        assert b.data.dtype == np.float64 and np.array_equal(a.data, b.data)


def test_stationxml_round_trip_and_remove_response(tmp_path):
    run = make_run(n=100000, fs=100e3)
    green = TsaiGreen(100.0)
    resp = response.instrument_response("geophone-5hz", digitizer_gain=2**23 / 2.5, sampling_rate=250.0)
    counts = synthesize(run, None, green, response=resp, output="COUNTS", components="ZRT")
    velocity = synthesize(run, None, green, response=resp, output="VEL")
    inv = inventory(counts, latitude=46.2, longitude=7.3, elevation=1500.0, flow_azimuth=30.0)
    path = tmp_path / "x.xml"
    inv.write(str(path), format="STATIONXML")
    back = read_inventory(str(path))
    assert back == inv
    channels = back[0][0].channels
    assert [c.code for c in channels] == ["DPZ", "DPR", "DPT"]
    assert [(c.azimuth, c.dip) for c in channels] == [(0.0, -90.0), (30.0, 0.0), (120.0, 0.0)]
    assert all("SYNTHETIC DATA" in c.comments[0].value and "TsaiGreen" in c.comments[0].value for c in channels)
    assert "Synthetic" in back[0].comments[0].value
    tr = counts.select(channel="DPZ")[0].copy()
    tr.remove_response(inventory=back, output="VEL", pre_filt=(3.0, 6.0, 90.0, 110.0))
    a = tr.filter("bandpass", freqmin=8.0, freqmax=60.0, zerophase=True).data
    b = velocity[0].copy().filter("bandpass", freqmin=8.0, freqmax=60.0, zerophase=True).data
    middle = slice(a.size // 10, -a.size // 10)
    assert np.sqrt(np.mean((a - b)[middle] ** 2) / np.mean(b[middle] ** 2)) < 0.01
    # physical-unit traces get a unit-gain identity response in their own unit
    ground = inventory(velocity)[0][0][0].response
    assert ground.instrument_sensitivity.input_units == "M/S" and ground.instrument_sensitivity.value == 1.0


# --------------------------------------------------------------------------
# Bad input
# --------------------------------------------------------------------------
@pytest.mark.parametrize("codes, match", [
    ({"station": "BSL001"}, "station code 'BSL001' has 6 characters; miniSEED allows at most 5"),
    ({"network": "XXX"}, "network code 'XXX' has 3 characters; miniSEED allows at most 2"),
    ({"location": "001"}, "location code"),
    ({"station": "bsl01"}, "upper-case"),
])
def test_overlong_or_bad_codes_are_errors(codes, match):
    with pytest.raises(ValueError, match=match):
        synthesize(make_run(), None, DelayGreen(), **codes)


def test_bad_inputs_give_clear_errors():
    run = make_run(n=10000)
    force = run["force_y"].values
    green = DelayGreen()
    with pytest.raises(ValueError, match=r"sampling_rate \(200000 Hz\) must not exceed"):
        synthesize(force, 100e3, green, sampling_rate=200e3)
    with pytest.raises(ValueError, match=r"shape \(n,\) for force_y or \(n, 3\).*transpose"):
        synthesize(np.zeros((3, 5000)), 100e3, green)
    with pytest.raises(ValueError, match="unknown preset 'geophone-10hz'; known sensors are.*geophone-5hz"):
        synthesize(force, 100e3, green, response="geophone-10hz")
    with pytest.raises(ValueError, match="needs a response"):
        synthesize(force, 100e3, green, output="COUNTS")
    with pytest.raises(ValueError, match="green.distance"):
        synthesize(force, 100e3, DelayGreen(distance=-10.0))
    with pytest.raises(ValueError, match="NaN"):
        synthesize(np.r_[force[:-1], np.nan], 100e3, green)
    with pytest.raises(ValueError, match="components"):
        synthesize(force, 100e3, green, components="ZZ")
    with pytest.raises(ValueError, match="force_sampling_rate is required"):
        synthesize(force, None, green)
    with pytest.raises(ValueError, match="shorter than one resampling block of 3126535 samples"):
        synthesize(force, 100e3, green, sampling_rate=100e3 / math.pi)  # 100 kHz / 31831 Hz = 3126535 / 995207
    with pytest.raises(TypeError, match="transfer"):
        synthesize(force, 100e3, object())
    with pytest.raises(ValueError, match="output must be one of"):
        synthesize(force, 100e3, green, output="V")


# --------------------------------------------------------------------------
# Detectability
# --------------------------------------------------------------------------
def test_noise_models_are_petersons():
    periods, nlnm_table = get_nlnm()
    _, nhnm_table = get_nhnm()
    pick = np.array([10, 300, 700])
    nlnm, nhnm = synthesis.noise_models(1.0 / periods[pick])
    assert np.allclose(nlnm, nlnm_table[pick]) and np.allclose(nhnm, nhnm_table[pick])
    shortest = np.argmin(periods)
    above, _ = synthesis.noise_models([20.0, 50.0])
    assert np.allclose(above, nlnm_table[shortest])  # held flat above 10 Hz
    assert np.all(np.isnan(synthesis.noise_models([20.0], extrapolate=False)[0]))


def lorentzian(f, variance, corner):
    """One-sided Lorentzian PSD (N^2/Hz) of an OU force: integrates to ``variance``."""
    return variance * (2.0 / (np.pi * corner)) / (1.0 + (f / corner) ** 2)


def test_detectability_answers_the_seeds_question():
    # A slow flow whose force power stops at 2 Hz (the seed's I < 1e-2: "peak frequencies well below
    # 10 Hz"; cut off steeply here, since the f^4 of acceleration lifts any Lorentzian tail into the
    # node's band) against a fast one (Lorentzian corner 100 Hz). The slow one rises above the
    # high-noise model near 1-3 Hz, yet the 5 Hz node cannot see it in its band; a 1 Hz L-4C can.
    f = np.logspace(-2, np.log10(125.0), 400)
    green = TsaiGreen(100.0)
    slow = lorentzian(f, 1e12, 0.3) / (1.0 + (f / 2.0) ** 16)
    fast = lorentzian(f, 1e8, 100.0)
    node_slow = detectability(f, slow, green, "geophone-5hz")
    node_fast = detectability(f, fast, green, "geophone-5hz")
    l4c_slow = detectability(f, slow, green, "l4c-1hz")
    assert node_slow.attrs["band_low"] == pytest.approx(4.99901, rel=1e-5)  # solved -3 dB edge (test_response)
    assert node_slow.attrs["band_high"] == pytest.approx(100.0)
    assert np.any((node_slow["signal_db"] > node_slow["nhnm_db"]).values)  # above noise, but out of band
    assert node_slow.attrs["detectable_nhnm"] == 0
    assert node_fast.attrs["detectable_nhnm"] == 1
    assert l4c_slow.attrs["detectable_nhnm"] == 1
    acc = ground_psd(node_fast["frequency"].values, lorentzian(node_fast["frequency"].values, 1e8, 100.0), green,
                     output="ACC")
    assert np.allclose(node_fast["signal_db"].values, 10 * np.log10(acc))
    assert node_fast["signal_psd"].attrs["units"] == "m2 s-4 Hz-1"


# --------------------------------------------------------------------------
# Evolving-flow spectrogram and figures
# --------------------------------------------------------------------------
def test_evolving_spectrogram_stacks_runs_by_inertial_number():
    runs = [make_run(n=8000, fs=10e3, seed=s, inertial_number=i) for s, i in ((1, 0.3), (2, 1e-3), (3, 0.05))]
    with pytest.warns(upscale.UncorrelatedForcingWarning, match=r"runs \[1, 2\]"):
        spec = synthesis.evolving_spectrogram(runs, 4.0, segment_duration=0.1)
    assert list(dict.fromkeys(spec["run"].values)) == [1, 2, 0]  # sorted by I: 1e-3, 0.05, 0.3
    assert np.all(np.diff(spec["inertial_number"].values) >= 0)
    assert np.all(np.diff(spec["time"].values) > 0)
    first = spectra.spectrogram(runs[1], segment_duration=0.1)
    n_first = first.sizes["time"]
    assert np.allclose(spec.values[:, :n_first], first.values * 4.0 / 0.04)
    assert spec.attrs["units"] == "N^2/Hz" and spec.attrs["uncorrelated_forcing_assumption"] == "violated"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", upscale.UncorrelatedForcingWarning)
        ground = synthesis.evolving_spectrogram(runs, 4.0, segment_duration=0.1, green=DelayGreen(), output="DISP")
    assert np.allclose(ground.values[1:], spec.values[1:] * np.sum(DelayGreen().gains[1] ** 2))
    assert ground.attrs["units"] == "m2 Hz-1"


def test_figures_have_unit_labels():
    from basalseis import plot

    run = make_run(n=50000, fs=100e3)
    st = synthesize(run, None, TsaiGreen(100.0))
    fig = plot.trace_spectrogram(st)
    ax = fig.axes[0]
    assert ax.get_xlabel() == "Time after the first sample [s]" and ax.get_ylabel() == "Frequency [Hz]"
    assert fig.axes[1].get_ylabel().endswith("[m2 s-2 Hz-1]")
    runs = [make_run(n=4000, fs=10e3, seed=s, inertial_number=i) for s, i in ((1, 0.3), (2, 2e-3), (3, 0.05))]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", upscale.UncorrelatedForcingWarning)
        fig = plot.evolving_spectrogram(runs, 4.0, segment_duration=0.05)
    labels = [a.get_xlabel() for a in fig.axes]
    assert "Idealised flow time [s]" in labels and "Inertial number I [1]" in labels
    assert any(a.get_ylabel() == "Power spectral density of force_y [N^2/Hz]" for a in fig.axes)
    f = np.logspace(-1, 2, 100)
    result = detectability(f, lorentzian(f, 1e6, 20.0), TsaiGreen(100.0))
    fig = plot.detectability([result])
    assert fig.axes[0].get_xlabel() == "Frequency [Hz]"
    assert fig.axes[0].get_ylabel() == "Ground acceleration PSD [dB re 1 (m/s^2)^2/Hz]"


# --------------------------------------------------------------------------
# Command line
# --------------------------------------------------------------------------
def test_cli_synth_rejects_unknown_sensors(tmp_path, capsys):
    from basalseis.cli import main

    path = tmp_path / "run.nc"
    make_run(n=2000).to_netcdf(path)
    with pytest.raises(SystemExit) as exit_info:
        main(["synth", str(path), "--distance", "100", "--sensor", "geophone-10hz", "-o", str(tmp_path)])
    assert exit_info.value.code == 2
    assert "known sensors are" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["synth", str(path), "--distance", "-5", "-o", str(tmp_path)])


@pytest.mark.skipif(not HAS_GREEN, reason="basalseis.seismic.green is not written yet")
def test_cli_synth_writes_miniseed_stationxml_and_png(tmp_path, capsys):
    from basalseis.cli import main

    path = tmp_path / "run.nc"
    make_run(n=100000, fs=100e3, inertial_number=0.3).to_netcdf(path)
    out = tmp_path / "out"
    assert main(["synth", str(path), "--distance", "100", "--sensor", "geophone-5hz", "--footprint", "4",
                 "-o", str(out)]) == 0
    st = read(str(out / "XX.BSL01.mseed"))
    inv = read_inventory(str(out / "XX.BSL01.xml"))
    # the CLI's default output is VEL: ground velocity, coded as ideal ground motion (CHZ), not DPZ
    assert st[0].id == "XX.BSL01..CHZ" and st[0].stats.npts == 250
    assert inv[0][0][0].code == "CHZ"
    assert (out / "XX.BSL01.png").stat().st_size > 1000
    assert "XX.BSL01..CHZ" in capsys.readouterr().out


def test_cli_synth_upscales_through_the_coherence_of_the_runs_tiles(tmp_path, capsys):
    """--upscaling coherence: the footprint's force from the run's tile coherence (a plate whose
    16 tiles move as one: the field footprint keeps none of it, so its velocity is P_sc's times
    sqrt(6.25 / 100) = 1/4 with the same phases); without tiles it says what it needs."""
    from basalseis.cli import main

    ds = make_run(n=25000, fs=100e3, inertial_number=0.05)
    n = ds.sizes["time"]
    tiles = np.zeros((n, 3, 4, 4))
    for k, c in enumerate("xyz"):
        tiles[:, k] = ds[f"force_{c}"].values[:, None, None] / 16.0
    path, bare = tmp_path / "run.nc", tmp_path / "bare.nc"
    ds.to_netcdf(bare)
    ds.assign(force_tiles=(("time", "component", "tile_x", "tile_z"), tiles)).assign_coords(
        component=["x", "y", "z"]).to_netcdf(path)
    traces = {}
    for upscaling in ("uncorrelated", "coherence"):
        out = tmp_path / upscaling
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            assert main(["synth", str(path), "--distance", "100", "--sensor", "none", "--footprint", "4",
                         "--upscaling", upscaling, "-o", str(out)]) == 0
        traces[upscaling] = read(str(out / "XX.BSL01.mseed"))[0].data
    assert "(coherence)" in capsys.readouterr().out
    np.testing.assert_allclose(traces["coherence"], traces["uncorrelated"] / 4,
                               atol=1e-6 * np.abs(traces["uncorrelated"]).max())
    with pytest.raises(SystemExit) as exit_info:
        main(["synth", str(bare), "--distance", "100", "--footprint", "4", "--upscaling", "coherence",
              "-o", str(tmp_path / "bare")])
    assert exit_info.value.code == 2 and "force_tiles" in capsys.readouterr().err


@pytest.mark.skipif(not HAS_GREEN, reason="basalseis.seismic.green is not written yet")
def test_rayleigh_green_radial_leads_vertical_in_every_channel():
    # RayleighGreen: R / Z = i * ellipticity whatever the force; synthesize keeps that bin by bin. Channel T
    # holds Love waves when they are modelled and is an error otherwise (it was a silent zero trace).
    from basalseis.seismic.base import antialias_gain
    from basalseis.seismic.green import RayleighGreen

    force = np.random.default_rng(5).normal(0.0, [1.0, 3.0, 0.5], (200000, 3))
    with pytest.raises(ValueError, match="no Love waves"):
        synthesize(force, 100e3, RayleighGreen(distance=100.0, azimuth=30.0), components="ZRT")
    green = RayleighGreen(distance=100.0, azimuth=30.0, love_v0=1500.0)
    st = synthesize(force, 100e3, green, components="ZRT")
    z, r, t = (scipy.fft.rfft(st.select(channel=f"??{c}")[0].data) for c in "ZRT")
    assert np.allclose(r, 1j * green.ellipticity * z, atol=1e-10 * np.abs(r).max())
    # T is the Love wave of the transverse part -sin(az) F_x + cos(az) F_z, bin by bin
    f = np.arange(t.size) * 250.0 / st[2].stats.npts
    spectrum = scipy.fft.rfft(force[:, [0, 2]].T - force[:, [0, 2]].mean(axis=0)[:, None], axis=1)[:, :t.size]
    love = green.transfer(f[1:], "T")
    expected = (love[0] * spectrum[0, 1:] + love[2] * spectrum[1, 1:]) * 1j * 2 * np.pi * f[1:]
    expected *= antialias_gain(f[1:], 250.0) * 250.0 / 100e3  # spectrum scaling of the coarse grid
    assert np.allclose(t[1:], expected, atol=1e-9 * np.abs(expected).max())
    assert "RayleighGreen(distance=100.0" in st[0].stats.processing[1]
    inv = inventory(st, flow_azimuth=10.0)
    assert [c.azimuth for c in inv[0][0].channels] == [0.0, 40.0, 130.0]


@pytest.mark.skipif(not HAS_GREEN, reason="basalseis.seismic.green is not written yet")
def test_detectability_with_rayleigh_green_matches_the_inline_tsai():
    # Same model, same constants: the package's RayleighGreen and the inline formula give the same PSD
    from basalseis.seismic.green import RayleighGreen

    f = np.logspace(-1, 2, 50)
    s = lorentzian(f, 1e8, 50.0)
    ours = detectability(f, s, RayleighGreen(distance=100.0, n_vertical=1.0))  # TsaiGreen's N = 1 (Tsai's example)
    inline = detectability(f, s, TsaiGreen(100.0))
    assert np.allclose(ours["signal_db"].values, inline["signal_db"].values, atol=1e-9)
    assert ours.attrs["detectable_nhnm"] == inline.attrs["detectable_nhnm"] == 1


@pytest.mark.skipif(not HAS_GREEN, reason="basalseis.seismic.green not available")
@pytest.mark.parametrize("output", ["DISP", "VEL"])
def test_transient_mode_pads_for_the_last_arrival(output):
    """At 1 km a dispersive Rayleigh wave keeps arriving for seconds (v_u(100 Hz) =
    168 m/s: 5.9 s, attenuated). A 0.5 s record padded by its own length wrapped
    that onto the trace's start (error 1.06 of the peak). With the default coda
    (green.last_arrival over the trace's band) a pulse at the record's very end
    comes out as with a 120 s coda: the part left over holds 1.5e-6 (DISP: the far-field
    model's low-frequency tail below the record's band) and 5e-7 (VEL) of the
    energy, measured 1.8e-3 and 2.3e-3 of the peak at most, so 5e-3; the
    tests' own TsaiGreen (no last_arrival) is padded by response_end; a short
    coda warns and errs by ~1."""
    from basalseis.seismic.green import RayleighGreen

    fs, n = 10000.0, 5000
    t = np.arange(n) / fs
    force = np.exp(-0.5 * ((t - 0.48) / 0.002) ** 2)
    for green in (RayleighGreen(1000.0), TsaiGreen(1000.0)):
        trace = synthesize(force, fs, green, output=output, sampling_rate=250.0, periodic=False)[0]
        assert trace.stats.npts > 3.0 * 250.0
        long = synthesize(force, fs, green, output=output, sampling_rate=250.0, periodic=False, coda=120.0)[0]
        peak = np.abs(long.data).max()
        assert np.abs(trace.data - long.data[:trace.stats.npts]).max() < 5e-3 * peak
    with pytest.warns(UserWarning, match="shorter than the response's last arrival"):
        short = synthesize(force, fs, green, output=output, sampling_rate=250.0, periodic=False, coda=0.5)[0]
    assert np.abs(short.data - long.data[:short.stats.npts]).max() > 0.1 * peak


def test_ready_made_response_with_another_rate_warns():
    """A Response built for 250 Hz (its digitiser stage says so) used for a 500 Hz
    trace: the numbers are right (a flat one-tap stage) but the attached metadata
    would say 250 Hz, so it warns; built for 500 Hz it does not."""
    fs = 10000.0
    x = np.random.default_rng(0).normal(size=20000) + 100.0
    green = DelayGreen()
    made = response.instrument_response("geophone-5hz", digitizer_gain=1e6)
    with pytest.warns(UserWarning, match="decimation stages end at 250 Hz"):
        synthesize(x, fs, green, response=made, output="COUNTS", sampling_rate=500.0)
    right = response.instrument_response("geophone-5hz", digitizer_gain=1e6, sampling_rate=500.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        st = synthesize(x, fs, green, response=right, output="COUNTS", sampling_rate=500.0)
    assert st[0].stats.response.response_stages[-1].decimation_input_sample_rate == 500.0
