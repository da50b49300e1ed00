"""Run a scene: prepare it, reach a steady state, record the force plate.

:func:`simulate` is the one entry point::

    ds = basalseis.simulate(scene, duration=1.0, sampling_rate=100e3, out="run.nc",
                            progress=True)

Steps (seed: Simulation Setup, Wall Analyses):

1. **Preparation** and 2. **steady state first** are the run-up,
   :func:`basalseis.scenes.runup.prepare` (module :mod:`basalseis.scenes.runup`, which
   documents the stationarity test and the attributes it leaves on the
   dataset: ``steady``, ``steady_blocks``, ``steady_*``).  After
   ``max_blocks`` blocks without passing, a ``SteadyStateWarning`` naming
   what failed is issued and recording starts anyway
   (``ds.attrs["steady"] = 0``).

3. **Recording.** The time step is shortened to fit a whole number of steps
   into each sample interval: ``dt = 1 / (sampling_rate * n)`` with
   ``n = ceil(dt_factor / (sampling_rate * t_col))``, so ``dt <= t_col /
   dt_factor`` and samples fall exactly at ``k / sampling_rate``.  Each
   sample holds the force on the plate at that instant (the seed's
   method, the default ``sampling="instantaneous"``) and the mean over
   the preceding interval (``"mean"``, a boxcar
   anti-alias filter); both are stored, ``force_x/y/z`` and
   ``force_tiles`` follow ``sampling``.
4. **Nothing lost.** With ``out``, samples are appended to a netCDF file in
   chunks as they are produced, and a checkpoint of the full state (grains,
   plates, neighbour list, tangential histories) is written next to it
   (``out + ".checkpoint.npz"``) after every chunk.  ``resume=True``
   continues a killed run from its last checkpoint and gives the same
   record, bit for bit on the same thread count, as an uninterrupted run.
   Steps 1-2 have their own checkpoint (``out + ".runup.npz"``, written
   after the set-up and then at a sub-block's end at most every
   ``basalseis.scenes.runup.RUNUP_CHECKPOINT_INTERVAL`` = 60 s of wall-clock time;
   see :func:`basalseis.scenes.runup.prepare`), so a run killed during its run-up resumes there, to
   the same bits, and loses at most a minute and a tenth of a block once
   the set-up is done.
5. **Rheology, on request.** With ``rheology=True`` (or coarse-graining
   settings), the recording stops every ``rheology_interval`` at a sample
   instant and :func:`basalseis.dem.coarse_grain.snapshot` coarse-grains the state
   there; the profiles (``cg_*`` variables, dims ``cg_time``, ``y``) go into
   the dataset and the netCDF file with the samples.  Listing contacts and
   coarse-graining change nothing in the system, so the force record is the
   same, bit for bit, with and without it.  :func:`basalseis.analysis.rheology`
   turns the snapshots into time-averaged profiles and bed averages.
"""
import math
import numbers
import os

import numpy as np
import xarray as xr

from .. import __version__
from .._deprecation import renamed, sampling_rate_of
from ..errors import ResumeError
from .geometry import InclinedChute, ShearCell
from .runup import SteadyStateWarning, _progress, _rebuild, modal_mass, plate_resonance, prepare

# The run-up's public names are also this module's, as they were before it had its own.
__all__ = ["simulate", "steps_per_sample", "prepare", "SteadyStateWarning", "modal_mass",
           "plate_resonance"]


@renamed(sample_rate="sampling_rate")
def steps_per_sample(scene, sampling_rate):
    """Steps per sample interval: the smallest n with 1/(sampling_rate n) <= t_col/dt_factor."""
    dt = scene.material.timestep(scene.dt_factor)
    return max(1, math.ceil(1.0 / (sampling_rate * dt) * (1 - 1e-12)))


# --------------------------------------------------------------------------
# Output
# --------------------------------------------------------------------------
_VARIABLES = {
    # name: (dims, units, long_name)
    "force_x": (("time",), "N", "streamwise force on the plate by the flow"),
    "force_y": (("time",), "N", "plate-normal force on the plate by the flow (into the plate)"),
    "force_z": (("time",), "N", "spanwise force on the plate by the flow"),
    "force_instant": (("time", "component"), "N", "force on the plate at each sample instant"),
    "force_mean": (("time", "component"), "N", "force on the plate averaged over each sample "
                                              "interval"),
    "force_tiles": (("time", "component", "tile_x", "tile_z"), "N",
                    "force on each tile of the plate by the flow"),
    "wall_contacts": (("time",), "1", "number of grains touching the plate"),
    "wall_slip_velocity": (("time", "component"), "m s-1",
                           "mean velocity of the grains touching the plate"),
    "wall_velocity_square": (("time", "component"), "m2 s-2",
                             "mean squared velocity of the grains touching the plate"),
    "top_plate_height": (("time",), "m", "height change of the top plate since it was set"),
    "top_plate_velocity_y": (("time",), "m s-1", "plate-normal velocity of the top plate"),
}


