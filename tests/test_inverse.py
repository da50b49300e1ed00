"""The regime table and the inverse: build, layout, metrics over a band, round trips, flags.

The table here is synthetic and built by ``build_table`` from run Datasets like
``simulate``'s: force records made by Fourier synthesis with a squared-Lorentzian
spectrum ``S ~ 1 / (1 + (f / f_c)^2)^2`` whose corner rises as I^0.8 / tau_p (from
3.8 Hz at I = 1e-4 to 6 kHz at I = 1 for 5 mm grains, ten times higher for 0.5 mm) and
whose Lambda follows a published-like trend, log10 Lambda = -1.2 + 0.45 log10 I with
the seed's dip near I ~ 0.1 (Figs. Lambda_I c, PHSSPC c: Lambda plateaus and falls
before rising again), with a per-run scatter of 10 % in Lambda and 7 % in f_c. Rows:
25 inertial numbers from 1e-4 to 1, two seeds, two grain sizes on plates of 8 d x 8 d.
Held-out runs use other inertial numbers and another seed (7). This checks the
inversion's logic, not DEM physics: one tiny DEM run checks that a real record (with
coarse-graining snapshots, from a sweep store) tabulates.
"""
import math
import warnings

import matplotlib
import numpy as np
import pytest
import xarray as xr

import basalseis
from basalseis import Material, plot, scenes, schemas, seismic
from basalseis.regimes import inverse, table as regime_table
from basalseis.analysis import spectra, upscale
from basalseis.seismic.green import RayleighGreen

matplotlib.use("Agg")

P, RHO, HEIGHT = 2000.0, 1050.0, 10
TAU5 = spectra.particle_timescale(0.005, 1e6, RHO)
TABLE_I = np.logspace(-4, 0, 25)
#: one inertial number inside each regime, a factor >= 3 from its boundaries
HELD_OUT = (3e-4, 3e-3, 3e-2, 0.3)


def log_lambda(x):
    return -1.2 + 0.45 * x - 0.4 * np.exp(-(x + 0.85) ** 2 / (2 * 0.17 ** 2))


def run(inertial, seed, d=0.005, n=2**16):
    """A steady 'run': force_y (N) with the spectrum and Lambda of the module doc."""
    tau = spectra.particle_timescale(d, 2e8 * d, RHO)
    rng = np.random.default_rng([seed, int(round(1e6 * math.log10(inertial) + 1e7)), int(d * 1e6)])
    fs = 40e3 * TAU5 / tau
    fc = 6000.0 * inertial**0.8 * TAU5 / tau * 10 ** (0.03 * rng.standard_normal())
    lam = 10 ** (log_lambda(math.log10(inertial)) + 0.04 * rng.standard_normal())
    f = np.fft.rfftfreq(n, 1 / fs)
    x = np.fft.irfft(np.fft.rfft(rng.standard_normal(n)) / (1.0 + (f / fc) ** 2), n)
    area = (8 * d) ** 2
    mean = P * area
    x *= math.sqrt(lam) * mean / x.std()
    attrs = dict(sampling_rate=fs, diameter=d, kn=2e8 * d, density=RHO, plate_area=area, scene="shear_cell",
                 wall_velocity=inertial * HEIGHT * math.sqrt(P / RHO), pressure=P, height=float(HEIGHT),
                 seed=seed, inertial_number=inertial, steady=1, material_restitution=0.6,
                 material_friction=0.53)
    return xr.Dataset({"force_y": ("time", mean + x, {"units": "N", "long_name": "basal normal force"})},
                      coords={"time": ("time", np.arange(n) / fs, {"units": "s"})}, attrs=attrs)


def seed_metrics(ds):
    """Lambda (seed's size-dependent fmin) and f_mean (Hz) of a run, as a user computes them."""
    d = ds.attrs["diameter"]
    return spectra.fluctuation(ds, fmin=spectra.fmin_for_diameter(d)), spectra.mean_frequency(ds)


@pytest.fixture(scope="module")
def table():
    runs = {f"r{i}": run(I, s, d) for i, (d, I, s) in
            enumerate((d, I, s) for d in (0.005, 0.0005) for I in TABLE_I for s in (0, 1))}
    return regime_table.build_table(runs)


@pytest.fixture(scope="module")
def green():
    return RayleighGreen(distance=100.0)


def factor(a, b):
    return max(a / b, b / a)


# --------------------------------------------------------------------------
# The table
# --------------------------------------------------------------------------
def test_table_layout_units_and_schema(table, tmp_path):
    assert table.sizes["run"] == 100
    assert np.all(np.diff(table["inertial_number"].values) >= 0)  # sorted by I
    for name, (dims, units, _) in regime_table.VARIABLES.items():
        assert table[name].dims == dims
        assert table[name].attrs.get("units") == units
    assert set(table["inertial_number_source"].values) == {"attrs"}
    # Lambda: the seed's size-dependent band; tau_p by Eq. tau_p
    np.testing.assert_allclose(table["fluctuation_fmin"].values, 5e-3 / table["diameter"].values, rtol=1e-12)
    np.testing.assert_allclose(table["scaled_mean_frequency"], table["mean_frequency"] * table["particle_timescale"])
    assert table.attrs["plate_grains"] == pytest.approx(64.0)
    path = tmp_path / "t.nc"
    table.to_netcdf(path)
    back = regime_table.load_table(path)
    xr.testing.assert_allclose(back.drop_vars(["scene", "inertial_number_source"]),
                               table.drop_vars(["scene", "inertial_number_source"]))
    with pytest.raises(ValueError, match="psd"):
        regime_table.validate_table(table.drop_vars("psd"))
    with pytest.raises(ValueError, match="units"):
        bad = table.copy()
        bad["mean_force"].attrs["units"] = "kN"
        regime_table.validate_table(bad)


def test_band_metrics_reproduce_the_seed_metrics(table):
    """Over a row's whole record the binned spectra give Lambda exactly (the band starts on a
    bin edge, 1 Hz or 10 Hz) and f_mean to 1.5 % (a bin's mean frequency stands for its
    members', worst where few periodogram bins fall in a log bin)."""
    for i in (0, 37, 62, 99):
        row = table.isel(run=[i])
        nyquist = float(row["sampling_rate"][0]) / 2
        lam = regime_table.band_metrics(row, (float(row["fluctuation_fmin"][0]), nyquist))
        assert float(lam["fluctuation"][0]) == pytest.approx(float(row["fluctuation"][0]), rel=1e-6)
        full = regime_table.band_metrics(row, (0.0, nyquist))
        assert float(full["mean_frequency"][0]) == pytest.approx(float(row["mean_frequency"][0]), rel=0.015)
        assert float(full["coverage"][0]) == pytest.approx(1.0, abs=1e-4)


def test_band_metrics_compare_in_f_tau_p(table):
    """A band given for 5 mm grains is the band ten times higher for 0.5 mm rows (tau_p ~ d):
    the 0.5 mm rows then give the 5 mm rows' numbers, within their scatter."""
    m = regime_table.band_metrics(table, (5.0, 100.0), timescale=TAU5)
    small = table["diameter"].values == 0.0005
    a, b = m["scaled_mean_frequency"].values[small], m["scaled_mean_frequency"].values[~small]
    assert np.all(np.isfinite(a)) and np.all(np.isfinite(b))
    assert np.median(np.abs(np.log10(a / b))) < 0.03
    with pytest.raises(ValueError, match="band"):
        regime_table.band_metrics(table, (100.0, 5.0))


def test_regime_of_boundaries():
    assert regime_table.regime_of(9.9e-4) == "quasi-static"
    assert list(regime_table.regime_of([1e-3, 5e-3, 1e-2, 0.1, 3.0, np.nan])) == [
        "intermediate", "intermediate", "transitional", "collisional", "collisional", "unknown"]
    assert regime_table.REGIME_BOUNDARIES == plot.REGIME_BOUNDARIES


