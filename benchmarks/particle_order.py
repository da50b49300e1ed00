"""Throughput of a sheared cell's state in its own particle order, re-sorted, shuffled.

Usage::

    python benchmarks/particle_order.py                 # 20 d cell, 8 strain units (~6 min)
    python benchmarks/particle_order.py --strains 1 --size 12

A shear cell (5 mm grains, ``size`` x ``size`` x ``size`` d, V = 2 m/s,
2000 Pa, dt = t_col/10, seed 0) is set up and sheared for ``--strains``
blocks of one strain unit (``basalseis.scenes.runup.prepare`` with
``min_blocks = max_blocks``).  Its particles (grains, plate, top plate) are
then loaded into plain systems in three orders, without the top plate's
drive (the timing is a few hundred steps, too short for that to matter):

* ``as stored``: the order the scene built them in, after the shear;
* ``sorted``: by cells of 1.2 d, y slowest, then x, then z;
* ``shuffled``: a random permutation.

Each is timed on 1 and 2 threads (subprocesses, ``NUMBA_NUM_THREADS``; best
of 5 runs of 1e7 particle-steps) in Mpart-steps/s.  The machine should be
idle, and single runs still scatter by up to 30 %: compare orders or engines
by interleaved repeats (``--worker STATE ORDER`` times one).  It also prints
how much the storage order still follows the height: the fraction of the
first half of the indices that lies below the median height (1 for a bed
stored layer by layer, 0.5 for a random order).  On two threads the engine's
chunks are halves of the index range, so that fraction says how far they are
slabs of space.  The table lives in benchmarks/README.md, "Particle order and
chunks".
"""
import argparse
import json
import os
import subprocess
import sys
import time
import warnings

import numpy as np


def worker(path, order):
    import numba

    import basalseis
    from basalseis.dem import System

    z = np.load(path)
    x, v, w, r, fixed = z["x"], z["v"], z["w"], z["r"], z["fixed"]
    d = float(z["d"])
    n = len(r)
    if order == "sorted":
        cell = np.floor(x / (1.2 * d)).astype(np.int64)
        size = cell.max(axis=0) + 1
        p = np.argsort((cell[:, 1] * size[0] + cell[:, 0]) * size[2] + cell[:, 2], kind="stable")
    elif order == "shuffled":
        p = np.random.default_rng(0).permutation(n)
    else:
        p = np.arange(n)
    mat = basalseis.Material(d, float(z["rho"]))
    sim = System(box=tuple(z["box"]), periodic=(True, False, True), gravity=(0.0, -9.81, 0.0),
                 material=mat, dt_factor=10)
    sim.add_particles(x[p], r[p], velocity=v[p], omega=w[p], fixed=fixed[p])
    sim.run(steps=100)
    steps = max(200, int(1e7 / n))
    best = float("inf")
    for _ in range(5):
        t0 = time.perf_counter()
        sim.run(steps=steps)
        best = min(best, time.perf_counter() - t0)
    return dict(order=order, threads=numba.get_num_threads(), rate=n * steps / best / 1e6, n=n)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--size", type=int, default=20, help="cell side and height [d]")
    ap.add_argument("--strains", type=int, default=8, help="strain units of shear first")
    ap.add_argument("--state", default=None, help="where to keep the sheared state (.npz)")
    ap.add_argument("--worker", nargs=2, default=None, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.worker:
        print(json.dumps(worker(*args.worker)))
        return
    path = args.state or f"/tmp/basalseis-bench/sheared_{args.size}d_{args.strains}.npz"
    if not os.path.exists(path):
        import basalseis
        from basalseis.scenes.runup import prepare

        cell = basalseis.scenes.shear_cell(size=(args.size, args.size), height=args.size,
                                           wall_velocity=2.0, dt_factor=10, seed=0)
        t0 = time.perf_counter()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            sim, info = prepare(cell, max_blocks=args.strains, min_blocks=args.strains)
        print(f"sheared {sim.n_particles} particles for {info['blocks']} strain units in "
              f"{time.perf_counter() - t0:.0f} s", flush=True)
        os.makedirs(os.path.dirname(path), exist_ok=True)
        np.savez(path, x=sim.positions, v=sim.velocities, w=sim.omegas, r=sim.radius,
                 fixed=sim.fixed, box=np.array(sim.box), d=cell.diameter,
                 rho=cell.material.density)
    with np.load(path) as z:
        height = z["x"][:, 1]
    below = np.mean(height[:len(height) // 2] < np.median(height))
    print(f"\n{args.size} d cell after {args.strains} strain units: {below:.3f} of the first "
          f"half of the indices below the median height; Mpart-steps/s\n")
    print("| threads | as stored | sorted | shuffled |")
    print("|---:|---:|---:|---:|")
    for threads in (1, 2):
        rates = []
        for order in ("as_is", "sorted", "shuffled"):
            env = dict(os.environ, NUMBA_NUM_THREADS=str(threads))
            proc = subprocess.run([sys.executable, os.path.abspath(__file__), "--worker", path,
                                   order], env=env, capture_output=True, text=True)
            if proc.returncode != 0:
                raise RuntimeError(proc.stderr[-3000:])
            rates.append(json.loads(proc.stdout.strip().splitlines()[-1])["rate"])
        print(f"| {threads} | " + " | ".join(f"{r:.2f}" for r in rates) + " |", flush=True)


if __name__ == "__main__":
    main()
