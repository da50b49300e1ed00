"""Settled granular beds on a frozen bumpy plate, for the DEM benchmarks.

A bed is poured from a loose jittered lattice onto a bumpy plate of frozen
spheres (periodic in x and z, gravity along -y) and settled in two stages:

1. a soft pour (``kn = 1e4`` N/m, 100x softer than the seed's, and
   ``dt = t_col/10``): the soft contacts have a 10x longer collision time, so
   the pour needs about 50x fewer steps; it runs until the kinetic energy per
   free grain is below ``SOFT_KE`` m g d (or ``SOFT_MAX_TIME``);
2. the bed is stiffened in :data:`STAGES` (kn = 3e4, 1e5, 3e5, 1e6 N/m at
   ``dt = t_col/15``, positions and velocities carried over), then relaxed
   with the seed's material (``kn = 2e8 d = 1e6`` N/m, ``dt = t_col/50``)
   until the kinetic energy per free grain is below ``STIFF_KE`` m g d (or
   ``STIFF_MAX_STEPS``).  Loading the kn = 1e4 bed straight into kn = 1e6 does
   not "re-equilibrate in a few hundred steps": the 100x stiffer springs
   release ~0.3 m g d per grain and the whole 17 d bed jumps off the plate at
   ~0.14 m/s (measured), i.e. ~4e4 steps of flight.

The result (positions, velocities, angular velocities, fixed mask, box) is
cached as ``.npz`` under a cache directory (default
``/tmp/basalseis-bench``), keyed by the bed's parameters and
:data:`BED_VERSION`.  Tangential contact history is not stored (the engine
does not expose it; LAMMPS' data files do not carry it either), so both codes
start a timing run from the same history-free state.
"""
import json
import math
import os
import time

import numpy as np

#: Bump when the recipe changes (invalidates cached beds).
BED_VERSION = 2
DIAMETER = 0.005
DENSITY = 1050.0
SOFT_KN = 1.0e4
SOFT_DT_FACTOR = 10
SOFT_KE = 1.0e-4        # per free grain, in units of m g d
SOFT_MAX_TIME = 0.8     # s of simulated time
#: (kn [N/m] or None for the seed's 2e8 d, dt_factor, steps) after the pour;
#: the last stage runs at least its steps, then until KE < STIFF_KE.
STAGES = [(3.0e4, 15, 3000), (1.0e5, 15, 3000), (3.0e5, 15, 3000), (None, 15, 3000),
          (None, 50, 2000)]
STIFF_KE = 3.0e-5       # per free grain, in units of m g d
STIFF_MAX_STEPS = 8000
DEFAULT_CACHE = "/tmp/basalseis-bench"

#: name -> (plate side L in diameters, number of free grains).  Totals
#: (plate + free): 1 000, 10 000 and 36 700 spheres; settled depth ~17-19 d.
BEDS = {
    "1k": (7, 951),
    "10k": (21, 9559),
    "37k": (40, 35100),
}


def bed_path(name, cache=DEFAULT_CACHE):
    side, n_free = BEDS[name]
    return os.path.join(cache, f"bed_{name}_L{side}_n{n_free}_v{BED_VERSION}.npz")


def _log(msg, verbose):
    if verbose:
        print(f"  [bed] {msg}", flush=True)