# --------------------------------------------------------------------------
# infer_regime
# --------------------------------------------------------------------------
@pytest.mark.parametrize("d", [0.005, 0.0005])
@pytest.mark.parametrize("inertial", HELD_OUT)
def test_round_trip_each_regime(table, inertial, d):
    """Runs not in the table: I within a factor of 2 and the right regime, from both metrics
    and from f_mean tau_p alone; from Lambda alone outside its non-monotonic stretch."""
    lam, fmean = seed_metrics(run(inertial, 7, d))
    expected = regime_table.regime_of(inertial)
    cases = [(lam, fmean), (None, fmean)] + ([(lam, None)] if inertial not in (3e-2,) else [])
    for fluctuation, mean_frequency in cases:
        est = basalseis.infer_regime(fluctuation, mean_frequency, diameter=d, table=table)
        assert not (est.undecidable or est.outside_table or est.missing), (fluctuation, mean_frequency, str(est))
        assert factor(est.inertial_number, inertial) < 2.0, str(est)
        assert est.regime == expected
        lo, hi = est.interval
        assert lo <= est.inertial_number <= hi
        assert est.regime_probability[regime_table.REGIMES.index(expected)] > 0.68


def test_trend_width_follows_the_spacing_of_clustered_rows():
    """Rows in pairs (two grain sizes at nearly the same I, 0.03 decade apart, like some
    of the shipped table's pairs) in clusters 0.6 decade apart: the default kernel width is 0.6 times the
    clusters' spacing (0.36), as for evenly spaced rows at any count, and NaNs are
    ignored. Each pair's two values differ by 0.04 decade, in alternating sense, so a line
    through one pair alone is steep: with a width of the order of the pairs' spacing
    (0.12 decade, what the first rule, 0.6 times the median spacing of distinct rows, gave
    the shipped table) the trend overshoots the
    neighbouring rows by 0.07 decade between the clusters; with the default it stays
    within their values."""
    for n in (2, 3, 4, 9):
        assert regime_table.trend_bandwidth(0.5 * np.arange(n)) == pytest.approx(0.3)
    assert regime_table.trend_bandwidth([0.0, 0.5, 1.0, np.nan]) == pytest.approx(0.3)
    assert regime_table.trend_bandwidth(np.linspace(-4, 0, 41)) == pytest.approx(0.1)  # floor
    centres = np.arange(-4.0, 0.01, 0.6)
    x = np.concatenate([centres, centres + 0.03])
    sign = np.where(np.arange(centres.size) % 2 == 0, 1.0, -1.0)
    base = 0.02 * centres
    y = np.concatenate([base - 0.02 * sign, base + 0.02 * sign])
    assert regime_table.trend_bandwidth(x) == pytest.approx(0.36)
    grid = np.linspace(-4.0, centres[-1] + 0.03, 500)

    def excursion(bandwidth):
        mean, _ = regime_table.trend(x, y, grid, bandwidth=bandwidth)
        worst = 0.0
        for lo, hi in zip(centres[:-1] + 0.03, centres[1:]):
            inside = (grid > lo) & (grid < hi)
            near = (x > lo - 0.1) & (x < hi + 0.1)
            worst = max(worst, mean[inside].max() - y[near].max(), y[near].min() - mean[inside].min())
        return worst

    assert excursion(None) < 0.005
    assert excursion(0.12) > 0.05  # the failure the default width avoids


def test_lambda_alone_is_ambiguous_and_f_mean_resolves_it(table):
    """The table's Lambda trend rises, falls and rises again between I = 0.02 and 0.3; a
    Lambda there fits two or three I. The monotonic f_mean tau_p picks one."""
    x = np.linspace(-1.7, -0.5, 121)
    mean, _ = regime_table.trend(np.log10(table["inertial_number"].values),
                                 np.log10(table["fluctuation"].values), x)
    assert np.any(np.diff(mean) < 0) and np.any(np.diff(mean) > 0)  # the premise: not monotonic
    for inertial in (0.03, 0.1):
        lam, fmean = seed_metrics(run(inertial, 7))
        alone = basalseis.infer_regime(fluctuation=lam, diameter=0.005, table=table)
        assert alone.undecidable and alone.interval[0] < 0.04 and alone.interval[1] > 0.15
        if inertial == 0.03:  # three separate solutions; at 0.1 they merge into one wide set
            assert alone.ambiguous and any("mean_frequency" in note for note in alone.notes)
        both = basalseis.infer_regime(fluctuation=lam, mean_frequency=fmean, diameter=0.005, table=table)
        assert not (both.ambiguous or both.undecidable)
        assert factor(both.inertial_number, inertial) < 1.25
        assert both.interval[1] / both.interval[0] < 1.5


def test_vectorised_over_observations(table):
    runs = [[run(I, 11, d) for I in (5e-4, 5e-3, 5e-2)] for d in (0.005, 0.0005)]
    metrics = np.array([[seed_metrics(r) for r in row] for row in runs])  # (2, 3, 2)
    d = np.array([[0.005], [0.0005]])
    est = basalseis.infer_regime(metrics[..., 0], metrics[..., 1], diameter=d, table=table)
    assert est.inertial_number.shape == (2, 3) and est.interval.shape == (2, 3, 2)
    assert est.regime.shape == (2, 3) and est.regime_probability.shape == (2, 3, 4)
    for i in range(2):
        for j in range(3):
            one = basalseis.infer_regime(metrics[i, j, 0], metrics[i, j, 1], diameter=float(d[i, 0]), table=table)
            assert one.inertial_number == est.inertial_number[i, j]
            np.testing.assert_array_equal(one.interval, est.interval[i, j])
            assert one.regime == est.regime[i, j]
    ds = est.to_dataset()
    assert ds.sizes["observation"] == 6 and ds["interval"].attrs["units"] == "1"


def test_flags_not_exceptions(table):
    lam, fmean = seed_metrics(run(3e-3, 7))
    est = basalseis.infer_regime([lam, np.nan, lam, 50.0, -1.0], [fmean, np.nan, np.nan, 1e6, fmean],
                                 diameter=0.005, table=table)
    assert list(est.missing) == [False, True, False, False, False]
    assert est.regime[1] == "unknown" and np.isnan(est.inertial_number[1]) and np.all(np.isnan(est.interval[1]))
    assert est.regime[2] == "intermediate"  # NaN f_mean: Lambda alone is used
    assert est.outside_table[3] and not est.outside_table[0]
    assert est.regime[4] == "intermediate"  # a negative Lambda is dropped, f_mean decides
    assert any("outside the table" in note for note in est.notes)
    # an inconsistent pair (Lambda says I ~ 1e-4, f_mean says I ~ 0.3) is outside the table too
    lam_low, _ = seed_metrics(run(1.2e-4, 7))
    _, f_high = seed_metrics(run(0.3, 7))
    assert basalseis.infer_regime(lam_low, f_high, diameter=0.005, table=table).outside_table


@pytest.mark.parametrize("kwargs, error, match", [
    ({"fluctuation": 0.01}, TypeError, "diameter"),
    ({"diameter": 0.005}, TypeError, "fluctuation"),
    ({"fluctuation": 0.01, "diameter": 5.0}, ValueError, "metres"),
    ({"fluctuation": 0.01, "diameter": 0.005, "density": 1.05}, ValueError, "kg/m"),
    ({"fluctuation": 0.01, "diameter": -0.005}, ValueError, "diameter"),
    ({"mean_frequency": xr.DataArray(0.3, attrs={"units": "kHz"}), "diameter": 0.005}, ValueError, "Hz"),
    ({"fluctuation": 0.01, "diameter": 0.005, "band": (100.0, 5.0)}, ValueError, "band"),
])
def test_bad_input_is_a_clear_error(table, kwargs, error, match):
    with pytest.raises(error, match=match):
        basalseis.infer_regime(table=table, **kwargs)


