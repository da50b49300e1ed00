"""The fluid coupling against its closed forms, and its error against the fluid step.

Prints, for the cases of ``tests/test_fluid.py`` and a few more:

* one sphere settling from rest: its speed after ``duration`` against the
  Schiller--Naumann terminal speed (``basalseis.dem.fluid.terminal_velocity``);
* a homogeneous suspension over a floor: the mean speed of the grains
  between 20 d and 40 d against Gidaspow's hindered speed at the solid
  fraction of their slabs (``basalseis.dem.fluid.hindered_velocity``);
  (near eps_f = 0.8, where Gidaspow's law switches from Wen--Yu to Ergun
  with a jump of 1.15x-3.7x in beta, the grains of denser slabs feel Ergun:
  eps_s = 0.19 settles 15 % slower than the Wen--Yu value of its mean);
* the hindered-settling error and wall time for fluid steps of 1/4, 1, 4
  and 16 times the seed's 0.02 d (the fluid-step convergence: error against
  run time).

Run::

    NUMBA_NUM_THREADS=1 python benchmarks/fluid_validation.py

Soft contacts (kn = 1e3-1e4 N/m) and dt = t_col / 20 keep it to a minute;
no contact matters in these cases.  No assertions: a measurement.
"""
import math
import time

import numpy as np

import basalseis
from basalseis.dem.system import System
from basalseis.dem.fluid import Fluid, hindered_velocity, terminal_velocity

RHO_P = 1050.0
D = 0.005


def column(d, height, kn, width):
    mat = basalseis.Material(d, RHO_P, kn=kn, friction=0.0)
    side = width * d
    return System(box=(side, height * d, side), periodic=(True, False, True), material=mat,
                  dt_factor=20)


def single(fluid, d, duration):
    sim = column(d, 200, 1e4, 16)
    sim.add_particles([[8 * d, 190 * d, 8 * d]], d / 2)
    sim.set_fluid(fluid)
    sim.run(duration=duration)
    return -sim.velocities[0, 1] / terminal_velocity(d, RHO_P, fluid)


def suspension(fluid, solid_fraction, time_step=None, duration=0.6, seed=1):
    sim = column(D, 80, 1e3, 8)
    sim.add_wall("y", 0.0)
    side, height = 8 * D, 60 * D
    across = math.ceil(side / (D * (math.pi / 6 / solid_fraction) ** (1 / 3)))
    step = side / across
    layers = int(round(solid_fraction * side * side * height / (math.pi * D**3 / 6) / across**2))
    dy = height / layers
    grid = np.stack(np.meshgrid((np.arange(across) + 0.5) * step, (np.arange(layers) + 0.5) * dy,
                                (np.arange(across) + 0.5) * step, indexing="ij"), -1)
    jitter = min(step, dy) - 1.02 * D
    rng = np.random.default_rng(seed)
    sim.add_particles(grid.reshape(-1, 3) + rng.uniform(-jitter / 2, jitter / 2,
                                                         (grid.size // 3, 3)), D / 2)
    sim.set_fluid(Fluid(fluid.density, fluid.viscosity, time_step=time_step))
    start = time.perf_counter()
    sim.run(duration=duration)
    wall = time.perf_counter() - start
    y = sim.positions[:, 1]
    middle = (y > 20 * D) & (y < 40 * D)
    prof = sim.fluid_profile
    slabs = (prof["y"] > 20 * D) & (prof["y"] < 40 * D)
    eps_s = float(prof["solid_fraction"][slabs].mean())
    ratio = -sim.velocities[middle, 1].mean() / hindered_velocity(eps_s, D, RHO_P, fluid)
    return ratio, eps_s, wall, sim.fluid_substeps


def main():
    water, viscous = Fluid.preset("water"), Fluid.preset("viscous")
    print("| single sphere | d (mm) | v / v_terminal |")
    print("|---|---|---|")
    for name, fluid, d, duration in (("water", water, 0.005, 1.0),
                                     ("viscous", viscous, 0.005, 0.5),
                                     ("viscous", viscous, 0.0005, 0.03)):
        print(f"| {name} | {d * 1e3:g} | {single(fluid, d, duration):.4f} |", flush=True)
    print()
    print("| suspension | nominal eps_s | slab eps_s | v / v_hindered |")
    print("|---|---|---|---|")
    for name, fluid, es in (("water", water, 0.05), ("water", water, 0.1), ("water", water, 0.19),
                            ("water", water, 0.25), ("viscous", viscous, 0.3),
                            ("viscous", viscous, 0.35)):
        ratio, eps_s, _, _ = suspension(fluid, es)
        print(f"| {name} | {es:g} | {eps_s:.3f} | {ratio:.4f} |", flush=True)
    print()
    print("| fluid step (x seed 0.02 d) | DEM steps per fluid step | v / v_hindered (water, 0.1) "
          "| wall s |")
    print("|---|---|---|---|")
    for factor in (0.25, 1.0, 4.0, 16.0):
        ratio, _, wall, nsub = suspension(water, 0.1, time_step=factor * 0.02 * D)
        print(f"| {factor:g} | {nsub} | {ratio:.4f} | {wall:.2f} |", flush=True)


if __name__ == "__main__":
    main()
