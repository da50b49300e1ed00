"""Dry versus submerged shear cells at equal inertial number: cost and spectra.

For each fluid (dry, the seed's water 8.9e-4 Pa s, its 1e-2 Pa s liquid;
both 1000 kg m^-3, grains 1050 kg m^-3) and each global inertial number
I = V d / (H sqrt(P / rho_s)), it runs ``basalseis.simulate`` on an
8 d x 8 d x 10 d cell of 5 mm grains at P = 2000 Pa (the same plates and
packing for every fluid: same seed), records ``--record`` simulated seconds
of the force plate at 100 kHz, and prints

* the cost: wall seconds per simulated second of the recording and
  particle-steps per second, and the ratio to the dry cell;
* the stationarity flag, the mean plate force against P A + buoyant weight;
* Lambda (band 10 Hz .. 5 kHz for 5 mm grains, scaled as 1/d), f_mean and
  f_c of the normal force
  (:mod:`basalseis.analysis.spectra`), and the seed's numbers St, I_v, I_m.

The records are kept as netCDF under ``--store`` (default
/tmp/basalseis-bench) and reused when present (delete them to rerun).  Run::

    NUMBA_NUM_THREADS=1 python benchmarks/submerged_cells.py [--inertial 1e-2 1e-1]
        [--fluids dry water viscous] [--record 1.0] [--dt-factor 10]

dt = t_col / 10 (MFiX's smallest) is the default for cost, as in
``record_length.py``.  No assertions: a measurement, not a test.
"""
import argparse
import math
import os
import time
import warnings

import xarray as xr

from basalseis import scenes, simulate
from basalseis.analysis import spectra
from basalseis.dem.fluid import Fluid, buoyant_weight

PRESSURE = 2000.0
RHO_S = 1050.0
FLUIDS = {"dry": None, "water": Fluid.preset("water"), "viscous": Fluid.preset("viscous")}


def run(fluid_name, inertial, record, dt_factor, store, d=0.005, sampling_rate=100e3):
    size, height = (8, 8), 10
    velocity = inertial * math.sqrt(PRESSURE / RHO_S) * height
    tag = "" if d == 0.005 else f"_d{d:g}_fs{sampling_rate:g}"
    path = os.path.join(store, f"submerged_{fluid_name}_I{inertial:g}_T{record:g}_dt{dt_factor:g}"
                               f"{tag}.nc")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", scenes.SmallDomainWarning)
        cell = scenes.shear_cell(diameter=d, wall_velocity=velocity, pressure=PRESSURE, size=size,
                                 height=height, seed=0, dt_factor=dt_factor,
                                 fluid=FLUIDS[fluid_name])
    if os.path.exists(path):
        ds = xr.load_dataset(path)
        wall = ds.attrs.get("bench_wall_record", math.nan)
    else:
        start = time.perf_counter()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            ds = simulate(cell, duration=record, sampling_rate=sampling_rate, max_blocks=8)
        total = time.perf_counter() - start
        # the recording's share: the last `record` seconds at the recording step
        wall = total * record / (record + ds.attrs["record_start"])
        ds.attrs["bench_wall_record"] = wall
        ds.attrs["bench_wall_total"] = total
        os.makedirs(store, exist_ok=True)
        ds.to_netcdf(path)
    steps = record / ds.attrs["dt"]
    particles = ds.attrs["n_grains"] + ds.attrs["n_plate_particles"] + ds.attrs.get(
        "n_top_plate_particles", 0)
    volume = ds.attrs["n_grains"] * math.pi * d**3 / 6
    density = FLUIDS[fluid_name].density if FLUIDS[fluid_name] else 0.0
    expected = PRESSURE * cell.plate_area + (RHO_S - density) * 9.81 * volume
    force = ds["force_y"]
    out = {
        "fluid": fluid_name, "I": inertial, "V": velocity, "steady": ds.attrs["steady"],
        "wall_per_s": wall / record, "rate": particles * steps / wall if wall == wall else math.nan,
        "force_ratio": float(force.mean()) / expected,
        # the 10 Hz - 5 kHz band of 5 mm grains, scaled with 1/d (fmin_for_diameter)
        "Lambda": float(spectra.fluctuation(force, fmin=10.0 * 0.005 / d, fmax=5e3 * 0.005 / d)),
        "f_mean": float(spectra.mean_frequency(force)),
        "f_c": float(spectra.corner_frequency(force)),
        "St": ds.attrs.get("global_stokes_number", math.inf),
        "I_v": ds.attrs.get("global_viscous_number", 0.0),
    }
    return out


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--inertial", nargs="+", type=float, default=[1e-2, 1e-1])
    parser.add_argument("--fluids", nargs="+", default=list(FLUIDS), choices=list(FLUIDS))
    parser.add_argument("--record", type=float, default=1.0, help="record length (simulated s)")
    parser.add_argument("--dt-factor", type=float, default=10.0)
    parser.add_argument("--store", default="/tmp/basalseis-bench")
    parser.add_argument("--diameter", type=float, default=0.005, help="grain diameter (m)")
    parser.add_argument("--sampling-rate", "--sample-rate", type=float, default=100e3, dest="sampling_rate",
                        help="force-plate rate (Hz); --sample-rate is its old name")
    args = parser.parse_args()
    print("| I | fluid | St | I_v | steady | <F_y>/(PA + W') | Lambda | f_mean (Hz) | f_c (Hz) | "
          "wall s per sim s | Mparticle-steps/s | cost / dry |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for inertial in args.inertial:
        dry_cost = None
        for name in args.fluids:
            r = run(name, inertial, args.record, args.dt_factor, args.store, args.diameter,
                    args.sampling_rate)
            if name == "dry":
                dry_cost = r["wall_per_s"]
            ratio = r["wall_per_s"] / dry_cost if dry_cost else math.nan
            print(f"| {inertial:g} | {name} | {r['St']:.3g} | {r['I_v']:.2g} | {r['steady']} | "
                  f"{r['force_ratio']:.4f} | {r['Lambda']:.4g} | {r['f_mean']:.0f} | "
                  f"{r['f_c']:.0f} | {r['wall_per_s']:.0f} | {r['rate'] / 1e6:.2f} | {ratio:.2f} |",
                  flush=True)


if __name__ == "__main__":
    main()
