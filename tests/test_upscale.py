"""Tests of basalseis.analysis.upscale: area scaling of PSDs, field forces, plate-size effect.

Random records come from fixed seeds; sampling tolerances are set at four
or more standard deviations of the estimator, as worked out next to each.
"""
import math
import warnings

import numpy as np
import pytest
import scipy.signal
import xarray as xr

from basalseis.analysis import spectra, upscale
from basalseis.analysis.upscale import UncorrelatedForcingWarning

FS = 1000.0  # Hz
PLATE = 0.04  # m^2, the seed's (40 d)^2 plate for 5 mm grains


def ar1(n, a, rng, size=None):
    """Unit-variance AR(1) records (exact discretised OU), time on the last axis."""
    shape = (n,) if size is None else (size, n)
    noise = rng.normal(0.0, math.sqrt(1 - a * a), shape)
    zi = a * rng.normal(size=shape[:-1] + (1,))
    x, _ = scipy.signal.lfilter([1.0], [1.0, -a], noise, axis=-1, zi=zi)
    return x


def make_run(force_y, tiles=None, sampling_rate=FS, plate_area=PLATE, **attrs):
    """Run Dataset by the project's convention; tiles: (time, tile_x, tile_z) of force_y."""
    force_y = np.asarray(force_y, dtype=float)
    n = force_y.size
    variables = {
        name: ("time", values, {"units": "N", "long_name": f"basal force, {name[-1]} component"})
        for name, values in (("force_x", 0.4 * force_y), ("force_y", force_y), ("force_z", 0.0 * force_y))
    }
    if tiles is not None:
        full = np.stack([0.4 * tiles, tiles, 0.0 * tiles], axis=1)  # (time, component, tile_x, tile_z)
        variables["force_tiles"] = (("time", "component", "tile_x", "tile_z"), full,
                                    {"units": "N", "long_name": "basal force on each tile"})
    return xr.Dataset(
        variables,
        coords={"time": ("time", np.arange(n) / sampling_rate, {"units": "s", "long_name": "time"}),
                "component": ["x", "y", "z"]},
        attrs={"sampling_rate": sampling_rate, "plate_area": plate_area, "diameter": 5e-3, **attrs},
    )


def band_power(x, edges, nperseg=512):
    """Welch power (N^2) of a record in frequency bands [edges[i], edges[i+1])."""
    f, p = spectra.psd(x, FS, method="welch", segment_duration=nperseg / FS)
    df = f[1] - f[0]
    return np.array([p[(f >= lo) & (f < hi)].sum() * df for lo, hi in zip(edges[:-1], edges[1:])])


EDGES = np.array([1.0, 30.0, 100.0, 250.0, 500.0])  # Hz, four bands for PSD comparisons


# --------------------------------------------------------------------------
# Summing independent records, and scale_psd
# --------------------------------------------------------------------------
def test_sum_of_independent_records_scales_psd_by_m():
    m, n = 8, 2**15
    records = 30.0 + ar1(n, 0.8, np.random.default_rng(10), size=m)
    summed = records.sum(axis=0)
    f, p_sum = spectra.psd(summed, FS, method="welch", segment_duration=0.256)
    p_each = np.mean([spectra.psd(r, FS, method="welch", segment_duration=0.256)[1] for r in records], axis=0)
    scaled = upscale.scale_psd(p_each, PLATE, m * PLATE)
    np.testing.assert_array_equal(scaled, m * p_each)  # Eq. P_sc is exactly this product
    # Welch with 255 half-overlapping Hann segments: each bin of p_sum has a
    # relative std of about 1/sqrt(0.7 * 255) = 7 %; over the 129 bins the
    # integrated power is good to ~0.7 %, and the single-record average adds
    # ~0.25 %: 3 % is > 4 sigma. Per log band (>= 8 bins) 10 % is > 4 sigma.
    df = f[1] - f[0]
    assert p_sum[1:].sum() * df == pytest.approx(scaled[1:].sum() * df, rel=0.03)
    for lo, hi in zip(EDGES[:-1], EDGES[1:]):
        band = (f >= lo) & (f < hi)
        assert p_sum[band].sum() == pytest.approx(scaled[band].sum(), rel=0.10)


def test_scale_psd_dataarray_and_warning():
    p = xr.DataArray(np.ones(5), dims="frequency", attrs={"units": "N^2/Hz", "long_name": "psd",
                                                          "inertial_number": 0.5})
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # I = 0.5, above every plate measured: no warning
        out = upscale.scale_psd(p, 0.04, 4.0)
    np.testing.assert_array_equal(out.values, 100.0 * np.ones(5))
    assert out.attrs["units"] == "N^2/Hz" and out.attrs["footprint_area"] == 4.0
    assert out.attrs["uncorrelated_forcing_assumption"] == "unmeasured"
    with pytest.warns(UncorrelatedForcingWarning, match="below the seed's 0.1"):
        out = upscale.scale_psd(p.assign_attrs(inertial_number=1e-3), 0.04, 4.0)
    assert out.attrs["uncorrelated_forcing_assumption"] == "violated"
    with pytest.warns(UncorrelatedForcingWarning):
        upscale.scale_psd(np.ones(3), 0.04, 4.0, inertial_number=0.05)
    assert issubclass(UncorrelatedForcingWarning, UserWarning)


def test_the_warning_covers_every_measured_inertial_number_and_says_by_how_much():
    """The 40 d plates at I = 0.08-0.21 measure P_sc failing above the seed's 0.1 (docs/validation/upscaling.md)."""
    top = upscale.CORRELATED_UP_TO_INERTIAL_NUMBER
    assert top == 0.26 and upscale.SEED_CORRELATED_BELOW_INERTIAL_NUMBER == 0.1
    with pytest.warns(UncorrelatedForcingWarning) as caught:
        status = upscale.forcing_assumption(0.21, area_ratio=100.0)
    text = str(caught[0].message)
    assert status == "violated" and "above the seed's 0.1" in text
    assert "4-16x" in text and "100x the plate" in text and "upscaling.md" in text
    with pytest.warns(UncorrelatedForcingWarning):
        assert upscale.forcing_assumption(top) == "violated"
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert upscale.forcing_assumption(top * 1.001) == "unmeasured"
        assert upscale.forcing_assumption(None) == "unchecked"
    assert upscale.assumption_status(0.0999) == upscale.assumption_status(0.2) == "violated"
    with pytest.raises(ValueError, match="inertial_number"):
        upscale.assumption_status(-1.0)
    with pytest.warns(DeprecationWarning, match="SEED_CORRELATED_BELOW_INERTIAL_NUMBER"):
        assert upscale.CORRELATED_BELOW_INERTIAL_NUMBER == 0.1


