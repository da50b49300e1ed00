"""From a numerical force plate to a field-scale footprint.

The seed scales PSDs measured on a small numerical plate of area A_0 to a
hypothetical footprint A_p by assuming that basal forces are random and
uncorrelated in space: the footprint is then a sum of A_p / A_0 independent
plates, so fluctuation power adds, P_sc(f) = (A_p / A_0) P(f) (Eq. P_sc),
fluctuation amplitudes grow with sqrt(A_p / A_0) and the mean force with
A_p / A_0 [1]_ [2]_. The seed itself notes that the assumption fails where
forces are correlated in space, for inertial numbers below about 0.1; the
plates of docs/validation/upscaling.md measure it failing at every I they
reach, up to 0.26. The functions here then warn with
:class:`UncorrelatedForcingWarning`, naming the measured error, and say so in
the result's attributes.

The measured alternative: :func:`tile_coherence` estimates the cross-spectra
of the plate's tiles against their streamwise and spanwise separation,
:func:`fit_coherence` fits a plate-wide part (the rigid lid's) and a
decaying part (the bed's) to them, and :func:`footprint_psd` sums the
cross-spectra over a footprint's tile pairs, measured inside the plate and
modelled beyond it; ``scale_psd(method="coherence")`` scales a PSD by that
sum. What the plates measured so far support is in
``docs/validation/upscaling.md``; P_sc remains the default.

References
----------
.. [1] Zrelak, P., Breard, E. C. P., & Dufek, J. Basal force fluctuations and
   granular rheology. *JGR: Earth Surface*, section "Towards real-scaled
   geophysical flows", Eq. (P_sc) and Fig. SPGRM.
.. [2] Tsai, V. C., Minchew, B., Lamb, M. P., & Ampuero, J.-P. (2012). A
   physical model for seismic noise generation from sediment transport in
   rivers. *Geophysical Research Letters*, 39, L02404.
"""
from __future__ import annotations

import math
import numbers
import warnings
from collections.abc import Sequence

import numpy as np
import scipy.fft
import scipy.signal
import xarray as xr

from .. import checks
from .._deprecation import sampling_rate_of
from . import records, spectra

__all__ = [
    "SEED_CORRELATED_BELOW_INERTIAL_NUMBER",
    "CORRELATED_UP_TO_INERTIAL_NUMBER",
    "UncorrelatedForcingWarning",
    "CoherenceExtrapolationWarning",
    "forcing_assumption",
    "assumption_status",
    "MEASURED_UNDERESTIMATE",
    "scale_psd",
    "field_force",
    "plate_size_effect",
    "tile_coherence",
    "fit_coherence",
    "footprint_psd",
]

#: Inertial number below which the seed observes spatially correlated basal
#: forces ("the assumption of uncorrelated forcing breaks down in inertial
#: states where I < 10^-1").
SEED_CORRELATED_BELOW_INERTIAL_NUMBER = 0.1

#: Highest inertial number at which basalseis has measured the coherence of the
#: basal force (the 8 d and 16 d plates of the cell-size campaign at
#: coarse-grained I = 0.26; docs/validation/upscaling.md). On every plate
#: measured, I = 0.006-0.26, Lambda A grows with the sub-plate's area where
#: Eq. P_sc holds it constant, so the assumption fails up to here, above the
#: seed's 0.1. Above it nothing is measured: the seed says P_sc holds.
CORRELATED_UP_TO_INERTIAL_NUMBER = 0.26

#: What the measured coherence says P_sc misses on a field footprint (a free
#: surface: the lid's plate-wide part removed), from the 40 d x 40 d plates of
#: docs/validation/upscaling.md; quoted by the warning.
MEASURED_UNDERESTIMATE = (
    "on the 40 d x 40 d plates (two seeds each) a field footprint's PSD is A_c / A_tile = 4-16x P_sc's at "
    "100 Hz-3.16 kHz at I ~ 0.21, 7.5-46x at 316 Hz-3.16 kHz at I ~ 0.08 and 18-63x there at I ~ 0.02 "
    "(lower limits: the correlation lengths grew with the plate), 1.0-1.7x outside those bands")


class UncorrelatedForcingWarning(UserWarning):
    """Area scaling assumed uncorrelated forces, but the flow correlates them.

    Raised (as a warning) when a run's inertial number is at or below
    :data:`CORRELATED_UP_TO_INERTIAL_NUMBER`: there the measured coherence
    of the basal force (every plate of docs/validation/upscaling.md; the
    seed: below :data:`SEED_CORRELATED_BELOW_INERTIAL_NUMBER`, force chains
    spanning the domain) makes a footprint more than a sum of independent
    plates, and P_sc = (A_p / A_0) P underestimates its PSD.
    """


class CoherenceExtrapolationWarning(UserWarning):
    """A footprint PSD summed over the measured coherence extends beyond the plate that measured it.

    Issued by ``scale_psd(method="coherence")`` when the footprint is larger
    than the plate of the coherence: the message gives the factor, the bands
    where a fitted correlation length sits at its bound (half the plate,
    where the result is a lower limit), and that the lid's plate-wide part
    was removed.
    """


def forcing_assumption(inertial_number, *, area_ratio=None, stacklevel=3):
    """Check the uncorrelated-forcing assumption (seed Eq. P_sc) and warn where it fails.

    Parameters
    ----------
    inertial_number : float or None
        Inertial number I of the run (dimensionless), or None when unknown.
    area_ratio : float, optional
        Footprint area over the plate's (dimensionless): how far the scaling
        extrapolates; named in the warning.
    stacklevel : int
        Passed to :func:`warnings.warn`.

    Returns
    -------
    str
        Used as the ``uncorrelated_forcing_assumption`` attribute of results:

        * ``"violated"``: I <= :data:`CORRELATED_UP_TO_INERTIAL_NUMBER`
          (0.26), where the plates measure correlated forcing; an
          :class:`UncorrelatedForcingWarning` is issued with the measured
          size of the error;
        * ``"unmeasured"``: I above that, where no plate has measured the
          coherence (the seed takes P_sc to hold above I = 0.1); no warning;
        * ``"unchecked"``: I unknown.

    References
    ----------
    .. [1] Zrelak, Breard & Dufek, *JGR: Earth Surface*, Eq. (P_sc): "the
       assumption of uncorrelated forcing breaks down in inertial states
       where I < 10^-1".
    .. [2] docs/validation/upscaling.md: the coherence measured on the
       cell-size campaign's plates (issue #24).
    """
    status = assumption_status(inertial_number)
    if status == "violated":
        value = float(inertial_number)
        below = ("below the seed's 0.1" if value < SEED_CORRELATED_BELOW_INERTIAL_NUMBER
                 else "above the seed's 0.1, where the seed takes P_sc to hold")
        extent = "" if area_ratio is None else f" The footprint is {float(area_ratio):.3g}x the plate."
        warnings.warn(
            UncorrelatedForcingWarning(
                f"inertial_number {value:.3g} <= {CORRELATED_UP_TO_INERTIAL_NUMBER} ({below}): basal forces are "
                f"correlated in space on every plate measured (I = 0.006-{CORRELATED_UP_TO_INERTIAL_NUMBER}), so "
                f"scaling fluctuation power with area (Eq. P_sc) underestimates the footprint's PSD: "
                f"{MEASURED_UNDERESTIMATE} (docs/validation/upscaling.md).{extent}"
            ),
            stacklevel=stacklevel,
        )
    return status


def assumption_status(inertial_number):
    """What :func:`forcing_assumption` returns for an inertial number (dimensionless or None), without warning."""
    if inertial_number is None:
        return "unchecked"
    if isinstance(inertial_number, (bool, np.bool_)) or not isinstance(inertial_number, numbers.Real):
        raise TypeError(f"inertial_number must be a real number; got {inertial_number!r}")
    value = float(inertial_number)
    if not np.isfinite(value) or value <= 0:
        raise ValueError(f"inertial_number must be finite and > 0; got {inertial_number!r}")
    return "violated" if value <= CORRELATED_UP_TO_INERTIAL_NUMBER else "unmeasured"


def _area(value, name):
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be a real number in m^2; got {value!r}")
    value = float(value)
    if not np.isfinite(value) or value <= 0:
        raise ValueError(f"{name} must be a finite area > 0 m^2; got {value!r}")
    return value


def _warn_smaller_than_plate(footprint, plate, stacklevel=3):
    """A footprint below the plate's area scales the PSD down: P_sc is not measured there."""
    if footprint < plate:
        warnings.warn(f"footprint_area ({footprint:.3g} m^2) is smaller than the plate ({plate:.3g} m^2): Eq. "
                      f"P_sc then scales the force down by {plate / footprint:.3g}, an extrapolation below the "
                      f"plate that no run measures (sub-plates: upscale.plate_size_effect)", UserWarning,
                      stacklevel=stacklevel + 1)


