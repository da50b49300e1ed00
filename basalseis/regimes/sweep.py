"""Sweeps: many scenes run as ``dask.distributed`` tasks into one store.

::

    import basalseis
    cells = [basalseis.scenes.shear_cell(wall_velocity=v, seed=s)
             for v in (0.5, 1.0, 2.0) for s in (0, 1)]
    runs = basalseis.regimes.sweep.sweep(cells, "sweeps/cells", duration=0.1, sampling_rate=100e3)
    runs["status"]            # per run: "ran", "resumed", "skipped" or "failed"
    ds = basalseis.regimes.sweep.open_runs("sweeps/cells", combine=True)    # dim "run"

or from a sweep file (``data_schemas/sweep.schema.json``, :func:`read_sweep`)::

    basalseis sweep scenes/sweeps/sweep_small.toml --scheduler tcp://host:8786

**Where the runs go.** ``client=None`` starts a ``distributed.LocalCluster`` on
this machine: one worker process per core, each with one thread and
``NUMBA_NUM_THREADS=1`` (many small runs keep the cores busier than a few
multi-threaded ones; small systems run on one thread anyway,
``basalseis.dem.system``),
and closes it at the end.  A ``distributed.Client`` of any cluster (SLURM via
dask-jobqueue, Kubernetes, ...) is used as it is and left open; a scheduler
address (``"tcp://host:8786"``) is connected to and the connection closed at
the end.  Every worker must see the store at the same path (a shared file
system).  Because a LocalCluster starts worker processes, a script that calls
:func:`sweep` must do it under ``if __name__ == "__main__":``.

**The store** is a folder::

    STORE/
      sweep.json                           the manifest: every run's id, scene, settings, state
      <run id>.nc                          a finished run: simulate()'s netCDF record
      <run id>.partial.nc                  a run being recorded, or killed while it was
      <run id>.partial.nc.checkpoint.npz   its checkpoint (simulate's, beside its out)
      <run id>.partial.nc.runup.npz        the run-up's checkpoint, until the record has one
      <run id>.lock                        empty; held while an attempt records the run

A finished run's checkpoints are deleted just after its record is renamed;
when a kill comes in between, the next sweep over the store deletes them.

A run id reads ``shear_cell-v2-p2000-s0-3f9a0c1b7e``: the kind, wall velocity
[m/s] and pressure [Pa] (a chute: ``a`` and its angle [degrees]) and seed,
then the first 10 hex digits of the SHA-256 of the scene's parameters (its
``to_dict()``, the material's included; a dry shear cell's ``fluid: None`` is
left out, so dry runs keep the ids they had before scenes could hold a
fluid, and so is ``plate_absorber = 0``, the free top plate of runs made
before plates had absorbers), ``duration``, ``sampling_rate`` (hashed under
its old name ``sample_rate``, so the ids of earlier stores stand) and the
simulate options that change the record (``sampling``, ``steady_tolerance``,
``max_blocks``, ``rheology``, ...; simulate's defaults filled in, integers
hashed as floats).  ``chunk_duration`` and the basalseis version are not part of
it: a finished run is not redone when they change.  The same scene twice in one
sweep is one run.

**Idempotent and resumable.** Each run records to ``<id>.partial.nc`` with
``simulate(out=..., resume=True)`` and is renamed to ``<id>.nc`` (an atomic
``os.replace``) once its record is complete, so a finished file means a
finished run.  Running a sweep again skips the finished runs, resumes the
unfinished ones from their checkpoints (the same record, bit for bit on the
same thread count, as an uninterrupted run), the record's or, for a run
killed in its run-up, the run-up's, and starts the others; an unfinished
run with no checkpoint yet, or whose file was damaged by the kill, starts
again.

**Failures.** A task that raises is tried again ``retries`` times
(``Client.submit(retries=)``); a worker that dies (killed, out of memory, node
lost) has its task rescheduled by the scheduler on another worker, up to
``distributed.scheduler.allowed-failures`` times (dask's default: 3), and the new
attempt resumes from the checkpoint.  A ``SimulationError`` (a blow-up, which
would only happen again) is not retried.  Runs that still fail are marked
``"failed"`` with their error in the manifest; by default :func:`sweep` then
raises :class:`SweepError` after every other run has finished.

**Two sweeps on one store.** An attempt holds an exclusive lock on
``<id>.lock`` (``fcntl.flock``) while it records the run, so a second sweep
started on the same store, or a duplicate task, waits for it and then finds
the run finished ("skipped") instead of writing the same partial file: two
builds launched by mistake on one store once clobbered each other's partial
files (the damaged-file branch above deleted a live run's file).  The lock
goes with the process that holds it, so a killed attempt never blocks the
next.  Where ``fcntl`` is missing (Windows), or on a shared file system
without working locks, this guard is absent and one store must have one
sweep at a time.  The manifest is rewritten by each sweep; the run files
remain the truth (``plan`` reads them).
"""
import contextlib
import copy
import dataclasses
import datetime
import hashlib
import inspect
import itertools
import json
import math
import os
import re
import time
import uuid
import warnings
from pathlib import Path