def _to_arrays(rec, sampling, tiles):
    """Convert raw samples (force on plate particles, y up) to dataset arrays."""
    flip = np.array([1.0, -1.0, 1.0])  # y positive into the plate
    inst = rec["inst"] * flip
    mean = rec["mean"] * flip
    chosen = inst if sampling == "instantaneous" else mean
    ntx, ntz = tiles
    ns = inst.shape[0]
    count = rec["wall"][:, 0]
    safe = np.maximum(count, 1)[:, None]
    out = {
        "force_instant": inst.sum(axis=1),
        "force_mean": mean.sum(axis=1),
        "force_tiles": chosen.reshape(ns, ntx, ntz, 3).transpose(0, 3, 1, 2),
        "wall_contacts": count,
        "wall_slip_velocity": np.where(count[:, None] > 0, rec["wall"][:, 1:4] / safe, np.nan),
        "wall_velocity_square": np.where(count[:, None] > 0, rec["wall"][:, 4:7] / safe,
                                         np.nan),
        "top_plate_height": rec["top"][:, 0],
        "top_plate_velocity_y": rec["top"][:, 1],
    }
    total = chosen.sum(axis=1)
    out["force_x"], out["force_y"], out["force_z"] = total[:, 0], total[:, 1], total[:, 2]
    return out


def _attrs(scene, sim, info, sampling_rate, n_per, sampling):
    attrs = {}
    for key, value in scene.to_dict().items():
        if key == "fluid":
            if value is not None:
                attrs.update(_fluid_attrs(scene, sim))
        elif key == "material":
            for mk, mv in value.items():
                attrs[f"material_{mk}"] = mv
            attrs["kn"] = value["kn"]
            attrs["density"] = value["density"]
        elif isinstance(value, (list, tuple)):
            attrs[key] = np.asarray(value)
        elif value is not None:
            attrs[key] = value
    attrs.update({
        "scene": scene.kind,
        "sampling_rate": float(sampling_rate),
        "sampling": sampling,
        "steps_per_sample": int(n_per),
        "dt": float(1.0 / (sampling_rate * n_per)),
        "collision_time": scene.material.collision_time,
        "skin": sim.skin,
        "plate_area": scene.plate_area,
        "n_grains": int(len(info["grains"])),
        "n_plate_particles": int(len(info["plate"])),
        "n_top_plate_particles": int(0 if info.get("top") is None else len(info["top"])),
        "steady": int(info["steady"]),
        "steady_blocks": int(info["blocks"]),
        **info.get("steady_test", {}),  # absent on resume: the file keeps the first run's
        "block_duration": float(info["block_duration"]),
        "record_start": float(info["prepare_time"]),
        "Conventions": "CF-1.8",
        "history": f"basalseis {__version__} simulate()",
        "source": "basalseis DEM (linear spring-dashpot, Coulomb friction)",
    })
    if "plate_mass" in info:
        attrs["top_plate_mass"] = float(info["plate_mass"])
        attrs["top_plate_damping"] = float(info["plate_damping"])
        absorber = sim.top_plate_absorber
        attrs["top_plate_absorber_mass"] = absorber["mass"]
        attrs["top_plate_absorber_stiffness"] = absorber["stiffness"]
        attrs["top_plate_absorber_damping"] = absorber["damping"]
        if absorber["mass"] > 0:
            # the measured resonance the absorber was tuned to (tune_absorber inverted:
            # f_p = (1 + mu) f_a, mu the scene's ratio to the mode's mass)
            attrs["top_plate_resonance"] = ((1 + scene.plate_absorber)
                                            * math.sqrt(absorber["stiffness"] / absorber["mass"])
                                            / (2 * math.pi))
        if "plate_resonance_prominence" in info:
            attrs["top_plate_resonance_prominence"] = float(info["plate_resonance_prominence"])
    return attrs


