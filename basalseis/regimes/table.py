"""The regime table: one row per steady run, its rheology and its basal-force metrics.

The seed's phase space (Figs. Lambda_I, F_TIME, PHSSPC) maps a flow's inertial
number I to what its basal force looks like. This module turns a set of steady
runs (a sweep store, or run Datasets) into that map as a Dataset, ships one
with the package, and gives the table's metrics as smooth functions of I,
which :mod:`basalseis.regimes.inverse` inverts.

Layout (``data_schemas/regime_table.schema.json``), dims ``run`` and
``frequency``:

* the run: ``scene``, ``diameter`` [m], ``density`` [kg m-3], ``kn`` [N m-1],
  ``restitution``, ``particle_friction``, ``plate_area`` [m2],
  ``wall_velocity`` [m s-1], ``pressure`` [Pa], ``angle`` [degree],
  ``height`` [diameters], ``seed``, ``record_duration`` [s],
  ``sampling_rate`` [Hz] (``sample_rate`` in tables of earlier releases,
  renamed by :func:`load_table`), ``steady``;
* its rheology: ``inertial_number`` (and where it came from,
  ``inertial_number_source``), ``solid_fraction`` (Phi), ``effective_friction``
  (mu), ``dimensionless_temperature`` (Theta), each with ``*_stderr``, and
  ``wall_friction`` (mu_w);
* its basal-force metrics: ``mean_force`` <F> [N], ``fluctuation`` Lambda from
  the seed's size-dependent ``fluctuation_fmin`` (1 Hz at 5 mm, proportional
  to 1/d) to Nyquist, ``mean_frequency`` and ``corner_frequency`` [Hz],
  ``particle_timescale`` tau_p [s], ``scaled_mean_frequency`` f_mean tau_p and
  ``scaled_corner_frequency`` f_c tau_p;
* its spectrum: ``psd`` (run, frequency), the periodogram of the force
  averaged in logarithmic bins (``bins_per_decade`` per decade, edges at
  10^(k / bins_per_decade) Hz, the same for every run) and divided by <F>^2
  [Hz-1], and ``psd_bandwidth`` [Hz], the width of the periodogram bins that
  fell into each log bin (0 where the run has none), and ``psd_frequency``
  [Hz], their mean frequency (NaN where none), and ``amplitude``
  [Hz^-0.5], the mean of the periodogram's square root over <F> (the
  amplitude spectrum of Eq. FMEAN: the root of a mean periodogram is not the
  mean of the roots, by 13 % for one periodogram bin). Lambda and f_mean over
  any band are sums over these bins (:func:`band_metrics`), so they can be
  recomputed for a seismometer's band without the runs.

Where I comes from, in order: :func:`basalseis.analysis.rheology` of the run's
coarse-graining snapshots (a run simulated with ``rheology=True``); the run's
``attrs["inertial_number"]``; for a shear cell, the global shear rate,
``I = (V / H) d / sqrt(P / rho_s)`` with ``H = height * d`` (the nominal bed
height; the coarse-grained I of a shear cell is smaller, since shear
concentrates near the plates). A chute needs the snapshots.

References
----------
.. [1] Zrelak, P., Breard, E. C. P., & Dufek, J. Basal force fluctuations and
   granular rheology. *JGR: Earth Surface*: Eqs. (PSD), (Lambda), (FMEAN),
   (tau_p), (I); Figs. F_TIME, Lambda_I, PHSSPC.
.. [2] Cleveland, W. S. (1979). Robust locally weighted regression and
   smoothing scatterplots. *J. Am. Stat. Assoc.* 74, 829-836 (local linear
   smoothing, used by :func:`trend`).
.. [3] Percival, D. B., & Walden, A. T. (1993). *Spectral Analysis for
   Physical Applications*. Cambridge University Press, ch. 6 (the periodogram's
   chi-square scatter and the correlation of windowed bins, used by
   :func:`band_metrics` and :func:`window_variance`).
"""
from __future__ import annotations

import math
import os
import warnings
from collections.abc import Mapping
from importlib import resources

import numpy as np
import xarray as xr

from .. import __version__, schemas
from ..analysis import records, spectra

__all__ = ["REGIMES", "REGIME_BOUNDARIES", "BINS_PER_DECADE", "VARIABLES", "SCENES", "FLUID_TOLERANCE",
           "COHERENCE_VARIABLES", "COHERENCE_BANDS_PER_DECADE", "coherence_model",
           "regime_of", "scene_rows", "build_table", "load_table", "current_names", "validate_table",
           "band_metrics", "trend", "window_variance"]

#: The seed's four regimes (Fig. PHSSPC), in order of increasing I.
REGIMES = ("quasi-static", "intermediate", "transitional", "collisional")
#: Inertial numbers separating them.
REGIME_BOUNDARIES = (1e-3, 1e-2, 1e-1)
#: Default resolution of the tabulated spectra.
BINS_PER_DECADE = 10
#: The shipped table, inside the package.
SHIPPED = "data/regime_table.nc"
#: Var(sqrt(P)) / E[P] of one periodogram bin P (chi-square with 2 degrees of freedom).
AMPLITUDE_VARIANCE = 1.0 - math.pi / 4.0