def settle_bed(side, n_free, seed=1, verbose=True):
    """Pour and settle ``n_free`` 5 mm grains on a ``side`` d x ``side`` d bumpy plate.

    Returns a dict of arrays (positions, velocities, omegas, fixed, radius,
    box) and scalars describing the settled bed.
    """
    import basalseis
    from basalseis.dem import System
    from basalseis.dem.packing import bumpy_plate, loose_lattice, slab_volume_fraction

    d = DIAMETER
    L = side * d
    per_layer = int(math.floor(side / 1.2)) ** 2
    layers = int(math.ceil(n_free / per_layer))
    lower_y = 1.6 * d                     # plate tops reach 1.5 d
    upper_y = lower_y + layers * 1.2 * d + 0.01 * d
    plate = bumpy_plate(L, L, d, seed=seed)
    grains = loose_lattice([0.0, lower_y, 0.0], [L, upper_y, L], d, n=n_free, seed=seed + 1)
    rng = np.random.default_rng(seed + 2)

    # --- stage 1: soft pour --------------------------------------------------
    t0 = time.perf_counter()
    soft = basalseis.Material(d, DENSITY, kn=SOFT_KN)
    mgd = soft.mass * 9.81 * d
    sim = System(box=(L, upper_y + 2 * d, L), periodic=(True, False, True),
                 gravity=(0.0, -9.81, 0.0), material=soft, dt_factor=SOFT_DT_FACTOR)
    sim.add_particles(plate, d / 2, fixed=True)
    sim.add_particles(grains, d / 2, velocity=rng.normal(0.0, 0.05, (n_free, 3)))
    chunk = 0.02
    while sim.time < SOFT_MAX_TIME:
        sim.run(duration=chunk)
        ke = sim.kinetic_energy() / (n_free * mgd)
        _log(f"soft  t={sim.time:.3f} s  KE/(N m g d)={ke:.2e}  rebuilds={sim.rebuilds}",
             verbose)
        if sim.time > 0.15 and ke < SOFT_KE:
            break
    soft_steps, soft_time, soft_ke = sim.step, sim.time, ke

    # --- stage 2: stiffen in steps, then relax with the seed's material ------
    # Jumping straight from kn = 1e4 to 1e6 multiplies the stored elastic
    # energy by 100 (about 0.3 m g d per grain for a 17 d bed) and launches
    # the whole bed off the plate; stiffening by ~3x per stage releases only
    # ~2x the (small) equilibrium energy of the previous stage each time.
    x = sim.positions
    v = sim.velocities
    w = sim.omegas
    fixed = sim.fixed
    ke_hist = []
    for stage, (kn, dt_factor, nsteps) in enumerate(STAGES):
        mat = basalseis.Material(d, DENSITY, kn=kn)   # kn=None: the seed's 2e8 d
        mgd = mat.mass * 9.81 * d
        top = float(x[~fixed, 1].max())
        height = (math.ceil(top / d) + 3) * d
        sim = System(box=(L, height, L), periodic=(True, False, True),
                     gravity=(0.0, -9.81, 0.0), material=mat, dt_factor=dt_factor)
        sim.add_particles(x[fixed], d / 2, fixed=True)
        sim.add_particles(x[~fixed], d / 2, velocity=v[~fixed], omega=w[~fixed])
        final = stage == len(STAGES) - 1
        limit = STIFF_MAX_STEPS if final else nsteps
        while sim.step < limit:
            sim.run(steps=500)
            ke = sim.kinetic_energy() / (n_free * mgd)
            if final:
                ke_hist.append(ke)
            if final and sim.step >= nsteps and ke < STIFF_KE:
                break
        _log(f"stage kn={mat.kn:.0e} dt=t_col/{dt_factor}: {sim.step} steps, "
             f"KE/(N m g d)={ke:.2e}, rebuilds={sim.rebuilds}", verbose)
        x = sim.positions
        v = sim.velocities
        w = sim.omegas
    free = ~sim.fixed
    xs = sim.positions
    ys = np.sort(xs[free, 1])
    surface = float(ys[-side * side:].mean())   # mean height of the top layer's centres
    phi = slab_volume_fraction(xs[free], d / 2, 3 * d, surface - 3 * d, L * L)
    wall = time.perf_counter() - t0
    _log(f"settled: N={sim.n_particles} surface={surface / d:.1f} d phi={phi:.3f} "
         f"KE/(N m g d)={ke:.1e} ({wall:.0f} s)", verbose)
    return dict(
        positions=xs, velocities=sim.velocities, omegas=sim.omegas, fixed=sim.fixed,
        radius=sim.radius, box=np.asarray(sim.box, float),
        meta=json.dumps(dict(
            side=side, n_free=n_free, n_plate=int(sim.fixed.sum()), n=int(sim.n_particles),
            seed=seed, surface_d=surface / d, phi=phi, soft_steps=int(soft_steps),
            soft_time=soft_time, soft_ke_mgd=soft_ke, final_stage_steps=int(sim.step), stages=STAGES,
            stiff_ke_mgd=ke, stiff_ke_history=ke_hist, build_wall_s=wall,
            version=BED_VERSION)),
    )


def bed_system(bed, material):
    """A ``basalseis.dem.System`` holding ``bed`` (from :func:`load_bed`) as the
    benchmarks time it: the seed's dt (t_col/50), the default skin, the plate
    frozen, gravity along -y, periodic in x and z."""
    from basalseis.dem import System

    fixed = bed["fixed"]
    sim = System(box=tuple(bed["box"]), periodic=(True, False, True),
                 gravity=(0.0, -9.81, 0.0), material=material, dt_factor=50, skin=None)
    sim.add_particles(bed["positions"][fixed], bed["radius"][fixed], fixed=True)
    free = ~fixed
    sim.add_particles(bed["positions"][free], bed["radius"][free],
                      velocity=bed["velocities"][free], omega=bed["omegas"][free])
    return sim


def load_bed(name, cache=DEFAULT_CACHE, build=True, verbose=True):
    """The settled bed ``name`` (a key of :data:`BEDS`), from the cache or built."""
    path = bed_path(name, cache)
    if not os.path.exists(path):
        if not build:
            raise FileNotFoundError(path)
        side, n_free = BEDS[name]
        _log(f"building bed {name} ({side} d x {side} d, {n_free} free grains) -> {path}",
             verbose)
        bed = settle_bed(side, n_free, verbose=verbose)
        os.makedirs(cache, exist_ok=True)
        tmp = path + ".tmp.npz"
        np.savez(tmp, **bed)
        os.replace(tmp, path)
    with np.load(path) as z:
        bed = {k: z[k] for k in z.files}
    bed["meta"] = json.loads(str(bed["meta"]))
    bed["path"] = path
    return bed