def test_area_scaling_of_lambda(table):
    """Lambda of uncorrelated forcing falls as 1/area: four times the plate gives Lambda / 4,
    which with footprint_area= says the same I; the old keyword area= still works, with a
    DeprecationWarning."""
    lam, fmean = seed_metrics(run(3e-3, 7))
    plate = (8 * 0.005) ** 2
    one = basalseis.infer_regime(lam, diameter=0.005, table=table)
    four = basalseis.infer_regime(lam / 4, diameter=0.005, footprint_area=4 * plate, table=table)
    assert four.inertial_number == pytest.approx(one.inertial_number, rel=1e-12)
    assert four.fluctuation == pytest.approx(lam, rel=1e-12)  # reported on the table's plate
    from basalseis import _deprecation

    _deprecation._warned.clear()
    with pytest.warns(DeprecationWarning, match="'area' is now called 'footprint_area'"):
        old = basalseis.infer_regime(lam / 4, diameter=0.005, area=4 * plate, table=table)
    assert old.inertial_number == four.inertial_number
    with pytest.raises(TypeError, match="got both 'area' and 'footprint_area'"):
        basalseis.infer_regime(lam, diameter=0.005, area=plate, footprint_area=plate, table=table)


def _locked_tiles(ds):
    """``ds`` with 4 x 4 identical tiles of its force (rho = 1 at every separation: a plate
    that moves as one, as a rigid lid under constant pressure makes it near its mode)."""
    n = ds.sizes["time"]
    tiles = np.broadcast_to((ds["force_y"].values / 16.0)[:, None, None, None], (n, 3, 4, 4)).copy()
    tiles[:, [0, 2]] *= 0.0
    return ds.assign(force_tiles=(("time", "component", "tile_x", "tile_z"), tiles, {"units": "N"})).assign_coords(
        component=["x", "y", "z"])


@pytest.fixture(scope="module")
def locked_table():
    runs = {f"r{i}": _locked_tiles(run(I, s, n=2**15)) for i, (I, s) in
            enumerate((I, s) for I in np.logspace(-3, 0, 7) for s in (0, 1))}
    return regime_table.build_table(runs, coherence=True)


def test_coherence_upscaling_removes_the_lids_plate_wide_coherence(locked_table):
    """upscaling='coherence' on rows whose 16 tiles move as one (fitted c = 1, a = 0): the
    field footprint keeps none of the plate-wide part (a free surface), so each row's Lambda
    A / d^2 is carried to the footprint as 1/16 of P_sc's (G = S_A / (S_plate A / A_plate),
    S_A = N_A S_tile, S_plate = 16^2 S_tile; to the fit's precision, 1e-6). An observation
    made that way at 100 plates reads the row's I back (within 1.5x: the trend's scatter);
    P_sc, which keeps the plate-wide part, misreads it (Lambda 16x off the rows' trend).
    Without a model the call says how to build one."""
    from basalseis.regimes import inverse

    plate = (8 * 0.005) ** 2
    gain = inverse._coherence_gain(locked_table, 100 * plate)
    np.testing.assert_allclose(gain, 1 / 16, rtol=1e-6)
    target = 3e-2
    lam, fmean = seed_metrics(run(target, 7))
    observed = lam / 100 / 16  # the Lambda of a field footprint of 100 plates
    with pytest.warns(upscale.CoherenceExtrapolationWarning):
        est = basalseis.infer_regime(observed, fmean, diameter=0.005, footprint_area=100 * plate,
                                     table=locked_table, upscaling="coherence")
    sc = basalseis.infer_regime(observed, fmean, diameter=0.005, footprint_area=100 * plate, table=locked_table)
    same = basalseis.infer_regime(lam, fmean, diameter=0.005, table=locked_table)
    assert est.inertial_number == pytest.approx(same.inertial_number, rel=0.05)
    assert abs(math.log10(est.inertial_number / target)) < math.log10(1.5)
    assert sc.outside_table or abs(math.log10(sc.inertial_number / target)) > math.log10(1.3)
    assert any("coherence model" in note for note in est.notes)
    with pytest.raises(ValueError, match="coherence=True"):
        basalseis.infer_regime(observed, fmean, diameter=0.005, footprint_area=100 * plate,
                               table=regime_table.build_table({"a": run(0.01, 0), "b": run(0.1, 0)}),
                               upscaling="coherence")
    with pytest.raises(ValueError, match="'uncorrelated' or 'coherence'"):
        basalseis.infer_regime(observed, fmean, diameter=0.005, table=locked_table, upscaling="tsai")


# --------------------------------------------------------------------------
# from_trace
# --------------------------------------------------------------------------
def _trace(ds, green, output="COUNTS", footprint_runs=None):
    force = ds["force_y"].values if footprint_runs is None else sum(r["force_y"].values for r in footprint_runs)
    st = seismic.synthesize(force, ds.attrs["sampling_rate"], green, response="geophone-5hz", output=output,
                            sampling_rate=250.0)
    return st, seismic.inventory(st)