_R = ("run",)
#: name -> (dims, units, long_name) of every table variable (units None: a string).
VARIABLES = {
    "scene": (_R, None, "flow configuration"),
    "diameter": (_R, "m", "grain diameter d"),
    "density": (_R, "kg m-3", "solid density rho_s"),
    "kn": (_R, "N m-1", "normal contact stiffness k_n"),
    "restitution": (_R, "1", "normal coefficient of restitution e_n"),
    "particle_friction": (_R, "1", "Coulomb friction coefficient of the grains mu_p"),
    "plate_area": (_R, "m2", "area of the force plate"),
    "wall_velocity": (_R, "m s-1", "top-plate velocity (shear cell)"),
    "pressure": (_R, "Pa", "confining pressure (shear cell)"),
    "angle": (_R, "degree", "inclination (chute)"),
    "height": (_R, "1", "bed height in diameters"),
    "seed": (_R, "1", "random seed of the run"),
    "record_duration": (_R, "s", "length of the force record"),
    "sampling_rate": (_R, "Hz", "sampling rate of the force plate"),
    "steady": (_R, "1", "1 when the run passed the stationarity test"),
    "size_x": (_R, "1", "domain size along x (streamwise) in diameters"),
    "size_z": (_R, "1", "domain size along z (spanwise) in diameters"),
    "dt_factor": (_R, "1", "time step as a fraction of the contact duration: dt = t_col / dt_factor"),
    "runup_time": (_R, "s", "simulated time of flow before the record (stationarity blocks)"),
    "runup_strain": (_R, "1", "shear strain V t / H of the run-up (shear cell; NaN for a chute)"),
    "fluid_density": (_R, "kg m-3", "density of the interstitial fluid (0: dry)"),
    "fluid_viscosity": (_R, "Pa s", "dynamic viscosity of the interstitial fluid (0: dry)"),
    "stokes_number": (_R, "1", "Stokes number rho_s gamma d^2 / eta at the global shear rate (NaN: dry)"),
    "inertial_number": (_R, "1", "inertial number I"),
    "inertial_number_stderr": (_R, "1", "standard error of the inertial number"),
    "inertial_number_source": (_R, None, "where I came from: rheology, attrs or global_shear_rate"),
    "solid_fraction": (_R, "1", "bed-averaged solid fraction Phi"),
    "solid_fraction_stderr": (_R, "1", "standard error of the solid fraction"),
    "effective_friction": (_R, "1", "effective friction mu = |sigma_xy| / P_s"),
    "effective_friction_stderr": (_R, "1", "standard error of the effective friction"),
    "dimensionless_temperature": (_R, "1", "dimensionless granular temperature Theta = rho_s T / P_s"),
    "dimensionless_temperature_stderr": (_R, "1", "standard error of Theta"),
    "wall_friction": (_R, "1", "wall friction mu_w = <F_x> / <F_y>"),
    "mean_force": (_R, "N", "time-mean basal normal force <F>"),
    "fluctuation": (_R, "1", "force fluctuation Lambda, size-dependent fmin to Nyquist"),
    "fluctuation_fmin": (_R, "Hz", "lower bound of the Lambda integral"),
    "mean_frequency": (_R, "Hz", "amplitude-weighted mean frequency f_mean"),
    "corner_frequency": (_R, "Hz", "corner frequency f_c (half the plateau power)"),
    "particle_timescale": (_R, "s", "particle deformation time scale tau_p"),
    "scaled_mean_frequency": (_R, "1", "f_mean tau_p"),
    "scaled_corner_frequency": (_R, "1", "f_c tau_p"),
    "fluctuation_error": (_R, "1", "relative random error of Lambda (batch means of 8 segments)"),
    "low_frequency_slope": (_R, "1", "log-log slope of the force PSD from the lowest bin to 100 Hz"),
    "low_frequency_slope_stderr": (_R, "1", "standard error of the low-frequency slope"),
    "plate_mode_frequency": (_R, "Hz", "frequency of the strongest PSD peak between 100 Hz and 10 kHz"),
    "plate_mode_q": (_R, "1", "quality factor of that peak (half-power bandwidth)"),
    "plate_mode_prominence": (_R, "1", "that peak's power over the median power of 100 Hz-10 kHz"),
    "psd": (("run", "frequency"), "Hz-1", "log-binned force PSD over the squared mean force"),
    "psd_bandwidth": (("run", "frequency"), "Hz", "width of the periodogram bins in each log bin"),
    "psd_frequency": (("run", "frequency"), "Hz", "mean frequency of the periodogram bins in each log bin"),
    "amplitude": (("run", "frequency"), "Hz^-0.5", "log-binned root of the periodogram over the mean force"),
}
#: The coherence model of a row (issue #24), present when the table is built with
#: ``coherence=True``: :func:`basalseis.analysis.upscale.fit_coherence` of the run's tiles
#: in half-decade bands (dim ``coherence_band``); NaN for a row without tiles.
COHERENCE_VARIABLES = {
    "coherence_plate": (("run", "coherence_band"), "1", "plate-wide coherence c of the tiles (upscale.fit_coherence)"),
    "coherence_bed": (("run", "coherence_band"), "1", "amplitude a of the tiles' decaying coherence"),
    "correlation_length_x": (("run", "coherence_band"), "m", "streamwise correlation length l_x of the tiles"),
    "correlation_length_z": (("run", "coherence_band"), "m", "spanwise correlation length l_z of the tiles"),
    "coherence_fit_residual": (("run", "coherence_band"), "1", "rms of measured minus fitted coherence"),
    "coherence_tile_psd": (("run", "coherence_band"), "Hz-1",
                           "band-mean PSD of one tile's force over the squared mean tile force"),
    "tiles_x": (_R, "1", "tiles of the force plate along x (streamwise)"),
    "tiles_z": (_R, "1", "tiles of the force plate along z (spanwise)"),
    "tile_length_x": (_R, "m", "tile pitch along x"),
    "tile_length_z": (_R, "m", "tile pitch along z"),
    "mean_tile_force": (_R, "N", "time-mean force on one tile, mean over the tiles"),
    "coherence_periodic": (_R, "1", "1 when the separations were taken with the minimum image (whole plate)"),
}
#: Bands per decade of the stored coherence model.
COHERENCE_BANDS_PER_DECADE = 2
_STRINGS = ("scene", "inertial_number_source")
_RHEOLOGY = {"inertial_number": "inertial_number", "solid_fraction": "bed_solid_fraction",
             "effective_friction": "effective_friction", "dimensionless_temperature": "dimensionless_temperature"}


def regime_of(inertial_number):
    """The seed's regime of each inertial number (Fig. PHSSPC).

    Parameters
    ----------
    inertial_number : float or array_like
        I (dimensionless).

    Returns
    -------
    str or numpy.ndarray of str
        ``"quasi-static"`` (I < 1e-3), ``"intermediate"`` (1e-3 <= I < 1e-2),
        ``"transitional"`` (1e-2 <= I < 1e-1), ``"collisional"`` (I >= 1e-1);
        ``"unknown"`` where I is NaN or not positive.
    """
    i = np.asarray(inertial_number, dtype=np.float64)
    names = np.array(REGIMES + ("unknown",), dtype=object)
    index = np.searchsorted(REGIME_BOUNDARIES, np.where(i > 0, i, 1.0), side="right")
    out = np.asarray(names[np.where(np.isfinite(i) & (i > 0), index, len(REGIMES))])
    return str(out.item()) if out.ndim == 0 else out.astype(str)


# --------------------------------------------------------------------------
# Building
# --------------------------------------------------------------------------
def _edges(k0, k1, per_decade):
    return 10.0 ** (np.arange(k0, k1 + 1) / per_decade)


def _bin_index(frequency, per_decade):
    """Integer k of the log bin [10^(k/B), 10^((k+1)/B)) of each frequency > 0."""
    return np.floor(np.round(per_decade * np.log10(frequency), 9)).astype(np.int64)


def _bin_psd(frequency, power, k0, n_bins, per_decade):
    """Mean of ``power`` in each log bin, the bandwidth (Hz) it covers, the mean frequency (Hz)
    of its members and the mean of their square roots."""
    f, p = frequency[1:], power[1:]  # 0 Hz is the mean, never a fluctuation
    df = frequency[1] - frequency[0]
    index = _bin_index(f, per_decade) - k0
    inside = (index >= 0) & (index < n_bins)  # frequencies beyond the grid are dropped
    index, p = index[inside], p[inside]
    counts = np.bincount(index, minlength=n_bins)[:n_bins]
    sums = np.bincount(index, weights=p, minlength=n_bins)[:n_bins]
    centres = np.bincount(index, weights=f[inside], minlength=n_bins)[:n_bins]
    roots = np.bincount(index, weights=np.sqrt(p), minlength=n_bins)[:n_bins]
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.where(counts > 0, sums / counts, np.nan)
        centre = np.where(counts > 0, centres / counts, np.nan)
        root = np.where(counts > 0, roots / counts, np.nan)
    return mean, counts * df, centre, root