def _fluid_attrs(scene, sim):
    """Attributes of a submerged run: the fluid, its numerics, the seed's numbers."""
    fluid = scene.fluid
    nsub = sim.fluid_substeps
    out = {"fluid_density": fluid.density, "fluid_viscosity": fluid.viscosity,
           "fluid_cell_size": fluid.cell_size * scene.diameter,
           "fluid_time_step": nsub * sim.dt, "fluid_substeps": int(nsub),
           "fluid_model": "y-resolved, x-z averaged two-fluid model; Gidaspow drag "
                          "(Ergun / Wen-Yu, Schiller-Naumann C_D); basalseis.dem.fluid"}
    numbers = fluid.dimensionless_numbers(scene.shear_rate, scene.pressure, scene.diameter,
                                          scene.material.density)
    for key in ("stokes_number", "viscous_number", "modified_inertial_number"):
        out[f"global_{key}"] = float(numbers[key])
    # N_Bag with the seed's Phi ~ 0.6 of the packed bed (Phi / (1 - Phi) St);
    # basalseis.analysis.rheology gives it with the bed's measured Phi
    out["global_bagnold_number"] = float(0.6 / 0.4 * numbers["stokes_number"])
    out["global_bagnold_solid_fraction"] = 0.6
    return out


def _open_netcdf(path, tiles, attrs, resume, cg=None):
    import netCDF4

    if resume and os.path.exists(path):
        nc = netCDF4.Dataset(path, "a")
        if ("cg_density" in nc.variables) != (cg is not None):
            nc.close()
            raise ValueError(f"resume: {path} was recorded with rheology="
                             f"{cg is None}; resume it with the same setting")
        return nc
    nc = netCDF4.Dataset(path, "w", format="NETCDF4")
    nc.createDimension("time", None)
    nc.createDimension("component", 3)
    nc.createDimension("tile_x", tiles[0])
    nc.createDimension("tile_z", tiles[1])
    t = nc.createVariable("time", "f8", ("time",))
    t.units = "s"
    t.long_name = "time since the start of the recording"
    t.axis = "T"
    comp = nc.createVariable("component", str, ("component",))
    comp[:] = np.array(["x", "y", "z"], dtype=object)
    comp.long_name = "force or velocity component (x streamwise, y plate-normal, z spanwise)"
    for name, (dims, units, long_name) in _VARIABLES.items():
        var = nc.createVariable(name, "f8", dims, zlib=True, complevel=1)
        var.units = units
        var.long_name = long_name
    if cg is not None:
        _define_snapshots(nc, *cg)
    for key, value in attrs.items():
        nc.setncattr(key, value)
    return nc


def _define_snapshots(nc, y, settings):
    """netCDF dimensions and variables of the coarse-graining snapshots."""
    from ..dem.coarse_grain import SNAPSHOT_VARIABLES, snapshot_coords

    nc.createDimension("cg_time", None)
    for name, (dim, values, var_attrs) in snapshot_coords(y, settings).items():
        nc.createDimension(dim, len(values))
        if values.dtype.kind == "U":
            var = nc.createVariable(name, str, (dim,))
            var[:] = values.astype(object)
        else:
            var = nc.createVariable(name, "f8", (dim,))
            var[:] = values
        for key, value in var_attrs.items():
            var.setncattr(key, value)
    t = nc.createVariable("cg_time", "f8", ("cg_time",))
    t.units = "s"
    t.long_name = "time of the coarse-graining snapshot"
    for name, (dims, units, long_name) in SNAPSHOT_VARIABLES.items():
        var = nc.createVariable(name, "f8", ("cg_time",) + dims, zlib=True, complevel=1)
        var.units = units
        var.long_name = long_name


def _append_snapshots(nc, snaps):
    """Write snapshots ``(index, time, snapshot dict)`` at their indices."""
    from ..dem.coarse_grain import SNAPSHOT_VARIABLES

    for index, time, snap in snaps:
        nc["cg_time"][index] = time
        for name in SNAPSHOT_VARIABLES:
            nc[name][index] = snap[name[3:]]
    nc.sync()


