"""Build the regime table that ships with basalseis (basalseis/data/regime_table.nc).

Runs the sweep of a sweep file (default ``scenes/sweeps/regime_table.toml``: the
reduced shear cell, 8 d x 8 d x 10 d of 5 mm grains under 2000 Pa, 11 wall
velocities from 4.1e-3 to 13.8 m/s -- global I = V / (height sqrt(P / rho_s)) from
3e-4 to 1 -- two seeds, 0.5 s records at 100 kHz, coarse-grained), builds the table
from its store (``basalseis.regimes.table.build_table``) and writes it, with the
phase-space figure.  Finished runs are skipped, unfinished ones resumed, so the
command can be stopped and started again.  Run:

    python benchmarks/build_regime_table.py                       # the shipped table
    python benchmarks/build_regime_table.py --dry-run             # the runs and their cost
    python benchmarks/build_regime_table.py --holdout scenes/sweeps/regime_table_holdout.toml
    python benchmarks/build_regime_table.py scenes/sweeps/regime_table_seed.toml \\
        --scheduler tcp://host:8786 --out regime_table_seed.nc     # the seed's sizes, on a cluster

``--holdout`` runs a second sweep (runs not in the table: other velocities and
seed) and prints the round trip: each held-out run's inferred I, interval and
regime against its own coarse-grained I.

The cost (``--dry-run``) is an estimate: simulated time per run = settling (about
0.3 s) + stationarity blocks of one shear strain each (H / V; at least 2, at most
the file's max_blocks) + the record, at the 6.7 million particle-steps per second
one core of this project's machine gives the small cell (benchmarks/scene_cost.py).
"""
import argparse
import math
import os
import sys
import time
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
#: Particle-steps per second of one core on the small cell (benchmarks/scene_cost.py, 2-core machine).
RATE = 6.7e6
#: Typical settling time before the stationarity blocks (s, simulated).
SETTLE = 0.3