def _rheology(ds, blocks, rid):
    """(values, stderrs, source) of I, Phi, mu, Theta for one run."""
    nan = {key: math.nan for key in _RHEOLOGY}
    if "cg_density" in ds:
        from ..analysis.rheology import rheology

        rh = rheology(ds, blocks=blocks)
        values = {key: float(rh[src]) for key, src in _RHEOLOGY.items()}
        errors = {key: float(rh[f"{src}_stderr"]) for key, src in _RHEOLOGY.items()}
        return values, errors, "rheology"
    attrs = ds.attrs
    if "inertial_number" in attrs:
        values = {key: float(attrs.get(key, math.nan)) for key in _RHEOLOGY}
        errors = {key: float(attrs.get(f"{key}_stderr", math.nan)) for key in _RHEOLOGY}
        return values, errors, "attrs"
    if attrs.get("scene") == "shear_cell" and all(k in attrs for k in ("wall_velocity", "pressure", "height")):
        inertial = float(attrs["wall_velocity"]) / (float(attrs["height"])
                                                    * math.sqrt(float(attrs["pressure"]) / float(attrs["density"])))
        return {**nan, "inertial_number": inertial}, dict(nan), "global_shear_rate"
    raise ValueError(f"run {rid}: no inertial number: simulate it with rheology=True (coarse-graining "
                     f"snapshots), or set attrs['inertial_number']; only a shear cell has a global "
                     f"shear rate to fall back on")


def _row(ds, rid, component, blocks):
    """Scalars and the periodogram of one run."""
    for key in ("diameter", "kn", "density", "plate_area"):
        if key not in ds.attrs:
            raise ValueError(f"run {rid}: attrs lack {key!r} (a basalseis.simulate record has it)")
    x, fs = records.force_series(ds, None, component)
    mean = float(np.mean(x))
    if not mean > 0:
        raise ValueError(f"run {rid}: the mean of {component} is {mean:g} N; the basal normal force must "
                         f"press into the plate (> 0) for Lambda = var / <F>^2 to mean anything")
    f, p = spectra.psd(x, fs)
    attrs = ds.attrs
    d, kn, rho = float(attrs["diameter"]), float(attrs["kn"]), float(attrs["density"])
    fmin = spectra.fmin_for_diameter(d)
    tau = spectra.particle_timescale(d, kn, rho)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        try:
            corner = spectra.corner_frequency(x, fs)
        except ValueError:
            corner = math.nan
    values, errors, source = _rheology(ds, blocks, rid)
    fmean = spectra.mean_frequency_from_psd(f, p)
    diagnostics = _diagnostics(x, fs, f, p, fmin)
    size = np.atleast_1d(np.asarray(attrs.get("size", [math.nan, math.nan]), dtype=float))
    runup = float(attrs.get("steady_blocks", math.nan)) * float(attrs.get("block_duration", math.nan))
    height = float(attrs.get("height", math.nan))
    strain = (runup * float(attrs["wall_velocity"]) / (height * d)
              if "wall_velocity" in attrs and str(attrs.get("scene")) == "shear_cell" else math.nan)
    row = {
        "scene": str(attrs.get("scene", attrs.get("kind", "unknown"))),
        "diameter": d, "density": rho, "kn": kn,
        "restitution": float(attrs.get("material_restitution", math.nan)),
        "particle_friction": float(attrs.get("material_friction", math.nan)),
        "plate_area": float(attrs["plate_area"]),
        "wall_velocity": float(attrs.get("wall_velocity", math.nan)),
        "pressure": float(attrs.get("pressure", math.nan)),
        "angle": float(attrs.get("angle", math.nan)),
        "height": float(attrs.get("height", math.nan)),
        "seed": int(attrs.get("seed", -1)),
        "record_duration": x.size / fs, "sampling_rate": fs,
        "steady": int(attrs.get("steady", 1)),
        "size_x": float(size[0]), "size_z": float(size[-1]),
        "dt_factor": float(attrs.get("dt_factor", math.nan)),
        "runup_time": runup, "runup_strain": strain,
        "fluid_density": float(attrs.get("fluid_density", 0.0)),
        "fluid_viscosity": float(attrs.get("fluid_viscosity", 0.0)),
        "stokes_number": float(attrs.get("global_stokes_number", math.nan)),
        "inertial_number_source": source,
        "wall_friction": float(attrs.get("mu_w", math.nan)),
        "mean_force": mean,
        "fluctuation": spectra.fluctuation_from_psd(f, p, mean, fmin) if fmin < f[-1] else math.nan,
        "fluctuation_fmin": fmin,
        "mean_frequency": fmean, "corner_frequency": corner, "particle_timescale": tau,
        "scaled_mean_frequency": fmean * tau, "scaled_corner_frequency": corner * tau,
        **diagnostics,
    }
    for key in _RHEOLOGY:
        row[key], row[f"{key}_stderr"] = values[key], errors[key]
    return row, f, p


#: Segments of the batch-means estimate of Lambda's random error (``fluctuation_error``).
ERROR_SEGMENTS = 8


def _diagnostics(x, fs, f, p, fmin):
    """Lambda's random error, the slope below 100 Hz and the strongest peak of 100 Hz-10 kHz."""
    nan = math.nan
    out = {"fluctuation_error": nan, "low_frequency_slope": nan, "low_frequency_slope_stderr": nan,
           "plate_mode_frequency": nan, "plate_mode_q": nan, "plate_mode_prominence": nan}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        # batch means: Lambda of each of ERROR_SEGMENTS equal segments (from fmin, or the
        # segment's lowest bin if higher); their spread over sqrt(count) is the random error
        # of their mean, i.e. of the whole record's Lambda when segments are independent
        # (the T^-1/2 scaling of spectra.required_duration)
        n = x.size // ERROR_SEGMENTS
        if n >= 16:
            values = []
            for k in range(ERROR_SEGMENTS):
                seg = x[k * n:(k + 1) * n]
                fs_, ps_ = spectra.psd(seg, fs)
                values.append(spectra.fluctuation_from_psd(fs_, ps_, float(np.mean(seg)), max(fmin, fs_[1])))
            values = np.array(values)
            if np.all(np.isfinite(values)) and values.mean() > 0:
                out["fluctuation_error"] = float(values.std(ddof=1) / values.mean() / math.sqrt(values.size))
        try:
            out["low_frequency_slope"], out["low_frequency_slope_stderr"] = \
                spectra.spectral_slope_from_psd(f, p, None, 100.0)
        except ValueError:
            pass
        if fs / 2 > 10e3:
            try:
                (out["plate_mode_frequency"], out["plate_mode_q"],
                 out["plate_mode_prominence"]) = spectra.resonance(x, fs, 100.0, 10e3)
            except ValueError:
                pass
    return out