def scale_psd(power, plate_area, footprint_area, *, inertial_number=None, method="uncorrelated", coherence=None,
              model=None):
    r"""Scale a plate's PSD to a footprint: P_sc = P * footprint_area / plate_area, or by the measured coherence.

    Parameters
    ----------
    power : array_like or xarray.DataArray
        PSD measured on the plate (N^2/Hz), any shape.
    plate_area : float
        Area of the numerical force plate A_0 (m^2), > 0.
    footprint_area : float
        Area of the footprint A_p (m^2), > 0.
    inertial_number : float, optional
        Inertial number of the run (dimensionless); at or below
        :data:`CORRELATED_UP_TO_INERTIAL_NUMBER` (0.26) the ``"uncorrelated"``
        method issues an :class:`UncorrelatedForcingWarning`
        (:func:`forcing_assumption`). For a DataArray its
        ``attrs["inertial_number"]`` is used when this is None.
    method : {"uncorrelated", "coherence"}
        ``"uncorrelated"`` (default for now): the seed's Eq. P_sc.
        ``"coherence"``: P times S_A / S_plate, the footprint's PSD for a
        free surface (:func:`footprint_psd`, ``lid=False``) over the
        plate's under its lid (``lid=True``, whole periodic plate when the
        coherence is), both from the run's measured coherence; ``power``
        must then be a DataArray with a ``frequency`` coordinate (Hz), and
        the gain is interpolated onto it (constant beyond the coherence's
        frequencies).
    coherence : xarray.Dataset, optional
        :func:`tile_coherence` of the run the PSD is from (``"coherence"`` only).
    model : xarray.Dataset, optional
        :func:`fit_coherence` of it; default fitted here. Given without
        ``coherence``, the model alone sets the gain, one per band (each
        frequency takes its band's; no measured residuals), as a regime-table
        row that stores the model would.

    Returns
    -------
    numpy.ndarray or xarray.DataArray
        Scaled PSD (N^2/Hz). A DataArray keeps its attributes and gains
        ``plate_area``, ``footprint_area`` and ``uncorrelated_forcing_assumption``
        (and, for ``"coherence"``, ``upscaling`` and ``extrapolation``, the
        footprint over the plate that measured the coherence).

    References
    ----------
    .. [1] Zrelak, Breard & Dufek, *JGR: Earth Surface*, Eq. (P_sc).
    .. [2] Tsai et al. (2012), *GRL* 39, L02404.
    """
    a0 = _area(plate_area, "plate_area")
    ap = _area(footprint_area, "footprint_area")
    if method not in ("uncorrelated", "coherence"):
        raise ValueError(f"method must be 'uncorrelated' or 'coherence'; got {method!r}")
    _warn_smaller_than_plate(ap, a0)
    if method == "coherence":
        return _scale_psd_coherence(power, a0, ap, inertial_number, coherence, model)
    if isinstance(power, xr.DataArray):
        if inertial_number is None:
            inertial_number = power.attrs.get("inertial_number")
        status = forcing_assumption(inertial_number, area_ratio=ap / a0)
        out = power * (ap / a0)
        out.attrs = {**power.attrs, "plate_area": a0, "footprint_area": ap,
                     "uncorrelated_forcing_assumption": status}
        return out
    p = np.asarray(power)
    if p.dtype.kind not in "iuf":
        raise TypeError(f"power must hold real numbers (N^2/Hz); got dtype {p.dtype}")
    forcing_assumption(inertial_number, area_ratio=ap / a0)
    return p * (ap / a0)


# --------------------------------------------------------------------------
# field_force
# --------------------------------------------------------------------------
def _runs(ds):
    """A list of run Datasets from one Dataset or a sequence of them."""
    if isinstance(ds, xr.Dataset):
        return [ds]
    if isinstance(ds, Sequence) and not isinstance(ds, str) and len(ds) > 0 and all(
        isinstance(d, xr.Dataset) for d in ds
    ):
        return list(ds)
    raise TypeError("ds must be a run xarray.Dataset or a non-empty sequence of them")


def _common_attr(runs, key, unit):
    values = []
    for d in runs:
        value = sampling_rate_of(d.attrs) if key == "sampling_rate" else d.attrs.get(key)
        if value is None:
            raise ValueError(f"{key}: the run Dataset lacks attrs[{key!r}] ({unit})")
        values.append(float(value))
    if max(values) - min(values) > 1e-9 * abs(max(values)):
        raise ValueError(f"ds: the runs disagree on attrs[{key!r}] ({unit}): {values}")
    return values[0]


def _inertial_number(runs):
    values = [float(d.attrs["inertial_number"]) for d in runs if "inertial_number" in d.attrs]
    return min(values) if values else None