# --------------------------------------------------------------------------
# field_force
# --------------------------------------------------------------------------
def test_field_force_sum_method():
    n, m = 2**18, 16
    plate = 50.0 + 2.0 * ar1(n, 0.5, np.random.default_rng(11))
    ds = make_run(plate, inertial_number=0.3)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # I = 0.3, above every plate measured: no warning
        field = upscale.field_force(ds, m * PLATE, seed=1, duration=n / FS / m)
    assert field.attrs["method"] == "sum" and field.attrs["n_realisations"] == m
    assert field.attrs["units"] == "N" and field.attrs["long_name"]
    assert field.attrs["footprint_area"] == m * PLATE and field.attrs["plate_area"] == PLATE
    assert field.attrs["uncorrelated_forcing_assumption"] == "unmeasured"
    assert field.sizes["time"] == n // m and field["time"].attrs["units"] == "s"
    # Mean scales exactly with area (each summed segment is de-meaned): rounding only.
    assert float(field.mean()) == pytest.approx(m * plate.mean(), rel=1e-12)
    # Fluctuation PSD vs the scaled plate PSD, band by band. The field record
    # has 16384 samples: Welch (512-sample segments, 63 of them) leaves each
    # of the four bands (>= 14 bins) with relative std below 4 %; the plate
    # estimate (1023 segments) adds < 1 %. 15 % is > 4 sigma.
    expected = upscale.scale_psd(band_power(plate, EDGES), PLATE, m * PLATE)
    np.testing.assert_allclose(band_power(field.values, EDGES), expected, rtol=0.15)
    # Same seed, same bits; a different seed draws other segments only when
    # the pool is larger than needed, so it is the same field here (all 16 used).
    again = upscale.field_force(ds, m * PLATE, seed=1, duration=n / FS / m)
    np.testing.assert_array_equal(again.values, field.values)


def test_field_force_sum_non_integer_ratio_and_several_runs():
    rng = np.random.default_rng(12)
    runs = [make_run(20.0 + ar1(4096, 0.3, rng)) for _ in range(12)]
    field = upscale.field_force(runs, 10.5 * PLATE, seed=3)
    assert field.attrs["method"] == "sum" and field.attrs["n_realisations"] == 11
    assert float(field.mean()) == pytest.approx(10.5 * 20.0, rel=0.01)  # plate mean 20 N to ~0.1 %
    # ceil(10.5) = 11 records, rescaled by sqrt(10.5/11): fluctuation variance
    # 10.5 x unit variance. 11 records of 4096 samples of an AR(1) with
    # a = 0.3: the variance estimate has relative std ~ sqrt(2 (1 + a^2) /
    # (1 - a^2) / 4096) = 2.4 %; 12 % is 5 sigma.
    assert float(field.var()) == pytest.approx(10.5, rel=0.12)
    other = upscale.field_force(runs, 10.5 * PLATE, seed=4)
    assert not np.array_equal(other.values, field.values)  # 11 of 12 runs: seeds differ


def test_field_force_synthesis_matches_scaled_psd_exactly():
    n, m = 4096, 100.0
    plate = 80.0 + 5.0 * ar1(n, 0.9, np.random.default_rng(13))
    ds = make_run(plate)
    field = upscale.field_force(ds, m * PLATE, seed=2)  # one run, M = 100: not enough segments
    assert field.attrs["method"] == "synthesis"
    assert field.attrs["uncorrelated_forcing_assumption"] == "unchecked"
    assert float(field.mean()) == pytest.approx(m * plate.mean(), rel=1e-12)
    # Random-phase synthesis with fixed amplitudes: the periodogram of the
    # field is M x the plate periodogram, exactly up to FFT rounding (~1e-13
    # relative to the largest bin).
    _, p_field = spectra.psd(field.values, FS)
    _, p_plate = spectra.psd(plate, FS)
    np.testing.assert_allclose(p_field[1:], m * p_plate[1:], rtol=1e-8, atol=1e-12 * m * p_plate.max())
    # A shorter field record: the target is the Bartlett average over the 8
    # segments, again reproduced exactly.
    short = upscale.field_force(ds, m * PLATE, seed=2, duration=n / FS / 8, method="synthesis")
    segments = plate.reshape(8, -1)
    bartlett = np.mean([spectra.psd(s, FS)[1] for s in segments], axis=0)
    _, p_short = spectra.psd(short.values, FS)
    np.testing.assert_allclose(p_short[1:], m * bartlett[1:], rtol=1e-8, atol=1e-12 * m * bartlett.max())
    assert short.attrs["n_realisations"] == 8
    # Deterministic in the seed; other seeds give other phases.
    np.testing.assert_array_equal(upscale.field_force(ds, m * PLATE, seed=2).values, field.values)
    assert not np.allclose(upscale.field_force(ds, m * PLATE, seed=5).values, field.values)


def test_field_force_synthesis_odd_length_and_downscaling():
    plate = 10.0 + ar1(1001, 0.5, np.random.default_rng(14))
    field = upscale.field_force(make_run(plate), 0.25 * PLATE, method="synthesis")
    _, p_field = spectra.psd(field.values, FS)
    _, p_plate = spectra.psd(plate, FS)
    # Odd length (no Nyquist bin) and M = 1/4; exact as above.
    np.testing.assert_allclose(p_field[1:], 0.25 * p_plate[1:], rtol=1e-8, atol=1e-12 * p_plate.max())
    assert float(field.mean()) == pytest.approx(0.25 * plate.mean(), rel=1e-12)


def test_field_force_warns_on_low_inertial_number():
    ds = make_run(10.0 + ar1(2048, 0.5, np.random.default_rng(15)), inertial_number=1e-2)
    with pytest.warns(UncorrelatedForcingWarning, match="inertial_number"):
        field = upscale.field_force(ds, 4 * PLATE)
    assert field.attrs["uncorrelated_forcing_assumption"] == "violated"