def _runs(runs):
    """(run id, Dataset) pairs from a store path, a mapping or a sequence."""
    if isinstance(runs, (str, os.PathLike)):
        from .sweep import open_runs

        runs = open_runs(runs)
    if isinstance(runs, xr.Dataset):
        runs = [runs]
    items = list(runs.items()) if isinstance(runs, Mapping) else \
        [(None, r) for r in runs]
    out = []
    for i, (key, ds) in enumerate(items):
        if isinstance(ds, (str, os.PathLike)):
            ds = xr.load_dataset(ds)
        if not isinstance(ds, xr.Dataset):
            raise TypeError(f"runs: item {i} is a {type(ds).__name__}, not a run Dataset or netCDF path")
        out.append((str(key if key is not None else ds.attrs.get("run", f"run{i}")), ds))
    if not out:
        raise ValueError("runs: no runs to tabulate")
    return out


def build_table(runs, *, component="force_y", bins_per_decade=BINS_PER_DECADE, include_unsteady=False,
                blocks=10, source=None, coherence=False, coherence_segment=None):
    """Build the regime table from steady runs.

    Parameters
    ----------
    runs : str, path, mapping or sequence
        A sweep store (its finished runs, :func:`basalseis.regimes.sweep.open_runs`),
        a mapping run id -> run Dataset, or a sequence of run Datasets or
        netCDF paths (:func:`basalseis.simulate` records).
    component : str
        Force variable whose spectrum is tabulated; default ``"force_y"``,
        the basal normal force (N).
    bins_per_decade : int
        Logarithmic bins per decade of the tabulated PSDs, >= 1; default 10.
    include_unsteady : bool or sequence of str
        Keep runs whose ``attrs["steady"]`` is 0 (they never passed the
        stationarity test): True for all, or the scene kinds whose unsteady
        runs are kept (e.g. ``("shear_cell",)``: a fast shear cell still
        starting up, whose momentum balance fails within its blocks, is kept
        with its own coarse-grained I; a chute that is stopping or
        accelerating is not); default False drops them all with a warning.
    blocks : int
        Blocks for the standard errors of :func:`basalseis.analysis.rheology`.
    source : str, optional
        What the runs are, for the ``source`` attribute; default the store's
        path or "run datasets".
    coherence : bool
        Also store each row's coherence model (:data:`COHERENCE_VARIABLES`):
        :func:`basalseis.analysis.upscale.tile_coherence` of the run's
        ``force_tiles`` and :func:`~basalseis.analysis.upscale.fit_coherence`
        in half-decade bands, what :func:`coherence_model` gives back to
        :func:`~basalseis.analysis.upscale.footprint_psd` (issue #24). Rows of
        runs without tiles (or of a single tile) hold NaN. Default False.
    coherence_segment : float, optional
        Welch segment (s) of the tiles' cross-spectra; default
        ``tile_coherence``'s (an eighth of the record).

    Returns
    -------
    xarray.Dataset
        The table (module docstring), sorted by inertial number and
        validated against ``data_schemas/regime_table.schema.json``.

    Raises
    ------
    ValueError
        A run without the attrs a record carries, with a mean force <= 0, or
        without any inertial number (see the module docstring); no steady
        run left.

    References
    ----------
    .. [1] Zrelak, Breard & Dufek, *JGR: Earth Surface*, Eqs. (Lambda), (FMEAN),
       (tau_p); Fig. F_TIME(f) for f_c.
    """
    if isinstance(bins_per_decade, bool) or not isinstance(bins_per_decade, (int, np.integer)) \
            or bins_per_decade < 1:
        raise ValueError(f"bins_per_decade must be an integer >= 1; got {bins_per_decade!r}")
    if source is None:
        source = os.fspath(runs) if isinstance(runs, (str, os.PathLike)) else "run datasets"
    if isinstance(include_unsteady, (bool, np.bool_)):
        keep_unsteady = (lambda kind: bool(include_unsteady))
    elif isinstance(include_unsteady, str) or not all(isinstance(k, str) for k in include_unsteady):
        raise TypeError(f"include_unsteady must be a bool or a sequence of scene kinds such as "
                        f"('shear_cell',); got {include_unsteady!r}")
    else:
        kinds = {_SCENE_ALIASES.get(k.strip().lower(), k) for k in include_unsteady}
        keep_unsteady = kinds.__contains__
    rows, spectra_ = [], []
    for rid, ds in _runs(runs):
        kind = str(ds.attrs.get("scene", ds.attrs.get("kind", "unknown")))
        if int(ds.attrs.get("steady", 1)) == 0 and not keep_unsteady(kind):
            warnings.warn(f"run {rid} never passed the stationarity test (attrs['steady'] = 0): left out "
                          f"of the table (include_unsteady=True keeps it)", RuntimeWarning, stacklevel=2)
            continue
        row, f, p = _row(ds, rid, component, blocks)
        if coherence:
            row["_coherence"] = _row_coherence(ds, rid, component, coherence_segment)
        ds.close()  # a store's runs are opened lazily
        rows.append((rid, row))
        spectra_.append((f, p, row["mean_force"]))
    if not rows:
        raise ValueError("runs: no steady run to tabulate")
    order = np.argsort([row["inertial_number"] for _, row in rows], kind="stable")
    rows = [rows[i] for i in order]
    spectra_ = [spectra_[i] for i in order]
    k0 = min(int(_bin_index(np.array([f[1]]), bins_per_decade)[0]) for f, _, _ in spectra_)
    k1 = max(int(_bin_index(np.array([f[-1]]), bins_per_decade)[0]) for f, _, _ in spectra_) + 1
    edges = _edges(k0, k1, bins_per_decade)
    n_bins = edges.size - 1
    binned = [_bin_psd(f, p / mean**2, k0, n_bins, bins_per_decade) for f, p, mean in spectra_]
    data = {}
    for name, (dims, units, long_name) in VARIABLES.items():
        if name == "psd":
            values = np.array([b[0] for b in binned])
        elif name == "psd_bandwidth":
            values = np.array([b[1] for b in binned])
        elif name == "psd_frequency":
            values = np.array([b[2] for b in binned])
        elif name == "amplitude":
            values = np.array([b[3] for b in binned])
        else:
            values = np.array([row[name] for _, row in rows], dtype=str if name in _STRINGS else None)
        attrs = {"long_name": long_name} if units is None else {"units": units, "long_name": long_name}
        data[name] = (dims, values, attrs)
    coords = {
        "run": ("run", np.array([rid for rid, _ in rows], dtype=str), {"long_name": "run id"}),
        "frequency": ("frequency", np.sqrt(edges[:-1] * edges[1:]),
                      {"units": "Hz", "long_name": "frequency (geometric centre of the log bin)"}),
        "frequency_lower": ("frequency", edges[:-1], {"units": "Hz", "long_name": "lower edge of the log bin"}),
        "frequency_upper": ("frequency", edges[1:], {"units": "Hz", "long_name": "upper edge of the log bin"}),
    }
    if coherence:
        _add_coherence(data, coords, [row.pop("_coherence") for _, row in rows])
    table = xr.Dataset(data, coords=coords, attrs={
        "title": "basalseis regime table: rheology and basal-force metrics of steady runs",
        "Conventions": "CF-1.8",
        "history": f"basalseis {__version__} regime_table.build_table",
        "source": str(source),
        "component": component,
        "bins_per_decade": int(bins_per_decade),
        "plate_area": float(np.median(data["plate_area"][1])),
        "plate_grains": float(np.median(data["plate_area"][1] / data["diameter"][1] ** 2)),
        "psd_method": "one periodogram of the whole record (boxcar, mean removed), averaged in log bins",
        "reference_diameter": spectra.REFERENCE_DIAMETER,
        "reference_fmin": spectra.REFERENCE_FMIN,
        "regime_boundaries": np.array(REGIME_BOUNDARIES),
        "regimes": ", ".join(REGIMES),
    })
    return validate_table(table)