def _record_with_snapshots(sim, k, n_per, done, every, settings, sampling_rate):
    """Record ``k`` samples, coarse-graining after every ``every``-th sample.

    The record is split at the snapshot instants; each piece ends on a
    sample, where the step is never fused with the next one, so the pieces
    give the same bits as one call.
    """
    from ..dem.coarse_grain import snapshot

    pieces, snaps = [], []
    pos, end = done, done + k
    while pos < end:
        stop = min(end, (pos // every + 1) * every)
        pieces.append(sim.record(stop - pos, n_per))
        pos = stop
        if pos % every == 0:
            snaps.append((pos // every - 1, pos / sampling_rate, snapshot(sim, settings)))
    rec = {key: np.concatenate([p[key] for p in pieces]) for key in pieces[0]}
    return rec, snaps


def _append(nc, start, arrays, times):
    stop = start + len(times)
    nc["time"][start:stop] = times
    for name, arr in arrays.items():
        nc[name][start:stop] = arr
    nc.sync()


def _dataset(chunks, times, attrs, tiles):
    data = {name: np.concatenate([c[name] for c in chunks]) if chunks else
            np.zeros((0,) + (3,) * (len(dims) > 1)) for name, (dims, _, _) in _VARIABLES.items()}
    coords = {"time": ("time", times, {"units": "s",
                                       "long_name": "time since the start of the recording"}),
              "component": ("component", np.array(["x", "y", "z"])),
              "tile_x": ("tile_x", np.arange(tiles[0])), "tile_z": ("tile_z", np.arange(tiles[1]))}
    variables = {}
    for name, (dims, units, long_name) in _VARIABLES.items():
        variables[name] = (dims, data[name], {"units": units, "long_name": long_name})
    return xr.Dataset(variables, coords=coords, attrs=attrs)


@renamed(sample_rate="sampling_rate")
def simulate(scene, duration=1.0, sampling_rate=100e3, out=None, progress=False, resume=False,
             sampling="instantaneous", chunk_duration=None, steady_tolerance=0.05,
             max_blocks=20, rheology=False, rheology_interval=None, min_blocks=1, overwrite=False):
    """Run a scene to a steady state and record its force plate.

    Parameters
    ----------
    scene : ShearCell or InclinedChute
        From :func:`basalseis.scenes.shear_cell` or :func:`~basalseis.scenes.inclined_chute`.
    duration : float
        Length of the record [s], > 0.
    sampling_rate : float
        Sampling rate of the force plate [Hz], > 0 (seed: 100 kHz); the old
        keyword ``sample_rate`` still works, with a ``DeprecationWarning``.
    out : str or path, optional
        netCDF file the record is appended to as it is produced; a checkpoint
        is kept beside it (``out + ".checkpoint.npz"``), and during the
        run-up another (``out + ".runup.npz"``, see :func:`prepare`), deleted
        once the record's first checkpoint is written.
    progress : bool
        Show tqdm progress bars (simulated time, ETA).
    resume : bool
        Continue a killed run from the checkpoint beside ``out``: the
        record's, or, if it was killed before its first chunk, the run-up's.
        The checkpoint must be of the same run: the same scene (material,
        tiles and plate included), ``sampling_rate``, ``sampling``,
        stationarity settings and coarse-graining settings (else
        ``ValueError`` naming what differs); ``duration`` may grow (the record
        is continued) but not fall below what is recorded.  A checkpoint
        without its record, a record without a checkpoint, or a truncated or
        unreadable file raises :class:`basalseis.errors.ResumeError` naming
        the files to delete.  Without ``out`` files nothing is resumed: the
        run starts.
    overwrite : bool
        Start again over an existing record or checkpoint at ``out``
        (deleting them first).  Default False: an existing one raises
        ``FileExistsError`` naming ``resume`` and ``overwrite``, so nothing is
        overwritten unasked.
    sampling : {"instantaneous", "mean"}
        What ``force_x/y/z`` and ``force_tiles`` hold: the force at each
        sample instant (the seed's method, default) or its mean over each
        sample interval.  Both totals are always stored (``force_instant``,
        ``force_mean``).
    chunk_duration : float, optional
        Simulated time per appended chunk and checkpoint [s]; default
        ``min(duration, max(duration / 20, 1000 / sampling_rate))``.
    steady_tolerance : float
        Relative floor of the stationarity test (:mod:`basalseis.scenes.runup`, step 2): two
        consecutive blocks agree when each monitored quantity changes by at
        most the larger of this fraction of its scale and 2.5 standard
        errors of the change, and the height (chute: velocity) shows no
        significant trend over the newer block.  What the test saw is
        stored as ``steady_*`` attributes.
    max_blocks : int
        Block limit of the stationarity test (blocks counted from the first
        one measured, so at least 2 for a comparison); when it is reached a
        ``SteadyStateWarning`` is issued and ``attrs["steady"]`` is 0.
    min_blocks : int
        Blocks sheared before a passed stationarity test may end the run-up,
        1 (default) to ``max_blocks``.  The test compares block means within
        their noise, and its momentum balance holds a start-up only while the
        net force on the grains exceeds max(5 % of F_y, 2.5 standard
        errors): a 10 d polydisperse cell
        at 18.5 m/s passes after 34 blocks (after 3 without the momentum
        balance, at I = 0.14) and reaches I = 0.31 after 60
        (``tests/test_rheology.py``, the mu(I) sweep).  Set it for fast flows
        (I >~ 0.1), whose bulk momentum grows for tens of strain units.
    rheology : bool, dict or basalseis.analysis.rheology.CoarseGraining
        Coarse-grain the flow during the recording (module doc, step 5):
        ``True`` with the default settings, or the settings (a dict of
        :class:`~basalseis.analysis.rheology.CoarseGraining` arguments).  Default
        False: nothing is computed.
    rheology_interval : float, optional
        Time between coarse-graining snapshots [s], rounded to a whole number
        of samples (at least one); default a hundredth of ``duration``.

    Returns
    -------
    xarray.Dataset
        ``force_x``, ``force_y``, ``force_z`` (dim ``time``) [N], the force on
        the plate by the flow with ``force_y`` positive into the plate;
        ``force_tiles`` (time, component, tile_x, tile_z) [N]; ``force_instant``
        and ``force_mean`` (time, component) [N]; wall kinematics; top-plate
        height and velocity; attributes with every scene, material and
        numerical parameter, ``plate_area`` [m^2] and the wall friction
        ``mu_w`` (Eq. MU_W) and wall granular temperatures (Eq. WALLGT).
        Submerged runs (``scene.fluid``) also carry ``fluid_*`` attributes
        (density, viscosity, slab size, fluid step, sub-steps), the seed's
        numbers at the global shear rate V/H (``global_stokes_number``,
        ``global_viscous_number``, ``global_modified_inertial_number`` with
        alpha = 1, ``global_bagnold_number`` with Phi = 0.6) and the fluid's
        profiles at the end of the record, ``fluid_velocity``,
        ``fluid_solid_fraction`` and ``fluid_pressure_gradient`` (dim
        ``fluid_y``).
        With ``rheology``, also the snapshots ``cg_*`` (dims ``cg_time``,
        ``y``, ``component``, ``component_j``, ``force_bin``) and the
        settings as ``cg_*`` attributes, for :func:`basalseis.analysis.rheology`.
    """
    if not isinstance(scene, (ShearCell, InclinedChute)):
        raise TypeError(f"scene must be a ShearCell or InclinedChute, got {type(scene).__name__}")
    for name, value in (("duration", duration), ("sampling_rate", sampling_rate)):
        if isinstance(value, bool) or not isinstance(value, (int, float)) \
                or not math.isfinite(value) or value <= 0:
            raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    if sampling not in ("instantaneous", "mean"):
        raise ValueError(f"sampling must be 'instantaneous' or 'mean', got {sampling!r}")
    if resume and out is None:
        raise ValueError("resume=True needs out (the file to continue)")
    if resume and overwrite:
        raise ValueError("give resume=True (continue the run at out) or overwrite=True (start again), "
                         "not both")
    for name, value in (("max_blocks", max_blocks), ("min_blocks", min_blocks)):
        if isinstance(value, bool) or not isinstance(value, numbers.Real) or not (
                math.isfinite(value) and value >= 1 and float(value).is_integer()):
            raise ValueError(f"{name} must be a whole number >= 1, got {value!r}")
    if min_blocks > max_blocks:
        raise ValueError(f"min_blocks ({min_blocks}) must not exceed max_blocks ({max_blocks})")
    n_per = steps_per_sample(scene, sampling_rate)
    n_samples = int(round(duration * sampling_rate))
    if n_samples < 1:
        raise ValueError(f"duration ({duration} s) holds no sample at {sampling_rate} Hz")
    if chunk_duration is None:
        chunk_duration = min(duration, max(duration / 20, 1000 / sampling_rate))
    chunk = max(1, int(round(chunk_duration * sampling_rate)))
    checkpoint = None if out is None else os.fspath(out) + ".checkpoint.npz"
    runup = None if out is None else os.fspath(out) + ".runup.npz"
    cg = None
    if rheology is not False and rheology is not None:
        from ..dem.coarse_grain import CoarseGraining

        cg = CoarseGraining.coerce(rheology)
        if rheology_interval is None:
            rheology_interval = duration / 100
        if isinstance(rheology_interval, bool) or \
                not isinstance(rheology_interval, (int, float)) or \
                not math.isfinite(rheology_interval) or rheology_interval <= 0:
            raise ValueError(f"rheology_interval must be a finite time > 0 s, got "
                             f"{rheology_interval!r}")
        every = max(1, int(round(rheology_interval * sampling_rate)))

    done = 0
    key = None
    if out is not None:
        key = _record_key(scene, sampling_rate, sampling, steady_tolerance, max_blocks, min_blocks,
                          None if cg is None else (cg, every))
        _check_output(os.fspath(out), checkpoint, runup, resume, overwrite)
    if resume and checkpoint and os.path.exists(checkpoint):
        saved = _load_checkpoint(os.fspath(out), checkpoint, key, n_samples)
        if os.path.exists(runup):  # killed between writing the record's checkpoint and this
            os.remove(runup)
        sim, info = _rebuild(scene)
        sim.set_state(saved)
        done = int(saved["_samples"])
        info.update({k: float(saved["_info"][i]) for i, k in
                     enumerate(("steady", "blocks", "block_duration", "prepare_time",
                                "plate_mass", "plate_damping"))})
        if not isinstance(scene, ShearCell):
            info.pop("plate_mass")
            info.pop("plate_damping")
    else:
        sim, info = prepare(scene, progress=progress, steady_tolerance=steady_tolerance,
                            max_blocks=max_blocks, min_blocks=min_blocks, checkpoint=runup,
                            resume=resume)
        sim.set_timestep(1.0 / (sampling_rate * n_per))
    attrs = _attrs(scene, sim, info, sampling_rate, n_per, sampling)
    layout = None
    if cg is not None:
        from ..dem.coarse_grain import grid

        attrs.update(cg.to_attrs())
        attrs["cg_interval"] = every / sampling_rate
        layout = (grid(sim.box[1], scene.diameter, cg), cg)
    nc = None if out is None else _open_netcdf(os.fspath(out), scene.tiles, attrs,
                                               resume and done > 0, layout)
    chunks, snaps, bar = [], [], _progress(duration, "recording", progress)
    if bar is not None:
        bar.update(done / sampling_rate)
    try:
        while done < n_samples:
            k = min(chunk, n_samples - done)
            if cg is None:
                rec = sim.record(k, n_per)
            else:
                rec, new = _record_with_snapshots(sim, k, n_per, done, every, cg, sampling_rate)
                if nc is not None:
                    _append_snapshots(nc, new)
                else:
                    snaps.extend(new)
            arrays = _to_arrays(rec, sampling, scene.tiles)
            times = (done + 1 + np.arange(k)) / sampling_rate
            if nc is not None:
                _append(nc, done, arrays, times)
            else:
                chunks.append(arrays)
            done += k
            if checkpoint is not None:
                state = sim.get_state()
                state["_samples"] = np.array(done)
                state["_key"] = np.array(key)
                state["_info"] = np.array([info["steady"], info["blocks"],
                                           info["block_duration"], info["prepare_time"],
                                           info.get("plate_mass", 0.0),
                                           info.get("plate_damping", 0.0)])
                tmp = checkpoint + ".tmp.npz"
                np.savez(tmp, **state)
                os.replace(tmp, checkpoint)
                if os.path.exists(runup):
                    os.remove(runup)  # the record's checkpoint supersedes the run-up's
            if bar is not None:
                bar.update(k / sampling_rate)
    finally:
        if bar is not None:
            bar.close()
        if nc is not None:
            nc.close()
    if out is not None:
        with xr.open_dataset(out) as stored:
            ds = stored.load()
        _check_complete(os.fspath(out), ds, done)
    else:
        times = (1 + np.arange(n_samples)) / sampling_rate
        ds = _dataset(chunks, times, attrs, scene.tiles)
        if cg is not None:
            from ..dem.coarse_grain import snapshots_dataset

            cg_ds = snapshots_dataset([s for _, _, s in snaps], [t for _, t, _ in snaps], cg)
            ds = xr.merge([ds, cg_ds], combine_attrs="override")
    if sim.fluid is not None:
        profile = _fluid_profile(sim)
        if out is not None:
            _write_fluid_profile(os.fspath(out), profile)
        ds = ds.assign_coords(fluid_y=profile["fluid_y"]).assign(
            {k: v for k, v in profile.items() if k != "fluid_y"})
    _wall_summary(ds)
    return ds


#: Version of the record's checkpoint layout, part of its key.
RECORD_FORMAT = 1


def _record_key(scene, sampling_rate, sampling, steady_tolerance, max_blocks, min_blocks, coarse_graining):
    """What a record's checkpoint must match to be resumed, as text: the scene (material,
    tiles, plates), the sampling and the run-up and coarse-graining settings.  ``duration``
    and ``chunk_duration`` are not in it: they change how long the record is and how it is
    written, not what it holds."""
    import json

    # "sample_rate", the old name, kept: checkpoints of earlier runs carry this key, and
    # a changed key would refuse to resume them
    settings = {"format": RECORD_FORMAT, "sample_rate": float(sampling_rate), "sampling": str(sampling),
                "steady_tolerance": float(steady_tolerance), "max_blocks": int(max_blocks),
                "min_blocks": int(min_blocks)}
    if coarse_graining is not None:
        cg, every = coarse_graining
        settings["rheology"] = {k: (float(v) if isinstance(v, numbers.Real) and not isinstance(v, bool) else str(v))
                                for k, v in cg.to_attrs().items()}
        settings["rheology_every"] = int(every)
    else:
        settings["rheology"] = None
    return json.dumps({"scene": scene.to_dict(), "record": settings}, sort_keys=True, default=str)


#: Keys of a record's checkpoint key under their names today (the stored key keeps the old one).
_KEY_NAMES = {"sample_rate": "sampling_rate"}


def _key_difference(mine, theirs):
    """The names of the scene and record settings in which two keys differ."""
    import json

    mine, theirs = json.loads(mine), json.loads(theirs)
    differ = []
    for part in ("scene", "record"):
        a, b = mine.get(part) or {}, theirs.get(part) or {}
        differ += sorted(_KEY_NAMES.get(k, k) for k in set(a) | set(b) if a.get(k) != b.get(k))
    return differ


def _check_output(out, checkpoint, runup, resume, overwrite):
    """Refuse to overwrite unasked and check the folder is writable, before any simulation."""
    import tempfile

    folder = os.path.dirname(os.path.abspath(out))
    if not os.path.isdir(folder):
        raise FileNotFoundError(f"out={out!r}: the folder {folder} does not exist; create it first")
    try:
        with tempfile.NamedTemporaryFile(dir=folder, prefix=".basalseis-write-test-"):
            pass
    except OSError as exc:
        raise PermissionError(f"out={out!r}: cannot write into the folder {folder} ({exc.strerror or exc})") \
            from None
    present = [p for p in (out, checkpoint, runup) if os.path.exists(p)]
    if resume:
        has_record = os.path.exists(out)
        if os.path.exists(checkpoint) and not has_record:
            raise ResumeError(f"resume: the checkpoint {checkpoint} has no record {out} beside it, so the "
                              f"samples before it are lost; restore {out}, or delete {checkpoint} (and "
                              f"{runup}) to start the run again")
        if has_record and not os.path.exists(checkpoint) and not os.path.exists(runup):
            raise ResumeError(f"resume: the record {out} has no checkpoint ({checkpoint}) to continue from: "
                              f"it is finished or was not written by basalseis.simulate; use it as it is, or "
                              f"delete it (overwrite=True, CLI --overwrite) to start the run again")
        return
    if present and not overwrite:
        raise FileExistsError(f"out={out!r}: {', '.join(present)} already exist(s); continue that run with "
                              f"resume=True (CLI --resume) or start again with overwrite=True (CLI "
                              f"--overwrite)")
    for path in present:  # overwrite: an older run's files must not be resumed in this one's place
        os.remove(path)


def _load_checkpoint(out, checkpoint, key, n_samples):
    """The record's checkpoint, checked against the run and its record file."""
    import zipfile

    import netCDF4

    try:
        with np.load(checkpoint, allow_pickle=False) as stored:
            saved = dict(stored)
        done = int(saved["_samples"])
    except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile) as exc:
        raise ResumeError(f"resume: the checkpoint {checkpoint} is truncated or unreadable ({exc}); delete it "
                          f"and {out} to start the run again") from None
    if "_key" in saved:
        stored_key = str(saved.pop("_key"))
        if stored_key != key:
            raise ValueError(f"resume: the checkpoint {checkpoint} is of another run (it differs in: "
                             f"{', '.join(_key_difference(key, stored_key)) or 'the format'}); resume with "
                             f"the scene and settings it was written with, or start again with overwrite=True "
                             f"(CLI --overwrite)")
    else:
        import warnings

        warnings.warn(f"resume: the checkpoint {checkpoint} was written before checkpoints carried their "
                      f"run's key, so it cannot be checked to be of this scene and settings", RuntimeWarning,
                      stacklevel=3)
    if done > n_samples:
        raise ValueError(f"resume: {out} already holds {done} samples, more than duration asks for "
                         f"({n_samples}); resume with a duration of at least the recorded one")
    try:
        with netCDF4.Dataset(out, "r") as nc:
            stored_samples = len(nc.dimensions["time"])
    except (OSError, KeyError, RuntimeError) as exc:
        raise ResumeError(f"resume: the record {out} is truncated or unreadable ({exc}); delete it and "
                          f"{checkpoint} to start the run again") from None
    if stored_samples < done:
        raise ResumeError(f"resume: the record {out} holds {stored_samples} samples but its checkpoint "
                          f"{checkpoint} was written after {done}; the record was truncated: delete both "
                          f"to start the run again")
    return saved


def _check_complete(out, ds, done):
    """A record read back from ``out`` must hold ``done`` samples at their times, no fill values."""
    n = ds.sizes["time"]
    t = ds["time"].values
    # sampling_rate_of: a record begun by an earlier release and resumed holds the old attribute
    expected = np.arange(1, n + 1) / float(sampling_rate_of(ds.attrs))
    if n != done or not np.allclose(t, expected, rtol=1e-9, atol=0.0):
        raise ResumeError(f"{out}: the record holds {n} samples (expected {done}) or times off the sample grid; "
                          f"it was written by another run: delete it and its checkpoint and start again")


def _fluid_profile(sim):
    """The fluid's slab fields at the end of the record, as DataArrays."""
    prof = sim.fluid_profile
    y = xr.DataArray(prof["y"], dims="fluid_y",
                     attrs={"units": "m", "long_name": "height of the fluid slab centres"})
    out = {"fluid_y": y}
    for name, key, dims in (("fluid_velocity", "velocity", ("fluid_y", "component")),
                            ("fluid_solid_fraction", "solid_fraction", ("fluid_y",)),
                            ("fluid_pressure_gradient", "pressure_gradient", ("fluid_y",))):
        units, long_name = _FLUID_VARIABLES[name]
        out[name] = xr.DataArray(prof[key], dims=dims,
                                 attrs={"units": units, "long_name": long_name})
    return out


#: Fluid profiles of a submerged run (at the end of the record): units, long_name.
_FLUID_VARIABLES = {
    "fluid_velocity": ("m s-1", "x-z averaged fluid velocity at the end of the record"),
    "fluid_solid_fraction": ("1", "solid volume fraction of the fluid slabs at the end of "
                                  "the record"),
    "fluid_pressure_gradient": ("Pa m-1", "vertical fluid pressure gradient dP/dy at the end "
                                          "of the record"),
}


def _write_fluid_profile(path, profile):
    import netCDF4

    with netCDF4.Dataset(path, "a") as nc:
        if "fluid_y" not in nc.dimensions:
            nc.createDimension("fluid_y", profile["fluid_y"].size)
        for name, da in profile.items():
            if name not in nc.variables:
                var = nc.createVariable(name, "f8", da.dims)
                var.setncatts(da.attrs)
            nc.variables[name][:] = da.values


def _wall_summary(ds):
    """Wall friction mu_w (Eq. MU_W) and wall granular temperature (Eq. WALLGT) as attrs.

    T_w,i = <v_i^2>_w - <v_i>_w^2, with <.>_w the average over the grains
    touching the plate and over time: the mean squared fluctuation of the
    wall grains' velocities about their time- and wall-averaged slip
    velocity V_i^w (our reading of Eq. WALLGT).
    """
    fy = float(ds["force_y"].mean())
    ds.attrs["mu_w"] = float(ds["force_x"].mean()) / fy if fy != 0 else float("nan")
    weights = ds["wall_contacts"]
    if float(weights.sum()) > 0:
        slip = (ds["wall_slip_velocity"] * weights).sum("time") / weights.sum()
        square = (ds["wall_velocity_square"] * weights).sum("time") / weights.sum()
        temp = square - slip**2
        for i, c in enumerate("xyz"):
            ds.attrs[f"wall_slip_velocity_{c}"] = float(slip[i])
            ds.attrs[f"wall_granular_temperature_{c}"] = float(temp[i])
        ds.attrs["wall_granular_temperature"] = float(temp.mean())