# --------------------------------------------------------------------------
# plate_size_effect
# --------------------------------------------------------------------------
def test_plate_size_effect_tones():
    # 2 x 2 tiles, each a tone (whole cycles) of its own frequency and
    # amplitude on a mean: one-tile plates have f_mean at their tone, the
    # whole plate the amplitude-weighted mean of the four (Eq. FMEAN).
    n = 2000
    t = np.arange(n) / FS
    freqs = np.array([[20.0, 60.0], [150.0, 300.0]])
    amps = np.array([[4.0, 1.0], [2.0, 1.0]])
    tiles = 5.0 + amps * np.sin(2 * np.pi * freqs * t[:, None, None])
    ds = make_run(tiles.sum(axis=(1, 2)), tiles=tiles)
    out = upscale.plate_size_effect(ds)
    assert out.sizes["plate_size"] == 2
    np.testing.assert_allclose(out["area"].values, [PLATE / 4, PLATE], rtol=1e-15)
    np.testing.assert_array_equal(out["n_plates"].values, [4, 1])
    # Exact to FFT rounding (all power in single bins).
    assert out["mean_frequency"].values[0] == pytest.approx(freqs.mean(), rel=1e-9)
    assert out["mean_frequency"].values[1] == pytest.approx((amps * freqs).sum() / amps.sum(), rel=1e-9)
    assert out["mean_frequency_std"].values[0] == pytest.approx(freqs.std(), rel=1e-9)
    np.testing.assert_allclose(out["scaled_mean_frequency"].values,
                               out["mean_frequency"].values * out["area"].values / PLATE, rtol=1e-15)
    for name in ("mean_frequency", "fluctuation", "area"):
        assert out[name].attrs["units"] and out[name].attrs["long_name"]
    assert out.attrs["uncorrelated_forcing_assumption"] == "unchecked"


def test_plate_size_effect_uncorrelated_tiles():
    # 4 x 4 independent, identical tiles: f_mean is the same for every plate
    # size and Lambda falls as 1/area (k tiles: k sigma^2 / (k mu)^2).
    n = 2**14
    rng = np.random.default_rng(16)
    tiles = 3.0 + ar1(n, 0.6, rng, size=16).T.reshape(n, 4, 4)
    ds = make_run(tiles.sum(axis=(1, 2)), tiles=tiles, inertial_number=0.01)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # nothing is upscaled: recorded, not warned
        out = upscale.plate_size_effect(ds, fmin=0.0)
    assert out.attrs["uncorrelated_forcing_assumption"] == "violated"
    np.testing.assert_array_equal(out["tiles_x"].values, [1, 2, 3, 4])
    np.testing.assert_array_equal(out["n_plates"].values, [16, 4, 1, 1])
    lam_area = out["fluctuation"].values * out["area"].values
    # Variance of each block estimated from 16384 correlated samples
    # (a = 0.6): relative std sqrt(2 (1 + a^2)/(1 - a^2)/n) = 2.2 % for one
    # block, less where blocks are averaged; 12 % is > 5 sigma.
    np.testing.assert_allclose(lam_area, lam_area[0], rtol=0.12)
    # f_mean of sums of independent identical AR(1) tiles: the same shape, so
    # the same f_mean; amplitude-weighted averages over 8192 bins scatter by
    # well under 1 %; 3 %.
    np.testing.assert_allclose(out["mean_frequency"].values, out["mean_frequency"].values[0], rtol=0.03)


# --------------------------------------------------------------------------
# Bad input
# --------------------------------------------------------------------------
RUN = make_run(10.0 + np.random.default_rng(17).normal(size=256),
               tiles=2.5 + np.random.default_rng(18).normal(size=(256, 2, 2)))


@pytest.mark.parametrize(
    "call, error, match",
    [
        (lambda: upscale.scale_psd(np.ones(3), -1.0, 4.0), ValueError, "plate_area"),
        (lambda: upscale.scale_psd(np.ones(3), 0.04, 0.0), ValueError, "footprint_area"),
        (lambda: upscale.scale_psd(np.ones(3), 0.04, float("nan")), ValueError, "footprint_area"),
        (lambda: upscale.scale_psd(np.ones(3), "0.04", 4.0), TypeError, "plate_area"),
        (lambda: upscale.scale_psd(np.array(["a"]), 0.04, 4.0), TypeError, "power"),
        (lambda: upscale.field_force(RUN, -4.0), ValueError, "footprint_area"),
        (lambda: upscale.field_force(RUN, 4.0, duration=10.0), ValueError, "duration"),
        (lambda: upscale.field_force(RUN, 4.0, duration=-1.0), ValueError, "duration"),
        (lambda: upscale.field_force(RUN, 4.0, method="sum"), ValueError, "method='sum'"),
        (lambda: upscale.field_force(RUN, 4.0, method="magic"), ValueError, "method"),
        (lambda: upscale.field_force(RUN, 4.0, component="force_w"), ValueError, "component"),
        (lambda: upscale.field_force(np.ones(10), 4.0), TypeError, "ds"),
        (lambda: upscale.field_force(RUN.assign_attrs(sampling_rate=-1.0), 4.0), ValueError, "sampling_rate"),
        (lambda: upscale.field_force([RUN, RUN.assign_attrs(plate_area=1.0)], 4.0), ValueError, "plate_area"),
        (lambda: upscale.field_force(RUN.assign_attrs(inertial_number=-1.0), 4.0), ValueError, "inertial_number"),
        (lambda: upscale.plate_size_effect(RUN.drop_vars("force_tiles")), ValueError, "force_tiles"),
        (lambda: upscale.plate_size_effect(RUN, block_shapes=[(3, 1)]), ValueError, "block_shapes"),
        (lambda: upscale.plate_size_effect(RUN, component="w"), ValueError, "component"),
        (lambda: upscale.plate_size_effect(RUN, fmin=1e4), ValueError, "fmin"),
        (lambda: upscale.plate_size_effect(RUN["force_y"]), TypeError, "ds"),
    ],
)
def test_bad_input(call, error, match):
    with pytest.raises(error, match=match):
        call()


def test_missing_attrs_are_named():
    bare = RUN.copy()
    bare.attrs = {}
    with pytest.raises(ValueError, match="plate_area|sampling_rate"):
        upscale.field_force(bare, 4.0)
    with pytest.raises(ValueError, match="sampling_rate"):
        upscale.plate_size_effect(bare)


def test_a_footprint_smaller_than_the_plate_warns():
    """P_sc below the plate's own area is an extrapolation no run measures (issue #27)."""
    with pytest.warns(UserWarning, match="smaller than the plate"):
        out = upscale.scale_psd(np.ones(4), plate_area=1e-2, footprint_area=1e-3, inertial_number=0.5)
    np.testing.assert_allclose(out, 0.1)
    with warnings.catch_warnings():
        warnings.simplefilter("error", UserWarning)
        upscale.scale_psd(np.ones(4), plate_area=1e-2, footprint_area=1.0, inertial_number=0.5)


# --------------------------------------------------------------------------
# Spatial coherence of tiles (issue #24): tile_coherence, fit_coherence, footprint_psd
# --------------------------------------------------------------------------
D = 5e-3  # m, grain diameter of make_run


def tile_run(tiles, size=(8, 8)):
    """Run Dataset of tiles (time, tile_x, tile_z) on a plate of ``size`` diameters (2 d tiles for 4 x 4)."""
    nx, nz = tiles.shape[1:]
    run = make_run(tiles.sum(axis=(1, 2)), tiles=tiles, plate_area=size[0] * size[1] * D * D)
    return run.assign_attrs(size=np.array(size), tiles=np.array([nx, nz]))