def _row_coherence(ds, rid, component, segment):
    """The coherence model of one run (a fit_coherence Dataset, tiles' mean force in attrs), or None."""
    from ..analysis import upscale

    if "force_tiles" not in ds or ds.sizes.get("tile_x", 1) * ds.sizes.get("tile_z", 1) < 2:
        return None
    coh = upscale.tile_coherence(ds, component, segment_duration=segment)
    model = upscale.fit_coherence(coh, bins_per_decade=COHERENCE_BANDS_PER_DECADE)
    tiles = ds["force_tiles"].sel(component=records.component_letter(component))
    mean = float(tiles.mean())
    if not mean > 0:
        raise ValueError(f"run {rid}: the mean tile force of {component} is {mean:g} N; it must be > 0")
    model.attrs["mean_tile_force"] = mean
    return model


def _coherence_band_key(low):
    """Index of a half-decade band from its lower edge (Hz): round(2 log10 f)."""
    return int(round(COHERENCE_BANDS_PER_DECADE * math.log10(low)))


def _add_coherence(data, coords, models):
    """The :data:`COHERENCE_VARIABLES` of the rows (``models``: fit_coherence Datasets or None)."""
    keys = sorted({_coherence_band_key(lo) for m in models if m is not None for lo in m["band_low"].values})
    nrow, nband = len(models), len(keys)
    where = {k: b for b, k in enumerate(keys)}
    fields = {name: np.full((nrow, nband), np.nan) for name, (dims, _, _) in COHERENCE_VARIABLES.items()
              if dims == ("run", "coherence_band")}
    scalars = {name: np.full(nrow, np.nan) for name, (dims, _, _) in COHERENCE_VARIABLES.items() if dims == _R}
    source = {"coherence_plate": "plate_coherence", "coherence_bed": "bed_coherence",
              "correlation_length_x": "correlation_length_x", "correlation_length_z": "correlation_length_z",
              "coherence_fit_residual": "fit_residual"}
    for i, m in enumerate(models):
        if m is None:
            continue
        cols = [where[_coherence_band_key(lo)] for lo in m["band_low"].values]
        for name, var in source.items():
            fields[name][i, cols] = m[var].values
        fields["coherence_tile_psd"][i, cols] = m["tile_psd"].values / m.attrs["mean_tile_force"] ** 2
        scalars["tiles_x"][i], scalars["tiles_z"][i] = m.attrs["tiles_x"], m.attrs["tiles_z"]
        scalars["tile_length_x"][i] = m.attrs["tile_length_x"]
        scalars["tile_length_z"][i] = m.attrs["tile_length_z"]
        scalars["mean_tile_force"][i] = m.attrs["mean_tile_force"]
        scalars["coherence_periodic"][i] = float(bool(m.attrs["periodic"]))
    for name, (dims, units, long_name) in COHERENCE_VARIABLES.items():
        values = fields[name] if name in fields else scalars[name]
        data[name] = (dims, values, {"units": units, "long_name": long_name})
    edges = np.array([[10.0 ** (k / COHERENCE_BANDS_PER_DECADE), 10.0 ** ((k + 1) / COHERENCE_BANDS_PER_DECADE)]
                      for k in keys]).reshape(-1, 2)
    coords["coherence_band"] = ("coherence_band", np.sqrt(edges[:, 0] * edges[:, 1]),
                                {"units": "Hz", "long_name": "centre of the coherence model's half-decade band"})
    coords["coherence_band_low"] = ("coherence_band", edges[:, 0], {"units": "Hz", "long_name": "lower band edge"})
    coords["coherence_band_high"] = ("coherence_band", edges[:, 1], {"units": "Hz", "long_name": "upper band edge"})


def coherence_model(table, run):
    """A row's stored coherence model as :func:`basalseis.analysis.upscale.fit_coherence` returns it.

    What :func:`~basalseis.analysis.upscale.footprint_psd` and
    ``scale_psd(method="coherence", model=...)`` take (issue #24): per
    half-decade band the plate-wide coherence c, the bed's amplitude a and
    lengths l_x, l_z, and the tile PSD (the stored one over the squared mean
    tile force, times the row's ``mean_tile_force`` squared); attrs the tile counts and pitches of the plate it was measured
    on (the extrapolation's reference), ``diameter`` and ``inertial_number``.

    Parameters
    ----------
    table : xarray.Dataset
        A table built with ``build_table(..., coherence=True)``.
    run : str or int
        The row: its run id, or its index.

    Raises
    ------
    ValueError
        A table without coherence variables, an unknown run, or a row
        without a model (its run had no tiles).
    """
    if "coherence_plate" not in table:
        raise ValueError("table: no coherence model per row; build it with build_table(..., coherence=True)")
    ids = [str(r) for r in table["run"].values]
    if isinstance(run, (int, np.integer)) and not isinstance(run, (bool, np.bool_)):
        if not -len(ids) <= run < len(ids):
            raise ValueError(f"run: index {run} outside the table's {len(ids)} rows")
        i = int(run) % len(ids)
    elif str(run) in ids:
        i = ids.index(str(run))
    else:
        raise ValueError(f"run: {run!r} is not a row of the table (its runs: {', '.join(ids[:5])}"
                         f"{', ...' if len(ids) > 5 else ''})")
    row = table.isel(run=i)
    keep = np.isfinite(row["coherence_plate"].values)
    if not keep.any():
        raise ValueError(f"run {ids[i]!r}: no coherence model (its run had no force tiles)")
    row = row.isel(coherence_band=np.flatnonzero(keep))
    nx, nz = int(row["tiles_x"]), int(row["tiles_z"])
    mean_tile = float(row["mean_tile_force"])

    def var(values, units, long_name):
        return "frequency", np.asarray(values, dtype=float), {"units": units, "long_name": long_name}

    px, pz = float(row["tile_length_x"]), float(row["tile_length_z"])
    out = xr.Dataset(
        {
            "plate_coherence": var(row["coherence_plate"], "1", "plate-wide coherence c (uniform in separation)"),
            "bed_coherence": var(row["coherence_bed"], "1", "amplitude a of the decaying coherence"),
            "correlation_length_x": var(row["correlation_length_x"], "m", "streamwise correlation length l_x"),
            "correlation_length_z": var(row["correlation_length_z"], "m", "spanwise correlation length l_z"),
            "fit_residual": var(row["coherence_fit_residual"], "1",
                                "rms of measured minus fitted coherence over separations"),
            "band_low": var(row["coherence_band_low"], "Hz", "lower band edge"),
            "band_high": var(row["coherence_band_high"], "Hz", "upper band edge"),
            "tile_psd": var(row["coherence_tile_psd"].values * mean_tile ** 2, spectra.PSD_UNITS,
                            "power spectral density of one tile, band mean"),
        },
        coords={"frequency": ("frequency", row["coherence_band"].values,
                              {"units": "Hz", "long_name": "band centre frequency"})},
        attrs={"component": table.attrs.get("component", "force_y"), "tiles_x": nx, "tiles_z": nz,
               "tile_length_x": px, "tile_length_z": pz, "tile_area": px * pz,
               "periodic": int(row["coherence_periodic"]),
               "diameter": float(row["diameter"]), "inertial_number": float(row["inertial_number"]),
               "mean_tile_force": mean_tile, "run": ids[i],
               "history": f"basalseis.regimes.table.coherence_model: row {ids[i]} of the regime table"},
    )
    return out


