"""Wall time per simulated second of sheared cells at I ~ 1e-2.

For the small (8 d x 8 d x 10 d) and seed-size (40 d x 40 d x 20 d) dry shear
cells of 5 mm grains at P = 2000 Pa, with the top plate moving at the
velocity that gives a global inertial number I = V d / (H sqrt(P / rho_s))
of 1e-2, it builds and settles the scene, adds the top plate (the same
steps as ``basalseis.scenes.runup.prepare`` before its stationarity blocks),
shears for ``--warmup`` simulated seconds untimed, then times the force-plate
recording of ``--record`` simulated seconds at 100 kHz with the default
dt_factor 50 (``System.record``, what ``simulate`` runs per chunk).  It prints
particle count (grains + plate particles), time steps, wall seconds per
simulated second and particle-steps per second.  Run:

    NUMBA_NUM_THREADS=1 python benchmarks/scene_cost.py [--sizes small seed]
                                                          [--record 0.01] [--warmup 0.002]

The stationarity phase is not timed: its cost is a number of shear-strain
units (``H / V`` of simulated time each, 0.36 s for the small cell and
0.72 s for the seed cell at I = 1e-2) times the rate printed here.  No
assertions: this is a measurement, not a test.
"""
import argparse
import math
import time
import warnings

from basalseis import scenes
from basalseis.scenes.runup import _settle
from basalseis.scenes.simulation import steps_per_sample

PRESSURE = 2000.0
SIZES = {"small": ((8, 8), 10), "seed": ((40, 40), 20)}


def measure(size, height, record, warmup, inertial=1e-2, sampling_rate=100e3):
    velocity = inertial * math.sqrt(PRESSURE / 1050.0) * height
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", scenes.SmallDomainWarning)
        cell = scenes.shear_cell(wall_velocity=velocity, pressure=PRESSURE, size=size, height=height, seed=0)
    start = time.perf_counter()
    sim, info = scenes.build(cell)
    _settle(cell, sim, info)
    top = scenes.add_top_plate(cell, sim, info)
    sim.set_top_plate(top, velocity_x=cell.wall_velocity, pressure=cell.pressure,
                      mass=len(top) * cell.material.mass)
    n_per = steps_per_sample(cell, sampling_rate)
    sim.set_timestep(1.0 / (sampling_rate * n_per))
    sim.run(duration=warmup)
    prepare = time.perf_counter() - start
    n_samples = int(round(record * sampling_rate))
    start = time.perf_counter()
    sim.record(n_samples, n_per)
    wall = time.perf_counter() - start
    steps = n_samples * n_per
    return {"particles": sim.n_particles, "grains": len(info["grains"]), "velocity": velocity,
            "steps": steps, "wall": wall, "per_second": wall / record,
            "rate": sim.n_particles * steps / wall, "prepare": prepare}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", nargs="+", default=["small", "seed"], choices=sorted(SIZES))
    parser.add_argument("--record", type=float, default=0.01, help="timed record (simulated s)")
    parser.add_argument("--warmup", type=float, default=0.002, help="untimed shearing (simulated s)")
    args = parser.parse_args()
    print("| cell | particles (grains) | V (m/s) | timed steps | wall s per simulated s | "
          "Mparticle-steps/s |")
    print("|---|---|---|---|---|---|")
    for name in args.sizes:
        size, height = SIZES[name]
        r = measure(size, height, args.record, args.warmup)
        print(f"| {name} {size[0]}x{size[1]}x{height} d | {r['particles']} ({r['grains']}) | "
              f"{r['velocity']:.3g} | {r['steps']} | {r['per_second']:.0f} | {r['rate'] / 1e6:.2f} |",
              flush=True)


if __name__ == "__main__":
    main()
