"""Tests of basalseis.seismic.channel: the flow's force PSD per area, a flow passing a station, its Stream."""
import math
import warnings

import numpy as np
import pytest
import scipy.signal
import xarray as xr

from basalseis.regimes import table as regime_table
from basalseis.analysis import upscale
from basalseis.seismic.channel import flow_force_psd, line_source_psd, passing_flow, passing_psd, plot_passing
from basalseis.seismic.green import RayleighGreen
from basalseis.seismic.synthesis import ground_psd, inventory

F = np.array([2.0, 8.0, 25.0, 60.0])


def white(f, level=1e-3):
    return xr.DataArray(np.full(np.size(f), level), dims="frequency", coords={"frequency": np.asarray(f, float)})


# --------------------------------------------------------------------------
# The station PSD of a passing flow
# --------------------------------------------------------------------------
def test_slow_flow_is_the_line_source_over_its_extent():
    # as speed -> 0 the retarded extent is the flow itself: [x_f - L, x_f]; W S_A per metre
    t = np.array([0.0, 40.0, 90.0])
    p = passing_psd(white(F, 2e-3), F, t, length=150.0, width=8.0, speed=1e-6, distance=120.0, front_start=-60.0)
    for j, front in enumerate(p["front_position"].values):
        line = line_source_psd(F, np.full(F.size, 8.0 * 2e-3), 120.0, length=150.0, offset=front - 75.0)
        np.testing.assert_allclose(p.values[:, j], line, rtol=1e-6)  # quadrature tolerances 1e-7 and 1e-9


def test_long_flow_over_the_station_is_the_infinite_line():
    p = passing_psd(white(F), F, [0.0], length=2e6, width=10.0, speed=5.0, distance=200.0, front_start=1e6)
    np.testing.assert_allclose(p.values[:, 0], line_source_psd(F, np.full(F.size, 10.0 * 1e-3), 200.0), rtol=1e-6)


def test_short_flow_is_seen_at_its_retarded_position():
    # a 0.1 m flow moving at U: at station time t the waves of frequency f come from the point x* that the
    # flow's middle covered at t - r(x*)/v_u, i.e. x* + c r(x*) = x_mid(t), c = U / v_u(f); the covered extent
    # is L / (1 + c x*/r*) (dx/dy of that map). So PSD(t) = W S_A L / (1 + c x*/r*) x point PSD at r*.
    r0, length, width, speed = 100.0, 0.1, 2.0, 20.0
    green = RayleighGreen(r0)
    t = np.array([0.0, 5.0, 10.0, 15.0])
    p = passing_psd(white(F), F, t, length=length, width=width, speed=speed, distance=r0, front_start=-100.0)
    for j, front in enumerate(p["front_position"].values):
        middle = front - length / 2
        for i, f in enumerate(F):
            c = speed / float(green.group_velocity(f)[0])
            x = (middle - c * math.sqrt(middle ** 2 + (1 - c * c) * r0 ** 2)) / (1 - c * c)
            r = math.hypot(r0, x)
            assert x + c * r == pytest.approx(middle, abs=1e-9)
            point = ground_psd(np.array([f]), np.ones(1), RayleighGreen(r))[0]
            expected = width * 1e-3 * length / (1 + c * x / r) * point
            assert p.values[i, j] == pytest.approx(expected, rel=1e-5)  # (L / r)^2 = 1e-6 midpoint error


def test_passing_psd_bad_input():
    with pytest.raises(ValueError, match="width.*below distance"):
        passing_psd(white(F), F, [0.0], length=10.0, width=50.0, speed=5.0, distance=40.0)
    with pytest.raises(ValueError, match="speed.*group velocity"):
        passing_psd(white(F), F, [0.0], length=10.0, width=5.0, speed=5e3, distance=40.0)
    with pytest.raises(ValueError, match="length"):
        passing_psd(white(F), F, [0.0], length=-1.0, width=5.0, speed=5.0, distance=40.0)
    with pytest.raises(ValueError, match="force_psd_per_area"):
        passing_psd(np.ones(3), F, [0.0], length=1.0, width=5.0, speed=5.0, distance=40.0)


