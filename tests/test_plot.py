"""Tests of basalseis.plot: the figures draw the numbers they claim, with units.

Each test checks the data behind the artists against the function that
computed it (exact equality: the figure must show the computed numbers, not
a resampled copy) and that axes carry ``long name [units]`` labels.
"""
import matplotlib
import numpy as np
import pytest
import xarray as xr

from basalseis import plot
from basalseis.analysis import spectra

matplotlib.use("Agg")

FS = 1000.0


def run(seed, mean=10.0, sigma=1.0, n=4096, **attrs):
    rng = np.random.default_rng(seed)
    force = mean + sigma * rng.standard_normal(n)
    return xr.Dataset({"force_y": ("time", force, {"units": "N", "long_name": "basal normal force"})},
                      coords={"time": ("time", np.arange(n) / FS, {"units": "s"})},
                      attrs={"sampling_rate": FS, **attrs})


def test_psd_draws_each_run():
    runs = [run(0, label="slow"), {"force_y": run(1).force_y.values, "sampling_rate": FS, "label": "fast"}]
    fig = plot.psd(runs)
    ax = fig.axes[0]
    lines = ax.get_lines()
    assert len(lines) == 2
    f, p = spectra.psd(runs[0], method="welch")
    np.testing.assert_array_equal(lines[0].get_xdata(), f[1:])  # 0 Hz omitted on a log axis
    np.testing.assert_array_equal(lines[0].get_ydata(), p[1:])
    assert ax.get_xscale() == "log" and ax.get_yscale() == "log"
    assert ax.get_xlabel() == "Frequency [Hz]"
    assert "[N^2/Hz]" in ax.get_ylabel()
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["slow", "fast"]


def test_phase_space_points_and_regime_lines():
    """Lambda of white noise is sigma^2/mean^2 (fmin = 0 with the periodogram,
    exact); the points sit at (I, Lambda) and the three regime boundaries are
    dashed vertical lines at I = 1e-3, 1e-2, 1e-1."""
    runs = [run(0, sigma=1.0), run(1, sigma=2.0)]
    inertia = [1e-3 * 3, 0.05]
    fig = plot.phase_space(runs, inertial_number=inertia, fmin=0.0)
    ax = fig.axes[0]
    points = np.vstack([c.get_offsets() for c in ax.collections])
    expected = [spectra.fluctuation(r, fmin=0.0) for r in runs]
    np.testing.assert_allclose(points[:, 0], inertia, rtol=0)
    np.testing.assert_allclose(points[:, 1], expected, rtol=1e-12)
    np.testing.assert_allclose(expected, [np.var(r.force_y) / np.mean(r.force_y) ** 2 for r in runs], rtol=1e-10)
    vertical = sorted(line.get_xdata()[0] for line in ax.get_lines() if line.get_linestyle() == "--")
    assert vertical == list(plot.REGIME_BOUNDARIES)
    assert ax.get_xlabel().endswith("[1]") and ax.get_ylabel().endswith("[1]")


def test_phase_space_reads_attrs_and_size_dependent_fmin():
    runs = [run(0, inertial_number=0.02, diameter=5e-4)]
    fig = plot.phase_space(runs)
    y = fig.axes[0].collections[0].get_offsets()[0, 1]
    assert y == pytest.approx(spectra.fluctuation(runs[0], fmin=spectra.fmin_for_diameter(5e-4)), rel=1e-12)


@pytest.mark.parametrize("kwargs, match", [
    ({}, "inertial_number"),
    ({"inertial_number": [0.1, 0.2]}, "one value per run"),
    ({"inertial_number": [-1.0]}, "> 0"),
])
def test_phase_space_bad_input(kwargs, match):
    with pytest.raises(ValueError, match=match):
        plot.phase_space([run(0)], **kwargs)


def test_bad_run_type():
    with pytest.raises(TypeError, match="runs"):
        plot.psd([np.ones(10)])


def test_spectrogram_image_matches_spectra():
    ds = run(2)
    spec = spectra.spectrogram(ds, segment_duration=0.256)
    fig = plot.spectrogram(ds, segment_duration=0.256)
    ax = fig.axes[0]
    image = ax.collections[0].get_array()
    np.testing.assert_allclose(np.asarray(image).ravel(), spec.values[1:].ravel(), rtol=1e-12)
    assert ax.get_yscale() == "log"
    assert ax.get_xlabel() == "Time [s]" and ax.get_ylabel() == "Frequency [Hz]"
    assert fig.axes[1].get_ylabel().endswith("[N^2/Hz]")