def cost(scene, duration, sampling_rate, max_blocks):
    """(min, max) simulated seconds and wall seconds on one core for one run."""
    from basalseis.scenes.simulation import steps_per_sample

    d = scene.diameter
    strain = scene.height * d / scene.wall_velocity if getattr(scene, "wall_velocity", 0) else math.sqrt(
        scene.height * d / 9.81)
    dt = 1.0 / (sampling_rate * steps_per_sample(scene, sampling_rate))
    particles = scene.n_grains + 2.2 * scene.size[0] * scene.size[1]
    simulated = [SETTLE + blocks * strain + duration for blocks in (min(2, max_blocks), max_blocks)]
    return simulated, [s / dt * particles / RATE for s in simulated]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("sweep", nargs="*", default=[str(ROOT / "scenes/sweeps/regime_table.toml")],
                        help="sweep files (TOML); the table holds the runs of all of them")
    parser.add_argument("--out", default=str(ROOT / "basalseis/data/regime_table.nc"), help="table (netCDF)")
    parser.add_argument("--figure", default=str(ROOT / "docs/phase_space.png"), help="phase-space figure (PNG)")
    parser.add_argument("--scheduler", help="dask scheduler address (default: a LocalCluster here)")
    parser.add_argument("--workers", type=int, default=None, help="LocalCluster workers (default: one per core)")
    parser.add_argument("--holdout", nargs="+", help="sweep files of runs not in the table, for the round trip")
    parser.add_argument("--dry-run", action="store_true", help="list the runs and their cost, run nothing")
    parser.add_argument("--coherence", action="store_true",
                        help="store each row's coherence model from its force tiles (build_table(coherence=True), "
                             "for infer_regime(upscaling='coherence'))")
    parser.add_argument("--include-unsteady", nargs="*", metavar="KIND", default=None,
                        help="keep runs that did not pass the stationarity test within max_blocks: all of "
                             "them, or those of the scene kinds named (e.g. shear_cell)")
    args = parser.parse_args()

    import basalseis
    from basalseis import scenes
    from basalseis.regimes import table as regime_table
    from basalseis.regimes import sweep as sweeps

    warnings.simplefilter("ignore", scenes.SmallDomainWarning)
    plans = []
    total = [0.0, 0.0]
    for path in args.sweep:
        settings = sweeps.read_sweep(path)
        store, cells = settings.pop("store"), settings.pop("scenes")
        duration, rate = settings.get("duration", 1.0), settings.get("sampling_rate", 100e3)
        max_blocks = settings.get("max_blocks", 20)
        print(f"{len(cells)} runs from {path} into {store}")
        for cell in cells:
            simulated, wall = cost(cell, duration, rate, max_blocks)
            total = [t + w for t, w in zip(total, wall)]
            record = {k: v for k, v in settings.items() if k not in ("duration", "sampling_rate", "retries")}
            print(f"  {sweeps.run_id(cell, duration, rate, **record)}: {simulated[0]:.2f} to "
                  f"{simulated[1]:.2f} s simulated, {wall[0] / 3600:.2f} to {wall[1] / 3600:.2f} core-hours")
        plans.append((path, store, cells, settings, duration, rate))
    workers = os.cpu_count() or 1
    print(f"total {total[0] / 3600:.1f} to {total[1] / 3600:.1f} core-hours "
          f"({total[0] / 3600 / workers:.1f} to {total[1] / 3600 / workers:.1f} h on {workers} cores)")
    if args.dry_run:
        return
    start = time.perf_counter()
    runs, sources = {}, []
    for path, store, cells, settings, duration, rate in plans:
        sweeps.sweep(cells, store, client=args.scheduler, n_workers=args.workers, errors="warn", **settings)
        runs.update(sweeps.open_runs(store))
        sources.append(f"{os.path.relpath(path, ROOT)} ({len(cells)} runs of {duration:g} s at {rate:g} Hz)")
    unsteady = False if args.include_unsteady is None else (args.include_unsteady or True)
    table = regime_table.build_table(runs, include_unsteady=unsteady, source="; ".join(sources),
                                     coherence=args.coherence)
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    table.to_netcdf(args.out)
    print(f"{table.sizes['run']} rows -> {args.out} ({(time.perf_counter() - start) / 3600:.2f} h)")
    import matplotlib

    matplotlib.use("Agg")
    Path(args.figure).parent.mkdir(parents=True, exist_ok=True)
    basalseis.plot.phase_space_table(table).savefig(args.figure, dpi=120)
    print(f"figure -> {args.figure}")
    if args.holdout:
        held_runs = {}
        for path in args.holdout:
            held = sweeps.read_sweep(path)
            sweeps.sweep(held.pop("scenes"), held["store"], client=args.scheduler, n_workers=args.workers,
                         errors="warn", **{k: v for k, v in held.items() if k != "store"})
            held_runs.update(sweeps.open_runs(held["store"]))
        check = regime_table.build_table(held_runs, include_unsteady=unsteady)
        print("| run | I (coarse-grained) | I inferred | 68 % interval | regime | flags |")
        print("|---|---|---|---|---|---|")
        for scene in np.unique(check["scene"].values):
            rows = check.isel(run=np.flatnonzero(check["scene"].values == scene))
            estimate = basalseis.infer_regime(rows["fluctuation"].values, rows["mean_frequency"].values,
                                              diameter=rows["diameter"].values, kn=rows["kn"].values,
                                              density=rows["density"].values, table=table, scene=str(scene))
            for i, rid in enumerate(rows["run"].values):
                flags = [n for n in ("outside_table", "ambiguous", "undecidable")
                         if bool(getattr(estimate, n)[i])]
                lo, hi = estimate.interval[i]
                print(f"| {rid} | {float(rows['inertial_number'][i]):.3g} | {estimate.inertial_number[i]:.3g} | "
                      f"{lo:.3g} to {hi:.3g} | {estimate.regime[i]} | {', '.join(flags)} |")


if __name__ == "__main__":
    sys.exit(main())
