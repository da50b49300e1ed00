"""The ``basalseis`` command line."""
import argparse
import sys
import time

__all__ = ["main"]


#: The demo's scene: a small dry shear cell of the seed's 5 mm grains (seed Table 1) under
#: 2000 Pa, 8 d x 8 d x 10 d (the seed's: 40 d x 40 d x 20 d), dt = t_col / 10 (MFiX's
#: smallest; the seed's is t_col / 50), the cell and time step of the shipped regime table's
#: sweep (scenes/sweeps/regime_table_quick.toml) with a seed that is not in it.
DEMO_SCENE = dict(diameter=0.005, wall_velocity=1.38, pressure=2000.0, size=(8, 8), height=10,
                  dt_factor=10.0, seed=2)
#: Record length [s] and strain units to the steady state, full and --quick.
DEMO_RECORD = {"full": (1.0, 3), "quick": (0.1, 1)}
#: The field step: footprint [m^2], station distance [m], sensor and its sampling rate [Hz].
DEMO_FOOTPRINT, DEMO_DISTANCE, DEMO_SENSOR, DEMO_RATE = 4.0, 100.0, "geophone-5hz", 250.0
#: 24-bit digitiser over +-2.5 V [counts/V].
DEMO_DIGITIZER_GAIN = 2**23 / 2.5


def _notes(caught):
    """Print the warnings a step issued, once each, as notes."""
    seen = set()
    for w in caught:
        text = f"{w.category.__name__}: {w.message}"
        if text not in seen:
            seen.add(text)
            print(f"    note: {text}")


def _demo_estimate(label, est):
    lo, hi = est.interval
    flags = [n for n in ("outside_table", "ambiguous", "undecidable", "missing") if getattr(est, n)]
    print(f"  {label}: I = {est.inertial_number:.3g} (68 %: {lo:.3g} to {hi:.3g}), {est.regime}; "
          f"flags: {', '.join(flags) if flags else 'none'}")
    print(f"    metrics used: {', '.join(est.metrics)}"
          + ("" if est.band is None else f" over {est.band[0]:.3g}-{est.band[1]:.3g} Hz"))
    for note in est.notes:
        print(f"    note: {note}")