def test_from_trace_recovers_the_band_limited_force_psd(table, green):
    """A footprint of four independent plates (summed forces) -> Rayleigh path at 100 m ->
    5 Hz geophone (V) -> from_trace. The periodic synthesis is an exact circular convolution,
    so with a boxcar window the deconvolved, area-scaled PSD equals the plate's periodogram
    averaged over the four plates, bin by bin in 5-100 Hz, to the water level's bias
    (lambda^2 / |T|^2 < 1 % at 100 Hz, where attenuation makes |T| smallest)."""
    plates = [run(3e-3, s) for s in (20, 21, 22, 23)]
    area = plates[0].attrs["plate_area"]
    st, inv = _trace(plates[0], green, footprint_runs=plates)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", basalseis.analysis.upscale.UncorrelatedForcingWarning)
        est = inverse.from_trace(st, inv, green, footprint_area=4 * area, diameter=0.005, band=(5.0, 100.0),
                                 table=table, window="boxcar")
    n_in = (plates[0].sizes["time"] // 160) * 160  # synthesize keeps whole blocks of 40 kHz / 250 Hz
    total = sum(r["force_y"].values[:n_in] for r in plates)
    f, p = spectra.psd(total, plates[0].attrs["sampling_rate"])
    k0 = int(round(10 * np.log10(table["frequency_lower"].values[0])))
    expected = regime_table._bin_psd(f, p / 4, k0, table.sizes["frequency"], 10)[0]
    sel = np.isin(table["frequency"].values, est.psd["frequency"].values)
    inner = (table["frequency_lower"].values[sel] >= 5.0) & (table["frequency_upper"].values[sel] <= 100.0)
    np.testing.assert_allclose(est.psd.values[inner], expected[sel][inner], rtol=0.01)
    assert est.psd.attrs["units"] == "N^2/Hz"
    # and the default Hann window, for real (non-periodic) traces: within the estimate's noise
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", basalseis.analysis.upscale.UncorrelatedForcingWarning)
        hann = inverse.from_trace(st, inv, green, 4 * area, 0.005, band=(5.0, 100.0), table=table)
    # band power over 20-100 Hz (about 130 periodogram bins; the Hann estimate has about half
    # as many degrees of freedom, so its relative noise is about 1/sqrt(65) = 0.12)
    top = est.psd["frequency"].values > 20.0
    ratio = hann.psd.values[top].sum() / est.psd.values[top].sum()
    assert abs(math.log(ratio)) < 0.25


@pytest.mark.parametrize("inertial", HELD_OUT)
def test_from_trace_round_trip_or_undecidable(table, green, inertial):
    """From a geophone trace (250 Hz, 5-100 Hz) of a held-out 5 mm run: where the corner
    (9 Hz at I = 3e-4, 57 Hz at 3e-3) lies in the band, I within a factor of 2 and the right
    regime; where it lies far above (360 Hz at 3e-2, 2.3 kHz at 0.3), the band sees a flat
    spectrum whatever I, and the estimate says it cannot decide."""
    ds = run(inertial, 7)
    st, inv = _trace(ds, green)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", basalseis.analysis.upscale.UncorrelatedForcingWarning)
        est = inverse.from_trace(st, inv, green, footprint_area=ds.attrs["plate_area"], diameter=0.005,
                                 band=(5.0, 100.0), table=table)
    if inertial < 1e-2:
        assert not est.undecidable, str(est)
        assert factor(est.inertial_number, inertial) < 2.0 and est.regime == regime_table.regime_of(inertial)
    else:
        assert est.undecidable, str(est)
        assert any("too little information" in note for note in est.notes)
    assert any("normal_stress" in note for note in est.notes)


def test_from_trace_uses_lambda_with_the_normal_stress(table, green):
    """With the mean normal stress, Lambda over the band is used too. It adds information,
    so the interval narrows on average over held-out records (not in every one: each
    metric carries its record's sampling error, and the two can pull apart)."""
    widths = []
    for seed in range(7, 13):
        ds = run(3e-3, seed)
        st, inv = _trace(ds, green)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", basalseis.analysis.upscale.UncorrelatedForcingWarning)
            shape = inverse.from_trace(st, inv, green, ds.attrs["plate_area"], 0.005, band=(5.0, 100.0),
                                       table=table)
            both = inverse.from_trace(st, inv, green, ds.attrs["plate_area"], 0.005, band=(5.0, 100.0),
                                      table=table, normal_stress=P)
        assert both.metrics == ("fluctuation", "mean_frequency") and shape.metrics == ("mean_frequency",)
        assert factor(both.inertial_number, 3e-3) < 2.0
        widths.append([np.log10(e.interval[1] / e.interval[0]) for e in (shape, both)])
    shape_width, both_width = np.mean(widths, axis=0)
    assert both_width < shape_width


def test_from_trace_compares_lambda_through_the_coherence_model(locked_table, green):
    """from_trace(upscaling='coherence') on the rows whose tiles move as one: a field
    footprint of 100 plates carries none of their plate-wide coherence, so it is 1600
    independent tiles, S = 1600 / 16^2 S_run = 6.25 S_run (the trace below). The band's gain
    is the whole-record one, 1/16; the estimate is the one the run's own plate gives (the
    recovered PSD differs by the factor 6.25 the gain removes), within 2x of the run's I (the
    band's sampling error, as test_from_trace_uses_lambda_with_the_normal_stress); P_sc's
    does not agree with it."""
    plate = (8 * 0.005) ** 2
    tau = spectra.particle_timescale(0.005, 2e8 * 0.005, RHO)
    np.testing.assert_allclose(inverse._coherence_gain(locked_table, 100 * plate, (5.0, 100.0), tau), 1 / 16,
                               rtol=1e-6)
    target = 3e-2
    ds = run(target, 7)
    mean = float(ds["force_y"].mean())
    field = ds.assign(force_y=100 * mean + 2.5 * (ds["force_y"] - mean))
    st, inv = _trace(field, green)
    with pytest.warns(upscale.CoherenceExtrapolationWarning):
        coh = inverse.from_trace(st, inv, green, 100 * plate, 0.005, band=(5.0, 100.0), table=locked_table,
                                 normal_stress=P, upscaling="coherence")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", upscale.UncorrelatedForcingWarning)
        sc = inverse.from_trace(st, inv, green, 100 * plate, 0.005, band=(5.0, 100.0), table=locked_table,
                                normal_stress=P)
    st1, inv1 = _trace(ds, green)  # the run's own plate: nothing to carry
    one = inverse.from_trace(st1, inv1, green, plate, 0.005, band=(5.0, 100.0), table=locked_table,
                             normal_stress=P)
    assert coh.metrics == ("fluctuation", "mean_frequency")
    assert coh.inertial_number == pytest.approx(one.inertial_number, rel=1e-3)
    assert factor(coh.inertial_number, target) < 2.0
    assert coh.psd.attrs["uncorrelated_forcing_assumption"] == "violated"
    assert not any("approximation" in note for note in coh.notes)
    assert factor(sc.inertial_number, coh.inertial_number) > 1.3 or sc.outside_table


def test_from_trace_bad_input(table, green):
    ds = run(3e-3, 7)
    st, inv = _trace(ds, green)
    vel, vel_inv = _trace(ds, green, output="VEL")
    with pytest.raises(ValueError, match="usable band"):
        inverse.from_trace(st, inv, green, 1.0, 0.005, band=(5.0, 120.0), table=table)
    # the velocity trace is coded CHZ (ground motion), the counts' inventory holds DPZ only
    with pytest.raises(ValueError, match="inventory has no response for XX.BSL01..CHZ"):
        inverse.from_trace(vel, inv, green, 1.0, 0.005, band=(5.0, 100.0), table=table)
    relabelled = vel.copy()
    relabelled[0].stats.channel = st[0].stats.channel  # the counts' code, but m/s inside
    with pytest.raises(ValueError, match="inventory made for this stream"):
        inverse.from_trace(relabelled, inv, green, 1.0, 0.005, band=(5.0, 100.0), table=table)
    with pytest.raises(ValueError, match="exactly one vertical"):
        inverse.from_trace(st + st, inv, green, 1.0, 0.005, table=table)
    with pytest.raises(ValueError, match="metres"):
        inverse.from_trace(st, inv, green, 1.0, 5.0, table=table)
    with pytest.raises(ValueError, match="footprint_area"):
        inverse.from_trace(st, inv, green, 0.0, 0.005, table=table)
    with pytest.raises(TypeError, match="transfer"):
        inverse.from_trace(st, inv, "100 m", 1.0, 0.005, table=table)
    gappy = st.copy()
    gappy[0].data[10] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        inverse.from_trace(gappy, inv, green, 1.0, 0.005, table=table)
    # a ground-velocity trace with its own (unit) inventory is accepted
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", basalseis.analysis.upscale.UncorrelatedForcingWarning)
        est = inverse.from_trace(vel, vel_inv, green, ds.attrs["plate_area"], 0.005, band=(5.0, 100.0), table=table)
    assert est.regime == "intermediate"


# --------------------------------------------------------------------------
# A real record, the shipped table, the sweep files, the figure
# --------------------------------------------------------------------------
def test_a_real_sweep_store_tabulates(tmp_path):
    """A tiny soft shear cell (test_sweep's: kn = 3e4 N/m, dt_factor 10, 8 d x 8 d x 10 d,
    V = 1 m/s, 500 Pa), coarse-grained, recorded 10 ms at 10 kHz into a sweep store: its row
    takes I, Phi, mu and Theta from basalseis.analysis.rheology; without the snapshots it falls back
    on the global shear rate V / (height sqrt(P / rho_s)) = 0.145."""
    distributed = pytest.importorskip("distributed")
    cell = scenes.shear_cell(size=(8, 8), height=10, wall_velocity=1.0, pressure=500.0, dt_factor=10,
                             material=Material(0.005, 1050.0, kn=3e4), seed=0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with distributed.Client(processes=False, n_workers=1, threads_per_worker=1, dashboard_address=":0") as c:
            basalseis.regimes.sweep.sweep([cell], tmp_path / "store", client=c, duration=0.01, sampling_rate=10e3, max_blocks=1,
                            rheology=True, progress=False, errors="warn")
        tab = regime_table.build_table(tmp_path / "store", include_unsteady=True)
    assert tab.sizes["run"] == 1 and tab["inertial_number_source"].values[0] == "rheology"
    for name in ("inertial_number", "solid_fraction", "effective_friction", "dimensionless_temperature"):
        assert np.isfinite(float(tab[name][0])) and float(tab[name][0]) > 0
    assert 0.5 < float(tab["solid_fraction"][0]) < 0.65
    ds = next(iter(basalseis.regimes.sweep.open_runs(tmp_path / "store").values())).load()
    bare = ds.drop_vars([v for v in ds.data_vars if str(v).startswith("cg_")])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fallback = regime_table.build_table([bare], include_unsteady=True)
    assert fallback["inertial_number_source"].values[0] == "global_shear_rate"
    assert float(fallback["inertial_number"][0]) == pytest.approx(1.0 / (10 * math.sqrt(500.0 / 1050.0)))
    bare.attrs["scene"] = "inclined_chute"
    with pytest.raises(ValueError, match="rheology=True"):
        regime_table.build_table([bare], include_unsteady=True)


def test_unsteady_runs_are_left_out(table):
    ds = run(1e-2, 3)
    ds.attrs["steady"] = 0
    with pytest.warns(RuntimeWarning, match="stationarity"):
        with pytest.raises(ValueError, match="no steady run"):
            regime_table.build_table([ds])


def test_unsteady_runs_kept_by_scene_kind():
    cell, chute = run(1e-2, 3), chute_run(1e-2, 3)
    cell.attrs["steady"] = chute.attrs["steady"] = 0
    steady = run(3e-2, 3)
    with pytest.warns(RuntimeWarning, match="stationarity"):
        kept = regime_table.build_table({"cell": cell, "chute": chute, "steady": steady},
                                        include_unsteady=("shear_cell",))
    assert sorted(kept["run"].values) == ["cell", "steady"]
    both = regime_table.build_table({"cell": cell, "chute": chute}, include_unsteady=True)
    assert sorted(both["scene"].values) == ["inclined_chute", "shear_cell"]
    with pytest.raises(TypeError, match="include_unsteady"):
        regime_table.build_table([cell], include_unsteady="shear_cell")


def test_shipped_table_loads_or_says_how_to_build_it():
    try:
        tab = regime_table.load_table()
    except FileNotFoundError as exc:
        assert "build_regime_table.py" in str(exc)
    else:
        schemas.check(schemas.jsonable(tab.to_dict(data=False)), "regime_table")
        assert tab.sizes["run"] >= 4


@pytest.mark.parametrize("velocity", [0.7, 7.0])
def test_shipped_table_round_trip_on_new_dem_runs(velocity):
    """Real DEM runs that are not in the shipped table: the table's small 5 mm shear cell
    (8 d x 8 d x 10 d, 2000 Pa, dt = t_col/10, at most 3 strain units to the steady state,
    0.2 s at 100 kHz, coarse-grained), with another seed (2) and wall velocities between
    the table's rows: V = 0.7 m/s (coarse-grained I ~ 0.05, transitional) and 7 m/s
    (I ~ 0.3, collisional). From the plate, I within a factor of 2 and the right regime;
    from a 5 Hz geophone 100 m away (250 Hz, 10-100 Hz, 4 m^2 footprint, the basal load
    P + bed weight as normal stress), the same or a flag that it cannot decide. The factor 2
    is the issue's. The trace at V = 7 m/s is the fragile one: from 100 m a collisional
    small cell's estimate varies from record to record, so a change of round-off can move
    this one draw across the bound. Measured ratios and their spread:
    docs/validation/regime_table.md, "New DEM runs through the shipped table"."""
    try:
        tab = regime_table.load_table()
    except FileNotFoundError:
        pytest.skip("no shipped regime table (benchmarks/build_regime_table.py builds it)")
    from basalseis.seismic.response import instrument_response

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", scenes.SmallDomainWarning)
        warnings.simplefilter("ignore", basalseis.scenes.simulation.SteadyStateWarning)
        cell = scenes.shear_cell(0.005, wall_velocity=velocity, pressure=2000.0, size=(8, 8), height=10,
                                 seed=2, dt_factor=10.0)
        ds = basalseis.simulate(cell, duration=0.2, sampling_rate=100e3, max_blocks=3, rheology=True,
                                progress=False)
    true_i = float(basalseis.analysis.rheology.rheology(ds)["inertial_number"])
    truth = regime_table.regime_of(true_i)
    plate = basalseis.infer_regime(fluctuation=spectra.fluctuation(ds, fmin=spectra.fmin_for_diameter(0.005)),
                                   mean_frequency=spectra.mean_frequency(ds), diameter=0.005,
                                   footprint_area=ds.attrs["plate_area"], table=tab)
    assert not (plate.undecidable or plate.outside_table), str(plate)
    assert plate.regime == truth and factor(plate.inertial_number, true_i) < 2.0, (str(plate), true_i)
    ds.attrs["inertial_number"] = true_i
    green = RayleighGreen(distance=100.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", basalseis.analysis.upscale.UncorrelatedForcingWarning)
        field = basalseis.analysis.upscale.field_force(ds, 4.0, seed=0)
        response = instrument_response("geophone-5hz", digitizer_gain=4e5, sampling_rate=250.0)
        st = seismic.synthesize(field, None, green, response=response, output="COUNTS", sampling_rate=250.0)
        stress = float(ds["force_y"].mean()) / ds.attrs["plate_area"]
        est = inverse.from_trace(st, seismic.inventory(st), green, footprint_area=4.0, diameter=0.005,
                                 band=(10.0, 100.0), normal_stress=stress, table=tab)
    assert est.undecidable or (est.regime == truth and factor(est.inertial_number, true_i) < 2.0), \
        (str(est), true_i)


def test_sweep_files_of_the_table_read():
    from pathlib import Path

    folder = Path(__file__).resolve().parent.parent / "scenes" / "sweeps"
    sizes = {"regime_table.toml": 22, "regime_table_holdout.toml": 4, "regime_table_seed.toml": 41}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", scenes.SmallDomainWarning)
        for name, n in sizes.items():
            settings = basalseis.regimes.sweep.read_sweep(folder / name)
            assert len(settings["scenes"]) == n and settings["rheology"] is True
    table_ids = {basalseis.regimes.sweep.run_id(s) for s in basalseis.regimes.sweep.read_sweep(folder / "regime_table.toml")["scenes"]}
    held = {basalseis.regimes.sweep.run_id(s) for s in basalseis.regimes.sweep.read_sweep(folder / "regime_table_holdout.toml")["scenes"]}
    assert not table_ids & held


@pytest.mark.parametrize("name, diameter", [("regime_table_16x20_submerged", 0.005),
                                            ("regime_table_16x20_05mm_submerged", 0.0005)])
def test_submerged_sweep_files_of_the_table_hold_both_fluids_three_i_two_seeds(name, diameter):
    """Issue #23, item 3: submerged rows in water and the 1e-2 Pa s liquid, at least three I
    each, two seeds, on the dry rows' 16 d x 16 d x 20 d cell with 2 d tiles."""
    from pathlib import Path

    path = Path(__file__).resolve().parent.parent / "scenes" / "sweeps" / f"{name}.toml"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        settings = basalseis.regimes.sweep.read_sweep(path)
    cells = settings["scenes"]
    assert len(cells) == 12 and settings["rheology"] is True
    # global I = V d / (H sqrt(P / rho_s)) with H = 20 d
    combos = {(c.fluid.viscosity, round(c.wall_velocity / 20 / math.sqrt(2000 / 1050), 6), c.seed) for c in cells}
    assert {v for v, _, _ in combos} == {8.9e-4, 1e-2} and {s for _, _, s in combos} == {0, 1}
    assert sorted({i for _, i, _ in combos}) == pytest.approx([0.003, 0.03, 0.3], rel=1e-3)
    assert len(combos) == 12
    assert all(c.diameter == diameter and tuple(c.size) == (16, 16) and c.height == 20
               and tuple(c.tiles) == (8, 8) and c.fluid.density == 1000.0 for c in cells)


def test_the_chute_sweep_of_the_table_reaches_past_the_small_chutes_window():
    """Issue #23, item 3: chutes beyond the 8 d chutes' steady window (19.5-23.5 degrees),
    on 20 d and 40 d beds, two seeds each, with up to 16 blocks to get steady."""
    from pathlib import Path

    path = Path(__file__).resolve().parent.parent / "scenes" / "sweeps" / "regime_table_16x20_chute.toml"
    settings = basalseis.regimes.sweep.read_sweep(path)
    cells = settings["scenes"]
    assert {(c.height, c.angle, c.seed) for c in cells} == {
        (h, a, s) for h in (20.0, 40.0) for a in (24.0, 25.5, 27.0) for s in (0, 1)}
    assert all(c.kind == "inclined_chute" and tuple(c.size) == (16, 16) and tuple(c.tiles) == (8, 8)
               for c in cells)
    assert settings["max_blocks"] == 16 and settings["rheology"] is True


def test_the_rebuilt_tables_holdouts_differ_from_every_row_in_plate_bed_seed_and_some_in_pressure():
    """Issue #23, item 4: the held-out cells differ from every row of the rebuilt table
    (16 d x 16 d x 20 d, seeds 0 and 1, 2000 Pa) in plate size, bed height and seed, and
    some in pressure, so in the dimensionless stiffness kn / (P d)."""
    from pathlib import Path

    folder = Path(__file__).resolve().parent.parent / "scenes" / "sweeps"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        held = basalseis.regimes.sweep.read_sweep(folder / "regime_table_16x20_holdout.toml")["scenes"]
        rows = [c for name in ("high", "low") for c in
                basalseis.regimes.sweep.read_sweep(folder / f"regime_table_16x20_{name}.toml")["scenes"]]
    for c in held:
        assert all(tuple(c.size) != tuple(r.size) and c.height != r.height and c.seed != r.seed for r in rows)
    stiffness = {round(c.material.kn / (c.pressure * c.diameter)) for c in held}
    assert stiffness == {25000, 100000, 400000}
    # global I = V d / (H sqrt(P / rho_s)), H = height d
    global_i = {round(c.wall_velocity / (c.height * math.sqrt(c.pressure / c.material.density)), 3) for c in held}
    assert global_i == {0.003, 0.03, 0.3}


@pytest.mark.parametrize("suffix", ["_rough", ""])
def test_quick_sweep_files_of_the_tables_and_their_holdouts_are_disjoint(suffix):
    """The shipped table's sweeps (``*_rough*.toml``, plate_relief 0.8) and the relief-0.5
    table's: each table's runs are not in its holdouts."""
    from pathlib import Path

    folder = Path(__file__).resolve().parent.parent / "scenes" / "sweeps"
    table = {"regime_table_quick.toml": 7, "regime_table_quick_05mm.toml": 7,
             "regime_table_quick_chute.toml": 11 if suffix else 7,
             "regime_table_quick_qs.toml": 2, "regime_table_quick_05mm_qs.toml": 2}
    held = {"regime_table_quick_holdout.toml": 3, "regime_table_quick_05mm_holdout.toml": 3,
            "regime_table_quick_chute_holdout.toml": 2, "regime_table_quick_qs_holdout.toml": 1}
    rename = (lambda name: name.replace("_holdout", suffix + "_holdout") if "_holdout" in name
              else name.replace(".toml", suffix + ".toml"))
    table = {rename(k): n for k, n in table.items()}
    held = {rename(k): n for k, n in held.items()}
    ids = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", scenes.SmallDomainWarning)
        for group in (table, held):
            for name, n in group.items():
                settings = basalseis.regimes.sweep.read_sweep(folder / name)
                assert len(settings["scenes"]) == n and settings["rheology"] is True, name
                relief = {c.plate_relief for c in settings["scenes"]}
                assert relief == {0.8 if suffix else 0.5}, name
                ids[name] = {basalseis.regimes.sweep.run_id(c) for c in settings["scenes"]}
    in_table = set().union(*(ids[name] for name in table))
    assert not in_table & set().union(*(ids[name] for name in held))


def test_rough_sweep_files_are_the_previous_ones_on_the_seed_roughness():
    """scenes/sweeps/*_rough*.toml (the shipped table, on plate_relief 0.8,
    docs/validation/regime_table.md) hold the relief-0.5 table's quick sweeps' scenes and
    settings with only the plate and the store changed (the chutes add angles up to 24
    degrees), so the two tables compare."""
    import dataclasses
    from pathlib import Path

    folder = Path(__file__).resolve().parent.parent / "scenes" / "sweeps"
    pairs = [(name, name.replace("_holdout", "_rough_holdout") if name.endswith("_holdout.toml")
              else name.replace(".toml", "_rough.toml"))
             for name in ("regime_table_quick.toml", "regime_table_quick_05mm.toml",
                          "regime_table_quick_chute.toml", "regime_table_quick_qs.toml",
                          "regime_table_quick_05mm_qs.toml", "regime_table_quick_holdout.toml",
                          "regime_table_quick_05mm_holdout.toml", "regime_table_quick_chute_holdout.toml",
                          "regime_table_quick_qs_holdout.toml")]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", scenes.SmallDomainWarning)
        for smooth_name, rough_name in pairs:
            smooth = basalseis.regimes.sweep.read_sweep(folder / smooth_name)
            rough = basalseis.regimes.sweep.read_sweep(folder / rough_name)
            assert Path(rough.pop("store")).name == rough_name.removesuffix(".toml")
            assert Path(smooth.pop("store")).name == smooth_name.removesuffix(".toml")
            a, b = smooth.pop("scenes"), rough.pop("scenes")
            assert smooth == rough, rough_name
            assert all(c.plate_relief == 0.5 for c in a) and all(c.plate_relief == 0.8 for c in b)
            moved = [dataclasses.replace(c, plate_relief=0.8) for c in a]
            assert all(c in b for c in moved), rough_name
            if rough_name == "regime_table_quick_chute_rough.toml":
                assert len(b) == 11 and max(c.angle for c in b) == 24.0
            else:
                assert len(b) == len(a)


def test_phase_space_figure_draws_the_table_and_the_estimate(table):
    lam, fmean = seed_metrics(run(3e-2, 7))
    est = basalseis.infer_regime(lam, fmean, diameter=0.005, table=table)
    fig = plot.phase_space_table(table, est)
    ax_lam, ax_f = fig.axes[:2]
    points = np.vstack([c.get_offsets() for c in ax_f.collections if hasattr(c, "get_offsets")
                        and len(c.get_offsets()) and c.get_offsets().shape[0] > 1])
    np.testing.assert_allclose(np.sort(points[:, 1]), np.sort(table["scaled_mean_frequency"].values), rtol=1e-12)
    star = [line for line in ax_f.get_lines() if line.get_marker() == "*"][0]
    assert star.get_xdata()[0] == est.inertial_number
    assert star.get_ydata()[0] == pytest.approx(est.scaled_mean_frequency)
    vertical = sorted(line.get_xdata()[0] for line in ax_lam.get_lines() if line.get_linestyle() == "--")
    assert vertical == list(regime_table.REGIME_BOUNDARIES)
    assert {t.get_text() for t in ax_lam.texts} >= set(regime_table.REGIMES)
    assert ax_lam.get_xlabel() == "Inertial number I [1]" and ax_lam.get_ylabel().endswith("[1]")


# --------------------------------------------------------------------------
# Flow configurations: shear cells and chutes keep their own trends
# --------------------------------------------------------------------------
CHUTE_I = np.logspace(np.log10(5e-3), np.log10(6e-2), 9)


def chute_run(inertial, seed):
    """A synthetic chute 'run': the shear cell's spectrum with Lambda 2.3x and the corner
    1.35x higher at equal I, an offset of the size measured on the reduced chute
    (docs/validation/regime_table.md, "Chute rows")."""
    ds = run(inertial, seed + 100)
    mean = float(ds["force_y"].mean())
    fluct = ds["force_y"].values - mean
    d = ds.attrs["diameter"]
    tau = spectra.particle_timescale(d, 2e8 * d, RHO)
    fs = ds.attrs["sampling_rate"]
    fc = 1.35 * 6000.0 * inertial**0.8 * TAU5 / tau
    rng = np.random.default_rng([seed, 99, int(round(1e6 * math.log10(inertial) + 1e7))])
    n = fluct.size
    f = np.fft.rfftfreq(n, 1 / fs)
    x = np.fft.irfft(np.fft.rfft(rng.standard_normal(n)) / (1.0 + (f / fc) ** 2), n)
    lam = 2.3 * 10 ** (log_lambda(math.log10(inertial)) + 0.04 * rng.standard_normal())
    x *= math.sqrt(lam) * mean / x.std()
    attrs = {k: v for k, v in ds.attrs.items() if k not in ("wall_velocity", "pressure")}
    attrs.update(scene="inclined_chute", angle=20.0 + 100 * inertial, height=20.0)
    return ds.assign(force_y=("time", mean + x, ds["force_y"].attrs)).assign_attrs(attrs)


@pytest.fixture(scope="module")
def mixed_table():
    runs = {f"r{i}": run(I, s, d) for i, (d, I, s) in
            enumerate((d, I, s) for d in (0.005, 0.0005) for I in TABLE_I for s in (0, 1))}
    runs.update({f"c{i}": chute_run(I, s) for i, (I, s) in enumerate((I, s) for I in CHUTE_I for s in (0, 1))})
    return regime_table.build_table(runs)


def test_chute_observations_are_compared_with_the_chute_rows(mixed_table):
    """A held-out chute at I = 1.5e-2 is found within 1.3x among the chute rows; read
    against the shear cells its 2.3x larger Lambda and 1.35x higher f_mean make it
    look like a faster flow, off by more than 1.5x."""
    lam, fmean = seed_metrics(chute_run(1.5e-2, 7))
    chute = basalseis.infer_regime(lam, fmean, diameter=0.005, table=mixed_table, scene="chute")
    cell = basalseis.infer_regime(lam, fmean, diameter=0.005, table=mixed_table, scene="shear_cell")
    assert chute.scene == "inclined_chute" and cell.scene == "shear_cell"
    assert factor(chute.inertial_number, 1.5e-2) < 1.3
    assert chute.regime == "transitional" and not chute.outside_table
    assert cell.inertial_number > 1.5 * 1.5e-2
    assert chute.to_dataset().attrs["scene"] == "inclined_chute"
    # the shear-cell estimate of a shear-cell run does not change when chutes join the table
    lam, fmean = seed_metrics(run(3e-3, 7))
    alone = basalseis.infer_regime(lam, fmean, diameter=0.005, table=mixed_table.isel(
        run=np.flatnonzero(mixed_table["scene"].values == "shear_cell")))
    mixed = basalseis.infer_regime(lam, fmean, diameter=0.005, table=mixed_table)
    assert mixed.inertial_number == alone.inertial_number


def test_a_chute_observation_outside_the_chute_rows_is_flagged(mixed_table):
    lam, fmean = seed_metrics(chute_run(0.3, 7))
    est = basalseis.infer_regime(lam, fmean, diameter=0.005, table=mixed_table, scene="inclined_chute")
    assert est.outside_table


@pytest.mark.parametrize("scene, match", [("funnel", "scene must be one of"),
                                          ("chute", r"shear_cell \(100 rows\)")])
def test_unknown_or_missing_scene_is_a_clear_error(table, scene, match):
    lam, fmean = seed_metrics(run(3e-3, 7))
    with pytest.raises(ValueError, match=match):
        basalseis.infer_regime(lam, fmean, diameter=0.005, table=table, scene=scene)


def test_phase_space_figure_draws_a_trend_per_scene(mixed_table):
    fig = plot.phase_space_table(mixed_table)
    labels = [line.get_label() for line in fig.axes[1].get_lines()]
    assert "trend, shear cell" in labels and "trend, inclined chute" in labels
    chute_trend = [line for line in fig.axes[1].get_lines() if line.get_label() == "trend, inclined chute"][0]
    xs = chute_trend.get_xdata()
    assert xs.min() == pytest.approx(CHUTE_I.min(), rel=0.3) and xs.max() == pytest.approx(CHUTE_I.max(), rel=0.3)


def _binned_rows(frequency, powers, duration, window_variance, per_decade=10):
    """A table-like Dataset of log-binned PSD rows (as build_table and from_trace bin them)."""
    k0 = int(regime_table._bin_index(np.array([frequency[1]]), per_decade)[0])
    k1 = int(regime_table._bin_index(np.array([frequency[-1]]), per_decade)[0]) + 1
    edges = regime_table._edges(k0, k1, per_decade)
    binned = [regime_table._bin_psd(frequency, p, k0, edges.size - 1, per_decade) for p in powers]
    m = len(powers)
    names = ("psd", "psd_bandwidth", "psd_frequency", "amplitude")
    data = {name: (("run", "frequency"), np.array([b[i] for b in binned])) for i, name in enumerate(names)}
    data.update(particle_timescale=("run", np.ones(m)), record_duration=("run", np.full(m, duration)),
                window_variance=("run", np.full(m, window_variance)))
    return xr.Dataset(data, coords={"frequency": np.sqrt(edges[:-1] * edges[1:]),
                                    "frequency_lower": ("frequency", edges[:-1]),
                                    "frequency_upper": ("frequency", edges[1:])})


@pytest.mark.parametrize("window, tolerance", [("hann", 0.1), ("boxcar", 0.05)])
@pytest.mark.parametrize("band", [(20.0, 117.0), (20.0, 60.0)])
def test_band_metric_sampling_errors_match_monte_carlo(window, tolerance, band):
    """band_metrics' first-order sampling errors of log10 Lambda and log10 f_mean against
    4000 records of coloured Gaussian noise (512 samples at 1 kHz, a Lorentzian slope,
    50 and 21 periodogram bins in the two bands), log-binned as the table and from_trace
    bin them. The empirical standard deviations carry 1/sqrt(2 * 4000) = 1.1 % noise.
    Measured: boxcar within 3 %; Hann 5-8 % high (the band's edge bins lose their
    correlated neighbours, and amplitudes correlate a little less than powers), hence
    the tolerances."""
    import scipy.signal

    rng = np.random.default_rng(1)
    n, fs, m = 512, 1000.0, 4000
    w = scipy.signal.get_window(window, n)
    f = np.arange(n // 2 + 1) * fs / n
    shape = np.sqrt(1.0 / (1.0 + (f / 80.0) ** 2))
    powers = [2.0 * np.abs(np.fft.rfft(w * np.fft.irfft(np.fft.rfft(rng.standard_normal(n)) * shape, n))) ** 2
              / (fs * np.dot(w, w)) for _ in range(m)]
    bm = regime_table.band_metrics(_binned_rows(f, powers, n / fs, regime_table.window_variance(w)), band)
    assert float(bm["fluctuation_error"].mean()) == pytest.approx(np.std(np.log10(bm["fluctuation"].values)),
                                                                   rel=tolerance)
    assert float(bm["mean_frequency_error"].mean()) == pytest.approx(np.std(np.log10(bm["mean_frequency"].values)),
                                                                      rel=tolerance)


def test_window_variance():
    import scipy.signal

    assert regime_table.window_variance(np.ones(256)) == pytest.approx(1.0)
    assert regime_table.window_variance(scipy.signal.get_window("hann", 256)) == pytest.approx(1 + 2 * (4 / 9 + 1 / 36))


def test_infer_regime_uncertainty_widens_the_interval(table):
    ds = run(3e-2, 7)
    lam, fm = seed_metrics(ds)
    sharp = basalseis.infer_regime(fluctuation=lam, mean_frequency=fm, diameter=0.005, table=table)
    blurred = basalseis.infer_regime(fluctuation=lam, mean_frequency=fm, diameter=0.005, table=table,
                                     uncertainty=(0.2, 0.1))
    assert blurred.interval[1] / blurred.interval[0] > 1.2 * sharp.interval[1] / sharp.interval[0]
    with pytest.raises(ValueError, match="uncertainty"):
        basalseis.infer_regime(fluctuation=lam, diameter=0.005, table=table, uncertainty=(-0.1, 0.0))
    with pytest.raises(ValueError, match="uncertainty"):
        basalseis.infer_regime(fluctuation=lam, diameter=0.005, table=table, uncertainty=0.1)
    with pytest.raises(ValueError, match="uncertainty"):
        basalseis.infer_regime(fluctuation=lam, diameter=0.005, table=table, uncertainty="large")
    # one error pair per observation, broadcast against an array of observations
    many = basalseis.infer_regime(fluctuation=[lam, lam], mean_frequency=fm, diameter=0.005, table=table,
                                  uncertainty=[(0.0, 0.0), (0.2, 0.1)])
    assert many.interval[0] == pytest.approx(sharp.interval) and many.interval[1] == pytest.approx(blurred.interval)


def test_from_trace_without_power_in_the_band_is_missing(table, green):
    """A flat (constant) trace: no power, so no metric: flagged missing, not an exception."""
    ds = run(3e-3, 7)
    st, inv = _trace(ds, green)
    st[0].data[:] = 0.0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", basalseis.analysis.upscale.UncorrelatedForcingWarning)
        est = inverse.from_trace(st, inv, green, ds.attrs["plate_area"], 0.005, band=(5.0, 100.0), table=table,
                                 normal_stress=P)
    assert est.missing and est.regime == "unknown"


# --------------------------------------------------------------------------
# No silent wrong answer (issue #27)
# --------------------------------------------------------------------------
@pytest.mark.parametrize("bad", [0.0, -0.01, float("nan")])
def test_an_unusable_lambda_is_flagged_not_dropped_silently(table, bad):
    """Lambda <= 0 or NaN with a valid f_mean: the estimate is f_mean's alone, flagged
    ``partial`` with a note naming Lambda, and equal to an f_mean-only call."""
    ds = run(1e-2, 3)
    lam, fmean = seed_metrics(ds)
    alone = basalseis.infer_regime(mean_frequency=fmean, diameter=0.005, table=table)
    est = basalseis.infer_regime(fluctuation=bad, mean_frequency=fmean, diameter=0.005, table=table)
    assert est.partial and not alone.partial and not est.missing
    assert any("unusable Lambda" in note and "f_mean alone" in note for note in est.notes)
    assert est.inertial_number == pytest.approx(alone.inertial_number, rel=1e-12)
    assert "partial" in str(est) and bool(est.to_dataset()["partial"].values[0])
    both = basalseis.infer_regime(fluctuation=[lam, bad], mean_frequency=[fmean, fmean], diameter=0.005,
                                  table=table)
    np.testing.assert_array_equal(both.partial, [False, True])


def test_from_trace_refuses_a_trace_resampled_away_from_its_inventory(table, green):
    """A 250 Hz trace resampled to 100 Hz, given with the 250 Hz inventory: the rates disagree."""
    ds = run(3e-3, 7)
    st, inv = _trace(ds, green)
    resampled = st.copy()
    resampled.resample(100.0)
    with pytest.raises(ValueError, match="sampled at 100 Hz but the inventory's channel says 250 Hz"):
        inverse.from_trace(resampled, inv, green, 1.0, 0.005, band=(5.0, 40.0), table=table)


# --------------------------------------------------------------------------
# Submerged rows: the inverse compares with the rows of the flow's fluid (issue #23)
# --------------------------------------------------------------------------
def _wet(ds, factor=0.3, viscosity=8.9e-4, density=1000.0):
    """A submerged 'run': the dry run's fluctuation scaled by ``factor`` (viscous damping)."""
    mean = float(ds["force_y"].mean())
    wet = ds.copy(deep=True)
    wet["force_y"] = mean + (ds["force_y"] - mean) * math.sqrt(factor)
    wet.attrs.update(fluid_viscosity=viscosity, fluid_density=density, global_stokes_number=10.0)
    return wet


@pytest.fixture(scope="module")
def wet_and_dry_table():
    dry = {f"d{i}": run(I, s) for i, (I, s) in enumerate((I, s) for I in TABLE_I[::2] for s in (0, 1))}
    wet = {f"w{i}": _wet(run(I, s)) for i, (I, s) in enumerate((I, s) for I in TABLE_I[::2] for s in (0, 1))}
    return regime_table.build_table({**dry, **wet}), regime_table.build_table(dry)


def test_a_dry_call_keeps_the_dry_rows_and_a_wet_call_takes_its_fluid(wet_and_dry_table):
    from basalseis import Fluid

    both, dry_only = wet_and_dry_table
    assert set(np.unique(both["fluid_viscosity"].values)) == {0.0, 8.9e-4}
    observed = _wet(run(3e-3, 9))  # where Lambda alone decides (it rises 0.45 decades per decade of I)
    lam, fmean = seed_metrics(observed)
    dry_call = basalseis.infer_regime(fluctuation=lam, diameter=0.005, table=both)
    reference = basalseis.infer_regime(fluctuation=lam, diameter=0.005, table=dry_only)
    assert dry_call.inertial_number == reference.inertial_number  # today's behaviour: the dry rows
    wet_call = basalseis.infer_regime(fluctuation=lam, diameter=0.005, table=both, fluid=Fluid())
    assert factor(wet_call.inertial_number, 3e-3) < 2.0
    # the wet rows hold 0.3 of the dry Lambda: read as dry, the same Lambda means an I about
    # 10^(log10(0.3) / 0.45) = 0.07 times lower
    assert dry_call.inertial_number < 0.3 * wet_call.inertial_number
    as_pair = basalseis.infer_regime(fluctuation=lam, diameter=0.005, table=both, fluid=(8.9e-4, 1000.0))
    assert as_pair.inertial_number == wet_call.inertial_number


def test_a_fluid_the_table_does_not_hold_is_refused(wet_and_dry_table):
    both, dry_only = wet_and_dry_table
    with pytest.raises(ValueError, match=r"fewer than two such rows.*dry \(26 rows\).*0.00089 Pa s"):
        basalseis.infer_regime(fluctuation=0.01, diameter=0.005, table=both, fluid={"viscosity": 1e-2,
                                                                                    "density": 1000.0})
    with pytest.raises(ValueError, match="fluid: viscosity and density must be finite and > 0"):
        basalseis.infer_regime(fluctuation=0.01, diameter=0.005, table=both, fluid=(0.0, 1000.0))
    with pytest.raises(TypeError, match="fluid must be None"):
        basalseis.infer_regime(fluctuation=0.01, diameter=0.005, table=both, fluid="water")
    with pytest.raises(ValueError, match="in a fluid of"):  # a table without fluid columns is all dry
        basalseis.infer_regime(fluctuation=0.01, diameter=0.005,
                               table=dry_only.drop_vars(["fluid_viscosity", "fluid_density"]),
                               fluid=(8.9e-4, 1000.0))


def test_fluctuation_error_of_white_noise():
    """Batch means of 8 segments: for white noise of N samples Lambda's relative error is
    sqrt(2 / N) (the sample variance of Gaussian noise); the mean over 12 runs of the
    estimate (each scattering ~1/sqrt(14) = 27 % from 7 degrees of freedom) lies within 15 %."""
    rng = np.random.default_rng(11)
    n = 2 ** 14
    runs = {}
    for k in range(12):
        ds = run(1e-2, 40 + k, n=n)
        ds["force_y"] = ("time", 1.0 + 0.05 * rng.standard_normal(n))
        runs[f"w{k}"] = ds
    table = regime_table.build_table(runs)
    assert table["fluctuation_error"].values.mean() == pytest.approx(math.sqrt(2 / n), rel=0.15)
