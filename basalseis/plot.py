"""Figures of basal-force spectra and of the Lambda(I) phase space.

Matplotlib is imported inside each function, so ``import basalseis.plot``
costs nothing until a figure is drawn. Figures are created with
:class:`matplotlib.figure.Figure` (no pyplot state); each function returns
the Figure, and draws into ``ax`` instead when one is given. Axes are
labelled ``long name [units]``.

``runs`` is a list of run Datasets (see :mod:`basalseis.spectra`) or of
dicts with the same content: a force array under ``"force_y"`` (or the
requested component, or ``"force"``), and scalars ``"sample_rate"`` (Hz),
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

from . import spectra

__all__ = ["REGIME_BOUNDARIES", "psd", "phase_space", "spectrogram"]

#: Inertial numbers separating the seed's four regimes: quasi-static,
#: intermediate, transitional and collisional.
REGIME_BOUNDARIES = (1e-3, 1e-2, 1e-1)


def _as_run(run, component):
    """A run Dataset from a Dataset or a dict (see the module docstring)."""
    if isinstance(run, xr.Dataset):
        return run
    if not isinstance(run, Mapping):
        raise TypeError(f"runs must hold xarray Datasets or dicts; got {type(run).__name__}")
    name = spectra._component_name(component)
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
        PSD estimator (:func:`basalseis.spectra.psd`); ``"rms"`` draws the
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
    ax.set_ylabel(f"Power spectral density of {spectra._component_name(component)} [{spectra.PSD_UNITS}]")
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
        :func:`basalseis.spectra.fmin_for_diameter` of ``attrs["diameter"]``,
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
        ``detrend`` for :func:`basalseis.spectra.fluctuation`.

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
        A result of :func:`basalseis.spectra.spectrogram` (dims "frequency",
        "time"), or a force record that is passed to it first.
    ax : matplotlib.axes.Axes, optional
        Axes to draw into; default a new Figure.
    figsize : tuple of float
        Size of a new Figure (inch).
    **spectrogram_options
        ``sample_rate`` (Hz), ``segment_duration`` (s), ``overlap``,
        ``window``, ``component`` for :func:`basalseis.spectra.spectrogram`.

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
