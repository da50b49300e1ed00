"""Figures of basal-force spectra and of the Lambda(I) phase space.

Matplotlib is imported inside each function, so ``import basalseis.plot``
costs nothing until a figure is drawn. Figures are created with
:class:`matplotlib.figure.Figure` (no pyplot state); each function returns
the Figure, and draws into ``ax`` instead when one is given. Axes are
labelled ``long name [units]``.

``runs`` is a list of run Datasets (see :mod:`basalseis.analysis.spectra`) or of
dicts with the same content: a force array under ``"force_y"`` (or the
requested component, or ``"force"``), and scalars ``"sampling_rate"`` (Hz;
``"sample_rate"``, the old name, is still read),
optionally ``"inertial_number"``, ``"diameter"`` (m) and ``"label"``.

References
----------
.. [1] Zrelak, P., Breard, E. C. P., & Dufek, J. Basal force fluctuations and
   granular rheology. *JGR: Earth Surface*, Figs. F_TIME, Lambda_I, PHSSPC, SPGRM.
"""
from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import xarray as xr

from .analysis import records, spectra
from .regimes.table import REGIME_BOUNDARIES

__all__ = ["REGIME_BOUNDARIES", "psd", "phase_space", "spectrogram"]


def _as_run(run, component):
    """A run Dataset from a Dataset or a dict (see the module docstring)."""
    if isinstance(run, xr.Dataset):
        return run
    if not isinstance(run, Mapping):
        raise TypeError(f"runs must hold xarray Datasets or dicts; got {type(run).__name__}")
    name = records.component_name(component)
    attrs = dict(run.get("attrs", {}))
    data = {}
    for key, value in run.items():
        if key == "attrs":
            continue
        if isinstance(value, (xr.DataArray, np.ndarray, list, tuple)) and np.ndim(value) == 1:
            data[name if key == "force" else key] = ("time", np.asarray(value))
        else:
            attrs[key] = value
    if name not in data:
        raise ValueError(f"runs: a run dict has no {name!r} (or 'force') array")
    return xr.Dataset(data, attrs=attrs)


def _label(ds, index):
    label = ds.attrs.get("label", f"run {index}")
    if "inertial_number" in ds.attrs:
        label = f"{label} (I = {float(ds.attrs['inertial_number']):.2g})"
    return label


def _axis_label(da, name, units):
    """``"Long name [units]"`` from a DataArray's attributes, with defaults."""
    long_name = str(da.attrs.get("long_name", name))
    return f"{long_name[:1].upper()}{long_name[1:]} [{da.attrs.get('units', units)}]"


def _axes(ax, figsize):
    if ax is not None:
        return ax.figure, ax
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, layout="constrained")
    return fig, fig.subplots()


def psd(runs, *, component="force_y", method="welch", ax=None, figsize=(6.0, 4.5), **psd_options):
    """Log-log PSDs of several runs, one colour per run.

    Parameters
    ----------
    runs : sequence of xarray.Dataset or dict
        Run records; see the module docstring.
    component : str
        Force variable; default ``"force_y"``.
    method : {"welch", "rms", "periodogram"}
        PSD estimator (:func:`basalseis.analysis.spectra.psd`); ``"rms"`` draws the
        seed's "RMS PSDs" (about sqrt(2) above Welch for Gaussian noise).
    ax : matplotlib.axes.Axes, optional
        Axes to draw into; default a new Figure.
    figsize : tuple of float
        Size of a new Figure (inch).
    **psd_options
        ``window``, ``segment_duration`` (s), ``overlap``, ``detrend``.

    Returns
    -------
    matplotlib.figure.Figure
        Frequency [Hz] against power spectral density [N^2/Hz], 0 Hz omitted.

    References
    ----------
    .. [1] Zrelak, Breard & Dufek, *JGR: Earth Surface*, Fig. F_TIME(a-c).
    """
    import matplotlib as mpl

    fig, ax = _axes(ax, figsize)
    colours = mpl.colormaps["viridis"](np.linspace(0.0, 0.9, max(len(runs), 1)))
    for i, run in enumerate(runs):
        ds = _as_run(run, component)
        f, p = spectra.psd(ds, method=method, component=component, **psd_options)
        ax.loglog(f[1:], p[1:], color=colours[i], lw=1.0, label=_label(ds, i))
    ax.set_xlabel("Frequency [Hz]")
    ax.set_ylabel(f"Power spectral density of {records.component_name(component)} [{spectra.PSD_UNITS}]")
    if runs:
        ax.legend(fontsize="small")
    return fig


