"""Error of Lambda, f_mean and f_c against record length, for small shear cells.

For steady 8 d x 8 d x 10 d dry shear cells of 5 mm grains at P = 2000 Pa and
global inertial numbers I = V d / (H sqrt(P / rho_s)) of about 1e-3, 1e-2 and
1e-1, it records the force plate at 100 kHz, cuts the record into
independent segments (``basalseis.analysis.spectra.record_error``) and prints, for
each record duration T, the relative rms error of one T-long record against
the whole record, plus the duration that a 10 % random error costs
(``basalseis.analysis.spectra.required_duration``), next to the wall time the DEM
needed per simulated second.  Run:

    python benchmarks/record_length.py [--duration 2.0] [--dt-factor 10]
                                       [--inertial 1e-1 1e-2 1e-3] [--max-blocks 4]

Records are kept in ``/tmp/basalseis-bench/record_<I>.nc`` and reused when
present (delete them to re-simulate).  The default time step is
t_col / 10 (MFiX's smallest allowed) rather than the seed's t_col / 50: the
statistical error of a record does not depend on that choice at the level
measured here (``benchmarks/error_vs_runtime.py`` gives the 1 % level of the
mean plate force at dt_factor 10), and it makes the I = 1e-3 run affordable
on 2 cores.  At I = 1e-3 one block of the stationarity test is one unit of
shear strain (3.6 s of simulated time); ``--max-blocks`` caps the
preparation, and a run that did not pass the test is marked "not steady"
in the table.  No assertions: this is a measurement, not a test.
"""
import argparse
import math
import os
import time
import warnings

import xarray as xr

from basalseis import scenes, simulate
from basalseis.analysis import spectra

CACHE = "/tmp/basalseis-bench"
D = 0.005
H = 10  # diameters
SIZE = (8, 8)
PRESSURE = 2000.0
DENSITY = 1050.0
REPORT = (0.01, 0.03, 0.1, 0.3)  # record durations shown in the table (s)


def wall_velocity(inertial_number):
    """Top-plate velocity (m/s) for a global inertial number V d / (H d sqrt(P/rho))."""
    return inertial_number * math.sqrt(PRESSURE / DENSITY) * H


def record(inertial_number, duration, dt_factor, max_blocks):
    os.makedirs(CACHE, exist_ok=True)
    path = os.path.join(CACHE, f"record_{inertial_number:.0e}_dt{dt_factor:g}.nc")
    if os.path.exists(path):
        ds = xr.open_dataset(path).load()
        if ds.sizes["time"] >= int(round(duration * 100e3)):
            return ds
    cell = scenes.shear_cell(diameter=D, wall_velocity=wall_velocity(inertial_number),
                             pressure=PRESSURE, size=SIZE, height=H, seed=1, dt_factor=dt_factor)
    if os.path.exists(path):
        os.remove(path)
    start = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", scenes.SmallDomainWarning)
        ds = simulate(cell, duration=duration, sampling_rate=100e3, out=path, max_blocks=max_blocks,
                      chunk_duration=0.05, progress=True)
    ds.attrs["benchmark_wall_time"] = time.perf_counter() - start
    ds.to_netcdf(path + ".tmp")
    os.replace(path + ".tmp", path)
    for leftover in (path + ".checkpoint.npz",):
        if os.path.exists(leftover):
            os.remove(leftover)
    return ds


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=2.0, help="record length (s)")
    parser.add_argument("--dt-factor", type=float, default=10.0, help="dt = t_col / dt_factor")
    parser.add_argument("--inertial", type=float, nargs="+", default=[1e-1, 1e-2, 1e-3])
    parser.add_argument("--max-blocks", type=int, default=4)
    args = parser.parse_args()
    lines = ["| I (global) | steady | wall s / simulated s (prepare + record) | T (s) | Lambda err | f_mean err | f_c err |",
             "|---|---|---|---|---|---|---|"]
    summary = ["| I (global) | Lambda_1 | f_mean (Hz) | f_c (Hz) | T for 10 % on Lambda (s) | "
               "T for 10 % on f_mean (s) | T for 10 % on f_c (s) |  (random part only)", "|---|---|---|---|---|---|---|"]
    for inertial in args.inertial:
        ds = record(inertial, args.duration, args.dt_factor, args.max_blocks)
        err = spectra.record_error(ds, durations=[t for t in REPORT if t <= ds.sizes["time"] / 4e5])
        cost = ds.attrs.get("benchmark_wall_time", float("nan"))
        simulated = ds.attrs["record_start"] + ds.sizes["time"] / 100e3
        per_s = cost / simulated
        steady = "yes" if ds.attrs.get("steady", 0) else "not steady"
        for T in err["duration"].values:
            row = err.sel(duration=T)
            lines.append(f"| {inertial:.0e} | {steady} | {per_s:.0f} | {T:g} | "
                         f"{float(row.fluctuation_relative_error):.1%} | "
                         f"{float(row.mean_frequency_relative_error):.1%} | "
                         f"{float(row.corner_frequency_relative_error):.1%} |")
        need = [spectra.required_duration(err, m, 0.1)
                for m in ("fluctuation", "mean_frequency", "corner_frequency")]
        summary.append(f"| {inertial:.0e} | {err.attrs['fluctuation']:.3g} | {err.attrs['mean_frequency']:.4g} | "
                       f"{err.attrs['corner_frequency']:.4g} | " + " | ".join(f"{t:.3g}" for t in need) + " |")
    print("\n".join(lines))
    print()
    print("\n".join(summary))


if __name__ == "__main__":
    main()