# --------------------------------------------------------------------------
# Loading and checking
# --------------------------------------------------------------------------
def validate_table(table):
    """Check a table against ``data_schemas/regime_table.schema.json``; return it.

    Raises
    ------
    ValueError
        Naming the first problem, e.g. ``data_vars: missing key 'psd'``.
    """
    if not isinstance(table, xr.Dataset):
        raise TypeError(f"table must be an xarray.Dataset (see basalseis.regimes.table); got "
                        f"{type(table).__name__}")
    schemas.check(schemas.jsonable(table.to_dict(data=False)), "regime_table", source="regime table")
    return table


#: Flow configurations of the rows, and the names accepted for them.
SCENES = ("shear_cell", "inclined_chute")
_SCENE_ALIASES = {"shear_cell": "shear_cell", "shear cell": "shear_cell", "inclined_chute": "inclined_chute",
                  "chute": "inclined_chute"}


#: Relative tolerance within which a row's fluid matches the one asked for (viscosity and density).
FLUID_TOLERANCE = 0.05


def _fluid_of(fluid):
    """``(viscosity [Pa s], density [kg m-3])`` of a fluid argument; ``(0, 0)`` for None (dry)."""
    if fluid is None:
        return 0.0, 0.0
    if isinstance(fluid, Mapping):
        try:
            pair = (fluid["viscosity"], fluid["density"])
        except KeyError:
            raise TypeError(f"fluid as a mapping needs 'viscosity' (Pa s) and 'density' (kg m-3); got "
                            f"{sorted(fluid)}") from None
    elif hasattr(fluid, "viscosity") and hasattr(fluid, "density"):
        pair = (fluid.viscosity, fluid.density)
    elif isinstance(fluid, (tuple, list)) and len(fluid) == 2:
        pair = tuple(fluid)
    else:
        raise TypeError(f"fluid must be None (dry), a basalseis.Fluid, a mapping with 'viscosity' and 'density', "
                        f"or a (viscosity Pa s, density kg m-3) pair; got {fluid!r}")
    viscosity, density = (float(v) for v in pair)
    if not (math.isfinite(viscosity) and viscosity > 0 and math.isfinite(density) and density > 0):
        raise ValueError(f"fluid: viscosity and density must be finite and > 0 (Pa s, kg m-3); got "
                         f"viscosity={viscosity!r}, density={density!r}")
    return viscosity, density


def _fluids_held(table):
    """Text listing the fluids of a table's rows, e.g. ``dry (24 rows), 0.00089 Pa s / 1000 kg m-3 (6 rows)``."""
    if "fluid_viscosity" not in table:
        return f"dry ({table.sizes['run']} rows)"
    pairs = list(zip(np.round(table["fluid_viscosity"].values, 12), np.round(table["fluid_density"].values, 6)))
    out = []
    for pair in sorted(set(pairs)):
        n = pairs.count(pair)
        out.append(f"dry ({n} rows)" if pair[0] == 0 else f"{pair[0]:.3g} Pa s / {pair[1]:.4g} kg m-3 ({n} rows)")
    return ", ".join(out)


def scene_rows(table, scene, fluid=None):
    """The rows of one flow configuration and one interstitial fluid.

    Shear cells (a confined bed under a top plate at constant pressure) and
    inclined chutes (a free surface, gravity-driven) do not collapse onto one
    trend at equal I (docs/validation/regime_table.md, "Chute rows"), so the
    inverse compares an observation with the rows of the configuration it
    names.

    Parameters
    ----------
    table : xarray.Dataset
        A regime table.
    scene : str
        ``"shear_cell"`` or ``"inclined_chute"`` (also ``"chute"``).
    fluid : basalseis.Fluid, mapping or (float, float), optional
        The interstitial fluid: its ``viscosity`` [Pa s] and ``density``
        [kg m-3].  Rows match when both agree within ``FLUID_TOLERANCE``
        (5 %).  Default None: the dry rows (a table without fluid columns is
        all dry).  Submerged and dry beds do not share one trend (the seed's
        Figs. Lambda_I and PHSSPC: viscous damping lowers Lambda at equal I).

    Returns
    -------
    xarray.Dataset
        The table's rows of that configuration and fluid, ``attrs["scene"]``
        and ``attrs["fluid"]`` set.

    Raises
    ------
    ValueError
        An unknown configuration, or fewer than two rows of it with that fluid
        in the table (the message lists the fluids it holds).
    """
    kind = _SCENE_ALIASES.get(str(scene).strip().lower()) if isinstance(scene, str) else None
    if kind is None:
        raise ValueError(f"scene must be one of {', '.join(SCENES)} (or 'chute'); got {scene!r}")
    values = table["scene"].values.astype(str)
    held = {k: int((values == k).sum()) for k in np.unique(values)}
    if held.get(kind, 0) < 2:
        have = ", ".join(f"{k} ({n} rows)" for k, n in held.items()) or "no rows"
        raise ValueError(f"scene={kind!r}: the regime table holds fewer than two rows of it; it holds {have}")
    viscosity, density = _fluid_of(fluid)
    keep = values == kind
    if "fluid_viscosity" in table:
        eta, rho = table["fluid_viscosity"].values, table["fluid_density"].values
        if viscosity == 0:
            keep &= eta == 0
        else:
            keep &= (np.abs(eta - viscosity) <= FLUID_TOLERANCE * viscosity) \
                & (np.abs(rho - density) <= FLUID_TOLERANCE * density)
    elif viscosity != 0:
        keep &= False
    if keep.sum() < 2:
        what = "dry" if viscosity == 0 else f"in a fluid of {viscosity:.3g} Pa s and {density:.4g} kg m-3"
        of_kind = table.isel(run=np.flatnonzero(values == kind))
        raise ValueError(f"scene={kind!r}, {what}: the regime table holds fewer than two such rows; its "
                         f"{kind} rows are {_fluids_held(of_kind)}")
    rows = table.isel(run=np.flatnonzero(keep))
    rows.attrs["scene"] = kind
    rows.attrs["fluid"] = "dry" if viscosity == 0 else f"{viscosity:.6g} Pa s, {density:.6g} kg m-3"
    return rows