# --------------------------------------------------------------------------
# The Stream
# --------------------------------------------------------------------------
def test_stream_psd_follows_the_model_for_a_steady_flow():
    # a flow much longer than the record, over the station throughout: the PSD is constant in time, and the
    # Welch PSD of 1200 s of synthetic velocity (2 s Hann segments, 1199 of them at 50 % overlap) averaged over
    # 10-40 Hz (61 bins) scatters by about 1/sqrt(1199 / 1.9 x 61) = 0.5 % (the sqrt-Hann frames' own window
    # smooths a smooth spectrum only): demand 3 %
    s_area = white(np.linspace(0.0, 125.0, 251), 1e-2)
    st = passing_flow(s_area, length=1e7, width=10.0, speed=5.0, distance=100.0, duration=1200.0, front_start=5e6,
                      response=None, output="VEL", seed=3)
    tr = st[0]
    assert tr.stats.channel == "CHZ" and tr.stats.npts == 300000
    f, pxx = scipy.signal.welch(tr.data, fs=250.0, nperseg=500, noverlap=250)
    model = line_source_psd(f, np.full(f.size, 10.0 * 1e-2), 100.0)
    band = (f >= 10) & (f <= 40)
    assert np.sum(pxx[band]) / np.sum(model[band]) == pytest.approx(1.0, abs=0.03)
    # and the variance is the integral of the model PSD (Parseval), within the same scatter
    df = f[1] - f[0]
    assert np.var(tr.data) / np.sum(model[1:] * df) == pytest.approx(1.0, abs=0.03)


def test_counts_are_the_velocity_through_the_instrument(tmp_path):
    from obspy import read, read_inventory

    from basalseis.seismic import response

    kw = dict(length=300.0, width=10.0, speed=4.0, distance=100.0, duration=120.0, seed=11)
    vel = passing_flow(white([1.0, 100.0]), response=None, output="VEL", **kw)[0]
    counts = passing_flow(white([1.0, 100.0]), response="geophone-5hz", output="COUNTS", **kw)
    tr = counts[0]
    assert tr.stats.channel == "DPZ" and vel.stats.channel == "CHZ"
    resp = response.instrument_response("geophone-5hz", digitizer_gain=2 ** 23 / 2.5, sampling_rate=250.0)
    f = np.fft.rfftfreq(vel.stats.npts, 1 / 250.0)
    expected = np.fft.irfft(np.fft.rfft(vel.data) * response.evaluate(resp, f, "VEL"), vel.stats.npts)
    np.testing.assert_allclose(tr.data, expected, atol=1e-9 * np.abs(expected).max())
    # miniSEED and StationXML round-trip; the channel says it is synthetic
    assert tr.stats.basalseis["units"] == "COUNTS" and vel.stats.basalseis["units"] == "M/S"
    counts.write(str(tmp_path / "p.mseed"), format="MSEED")
    back = read(str(tmp_path / "p.mseed"))
    assert np.array_equal(back[0].data, tr.data) and back[0].id == "XX.BSL01..DPZ"
    inv = inventory(counts)
    inv.write(str(tmp_path / "p.xml"), format="STATIONXML")
    assert "SYNTHETIC DATA" in read_inventory(str(tmp_path / "p.xml"))[0][0][0].comments[0].value
    fig = plot_passing(passing_psd(white([1.0, 100.0]), f[::100], np.arange(0, 121.0, 5.0), length=300.0,
                                   width=10.0, speed=4.0, distance=100.0), counts)
    assert fig.axes[0].get_ylabel() == "Frequency [Hz]" and fig.axes[2].get_xlabel() == "Time [s]"
    assert fig.axes[2].get_ylabel() == "Power 5-50 Hz [dB re 1 m2 s-2]"


def test_passing_flow_bad_input():
    with pytest.raises(ValueError, match="COUNTS.*response"):
        passing_flow(white(F), length=1.0, width=1.0, speed=1.0, distance=10.0, duration=10.0, response=None)
    with pytest.raises(ValueError, match="duration"):
        passing_flow(white(F), length=1.0, width=1.0, speed=1.0, distance=10.0, duration=1.0)
    with pytest.raises(ValueError, match="station code"):
        passing_flow(white(F), length=1.0, width=1.0, speed=1.0, distance=10.0, duration=10.0, station="TOOLONG")


# --------------------------------------------------------------------------
# The basal force per area
# --------------------------------------------------------------------------
@pytest.fixture(scope="module")
def table():
    try:
        return regime_table.load_table()
    except FileNotFoundError:
        pytest.skip("no regime table ships with this installation")