import numpy as np

from .. import __version__, schemas
from .._deprecation import OLD_SAMPLING_RATE, rename_key, renamed, sampling_rate_of
from ..errors import SimulationError
from ..scenes.geometry import InclinedChute, ShearCell

__all__ = ["MANIFEST", "PARTIAL", "WORKER_ENV", "FILE_OPTIONS", "SweepError", "run_id", "sweep",
           "plan", "index", "open_runs", "read_sweep"]

#: File name of the manifest in a store.
MANIFEST = "sweep.json"
#: Suffix of a run being recorded (``<id>.partial.nc``).
PARTIAL = ".partial.nc"
#: Environment of the LocalCluster's worker processes.
WORKER_ENV = {"NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}
#: Keys of a sweep file passed on to :func:`sweep` (besides ``scenes``, ``store``).
FILE_OPTIONS = ("duration", "sampling_rate", "sampling", "steady_tolerance", "max_blocks", "min_blocks",
                "chunk_duration", "rheology", "rheology_interval", "retries")

_FORMAT = "basalseis sweep store"
_FORMAT_VERSION = 1
_NOT_OPTIONS = ("scene", "duration", "sampling_rate", "out", "progress", "resume", "overwrite")
_NOT_IN_ID = ("chunk_duration",)  # changes how a record is written, not the record
_RESULT_KEYS = ("steady", "mu_w", "samples", "wall_time", "finished")


class SweepError(RuntimeError):
    """Runs of a sweep failed; ``.index`` is the sweep's index (see :func:`sweep`)."""

    def __init__(self, message, index):
        super().__init__(message)
        self.index = index


# --------------------------------------------------------------------------
# Run ids
# --------------------------------------------------------------------------
def _record_options(options):
    """The simulate options that change the record, defaults filled in (for the id)."""
    from ..scenes.simulation import simulate

    params = inspect.signature(simulate).parameters
    allowed = [k for k in params if k not in _NOT_OPTIONS]
    unknown = sorted(set(options) - set(allowed))
    if unknown:
        raise TypeError(f"sweep() got an unexpected keyword argument {unknown[0]!r} "
                        f"(simulate options: {', '.join(allowed)})")
    record = {k: options.get(k, params[k].default) for k in allowed if k not in _NOT_IN_ID}
    if record.get("min_blocks") == 1:
        record.pop("min_blocks")  # the default: runs made before the option keep their ids
    if "rheology" in record:
        if record["rheology"] is None or record["rheology"] is False:
            record["rheology"] = False
            record.pop("rheology_interval", None)  # not used without rheology
        else:
            from ..dem.coarse_grain import CoarseGraining

            record["rheology"] = dataclasses.asdict(CoarseGraining.coerce(record["rheology"]))
    return record


def _canonical(value):
    """Plain JSON data in which 4 and 4.0 are the same value."""
    if isinstance(value, dict):
        return {str(k): _canonical(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_canonical(v) for v in value]
    if isinstance(value, (np.ndarray, np.generic)):
        return _canonical(value.tolist())
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return value
    if isinstance(value, (int, float)):
        return float(value)
    raise TypeError(f"cannot hash {type(value).__name__} {value!r} into a run id")


def _prefix(scene):
    if isinstance(scene, ShearCell):
        parts = [scene.kind, f"v{scene.wall_velocity:g}", f"p{scene.pressure:g}"]
    else:
        parts = [scene.kind, f"a{scene.angle:g}"]
    parts.append(f"s{scene.seed}")
    return re.sub(r"[^A-Za-z0-9.+_-]", "_", "-".join(parts))


def _digest(document):
    """First 10 hex digits of the SHA-256 of a document's canonical JSON."""
    text = json.dumps(_canonical(document), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:10]


def _id(scene, duration, sampling_rate, record):
    params = scene.to_dict()
    if params.get("fluid", 0) is None:
        del params["fluid"]  # dry: the id it had before scenes could hold a fluid
    if params.get("plate_absorber", 1) == 0:
        del params["plate_absorber"]  # free plate: the id it had before plates had absorbers
    # "sample_rate", the old name, kept: the ids of the runs in earlier stores must still match
    document = {"scene": params, "duration": duration, "sample_rate": sampling_rate,
                "options": record}
    return f"{_prefix(scene)}-{_digest(document)}"


@renamed(sample_rate="sampling_rate")
def run_id(scene, duration=1.0, sampling_rate=100e3, **options):
    """The id of a run in a store: its file is ``<store>/<id>.nc`` (see the module doc).

    Parameters
    ----------
    scene : ShearCell or InclinedChute
    duration : float
        Length of the record [s].
    sampling_rate : float
        Sampling rate of the force plate [Hz].
    **options
        Options of :func:`basalseis.simulate`, as given to :func:`sweep`.

    Returns
    -------
    str
    """
    _check_scene(scene, "scene")
    return _id(scene, float(duration), float(sampling_rate), _record_options(options))


# --------------------------------------------------------------------------
# Planning and the store
# --------------------------------------------------------------------------
def _check_scene(scene, name):
    if not isinstance(scene, (ShearCell, InclinedChute)):
        raise TypeError(f"{name} must be a ShearCell or InclinedChute, got "
                        f"{type(scene).__name__}")


def _check_record(duration, sampling_rate):
    for name, value in (("duration", duration), ("sampling_rate", sampling_rate)):
        if isinstance(value, bool) or not isinstance(value, (int, float)) \
                or not math.isfinite(value) or value <= 0:
            raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    if round(duration * sampling_rate) < 1:
        raise ValueError(f"duration ({duration} s) holds no sample at {sampling_rate} Hz")


def _plan(scenes, duration, sampling_rate, options):
    """Runs by id: ``{id: (scene, manifest entry)}``, in order, duplicates merged."""
    from ..scenes.scenefile import scene_to_dict

    _check_record(duration, sampling_rate)
    if isinstance(scenes, (ShearCell, InclinedChute)):
        scenes = [scenes]
    scenes = list(scenes)
    if not scenes:
        raise ValueError("scenes is empty: nothing to sweep")
    record = _record_options(options)
    runs = {}
    for i, scene in enumerate(scenes):
        _check_scene(scene, f"scenes[{i}]")
        rid = _id(scene, float(duration), float(sampling_rate), record)
        if rid not in runs:
            # the manifest keeps the old key "sample_rate": stores are shared with earlier
            # releases (a campaign's pinned clone), whose index() reads it
            entry = {"file": rid + ".nc", "scene": schemas.jsonable(scene_to_dict(scene)),
                     "duration": float(duration), OLD_SAMPLING_RATE: float(sampling_rate),
                     "options": schemas.jsonable(record)}
            runs[rid] = (scene, entry)
    return runs


def _paths(store, rid):
    final = Path(store) / f"{rid}.nc"
    partial = Path(store) / f"{rid}{PARTIAL}"
    return final, partial, Path(os.fspath(partial) + ".checkpoint.npz")


def _runup_path(partial):
    """The run-up's checkpoint beside a partial record (simulate's, see basalseis.scenes.simulation)."""
    return Path(os.fspath(partial) + ".runup.npz")


def _state(store, rid):
    """``"finished"``, ``"partial"`` (a partial file or checkpoint) or ``"pending"``."""
    final, partial, checkpoint = _paths(store, rid)
    if final.exists():
        return "finished"
    if partial.exists() or checkpoint.exists() or _runup_path(partial).exists():
        return "partial"
    return "pending"


def _clear_leftovers(store, rid):
    """Delete a finished run's partial record and checkpoints, if any.

    A run is finished once its partial record is renamed ``<id>.nc``; its
    checkpoints are deleted just after, so a kill in between leaves them
    behind.  They are no use to anyone then, and nothing in them is lost."""
    _, partial, checkpoint = _paths(store, rid)
    for path in (partial, checkpoint, _runup_path(partial)):
        path.unlink(missing_ok=True)


def _read_manifest(store, required=False):
    path = Path(store) / MANIFEST
    if not path.exists():
        if required:
            raise FileNotFoundError(f"{store}: no sweep manifest {MANIFEST} (not a sweep store)")
        return {"format": _FORMAT, "version": _FORMAT_VERSION, "runs": {}}
    with open(path, encoding="utf-8") as f:
        manifest = json.load(f)
    if manifest.get("format") != _FORMAT or manifest.get("version") != _FORMAT_VERSION:
        raise ValueError(f"{path}: not a version-{_FORMAT_VERSION} {_FORMAT} manifest")
    return manifest


def _write_manifest(store, manifest):
    path = Path(store) / MANIFEST
    manifest["basalseis"] = __version__
    manifest["updated"] = _now()
    tmp = path.with_name(f"{path.name}.{os.getpid()}.tmp")
    with open(tmp, "w", encoding="utf-8") as f:
        json.dump(_strict_json(manifest), f, indent=1, allow_nan=False)
        f.write("\n")
    os.replace(tmp, path)


def _strict_json(value):
    """``value`` with NaN and infinities as ``null`` (standard JSON, for jq and friends)."""
    if isinstance(value, dict):
        return {k: _strict_json(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_strict_json(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _now():
    return datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")


def _summary(path):
    """Record summary of a finished run file: steady, mu_w (Eq. MU_W), samples."""
    import xarray as xr

    with xr.open_dataset(path) as ds:
        fy = float(ds["force_y"].mean())
        return {"steady": int(ds.attrs.get("steady", 1)),
                "mu_w": float(ds["force_x"].mean()) / fy if fy != 0 else float("nan"),
                "samples": int(ds.sizes["time"])}


# --------------------------------------------------------------------------
# One run, on a worker
# --------------------------------------------------------------------------
def _execute(scene, final, duration, sampling_rate, options):
    """Record one run to ``<id>.partial.nc`` and rename it to ``final`` (runs on a worker).

    Returns a small dict (the dataset stays on the worker): ``status``
    ("ran", "resumed", "skipped" when another attempt finished it, "failed"
    after a SimulationError), ``wall_time`` [s], ``steady``, ``mu_w``,
    ``samples`` and the warnings raised, as ``(category, message)``.
    """
    final = Path(final)
    rid = final.name[:-len(".nc")]
    if final.exists():
        return {"status": "skipped", "warnings": []}
    with _run_lock(final.parent / f"{rid}.lock"):
        if final.exists():  # another attempt finished it while this one waited
            _clear_leftovers(final.parent, rid)
            return {"status": "skipped", "warnings": []}
        return _record(scene, final, rid, duration, sampling_rate, options)


@contextlib.contextmanager
def _run_lock(path):
    """Hold an exclusive ``flock`` on ``path`` (created if missing) for the block;
    waits while another process holds it.  No lock where ``fcntl`` is missing."""
    try:
        import fcntl
    except ImportError:  # Windows: unguarded (module doc)
        yield
        return
    with open(path, "a") as handle:
        fcntl.flock(handle.fileno(), fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle.fileno(), fcntl.LOCK_UN)


def _record(scene, final, rid, duration, sampling_rate, options):
    """The body of :func:`_execute`, under the run's lock."""
    from ..scenes.simulation import simulate

    _, partial, checkpoint = _paths(final.parent, rid)
    runup = _runup_path(partial)
    resumed = checkpoint.exists() or runup.exists()
    if not resumed:  # a partial record without checkpoints cannot be resumed: the run starts again
        partial.unlink(missing_ok=True)
    start = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            try:
                ds = simulate(scene, duration=duration, sampling_rate=sampling_rate, out=partial,
                              resume=True, **options)
            except OSError:
                if not resumed:
                    raise
                # the partial file was damaged when its run was killed: start again
                partial.unlink(missing_ok=True)
                checkpoint.unlink(missing_ok=True)
                runup.unlink(missing_ok=True)
                resumed = False
                ds = simulate(scene, duration=duration, sampling_rate=sampling_rate, out=partial,
                              **options)
        except SimulationError as exc:  # deterministic: a retry would blow up again
            return {"status": "failed", "error": f"SimulationError: {exc}",
                    "warnings": [(w.category, str(w.message)) for w in caught]}
    result = {"status": "resumed" if resumed else "ran",
              "wall_time": time.perf_counter() - start,
              "steady": int(ds.attrs.get("steady", 1)),
              "mu_w": float(ds.attrs.get("mu_w", float("nan"))),
              "samples": int(ds.sizes["time"]),
              "warnings": [(w.category, str(w.message)) for w in caught]}
    os.replace(partial, final)
    _clear_leftovers(final.parent, rid)
    return result


# --------------------------------------------------------------------------
# The sweep
# --------------------------------------------------------------------------
def _import_distributed():
    try:
        import distributed
    except ImportError as exc:
        raise ImportError("basalseis.regimes.sweep needs dask.distributed: pip install "
                          "'basalseis[sweep]' (or pip install 'dask[distributed]')") from exc
    return distributed


def _cpus():
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


@contextlib.contextmanager
def _connect(client, n_workers, n_tasks):
    """The client to submit to: ours (closed afterwards) or the caller's (left open)."""
    distributed = _import_distributed()
    if client is None:
        n = max(1, min(n_workers or _cpus(), n_tasks))
        with distributed.LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                      env=dict(WORKER_ENV), dashboard_address=":0") as cluster, \
                distributed.Client(cluster) as ours:
            yield ours
    elif isinstance(client, str):
        with distributed.Client(client) as ours:
            yield ours
    else:
        yield client


@renamed(sample_rate="sampling_rate")
def sweep(scenes, store, client=None, *, duration=1.0, sampling_rate=100e3, retries=2,
          n_workers=None, progress=True, errors="raise", **options):
    """Run many scenes as ``dask.distributed`` tasks, one netCDF file each, into a store.

    Finished runs are skipped and unfinished ones resumed, so calling it again
    after a crash (or with more scenes) runs only what is missing (module doc).

    Parameters
    ----------
    scenes : sequence of ShearCell or InclinedChute
        The scenes (:mod:`basalseis.scenes`; :func:`read_sweep` for a file).
    store : str or path
        Folder of the run files and the manifest ``sweep.json``; created if
        needed.  Every worker must see it at the same path.
    client : distributed.Client or str, optional
        Where to run: default a ``LocalCluster`` on this machine (closed at
        the end); a client of any cluster (left open); or a scheduler address
        such as ``"tcp://host:8786"``.
    duration : float
        Length of each record [s], > 0.
    sampling_rate : float
        Sampling rate of the force plate [Hz], > 0 (the old keyword
        ``sample_rate`` still works, with a ``DeprecationWarning``).
    retries : int
        Times a run whose task raised is tried again, >= 0 (a killed worker's
        run is rescheduled by dask in any case; a ``SimulationError`` is not
        retried).
    n_workers : int, optional
        Worker processes of the LocalCluster (default: one per core, at most
        one per run to do); ignored with ``client``.
    progress : bool
        Show a tqdm progress bar over the runs.
    errors : {"raise", "warn"}
        What failed runs do once every other run has finished: raise
        :class:`SweepError` (default) or issue a ``RuntimeWarning``.
    **options
        Options of :func:`basalseis.simulate` for every run: ``sampling``,
        ``steady_tolerance``, ``max_blocks``, ``chunk_duration``,
        ``rheology``, ``rheology_interval``.

    Returns
    -------
    xarray.Dataset
        The sweep's index, dim ``run`` (the run ids, in the order of
        ``scenes``): ``status`` (what this call did: "ran", "resumed",
        "skipped", "failed"), ``path`` (the run's netCDF file), the scene's
        parameters (``wall_velocity`` [m s-1], ``seed``, ``material_friction``,
        ``size_x`` [d], ...), ``duration`` [s], ``sampling_rate`` [Hz] and the
        record's ``steady`` (1 if the stationarity test passed), ``mu_w``
        (time-mean force_x / force_y) and ``wall_time`` [s].  Select runs by
        parameter and open them with :func:`open_runs`.

    Raises
    ------
    SweepError
        Runs failed (``errors="raise"``); its ``index`` attribute holds the index.
    ImportError
        Without dask.distributed (``pip install 'basalseis[sweep]'``).
    """
    if errors not in ("raise", "warn"):
        raise ValueError(f"errors must be 'raise' or 'warn', got {errors!r}")
    if isinstance(retries, bool) or not isinstance(retries, (int, np.integer)) or retries < 0:
        raise ValueError(f"retries must be an integer >= 0, got {retries!r}")
    if n_workers is not None and (isinstance(n_workers, bool) or
                                  not isinstance(n_workers, (int, np.integer)) or n_workers < 1):
        raise ValueError(f"n_workers must be an integer >= 1, got {n_workers!r}")
    store = Path(store).expanduser().resolve()
    runs = _plan(scenes, duration, sampling_rate, options)
    store.mkdir(parents=True, exist_ok=True)
    manifest = _read_manifest(store)
    status = {}
    for rid, (_, entry) in runs.items():
        old = manifest["runs"].get(rid, {})
        entry = dict(entry)
        if _state(store, rid) == "finished":
            status[rid] = "skipped"
            _clear_leftovers(store, rid)
            entry.update({k: old[k] for k in _RESULT_KEYS if k in old})
            if "mu_w" not in entry:
                entry.update(_summary(store / entry["file"]))
            entry["status"] = "finished"
        else:
            entry["status"] = "pending"
        manifest["runs"][rid] = entry
    _write_manifest(store, manifest)
    todo = [rid for rid in runs if rid not in status]
    try:
        if todo:
            _submit(runs, todo, store, client, n_workers, duration, sampling_rate, retries,
                    progress, options, manifest, status)
    finally:
        _write_manifest(store, manifest)
    index_ = _index(store, manifest, list(runs), status)
    failed = [rid for rid in runs if status.get(rid) == "failed"]
    if failed:
        lines = "\n".join(f"  {rid}: {manifest['runs'][rid].get('error', '?')}" for rid in failed)
        message = (f"{len(failed)} of {len(runs)} runs failed (the others are in {store}; a "
                   f"rerun retries the failed ones):\n{lines}")
        if errors == "raise":
            raise SweepError(message, index_)
        warnings.warn(message, RuntimeWarning, stacklevel=2)
    return index_


def _submit(runs, todo, store, client, n_workers, duration, sampling_rate, retries, progress,
            options, manifest, status):
    """Submit the runs to do, collect them as they finish, keep the manifest up to date."""
    from tqdm.auto import tqdm

    distributed = _import_distributed()
    bar = tqdm(total=len(runs), initial=len(runs) - len(todo), unit="run", desc="sweep",
               disable=not progress)
    try:
        with _connect(client, n_workers, len(todo)) as c:
            token = uuid.uuid4().hex[:8]  # a new key each call: never a result kept from before
            futures = {}
            for rid in todo:
                scene, entry = runs[rid]
                future = c.submit(_execute, scene, os.fspath(store / entry["file"]), duration,
                                  sampling_rate, options, key=f"basalseis-run-{rid}-{token}",
                                  retries=int(retries), pure=False)
                futures[future] = rid
            written = time.monotonic()
            for future in distributed.as_completed(futures):
                rid = futures[future]
                entry = manifest["runs"][rid]
                if future.status == "finished":
                    result = future.result()
                else:
                    try:
                        exc = future.exception()
                    except Exception as lost:  # cancelled or lost: no exception to fetch
                        exc = lost
                    result = {"status": "failed", "error": f"{type(exc).__name__}: {exc}",
                              "warnings": []}
                future.release()
                for category, message in result.pop("warnings"):
                    warnings.warn(f"{rid}: {message}", category, stacklevel=4)
                status[rid] = result.pop("status")
                if status[rid] == "failed":
                    entry.update(status="failed", **result)
                else:
                    entry.pop("error", None)
                    if status[rid] == "skipped":
                        result = _summary(store / entry["file"])
                    entry.update(status="finished", finished=_now(), **result)
                bar.update(1)
                if time.monotonic() - written > 10.0:  # cheap enough for 10 000 runs
                    _write_manifest(store, manifest)
                    written = time.monotonic()
    finally:
        bar.close()


# --------------------------------------------------------------------------
# Reading a store
# --------------------------------------------------------------------------
_INDEX_ATTRS = {
    "path": ("", "netCDF file of the run"),
    "kind": ("", "flow configuration"),
    "duration": ("s", "length of the record"),
    "sampling_rate": ("Hz", "sampling rate of the force plate"),
    "steady": ("1", "1 if the stationarity test passed before the recording, else 0"),
    "mu_w": ("1", "wall friction: time-mean force_x over time-mean force_y"),
    "samples": ("1", "samples in the record"),
    "wall_time": ("s", "wall-clock time of the run's last attempt"),
}
_UNITS = {"diameters": "1", "degrees": "degree"}


def _flat_scene(document):
    """Scene-file document as flat columns: size_x, size_z, tiles_x, ..., material_*."""
    row = {}
    for key, value in document.items():
        if key == "material":
            row.update({f"material_{k}": v for k, v in value.items()})
        elif key in ("size", "tiles"):
            row[f"{key}_x"], row[f"{key}_z"] = value
        else:
            row[key] = value
    return row


def _parameter_attrs(name):
    """units and long_name of a scene parameter column, from the scene schema."""
    schema = schemas.load("scene")["properties"]
    if name.startswith("material_"):
        about = schema["material"]["properties"].get(name[len("material_"):], {})
        about = about.get("description", "")
        about = f"grain material: {about}" if about else ""
    else:
        base, axis = (name[:-2], name[-1]) if name[-2:] in ("_x", "_z") else (name, None)
        about = schema.get(base, {}).get("description", "")
        if axis is not None and base in ("size", "tiles"):
            about = about.replace("along x and z", f"along {axis}")
    match = re.search(r"\s*\[([^\]]+)\]", about)
    if match:
        units = _UNITS.get(match.group(1), match.group(1))
        about = (about[:match.start()] + about[match.end():]).strip()
        if match.group(1) == "diameters":
            about += " in grain diameters"
    else:
        units = "1"
    return {"units": units, "long_name": about}


def _index(store, manifest, ids, status):
    import pandas as pd
    import xarray as xr

    rows = []
    for rid in ids:
        entry = manifest["runs"][rid]
        row = {"run": rid, "status": status[rid], "path": os.fspath(Path(store) / entry["file"])}
        row.update(_flat_scene(entry["scene"]))
        row.update(duration=entry["duration"], sampling_rate=sampling_rate_of(entry))
        for key in ("steady", "mu_w", "samples", "wall_time"):
            value = entry.get(key)
            row[key] = float("nan") if value is None else value
        rows.append(row)
    frame = pd.DataFrame(rows).set_index("run")
    ds = xr.Dataset.from_dataframe(frame)
    for name in ds.data_vars:
        if name == "status":
            ds[name].attrs = {"long_name": "state of the run (sweep: ran, resumed, skipped, "
                                           "failed; index: finished, partial, pending, failed)"}
        elif name in _INDEX_ATTRS:
            units, long_name = _INDEX_ATTRS[name]
            ds[name].attrs = {"long_name": long_name, **({"units": units} if units else {})}
        else:
            ds[name].attrs = _parameter_attrs(name)
    ds["run"].attrs = {"long_name": "run id (file <run>.nc in the store)"}
    ds.attrs = {"store": os.fspath(store), "Conventions": "CF-1.8",
                "history": f"basalseis {__version__} sweep"}
    return ds


@renamed(sample_rate="sampling_rate")
def plan(scenes, store, *, duration=1.0, sampling_rate=100e3, **options):
    """What :func:`sweep` would do, without running anything (no dask needed).

    Parameters are those of :func:`sweep`.

    Returns
    -------
    xarray.Dataset
        The index of the planned runs (as from :func:`sweep`), ``status``
        being each run's state in the store: "finished" (would be skipped),
        "partial" (would resume from its checkpoint, or restart), "pending".
    """
    store = Path(store).expanduser().resolve()
    runs = _plan(scenes, duration, sampling_rate, options)
    old = _read_manifest(store)["runs"] if (store / MANIFEST).exists() else {}
    manifest = {"runs": {rid: {**old.get(rid, {}), **entry} for rid, (_, entry) in runs.items()}}
    status = {rid: _state(store, rid) for rid in runs}
    return _index(store, manifest, list(runs), status)


def index(store):
    """The index of every run a store's manifest lists, with its state now.

    Parameters
    ----------
    store : str or path
        A sweep store.

    Returns
    -------
    xarray.Dataset
        As from :func:`sweep`, ``status`` being "finished", "partial" (a
        partial file or checkpoint), "pending" or "failed" (and not finished
        since).
    """
    store = Path(store).expanduser().resolve()
    manifest = _read_manifest(store, required=True)
    status = {}
    for rid, entry in manifest["runs"].items():
        state = _state(store, rid)
        if state == "finished" and "mu_w" not in entry:
            entry.update(_summary(store / entry["file"]))
        status[rid] = "failed" if state != "finished" and entry.get("status") == "failed" \
            else state
    return _index(store, manifest, list(manifest["runs"]), status)


def open_runs(store, combine=False):
    """The finished runs of a store, as the datasets :func:`basalseis.simulate` returned.

    Parameters
    ----------
    store : str or path
        A sweep store.
    combine : bool
        False (default): a dict of lazily opened datasets by run id.  True:
        one dataset (loaded into memory) with a ``run`` dimension, the
        index's parameters (``wall_velocity``, ``seed``, ...) as coordinates
        along it, and the attributes the runs share; records of different
        lengths are padded with NaN.

    Returns
    -------
    dict of xarray.Dataset or xarray.Dataset
        Each run with the attributes simulate() computes on return (``mu_w``,
        wall granular temperatures) and ``run`` (its id); a run recorded by an
        earlier release has its ``sample_rate`` attribute (the old name) as
        ``sampling_rate``.  Unfinished runs are left out, with a warning.
    """
    import xarray as xr

    from ..scenes.simulation import _wall_summary

    table = index(store)
    finished = [str(r) for r, s in zip(table["run"].values, table["status"].values)
                if s == "finished"]
    if len(finished) < table.sizes["run"]:
        warnings.warn(f"{table.sizes['run'] - len(finished)} of {table.sizes['run']} runs in "
                      f"{store} are not finished; open_runs gives the finished ones "
                      f"(run the sweep again to finish them)", RuntimeWarning, stacklevel=2)
    runs = {}
    for rid in finished:
        ds = xr.open_dataset(str(table["path"].sel(run=rid).item()))
        if combine:
            ds = ds.load()
            ds.close()
        _wall_summary(ds)
        if OLD_SAMPLING_RATE in ds.attrs and "sampling_rate" not in ds.attrs:
            ds.attrs["sampling_rate"] = ds.attrs.pop(OLD_SAMPLING_RATE)
        ds.attrs["run"] = rid
        runs[rid] = ds
    if not combine:
        return runs
    if not runs:
        raise ValueError(f"{store}: no finished run to combine")
    import pandas as pd

    out = xr.concat(list(runs.values()), dim=pd.Index(finished, name="run"), data_vars="all",
                    coords="minimal", compat="override", join="outer",
                    combine_attrs="drop_conflicts")
    out.attrs.pop("run", None)
    params = table.sel(run=finished).drop_vars(["status", "samples", "wall_time"])
    return out.assign_coords({name: params[name] for name in params.data_vars})


# --------------------------------------------------------------------------
# Sweep files
# --------------------------------------------------------------------------
def _scene_document(item, folder, source):
    """A scenes item or grid base: a path, or a table with optional ``file`` + overrides."""
    from ..scenes.scenefile import load_document

    if isinstance(item, str):
        file, overrides = item, {}
    else:
        overrides = dict(item)
        file = overrides.pop("file", None)
    if "run" in overrides:
        raise ValueError(f"{source}: key 'run' does not apply in a sweep (the sweep's duration, "
                         f"sampling_rate, ... apply to every run)")
    document = {}
    if file is not None:
        if not isinstance(file, str) or not file:
            raise ValueError(f"{source}: file = {file!r} must be the path of a scene file")
        path = folder / file
        try:
            document = load_document(path)
        except FileNotFoundError:
            raise FileNotFoundError(f"{source}: no such scene file: {path}") from None
        document.pop("run", None)  # the sweep's settings apply
        source = f"{source} ({path})"
    material = {**document.get("material", {}), **overrides.get("material", {})}
    document.update(overrides)
    if material:
        document["material"] = material
    schemas.check(document, "scene", source=source)
    return document, source


def _grid_documents(grid, folder, source):
    grid = dict(grid)
    base, _ = _scene_document(grid.pop("base"), folder, f"{source}: grid.base")
    axes = [(key, None, values) for key, values in grid.items() if key != "material"]
    axes += [(key, "material", values) for key, values in grid.get("material", {}).items()]
    documents = []
    for point in itertools.product(*(values for _, _, values in axes)):
        document = copy.deepcopy(base)
        label = []
        for (key, table, _), value in zip(axes, point):
            if table is None:
                document[key] = value
            else:
                document.setdefault(table, {})[key] = value
            label.append(f"{table + '.' if table else ''}{key} = {value!r}")
        where = f"{source}: grid point {', '.join(label)}"
        schemas.check(document, "scene", source=where)
        documents.append((document, where))
    return documents


def read_sweep(path):
    """Read a sweep file (``data_schemas/sweep.schema.json``; ``scenes/sweeps/sweep_small.toml``).

    The format::

        store = "runs/small"       # folder of the runs, relative to this file
        duration = 0.01            # [s], every run
        sampling_rate = 100e3      # [Hz] (sample_rate, the old name, still works, with a warning)
        max_blocks = 20            # any simulate option: sampling, steady_tolerance, ...
        retries = 2

        [[scenes]]                 # one run per item: a scene file's keys ...
        kind = "shear_cell"
        size = [8, 8]
        height = 10

        [[scenes]]                 # ... or a scene file, with overrides
        file = "small_shear_cell.toml"
        pressure = 4000.0

        [grid]                     # and/or a Cartesian product over a base scene
        base = "small_shear_cell.toml"   # or [grid.base] with a scene file's keys
        wall_velocity = [1.0, 2.0, 4.0]
        seed = [0, 1]

        [grid.material]
        friction = [0.3, 0.53]

    ``scenes`` may also be a plain list of paths: ``scenes = ["a.toml", "b.toml"]``.
    The ``[run]`` table of a scene file is ignored: the sweep's settings apply.

    Parameters
    ----------
    path : str or path
        The sweep file.

    Returns
    -------
    dict
        ``scenes`` (list of scenes, those of ``scenes`` first, then the
        grid's, last key fastest), ``store`` (resolved against the file's
        folder) and the file's other settings, keyword arguments of
        :func:`sweep`: ``basalseis.regimes.sweep.sweep(**read_sweep(path))``.

    Raises
    ------
    ValueError
        Naming the file and the offending key (or item, or grid point).
    """
    from ..scenes.scenefile import scene_from_dict

    path = os.fspath(path)
    document = rename_key(schemas.read_toml(path, "sweep"), OLD_SAMPLING_RATE, "sampling_rate", path)
    if "scenes" not in document and "grid" not in document:
        raise ValueError(f"{path}: no runs: give scenes, grid or both")
    for key in ("duration", "sampling_rate", "chunk_duration", "rheology_interval"):
        if key in document and not math.isfinite(document[key]):
            raise ValueError(f"{path}: {key} = {document[key]!r} must be finite")
    if "duration" in document and "sampling_rate" in document \
            and round(document["duration"] * document["sampling_rate"]) < 1:
        raise ValueError(f"{path}: duration = {document['duration']!r} s holds no sample at "
                         f"sampling_rate = {document['sampling_rate']!r} Hz")
    folder = Path(path).parent
    documents = [_scene_document(item, folder, f"{path}: scenes[{i}]")
                 for i, item in enumerate(document.get("scenes", []))]
    if "grid" in document:
        documents += _grid_documents(document["grid"], folder, path)
    out = {"scenes": [scene_from_dict(d, source=where) for d, where in documents],
           "store": os.fspath(folder / document["store"])}
    out.update({key: document[key] for key in FILE_OPTIONS if key in document})
    return out