def phase_space(runs, *, inertial_number=None, fmin=None, fmax=None, component="force_y",
                regime_boundaries=REGIME_BOUNDARIES, ax=None, figsize=(6.0, 4.5), **psd_options):
    """Lambda against inertial number, one colour per run, regimes dashed.

    Parameters
    ----------
    runs : sequence of xarray.Dataset or dict
        Run records; see the module docstring.
    inertial_number : array_like, optional
        Inertial number of each run (dimensionless), one per run. When given
        it is used for every run (overriding attrs); otherwise each run's
        ``attrs["inertial_number"]`` is required.
    fmin : float or array_like, optional
        Lower bound of the Lambda integral (Hz), one value or one per run;
        default the seed's size-dependent bound
        :func:`basalseis.analysis.spectra.fmin_for_diameter` of ``attrs["diameter"]``,
        or 1 Hz where the diameter is unknown.
    fmax : float, optional
        Upper bound (Hz); default each run's Nyquist frequency.
    component : str
        Force variable; default ``"force_y"``.
    regime_boundaries : sequence of float
        Inertial numbers drawn as dashed vertical lines; default 1e-3, 1e-2, 1e-1.
    ax : matplotlib.axes.Axes, optional
        Axes to draw into; default a new Figure.
    figsize : tuple of float
        Size of a new Figure (inch).
    **psd_options
        ``method``, ``window``, ``segment_duration`` (s), ``overlap``,
        ``detrend`` for :func:`basalseis.analysis.spectra.fluctuation`.

    Returns
    -------
    matplotlib.figure.Figure
        Inertial number [1] against force fluctuation Lambda [1], log-log.

    References
    ----------
    .. [1] Zrelak, Breard & Dufek, *JGR: Earth Surface*, Figs. Lambda_I(c) and PHSSPC.
    """
    import matplotlib as mpl

    datasets = [_as_run(run, component) for run in runs]
    n = len(datasets)
    if inertial_number is not None:
        inertia = np.asarray(inertial_number, dtype=np.float64).reshape(-1)
        if inertia.size != n:
            raise ValueError(f"inertial_number must have one value per run ({n}); got {inertia.size}")
    else:
        missing = [i for i, ds in enumerate(datasets) if "inertial_number" not in ds.attrs]
        if missing:
            raise ValueError(f"inertial_number: runs {missing} lack attrs['inertial_number']; pass inertial_number=")
        inertia = np.array([float(ds.attrs["inertial_number"]) for ds in datasets])
    if not np.all(np.isfinite(inertia)) or np.any(inertia <= 0):
        raise ValueError("inertial_number must be finite and > 0 for every run")
    if fmin is None:
        bounds = [spectra.fmin_for_diameter(ds.attrs["diameter"]) if "diameter" in ds.attrs
                  else spectra.REFERENCE_FMIN for ds in datasets]
    else:
        bounds = np.broadcast_to(np.asarray(fmin, dtype=np.float64), (n,)).tolist()
    lam = np.array([spectra.fluctuation(ds, fmin=lo, fmax=fmax, component=component, **psd_options)
                    for ds, lo in zip(datasets, bounds)])
    fig, ax = _axes(ax, figsize)
    colours = mpl.colormaps["tab10"](np.arange(n) % 10)
    for i, ds in enumerate(datasets):
        ax.scatter(inertia[i], lam[i], color=colours[i], label=ds.attrs.get("label", f"run {i}"), zorder=3)
    for boundary in regime_boundaries:
        ax.axvline(boundary, color="0.5", ls="--", lw=1.0, zorder=1)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("Inertial number I [1]")
    ax.set_ylabel("Force fluctuation \u039b [1]")
    if n:
        ax.legend(fontsize="small")
    return fig