def correlated_tiles(n, nx, nz, correlation, rng):
    """White tile records whose tile-to-tile correlation matrix is ``correlation`` (N x N, Cholesky)."""
    chol = np.linalg.cholesky(correlation)
    return (chol @ rng.normal(size=(nx * nz, n))).T.reshape(n, nx, nz)


def exponential_correlation(nx, nz, lx, lz):
    """exp(-|dx|/lx - |dz|/lz) between the tiles of an open nx x nz plate (lengths in tiles)."""
    ix, iz = np.meshgrid(np.arange(nx), np.arange(nz), indexing="ij")
    ix, iz = ix.ravel(), iz.ravel()
    return np.exp(-np.abs(ix[:, None] - ix[None, :]) / lx - np.abs(iz[:, None] - iz[None, :]) / lz)


def _reference_csd(tiles, pairs, fs, nperseg, blocks):
    """scipy.signal.csd of each tile pair (first, second), per block, mean over blocks and pairs:
    Re part, 0 Hz dropped (what tile_coherence's cross_spectral_density holds)."""
    n = tiles.shape[0] // blocks * blocks
    x = tiles[:n].reshape(blocks, n // blocks, *tiles.shape[1:])
    out = []
    for (ia, ja), (ib, jb) in pairs:
        f, c = scipy.signal.csd(x[:, :, ia, ja], x[:, :, ib, jb], fs=fs, window="hann", nperseg=nperseg,
                                noverlap=nperseg // 2, detrend="constant", axis=-1)
        out.append(c.real.mean(axis=0)[f > 0])
    return np.mean(out, axis=0)


@pytest.mark.parametrize("periodic", [True, False])
def test_tile_cross_spectra_are_scipys_csd_of_each_pair(periodic):
    """tile_coherence takes each tile's segment spectra once and multiplies them pair by
    pair: its mean cross-spectral density at a separation, and the tile PSD, equal
    scipy.signal.csd / welch of every pair at that separation, per block, to round-off
    (1e-10 relative: the two differ only in the order of the operations)."""
    n, nx, nz = 4096, 4, 3
    rng = np.random.default_rng(41)
    tiles = 5.0 + correlated_tiles(n, nx, nz, exponential_correlation(nx, nz, 1.5, 0.8), rng)
    run = tile_run(tiles, size=(8, 6))
    coh = upscale.tile_coherence(run, segment_duration=256 / FS, blocks=4, periodic=periodic)
    cells = [(i, j) for i in range(nx) for j in range(nz)]
    if periodic:  # separation (1, 1): offsets (+1, +1) and (+1, -1), minimum image
        pairs = [((i, j), ((i + 1) % nx, (j + dz) % nz)) for i, j in cells for dz in (1, -1)]
    else:
        pairs = [((i, j), (i + 1, j + dz)) for i, j in cells for dz in (1, -1)
                 if i + 1 < nx and 0 <= j + dz < nz]
    expected = _reference_csd(tiles, pairs, FS, 256, 4)
    got = coh["cross_spectral_density"].values[1, 1]
    np.testing.assert_allclose(got, expected, rtol=1e-10, atol=1e-10 * np.abs(expected).max())
    auto = _reference_csd(tiles, [(c, c) for c in cells], FS, 256, 4)
    np.testing.assert_allclose(coh["tile_psd"].values, auto, rtol=1e-10)


def test_independent_tiles_have_zero_real_coherence_and_gamma2_bias_one_over_k():
    n, nper = 2**14, 256
    tiles = 7.0 + np.random.default_rng(30).normal(size=(n, 4, 4))
    coh = upscale.tile_coherence(tile_run(tiles), segment_duration=nper / FS, overlap=0.0)
    k = coh.attrs["n_segments"]
    assert k == n // nper == 64  # 8 blocks of 8 non-overlapping segments: exactly the record's
    assert coh.attrs["periodic"] == 1  # the whole plate: minimum image
    assert coh.sizes == {"separation_x": 3, "separation_z": 3, "frequency": nper // 2}
    np.testing.assert_allclose(coh["separation_x"].values, [0.0, 0.01, 0.02])  # 2 d tiles of 5 mm
    np.testing.assert_allclose(coh["separation_x_diameters"].values, [0.0, 2.0, 4.0])
    # 16 tiles: 16 self pairs, 120 distinct pairs; the half-period separation 2 holds half as many
    np.testing.assert_array_equal(coh["n_pairs"].values, [[16, 16, 8], [16, 32, 16], [8, 16, 8]])
    assert coh["n_pairs"].values.sum() - 16 == 120
    np.testing.assert_allclose(coh["coherence"].values[0, 0], 1.0, rtol=1e-12)
    inner = slice(0, -1)  # the Nyquist bin is real-valued: its gamma^2 is not the complex-Gaussian one
    off = np.ones((3, 3), bool)
    off[0, 0] = False
    rho = coh["coherence"].values[off][:, inner]
    err = coh["coherence_error"].values[off][:, inner]
    gamma2 = coh["magnitude_squared_coherence"].values[off][:, inner]
    # gamma^2 of independent series from K independent Hann segments has
    # expectation exactly 1/K (Bendat & Piersol, Random Data, ch. 9); each value scatters by
    # ~1/K, the mean over 127 bins x 8 separations (each a mean over >= 8 pairs)
    # by < 2 %: 8 % is > 4 sigma.
    assert gamma2.mean() == pytest.approx(1.0 / k, rel=0.08)
    # rho is unbiased: its mean over the 1016 (bin, separation) values lies
    # within 4 standard errors of 0 (neighbouring bins of a Hann window are
    # correlated: half as many independent values) ...
    assert abs(rho.mean()) < 4 * math.sqrt((err**2).mean() / (rho.size / 2))
    # ... and the error says how far it scatters: mean rho^2 / mean err^2 = 1
    # in expectation; over ~1000 values each mean is good to ~5 %, the ratio
    # to ~7 %: [0.75, 1.33] is > 4 sigma either way.
    assert 0.75 < (rho**2).mean() / (err**2).mean() < 1.33
    for name in ("coherence", "coherence_error", "magnitude_squared_coherence", "cross_spectral_density",
                 "tile_psd", "n_pairs"):
        assert coh[name].attrs["units"] and coh[name].attrs["long_name"]


def test_common_component_gives_its_variance_fraction():
    # F_i = sqrt(phi) g + sqrt(1 - phi) e_i, all white: rho = phi at every
    # separation and frequency, gamma^2 = phi^2 (+ bias (1 - phi^2)^2 / K).
    n, phi = 2**15, 0.3
    rng = np.random.default_rng(31)
    tiles = 4.0 + math.sqrt(phi) * rng.normal(size=(n, 1, 1)) + math.sqrt(1 - phi) * rng.normal(size=(n, 4, 4))
    coh = upscale.tile_coherence(tile_run(tiles), segment_duration=0.256)
    rho = coh["coherence"].values
    # per separation, the mean over 128 bins of a Welch estimate from ~2 x 128
    # segments: std of one bin ~ (1 - phi^2)/sqrt(2 K_eff) ~ 0.04, of the mean
    # over bins ~ 0.004, less over pairs (0.002 over seeds); 0.01 is > 4 sigma.
    np.testing.assert_allclose(rho[1:, :].mean(axis=-1), phi, atol=0.01)
    np.testing.assert_allclose(rho[0, 1:].mean(axis=-1), phi, atol=0.01)
    # gamma^2 = phi^2 plus its bias ~ (1 - phi^2)^2 / K_eff ~ 0.004 (K_eff ~ 200)
    gamma2 = coh["magnitude_squared_coherence"].values[1, 1].mean()
    assert gamma2 == pytest.approx(phi**2 + 0.004, abs=0.004)


def test_whole_periodic_plate_psd_is_the_sum_over_pairs_exactly():
    # The real coherence adds up: with non-overlapping segments that fill the
    # blocks exactly, S_tile * sum over all pairs of rho is the Welch PSD of
    # the summed force, to rounding, for tiles of unequal power and a
    # correlation that depends on separation.
    n, nper = 2**13, 128
    rng = np.random.default_rng(32)
    corr = exponential_correlation(4, 4, 1.2, 0.6)
    tiles = correlated_tiles(n, 4, 4, corr, rng) * np.linspace(0.5, 2.0, 16).reshape(1, 4, 4)
    tiles += 0.5 * rng.normal(size=(n, 1, 1))
    ds = tile_run(tiles)
    coh = upscale.tile_coherence(ds, segment_duration=nper / FS, overlap=0.0, blocks=8)
    f, p_plate = scipy.signal.welch(tiles.sum(axis=(1, 2)), fs=FS, nperseg=nper, noverlap=0)
    out = upscale.footprint_psd(coh, ds.attrs["plate_area"], lid=True, periodic=True)
    np.testing.assert_allclose(out["power"].values, p_plate[1:], rtol=1e-9)
    assert out.attrs["extrapolation"] == pytest.approx(1.0)


def test_exponential_correlation_recovers_the_lengths():
    # Open 6 x 6 plate (a sub-selection of an 8 x 8 cell's tiles, so not
    # periodic) with rho = exp(-|dx|/l_x - |dz|/l_z), l_x = 1.5 tiles
    # (3 d), l_z = 0.75 tiles (1.5 d), at every frequency.
    n = 2**15
    rng = np.random.default_rng(33)
    tiles = 2.0 + correlated_tiles(n, 6, 6, exponential_correlation(6, 6, 1.5, 0.75), rng)
    full = np.concatenate([tiles, rng.normal(size=(n, 2, 6))], axis=1)
    full = np.concatenate([full, rng.normal(size=(n, 8, 2))], axis=2)
    ds = tile_run(full, size=(16, 16)).isel(tile_x=slice(0, 6), tile_z=slice(0, 6))
    coh = upscale.tile_coherence(ds, segment_duration=0.128)
    assert coh.attrs["periodic"] == 0
    assert coh.sizes["separation_x"] == 6 and coh["separation_x_diameters"].values[-1] == pytest.approx(10.0)
    model = upscale.fit_coherence(coh, bins_per_decade=1, fmin=10.0, fmax=500.0)
    # rho at a separation, band-averaged over ~60-450 bins from ~500 segments,
    # scatters by < 0.005; the fitted lengths (in tiles) then by ~1-2 %
    # (checked over seeds): 8 % is > 4 sigma; c and a to 0.03.
    np.testing.assert_allclose(model["correlation_length_x_diameters"].values[1:], 3.0, rtol=0.08)
    np.testing.assert_allclose(model["correlation_length_z_diameters"].values[1:], 1.5, rtol=0.08)
    np.testing.assert_allclose(model["plate_coherence"].values[1:], 0.0, atol=0.03)
    np.testing.assert_allclose(model["bed_coherence"].values[1:], 1.0, atol=0.03)
    assert model["correlation_length_x"].attrs["units"] == "m"


def test_footprint_model_sum_equals_the_naive_double_sum():
    # measured=False: the closed form N + a (G_x G_z - N) + c (N^2 - N) against
    # an explicit sum over every pair of tiles of a 7 x 3 footprint.
    tiles = np.random.default_rng(34).normal(size=(2048, 4, 4))
    coh = upscale.tile_coherence(tile_run(tiles), segment_duration=0.256)
    c, a, lx, lz = 0.05, 0.4, 1.7, 0.6  # lengths in tiles of 0.01 m
    model = xr.Dataset(
        {"plate_coherence": ("frequency", [c, c]), "bed_coherence": ("frequency", [a, a]),
         "correlation_length_x": ("frequency", [lx * 0.01] * 2),
         "correlation_length_z": ("frequency", [lz * 0.01] * 2)},
        coords={"frequency": [1.0, 1000.0]})
    area, aspect = 21 * 1e-4, 7 / 3
    for lid in (False, True):
        out = upscale.footprint_psd(coh, area, model=model, lid=lid, measured=False, aspect=aspect)
        assert out.attrs["tiles_x"] == pytest.approx(7) and out.attrs["tiles_z"] == pytest.approx(3)
        total = 0.0
        for i in np.ndindex(7, 3):
            for j in np.ndindex(7, 3):
                dx, dz = abs(i[0] - j[0]), abs(i[1] - j[1])
                total += 1.0 if (dx, dz) == (0, 0) else (c if lid else 0.0) + a * math.exp(-dx / lx - dz / lz)
        np.testing.assert_allclose(out["power"].values, coh["tile_psd"].values * total, rtol=1e-12)
        np.testing.assert_allclose(out["correlation_area"].values, total / 21 * 1e-4, rtol=1e-12)
        np.testing.assert_allclose(out["correlation_area_grains"].values, total / 21 * 4, rtol=1e-12)
    # Far beyond l: A_c -> A_tile [1 - a + a coth(1/2l_x) coth(1/2l_z)],
    # the finite-size correction ~ 2 l / n ~ 1e-3 at 1e6 tiles.
    big = upscale.footprint_psd(coh, 1e6 * 1e-4, model=model, measured=False)
    limit = 1e-4 * (1 - a + a / math.tanh(0.5 / lx) / math.tanh(0.5 / lz))
    np.testing.assert_allclose(big["correlation_area"].values, limit, rtol=5e-3)
    unc = upscale.footprint_psd(coh, 1e6 * 1e-4, method="uncorrelated")
    np.testing.assert_allclose(unc["power"].values, 1e6 * coh["tile_psd"].values, rtol=1e-12)  # Eq. P_sc
    np.testing.assert_allclose(unc["correlation_area"].values, 1e-4, rtol=1e-12)


def test_periodic_plate_model_sum_equals_the_naive_double_sum():
    # periodic=True, measured=False: every ordered pair of a 5 x 4 periodic
    # plate, at its minimum-image separation, with the exponential summed over
    # the images -1, 0, +1 of that plate.
    tiles = np.random.default_rng(38).normal(size=(2048, 4, 4))
    coh = upscale.tile_coherence(tile_run(tiles), segment_duration=0.256)
    c, a, lx, lz = -0.02, 0.5, 1.3, 0.9
    model = xr.Dataset(
        {"plate_coherence": ("frequency", [c]), "bed_coherence": ("frequency", [a]),
         "correlation_length_x": ("frequency", [lx * 0.01]), "correlation_length_z": ("frequency", [lz * 0.01])},
        coords={"frequency": [100.0]})

    def images(k, n, length):
        return sum(math.exp(-abs(k + m * n) / length) for m in (-1, 0, 1))

    total = 0.0
    for i in np.ndindex(5, 4):
        for j in np.ndindex(5, 4):
            kx, kz = (j[0] - i[0]) % 5, (j[1] - i[1]) % 4
            sx, sz = min(kx, 5 - kx), min(kz, 4 - kz)
            total += 1.0 if (sx, sz) == (0, 0) else c + a * images(sx, 5, lx) * images(sz, 4, lz)
    out = upscale.footprint_psd(coh, 20e-4, model=model, lid=True, measured=False, aspect=5 / 4, periodic=True)
    np.testing.assert_allclose(out["power"].values, coh["tile_psd"].values * total, rtol=1e-12)


def test_a_field_footprint_drops_the_plate_wide_part():
    # A common component of fraction 0.3 (what a rigid lid imposes): with the
    # lid kept, a 4 m^2 footprint of 4e4 tiles has A_c = A_tile (1 + 0.3 (N - 1));
    # without it (a free surface) A_c = A_tile, the tiles being otherwise
    # independent.
    n, phi = 2**15, 0.3
    rng = np.random.default_rng(60)
    tiles = 4.0 + math.sqrt(phi) * rng.normal(size=(n, 1, 1)) + math.sqrt(1 - phi) * rng.normal(size=(n, 4, 4))
    coh = upscale.tile_coherence(tile_run(tiles), segment_duration=0.128)
    model = upscale.fit_coherence(coh)
    lid = upscale.footprint_psd(coh, 4.0, model=model, lid=True)
    field = upscale.footprint_psd(coh, 4.0, model=model)
    assert field.attrs["extrapolation"] == pytest.approx(4.0 / (16 * 1e-4))  # over the 8 d plate
    # c is fitted to +-0.01 per band (0.29-0.31 over seeds): 4 % on the lid case.
    assert lid["correlation_area"].values.mean() / 1e-4 / (1 + phi * (4e4 - 1)) == pytest.approx(1.0, rel=0.04)
    # The bed amplitude a >= 0 is fitted to noise (up to a few 0.01 with
    # l <= 2 tiles), which biases A_c up: 1.01-1.03 A_tile over seeds; 15 %.
    assert 1.0 <= field["correlation_area"].values.mean() / 1e-4 < 1.15
    np.testing.assert_allclose(field["correlation_area_grains"].values, field["correlation_area"].values / D**2)

def test_sub_plate_predicts_the_whole_plate_of_a_common_component():
    # A plate-wide component (as a rigid lid imposes) of fraction 0.2 plus an
    # exponential bed part: the 4 x 4 corner of an 8 x 8 periodic cell
    # predicts the whole cell's PSD through the model (lid=True).
    n = 2**15
    rng = np.random.default_rng(35)
    bed = correlated_tiles(n, 8, 8, exponential_correlation(8, 8, 0.8, 0.8), rng)
    tiles = 3.0 + math.sqrt(0.2) * rng.normal(size=(n, 1, 1)) + math.sqrt(0.8) * bed
    ds = tile_run(tiles, size=(16, 16))
    sub = upscale.tile_coherence(ds.isel(tile_x=slice(0, 4), tile_z=slice(0, 4)), segment_duration=0.128)
    pred = upscale.footprint_psd(sub, ds.attrs["plate_area"], lid=True)
    f, p_plate = scipy.signal.welch(tiles.sum(axis=(1, 2)), fs=FS, nperseg=128)
    # The open-plate bed is not periodic at the cell's edge: its wrap-around
    # pairs are missing from the whole cell's sum; that changes S by
    # 0.8 * 2 * 64 * (sum of the missing exponential tails) / S ~ 1 %.
    # c, band-averaged over 12-51 bins of ~500 segments, is good to ~0.002,
    # i.e. ~1 % of S (dominated by c N^2 = 0.2 * 4096 of ~1000); over seeds
    # the ratio scatters by 1.5 %: 7 % is > 4 sigma.
    for lo, hi in ((10.0, 100.0), (100.0, 500.0)):
        band = (f >= lo) & (f < hi)
        ratio = pred["power"].values[band[1:]].sum() / p_plate[band].sum()
        assert ratio == pytest.approx(1.0, rel=0.07)
    uncorrelated = upscale.footprint_psd(sub, ds.attrs["plate_area"], method="uncorrelated")
    assert uncorrelated["power"].values.sum() < 0.25 * p_plate[1:].sum()  # P_sc misses the lid's 4x


def test_scale_psd_coherence_method():
    n = 2**14
    rng = np.random.default_rng(36)
    tiles = 3.0 + correlated_tiles(n, 4, 4, exponential_correlation(4, 4, 0.7, 0.7), rng)
    ds = tile_run(tiles)
    coh = upscale.tile_coherence(ds, segment_duration=0.128)
    f, p = spectra.psd(ds, method="welch", segment_duration=0.128)
    power = xr.DataArray(p, dims="frequency", coords={"frequency": f}, attrs={"inertial_number": 0.5})
    old = upscale.scale_psd(power, ds.attrs["plate_area"], 10.0 * ds.attrs["plate_area"])
    np.testing.assert_allclose(old.values, 10.0 * p, rtol=1e-15)  # default unchanged: Eq. P_sc
    with pytest.warns(upscale.CoherenceExtrapolationWarning, match="10x the plate") as caught:
        new = upscale.scale_psd(power, ds.attrs["plate_area"], 10.0 * ds.attrs["plate_area"], method="coherence",
                                coherence=coh)
    assert "bound" not in str(caught[0].message)  # l = 0.6 tile, the bound 2 tiles
    model = upscale.fit_coherence(coh)
    gain = (upscale.footprint_psd(coh, 10.0 * ds.attrs["plate_area"], model=model)["power"]
            / upscale.footprint_psd(coh, ds.attrs["plate_area"], model=model, lid=True, periodic=True)["power"])
    np.testing.assert_allclose(new.values[1:], p[1:] * gain.values, rtol=1e-12)
    assert new.attrs["upscaling"] == "coherence" and new.attrs["extrapolation"] == pytest.approx(10.0)
    # No plate-wide part here, so the gain is about the area ratio, 10: a
    # little less, since the open footprint has edges the periodic plate has
    # not (the true model gives 9.26). The synthetic field is open, not
    # periodic, so the minimum image at separation 1 mixes open distances 1
    # and 3 and the fit finds l = 0.58 tile, not 0.7: 9.6-9.8 over seeds.
    # 8 % holds both.
    assert np.median(gain.values) == pytest.approx(10.0, rel=0.08)
    # a length at its bound (half the 4-tile plate) makes that band a lower limit, and the warning says where
    bounded = model.copy(deep=True)
    bounded["correlation_length_z"][1] = 2.0 * coh.attrs["tile_length_z"]
    lo, hi = float(bounded["band_low"][1]), float(bounded["band_high"][1])
    with pytest.warns(upscale.CoherenceExtrapolationWarning, match=f"{lo:.3g}-{hi:.3g} Hz a correlation length"):
        upscale.scale_psd(power, ds.attrs["plate_area"], 10.0 * ds.attrs["plate_area"], method="coherence",
                          coherence=coh, model=bounded)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the plate itself: nothing extrapolated
        upscale.scale_psd(power, ds.attrs["plate_area"], ds.attrs["plate_area"], method="coherence", coherence=coh)


def test_footprint_psd_and_scale_psd_from_the_model_alone():
    """What a regime-table row can store, fit_coherence's parameters and band-mean tile PSD,
    gives the footprint's PSD per band: the same closed-form sum (Eq. in footprint_psd) as
    the full coherence without its measured residuals, so equal to round-off at every
    frequency of each band, open or periodic, with or without the lid."""
    n = 2**14
    rng = np.random.default_rng(38)
    tiles = 3.0 + correlated_tiles(n, 4, 4, exponential_correlation(4, 4, 0.9, 0.6), rng)
    ds = tile_run(tiles)
    coh = upscale.tile_coherence(ds, segment_duration=0.128)
    model = upscale.fit_coherence(coh)
    a0 = ds.attrs["plate_area"]
    for area, lid, periodic in ((40 * a0, False, False), (40 * a0, True, False), (a0, True, True)):
        alone = upscale.footprint_psd(model, area, lid=lid, periodic=periodic)
        full = upscale.footprint_psd(coh, area, model=model, lid=lid, periodic=periodic, measured=False)
        assert alone.attrs["measured"] == 0 and alone.sizes["frequency"] == model.sizes["frequency"]
        band = upscale._band_index(model, coh["frequency"].values)
        np.testing.assert_allclose(full["correlation_area"].values,
                                   alone["correlation_area"].values[band], rtol=1e-12)
    with pytest.raises(ValueError, match="measured"):
        upscale.footprint_psd(model, 40 * a0, measured=True)
    with pytest.raises(ValueError, match="once"):
        upscale.footprint_psd(model, 40 * a0, model=model)
    # scale_psd with the model alone: each frequency takes its band's gain, field over plate
    f, p = spectra.psd(ds, method="welch", segment_duration=0.128)
    power = xr.DataArray(p, dims="frequency", coords={"frequency": f}, attrs={"inertial_number": 0.5})
    with pytest.warns(upscale.CoherenceExtrapolationWarning):
        scaled = upscale.scale_psd(power, a0, 40 * a0, method="coherence", model=model)
    gain = (upscale.footprint_psd(model, 40 * a0)["power"].values
            / upscale.footprint_psd(model, a0, lid=True, periodic=True)["power"].values)
    np.testing.assert_allclose(scaled.values[1:], p[1:] * gain[upscale._band_index(model, f[1:])], rtol=1e-12)
    # no plate-wide part in this field: the gain is about the area ratio (cf. the test above)
    assert np.median(gain) == pytest.approx(40.0, rel=0.15)


COH = upscale.tile_coherence(tile_run(np.random.default_rng(37).normal(size=(512, 4, 4))))


@pytest.mark.parametrize(
    "call, error, match",
    [
        (lambda: upscale.tile_coherence(RUN.drop_vars("force_tiles")), ValueError, "force_tiles"),
        (lambda: upscale.tile_coherence(RUN["force_y"]), TypeError, "ds"),
        (lambda: upscale.tile_coherence(RUN, component="w"), ValueError, "component"),
        (lambda: upscale.tile_coherence(RUN, segment_duration=0.2), ValueError, "segment_duration"),
        (lambda: upscale.tile_coherence(RUN, segment_duration=0.05, blocks=1), ValueError, "blocks"),
        (lambda: upscale.tile_coherence(RUN, segment_duration=0.05, blocks=2.0), TypeError, "blocks"),
        (lambda: upscale.tile_coherence(RUN, periodic="yes"), TypeError, "periodic"),
        (lambda: upscale.tile_coherence(xr.Dataset(RUN.data_vars).assign_attrs(sampling_rate=FS)), ValueError,
         "spacing"),
        (lambda: upscale.fit_coherence(RUN), TypeError, "coherence"),
        (lambda: upscale.fit_coherence(COH, fmin=1e4), ValueError, "fmin"),
        (lambda: upscale.fit_coherence(COH, bins_per_decade=0), ValueError, "bins_per_decade"),
        (lambda: upscale.fit_coherence(upscale.tile_coherence(RUN.isel(tile_z=slice(0, 1)))), ValueError,
         "three"),
        (lambda: upscale.footprint_psd(COH, 1.0, method="magic"), ValueError, "method"),
        (lambda: upscale.footprint_psd(COH, -1.0), ValueError, "footprint_area"),
        (lambda: upscale.footprint_psd(COH, 1.0, aspect=0.0), ValueError, "aspect"),
        (lambda: upscale.footprint_psd(COH, 1.0, lid=1), TypeError, "lid"),
        (lambda: upscale.footprint_psd(COH, 1.5e-4, periodic=True), ValueError, "whole numbers"),
        (lambda: upscale.footprint_psd(COH, 0.5e-4), ValueError, "at least one tile"),
        (lambda: upscale.footprint_psd(COH, 2e-4, aspect=0.1), ValueError, "at least one tile"),
        (lambda: upscale.footprint_psd(COH, 1.0, model=COH), TypeError, "model"),
        (lambda: upscale.scale_psd(np.ones(3), 0.04, 4.0, method="coherence"), TypeError, "power"),
        (lambda: upscale.scale_psd(np.ones(3), 0.04, 4.0, method="magic"), ValueError, "method"),
    ],
)
def test_coherence_bad_input(call, error, match):
    with pytest.raises(error, match=match):
        call()


# --------------------------------------------------------------------------
# The regime table's coherence model per row
# --------------------------------------------------------------------------
def _tiled_run(c, seed, n=2**14, inertial=0.05):
    """A 4 x 4-tile run whose tiles share a common AR(1) part: rho = c at every separation."""
    rng = np.random.default_rng(seed)
    common = ar1(n, 0.9, rng)
    own = ar1(n, 0.9, rng, size=16).reshape(4, 4, n)
    tiles = 2.0 + 0.2 * (math.sqrt(c) * common + math.sqrt(1 - c) * own)
    tiles = np.moveaxis(tiles, -1, 0)  # (time, tile_x, tile_z)
    return make_run(tiles.sum(axis=(1, 2)), tiles=tiles, kn=1e6, density=1050.0, scene="shear_cell",
                    inertial_number=inertial, seed=seed)


def test_the_table_stores_each_rows_coherence_model_without_loss(tmp_path):
    """build_table(coherence=True) stores fit_coherence per half-decade band; coherence_model gives
    back a model whose footprint PSD equals the one from the run's own fit to rounding
    (rtol 1e-12), the footprint from a tile to 1e4 plates; the stored c + a e^{-1 tile / l}
    recovers the built-in rho = 0.3 at the nearest separation within 0.1 in the bands above
    3 Hz. Its sampling error there, measured over 20 seeds of this run: a standard deviation
    of 0.026 in the 3.16-10 Hz band (a few bins of 15 Welch segments) and <= 0.012 above, so
    0.1 is >= 3.8 sigma. The two bands below hold one or two bins (sd 0.06) and are not
    checked. A run without tiles holds NaN and has no model."""
    from basalseis.regimes import table as regime_table

    runs = {"a": _tiled_run(0.3, 1, inertial=0.03), "b": _tiled_run(0.3, 2, inertial=0.1)}
    bare = _tiled_run(0.3, 3, inertial=0.2).drop_vars("force_tiles")
    tab = regime_table.build_table({**runs, "bare": bare}, coherence=True)
    regime_table.validate_table(tab)
    tab.to_netcdf(tmp_path / "table.nc")
    tab = regime_table.load_table(tmp_path / "table.nc")  # what a user saves and loads
    assert tab["coherence_plate"].dims == ("run", "coherence_band")
    np.testing.assert_allclose(tab["coherence_band_high"] / tab["coherence_band_low"], math.sqrt(10), rtol=1e-12)
    assert np.isnan(tab["coherence_plate"].sel(run="bare")).all() and np.isnan(tab["tiles_x"].sel(run="bare"))
    with pytest.raises(ValueError, match="no coherence model"):
        regime_table.coherence_model(tab, "bare")
    with pytest.raises(ValueError, match="coherence=True"):
        regime_table.coherence_model(regime_table.build_table(runs), "a")
    with pytest.raises(ValueError, match="not a row"):
        regime_table.coherence_model(tab, "nope")
    for rid, ds in runs.items():
        stored = regime_table.coherence_model(tab, rid)
        own = upscale.fit_coherence(upscale.tile_coherence(ds), bins_per_decade=2)
        assert stored.attrs["tiles_x"] == 4 and stored.attrs["tile_length_x"] == pytest.approx(math.sqrt(PLATE) / 4)
        np.testing.assert_allclose(stored["frequency"], own["frequency"], rtol=1e-12)
        for area in (PLATE / 16, PLATE, 1e4 * PLATE):
            for lid in (False, True):
                a = upscale.footprint_psd(stored, area, lid=lid)
                b = upscale.footprint_psd(own, area, lid=lid)
                np.testing.assert_allclose(a["power"], b["power"], rtol=1e-12)
                np.testing.assert_allclose(a["correlation_area"], b["correlation_area"], rtol=1e-12)
        nearest = stored["plate_coherence"] + stored["bed_coherence"] * np.exp(
            -stored.attrs["tile_length_x"] / stored["correlation_length_x"])
        np.testing.assert_allclose(nearest.where(stored["frequency"] > 3.0, drop=True), 0.3, atol=0.1)


def test_field_force_through_the_coherence_removes_the_lids_plate_wide_part():
    """field_force(upscaling='coherence') on a plate whose 16 tiles move as one (c = 1): a
    field footprint of 100 plates has none of that coherence (free surface), so its PSD is
    1600 S_tile = 6.25 S_plate against P_sc's 100 S_plate. Same seed, same phases: the
    fluctuation is P_sc's times sqrt(6.25 / 100) = 1/4 at every frequency, to rounding. The
    mean is scaled as before; 'sum' is refused (P_sc by construction)."""
    rng = np.random.default_rng(5)
    n = 2**13
    plate = 20.0 + ar1(n, 0.9, rng)
    tiles = np.broadcast_to((plate / 16.0)[:, None, None], (n, 4, 4)).copy()
    ds = make_run(plate, tiles=tiles, inertial_number=0.05)
    with pytest.warns(UncorrelatedForcingWarning):
        sc = upscale.field_force(ds, 100 * PLATE, seed=3, method="synthesis")
    with pytest.warns(upscale.CoherenceExtrapolationWarning):
        coh = upscale.field_force(ds, 100 * PLATE, seed=3, upscaling="coherence")
    assert coh.attrs["method"] == "synthesis" and coh.attrs["upscaling"] == "coherence"
    assert coh.attrs["uncorrelated_forcing_assumption"] == "violated"
    mean = 100 * float(np.mean(plate))
    np.testing.assert_allclose(coh.values - mean, (sc.values - mean) / 4, rtol=1e-6, atol=1e-9 * mean)
    model = upscale.fit_coherence(upscale.tile_coherence(ds))
    with pytest.warns(upscale.CoherenceExtrapolationWarning):
        alone = upscale.field_force(ds.drop_vars("force_tiles"), 100 * PLATE, seed=3, upscaling="coherence",
                                    model=model)
    np.testing.assert_allclose(alone.values, coh.values, rtol=1e-6)
    with pytest.raises(ValueError, match="P_sc by construction"):
        upscale.field_force(ds, 100 * PLATE, upscaling="coherence", method="sum")
    with pytest.raises(ValueError, match="force_tiles"):
        upscale.field_force(ds.drop_vars("force_tiles"), 100 * PLATE, upscaling="coherence")
