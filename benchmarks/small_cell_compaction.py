"""How far a small monodisperse shear cell compacts after it passes the stationarity test.

Prepares a dry 8 d x 8 d x 10 d cell (``--size``, ``--height``) of 5 mm grains (P = 2000 Pa, seed 3) with
``basalseis.scenes.runup.prepare`` (at most 3 blocks), then shears it for
``--units`` strain units (H / V each) and prints the top plate's mean height
[d] per unit against the first: how much it sinks as the bed crystallises.
``--detached`` sets the top plate's ``detached_fraction`` (default 0.1), the
seed's device against crystallised states.  Run:

    NUMBA_NUM_THREADS=1 python benchmarks/small_cell_compaction.py --detached 0.1 [--velocity 2.0] [--units 30]
    NUMBA_NUM_THREADS=1 python benchmarks/small_cell_compaction.py --size 16 --height 20 --velocity 4.0
    NUMBA_NUM_THREADS=1 python benchmarks/small_cell_compaction.py --relief 0.8   # the seed's roughness

(``--size`` and ``--height`` in diameters; V = 4 m/s at 20 d gives the same global
shear rate as 2 m/s at 10 d.)

About 3 minutes on one core at V = 2 m/s.  No assertions: a measurement
(docs/validation/plate_roughness.md, "Compaction of small cells").
"""
import argparse
import time
import warnings

import numpy as np

from basalseis.scenes import SmallDomainWarning, shear_cell
from basalseis.scenes.runup import prepare


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--detached", type=float, default=0.1, help="detached_fraction")
    parser.add_argument("--velocity", type=float, default=2.0, help="top-plate velocity [m/s]")
    parser.add_argument("--units", type=int, default=30, help="strain units after the test")
    parser.add_argument("--size", type=int, default=8, help="cell size along x and z [d]")
    parser.add_argument("--height", type=float, default=10.0, help="bed height [d]")
    parser.add_argument("--seed", type=int, default=3)
    parser.add_argument("--relief", type=float, default=0.5,
                        help="plate_relief of the force plate [d] (default 0.5, the plate of the "
                             "detached_fraction runs in docs/validation/plate_roughness.md; the scenes' "
                             "default is 0.8)")
    args = parser.parse_args()
    warnings.simplefilter("ignore", SmallDomainWarning)
    cell = shear_cell(size=(args.size, args.size), height=args.height, wall_velocity=args.velocity,
                      seed=args.seed, detached_fraction=args.detached, plate_relief=args.relief)
    start = time.time()
    sim, info = prepare(cell, max_blocks=3)
    unit = cell.height * cell.diameter / args.velocity
    n_per = max(1, int(round(unit / 20 / sim.dt)))
    height = np.array([sim.record(20, n_per)["top"][:, 0].mean() for _ in range(args.units)])
    height /= cell.diameter
    print(f"{args.size} d x {args.size} d x {args.height:g} d, seed {args.seed}, "
          f"detached_fraction {args.detached}, plate_relief {args.relief}, V {args.velocity} m/s: steady {info['steady']} after "
          f"{info['blocks']} blocks; top plate moved {height[-2:].mean() - height[:2].mean():+.3f} d "
          f"over {args.units} strain units ({time.time() - start:.0f} s wall)")
    print("height per strain unit [d]:", np.round(height - height[0], 3))


if __name__ == "__main__":
    main()