def spectrogram(record, *, ax=None, figsize=(7.0, 4.0), **spectrogram_options):
    """Spectrogram image, log colour scale, log frequency axis.

    Parameters
    ----------
    record : xarray.DataArray, xarray.Dataset, dict or array_like
        A result of :func:`basalseis.analysis.spectra.spectrogram` (dims "frequency",
        "time"), or a force record that is passed to it first.
    ax : matplotlib.axes.Axes, optional
        Axes to draw into; default a new Figure.
    figsize : tuple of float
        Size of a new Figure (inch).
    **spectrogram_options
        ``sampling_rate`` (Hz), ``segment_duration`` (s), ``overlap``,
        ``window``, ``component`` for :func:`basalseis.analysis.spectra.spectrogram`.

    Returns
    -------
    matplotlib.figure.Figure
        Time [s] against frequency [Hz], coloured by PSD [N^2/Hz].

    References
    ----------
    .. [1] Zrelak, Breard & Dufek, *JGR: Earth Surface*, Fig. SPGRM(c).
    """
    from matplotlib.colors import LogNorm

    if isinstance(record, xr.DataArray) and set(record.dims) == {"frequency", "time"}:
        spec = record
    else:
        if isinstance(record, Mapping):
            record = _as_run(record, spectrogram_options.get("component", "force_y"))
        spec = spectra.spectrogram(record, **spectrogram_options)
    spec = spec.isel(frequency=slice(1, None)).transpose("frequency", "time")
    fig, ax = _axes(ax, figsize)
    values = np.asarray(spec.values)
    positive = values[values > 0]
    norm = LogNorm(vmin=positive.min(), vmax=positive.max()) if positive.size else None
    mesh = ax.pcolormesh(spec["time"].values, spec["frequency"].values, values, norm=norm, shading="auto")
    ax.set_yscale("log")
    ax.set_xlabel(_axis_label(spec["time"], "time", "s"))
    ax.set_ylabel(_axis_label(spec["frequency"], "frequency", "Hz"))
    fig.colorbar(mesh, ax=ax, label=_axis_label(spec, "power spectral density", spectra.PSD_UNITS))
    return fig


# --------------------------------------------------------------------------
# Seismic figures (basalseis.seismic)
# --------------------------------------------------------------------------
__all__ += ["trace_spectrogram", "evolving_spectrogram", "detectability"]


def _trace_psd_units(trace):
    """UDUNITS string of a synthetic trace's PSD, from ``stats.basalseis``."""
    info = trace.stats.get("basalseis", {})
    output = info.get("output")
    if output == "COUNTS":
        unit = {"COUNTS": "count", "V": "V"}.get(str(info.get("units", "COUNTS")).upper(), str(info.get("units")))
        return f"{unit}2 Hz-1"
    return {"DISP": "m2 Hz-1", "VEL": "m2 s-2 Hz-1", "ACC": "m2 s-4 Hz-1"}.get(output, "(trace unit)2 Hz-1")


