"""The ``basalseis`` command line."""
import argparse
import sys
import time


def _demo(args):
    """Default scene until the full pipeline exists: a bed poured and settled on
    a rough frozen plate, then an impact sweep; prints the figures."""
    import numpy as np

    from .dem import Material, System
    from .dem.packing import bumpy_plate, loose_lattice, slab_volume_fraction

    d = 0.005
    print("basalseis demo: settling bed on a bumpy force plate, then binary impacts")
    print(f"  grains: d = {d * 1e3:g} mm, rho = 1050 kg/m^3, e_n = 0.6, mu = 0.53 (seed Table 1)")
    n_side, n = (6, 300) if args.quick else (10, 2000)
    mat = Material(d, 1050.0, kn=1e4)
    height = 2.2 * n / (0.3 * n_side**2 / (np.pi / 6)) * d + 3 * d
    sim = System(box=(n_side * d, height + 2 * d, n_side * d), periodic=(True, False, True),
                 material=mat)
    sim.add_particles(bumpy_plate(n_side * d, n_side * d, d, seed=1), d / 2, fixed=True)
    bed = loose_lattice([0, 2 * d, 0], [n_side * d, height, n_side * d], d, n=n, seed=2)
    sim.add_particles(bed, d / 2)
    free = ~sim.fixed
    weight = sim.masses[free].sum() * 9.81
    t0 = time.perf_counter()
    for _ in range(40 if not args.quick else 15):
        sim.run(duration=0.01)
        if sim.kinetic_energy() < 1e-6 * weight * d:
            break
    wall = time.perf_counter() - t0
    settle_steps = sim.step
    loads = []
    for _ in range(20):  # time-mean plate load over 2000 steps
        sim.run(steps=100)
        loads.append(-sim.forces[sim.fixed].sum(axis=0)[1])
    load = float(np.mean(loads))
    top = np.sort(sim.positions[free, 1])[-n_side**2 // 2:].mean()
    phi = slab_volume_fraction(sim.positions[free], d / 2, 3 * d, top - 3 * d,
                               sim.box[0] * sim.box[2])
    print(f"  settled {n} grains (kn = {mat.kn:g} N/m, dt = {sim.dt:.3g} s) in {settle_steps} steps, "
          f"{wall:.1f} s wall, {settle_steps * sim.n_particles / wall:.3g} particle-steps/s")
    print(f"  packing fraction Phi = {phi:.3f}; time-mean plate load / bed weight = "
          f"{load / weight:.4f}")
    print("  head-on impacts at dt_factor 100 (restitution measured vs e_n):")
    for e in (0.05, 0.6, 0.99):
        mat = Material(d, 1050.0, restitution=e, friction=0.0)
        imp = System(box=(0.05, 0.05, 0.05), gravity=(0, 0, 0), material=mat, dt_factor=100)
        imp.add_particles([[0.02, 0.025, 0.025], [0.02 + d + 2.6 * imp.dt, 0.025, 0.025]],
                          d / 2, velocity=[[0.5, 0, 0], [-0.5, 0, 0]])
        imp.run(duration=3 * mat.collision_time)
        v = imp.velocities
        print(f"    e_n = {e:<5g} measured {v[1, 0] - v[0, 0]:.5f}")
    return 0


def _run(args):
    """Run a scene file through basalseis.simulate and print a short summary."""
    import inspect
    import os
    import warnings
    from pathlib import Path

    from .scenefile import check_run, read_run
    from .simulation import simulate

    try:
        scene, run = read_run(args.scene)
        flags = {"duration": args.duration, "sample_rate": args.sample_rate,
                 "sampling": args.sampling}
        run.update({k: v for k, v in flags.items() if v is not None})
        if args.out is not None:
            run["out"] = args.out
        run.setdefault("out", Path(args.scene).with_suffix(".nc").name)
        defaults = inspect.signature(simulate).parameters
        for key in ("duration", "sample_rate", "sampling"):
            run.setdefault(key, defaults[key].default)
        check_run(run, source="command line")
    except (OSError, ValueError) as exc:
        args.parser.exit(2, f"basalseis run: error: {exc}\n")

    out = os.fspath(run["out"])
    duration, sample_rate = run["duration"], run["sample_rate"]
    print(f"basalseis run: {scene.kind} from {args.scene}, d = {scene.diameter:g} m, "
          f"{scene.size[0]} d x {scene.size[1]} d x {scene.height:g} d, {scene.n_grains} grains")
    print(f"  recording {duration:g} s at {sample_rate:g} Hz "
          f"({run['sampling']}) to {out}"
          f"{' (resuming)' if args.resume else ''}")
    with warnings.catch_warnings():
        warnings.simplefilter("default")  # show each warning (small domain, steady state) once
        ds = simulate(scene, duration=duration, sample_rate=sample_rate, out=out,
                      progress=not args.no_progress, resume=args.resume,
                      sampling=run["sampling"])
    steady = "steady" if ds.attrs.get("steady", 1) else "NOT steady (see the warning)"
    print(f"  {ds.sizes['time']} samples; mean force_y = {float(ds['force_y'].mean()):.6g} N; "
          f"mu_w = {ds.attrs.get('mu_w', float('nan')):.4g}; {steady}")
    print(f"  written to {os.path.abspath(out)}")
    return 0


def main(argv=None):
    """Entry point of the ``basalseis`` console script."""
    parser = argparse.ArgumentParser(
        prog="basalseis",
        description="Granular-flow physics to seismology: DEM basal forces, spectra and "
                    "synthetic seismograms.")
    from . import __version__
    parser.add_argument("--version", action="version", version=f"basalseis {__version__}")
    sub = parser.add_subparsers(dest="command")
    demo = sub.add_parser("demo", help="run the default scene and print its figures")
    demo.add_argument("--quick", action="store_true", help="a smaller, faster version (CI)")
    demo.set_defaults(func=_demo)
    run = sub.add_parser(
        "run", help="run a scene file (TOML) and record its force plate to netCDF",
        description="Run a scene file (see basalseis.scenefile and scenes/*.toml): bring it to a "
                    "steady state, record the force plate and write it to netCDF.  Flags "
                    "override the file's [run] table; without either, 1 s at 100 kHz.")
    run.add_argument("scene", help="scene file (TOML)")
    run.add_argument("--duration", type=float, metavar="S", help="length of the record [s]")
    run.add_argument("--sample-rate", type=float, metavar="HZ",
                     help="sampling rate of the force plate [Hz]")
    run.add_argument("--sampling", choices=("instantaneous", "mean"),
                     help="force at each sample instant (default) or its interval mean")
    run.add_argument("-o", "--out", metavar="FILE.nc",
                     help="netCDF output (default: the scene file's name with .nc, in the "
                          "current folder)")
    run.add_argument("--resume", action="store_true",
                     help="continue a killed run from the checkpoint beside the output")
    run.add_argument("--no-progress", action="store_true", help="no progress bars")
    run.set_defaults(func=_run, parser=run)
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 0
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())