def test_flow_force_psd_at_a_table_row_is_its_spectrum_per_area(table):
    rows = regime_table.scene_rows(table, "shear_cell")
    rows = rows.isel(run=np.flatnonzero(np.isclose(rows["diameter"].values, 0.005)))
    k = int(np.argsort(rows["inertial_number"].values)[3])
    row = rows.isel(run=k)
    inertial = float(row["inertial_number"])
    filled = (row["psd_bandwidth"].values > 0) & (row["psd"].values > 0)
    f = row["frequency"].values[filled][2:8]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", upscale.UncorrelatedForcingWarning)
        ours = flow_force_psd(f, inertial, 0.005, table=table)
        stress = flow_force_psd(f, inertial, 0.005, table=table, normal_stress=4e4)
    # at the row's own I and bin centres: psd <F>^2 / A_plate (Eq. P_sc to 1 m^2), exactly
    expected = row["psd"].values[filled][2:8] * float(row["mean_force"]) ** 2 / float(row["plate_area"])
    np.testing.assert_allclose(ours.values, expected, rtol=1e-12)
    assert ours.attrs["units"] == "N2 Hz-1 m-2"
    # the normal stress enters squared
    ratio = (4e4 / (float(row["mean_force"]) / float(row["plate_area"]))) ** 2
    np.testing.assert_allclose(stress.values, ratio * expected, rtol=1e-12)
    assert stress.attrs["normal_stress"] == 4e4
    with pytest.warns(upscale.UncorrelatedForcingWarning):
        flow_force_psd(f, 0.01, 0.005, table=table)
    with pytest.raises(ValueError, match="outside the regime table's range"):
        flow_force_psd(f, 10.0, 0.005, table=table)
    with pytest.raises(ValueError, match="diameter"):
        flow_force_psd(f, 0.01, 0.05, table=table)


def test_flow_force_psd_from_a_run():
    # a white force record of variance s2 on a plate of area A: one-sided PSD 2 s2 / fs, per area / A
    fs, n, area = 10e3, 2 ** 16, 0.0016
    rng = np.random.default_rng(4)
    run = xr.Dataset({"force_y": ("time", 3.7 + 0.2 * rng.standard_normal(n))},
                     attrs={"sampling_rate": fs, "plate_area": area, "inertial_number": 0.2})
    with pytest.warns(upscale.UncorrelatedForcingWarning, match="0.2 <= 0.26"):  # measured correlated at I = 0.2
        out = flow_force_psd(np.array([10.0, 100.0, 1000.0]), run=run)
    # log bins at 1 kHz hold ~1500 periodogram bins: 2.6 % scatter; at 100 Hz ~150 (8 %); 10 Hz, 1 bin: skip it
    np.testing.assert_allclose(out.values[1:], 2 * 0.04 / fs / area, rtol=0.3)
    assert out.values[2] == pytest.approx(2 * 0.04 / fs / area, rel=0.1)
    assert out.attrs["uncorrelated_forcing_assumption"] == "violated"


# --------------------------------------------------------------------------
# Command line
# --------------------------------------------------------------------------
def test_cli_passing_writes_miniseed_stationxml_and_png(tmp_path, capsys, table):
    from obspy import read, read_inventory

    from basalseis.cli import main

    out = tmp_path / "out"
    assert main(["passing", "--inertial-number", "0.2", "--normal-stress", "4e4", "--duration", "60",
                 "--length", "50", "--speed", "4", "-o", str(out)]) == 0
    st = read(str(out / "XX.BSL01.passing.mseed"))
    assert st[0].id == "XX.BSL01..DPZ" and st[0].stats.npts == 15000
    assert read_inventory(str(out / "XX.BSL01.passing.xml"))[0][0][0].code == "DPZ"
    assert (out / "XX.BSL01.passing.png").stat().st_size > 1000
    text = capsys.readouterr().out
    assert "ground velocity power 5-50 Hz: peak" in text and "XX.BSL01..DPZ" in text
    # nothing is overwritten unasked (as basalseis synth): a second run into the same folder is refused
    with pytest.raises(SystemExit) as info:
        main(["passing", "--inertial-number", "0.2", "--duration", "60", "-o", str(out)])
    assert info.value.code == 2 and "--overwrite" in capsys.readouterr().err
    assert main(["passing", "--inertial-number", "0.2", "--duration", "60", "--seed", "1", "--overwrite",
                 "-o", str(out)]) == 0
    capsys.readouterr()
    with pytest.raises(SystemExit) as info:
        main(["passing", "--inertial-number", "30", "-o", str(tmp_path / "other")])
    assert info.value.code == 2 and "outside the regime table's range" in capsys.readouterr().err
    with pytest.raises(SystemExit) as info:
        main(["passing", "--inertial-number", "0.2", "--sensor", "geophone-10hz", "-o", str(tmp_path / "other")])
    assert info.value.code == 2 and "known sensors are" in capsys.readouterr().err