def trace_spectrogram(trace, *, segment_duration=None, overlap=0.5, ax=None, figsize=(7.0, 4.0)):
    """Spectrogram of a (synthetic) seismogram, log colour scale, log frequency axis.

    Parameters
    ----------
    trace : obspy.Trace or obspy.Stream
        The record; of a Stream, the first trace whose channel ends in ``Z``
        (else the first trace). Units come from ``stats.basalseis`` set by
        :func:`basalseis.seismic.synthesize`: m/s, m, m/s^2 or counts.
    segment_duration : float, optional
        Segment length (s); default 1/32 of the record but at least 64
        samples (or the whole record).
    overlap : float
        Fraction of a segment shared with the next, in [0, 1).
    ax : matplotlib.axes.Axes, optional
        Axes to draw into; default a new Figure.
    figsize : tuple of float
        Size of a new Figure (inch).

    Returns
    -------
    matplotlib.figure.Figure
        Time after the first sample [s] against frequency [Hz] up to the
        anti-alias pass band (0.8 Nyquist), coloured by the one-sided PSD of
        the trace (e.g. [m2 s-2 Hz-1] for velocity), normalised as
        :func:`basalseis.analysis.spectra.psd`; the trace id as title.

    References
    ----------
    .. [1] Zrelak, Breard & Dufek, *JGR: Earth Surface*, Fig. SPGRM(c).
    """
    if hasattr(trace, "traces"):
        if len(trace) == 0:
            raise ValueError("trace: the Stream is empty")
        trace = next((t for t in trace if t.stats.channel.endswith("Z")), trace[0])
    data = np.asarray(trace.data, dtype=np.float64)
    fs = float(trace.stats.sampling_rate)
    if segment_duration is None:
        segment_duration = min(data.size, max(64, data.size // 32)) / fs
    spec = spectra.spectrogram(data, fs, segment_duration=segment_duration, overlap=overlap)
    spec = spec.sel(frequency=slice(None, 0.8 * 0.5 * fs))  # the anti-alias taper's band says nothing
    spec.attrs.update(units=_trace_psd_units(trace), long_name="power spectral density")
    spec["time"].attrs.update(long_name="time after the first sample", units="s")
    fig = spectrogram(spec, ax=ax, figsize=figsize)
    (fig.axes[0] if ax is None else ax).set_title(trace.id, fontsize="medium")
    return fig


def evolving_spectrogram(record, footprint_area=4.0, *, regime_boundaries=REGIME_BOUNDARIES, ax=None,
                         figsize=(8.0, 4.5), **options):
    """The seed's idealised evolving-flow spectrogram (Fig. SPGRM c).

    Parameters
    ----------
    record : xarray.DataArray or sequence of xarray.Dataset
        A result of :func:`basalseis.seismic.evolving_spectrogram`, or the
        steady runs (attrs ``sampling_rate``, ``plate_area``,
        ``inertial_number``) passed to it with ``footprint_area`` and
        ``options``.
    footprint_area : float
        Footprint (m^2); default 4 m^2, the seed's.
    regime_boundaries : sequence of float
        Inertial numbers drawn as dashed lines where the stacked runs cross
        them; default 1e-3, 1e-2, 1e-1.
    ax : matplotlib.axes.Axes, optional
        Axes to draw into; default a new Figure.
    figsize : tuple of float
        Size of a new Figure (inch).
    **options
        ``green``, ``response``, ``output``, ``motion``,
        ``segment_duration`` (s), ``component`` for
        :func:`basalseis.seismic.evolving_spectrogram`.

    Returns
    -------
    matplotlib.figure.Figure
        Idealised flow time [s] against frequency [Hz], coloured by the
        footprint's force PSD [N^2/Hz] (or the station PSD); the top axis
        gives each run's inertial number [1].

    References
    ----------
    .. [1] Zrelak, Breard & Dufek, *JGR: Earth Surface*, Fig. SPGRM(c).
    """
    if isinstance(record, xr.DataArray):
        spec = record
    else:
        from .seismic import synthesis

        spec = synthesis.evolving_spectrogram(record, footprint_area, **options)
    if "inertial_number" not in spec.coords:
        raise ValueError("record: the DataArray lacks an 'inertial_number' coordinate along time")
    fig = spectrogram(spec, ax=ax, figsize=figsize)
    ax = fig.axes[0] if ax is None else ax
    time = np.asarray(spec["time"].values)
    inertia = np.asarray(spec["inertial_number"].values)
    for boundary in regime_boundaries:
        above = np.flatnonzero(inertia >= boundary)
        if above.size and 0 < above[0]:
            i = int(above[0])
            ax.axvline(0.5 * (time[i - 1] + time[i]), color="w", ls="--", lw=1.2)
    runs = np.asarray(spec["run"].values) if "run" in spec.coords else inertia
    starts = np.flatnonzero(np.r_[True, runs[1:] != runs[:-1]])
    stops = np.r_[starts[1:], runs.size]
    centres = [0.5 * (time[a] + time[b - 1]) for a, b in zip(starts, stops)]
    labels = [f"{inertia[a]:.1g}" for a in starts]
    step = max(1, len(centres) // 8)
    top = ax.twiny()
    top.set_xlim(ax.get_xlim())
    top.set_xticks(centres[::step])
    top.set_xticklabels(labels[::step])
    top.set_xlabel("Inertial number I [1]")
    return fig


def detectability(results, *, ax=None, figsize=(7.0, 4.5)):
    """Station PSDs against Peterson's noise models, with the sensor's band shaded.

    Parameters
    ----------
    results : xarray.Dataset or sequence of xarray.Dataset
        Results of :func:`basalseis.seismic.detectability` (e.g. one per run,
        distance or sensor); their ``attrs["label"]`` (if any) names the curves.
    ax : matplotlib.axes.Axes, optional
        Axes to draw into; default a new Figure.
    figsize : tuple of float
        Size of a new Figure (inch).

    Returns
    -------
    matplotlib.figure.Figure
        Frequency [Hz] against ground-acceleration PSD [dB re 1 (m/s^2)^2/Hz]:
        the signals, the NLNM and NHNM (grey) and the band of the first
        result's sensor (shaded). A curve's label says whether it rises above
        the NHNM in band.

    References
    ----------
    .. [1] Peterson (1993), USGS Open-File Report 93-322.
    .. [2] Zrelak, Breard & Dufek, *JGR: Earth Surface*, section "Towards real-scaled geophysical flows".
    """
    import matplotlib as mpl

    from .seismic import synthesis

    results = [results] if isinstance(results, xr.Dataset) else list(results)
    if not results or not all(isinstance(r, xr.Dataset) and "signal_db" in r for r in results):
        raise TypeError("results must be a Dataset from basalseis.seismic.detectability, or a sequence of them")
    fig, ax = _axes(ax, figsize)
    freq = np.concatenate([np.asarray(r["frequency"].values) for r in results])
    grid = np.logspace(np.log10(freq.min()), np.log10(freq.max()), 400)
    nlnm, nhnm = synthesis.noise_models(grid)
    ax.semilogx(grid, nhnm, color="0.45", lw=1.5, label="NHNM (Peterson 1993)")
    ax.semilogx(grid, nlnm, color="0.45", lw=1.5, ls="--", label="NLNM (Peterson 1993)")
    first = results[0].attrs
    ax.axvspan(first["band_low"], first["band_high"], color="tab:green", alpha=0.12,
               label=f"band of {first.get('sensor', 'sensor')}")
    colours = mpl.colormaps["viridis"](np.linspace(0.0, 0.9, len(results)))
    for i, r in enumerate(results):
        seen = "above NHNM" if r.attrs.get("detectable_nhnm") else (
            "above NLNM only" if r.attrs.get("detectable_nlnm") else "below noise")
        label = f"{r.attrs.get('label', f'signal {i}')}: {seen}"
        ax.semilogx(r["frequency"].values, r["signal_db"].values, color=colours[i], lw=1.2, label=label)
    top = max(float(np.nanmax(nhnm)), *(float(np.nanmax(r["signal_db"].values)) for r in results))
    ax.set_ylim(float(np.nanmin(nlnm)) - 40.0, top + 10.0)  # signals far below the NLNM are clipped
    ax.set_xlabel("Frequency [Hz]")
    ax.set_ylabel("Ground acceleration PSD [dB re 1 (m/s^2)^2/Hz]")
    ax.legend(fontsize="small")
    return fig


# --------------------------------------------------------------------------
# Coarse-grained rheology (seed Figs. RHEO, THETA, WALL_mu b)
# --------------------------------------------------------------------------
__all__ += ["rheology"]

#: Panels of :func:`rheology`: (variable, axis label, log y axis, seed figure).
RHEOLOGY_PANELS = (
    ("effective_friction", "Effective friction \u03bc [1]", False, "RHEO a"),
    ("bed_solid_fraction", "Solid fraction \u03a6 [1]", False, "RHEO b"),
    ("wall_friction_over_temperature", "\u03bc_w / \u0398_w [1]", True, "WALL_mu b"),
    ("dimensionless_temperature", "Dimensionless temperature \u0398 [1]", True, "THETA a"),
    ("wall_dimensionless_temperature", "Wall temperature \u0398_w [1]", True, "THETA b"),
    ("temperature_anisotropy", "Anisotropy T_x / T_y [1]", False, "THETA c"),
)


def _rheology_summary(run):
    """Scalars of one run for :func:`rheology`: a rheology Dataset, a run or a dict."""
    if isinstance(run, xr.Dataset):
        if "effective_friction" not in run and "friction" in run:  # a result saved by an older release
            run = run.rename({"friction": "effective_friction"})
        if "effective_friction" not in run:
            from .analysis.rheology import rheology as coarse_grain

            run = coarse_grain(run)
        return {k: float(run[k]) for k in run.data_vars if run[k].ndim == 0} | \
            {"label": run.attrs.get("label")}
    if isinstance(run, Mapping):
        names = {"friction": "effective_friction"} if "effective_friction" not in run else {}
        return {names.get(k, k): (v if k == "label" else float(v)) for k, v in run.items()}
    raise TypeError(f"runs must hold xarray Datasets or dicts; got {type(run).__name__}")


def rheology(runs, *, labels=None, regime_boundaries=REGIME_BOUNDARIES, figsize=(11.0, 6.5)):
    """Bed-averaged rheology against inertial number: the seed's Figs. RHEO and THETA.

    Six panels, one marker per run, with block-averaged standard errors as
    error bars: (a) mu(I), (b) Phi(I) (Fig. RHEO), (c) mu_w / Theta_w (Fig.
    WALL_mu b, the Kim & Kamrin 2020 scaling), (d) Theta(I), (e) Theta_w(I),
    (f) T_x / T_y (Fig. THETA a-c); the regime boundaries are dashed.

    Parameters
    ----------
    runs : sequence of xarray.Dataset or dict
        Results of :func:`basalseis.analysis.rheology`, run records made with
        ``simulate(..., rheology=True)`` (coarse-grained here), or dicts of
        the same scalars (``inertial_number``, ``friction``, ... and
        optionally ``*_stderr`` and ``label``).
    labels : sequence of str, optional
        Legend entries, one per run; default each run's ``label`` attribute.
    regime_boundaries : sequence of float
        Inertial numbers drawn as dashed vertical lines.
    figsize : tuple of float
        Figure size (inch).

    Returns
    -------
    matplotlib.figure.Figure

    References
    ----------
    .. [1] Zrelak, Breard & Dufek, *JGR: Earth Surface*, Figs. RHEO, THETA, WALL_mu.
    .. [2] Kim, S., & Kamrin, K. (2020). *Phys. Rev. Lett.* 125, 088002.
    """
    import matplotlib as mpl
    from matplotlib.figure import Figure

    summaries = [_rheology_summary(run) for run in runs]
    if labels is not None:
        if len(labels) != len(summaries):
            raise ValueError(f"labels must have one entry per run ({len(summaries)}); "
                             f"got {len(labels)}")
        for summary, label in zip(summaries, labels):
            summary["label"] = label
    fig = Figure(figsize=figsize, layout="constrained")
    axes = fig.subplots(2, 3, sharex=True)
    colours = mpl.colormaps["viridis"](np.linspace(0.0, 0.9, max(len(summaries), 1)))
    for ax, (name, ylabel, logy, figure) in zip(axes.flat, RHEOLOGY_PANELS):
        for i, s in enumerate(summaries):
            x, y = s.get("inertial_number", np.nan), s.get(name, np.nan)
            if not (np.isfinite(x) and np.isfinite(y)):
                continue
            ax.errorbar(x, y, xerr=s.get("inertial_number_stderr", np.nan),
                        yerr=s.get(f"{name}_stderr", np.nan), fmt="o", color=colours[i],
                        label=s.get("label") or f"run {i}", zorder=3)
        for boundary in regime_boundaries:
            ax.axvline(boundary, color="0.5", ls="--", lw=1.0, zorder=1)
        ax.set_xscale("log")
        if logy:
            ax.set_yscale("log")
        ax.set_ylabel(ylabel)
        ax.set_title(f"seed Fig. {figure}", fontsize="small")
    for ax in axes[1]:
        ax.set_xlabel("Inertial number I [1]")
    if summaries:
        axes.flat[0].legend(fontsize="small")
    return fig


# --------------------------------------------------------------------------
# The regime table's phase space, with an inferred observation
# --------------------------------------------------------------------------
__all__ += ["phase_space_table"]

_SCENE_MARKERS = {"shear_cell": "o", "inclined_chute": "^"}


def phase_space_table(table=None, estimate=None, *, band=None, timescale=None,
                      regime_boundaries=REGIME_BOUNDARIES, figsize=(10.0, 4.2)):
    """The regime table's phase space: (a) Lambda(I) and (b) f_mean tau_p(I), with an estimate.

    Each row of the table is a point (colour: grain diameter; marker: scene),
    the lines and bands are the trends and scatters :func:`basalseis.regimes.inverse.infer_regime`
    inverts (:func:`basalseis.regimes.table.trend`), one per flow configuration
    (shear cells and chutes do not share one trend), the dashed lines the
    regime boundaries with the regimes named above. An estimate is drawn as
    a star at its best I and the observed metric, with its interval as a
    horizontal error bar. Lambda is drawn on the table's reference plate
    (``attrs["plate_grains"]`` grain areas).

    Parameters
    ----------
    table : xarray.Dataset, str or path, optional
        The regime table; default the shipped one.
    estimate : basalseis.regimes.inverse.RegimeEstimate, optional
        An estimate to draw; its band and tau_p choose the table's metrics.
    band : (float, float), optional
        Band (Hz) of the metrics when no estimate is given; default the
        seed's definitions.
    timescale : float, optional
        tau_p (s) the band refers to (see
        :func:`basalseis.regimes.table.band_metrics`); default the band in Hz.
    regime_boundaries : sequence of float
        Inertial numbers drawn as dashed vertical lines.
    figsize : tuple of float
        Figure size (inch).

    Returns
    -------
    matplotlib.figure.Figure

    References
    ----------
    .. [1] Zrelak, Breard & Dufek, *JGR: Earth Surface*, Figs. Lambda_I(c), F_TIME(e), PHSSPC.
    """
    import matplotlib as mpl
    from matplotlib.figure import Figure
    from matplotlib.transforms import blended_transform_factory

    from .regimes import table as regime_table

    tab = regime_table.load_table(table)
    if estimate is not None:
        band = estimate.band
        taus = np.unique(np.asarray(estimate.particle_timescale, dtype=float).ravel())
        timescale = float(taus[0]) if band is not None else None
    inertial = tab["inertial_number"].values
    grains = tab["plate_area"].values / tab["diameter"].values ** 2 / float(tab.attrs["plate_grains"])
    if band is None:
        lam, scaled = tab["fluctuation"].values, tab["scaled_mean_frequency"].values
        where = "seed definitions"
    else:
        metrics = regime_table.band_metrics(tab, band, timescale=timescale)
        lam, scaled = metrics["fluctuation"].values, metrics["scaled_mean_frequency"].values
        where = f"{band[0]:g}-{band[1]:g} Hz"
    panels = ((lam * grains, "Force fluctuation \u039b [1]", "fluctuation"),
              (scaled, "Scaled mean frequency f_mean \u03c4_p [1]", "scaled_mean_frequency"))
    fig = Figure(figsize=figsize, layout="constrained")
    axes = fig.subplots(1, 2, sharex=True)
    diameters = np.unique(tab["diameter"].values)
    colours = {d: mpl.colormaps["tab10"](i % 10) for i, d in enumerate(diameters)}
    x = np.log10(inertial)
    scenes = [k for k in regime_table.SCENES if k in tab["scene"].values] + sorted(
        set(tab["scene"].values.astype(str)) - set(regime_table.SCENES))
    for ax, (values, ylabel, name), letter in zip(axes, panels, "ab"):
        for d in diameters:
            for scene in scenes:
                sel = (tab["diameter"].values == d) & (tab["scene"].values == scene)
                if sel.any():
                    ax.scatter(inertial[sel], values[sel], color=colours[d], marker=_SCENE_MARKERS.get(scene, "s"),
                               label=f"{scene.replace('_', ' ')}, d = {d * 1e3:g} mm", zorder=3)
        for scene, shade in zip(scenes, ("0.2", "C5", "C6")):
            sel = tab["scene"].values == scene
            if sel.sum() < 2:
                continue
            span = np.linspace(np.nanmin(x[sel]), np.nanmax(x[sel]), 200)
            with np.errstate(invalid="ignore", divide="ignore"):
                mean, scatter = regime_table.trend(x[sel], np.log10(values[sel]), span)
            ax.plot(10**span, 10**mean, color=shade, lw=1.2, label=f"trend, {scene.replace('_', ' ')}", zorder=2)
            ax.fill_between(10**span, 10 ** (mean - scatter), 10 ** (mean + scatter), color=shade, alpha=0.15,
                            lw=0, zorder=1)
        if estimate is not None:
            best = np.atleast_1d(np.asarray(estimate.inertial_number, dtype=float)).ravel()
            ends = np.asarray(estimate.interval, dtype=float).reshape(-1, 2)
            observed = np.atleast_1d(np.asarray(getattr(estimate, name), dtype=float)).ravel()
            observed = np.broadcast_to(observed, best.shape)
            ok = np.isfinite(best) & np.isfinite(observed)
            if ok.any():
                ax.errorbar(best[ok], observed[ok], xerr=[best[ok] - ends[ok, 0], ends[ok, 1] - best[ok]],
                            fmt="*", ms=13, color="C3", mec="k", capsize=4, label="observation (68 %)", zorder=4)
        for boundary in regime_boundaries:
            ax.axvline(boundary, color="0.5", ls="--", lw=1.0, zorder=0)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("Inertial number I [1]")
        ax.set_ylabel(ylabel)
        ax.set_title(f"({letter}) {where}", fontsize="small", loc="left")
        lo, hi = ax.get_xlim()
        cuts = [lo, *[b for b in regime_boundaries if lo < b < hi], hi]
        names = regime_table.REGIMES if len(cuts) == len(regime_table.REGIMES) + 1 else [""] * (len(cuts) - 1)
        text = blended_transform_factory(ax.transData, ax.transAxes)
        for a, b, label in zip(cuts[:-1], cuts[1:], names):
            ax.text(np.sqrt(a * b), 0.98, label, transform=text, ha="center", va="top", fontsize="x-small",
                    color="0.35")
    axes[0].legend(fontsize="x-small", loc="lower right")
    return fig