def _demo(args):
    """The whole pipeline on a small dry shear cell: DEM force record -> spectra and Lambda ->
    a 4 m^2 footprint -> a 5 Hz geophone at 100 m (miniSEED, StationXML, spectrogram) -> the
    inferred regime, against the run's coarse-grained inertial number."""
    import math
    import os
    import warnings
    from pathlib import Path

    import numpy as np

    from . import plot
    from .analysis import spectra
    from .regimes import table as regime_table
    from .regimes.inverse import from_trace, infer_regime
    from .analysis.rheology import rheology
    from .scenes.scenefile import write_scene
    from .scenes.geometry import shear_cell
    from .seismic import inventory, synthesize
    from .seismic.green import RayleighGreen
    from .seismic.response import instrument_response
    from .scenes.simulation import simulate
    from .analysis.upscale import UncorrelatedForcingWarning, field_force

    if args.table is not None and not os.path.isfile(args.table):
        args.parser.exit(2, f"basalseis demo: error: --table {args.table}: no such file\n")
    try:  # before the run, so that a bad table fails at once
        table = regime_table.load_table(args.table)
    except FileNotFoundError as exc:
        table, missing = None, exc
    except (OSError, ValueError) as exc:
        args.parser.exit(2, f"basalseis demo: error: --table {args.table}: {exc}\n")
    out = Path(args.out)
    if out.is_dir() and any(out.iterdir()) and not args.overwrite:
        args.parser.exit(2, f"basalseis demo: error: -o {args.out} already holds files (an earlier demo?); "
                            f"choose another -o folder or pass --overwrite\n")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        args.parser.exit(2, f"basalseis demo: error: -o {args.out}: {exc}\n")
    duration, max_blocks = DEMO_RECORD["quick" if args.quick else "full"]
    start = time.perf_counter()

    def wrote(kind, path):
        print(f"  wrote {kind:12s} {os.path.abspath(path)}")

    # 1. The DEM run
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        cell = shear_cell(**DEMO_SCENE)
    mat = cell.material
    rate = 100e3
    global_i = cell.shear_rate * cell.diameter / math.sqrt(cell.pressure / mat.density)
    print(f"basalseis demo{' --quick' if args.quick else ''}: output in {os.path.abspath(out)}")
    print(f"[1] DEM shear cell: {cell.size[0]} d x {cell.size[1]} d x {cell.height:g} d of "
          f"{cell.diameter * 1e3:g} mm grains ({cell.n_grains} grains), rho_s = {mat.density:g} kg/m^3, "
          f"e_n = {mat.restitution:g}, mu = {mat.friction:g}, k_n = {mat.kn:.3g} N/m")
    print(f"    P = {cell.pressure:g} Pa, V = {cell.wall_velocity:g} m/s (global I = V d / (H sqrt(P/rho_s)) "
          f"= {global_i:.3g}), dt = t_col / {cell.dt_factor:g}; at most {max_blocks} strain unit(s) to "
          f"steady state, then {duration:g} s at {rate / 1e3:g} kHz, coarse-grained")
    _notes(caught)
    wrote("scene", write_scene(cell, out / "scene.toml", run={"duration": duration, "sampling_rate": rate}))
    t0 = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        ds = simulate(cell, duration=duration, sampling_rate=rate, max_blocks=max_blocks, rheology=True,
                      progress=sys.stderr.isatty())
        rh = rheology(ds)
    i_cg, i_err = float(rh["inertial_number"]), float(rh["inertial_number_stderr"])
    ds.attrs["inertial_number"] = i_cg  # so that the upscaling can check its assumption
    print(f"    {ds.sizes['time']} samples after {ds.attrs['steady_blocks']} strain unit(s) "
          f"({'steady' if ds.attrs['steady'] else 'not steady by the stationarity test'}), "
          f"{time.perf_counter() - t0:.0f} s wall")
    _notes(caught)
    print(f"    plate: <F_y> = {float(ds['force_y'].mean()):.4g} N on {ds.attrs['plate_area']:.3g} m^2 "
          f"(P A = {cell.pressure * ds.attrs['plate_area']:.4g} N), mu_w = {ds.attrs['mu_w']:.3g}")
    print(f"    coarse-grained bed: I = {i_cg:.3g} +- {i_err:.2g}, Phi = {float(rh['bed_solid_fraction']):.3f}, "
          f"mu = {float(rh['effective_friction']):.3g}, Theta = {float(rh['dimensionless_temperature']):.3g} "
          f"({rh.attrs['n_snapshots']} snapshots), regime {regime_table.regime_of(i_cg)}")
    ds.to_netcdf(out / "run.nc")
    wrote("force record", out / "run.nc")

    # 2. Spectra and Lambda
    d = cell.diameter
    fmin = spectra.fmin_for_diameter(d)
    lam = spectra.fluctuation(ds, fmin=fmin)
    fmean = spectra.mean_frequency(ds)
    fc = spectra.corner_frequency(ds)
    tau = spectra.particle_timescale(d, mat.kn, mat.density)
    print(f"[2] spectra of force_y: Lambda = {lam:.3g} ({fmin:g} Hz to {rate / 2e3:g} kHz), "
          f"f_mean = {fmean:.4g} Hz, f_c = {fc:.4g} Hz, tau_p = {tau:.3g} s "
          f"(f_mean tau_p = {fmean * tau:.3g}, f_c tau_p = {fc * tau:.3g})")
    fig = plot.psd([ds])
    fig.savefig(out / "force_psd.png", dpi=120)
    wrote("force PSD", out / "force_psd.png")

    # 3. Upscaling and the seismogram
    t0 = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        field = field_force(ds, DEMO_FOOTPRINT, seed=0)
    print(f"[3] footprint {DEMO_FOOTPRINT:g} m^2 = {field.attrs['area_ratio']:.4g} plates "
          f"({field.attrs['method']}, seed Eq. P_sc): <F> = {float(field.mean()):.4g} N, "
          f"rms fluctuation {float(field.std()):.3g} N; uncorrelated-forcing assumption: "
          f"{field.attrs['uncorrelated_forcing_assumption']}")
    _notes(caught)
    green = RayleighGreen(distance=DEMO_DISTANCE)
    resp = instrument_response(DEMO_SENSOR, digitizer_gain=DEMO_DIGITIZER_GAIN, sampling_rate=DEMO_RATE)
    st = synthesize(field, None, green, response=resp, output="COUNTS", sampling_rate=DEMO_RATE)
    inv = inventory(st)
    tr = st[0]
    print(f"    {DEMO_SENSOR} at {DEMO_DISTANCE:g} m (Rayleigh waves, Tsai et al. 2012), "
          f"{DEMO_RATE:g} Hz: {tr.id}, {tr.stats.npts} samples, rms {float(np.sqrt(np.mean(tr.data ** 2))):.4g} "
          f"counts ({time.perf_counter() - t0:.1f} s wall)")
    stem = ".".join(p for p in (tr.stats.network, tr.stats.station, tr.stats.location, tr.stats.channel) if p)
    st.write(os.fspath(out / f"{stem}.mseed"), format="MSEED")
    wrote("miniSEED", out / f"{stem}.mseed")
    inv.write(os.fspath(out / f"{stem}.xml"), format="STATIONXML")
    wrote("StationXML", out / f"{stem}.xml")
    segment = max(8, min(64, tr.stats.npts // 8)) / DEMO_RATE  # a few segments even in a short record
    plot.trace_spectrogram(st, segment_duration=segment).savefig(out / f"{stem}.png", dpi=120)
    wrote("spectrogram", out / f"{stem}.png")

    # 4. The inverse
    if table is None:
        print(f"[4] inference skipped: {missing} (to the demo: --table FILE)")
        print(f"done in {time.perf_counter() - start:.0f} s")
        return 0
    print(f"[4] inferred regime (table of {table.sizes['run']} runs), against the coarse-grained "
          f"I = {i_cg:.3g} +- {i_err:.2g} ({regime_table.regime_of(i_cg)}):")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UncorrelatedForcingWarning)  # from_trace's notes say it
        plate = infer_regime(fluctuation=lam, mean_frequency=fmean, diameter=d, kn=mat.kn,
                             density=mat.density, footprint_area=ds.attrs["plate_area"], table=table)
        _demo_estimate("from the plate's Lambda and f_mean", plate)
        # the mean basal normal stress a field user would give (rho g h cos(slope)): here the
        # confining pressure plus the bed's weight per area, i.e. the plate's mean load per area
        stress = float(ds["force_y"].mean()) / float(ds.attrs["plate_area"])
        trace = from_trace(st, inv, green, footprint_area=DEMO_FOOTPRINT, diameter=d, kn=mat.kn,
                           density=mat.density, normal_stress=stress, table=table)
        _demo_estimate("from the seismogram", trace)
    fig = plot.phase_space_table(table, plate)
    fig.savefig(out / "phase_space.png", dpi=120)
    wrote("phase space", out / "phase_space.png")
    print(f"done in {time.perf_counter() - start:.0f} s")
    return 0


def _run(args):
    """Run a scene file through basalseis.simulate and print a short summary."""
    import inspect
    import os
    import warnings
    from pathlib import Path

    from .scenes.scenefile import check_run, read_run
    from .scenes.simulation import simulate

    try:
        scene, run = read_run(args.scene)
        flags = {"duration": args.duration, "sampling_rate": args.sampling_rate,
                 "sampling": args.sampling}
        run.update({k: v for k, v in flags.items() if v is not None})
        if args.out is not None:
            run["out"] = args.out
        run.setdefault("out", Path(args.scene).with_suffix(".nc").name)
        defaults = inspect.signature(simulate).parameters
        for key in ("duration", "sampling_rate", "sampling"):
            run.setdefault(key, defaults[key].default)
        check_run(run, source="command line")
    except (OSError, ValueError) as exc:
        args.parser.exit(2, f"basalseis run: error: {exc}\n")

    out = os.fspath(run["out"])
    duration, sampling_rate = run["duration"], run["sampling_rate"]
    print(f"basalseis run: {scene.kind} from {args.scene}, d = {scene.diameter:g} m, "
          f"{scene.size[0]} d x {scene.size[1]} d x {scene.height:g} d, {scene.n_grains} grains")
    print(f"  recording {duration:g} s at {sampling_rate:g} Hz "
          f"({run['sampling']}) to {out}"
          f"{' (resuming)' if args.resume else ''}")
    again = f"basalseis run {args.scene} --resume" + (f" -o {args.out}" if args.out is not None else "")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("default")  # show each warning (small domain, steady state) once
            ds = simulate(scene, duration=duration, sampling_rate=sampling_rate, out=out,
                          progress=not args.no_progress, resume=args.resume, overwrite=args.overwrite,
                          sampling=run["sampling"])
    except KeyboardInterrupt:
        print(file=sys.stderr)
        if os.path.exists(out + ".checkpoint.npz") or os.path.exists(out + ".runup.npz"):
            args.parser.exit(130, f"basalseis run: interrupted; what was recorded is kept in {out} and its "
                                  f"checkpoint. Continue with: {again}\n")
        args.parser.exit(130, "basalseis run: interrupted before the first checkpoint; nothing to resume\n")
    except FileExistsError as exc:
        args.parser.exit(2, f"basalseis run: error: {exc}\n")
    except (OSError, ValueError) as exc:
        args.parser.exit(2, f"basalseis run: error: {exc}\n")
    steady = "steady" if ds.attrs.get("steady", 1) else "NOT steady (see the warning)"
    print(f"  {ds.sizes['time']} samples; mean force_y = {float(ds['force_y'].mean()):.6g} N; "
          f"mu_w = {ds.attrs.get('mu_w', float('nan')):.4g}; {steady}")
    print(f"  written to {os.path.abspath(out)}")
    return 0


class _RenamedFlag(argparse.Action):
    """An old spelling of a flag (``new``): stores into the same place, with a DeprecationWarning
    printed to stderr.  Hidden from ``--help`` (``help=argparse.SUPPRESS``)."""

    def __init__(self, option_strings, dest, new, **kwargs):
        super().__init__(option_strings, dest, **kwargs)
        self.new = new

    def __call__(self, parser, namespace, values, option_string=None):
        print(f"{parser.prog}: DeprecationWarning: {option_string} is now called {self.new}; the old name "
              f"goes in a later release", file=sys.stderr)
        setattr(namespace, self.dest, values)


def _positive_float(text):
    """argparse type: a finite number > 0."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not (value > 0 and value != float("inf")):
        raise argparse.ArgumentTypeError(f"must be a finite number > 0; got {text}")
    return value


def _station_outputs(args, command, suffix):
    """The output folder and the miniSEED, StationXML and PNG paths of a station's files.

    Exits (status 2) before any work when one of them exists and ``--overwrite`` was not
    given: nothing is overwritten unasked."""
    import os
    from pathlib import Path

    out = Path(args.out)
    stem = ".".join(p for p in (args.network, args.station, args.location) if p) + suffix
    paths = {"mseed": out / f"{stem}.mseed", "xml": out / f"{stem}.xml", "png": out / f"{stem}.png"}
    present = [os.fspath(p) for p in paths.values() if p.exists()]
    if present and not args.overwrite:
        args.parser.exit(2, f"basalseis {command}: error: {', '.join(present)} already exist(s); choose another "
                            f"-o folder or station code, or pass --overwrite\n")
    return out, paths


def _write_station_files(args, command, out, paths, stream, inventory, figure):
    """Write a station's miniSEED, StationXML and PNG figure into ``out`` (created if needed)."""
    import os

    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        args.parser.exit(2, f"basalseis {command}: error: -o {args.out}: {exc}\n")
    stream.write(os.fspath(paths["mseed"]), format="MSEED")
    inventory.write(os.fspath(paths["xml"]), format="STATIONXML")
    figure.savefig(paths["png"], dpi=150)


def _synth(args):
    """Synthetic seismogram of a run file: miniSEED, StationXML and a spectrogram PNG."""
    import os
    import warnings

    import xarray as xr

    from ._deprecation import sampling_rate_of

    out, paths = _station_outputs(args, "synth", "")
    try:
        from .seismic import response as seismic_response
        from .seismic import synthesis

        sensor = None if args.sensor == "none" else args.sensor
        preset = None
        if sensor is not None:
            seismic_response.instrument_response(sensor)  # unknown names fail here, listing the known ones
            preset = seismic_response.SENSORS[sensor]
        rate = args.sampling_rate or (preset.sampling_rate if preset is not None else 250.0)
        if args.output == "COUNTS" and sensor is None:
            raise ValueError("--output COUNTS needs a --sensor")
        ds = xr.load_dataset(args.run)
        force = ds
        if args.footprint is not None:
            from .analysis.upscale import field_force

            present = [c for c in ("x", "y", "z") if f"force_{c}" in ds.data_vars]
            with warnings.catch_warnings():
                warnings.simplefilter("default")  # say once if I <= 0.26 makes the scaling doubtful
                fields = {"force_y": field_force(ds, args.footprint, seed=args.seed, component="y",
                                                 upscaling=args.upscaling)}
                # "sum" draws the same segments for every component (they stay coherent); random-phase
                # "synthesis" gets its own phases per component, so the components are independent
                offset = 1 if fields["force_y"].attrs["method"] == "synthesis" else 0
                for k, c in enumerate(c for c in present if c != "y"):
                    fields[f"force_{c}"] = field_force(ds, args.footprint, seed=args.seed + offset * (k + 1),
                                                       component=c, upscaling=args.upscaling)
            force = xr.Dataset(fields, attrs={"sampling_rate": float(sampling_rate_of(ds.attrs))})
        from .seismic.green import RayleighGreen

        green = RayleighGreen(distance=args.distance, azimuth=args.azimuth)
        resp = None
        if sensor is not None:
            resp = seismic_response.instrument_response(sensor, digitizer_gain=args.digitizer_gain,
                                                        sampling_rate=rate)
        st = synthesis.synthesize(force, None, green, response=resp, output=args.output, network=args.network,
                                  station=args.station, location=args.location, sampling_rate=rate,
                                  components=args.components)
        inv = synthesis.inventory(st)
    except (OSError, ValueError, KeyError, ImportError) as exc:
        args.parser.exit(2, f"basalseis synth: error: {exc}\n")

    from .plot import trace_spectrogram

    _write_station_files(args, "synth", out, paths, st, inv, trace_spectrogram(st))
    seed_unit = st[0].stats.basalseis["units"]
    unit = {"M/S": "m/s", "M": "m", "M/S**2": "m/s^2", "COUNTS": "counts"}.get(seed_unit, seed_unit)
    area = (f"{args.footprint:g} m^2 footprint ({args.upscaling})" if args.footprint is not None
            else "the plate as recorded")
    print(f"basalseis synth: {args.run}, {area}, {type(green).__name__} at {args.distance:g} m, "
          f"sensor {args.sensor}, {rate:g} Hz")
    for tr in st:
        print(f"  {tr.id}: {tr.stats.npts} samples, rms {float((tr.data ** 2).mean()) ** 0.5:.4g} {unit}")
    for kind, path in paths.items():
        print(f"  {kind:5s} {os.path.abspath(path)}")
    return 0


def _sweep(args):
    """Run a sweep file: its scenes as dask.distributed tasks, one netCDF file each in its store."""
    import collections
    import os
    import warnings

    try:
        from .regimes import sweep as sweeps

        settings = sweeps.read_sweep(args.sweep)
        scenes, store = settings.pop("scenes"), settings.pop("store")
        store = args.store or store
        retries = settings.pop("retries", 2) if args.retries is None else args.retries
        planned = sweeps.plan(scenes, store, **settings)
    except (OSError, ValueError) as exc:
        args.parser.exit(2, f"basalseis sweep: error: {exc}\n")
    states = collections.Counter(planned["status"].values.tolist())
    where = args.scheduler or ("a LocalCluster on this machine"
                               + (f" ({args.workers} workers)" if args.workers else ""))
    print(f"basalseis sweep: {planned.sizes['run']} runs from {args.sweep} into "
          f"{planned.attrs['store']}")
    print(f"  {states['finished']} finished, {states['partial']} partial, {states['pending']} "
          f"pending{'' if args.dry_run else '; on ' + where}")
    if args.dry_run:
        for rid, state in zip(planned["run"].values, planned["status"].values):
            print(f"  {state:9s} {rid}")
        return 0
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("default")  # each warning (small domain, steady state) once
            runs = sweeps.sweep(scenes, store, client=args.scheduler, retries=retries,
                                n_workers=args.workers, progress=not args.no_progress,
                                errors="warn", **settings)
    except (ImportError, OSError, ValueError) as exc:
        args.parser.exit(2, f"basalseis sweep: error: {exc}\n")
    done = collections.Counter(runs["status"].values.tolist())
    print(f"  ran {done['ran']}, resumed {done['resumed']}, skipped {done['skipped']}, "
          f"failed {done['failed']}")
    print(f"  manifest: {os.path.join(runs.attrs['store'], sweeps.MANIFEST)}")
    return 1 if done["failed"] else 0


def _passing(args):
    """A flow front passing a station: miniSEED, StationXML and a spectrogram figure (basalseis.seismic.channel)."""
    import os
    import warnings

    import numpy as np

    out, paths = _station_outputs(args, "passing", ".passing")
    try:
        from .seismic import channel, synthesis
        from .seismic import response as seismic_response

        sensor = None if args.sensor.lower() == "none" else args.sensor
        if sensor is not None:
            seismic_response.instrument_response(sensor)  # unknown names fail here, listing the known ones
        output = args.output or ("COUNTS" if sensor is not None else "VEL")
        if output == "COUNTS" and sensor is None:
            raise ValueError("--output COUNTS needs a --sensor")
        rate = args.sampling_rate
        f = np.fft.rfftfreq(int(round(2 * args.time_step * rate)), 1.0 / rate)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            if args.run is not None:
                import xarray as xr

                force = channel.flow_force_psd(f, args.inertial_number, args.diameter, run=xr.load_dataset(args.run),
                                               normal_stress=args.normal_stress)
            else:
                force = channel.flow_force_psd(f, args.inertial_number, args.diameter, table=args.table,
                                               normal_stress=args.normal_stress)
            geometry = dict(length=args.length, width=args.width, speed=args.speed, distance=args.distance)
            st = channel.passing_flow(force, duration=args.duration, sampling_rate=rate, response=sensor,
                                      output=output, time_step=args.time_step, seed=args.seed,
                                      network=args.network, station=args.station, location=args.location,
                                      **geometry)
            times = np.arange(0.0, args.duration + 0.5 * args.time_step, args.time_step)
            model = channel.passing_psd(force, f, times, output="VEL", **geometry)
            inv = synthesis.inventory(st)
    except (OSError, ValueError, KeyError, TypeError, ImportError) as exc:
        args.parser.exit(2, f"basalseis passing: error: {exc}\n")
    _write_station_files(args, "passing", out, paths, st, inv, channel.plot_passing(model, st, band=tuple(args.band)))
    band = (f >= args.band[0]) & (f <= args.band[1])
    power = 10.0 * np.log10(np.sum(model.values[band], axis=0) * (f[1] - f[0]))
    peak = int(np.argmax(power))
    print(f"basalseis passing: I = {force.attrs['inertial_number']:.3g}, d = {force.attrs['diameter']:g} m, "
          f"{force.attrs['normal_stress']:.4g} Pa; flow {args.length:g} m x {args.width:g} m at {args.speed:g} m/s "
          f"past a station {args.distance:g} m from the channel; sensor {args.sensor}, {rate:g} Hz")
    print(f"  ground velocity power {args.band[0]:g}-{args.band[1]:g} Hz: peak {power[peak]:.1f} dB re 1 (m/s)^2 "
          f"at {times[peak]:.0f} s (front at {float(model['front_position'][peak]):.0f} m), "
          f"{power[0]:.1f} dB at the start")
    _notes(caught)
    for tr in st:
        print(f"  {tr.id}: {tr.stats.npts} samples, {tr.stats.basalseis['units']}")
    for kind, path in paths.items():
        print(f"  {kind:5s} {os.path.abspath(path)}")
    return 0


def _parser():
    """The ``basalseis`` argument parser, its sub-commands included."""
    parser = argparse.ArgumentParser(
        prog="basalseis",
        description="Granular-flow physics to seismology: DEM basal forces, spectra and "
                    "synthetic seismograms.")
    from . import __version__
    parser.add_argument("--version", action="version", version=f"basalseis {__version__}")
    sub = parser.add_subparsers(dest="command")
    demo = sub.add_parser(
        "demo", help="the whole pipeline on a small shear cell: force record, spectra, seismogram, regime",
        description="Run a small dry shear cell (DEM), record its force plate, compute the spectra and "
                    "Lambda, upscale the force to a 4 m^2 footprint, synthesise what a 5 Hz geophone "
                    "100 m away records (miniSEED, StationXML, spectrogram), and infer the flow's regime "
                    "from the plate and from the seismogram, against the run's coarse-grained inertial "
                    "number.  A few minutes on 2 cores; --quick: under a minute, on a shorter record.")
    demo.add_argument("--quick", action="store_true",
                      help="a 0.1 s record after one strain unit instead of 1 s after up to three (CI)")
    demo.add_argument("-o", "--out", default="basalseis-demo", metavar="DIR",
                      help="output folder (default ./basalseis-demo)")
    demo.add_argument("--overwrite", action="store_true",
                      help="write into an -o folder that already holds files (replacing the demo's)")
    demo.add_argument("--table", metavar="FILE.nc",
                      help="regime table for the inference (default: the shipped one; without it the "
                           "inference is skipped)")
    demo.set_defaults(func=_demo, parser=demo)
    run = sub.add_parser(
        "run", help="run a scene file (TOML) and record its force plate to netCDF",
        description="Run a scene file (see basalseis.scenes.scenefile and scenes/*.toml): bring it to a "
                    "steady state, record the force plate and write it to netCDF.  Flags "
                    "override the file's [run] table; without either, 1 s at 100 kHz.")
    run.add_argument("scene", help="scene file (TOML)")
    run.add_argument("--duration", type=float, metavar="S", help="length of the record [s]")
    run.add_argument("--sampling-rate", type=float, metavar="HZ",
                     help="sampling rate of the force plate [Hz]")
    run.add_argument("--sample-rate", type=float, dest="sampling_rate", action=_RenamedFlag,
                     new="--sampling-rate", help=argparse.SUPPRESS)
    run.add_argument("--sampling", choices=("instantaneous", "mean"),
                     help="force at each sample instant (default) or its interval mean")
    run.add_argument("-o", "--out", metavar="FILE.nc",
                     help="netCDF output (default: the scene file's name with .nc, in the "
                          "current folder)")
    resume = run.add_mutually_exclusive_group()
    resume.add_argument("--resume", action="store_true",
                        help="continue a killed run from the checkpoint beside the output")
    resume.add_argument("--overwrite", action="store_true",
                        help="start again over an existing output and its checkpoints (without it, "
                             "an existing output is refused)")
    run.add_argument("--no-progress", action="store_true", help="no progress bars")
    run.set_defaults(func=_run, parser=run)
    synth = sub.add_parser(
        "synth", help="synthetic seismogram of a run file: miniSEED, StationXML and a spectrogram",
        description="Turn a run's basal force (netCDF from 'basalseis run') into the seismogram a station "
                    "at --distance would record, through a Rayleigh-wave Green's function (Tsai et al. "
                    "2012) and a sensor preset, and write miniSEED, StationXML and a PNG spectrogram.")
    synth.add_argument("run", help="run dataset (netCDF)")
    synth.add_argument("--distance", type=_positive_float, required=True, metavar="M",
                       help="source-station distance [m]")
    synth.add_argument("--azimuth", type=float, default=0.0, metavar="DEG",
                       help="station azimuth from the flow direction +x towards +z [degrees] (default 0)")
    synth.add_argument("--sensor", default="geophone-5hz", metavar="NAME",
                       help="sensor preset (geophone-5hz, geophone-4.5hz, l22-2hz, l4c-1hz, "
                            "trillium-compact-120s) or 'none' for ground motion (default geophone-5hz)")
    synth.add_argument("--footprint", type=_positive_float, metavar="M2",
                       help="upscale the plate to a footprint of this area [m^2] (basalseis.analysis.upscale."
                            "field_force); default: the plate as recorded")
    synth.add_argument("--upscaling", choices=("uncorrelated", "coherence"), default="uncorrelated",
                       help="how --footprint scales the force PSD: the seed's Eq. P_sc (uncorrelated, the "
                            "default) or the run's measured tile coherence with the lid's plate-wide part "
                            "removed (coherence; needs force_tiles in the run)")
    synth.add_argument("--output", choices=("VEL", "DISP", "ACC", "COUNTS"), default="VEL",
                       help="ground velocity [m/s] (default), displacement [m], acceleration [m/s^2], "
                            "or the sensor's output (COUNTS; volts without --digitizer-gain)")
    synth.add_argument("--sampling-rate", type=_positive_float, metavar="HZ",
                       help="output sampling rate [Hz] (default: the sensor's usual rate, 250 Hz for "
                            "geophones)")
    synth.add_argument("--digitizer-gain", type=_positive_float, metavar="COUNTS_PER_V",
                       help="digitiser gain [counts/V], e.g. 3355443 for 24 bits over 2.5 V")
    synth.add_argument("--components", default="Z", help="channels from Z, R, T (default Z)")
    synth.add_argument("--network", default="XX", help="network code, at most 2 characters (default XX)")
    synth.add_argument("--station", default="BSL01", help="station code, at most 5 characters")
    synth.add_argument("--location", default="", help="location code, at most 2 characters")
    synth.add_argument("--seed", type=int, default=0, help="seed of the footprint upscaling (default 0)")
    synth.add_argument("-o", "--out", default=".", metavar="DIR", help="output folder (default .)")
    synth.add_argument("--overwrite", action="store_true",
                       help="replace existing output files of the same station (without it they are refused)")
    synth.set_defaults(func=_synth, parser=synth)
    sweep = sub.add_parser(
        "sweep", help="run many scenes (a sweep file) as dask.distributed tasks into one store",
        description="Run the scenes of a sweep file (TOML, see basalseis.regimes.sweep.read_sweep and "
                    "scenes/sweeps/sweep_small.toml) as dask.distributed tasks, one netCDF file "
                    "each in the file's store.  Finished runs are skipped and unfinished ones "
                    "resumed, so "
                    "running it again after a crash finishes only the missing runs.  Needs "
                    "pip install 'basalseis[sweep]'.")
    sweep.add_argument("sweep", help="sweep file (TOML)")
    sweep.add_argument("--scheduler", metavar="ADDRESS",
                       help="address of a running dask scheduler, e.g. tcp://host:8786 (default: "
                            "a LocalCluster on this machine)")
    sweep.add_argument("--store", metavar="DIR",
                       help="folder of the runs (default: the file's store, relative to the file)")
    sweep.add_argument("--workers", type=int, metavar="N",
                       help="worker processes of the LocalCluster (default: one per core)")
    sweep.add_argument("--retries", type=int, metavar="N",
                       help="times a run that raised is tried again (default: the file's, or 2)")
    sweep.add_argument("--dry-run", action="store_true",
                       help="list the runs and their state in the store; run nothing")
    sweep.add_argument("--no-progress", action="store_true", help="no progress bar")
    sweep.set_defaults(func=_sweep, parser=sweep)
    passing = sub.add_parser(
        "passing", help="a flow front passing a station: miniSEED, StationXML and a spectrogram",
        description="Synthesise what a station records while a granular flow front of given length, width and "
                    "speed runs past it in a straight channel: the basal force PSD per area of the flow's "
                    "inertial number and grain size (regime table, or --run), upscaled by the footprint model, "
                    "carried by Rayleigh waves (Tsai et al. 2012) from each part of the flow at its own "
                    "distance and time, through the sensor (basalseis.seismic.channel.passing_flow).")
    passing.add_argument("--inertial-number", type=_positive_float, metavar="I",
                         help="inertial number of the flow (required with the table)")
    passing.add_argument("--diameter", type=_positive_float, default=0.005, metavar="M",
                         help="grain diameter [m] (default 0.005, the table's 5 mm rows)")
    passing.add_argument("--normal-stress", type=_positive_float, metavar="PA",
                         help="basal normal stress of the flow [Pa], e.g. 4e4 for 2 m of debris (default: the "
                              "table's or the run's)")
    passing.add_argument("--table", metavar="FILE.nc", help="regime table (default: the shipped one)")
    passing.add_argument("--run", metavar="FILE.nc", help="take the force spectrum from this run instead")
    passing.add_argument("--length", type=_positive_float, default=200.0, metavar="M",
                         help="length of the flow along the channel [m] (default 200)")
    passing.add_argument("--width", type=_positive_float, default=10.0, metavar="M",
                         help="width of the flow [m] (default 10)")
    passing.add_argument("--speed", type=_positive_float, default=5.0, metavar="M/S",
                         help="speed of the flow [m/s] (default 5)")
    passing.add_argument("--distance", type=_positive_float, default=100.0, metavar="M",
                         help="station distance from the channel [m] (default 100)")
    passing.add_argument("--duration", type=_positive_float, default=300.0, metavar="S",
                         help="record length [s]; the front passes the station half way (default 300)")
    passing.add_argument("--time-step", type=_positive_float, default=1.0, metavar="S",
                         help="time step of the evolving PSD [s] (default 1)")
    passing.add_argument("--sensor", default="geophone-5hz", metavar="NAME",
                         help="sensor preset or 'none' for ground motion (default geophone-5hz)")
    passing.add_argument("--output", choices=("VEL", "DISP", "ACC", "COUNTS"),
                         help="COUNTS (default with a sensor) or ground motion (VEL: default without)")
    passing.add_argument("--sampling-rate", type=_positive_float, default=250.0, metavar="HZ",
                         help="sampling rate [Hz] (default 250)")
    passing.add_argument("--band", type=_positive_float, nargs=2, default=(5.0, 50.0), metavar=("FMIN", "FMAX"),
                         help="band of the power reported and drawn [Hz] (default 5 50)")
    passing.add_argument("--seed", type=int, default=0, help="seed of the random phases (default 0)")
    passing.add_argument("--network", default="XX", help="network code, at most 2 characters (default XX)")
    passing.add_argument("--station", default="BSL01", help="station code, at most 5 characters")
    passing.add_argument("--location", default="", help="location code, at most 2 characters")
    passing.add_argument("-o", "--out", default=".", metavar="DIR", help="output folder (default .)")
    passing.add_argument("--overwrite", action="store_true",
                         help="replace the files of an earlier run with the same codes in -o")
    passing.set_defaults(func=_passing, parser=passing)
    return parser


def main(argv=None):
    """Entry point of the ``basalseis`` console script."""
    parser = _parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 0
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())
