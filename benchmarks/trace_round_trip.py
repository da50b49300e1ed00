"""Round trip of the inverse from synthetic seismograms of held-out DEM runs.

For every finished shear-cell run of the given sweep stores (default: the
held-out shear cells of the shipped quick regime table, 5 mm and 0.5 mm, and
the quasi-static one, all on the default plate of relief 0.8 d; the relief-0.5
table's holdouts are the stores without ``_rough``), it

1. upscales the plate's normal force to a footprint of ``--footprint`` m^2
   (``basalseis.analysis.upscale.field_force``, uncorrelated forcing, seed Eq. P_sc);
2. synthesises the vertical trace of a 5 Hz geophone (``geophone-5hz``, counts)
   through Rayleigh waves (``RayleighGreen``, Tsai et al. 2012) for two
   stations: a field station (100 m, 250 Hz: band 5-100 Hz) and a near-field
   station sampled fast (``--near`` m, 2 kHz: band 10-800 Hz).  Faster
   near-field stations do not help: the path's attenuation takes |T| below
   the deconvolution's water level within a few kHz at 1 m (within 1 kHz at
   10 m), and the recovered force is zero there (``from_trace`` notes it);
3. inverts each trace with ``basalseis.regimes.inverse.from_trace`` (normal stress
   given, so Lambda and f_mean over the band are used) against the table
   (default the shipped one), and prints the inferred I, its 68 % interval,
   the regime and the flags next to the run's coarse-grained I.

Run (after building the held-out stores with benchmarks/build_regime_table.py):

    NUMBA_NUM_THREADS=1 python benchmarks/trace_round_trip.py [STORE ...]
        [--table FILE] [--footprint 4.0] [--near 1.0]

No DEM runs here; each row takes a second or two.  A station that would get
fewer than 32 samples of a record is skipped (the 0.5 mm runs' 20 ms records
give 5 samples at 250 Hz).  No assertions: a measurement.
"""
import argparse
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
STORES = [ROOT / "scenes/sweeps/regime_table_quick_rough_holdout",
          ROOT / "scenes/sweeps/regime_table_quick_05mm_rough_holdout",
          ROOT / "scenes/sweeps/regime_table_quick_qs_rough_holdout"]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("stores", nargs="*", default=[str(s) for s in STORES])
    parser.add_argument("--table", default=None, help="regime table (default: the shipped one)")
    parser.add_argument("--footprint", type=float, default=4.0, help="footprint area (m^2)")
    parser.add_argument("--near", type=float, default=1.0, help="near-field distance (m)")
    args = parser.parse_args()

    from basalseis.regimes import inverse, table as regime_table, sweep
    from basalseis.seismic import inventory, synthesize
    from basalseis.seismic.green import RayleighGreen
    from basalseis.seismic.response import instrument_response
    from basalseis.analysis.upscale import UncorrelatedForcingWarning, field_force

    table = regime_table.load_table(args.table)
    stations = [("field", 100.0, 250.0, (5.0, 100.0)), ("near", args.near, 2e3, (10.0, 800.0))]
    print("| run | d (mm) | I (coarse-grained) | station | band (Hz) | I inferred | 68 % interval | "
          "regime (true) | flags |")
    print("|---|---|---|---|---|---|---|---|---|")
    for store in args.stores:
        if not Path(store).exists():
            print(f"(no store {store}: build it first)")
            continue
        runs = sweep.open_runs(store)
        held = regime_table.build_table(runs, include_unsteady=True)
        held = held.isel(run=[k for k, kind in enumerate(held["scene"].values) if kind == "shear_cell"])
        for k, rid in enumerate(held["run"].values):
            ds = runs[str(rid)].load()
            d = float(ds.attrs["diameter"])
            true_i = float(held["inertial_number"][k])
            # the mean basal normal stress: the confining pressure plus the bed's weight per area
            # (8 d x 8 d x 10 d of 5 mm grains: 2000 + ~310 Pa), as a field user would take it
            stress = float(ds["force_y"].mean()) / float(ds.attrs["plate_area"])
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", UncorrelatedForcingWarning)
                field = field_force(ds, args.footprint, seed=0)
                for name, distance, rate, band in stations:
                    samples = int(field.sizes["time"] * rate / float(field.attrs["sampling_rate"]))
                    if samples < 32:
                        print(f"| {rid} | {d * 1e3:g} | {true_i:.3g} | {name} ({distance:g} m, "
                              f"{rate:g} Hz) | - | - | - | - | record too short: {samples} samples |")
                        continue
                    green = RayleighGreen(distance=distance)
                    resp = instrument_response("geophone-5hz", digitizer_gain=4e5, sampling_rate=rate)
                    st = synthesize(field, None, green, response=resp, output="COUNTS", sampling_rate=rate)
                    usable = (max(2.0 * rate / st[0].stats.npts, 0.5), 0.8 * rate / 2)
                    use = (max(band[0], usable[0]), min(band[1], usable[1]))
                    est = inverse.from_trace(st, inventory(st), green, footprint_area=args.footprint,
                                             diameter=d, band=use, kn=float(ds.attrs["kn"]),
                                             density=float(ds.attrs["density"]),
                                             normal_stress=stress, table=table)
                    flags = [f for f in ("outside_table", "ambiguous", "undecidable") if getattr(est, f)]
                    lo, hi = est.interval
                    print(f"| {rid} | {d * 1e3:g} | {true_i:.3g} | {name} ({distance:g} m, {rate:g} Hz) | "
                          f"{use[0]:.3g}-{use[1]:.3g} | {est.inertial_number:.3g} | {lo:.3g} to {hi:.3g} | "
                          f"{est.regime} ({regime_table.regime_of(true_i)}) | {', '.join(flags)} |",
                          flush=True)


if __name__ == "__main__":
    main()
