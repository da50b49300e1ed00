"""Time the spectral metrics of basalseis.analysis.spectra on a long force record.

Run:  python benchmarks/spectra_speed.py [n_samples]   (default 1e7)

The record is an exactly discretised Ornstein-Uhlenbeck force (AR(1)) with
a 100 Hz corner, sampled at 100 kHz like the seed's force plate, on a mean
of 500 N. Each line is the best wall time of three repeats, in seconds.
No assertions: this is a measurement, not a test.
"""
import math
import sys
import time

import numpy as np
import scipy.signal

from basalseis.analysis import spectra, upscale


def best_of(func, repeats=3):
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        result = func()
        times.append(time.perf_counter() - start)
    return min(times), result


def main(n=10_000_000):
    fs = 100_000.0  # Hz
    tau = 1.0 / (2 * math.pi * 100.0)  # s, corner 100 Hz
    a = math.exp(-1.0 / (fs * tau))
    rng = np.random.default_rng(0)
    force, _ = scipy.signal.lfilter([1.0], [1.0, -a], rng.normal(0, math.sqrt(1 - a * a), n), zi=[0.0])
    force += 500.0
    print(f"record: {n:.3g} samples at {fs:g} Hz ({n / fs:g} s)")
    cases = [
        ("psd periodogram", lambda: spectra.psd(force, fs)),
        ("psd welch (n/8 segments)", lambda: spectra.psd(force, fs, method="welch")),
        ("psd rms (n/8 segments)", lambda: spectra.psd(force, fs, method="rms")),
        ("fluctuation (Lambda_1)", lambda: spectra.fluctuation(force, fs, fmin=1.0)),
        ("mean_frequency", lambda: spectra.mean_frequency(force, fs)),
        ("corner_frequency", lambda: spectra.corner_frequency(force, fs)),
        ("spectrogram (n/32 segments)", lambda: spectra.spectrogram(force, fs)),
        ("field_force synthesis (M = 100)", lambda: upscale.field_force(
            _run(force, fs), 4.0, method="synthesis")),
    ]
    total = 0.0
    for name, func in cases:
        seconds, result = best_of(func)
        total += seconds if name in ("fluctuation (Lambda_1)", "mean_frequency", "corner_frequency") else 0.0
        shown = f"{result:.6g}" if isinstance(result, float) else ""
        print(f"{name:34s} {seconds:7.3f} s  {shown}")
    print(f"{'Lambda + f_mean + f_c together':34s} {total:7.3f} s")


def _run(force, fs):
    import xarray as xr

    return xr.Dataset({"force_y": ("time", force, {"units": "N", "long_name": "basal force, y component"})},
                      attrs={"sampling_rate": fs, "plate_area": 0.04})


if __name__ == "__main__":
    main(int(float(sys.argv[1])) if len(sys.argv) > 1 else 10_000_000)