#: Variables of tables made by earlier releases, by their names today (:func:`current_names`).
_OLD_NAMES = {"sample_rate": "sampling_rate"}


def current_names(table):
    """``table`` with the variables of earlier releases under their names today.

    Tables and rows files written before the rename hold ``sample_rate``;
    it becomes ``sampling_rate`` (no warning: the file is not the reader's to
    change).  A table already in today's names is returned as it is.

    Parameters
    ----------
    table : xarray.Dataset
        A regime table or a rows file of one (``docs/validation/data/*.nc``).

    Returns
    -------
    xarray.Dataset
    """
    old = {name: new for name, new in _OLD_NAMES.items() if name in table.variables and new not in table.variables}
    return table.rename(old) if old else table


def load_table(table=None):
    """The regime table: the shipped one, a file, or a Dataset (validated).

    Variables of tables from earlier releases are renamed first
    (:func:`current_names`: ``sample_rate`` -> ``sampling_rate``).

    Parameters
    ----------
    table : xarray.Dataset, str or path, optional
        Default: the table shipped in the package (``basalseis/data/regime_table.nc``).

    Returns
    -------
    xarray.Dataset

    Raises
    ------
    FileNotFoundError
        No table ships with this installation and none was given.
    """
    if isinstance(table, xr.Dataset):
        return validate_table(current_names(table))
    if table is None:
        shipped = resources.files("basalseis").joinpath(SHIPPED)
        if not shipped.is_file():
            raise FileNotFoundError(
                "no regime table ships with this installation (basalseis/data/regime_table.nc): build it "
                "with `python benchmarks/build_regime_table.py` (docs/validation/regime_table.md) or pass table=")
        with resources.as_file(shipped) as path:
            return validate_table(current_names(xr.load_dataset(path)))
    return validate_table(current_names(xr.load_dataset(os.fspath(table))))


# --------------------------------------------------------------------------
# Metrics over a band, and trends in I
# --------------------------------------------------------------------------
def band_metrics(table, band, *, timescale=None, min_coverage=0.8):
    r"""Lambda and f_mean of every row over a frequency band, from the tabulated spectra.

    With :math:`P_b` the binned PSD over <F>^2, :math:`w_b` the bandwidth of
    bin b that lies in the band (``psd_bandwidth`` times the fraction of the
    bin inside it; in the end bins of a row's spectrum, the fraction of the
    covered part next to the inner edge) and :math:`f_b` the mean frequency
    of the periodogram bins it holds (``psd_frequency``), :math:`A_b` the
    mean of their square roots (``amplitude``),

    .. math:: \Lambda = \sum_b P_b w_b, \qquad
       \bar f = \frac{\sum_b A_b f_b w_b}{\sum_b A_b w_b},

    the seed's Eqs. (Lambda) and (FMEAN) on the log grid. Over the whole
    record they agree with the row's ``fluctuation`` exactly (band edges on
    bin edges) and with ``mean_frequency`` to well under 1 % (the bins'
    mean frequencies stand for their members').

    Parameters
    ----------
    table : xarray.Dataset
        A regime table.
    band : (float, float)
        ``(fmin, fmax)`` (Hz), 0 <= fmin < fmax.
    timescale : float, optional
        tau_p (s) of the observation the band belongs to. Each row is then
        integrated over ``band * timescale / tau_p,row``, the same band in
        f tau_p (spectra at equal I shift as 1/tau_p, seed Fig. F_TIME e).
        Default: the band in Hz for every row.
    min_coverage : float
        Fraction of the band a row's spectrum must cover, in (0, 1]; rows
        covering less get NaN.

    Sampling errors (decades of log10, first order): a row's record of
    length T (``record_duration``) puts n_b = w_b T periodogram bins in a
    log bin, each scattering as chi-square with 2 degrees of freedom about
    its expectation S_b ([3]_, ch. 6), so

    .. math:: \mathrm{Var}\,\Lambda = c_w \sum_b w_b S_b^2 / T, \qquad
       \mathrm{Var}\,\bar f = c_w v_A \frac{\sum_b w_b (f_b - \bar f)^2 P_b / T}
       {(\sum_b A_b w_b)^2},

    with v_A = 1 - pi/4 (:data:`AMPLITUDE_VARIANCE`, Var(sqrt(P)) / S), S_b^2
    estimated as P_b^2 / (1 + 1/n_b), and c_w the data window's bin
    correlation (``window_variance``, default 1: the table's boxcar
    periodograms; :func:`window_variance`). They are divided by ln 10 x
    the metric. Rows without ``record_duration`` get NaN.

    Returns
    -------
    xarray.Dataset, dim run
        ``fluctuation`` [1], ``mean_frequency`` [Hz, the row's frame],
        ``scaled_mean_frequency`` [1], ``coverage`` [1], and the sampling
        errors ``fluctuation_error`` and ``mean_frequency_error`` [decades].
    """
    lo, hi = float(band[0]), float(band[1])
    if not (np.isfinite(lo) and np.isfinite(hi) and 0 <= lo < hi):
        raise ValueError(f"band must be (fmin, fmax) with 0 <= fmin < fmax (Hz); got {band!r}")
    tau = table["particle_timescale"].values
    ratio = np.ones_like(tau) if timescale is None else float(timescale) / tau
    lo_r, hi_r = lo * ratio, hi * ratio
    low, up = table["frequency_lower"].values, table["frequency_upper"].values
    p, width = table["psd"].values, table["psd_bandwidth"].values
    # the part of each bin a row covers: whole bins, except at the ends of its spectrum, where
    # the periodogram's frequencies fill only ``width`` next to the inner edge
    filled = width > 0
    index = np.arange(low.size)
    first = np.where(filled.any(axis=1), filled.argmax(axis=1), -1)[:, None]
    last = np.where(filled.any(axis=1), low.size - 1 - filled[:, ::-1].argmax(axis=1), -1)[:, None]
    c_lo = np.where(index == first, np.maximum(up - width, 0.0), low)
    c_hi = np.where(index == last, low + width, up)
    span = np.maximum(c_hi - c_lo, 1e-300)
    inside = np.clip(np.minimum(hi_r[:, None], c_hi) - np.maximum(lo_r[:, None], c_lo), 0.0, None) / span
    weight = np.where(filled & np.isfinite(p), width * np.minimum(inside, 1.0), 0.0)
    p = np.nan_to_num(p)
    coverage = weight.sum(axis=1) / (hi_r - lo_r)
    amplitude = np.nan_to_num(table["amplitude"].values) * weight
    with np.errstate(invalid="ignore", divide="ignore"):
        lam = np.sum(p * weight, axis=1)
        centre = np.where(np.isfinite(table["psd_frequency"].values), table["psd_frequency"].values,
                          table["frequency"].values)
        fmean = np.sum(amplitude * centre, axis=1) / amplitude.sum(axis=1)
    # sampling errors: each of the row's n_b = width T periodogram bins in a log bin scatters as
    # chi-square with 2 degrees of freedom about S_b; P_b (their mean) estimates S_b^2 as
    # P_b^2 / (1 + 1/n_b)
    n = lam.size
    duration = table["record_duration"].values if "record_duration" in table else np.full(n, np.nan)
    cw = table["window_variance"].values if "window_variance" in table else np.ones(n)
    df = 1.0 / duration
    s2 = p**2 / (1.0 + 1.0 / np.maximum(width * duration[:, None], 1.0))
    with np.errstate(invalid="ignore", divide="ignore"):
        lam_error = np.sqrt(cw * df * np.sum(weight * s2, axis=1)) / lam / math.log(10.0)
        spread = np.sum(weight * (centre - fmean[:, None]) ** 2 * p, axis=1)
        f_error = (np.sqrt(cw * AMPLITUDE_VARIANCE * df * spread) / amplitude.sum(axis=1) / fmean
                   / math.log(10.0))
    bad = coverage < min_coverage
    for values in (lam, fmean, lam_error, f_error):
        values[bad] = np.nan
    return xr.Dataset({
        "fluctuation": ("run", lam, {"units": "1", "long_name": "force fluctuation Lambda over the band"}),
        "fluctuation_error": ("run", lam_error, {"units": "1", "long_name": (
            "sampling error of log10 Lambda over the band (decades), from the record's length")}),
        "mean_frequency": ("run", fmean, {"units": "Hz", "long_name": "mean frequency over the band"}),
        "mean_frequency_error": ("run", f_error, {"units": "1", "long_name": (
            "sampling error of log10 f_mean over the band (decades), from the record's length")}),
        "scaled_mean_frequency": ("run", fmean * tau, {"units": "1", "long_name": "f_mean tau_p over the band"}),
        "coverage": ("run", coverage, {"units": "1", "long_name": "fraction of the band the spectrum covers"}),
    }, coords={"run": table["run"]}, attrs={"band": np.array([lo, hi]),
                                           "timescale": math.nan if timescale is None else float(timescale)})