def _segments(records, nperseg):
    """Non-overlapping segments of ``nperseg`` samples, rows of a 2-D array."""
    rows = [r[: (r.size // nperseg) * nperseg].reshape(-1, nperseg) for r in records if r.size >= nperseg]
    return np.concatenate(rows, axis=0) if rows else np.empty((0, nperseg))


def _random_phase(power, nperseg, fs, rng):
    """Real series whose one-sided periodogram equals ``power`` exactly.

    Parameters
    ----------
    power : numpy.ndarray, shape (nperseg // 2 + 1,)
        Target one-sided PSD (N^2/Hz) on the grid k fs / nperseg; power[0] is ignored.
    nperseg : int
        Number of samples.
    fs : float
        Sampling rate (Hz).
    rng : numpy.random.Generator
        Source of the phases.

    Returns
    -------
    numpy.ndarray, shape (nperseg,)
        Zero-mean series (N).
    """
    amplitude = np.sqrt(power * (nperseg * fs / 2.0))
    if nperseg % 2 == 0:
        amplitude[-1] = np.sqrt(power[-1] * nperseg * fs)
    phase = rng.uniform(0.0, 2.0 * np.pi, amplitude.size)
    coeff = amplitude * np.exp(1j * phase)
    coeff[0] = 0.0
    if nperseg % 2 == 0:
        coeff[-1] = amplitude[-1] * (1.0 if rng.random() < 0.5 else -1.0)
    return scipy.fft.irfft(coeff, n=nperseg)


def field_force(ds, footprint_area, seed=0, *, duration=None, method="auto", component="force_y",
                upscaling="uncorrelated", coherence=None, model=None):
    r"""Field-scale force time series for a footprint, built from plate records.

    The footprint holds M = footprint_area / plate_area plates. Its force is

    .. math:: F_{field}(t) = M \langle F \rangle + \delta F_{field}(t),

    with the mean scaled exactly by the area ratio and a fluctuation whose
    PSD is the scaled one, M P(f) (seed Eq. P_sc), built by one of two methods:

    ``"sum"``
        The plate records are cut into non-overlapping segments of
        ``duration``; each is taken as an independent plate realisation.
        n = ceil(M) of them, drawn without replacement with ``seed``, are
        de-meaned, summed and multiplied by sqrt(M / n) (1 when M is an
        integer). The PSD is M P(f) in expectation, with the sampling scatter
        of real data and the within-plate correlations the run has.
    ``"synthesis"``
        Random-phase synthesis: P(f) is estimated on the frequency grid of
        ``duration`` by averaging the periodograms of all available segments
        (Bartlett), multiplied by M, and given uniformly random phases, so
        the periodogram of the fluctuation equals the scaled estimate
        *exactly* (the "random phase" spectral representation; the series is
        Gaussian only in the central-limit sense).
    ``"auto"`` (default)
        ``"sum"`` when at least ceil(M) segments exist, else ``"synthesis"``.

    Only whole-plate records are used: tiles would add no (area x time) to
    the pool, since a plate's tiles over a time T cover exactly the plate
    over T. Downscaling (M < 1) works the same way (one segment, times sqrt(M)).

    Parameters
    ----------
    ds : xarray.Dataset or sequence of xarray.Dataset
        Run Dataset(s) with the ``component`` force (N) in time and attrs
        ``sampling_rate`` (Hz; ``sample_rate`` in records of earlier releases)
        and ``plate_area`` (m^2); several runs are
        independent realisations of the same plate and must share both.
    footprint_area : float
        Footprint area A_p (m^2), > 0.
    seed : int, numpy.random.Generator or None
        Seed of the random choice of segments or phases; same seed, same result.
    duration : float, optional
        Length of the field record (s), at most the shortest run; default
        the shortest run's duration (which forces ``"synthesis"`` when M > 1
        and there is one run).
    method : {"auto", "sum", "synthesis"}
        How the fluctuation is built; see above.
    component : str
        Force variable; default ``"force_y"`` (``"x"``/``"y"``/``"z"`` abbreviate).
    upscaling : {"uncorrelated", "coherence"}
        ``"uncorrelated"`` (default): the fluctuation's PSD is M P(f), as
        above. ``"coherence"``: it is P(f) times the gain of
        :func:`scale_psd` (``method="coherence"``), S_A / S_plate, the
        footprint with a free surface over the plate under its lid, from the
        measured coherence; only ``"synthesis"`` can give it (``"auto"``
        picks it; a sum of independent segments is P_sc by construction).
    coherence : xarray.Dataset, optional
        :func:`tile_coherence` of the run (``"coherence"`` only); default
        computed from the first run's ``force_tiles``, unless ``model`` is given.
    model : xarray.Dataset, optional
        :func:`fit_coherence` of it, or a regime-table row's
        (:func:`basalseis.regimes.table.coherence_model`) given alone.

    Returns
    -------
    xarray.DataArray, dim "time"
        Field force (N), ``time`` in s from 0. Attributes: ``units``,
        ``long_name``, ``sampling_rate`` (Hz), ``plate_area`` and
        ``footprint_area`` (m^2), ``area_ratio``, ``method``,
        ``n_realisations`` (segments summed, or averaged for the synthesis
        estimate), ``uncorrelated_forcing_assumption`` ("violated",
        "unmeasured" or "unchecked": :func:`forcing_assumption`) and ``history``.

    Warns
    -----
    UncorrelatedForcingWarning
        With ``upscaling="uncorrelated"``, when the runs' ``attrs["inertial_number"]``
        is at or below :data:`CORRELATED_UP_TO_INERTIAL_NUMBER` (0.26).
    CoherenceExtrapolationWarning
        With ``upscaling="coherence"``, when the footprint is larger than the
        plate that measured the coherence.

    Raises
    ------
    ValueError
        Non-positive ``footprint_area`` or ``duration``, ``duration`` longer
        than a run, ``method="sum"`` with fewer than ceil(M) segments, or
        runs that disagree on ``sampling_rate`` or ``plate_area``.

    References
    ----------
    .. [1] Zrelak, Breard & Dufek, *JGR: Earth Surface*, Eq. (P_sc), Fig. SPGRM(c).
    .. [2] Shinozuka, M., & Deodatis, G. (1991). Simulation of stochastic
       processes by spectral representation. *Applied Mechanics Reviews*,
       44(4), 191-204.
    .. [3] Theiler, J., Eubank, S., Longtin, A., Galdrikian, B., & Farmer,
       J. D. (1992). Testing for nonlinearity in time series: the method of
       surrogate data. *Physica D*, 58, 77-94.
    """
    runs = _runs(ds)
    fs = checks.positive(_common_attr(runs, "sampling_rate", "Hz"), "sampling_rate", "Hz")
    a0 = _area(_common_attr(runs, "plate_area", "m^2"), "plate_area")
    ap = _area(footprint_area, "footprint_area")
    _warn_smaller_than_plate(ap, a0, stacklevel=2)
    if method not in ("auto", "sum", "synthesis"):
        raise ValueError(f"method must be 'auto', 'sum' or 'synthesis'; got {method!r}")
    if upscaling not in ("uncorrelated", "coherence"):
        raise ValueError(f"upscaling must be 'uncorrelated' or 'coherence'; got {upscaling!r}")
    coherent = upscaling == "coherence"
    if coherent:
        if method == "sum":
            raise ValueError("method='sum' adds independent segments, which is P_sc by construction; use "
                             "method='synthesis' (or 'auto') with upscaling='coherence'")
        method = "synthesis"
        if coherence is None and model is None:
            if "force_tiles" not in runs[0]:
                raise ValueError("upscaling='coherence' needs the run's force_tiles, coherence= "
                                 "(upscale.tile_coherence) or model= (upscale.fit_coherence, or "
                                 "regimes.table.coherence_model of a table row)")
            coherence = tile_coherence(runs[0], component)
    plates = [records.force_series(d, fs, component, name="ds")[0] for d in runs]
    shortest = min(r.size for r in plates)
    if duration is None:
        nperseg = shortest
    else:
        dur = checks.positive(duration, "duration", "s")
        nperseg = int(round(dur * fs))
        if not 4 <= nperseg <= shortest:
            raise ValueError(
                f"duration must lie in [{4 / fs:g}, {shortest / fs:g}] s (4 samples to the shortest run); "
                f"got {dur:g} s"
            )
    ratio = ap / a0
    needed = max(1, math.ceil(ratio * (1 - 1e-12)))
    segments = _segments(plates, nperseg)
    available = segments.shape[0]
    if method == "auto":
        method = "sum" if available >= needed else "synthesis"
    if method == "sum" and available < needed:
        raise ValueError(
            f"footprint_area: method='sum' needs {needed} independent segments of {nperseg / fs:g} s but the "
            f"runs hold {available}; shorten duration, add runs or use method='synthesis'"
        )
    if coherent:  # P_sc not used: no warning, the status as scale_psd(method="coherence") records it
        status = assumption_status(_inertial_number(runs))
    else:
        status = forcing_assumption(_inertial_number(runs), area_ratio=ratio)
    rng = np.random.default_rng(seed)
    total = np.concatenate(plates)
    mean = float(np.mean(total))
    if method == "sum":
        chosen = rng.choice(available, size=needed, replace=False)
        pieces = segments[np.sort(chosen)]
        pieces = pieces - pieces.mean(axis=1, keepdims=True)
        fluct = np.sqrt(ratio / needed) * pieces.sum(axis=0)
        used = needed
    else:
        _, p = spectra.one_sided_periodogram(segments - segments.mean(axis=1, keepdims=True), fs, np.ones(nperseg))
        if coherent:
            freq = np.arange(p.shape[1]) * fs / nperseg
            plate_psd = xr.DataArray(p.mean(axis=0), dims="frequency", coords={"frequency": freq},
                                     attrs={"inertial_number": _inertial_number(runs)})
            target = scale_psd(plate_psd, a0, ap, method="coherence", coherence=coherence, model=model).values
        else:
            target = ratio * p.mean(axis=0)
        fluct = _random_phase(target, nperseg, fs, rng)
        used = available
    letter = records.component_letter(component)
    return xr.DataArray(
        ratio * mean + fluct,
        dims=("time",),
        coords={"time": ("time", np.arange(nperseg) / fs, {"units": "s", "long_name": "time"})},
        name=f"field_{records.component_name(component)}",
        attrs={
            "units": "N",
            "long_name": f"field-scale basal force, {letter} component",
            "sampling_rate": fs,
            "plate_area": a0,
            "footprint_area": ap,
            "area_ratio": ratio,
            "method": method,
            "n_realisations": int(used),
            "uncorrelated_forcing_assumption": status,
            "upscaling": upscaling,
            "history": (
                f"basalseis.analysis.upscale.field_force(method={method!r}, seed={seed!r}): mean x {ratio:g}, "
                + ("fluctuation PSD x the coherence gain S_A / S_plate (scale_psd(method='coherence'))"
                   if coherent else f"fluctuation PSD x {ratio:g} (Eq. P_sc of Zrelak, Breard & Dufek)")
            ),
        },
    )


# --------------------------------------------------------------------------
# plate_size_effect
# --------------------------------------------------------------------------
def _block_shapes(nx, nz, block_shapes):
    if block_shapes is None:
        shapes = [(k, k) for k in range(1, min(nx, nz) + 1)]
        if (nx, nz) not in shapes:
            shapes.append((nx, nz))
        return shapes
    shapes = []
    for shape in block_shapes:
        try:
            kx, kz = (int(shape[0]), int(shape[1]))
        except (TypeError, ValueError, IndexError):
            raise TypeError(f"block_shapes must hold pairs of integers; got {shape!r}") from None
        if not (1 <= kx <= nx and 1 <= kz <= nz):
            raise ValueError(f"block_shapes: {shape!r} must lie within 1..{nx} x 1..{nz} tiles")
        shapes.append((kx, kz))
    return shapes


def _tile_records(ds, component):
    """``(records, sampling_rate, letter)`` of one component of a run's ``force_tiles``.

    ``records`` is float64 of shape (time, tile_x, tile_z) in N; the checks
    name ``ds``, ``component`` or ``sampling_rate``.
    """
    if not isinstance(ds, xr.Dataset):
        raise TypeError("ds must be a run xarray.Dataset with a force_tiles variable")
    if "force_tiles" not in ds.data_vars:
        raise ValueError("ds: the run Dataset has no 'force_tiles' variable")
    tiles = ds["force_tiles"]
    expected = {"time", "component", "tile_x", "tile_z"}
    if set(tiles.dims) != expected:
        raise ValueError(f"ds: force_tiles must have dims {sorted(expected)}; got {tiles.dims}")
    letter = records.component_letter(component)
    labels = [str(c) for c in tiles["component"].values] if "component" in tiles.coords else []
    if letter not in labels:
        raise ValueError(f"component: {letter!r} is not among force_tiles components {labels}")
    rate = sampling_rate_of(ds.attrs)
    if rate is None:
        raise ValueError("sampling_rate: the run Dataset lacks attrs['sampling_rate'] (Hz)")
    fs = checks.positive(rate, "sampling_rate", "Hz")
    arr = np.asarray(tiles.sel(component=letter).transpose("time", "tile_x", "tile_z").values)
    if arr.dtype.kind not in "iuf":
        raise TypeError(f"ds: force_tiles must hold real numbers; got dtype {arr.dtype}")
    arr = arr.astype(np.float64, copy=False)
    if not np.all(np.isfinite(arr)):
        raise ValueError("ds: force_tiles contains NaN or infinite values")
    return arr, fs, letter


def plate_size_effect(ds, *, component="force_y", block_shapes=None, fmin=spectra.REFERENCE_FMIN):
    r"""Mean frequency and Lambda against plate area, from re-aggregated tiles.

    The run's ``force_tiles`` (nx x nz tiles) are summed over non-overlapping
    blocks of kx x kz tiles, each block a smaller force plate of area
    kx kz plate_area / (nx nz); blocks that do not fit are left out. For each
    block shape the mean frequency (seed Eq. FMEAN, full-record
    periodogram) and Lambda are computed for every block and averaged. This
    reproduces the seed's Fig. SPGRM(a): the smaller the plate, the higher f_mean.

    Parameters
    ----------
    ds : xarray.Dataset
        Run Dataset with ``force_tiles`` (N), dims ("time", "component",
        "tile_x", "tile_z"), and attrs ``sampling_rate`` (Hz) and
        ``plate_area`` (m^2).
    component : str
        ``"force_y"`` (default) or ``"x"``, ``"y"``, ``"z"``: which component
        of the tiles.
    block_shapes : sequence of (int, int), optional
        Block sizes (kx, kz) in tiles; default the squares 1x1 ... kxk up to
        min(nx, nz), and the whole plate.
    fmin : float
        Lower bound (Hz) of the Lambda integral; default 1 Hz.

    Returns
    -------
    xarray.Dataset, dim "plate_size"
        Coordinates ``area`` (m^2), ``tiles_x``, ``tiles_z``; variables
        ``mean_frequency`` (Hz, mean over blocks), ``mean_frequency_std``
        (Hz, spread over blocks), ``scaled_mean_frequency`` (Hz,
        f_mean x area / plate_area, the ordinate of Fig. SPGRM(a)),
        ``fluctuation`` (Lambda, 1, mean over blocks) and ``n_plates``.
        For uncorrelated forces Lambda is proportional to 1/area. Attribute
        ``uncorrelated_forcing_assumption`` records the check on the run's
        inertial number; no warning is issued, since nothing is upscaled here.

    References
    ----------
    .. [1] Zrelak, Breard & Dufek, *JGR: Earth Surface*, Fig. SPGRM(a, b).
    """
    arr, fs, letter = _tile_records(ds, component)
    if "plate_area" not in ds.attrs:
        raise ValueError("plate_area: the run Dataset lacks attrs['plate_area'] (m^2)")
    a0 = _area(ds.attrs.get("plate_area"), "plate_area")
    n, nx, nz = arr.shape
    if n < 4:
        raise ValueError(f"ds: force_tiles needs at least 4 samples; got {n}")
    spectra.check_band(fmin, None, fs / 2)
    shapes = _block_shapes(nx, nz, block_shapes)
    tile_area = a0 / (nx * nz)
    f_mean, f_std, lam, count = [], [], [], []
    for kx, kz in shapes:
        bx, bz = nx // kx, nz // kz
        blocks = arr[:, : bx * kx, : bz * kz].reshape(n, bx, kx, bz, kz).sum(axis=(2, 4)).reshape(n, bx * bz).T
        means = blocks.mean(axis=1)
        f, p = spectra.one_sided_periodogram(blocks - means[:, None], fs, np.ones(n))
        positive = f > 0
        amp = np.sqrt(p[:, positive])
        with np.errstate(invalid="ignore", divide="ignore"):
            fm = amp @ f[positive] / amp.sum(axis=1)
            band = (f >= fmin) & positive
            lam_blocks = p[:, band].sum(axis=1) * (f[1] - f[0]) / means**2
        f_mean.append(float(np.mean(fm)))
        f_std.append(float(np.std(fm)))
        lam.append(float(np.mean(lam_blocks)))
        count.append(bx * bz)
    areas = np.array([kx * kz * tile_area for kx, kz in shapes])
    f_mean = np.array(f_mean)
    status = assumption_status(ds.attrs.get("inertial_number"))
    return xr.Dataset(
        {
            "mean_frequency": ("plate_size", f_mean, {"units": "Hz", "long_name": "mean frequency"}),
            "mean_frequency_std": ("plate_size", np.array(f_std),
                                   {"units": "Hz", "long_name": "standard deviation of mean frequency over plates"}),
            "scaled_mean_frequency": ("plate_size", f_mean * areas / a0,
                                      {"units": "Hz", "long_name": "mean frequency times area / plate area"}),
            "fluctuation": ("plate_size", np.array(lam),
                            {"units": "1", "long_name": f"force fluctuation Lambda above {float(fmin):g} Hz"}),
            "n_plates": ("plate_size", np.array(count), {"units": "1", "long_name": "number of plates averaged"}),
        },
        coords={
            "area": ("plate_size", areas, {"units": "m^2", "long_name": "plate area"}),
            "tiles_x": ("plate_size", np.array([s[0] for s in shapes]), {"units": "1", "long_name": "tiles along x"}),
            "tiles_z": ("plate_size", np.array([s[1] for s in shapes]), {"units": "1", "long_name": "tiles along z"}),
        },
        attrs={
            "component": letter,
            "sampling_rate": fs,
            "plate_area": a0,
            "uncorrelated_forcing_assumption": status,
            "history": "basalseis.analysis.upscale.plate_size_effect: force_tiles summed over blocks; f_mean per Eq. FMEAN",
        },
    )


# --------------------------------------------------------------------------
# tile_coherence: the spatial coherence of the basal force
# --------------------------------------------------------------------------
#: Most record blocks used for the sampling error of :func:`tile_coherence`.
MAX_COHERENCE_BLOCKS = 8


def _attr_pair(ds, key):
    """attrs[key] as a pair of floats, or None where absent or not a pair."""
    value = ds.attrs.get(key)
    if value is None:
        return None
    value = np.atleast_1d(np.asarray(value, dtype=np.float64))
    if value.size == 1:
        return float(value[0]), float(value[0])
    return (float(value[0]), float(value[1])) if value.size == 2 else None


def _tile_pitch(ds, nx, nz):
    """Centre-to-centre tile spacing (m) along x and z, and whether the tiles cover the whole plate.

    From ``size`` (diameters), ``diameter`` (m) and ``tiles`` (the plate's tile
    counts) when the run has them, which stays right for a sub-selection of
    tiles (``ds.isel(tile_x=..., tile_z=...)``); else from a square
    ``plate_area`` divided into the tiles present.
    """
    size, tiles, diameter = _attr_pair(ds, "size"), _attr_pair(ds, "tiles"), ds.attrs.get("diameter")
    if size is not None and tiles is not None and diameter is not None:
        d = checks.positive(diameter, "diameter", "m")
        px, pz = size[0] * d / tiles[0], size[1] * d / tiles[1]
        whole = (int(round(tiles[0])), int(round(tiles[1]))) == (nx, nz)
    elif "plate_area" in ds.attrs:
        side = math.sqrt(_area(ds.attrs["plate_area"], "plate_area"))
        px, pz = side / nx, side / nz
        whole = True
    else:
        raise ValueError("ds: the tile spacing needs attrs 'size' (diameters), 'tiles' and 'diameter' (m), "
                         "or 'plate_area' (m^2) of a square plate")
    if not (np.isfinite(px) and np.isfinite(pz) and px > 0 and pz > 0):
        raise ValueError(f"ds: tile spacing must be finite and > 0 m; got {px!r} x {pz!r}")
    return px, pz, whole


def _offsets(nx, nz, periodic):
    """Tile offsets (kx, kz) that visit every unordered tile pair once, with their separation indices.

    Yields ``(kx, kz, sx, sz, distinct)``: sx, sz the separation in tiles
    (the minimum image where periodic), ``distinct`` the number of distinct
    tile pairs the offset holds (self pairs at zero offset count once each).
    """
    if periodic:
        for kx in range(nx):
            for kz in range(nz):
                mirror = ((-kx) % nx, (-kz) % nz)
                if (kx, kz) > mirror:
                    continue  # the same pairs as its mirror offset
                distinct = nx * nz if (kx, kz) != mirror or (kx, kz) == (0, 0) else nx * nz // 2
                yield kx, kz, min(kx, nx - kx), min(kz, nz - kz), distinct
    else:
        for kx in range(nx):
            for kz in range(-(nz - 1), nz):
                if kx == 0 and kz < 0:
                    continue
                yield kx, kz, kx, abs(kz), (nx - kx) * (nz - abs(kz))


def _pair_views(x, kx, kz, periodic):
    """(first, second): arrays of the tiles of each pair at offset (kx, kz), tiles on the first two axes."""
    if periodic:
        return x, np.roll(x, shift=(-kx, -kz), axis=(0, 1))
    nx, nz = x.shape[:2]
    if kz >= 0:
        return x[: nx - kx, : nz - kz], x[kx:, kz:]
    return x[: nx - kx, -kz:], x[kx:, : nz + kz]


def _periodic_blocks(nx, nz, kx, kz):
    """Slices (rows, cols, rows_b, cols_b) of a periodic nx x nz grid: tile (i, j) of
    ``grid[rows, cols]`` is paired with tile (i + kx, j + kz) (mod nx, nz) of
    ``grid[rows_b, cols_b]``; the four cover the grid (some empty where kx or kz is 0)."""
    for rows, rows_b in ((slice(0, nx - kx), slice(kx, nx)), (slice(nx - kx, nx), slice(0, kx))):
        for cols, cols_b in ((slice(0, nz - kz), slice(kz, nz)), (slice(nz - kz, nz), slice(0, kz))):
            yield rows, cols, rows_b, cols_b


def tile_coherence(ds, component="force_y", segment_duration=None, *, overlap=0.5, window="hann",
                   periodic=None, blocks=None):
    r"""Cross-spectra and coherence of the basal force between tiles, against their separation.

    For every pair of tiles (i, j) of the run's ``force_tiles`` the cross
    spectral density C_ij(f) is Welch's estimate (averaged, windowed periodograms): each
    tile's segment spectra from :func:`scipy.signal.spectrogram`, multiplied pair by pair
    and averaged as :func:`scipy.signal.csd` does (the same numbers, tested, without its
    FFTs of both tiles for every pair). Pairs are grouped by their
    separation, streamwise (x) and spanwise (z) apart, since shear makes the
    flow anisotropic; where the cell is periodic in x and z the separation
    is the minimum image. The result is the normalised real coherence

    .. math:: \rho(\Delta x, \Delta z, f) = \frac{\sum_{pairs} \mathrm{Re}\, C_{ij}(f)}
              {\sum_{pairs} [S_{ii}(f) + S_{jj}(f)] / 2},

    the sum running over the tile pairs at that separation. The real part is
    what adds up in a sum of tiles: the PSD of a plate of N tiles is
    :math:`S = \sum_{i,j} C_{ij} = \sum_{i,j} \mathrm{Re}\, C_{ij}` (the
    imaginary parts cancel between (i, j) and (j, i)), and with the
    arithmetic mean of the two PSDs in the denominator (rather than the
    geometric mean of the textbook coherence) the whole periodic plate's PSD
    is exactly :math:`S = \bar S_{tile} \sum_{i,j} \rho(\mathbf{x}_i - \mathbf{x}_j)`
    even where tiles differ (the plate's relief makes their PSDs differ; see
    ``docs/validation/upscaling.md``). :math:`|\rho| \le 1`, and rho = 1 at zero
    separation. The sign of Delta x is dropped (an advected pattern only adds
    a phase, which the real part keeps as a cosine). The magnitude-squared coherence
    :math:`\gamma^2 = |C_{ij}|^2 / (S_{ii} S_{jj})` (Bendat & Piersol ch. 5),
    averaged over the pairs, is given alongside; it is biased upwards by about
    1 / n_segments for independent tiles, rho is not.

    Parameters
    ----------
    ds : xarray.Dataset
        Run record with ``force_tiles`` (N), dims ("time", "component",
        "tile_x", "tile_z"), and attrs ``sampling_rate`` (Hz) and either
        ``size`` (plate size in diameters), ``tiles`` (the plate's tile
        counts) and ``diameter`` (m), or ``plate_area`` (m^2, a square
        plate). A sub-plate, ``ds.isel(tile_x=..., tile_z=...)``, keeps the
        right tile spacing when ``size`` and ``tiles`` are present.
    component : str
        ``"force_y"`` (default, plate-normal) or ``"force_x"``, ``"force_z"``
        (``"x"``, ``"y"``, ``"z"`` abbreviate).
    segment_duration : float, optional
        Welch segment length (s); sets the frequency resolution 1 /
        segment_duration. Default: an eighth of the record.
    overlap : float
        Fraction of a segment shared with the next, in [0, 1); default 0.5.
    window : str, tuple or array_like
        Data window of each segment (scipy name or samples); default Hann.
    periodic : bool, optional
        Whether separations are taken with the minimum image. Default: True
        when the tiles cover the whole plate (both scenes' cells are periodic
        in x and z), False for a sub-selection of tiles.
    blocks : int, optional
        The record is cut into this many contiguous blocks, each estimated
        on its own, for the sampling error (>= 2, each block at least one
        segment long); default as many as fit, at most
        :data:`MAX_COHERENCE_BLOCKS`.

    Returns
    -------
    xarray.Dataset, dims ("separation_x", "separation_z", "frequency")
        Coordinates ``separation_x``, ``separation_z`` (m, centre to centre),
        ``separation_x_diameters``, ``separation_z_diameters`` (1) and
        ``frequency`` (Hz, 0 Hz dropped). Variables:

        ``coherence``
            rho, the normalised real coherence (1); 1 at zero separation.
        ``coherence_error``
            Its standard error (1): the spread of the blocks' estimates
            (each averaged over all pairs and its segments) over
            sqrt(blocks), so it carries the correlation between pairs.
        ``magnitude_squared_coherence``
            gamma^2 averaged over the pairs (1).
        ``cross_spectral_density``
            Mean of Re C_ij over the pairs (N^2/Hz, one-sided).
        ``tile_psd``
            Mean PSD of one tile (N^2/Hz), dim frequency.
        ``n_pairs``
            Distinct tile pairs at each separation (1); zero where none.

        Attributes: ``component``, ``sampling_rate`` (Hz),
        ``segment_duration`` (s), ``overlap``, ``n_segments`` (segments
        averaged per pair), ``blocks``, ``periodic``, ``tile_length_x``,
        ``tile_length_z``, ``tile_area`` (m, m^2), ``diameter`` (m, when
        known), ``history``.

    Raises
    ------
    TypeError
        ``ds`` is not a Dataset, or the tiles are not real numbers.
    ValueError
        No ``force_tiles``, a missing component or attribute, a segment
        longer than half the record, or ``blocks`` outside its range.

    References
    ----------
    .. [1] Bendat, J. S., & Piersol, A. G. (2010). *Random Data: Analysis and
       Measurement Procedures*, 4th ed., Wiley: ch. 5 (cross-spectral density
       and coherence functions), ch. 9 (their random and bias errors).
    .. [2] Welch, P. D. (1967). *IEEE Trans. Audio Electroacoust.*, 15(2), 70-73.
    .. [3] Zrelak, Breard & Dufek, *JGR: Earth Surface*, Eq. (P_sc): the
       uncorrelated limit, rho = 0 at every non-zero separation.
    """
    arr, fs, letter = _tile_records(ds, component)
    n, nx, nz = arr.shape
    px, pz, whole = _tile_pitch(ds, nx, nz)
    if periodic is None:
        periodic = whole
    elif not isinstance(periodic, (bool, np.bool_)):
        raise TypeError(f"periodic must be True, False or None; got {periodic!r}")
    if n < 8:
        raise ValueError(f"ds: force_tiles needs at least 8 samples; got {n}")
    nperseg = spectra.segment_samples(n, fs, segment_duration)
    if nperseg > n // 2:
        raise ValueError(f"segment_duration must be at most half the record ({n // 2 / fs:g} s) so that two "
                         f"blocks give a sampling error; got {nperseg / fs:g} s")
    noverlap = spectra.overlap_samples(nperseg, overlap)
    w = spectra.window_samples(window, nperseg)
    most = min(MAX_COHERENCE_BLOCKS, n // nperseg)
    if blocks is None:
        nb = most
    else:
        if isinstance(blocks, (bool, np.bool_)) or not isinstance(blocks, numbers.Integral):
            raise TypeError(f"blocks must be an integer >= 2; got {blocks!r}")
        nb = int(blocks)
        if not 2 <= nb <= n // nperseg:
            raise ValueError(f"blocks must lie in [2, {n // nperseg}] (each block at least one segment of "
                             f"{nperseg / fs:g} s); got {blocks}")
    length = n // nb
    step = nperseg - noverlap
    n_segments = nb * ((length - nperseg) // step + 1)
    x = np.moveaxis(arr[: nb * length], 0, -1).reshape(nx, nz, nb, length)  # (tile_x, tile_z, block, time)
    # Each tile's windowed, detrended segment spectra, taken once: Welch's estimate of a
    # pair's cross-spectral density is the product of the two tiles' spectra averaged over
    # the segments, doubled for the one-sided spectrum except at the Nyquist bin.  That is
    # what scipy.signal.csd computes (to round-off, tested), without its FFTs of both
    # tiles for every pair.
    f, _, z = scipy.signal.spectrogram(x, fs=fs, window=w, nperseg=nperseg, noverlap=noverlap,
                                       detrend="constant", scaling="density", axis=-1, mode="complex")
    keep = f > 0
    f, z = f[keep], np.ascontiguousarray(z[..., keep, :])  # (tile_x, tile_z, block, frequency, segment)
    scale = np.full(f.size, 2.0 / z.shape[-1])
    if nperseg % 2 == 0:
        scale[-1] /= 2.0  # the Nyquist bin has no negative-frequency twin
    zc = z.conj()

    def welch_csd(first, second):
        """Cross-spectral density of tile arrays (..., frequency, segment) -> (..., frequency)."""
        return np.einsum("...fs,...fs->...f", first, second) * scale

    s = welch_csd(zc, z).real  # auto-spectra, (tile_x, tile_z, block, frequency)
    mx = nx // 2 + 1 if periodic else nx
    mz = nz // 2 + 1 if periodic else nz
    shape = (mx, mz, nb, f.size)
    cross = np.zeros(shape)      # sum over pairs of Re C_ij, per block
    norm = np.zeros(shape)       # sum over pairs of (S_ii + S_jj) / 2, per block
    gamma = np.zeros((mx, mz, f.size))
    weight = np.zeros((mx, mz))  # pairs summed (ordered offsets, as computed)
    distinct = np.zeros((mx, mz), dtype=np.int64)
    for kx, kz, sx, sz, count in _offsets(nx, nz, periodic):
        sa, sb = _pair_views(s, kx, kz, periodic)
        if periodic:  # four rectangles of the grid, so the spectra are never copied by a roll
            c = np.empty(z.shape[:-1], complex)
            for rows, cols, rows_b, cols_b in _periodic_blocks(nx, nz, kx, kz):
                c[rows, cols] = welch_csd(zc[rows, cols], z[rows_b, cols_b])
        else:
            a, _ = _pair_views(zc, kx, kz, periodic)
            _, b = _pair_views(z, kx, kz, periodic)
            c = welch_csd(a, b)
        cross[sx, sz] += c.real.sum(axis=(0, 1))
        norm[sx, sz] += (0.5 * (sa + sb)).sum(axis=(0, 1))
        c_all, sa_all, sb_all = c.mean(axis=2), sa.mean(axis=2), sb.mean(axis=2)
        with np.errstate(invalid="ignore", divide="ignore"):
            gamma[sx, sz] += (np.abs(c_all) ** 2 / (sa_all * sb_all)).sum(axis=(0, 1))
        weight[sx, sz] += sa.shape[0] * sa.shape[1]
        distinct[sx, sz] += count
    with np.errstate(invalid="ignore", divide="ignore"):
        rho = cross.sum(axis=2) / norm.sum(axis=2)
        rho_blocks = cross / norm
        error = rho_blocks.std(axis=2, ddof=1) / math.sqrt(nb)
        csd_mean = cross.sum(axis=2) / (nb * weight[..., None])
        gamma = gamma / weight[..., None]
    empty = weight == 0
    for v in (rho, error, csd_mean, gamma):
        v[empty] = np.nan
    d = ds.attrs.get("diameter")
    d = float(d) if d is not None else None
    sep_x, sep_z = np.arange(mx) * px, np.arange(mz) * pz

    def var(dims, data, units, long_name):
        return dims, data, {"units": units, "long_name": long_name}

    dims = ("separation_x", "separation_z", "frequency")
    coords = {
        "separation_x": var("separation_x", sep_x, "m", "streamwise separation of tile centres"),
        "separation_z": var("separation_z", sep_z, "m", "spanwise separation of tile centres"),
        "frequency": var("frequency", f, "Hz", "frequency"),
    }
    if d is not None:
        coords["separation_x_diameters"] = var("separation_x", sep_x / d, "1",
                                               "streamwise separation in grain diameters")
        coords["separation_z_diameters"] = var("separation_z", sep_z / d, "1",
                                               "spanwise separation in grain diameters")
    out = xr.Dataset(
        {
            "coherence": var(dims, rho, "1", "normalised real coherence of tile forces"),
            "coherence_error": var(dims, error, "1", "standard error of the normalised real coherence"),
            "magnitude_squared_coherence": var(dims, gamma, "1",
                                               "magnitude-squared coherence of tile forces, mean over pairs"),
            "cross_spectral_density": var(dims, csd_mean, spectra.PSD_UNITS,
                                          "real part of the tile cross-spectral density, mean over pairs"),
            "tile_psd": var("frequency", s.mean(axis=(0, 1, 2)), spectra.PSD_UNITS,
                            "power spectral density of one tile's force, mean over tiles"),
            "n_pairs": var(("separation_x", "separation_z"), distinct, "1", "distinct tile pairs"),
        },
        coords=coords,
        attrs={
            "component": letter,
            "sampling_rate": fs,
            "segment_duration": nperseg / fs,
            "overlap": noverlap / nperseg,
            "n_segments": int(n_segments),
            "blocks": int(nb),
            "periodic": int(bool(periodic)),
            "tiles_x": int(nx),
            "tiles_z": int(nz),
            "tile_length_x": px,
            "tile_length_z": pz,
            "tile_area": px * pz,
            "history": (f"basalseis.analysis.upscale.tile_coherence: Welch cross-spectra of force_tiles ({letter}), "
                        f"{nx} x {nz} tiles, {'minimum-image' if periodic else 'open'} separations, "
                        f"{n_segments} segments of {nperseg / fs:g} s in {nb} blocks"),
        },
    )
    if d is not None:
        out.attrs["diameter"] = d
    for key in ("inertial_number", "wall_velocity", "seed"):
        if key in ds.attrs:
            out.attrs[key] = ds.attrs[key]
    return out


# --------------------------------------------------------------------------
# fit_coherence and footprint_psd: a footprint's PSD from the coherence
# --------------------------------------------------------------------------
def _image_sum(s, n, length, periodic, images=1):
    """exp(-|s + m n| / length) summed over periodic images m (just m = 0 where open).

    ``s`` separation in tiles, ``n`` tiles across the cell, ``length`` the
    correlation length in tiles; arrays broadcast.
    """
    if not periodic:
        return np.exp(-np.abs(s) / length)
    return sum(np.exp(-np.abs(s + m * n) / length) for m in range(-images, images + 1))


def _model_rho(sx, sz, plate, bed, lx, lz, nx, nz, periodic):
    """rho = plate + bed E_x E_z at non-zero separations (tiles); Eq. (model) of :func:`fit_coherence`."""
    return plate + bed * _image_sum(sx, nx, lx, periodic) * _image_sum(sz, nz, lz, periodic)


def _line_sum(n, q):
    r"""\sum_{i,j=1}^{n} q^{|i-j|} = n (1+q)/(1-q) - 2 q (1-q^n)/(1-q)^2, the pairs of a row of n tiles."""
    n, q = np.broadcast_arrays(np.asarray(n, dtype=np.float64), np.asarray(q, dtype=np.float64))
    with np.errstate(invalid="ignore", divide="ignore"):
        out = n * (1 + q) / (1 - q) - 2 * q * (1 - q**n) / (1 - q) ** 2
    return np.where(q < 1e-12, n, np.where(1 - q < 1e-9, n * n, out))


def _bands(bins_per_decade, fmin, fmax):
    """Edges (Hz) of log bands of ``bins_per_decade`` per decade, aligned on decades, within [fmin, fmax]."""
    lo = math.floor(math.log10(fmin) * bins_per_decade + 1e-9)
    hi = math.ceil(math.log10(fmax) * bins_per_decade - 1e-9)
    return 10.0 ** (np.arange(lo, hi + 1) / bins_per_decade)


def fit_coherence(coherence, *, bins_per_decade=2, fmin=None, fmax=None, isotropic=None):
    r"""Fit a coherence model to :func:`tile_coherence`: a plate-wide part and a decaying bed part.

    In each logarithmic frequency band the measured rho at non-zero
    separations (averaged over the band's bins) is fitted by least squares
    (equal weights: the pair-averaged errors are alike) with

    .. math:: \rho(\Delta x, \Delta z) = c + a\, e^{-|\Delta x| / l_x}\, e^{-|\Delta z| / l_z}
       \qquad (\text{model})

    (on a periodic cell each exponential is summed over the nearest images,
    :math:`\Delta x \pm L_x`). ``c`` is uniform over the plate: the part of the
    coherence that the rigid lid under constant pressure imposes on every
    column (its compression mode ties them together near 1 kHz; pinning the
    total load makes c negative at low frequency), which a field flow with a
    free surface does not have. ``a`` and the correlation lengths l_x
    (streamwise) and l_z (spanwise) describe the bed's own, decaying
    coherence. The model is a choice the measured plates support
    (``docs/validation/upscaling.md``), not a law: on a plate a few tiles
    wide, a bed correlation longer than about half the plate cannot be told
    from c. With fewer than five measured separations l_x = l_z is imposed.

    Parameters
    ----------
    coherence : xarray.Dataset
        Result of :func:`tile_coherence`.
    bins_per_decade : int
        Bands per decade of frequency (>= 1); default 2 (half-decade bands
        aligned on 1, 3.16, 10 ... Hz).
    fmin, fmax : float, optional
        Frequency range (Hz) of the bands; default the coherence's lowest
        frequency to its highest.
    isotropic : bool, optional
        Force l_x = l_z; default only when fewer than five separations are measured.

    Returns
    -------
    xarray.Dataset, dim "frequency" (band centres, geometric, Hz)
        ``plate_coherence`` c (1), ``bed_coherence`` a (1),
        ``correlation_length_x``, ``correlation_length_z`` (m, and
        ``*_diameters`` when the grain diameter is known; bounded by half the
        plate's longer side, beyond which a decay is not told from c),
        ``fit_residual`` (1, rms misfit over the separations) beside
        ``coherence_error`` (1, one bin's standard error, band mean),
        ``band_low``/``band_high`` (Hz) and ``tile_psd`` (N^2/Hz, band mean).
        Attributes copied from ``coherence`` (tile lengths, tile counts,
        periodic, diameter) and ``history``.

    Raises
    ------
    ValueError
        Fewer than three measured separations, or a band range outside the
        coherence's frequencies.

    References
    ----------
    .. [1] Vanmarcke, E. (2010). *Random Fields: Analysis and Synthesis*,
       2nd ed., World Scientific, ch. 5 (exponential correlation and the
       variance of local averages).
    """
    import scipy.optimize

    if not isinstance(coherence, xr.Dataset) or "coherence" not in coherence.data_vars:
        raise TypeError("coherence must be the Dataset of upscale.tile_coherence")
    f = coherence["frequency"].values
    fmin = float(f[0]) if fmin is None else checks.positive(fmin, "fmin", "Hz")
    fmax = float(f[-1]) if fmax is None else checks.positive(fmax, "fmax", "Hz")
    if not fmin < fmax or fmax < f[0] or fmin > f[-1]:
        raise ValueError(f"fmin, fmax must satisfy fmin < fmax and overlap the coherence's {f[0]:g}-{f[-1]:g} Hz; "
                         f"got {fmin:g}, {fmax:g}")
    if isinstance(bins_per_decade, (bool, np.bool_)) or not isinstance(bins_per_decade, numbers.Integral):
        raise TypeError(f"bins_per_decade must be an integer >= 1; got {bins_per_decade!r}")
    if bins_per_decade < 1:
        raise ValueError(f"bins_per_decade must be >= 1; got {bins_per_decade}")
    nx, nz = int(coherence.attrs["tiles_x"]), int(coherence.attrs["tiles_z"])
    periodic = bool(coherence.attrs["periodic"])
    px, pz = float(coherence.attrs["tile_length_x"]), float(coherence.attrs["tile_length_z"])
    rho = coherence["coherence"].values
    err = coherence["coherence_error"].values
    pairs = coherence["n_pairs"].values
    sx, sz = np.meshgrid(np.arange(rho.shape[0]), np.arange(rho.shape[1]), indexing="ij")
    use = (pairs > 0) & ((sx > 0) | (sz > 0))
    npoints = int(use.sum())
    if npoints < 3:
        raise ValueError(f"coherence: the model needs at least three measured non-zero separations; got {npoints}")
    if isotropic is None:
        isotropic = npoints < 5
    # a decay slower than half the plate is indistinguishable from the plate-wide part c
    longest = max(nx, nz) / 2.0
    edges = _bands(bins_per_decade, fmin, fmax)
    rows = []
    for lo, hi in zip(edges[:-1], edges[1:]):
        sel = (f >= max(lo, fmin)) & (f < min(hi, fmax * (1 + 1e-12)))
        if not sel.any():
            continue
        r = np.nanmean(rho[..., sel], axis=-1)[use]
        e = np.sqrt(np.nanmean(err[..., sel] ** 2, axis=-1))[use]  # per-bin error, band rms
        x_, z_ = sx[use], sz[use]

        def residual(p):
            c, a, lx = p[0], p[1], p[2]
            lz = lx if isotropic else p[3]
            return _model_rho(x_, z_, c, a, lx, lz, nx, nz, periodic) - r

        start = [float(np.min(r)), max(float(np.max(r) - np.min(r)), 1e-3), 0.5] + ([] if isotropic else [0.5])
        low = [-1.0, 0.0, 0.05] + ([] if isotropic else [0.05])
        high = [1.0, 1.0, longest] + ([] if isotropic else [longest])
        start = np.clip(start, np.array(low) + 1e-9, np.array(high) - 1e-9)
        fit = scipy.optimize.least_squares(residual, start, bounds=(low, high))
        c, a, lx = fit.x[:3]
        lz = lx if isotropic else fit.x[3]
        rms = math.sqrt(2 * fit.cost / npoints)
        rows.append((math.sqrt(lo * hi), lo, hi, c, a, lx * px, lz * pz, rms, float(np.mean(e)),
                     float(np.mean(coherence["tile_psd"].values[sel]))))
    if not rows:
        raise ValueError(f"fmin, fmax: no frequency of the coherence lies in [{fmin:g}, {fmax:g}] Hz")
    cols = np.array(rows).T

    def var(data, units, long_name):
        return "frequency", data, {"units": units, "long_name": long_name}

    out = xr.Dataset(
        {
            "plate_coherence": var(cols[3], "1", "plate-wide coherence c (uniform in separation)"),
            "bed_coherence": var(cols[4], "1", "amplitude a of the decaying coherence"),
            "correlation_length_x": var(cols[5], "m", "streamwise correlation length l_x"),
            "correlation_length_z": var(cols[6], "m", "spanwise correlation length l_z"),
            "fit_residual": var(cols[7], "1", "rms of measured minus fitted coherence over separations"),
            "coherence_error": var(cols[8], "1", "standard error of one frequency bin's coherence, band mean"),
            "band_low": var(cols[1], "Hz", "lower band edge"),
            "band_high": var(cols[2], "Hz", "upper band edge"),
            "tile_psd": var(cols[9], spectra.PSD_UNITS, "power spectral density of one tile, band mean"),
        },
        coords={"frequency": ("frequency", cols[0], {"units": "Hz", "long_name": "band centre frequency"})},
        attrs={k: coherence.attrs[k] for k in ("component", "tiles_x", "tiles_z", "tile_length_x", "tile_length_z",
                                               "tile_area", "periodic", "diameter", "inertial_number",
                                               "wall_velocity", "seed") if k in coherence.attrs},
    )
    out.attrs["isotropic"] = int(bool(isotropic))
    if "diameter" in coherence.attrs:
        d = float(coherence.attrs["diameter"])
        for axis in ("x", "z"):
            v = out[f"correlation_length_{axis}"]
            out[f"correlation_length_{axis}_diameters"] = (
                "frequency", v.values / d, {"units": "1", "long_name": f"{v.attrs['long_name']} in grain diameters"})
    out.attrs["history"] = (f"basalseis.analysis.upscale.fit_coherence: rho = c + a exp(-|dx|/l_x - |dz|/l_z) "
                            f"({'with periodic images' if periodic else 'open plate'}), weighted least squares "
                            f"in {bins_per_decade} bands per decade")
    return out


def _band_index(model, f):
    """Index of the band of :func:`fit_coherence` nearest (in log f) to each frequency ``f`` (Hz)."""
    centre = np.log(model["frequency"].values)
    with np.errstate(divide="ignore"):  # f = 0 (a periodogram's first bin) takes the lowest band
        logf = np.log(np.asarray(f, dtype=np.float64))
    return np.argmin(np.abs(logf[:, None] - centre[None, :]), axis=1)


def _footprint_tiles(footprint_area, aspect, px, pz):
    """Tiles across the footprint along x and z (real numbers) for an area and an aspect L_x / L_z."""
    if isinstance(aspect, (bool, np.bool_)) or not isinstance(aspect, numbers.Real):
        raise TypeError(f"aspect must be a real number L_x / L_z > 0; got {aspect!r}")
    aspect = float(aspect)
    if not np.isfinite(aspect) or aspect <= 0:
        raise ValueError(f"aspect must be a finite ratio L_x / L_z > 0; got {aspect!r}")
    return math.sqrt(footprint_area * aspect) / px, math.sqrt(footprint_area / aspect) / pz


def _periodic_total(fx, fz, c, a, lx, lz, residual):
    """Sum of rho over all ordered tile pairs of a whole periodic plate of fx x fz tiles (see footprint_psd)."""
    mx, mz = int(round(fx)), int(round(fz))
    if abs(mx - fx) > 1e-6 * fx or abs(mz - fz) > 1e-6 * fz or mx < 1 or mz < 1:
        raise ValueError(f"footprint_area: a periodic plate needs whole numbers of tiles; got {fx:.6g} x {fz:.6g}")
    total = np.zeros_like(a)
    for kx in range(mx):
        for kz in range(mz):
            sx, sz = min(kx, mx - kx), min(kz, mz - kz)
            if (sx, sz) == (0, 0):
                total = total + 1.0
                continue
            total = total + _model_rho(sx, sz, c, a, lx, lz, mx, mz, True)
            if sx < residual.shape[0] and sz < residual.shape[1]:
                total = total + residual[sx, sz]
    return mx * mz * total


def footprint_psd(coherence, footprint_area, *, method="coherence", model=None, lid=False, measured=None,
                  aspect=1.0, periodic=False):
    r"""PSD of the basal force on a footprint of area A: the sum of the tile cross-spectra over its pairs.

    A rectangular footprint of :math:`n_x \times n_z` tiles (N = n_x n_z =
    A / A_tile, n real) carries

    .. math:: S_A(f) = S_{tile}(f) \sum_{i,j} \rho(\mathbf{x}_i - \mathbf{x}_j, f)
              = S_{tile} \left[ N + a\,(G_x G_z - N) + c\,(N^2 - N) + R \right],

    with the tile PSD S_tile and the model rho = c + a e^{-|dx|/l_x - |dz|/l_z}
    of :func:`fit_coherence` (the c term only with ``lid=True``); :math:`G = n (1+q)/(1-q) - 2q(1-q^n)/(1-q)^2`,
    q = e^{-pitch/l}, sums the exponential over the pairs of a row of n tiles
    (the variance of a local average, Vanmarcke 2010, ch. 5). R adds the
    measured coherence where it was measured: the sum over the measured
    separations of (measured - fitted rho) times their number of pairs in the
    footprint, so inside the plate S_A is the measured sum and beyond it the
    fitted model. The effective correlation area is

    .. math:: A_c(f) = \frac{S_A}{(A / A_{tile})\, S_{tile}}\, A_{tile},

    A_tile for uncorrelated tiles (seed Eq. P_sc); for A much larger than
    l_x l_z and c = 0 it tends to A_tile [1 - a + a coth(p_x/2l_x) coth(p_z/2l_z)].

    Parameters
    ----------
    coherence : xarray.Dataset
        Result of :func:`tile_coherence` (its tile PSD and measured rho), or
        of :func:`fit_coherence` alone (the model's parameters and band-mean
        tile PSD, what a regime-table row can store): then the result is per
        band (its ``frequency`` the band centres) and from the model only
        (``measured`` False).
    footprint_area : float
        Footprint area A (m^2), > 0.
    method : {"coherence", "uncorrelated"}
        ``"coherence"`` (default): the sum above. ``"uncorrelated"``: the
        seed's Eq. P_sc from one tile, S_A = (A / A_tile) S_tile.
    model : xarray.Dataset, optional
        Result of :func:`fit_coherence`; default ``fit_coherence(coherence)``.
        Each frequency takes the parameters of its band (the nearest band
        beyond them).
    lid : bool
        Keep the plate-wide part c (True: a plate of the same cell under its
        rigid lid, e.g. the whole plate predicted from a sub-plate); False
        (default): a field footprint with a free surface, the bed's decaying
        coherence only. With ``measured=True`` the measured residuals are
        kept either way: per frequency bin with the lid (so the measured
        plate is reproduced exactly), as their band mean without it (the
        lid's c varies within a band, and its frequency structure must not
        leak into the field).
    measured : bool, optional
        Add R, the measured coherence where measured (default True for a
        :func:`tile_coherence` Dataset; a :func:`fit_coherence` one has none:
        False, and True is an error).
    aspect : float
        L_x / L_z of the footprint (> 0); default 1 (square).
    periodic : bool
        False (default): an open footprint in an unbounded bed, as above.
        True: the whole plate of a cell periodic in x and z, of n_x x n_z
        tiles (whole numbers): the pairs are counted with the minimum image
        and the model summed over the nearest images of that cell, the way
        :func:`tile_coherence` measures a whole plate.

    Returns
    -------
    xarray.Dataset, dim "frequency" (that of ``coherence``)
        ``power`` S_A (N^2/Hz), ``power_uncorrelated`` (A / A_tile) S_tile
        (N^2/Hz), ``correlation_area`` A_c (m^2) and
        ``correlation_area_grains`` A_c / d^2 (1, when d is known). Attributes
        ``footprint_area`` (m^2), ``tiles_x``/``tiles_z`` (the footprint's, real),
        ``measured_area`` (m^2, the plate the coherence came from),
        ``extrapolation`` (A over it), ``method``, ``lid``, ``history``.

    Raises
    ------
    TypeError, ValueError
        ``coherence`` or ``model`` not the Datasets named above, a
        non-positive area or aspect, a footprint narrower than a tile, an
        unknown method, a periodic plate of a fractional number of tiles.

    References
    ----------
    .. [1] Zrelak, Breard & Dufek, *JGR: Earth Surface*, Eq. (P_sc) (the
       ``"uncorrelated"`` method).
    .. [2] Vanmarcke, E. (2010). *Random Fields: Analysis and Synthesis*,
       2nd ed., World Scientific, ch. 5 (variance function of local averages).
    """
    from_model = isinstance(coherence, xr.Dataset) and "bed_coherence" in coherence.data_vars
    if not from_model and (not isinstance(coherence, xr.Dataset) or "coherence" not in coherence.data_vars):
        raise TypeError("coherence must be the Dataset of upscale.tile_coherence or of upscale.fit_coherence")
    if from_model:
        if measured:
            raise ValueError("measured: a fit_coherence Dataset holds no measured coherence; use measured=False")
        if model is not None:
            raise ValueError("model: coherence is already a fit_coherence Dataset; give the model once")
        model, measured = coherence, False
    elif measured is None:
        measured = True
    if method not in ("coherence", "uncorrelated"):
        raise ValueError(f"method must be 'coherence' or 'uncorrelated'; got {method!r}")
    for name, flag in (("lid", lid), ("measured", measured)):
        if not isinstance(flag, (bool, np.bool_)):
            raise TypeError(f"{name} must be True or False; got {flag!r}")
    area = _area(footprint_area, "footprint_area")
    px, pz = float(coherence.attrs["tile_length_x"]), float(coherence.attrs["tile_length_z"])
    nx, nz = int(coherence.attrs["tiles_x"]), int(coherence.attrs["tiles_z"])
    if not isinstance(periodic, (bool, np.bool_)):
        raise TypeError(f"periodic must be True or False; got {periodic!r}")
    cell_periodic = bool(coherence.attrs["periodic"])
    tile_area = px * pz
    fx, fz = _footprint_tiles(area, aspect, px, pz)
    if fx < 1 - 1e-9 or fz < 1 - 1e-9:
        raise ValueError(f"footprint_area: the footprint must span at least one tile ({px:.3g} m x {pz:.3g} m) "
                         f"each way; got {fx:.3g} x {fz:.3g} tiles (aspect {aspect!r})")
    n = fx * fz
    f = coherence["frequency"].values
    s_tile = coherence["tile_psd"].values
    ratio = np.ones_like(f)
    if method == "coherence":
        if model is None:
            model = fit_coherence(coherence)
        elif not isinstance(model, xr.Dataset) or "bed_coherence" not in model.data_vars:
            raise TypeError("model must be the Dataset of upscale.fit_coherence")
        band = _band_index(model, f)
        c = model["plate_coherence"].values[band]
        a = model["bed_coherence"].values[band]
        lx = model["correlation_length_x"].values[band] / px  # in tiles
        lz = model["correlation_length_z"].values[band] / pz
        if from_model:
            residual = np.zeros((1, 1, f.size))  # the model alone: no measured separations
        else:
            rho = coherence["coherence"].values
            sx, sz = np.meshgrid(np.arange(rho.shape[0]), np.arange(rho.shape[1]), indexing="ij")
            fitted = _model_rho(sx[..., None], sz[..., None], c, a, lx, lz, nx, nz, cell_periodic)
            residual = np.nan_to_num(rho - fitted)
            residual[0, 0] = 0.0
        if not measured:
            residual[:] = 0.0
        elif not lid:
            # the lid's c varies within a band (its compression mode): keep only the band's spatial misfit
            for b in np.unique(band):
                residual[..., band == b] = residual[..., band == b].mean(axis=-1, keepdims=True)
        if periodic:
            total = _periodic_total(fx, fz, c if lid else 0.0 * c, a, lx, lz, residual)
        else:
            total = n + a * (_line_sum(fx, np.exp(-1.0 / lx)) * _line_sum(fz, np.exp(-1.0 / lz)) - n)
            if lid:
                total = total + c * (n * n - n)
            measured_pairs = () if from_model else zip(*np.nonzero(coherence["n_pairs"].values))
            for i, j in measured_pairs:
                if (i, j) == (0, 0) or i >= fx or j >= fz:
                    continue
                total = total + (fx - i) * (fz - j) * (2 if i else 1) * (2 if j else 1) * residual[i, j]
        ratio = total / n
    power = n * s_tile * ratio
    d = coherence.attrs.get("diameter")
    measured_area = nx * nz * tile_area
    out = xr.Dataset(
        {
            "power": ("frequency", power, {"units": spectra.PSD_UNITS,
                                           "long_name": "power spectral density of the footprint's force"}),
            "power_uncorrelated": ("frequency", n * s_tile, {
                "units": spectra.PSD_UNITS, "long_name": "footprint PSD for uncorrelated tiles (Eq. P_sc)"}),
            "correlation_area": ("frequency", ratio * tile_area,
                                 {"units": "m^2", "long_name": "effective correlation area A_c"}),
        },
        coords={"frequency": coherence["frequency"]},
        attrs={
            "component": coherence.attrs.get("component", "y"),
            "footprint_area": area,
            "tiles_x": fx,
            "tiles_z": fz,
            "tile_area": tile_area,
            "measured_area": measured_area,
            "extrapolation": area / measured_area,
            "method": method,
            "lid": int(bool(lid)),
            "measured": int(bool(measured)),
            "periodic": int(bool(periodic)),
            "history": (f"basalseis.analysis.upscale.footprint_psd(method={method!r}, lid={bool(lid)}, "
                        f"measured={bool(measured)}): {fx:.4g} x {fz:.4g} tiles of {tile_area:.3g} m^2"),
        },
    )
    if d is not None:
        out["correlation_area_grains"] = ("frequency", ratio * tile_area / float(d) ** 2,
                                          {"units": "1", "long_name": "effective correlation area in grain areas"})
        out.attrs["diameter"] = float(d)
    return out


def _scale_psd_coherence(power, a0, ap, inertial_number, coherence, model):
    """scale_psd(method="coherence"): P times S_A(field) / S_plate(lid), see :func:`scale_psd`."""
    if not isinstance(power, xr.DataArray) or "frequency" not in power.coords:
        raise TypeError("power must be a DataArray with a 'frequency' coordinate (Hz) for method='coherence'")
    target = np.asarray(power["frequency"].values, dtype=np.float64)
    if coherence is None and isinstance(model, xr.Dataset) and "bed_coherence" in model.data_vars:
        # the model alone (a table row's): one gain per band, each frequency takes its band's
        whole = bool(model.attrs["periodic"])
        footprint = footprint_psd(model, ap, lid=False)
        plate = footprint_psd(model, a0, lid=True, periodic=whole)
        gain = footprint["power"].values / plate["power"].values
        values = gain[_band_index(model, target)]
    else:
        if not isinstance(coherence, xr.Dataset) or "coherence" not in coherence.data_vars:
            raise TypeError("coherence must be the Dataset of upscale.tile_coherence for method='coherence' "
                            "(or give model=, a fit_coherence Dataset, alone)")
        if model is None:
            model = fit_coherence(coherence)
        whole = bool(coherence.attrs["periodic"])
        footprint = footprint_psd(coherence, ap, model=model, lid=False)
        plate = footprint_psd(coherence, a0, model=model, lid=True, periodic=whole)
        with np.errstate(invalid="ignore", divide="ignore"):
            gain = footprint["power"].values / plate["power"].values
        values = np.interp(target, coherence["frequency"].values, gain)
    out = power * xr.DataArray(values, dims=power["frequency"].dims, coords={"frequency": power["frequency"]})
    if inertial_number is None:
        inertial_number = power.attrs.get("inertial_number")
    extrapolation = float(footprint.attrs["extrapolation"])
    if extrapolation > 1.0:
        _warn_extrapolated(model, extrapolation, footprint.attrs["measured_area"])
    out.attrs = {**power.attrs, "plate_area": a0, "footprint_area": ap,
                 "uncorrelated_forcing_assumption": assumption_status(inertial_number),
                 "upscaling": "coherence", "extrapolation": extrapolation}
    return out


def _bounded_bands(model):
    """Bands (Hz pairs) of a :func:`fit_coherence` model whose decay has a length at its bound (half the plate)."""
    needed = ("tiles_x", "tiles_z", "tile_length_x", "tile_length_z")
    if any(k not in model.attrs for k in needed) or "band_low" not in model or "band_high" not in model:
        return []  # a model not from fit_coherence: its bounds are unknown
    longest = max(int(model.attrs["tiles_x"]), int(model.attrs["tiles_z"])) / 2.0
    out = []
    for i in range(model.sizes["frequency"]):
        if float(model["bed_coherence"][i]) < 1e-3:
            continue  # no decay fitted: no length to bound
        at_bound = (float(model["correlation_length_x"][i]) >= 0.99 * longest * float(model.attrs["tile_length_x"])
                    or float(model["correlation_length_z"][i]) >= 0.99 * longest * float(model.attrs["tile_length_z"]))
        if at_bound:
            out.append((float(model["band_low"][i]), float(model["band_high"][i])))
    return out


def _warn_extrapolated(model, extrapolation, measured_area, stacklevel=4):
    """Say how far beyond the measured plate the coherence model is summed, and where it is a lower limit."""
    bounded = _bounded_bands(model)
    where = ("; in " + ", ".join(f"{lo:.3g}-{hi:.3g} Hz" for lo, hi in bounded) + " a correlation length sits at "
             "its bound (half the plate), so the footprint's PSD there is a lower limit") if bounded else ""
    warnings.warn(CoherenceExtrapolationWarning(
        f"footprint_area is {extrapolation:.3g}x the plate that measured the coherence ({measured_area:.3g} m^2): "
        f"beyond it the fitted decay rho = a exp(-|dx|/l_x - |dz|/l_z) is extrapolated and the lid's plate-wide "
        f"part c is left out (a free surface){where} (docs/validation/upscaling.md)"), stacklevel=stacklevel)


def __getattr__(name):
    if name == "CORRELATED_BELOW_INERTIAL_NUMBER":  # the seed's 0.1 under its old name, for one release
        from .._deprecation import warn_renamed

        warn_renamed("basalseis.analysis.upscale", name, "SEED_CORRELATED_BELOW_INERTIAL_NUMBER", stacklevel=2)
        return SEED_CORRELATED_BELOW_INERTIAL_NUMBER
    raise AttributeError(f"module 'basalseis.analysis.upscale' has no attribute {name!r}")