def trend(log_inertial, values, grid, *, bandwidth=None, min_scatter=0.02):
    """A metric's smooth trend in log I and its scatter, by local linear regression.

    At each grid point a straight line is fitted to the rows by weighted least
    squares, with Gaussian weights ``exp(-(x - x_row)^2 / (2 h^2))`` [2]_. The
    scatter is the weighted rms of the rows' leave-one-out residuals (each row
    against the trend fitted without it), with width 2 h, floored at
    ``min_scatter``.

    Parameters
    ----------
    log_inertial : array_like, shape (n,)
        log10 I of the rows.
    values : array_like, shape (n,)
        The metric of each row, in log10 (NaN rows are ignored).
    grid : array_like, shape (g,)
        log10 I where the trend is wanted.
    bandwidth : float, optional
        h in decades of I; default :func:`trend_bandwidth` (0.6 times the rows'
        spacing, or their clusters' spacing, and at least 0.1).
    min_scatter : float
        Smallest scatter (decades of the metric); default 0.02 (5 %).

    Returns
    -------
    mean, scatter : numpy.ndarray, shape (g,)
        The trend and its scatter (log10 of the metric); NaN without rows.
    """
    x = np.asarray(log_inertial, dtype=np.float64)
    y = np.asarray(values, dtype=np.float64)
    keep = np.isfinite(x) & np.isfinite(y)
    x, y = x[keep], y[keep]
    g = np.asarray(grid, dtype=np.float64)
    if x.size < 2:
        return np.full(g.shape, np.nan), np.full(g.shape, np.nan)
    if bandwidth is None:
        bandwidth = trend_bandwidth(x)
    mean = _local_linear(x, y, g, bandwidth)
    w = np.exp(-0.5 * ((x[:, None] - x[None, :]) / bandwidth) ** 2)
    np.fill_diagonal(w, 0.0)
    loo = _local_linear(x, y, x, bandwidth, weights=w)
    residual2 = np.where(np.isfinite(loo), (y - loo) ** 2, np.nan)
    ok = np.isfinite(residual2)
    ws = np.exp(-0.5 * ((g[:, None] - x[None, ok]) / (2.0 * bandwidth)) ** 2)
    with np.errstate(invalid="ignore", divide="ignore"):
        scatter = np.sqrt(ws @ residual2[ok] / ws.sum(axis=1))
    return mean, np.maximum(np.nan_to_num(scatter, nan=min_scatter), min_scatter)


def trend_bandwidth(log_inertial):
    """:func:`trend`'s default kernel width h (decades): the larger of 0.1 and 0.6 times the
    median, over the rows, of the larger of a row's gaps to its two neighbours in log10 I.

    Rows closer than 0.05 decade to the previous one (in sorted order) count as one, and
    NaNs are ignored. On evenly spaced rows h is 0.6 times their spacing. On rows that come
    in clusters (the grain sizes or seeds of a sweep at nearly the same I) it is about 0.6
    times the spacing of the clusters, so that each local fit spans more than one cluster:
    a width set by the spacing within a cluster fits a line through one cluster alone and
    extrapolates its slope into the gap beside it, which puts spurious peaks in the trend
    between clusters."""
    x = np.sort(np.asarray(log_inertial, dtype=np.float64).ravel())
    x = x[np.isfinite(x)]
    if x.size < 2:
        return 0.1
    distinct = x[np.concatenate([[True], np.diff(x) >= 0.05])]
    if distinct.size < 2:
        return 0.1
    gaps = np.diff(distinct)
    widest = np.maximum(np.concatenate([gaps[:1], gaps]), np.concatenate([gaps, gaps[-1:]]))
    return max(0.1, 0.6 * float(np.median(widest)))


def window_variance(window):
    """Variance of a band sum of periodogram bins over that of as many independent bins.

    ``1 + 2 sum_k |r_k|^2`` with r_k the correlation of the windowed
    spectrum's bins k apart, ``r = FFT(w^2) / sum(w^2)`` ([3]_, ch. 6): 1
    for a boxcar, 1 + 2 (4/9 + 1/36) = 1.94 for a Hann window (r_1 = -2/3,
    r_2 = 1/6).

    Parameters
    ----------
    window : array_like
        The data window, one value per sample.

    Returns
    -------
    float
    """
    w = np.asarray(window, dtype=np.float64)
    r = np.fft.fft(w**2) / np.sum(w**2)
    return float(1.0 + 2.0 * np.sum(np.abs(r[1:max(w.size // 2, 1)]) ** 2))


def _local_linear(x, y, at, h, weights=None):
    """Local linear fit of y(x) evaluated at ``at`` (Gaussian kernel of width h)."""
    dx = x[None, :] - at[:, None]
    w = np.exp(-0.5 * (dx / h) ** 2) if weights is None else weights
    s0, s1, s2 = w.sum(axis=1), (w * dx).sum(axis=1), (w * dx**2).sum(axis=1)
    t0, t1 = w @ y, (w * dx) @ y
    det = s0 * s2 - s1**2
    with np.errstate(invalid="ignore", divide="ignore"):
        linear = (s2 * t0 - s1 * t1) / det
        constant = t0 / s0
    return np.where(det > 1e-12 * np.maximum(s0 * s2, 1e-300), linear, constant)
