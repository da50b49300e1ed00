"""The inverse: from basal-force metrics, or a seismogram, back to the flow's inertial number.

:func:`infer_regime` places observed metrics -- Lambda (seed Eq. Lambda) and the
mean frequency f_mean (Eq. FMEAN), scaled by the grains' tau_p (Eq. tau_p) --
on the trends of the regime table (:mod:`basalseis.regimes.table`) and returns
the inertial number I that fits, an interval, and the seed's regime.
:func:`from_trace` does the same for a seismogram: it removes the instrument
and the path, scales the force back to the table's plate and compares the
metrics over the band the seismometer sees.

The estimate
------------
Each metric m_k (log10 of Lambda A / d^2, and log10 of f_mean tau_p) is
modelled as a trend mu_k(log I) with a scatter s_k(log I)
(:func:`basalseis.regimes.table.trend`: local linear regression of the rows
and the rms of their leave-one-out residuals). With a flat prior in log I
over the table's range, the posterior on a grid of log I is

    p(x) ~ prod_k s_k(x)^-1 exp(-(m_k - mu_k(x))^2 / (2 s_k(x)^2)),

the metrics' scatters taken as independent. Lambda is compared as
Lambda A / d^2, A / d^2 being the plate's area in grain areas: for forcing
uncorrelated in space Lambda falls as 1 / A (seed Eq. P_sc), and the seed's
two grain sizes, on plates of 40 d x 40 d, collapse at equal I (Fig.
Lambda_I c). ``interval`` spans the smallest set of grid points holding
``level`` (68 %) of it (its outer ends), ``inertial_number`` is its median
within the piece of that set which holds its maximum (the median is the
estimate of least expected |log error|), ``regime_probability`` its mass in
each regime.

Flags, never exceptions, for what the data do not allow:

* ``missing``: no usable metric (NaN, or Lambda or f_mean <= 0); I is NaN,
  the regime "unknown".
* ``outside_table``: the observation is further than 3 sigma from every
  point of the trends (chi-square above its 99.7 % point), or the estimate
  sits on the edge of the table's range of I: the table does not hold it.
* ``ambiguous``: the 68 % set falls apart into pieces more than 0.1 decade
  apart: the metrics have several solutions.
* ``undecidable``: the 68 % set is longer than ``max_interval`` decades
  (default 0.5, a factor of about 1.8 either side of the estimate), or it is
  ``ambiguous`` between regimes: the metrics carry too little information to
  decide. An estimate not flagged so is within a factor 10^(max_interval / 2)
  at 68 % probability.

The seed reports that Lambda plateaus and dips slightly above I = 0.1, in
the transitional regime (Figs. Lambda_I c, PHSSPC c), where one Lambda
would have up to three solutions. The shipped table (8 d cells) does not
show that: its Lambda rises monotonically through 1e-2 < I < 1e-1 (by 5.8x
for 5 mm grains and 3.05x for 0.5 mm), with only a bend in slope near 1e-2
(``docs/validation/cell_size.md`` measures whether larger cells change
this). Where a table's trend is not monotonic, the likelihood of Lambda has
several peaks and the estimate is flagged ``ambiguous``. f_mean tau_p rises
monotonically with I in the seed (Fig. F_TIME e) and in the table, so the
product of the two keeps one branch. Give both metrics where you can.

References
----------
.. [1] Zrelak, P., Breard, E. C. P., & Dufek, J. Basal force fluctuations and
   granular rheology. *JGR: Earth Surface*: Eqs. (Lambda), (FMEAN), (tau_p),
   (conv), (P_sc); Figs. F_TIME, Lambda_I, PHSSPC.
.. [2] Tsai, V. C., Minchew, B., Lamb, M. P., & Ampuero, J.-P. (2012). A
   physical model for seismic noise generation from sediment transport in
   rivers. *Geophys. Res. Lett.* 39, L02404 (the Green's function and the
   uncorrelated-forcing area scaling).
.. [3] Clayton, R. W., & Wiggins, R. A. (1976). Source shape estimation and
   deconvolution of teleseismic bodywaves. *Geophys. J. R. Astr. Soc.* 47,
   151-177 (water-level deconvolution).
"""
from __future__ import annotations

import dataclasses
import numbers

import numpy as np
import scipy.fft
import scipy.ndimage
import scipy.signal
import scipy.stats
import xarray as xr

from .._deprecation import renamed
from ..analysis import spectra, upscale
from . import table as regime_table
from .table import REGIME_BOUNDARIES, REGIMES, regime_of

__all__ = ["RegimeEstimate", "infer_regime", "from_trace"]

#: Points of the log-I grid the posterior is evaluated on.
GRID_POINTS = 481
#: Pieces of the credible set closer than this (decades) count as one.
MIN_GAP = 0.1
#: Chi-square tail probability beyond which an observation is outside the table.
OUTSIDE_PROBABILITY = 0.003
#: Seed Table 1: k_n = (2e8 Pa) d.
SEED_STIFFNESS_MODULUS = 2.0e8


@dataclasses.dataclass(frozen=True)
class RegimeEstimate:
    """Inertial number and regime inferred from basal-force metrics.

    Array fields have the broadcast shape of the observations (``()`` for
    scalars, then plain floats, str and bools); ``interval`` and
    ``regime_probability`` add a last axis of 2 and 4.

    Attributes
    ----------
    inertial_number : float or numpy.ndarray
        Best estimate of I (the posterior median, within the credible
        piece holding the posterior's peak), dimensionless; NaN if missing.
    interval : numpy.ndarray, (..., 2)
        Lower and upper end of the 68 % credible set of I.
    regime : str or numpy.ndarray of str
        One of :data:`basalseis.regimes.table.REGIMES` at the best estimate,
        or "unknown" when ``missing``.
    regime_probability : numpy.ndarray, (..., 4)
        Posterior probability of each regime, in the order of ``REGIMES``.
    outside_table, ambiguous, undecidable, missing : bool or numpy.ndarray
        Flags; see :mod:`basalseis.regimes.inverse`.
    partial : bool or numpy.ndarray
        Flag: a metric that was given is unusable for this observation (NaN
        or <= 0), so the estimate rests on the other one alone (a note says
        which).
    fluctuation, scaled_mean_frequency : float or numpy.ndarray
        The observations as compared: Lambda on the table's reference plate
        (``attrs["plate_grains"]`` grain areas), f_mean tau_p (NaN where not
        given).
    band : tuple of float or None
        The band (Hz) the metrics were computed over; None: the seed's
        definitions (Lambda from the size-dependent fmin, f_mean over all
        frequencies).
    particle_timescale : float or numpy.ndarray
        tau_p (s) of the observation.
    metrics : tuple of str
        The metrics used: "fluctuation", "mean_frequency".
    notes : tuple of str
        Plain-language remarks (why a flag is set, what would help).
    psd : xarray.DataArray or None
        :func:`from_trace` only: the recovered force PSD on the table's plate
        (``plate_grains`` d^2), log-binned over the band (N^2/Hz).
    scene : str
        The table rows compared with: "shear_cell" or "inclined_chute".
    """

    inertial_number: object
    interval: np.ndarray
    regime: object
    regime_probability: np.ndarray
    outside_table: object
    ambiguous: object
    undecidable: object
    missing: object
    fluctuation: object
    scaled_mean_frequency: object
    band: tuple | None
    particle_timescale: object
    metrics: tuple
    notes: tuple = ()
    psd: xr.DataArray | None = None
    scene: str = "shear_cell"
    partial: object = False

    def to_dataset(self):
        """The estimate as an ``xarray.Dataset`` (dims ``observation``, ``bound``, ``regime``)."""
        def flat(value, extra=()):
            return np.asarray(value).reshape((-1,) + extra)

        dims = ("observation",)
        return xr.Dataset({
            "inertial_number": (dims, flat(self.inertial_number), {"units": "1", "long_name": "inertial number I"}),
            "interval": (dims + ("bound",), flat(self.interval, (2,)),
                         {"units": "1", "long_name": "68 % credible interval of I"}),
            "regime": (dims, flat(self.regime).astype(str), {"long_name": "regime at the best estimate"}),
            "regime_probability": (dims + ("regime_name",), flat(self.regime_probability, (4,)),
                                   {"units": "1", "long_name": "posterior probability of each regime"}),
            **{name: (dims, flat(getattr(self, name)), {"long_name": f"flag: {name.replace('_', ' ')}"})
               for name in ("outside_table", "ambiguous", "undecidable", "missing", "partial")},
        }, coords={"bound": ["lower", "upper"], "regime_name": list(REGIMES)},
            attrs={"metrics": ", ".join(self.metrics), "notes": " ".join(self.notes), "scene": self.scene,
                   "band": "seed definitions" if self.band is None else f"{self.band[0]:g}-{self.band[1]:g} Hz"})

    def __str__(self):
        if np.ndim(self.inertial_number) == 0:
            flags = [n for n in ("outside_table", "ambiguous", "undecidable", "missing", "partial")
                     if getattr(self, n)]
            lo, hi = self.interval
            return (f"I = {self.inertial_number:.3g} (68 %: {lo:.3g} to {hi:.3g}), {self.regime}"
                    + (f" [{', '.join(flags)}]" if flags else ""))
        return f"RegimeEstimate of {np.size(self.inertial_number)} observations"


# --------------------------------------------------------------------------
# Input checks
# --------------------------------------------------------------------------
def _quantity(value, name, units, accepted):
    """Float array of an observation or parameter; a DataArray's units must match."""
    if isinstance(value, xr.DataArray):
        given = value.attrs.get("units")
        if given is not None and str(given) not in accepted:
            raise ValueError(f"{name} must be in {units}; the DataArray says units = {given!r}")
        value = value.values
    arr = np.asarray(value)
    if arr.dtype.kind not in "iuf":
        raise TypeError(f"{name} must hold real numbers in {units}; got {value!r}")
    return arr.astype(np.float64)


def _parameter(value, name, units, lo, hi, hint):
    arr = _quantity(value, name, units, (units,))
    if not np.all(np.isfinite(arr)) or np.any(arr <= 0):
        raise ValueError(f"{name} must be finite and > 0 {units}; got {value!r}")
    if np.any(arr < lo) or np.any(arr > hi):
        raise ValueError(f"{name} = {value!r} is outside {lo:g} to {hi:g} {units}: {hint}")
    return arr


def _check_band(band):
    if band is None:
        return None
    try:
        lo, hi = (float(band[0]), float(band[1]))
        if len(band) != 2:
            raise TypeError
    except (TypeError, ValueError, IndexError):
        raise TypeError(f"band must be (fmin, fmax) in Hz; got {band!r}") from None
    if not (np.isfinite(lo) and np.isfinite(hi) and 0 <= lo < hi):
        raise ValueError(f"band must satisfy 0 <= fmin < fmax (Hz); got {band!r}")
    return (lo, hi)


# --------------------------------------------------------------------------
# The estimate
# --------------------------------------------------------------------------
def _table_metrics(table, band, timescale):
    """log10 I, the log10 metrics (Lambda A / d^2, f_mean tau_p) of the rows, and the rows'
    sampling errors of the two (decades; zero for the whole record, whose many bins make
    them small)."""
    if band is None:
        lam, scaled = table["fluctuation"].values, table["scaled_mean_frequency"].values
        errors = (np.zeros(lam.size), np.zeros(lam.size))
    else:
        bm = regime_table.band_metrics(table, band, timescale=timescale)
        lam, scaled = bm["fluctuation"].values, bm["scaled_mean_frequency"].values
        errors = (bm["fluctuation_error"].values, bm["mean_frequency_error"].values)
    with np.errstate(invalid="ignore", divide="ignore"):
        return (np.log10(table["inertial_number"].values),
                np.log10(lam * table["plate_area"].values / table["diameter"].values ** 2), np.log10(scaled),
                errors)


def _coherence_gain(table, footprint_area, band=None, timescale=None):
    """Per row, G = Lambda(footprint) A / (Lambda_row A_plate): the row's binned PSD carried to
    ``footprint_area`` (m^2) by its coherence model (``upscale.scale_psd``, ``method="coherence"``:
    free surface over the plate under its lid), over the same PSD carried by P_sc; over the
    row's Lambda band (from its f_min), or over ``band`` (Hz, in f tau_p for ``timescale``, as
    :func:`basalseis.regimes.table.band_metrics` weighs it). NaN for a row without a model."""
    f = table["frequency"].values
    upper = table["frequency_upper"].values
    n = table.sizes["run"]
    gain = np.full(n, np.nan)
    scaled_psd = np.full(table["psd"].shape, np.nan)
    for i in range(n):
        if not np.isfinite(table["coherence_plate"].values[i]).any():
            continue
        model = regime_table.coherence_model(table, i)
        plate = float(table["plate_area"].values[i])
        psd = table["psd"].values[i]
        width = table["psd_bandwidth"].values[i]
        use = np.isfinite(psd) & (width > 0)
        if band is None:
            use &= upper > float(table["fluctuation_fmin"].values[i])
        power = xr.DataArray(np.where(use, psd, 0.0), dims="frequency", coords={"frequency": f},
                             attrs={"inertial_number": float(table["inertial_number"].values[i])})
        scaled = upscale.scale_psd(power, plate, footprint_area, method="coherence", model=model)
        scaled_psd[i] = np.where(use, scaled.values * plate / footprint_area, np.nan)
        if band is None:
            total = float(np.sum(power.values * width))
            gain[i] = float(np.nansum(scaled_psd[i] * width)) / total if total > 0 else np.nan
    if band is not None:
        carried = table.assign(psd=(table["psd"].dims, scaled_psd))
        with np.errstate(invalid="ignore", divide="ignore"):
            gain = (regime_table.band_metrics(carried, band, timescale=timescale)["fluctuation"].values
                    / regime_table.band_metrics(table, band, timescale=timescale)["fluctuation"].values)
        gain[~np.isfinite(table["coherence_plate"].values).any(axis=1)] = np.nan
    return gain


def _posterior(observed, rows_x, rows_metrics, grid, errors, row_errors):
    """Log-likelihood (m, g) and chi-square minimum (m,) of m observations on the grid.

    Per metric, ``errors`` holds the observations' sampling errors ((m,), decades) and
    ``row_errors`` the rows' ((n,)); the variance by which the former exceed the latter,
    averaged near each grid point with the trend's scatter kernel, is added to the
    trend's scatter (see ``uncertainty`` in :func:`infer_regime`)."""
    ll = np.zeros((observed[0].size, grid.size))
    chi2 = np.zeros((observed[0].size, grid.size))
    used = np.zeros(observed[0].size, dtype=np.int64)
    for obs, row_values, error, row_error in zip(observed, rows_metrics, errors, row_errors):
        if not np.any(np.isfinite(row_values)):
            continue
        mean, scatter = regime_table.trend(rows_x, row_values, grid)
        rows = np.isfinite(rows_x) & np.isfinite(row_values)
        noise = np.nan_to_num(row_error[rows]) ** 2
        h = regime_table.trend_bandwidth(rows_x[rows])
        kernel = np.exp(-0.5 * ((grid[:, None] - rows_x[None, rows]) / (2.0 * h)) ** 2)
        row_noise = kernel @ noise / kernel.sum(axis=1)
        excess = np.maximum(error[:, None] ** 2 - row_noise[None, :], 0.0)
        scatter = np.hypot(scatter[None, :], np.sqrt(excess))
        ok = np.isfinite(obs)
        z2 = ((obs[:, None] - mean[None, :]) / scatter) ** 2
        z2 = np.where(ok[:, None], np.nan_to_num(z2, nan=np.inf), 0.0)
        ll -= 0.5 * z2 + np.where(ok[:, None], np.log(scatter), 0.0)
        chi2 += z2
        used += ok
    return ll, chi2.min(axis=1), used


def _credible_set(post, level, step):
    """The smallest grid set holding ``level`` of each row's posterior (mask, (m, g)) and the
    label (1, 2, ...; 0 outside) of its pieces, pieces closer than MIN_GAP merged."""
    ranked = -np.sort(-post, axis=1)
    cum = np.cumsum(ranked, axis=1)
    k = np.minimum((cum < level).sum(axis=1), post.shape[1] - 1)
    threshold = ranked[np.arange(post.shape[0]), k]
    chosen = post >= threshold[:, None]
    gap = max(1, int(round(MIN_GAP / step)))
    # a closing with gap + 1 points fills gaps of up to ``gap`` points
    closed = scipy.ndimage.binary_closing(chosen, structure=np.ones((1, gap + 1), bool), border_value=0)
    closed |= chosen
    starts = closed & ~np.pad(closed, ((0, 0), (1, 0)))[:, :-1]
    return chosen, np.where(closed, np.cumsum(starts, axis=1), 0)


@renamed(area="footprint_area")
def infer_regime(fluctuation=None, mean_frequency=None, diameter=None, kn=None, density=1050.0, band=None,
                 table=None, *, scene="shear_cell", fluid=None, footprint_area=None, level=0.68, max_interval=0.5,
                 uncertainty=None, upscaling="uncorrelated"):
    """Inertial number and regime of a flow from its basal-force metrics.

    Parameters
    ----------
    fluctuation : float or array_like, optional
        Lambda (dimensionless, seed Eq. Lambda): band power over <F>^2. With
        ``band=None`` it must be the seed's: from
        :func:`basalseis.analysis.spectra.fmin_for_diameter` of ``diameter`` to the
        Nyquist frequency of a 100 kHz-class plate record.
    mean_frequency : float or array_like, optional
        f_mean (Hz, seed Eq. FMEAN): over all frequencies with ``band=None``,
        else over ``band``. At least one of the two metrics is required.
    diameter : float or array_like
        Grain diameter d (m), 1e-6 to 1 m. Required.
    kn : float or array_like, optional
        Normal contact stiffness k_n (N/m); default the seed's 2e8 Pa * d.
    density : float or array_like
        Grain density rho_s (kg/m^3), 100 to 30 000; default 1050.
    band : (float, float), optional
        ``(fmin, fmax)`` (Hz) the metrics were computed over, e.g. a
        seismometer's band. The table's rows are integrated over the same
        band in f tau_p (:func:`basalseis.regimes.table.band_metrics`).
    table : xarray.Dataset, str or path, optional
        The regime table; default the shipped one.
    scene : str
        Which of the table's flow configurations to compare with:
        ``"shear_cell"`` (default: a confined bed sheared under a constant
        normal stress) or ``"inclined_chute"`` (``"chute"``: a free-surface
        flow down a slope). The two do not share one trend
        (:func:`basalseis.regimes.table.scene_rows`); the shipped table's
        chute rows span I of about 1e-2 to 3e-2 only, so outside that an
        observation compared with chutes is flagged ``outside_table``.
    fluid : basalseis.Fluid, mapping or (float, float), optional
        The interstitial fluid of the flow (``viscosity`` [Pa s], ``density``
        [kg m-3]): the table's rows of that fluid are compared with
        (:func:`basalseis.regimes.table.scene_rows`, within 5 %); default None,
        a dry flow and the dry rows.
    footprint_area : float or array_like, optional
        Area (m^2) the observed force was summed over. Lambda of
        uncorrelated forcing falls as 1/area, so it is compared as
        Lambda area / d^2; default a plate of the table's size in grain
        areas, ``attrs["plate_grains"] * d^2``.
    upscaling : {"uncorrelated", "coherence"}
        How a row's Lambda is carried from its plate to ``footprint_area``.
        ``"uncorrelated"`` (default): the seed's Eq. P_sc, Lambda area / d^2
        compared as above. ``"coherence"``: through the row's stored coherence
        model (a table built with ``build_table(..., coherence=True)``, issue
        #24): the row's binned PSD times the model's gain S_A / S_plate per band
        (:func:`basalseis.analysis.upscale.scale_psd`, ``method="coherence"``:
        the footprint with a free surface over the row's plate under its lid),
        integrated over the row's Lambda band and divided by the footprint's
        squared mean force. So a row's Lambda A / d^2 becomes
        Lambda_row A_plate / d^2 times G = sum P g df (A_plate / A) / sum P df,
        G = 1 for uncorrelated forcing; with ``band``, over the band (weighted as
        :func:`basalseis.regimes.table.band_metrics` weighs it). The gain
        scales Lambda only: f_mean is compared as it is (the gain is one value
        per half-decade). Rows without a model are left out of the Lambda
        trend (a note says how many). A footprint larger than the row's plate
        issues ``CoherenceExtrapolationWarning``.
    level : float
        Probability of the credible interval, in (0, 1); default 0.68.
    max_interval : float
        Longest credible set (decades of I) still counted as decided; default
        0.5 (half a regime's width).
    uncertainty : array_like, shape (..., 2), optional
        Sampling errors of the observation's own log10 Lambda and log10
        f_mean (decades; last axis (Lambda, f_mean), the rest broadcast
        against the observations), from the record's finite length. The
        table's scatter already holds its rows' own sampling errors over the
        band (their records are short too), so only the excess variance
        max(sigma_obs^2 - sigma_rows^2, 0) is added, sigma_rows^2 the rows'
        (:func:`basalseis.regimes.table.band_metrics`) averaged with the
        trend's scatter kernel. Default 0: a record at least as long as the
        table's. :func:`from_trace` passes its band metrics' errors.

    Returns
    -------
    RegimeEstimate
        Broadcast over the observations and grain parameters.

    Raises
    ------
    TypeError
        No diameter, or neither metric.
    ValueError
        A diameter, density or stiffness outside its physical range (the
        message says which unit is expected), a DataArray in other units, a
        band outside the table's spectra, or a ``scene`` the table holds
        fewer than two rows of.

    Examples
    --------
    >>> est = basalseis.infer_regime(fluctuation=0.02, mean_frequency=300.0, diameter=0.005)  # doctest: +SKIP
    >>> est.inertial_number, est.interval, est.regime                                       # doctest: +SKIP

    References
    ----------
    .. [1] Zrelak, Breard & Dufek, *JGR: Earth Surface*, Figs. Lambda_I, F_TIME(e), PHSSPC.
    """
    if diameter is None:
        raise TypeError("infer_regime needs diameter= (grain diameter in m, e.g. 0.005 for 5 mm grains): "
                        "tau_p and the size-dependent Lambda band depend on it")
    if fluctuation is None and mean_frequency is None:
        raise TypeError("infer_regime needs fluctuation= (Lambda), mean_frequency= (Hz) or both")
    d = _parameter(diameter, "diameter", "m", 1e-6, 1.0, "diameters are in metres (5 mm is 0.005)")
    rho = _parameter(density, "density", "kg m-3", 100.0, 3.0e4,
                     "densities are in kg/m^3 (glass is 2500, not 2.5 g/cm^3)")
    k = SEED_STIFFNESS_MODULUS * d if kn is None else _parameter(kn, "kn", "N m-1", 1e-3, 1e15,
                                                                 "stiffnesses are in N/m")
    if not 0.0 < float(level) < 1.0:
        raise ValueError(f"level must lie in (0, 1); got {level!r}")
    band = _check_band(band)
    tab = regime_table.scene_rows(regime_table.load_table(table), scene, fluid)
    grains = float(tab.attrs["plate_grains"])
    a = None if footprint_area is None else _parameter(footprint_area, "footprint_area", "m2", 1e-12, 1e12, "areas are in m^2")
    nan = np.float64(np.nan)
    lam = nan if fluctuation is None else _quantity(fluctuation, "fluctuation", "1", ("1", "", "dimensionless"))
    fm = nan if mean_frequency is None else _quantity(mean_frequency, "mean_frequency", "Hz", ("Hz", "s-1"))
    if a is None:
        a = grains * d**2
    if upscaling not in ("uncorrelated", "coherence"):
        raise ValueError(f"upscaling must be 'uncorrelated' or 'coherence'; got {upscaling!r}")
    if upscaling == "coherence":
        if "coherence_plate" not in tab:
            raise ValueError("upscaling='coherence' needs a table with a coherence model per row: "
                             "regimes.table.build_table(runs, coherence=True) from runs with force tiles; "
                             "the shipped table has none")
    try:
        sig = np.zeros(2) if uncertainty is None else np.asarray(uncertainty, dtype=np.float64)
    except (TypeError, ValueError):
        sig = np.full(1, np.nan)
    if sig.ndim == 0 or sig.shape[-1] != 2 or not np.all(np.isfinite(sig) & (sig >= 0)):
        raise ValueError(f"uncertainty must be (sigma of log10 Lambda, sigma of log10 f_mean), in decades, "
                         f">= 0 and finite; got {uncertainty!r}")
    shape = np.broadcast_shapes(np.shape(lam), np.shape(fm), d.shape, rho.shape, np.shape(k), np.shape(a),
                                sig.shape[:-1])
    lam, fm, d, rho, k, a = (np.broadcast_to(v, shape).ravel() for v in (lam, fm, d, rho, k, a))
    sig = np.broadcast_to(sig, shape + (2,)).reshape(-1, 2)
    tau = d * np.sqrt(rho * d / k)
    with np.errstate(invalid="ignore", divide="ignore"):
        obs_lam = np.where(lam > 0, np.log10(lam * a / d**2), np.nan)
        obs_f = np.where(fm > 0, np.log10(fm * tau), np.nan)
    n = lam.size
    best = np.full(n, np.nan)
    interval = np.full((n, 2), np.nan)
    prob = np.zeros((n, 4))
    flags = {key: np.zeros(n, bool) for key in ("outside_table", "ambiguous", "undecidable")}
    missing = ~(np.isfinite(obs_lam) | np.isfinite(obs_f))
    # a metric given but unusable (NaN or <= 0) while the other one is usable
    lost_lam = (fluctuation is not None) & ~np.isfinite(obs_lam) & np.isfinite(obs_f)
    lost_f = (mean_frequency is not None) & ~np.isfinite(obs_f) & np.isfinite(obs_lam)
    groups = [np.arange(n)] if band is None else [np.flatnonzero(tau == t) for t in np.unique(tau)]
    if upscaling == "coherence":  # the rows' Lambda depends on the footprint too
        groups = [g[a[g] == value] for g in groups for value in np.unique(a[g])]
    without_model = 0
    for idx in groups:
        idx = idx[~missing[idx]]
        if idx.size == 0:
            continue
        rows_x, rows_lam, rows_f, rows_err = _table_metrics(tab, band, None if band is None else tau[idx[0]])
        if upscaling == "coherence":
            gain = _coherence_gain(tab, float(a[idx[0]]), band, None if band is None else tau[idx[0]])
            without_model = int(np.sum(~np.isfinite(gain) & np.isfinite(rows_lam)))
            rows_lam = rows_lam + np.log10(gain)
        finite = np.isfinite(rows_x) & (np.isfinite(rows_lam) | np.isfinite(rows_f))
        if finite.sum() < 2:
            raise ValueError(f"band {band} Hz: fewer than two rows of the table cover it (in f tau_p, for "
                             f"tau_p = {tau[idx[0]]:.3g} s); choose a band inside the table's spectra")
        grid = np.linspace(rows_x[finite].min(), rows_x[finite].max(), GRID_POINTS)
        step = grid[1] - grid[0]
        ll, chi2_min, used = _posterior((obs_lam[idx], obs_f[idx]), rows_x, (rows_lam, rows_f), grid,
                                        (sig[idx, 0], sig[idx, 1]), rows_err)
        top = ll.max(axis=1, keepdims=True)
        lost = ~np.isfinite(top[:, 0])  # every grid point impossible: the trends do not reach here
        missing[idx[lost]] = True
        post = np.exp(ll - np.where(np.isfinite(top), top, 0.0))
        post[lost] = 1.0
        post /= post.sum(axis=1, keepdims=True)
        mode = post.argmax(axis=1)
        chosen, labels = _credible_set(post, float(level), step)
        pieces = labels.max(axis=1)
        # best estimate: the posterior median within the piece that holds the mode
        main = labels == labels[np.arange(idx.size), mode][:, None]
        cdf = np.cumsum(np.where(main, post, 0.0), axis=1)
        best[idx] = 10.0 ** grid[(cdf < 0.5 * cdf[:, -1:]).sum(axis=1)]
        first = chosen.argmax(axis=1)
        last = grid.size - 1 - chosen[:, ::-1].argmax(axis=1)
        interval[idx, 0] = 10.0 ** np.maximum(grid[first] - step / 2, grid[0])
        interval[idx, 1] = 10.0 ** np.minimum(grid[last] + step / 2, grid[-1])
        edges = np.log10(REGIME_BOUNDARIES)
        which = np.searchsorted(edges, grid, side="right")
        prob[idx] = np.stack([post[:, which == r].sum(axis=1) for r in range(4)], axis=1)
        limit = scipy.stats.chi2.isf(OUTSIDE_PROBABILITY, np.maximum(used, 1))
        touched = np.stack([(chosen & (which == r)[None, :]).any(axis=1) for r in range(4)], axis=1)
        undecidable = (chosen.sum(axis=1) * step > max_interval) | ((pieces > 1) & (touched.sum(axis=1) > 1))
        at_edge = (mode == 0) | (mode == grid.size - 1)
        flags["outside_table"][idx] = (chi2_min > limit) | (at_edge & ~undecidable)
        flags["ambiguous"][idx] = pieces > 1
        flags["undecidable"][idx] = undecidable
    best[missing], interval[missing], prob[missing] = np.nan, np.nan, 0.0
    for value in flags.values():
        value[missing] = False
    regime = np.where(missing, "unknown", regime_of(np.where(missing, 1.0, best)))
    notes = _notes(fluctuation is not None, mean_frequency is not None, flags, missing, band, max_interval)
    if upscaling == "coherence":
        notes += (("Lambda compared through each row's coherence model (upscaling='coherence')"
                   + (f"; {without_model} row(s) without a model left out of the Lambda trend."
                      if without_model else ".")),)
    lost_lam, lost_f = lost_lam & ~missing, lost_f & ~missing
    for lost, name, other in ((lost_lam, "Lambda", "f_mean"), (lost_f, "f_mean", "Lambda")):
        if lost.any():
            notes += (f"{int(lost.sum())} observation(s) had an unusable {name} (NaN or <= 0): inferred from "
                      f"{other} alone (flag partial).",)
    metrics = tuple(m for m, given in (("fluctuation", fluctuation), ("mean_frequency", mean_frequency))
                    if given is not None)
    lam_out = np.where(lam > 0, lam * a / (grains * d**2), np.nan)

    def shaped(v, extra=()):
        v = v.reshape(shape + extra)
        return v.item() if v.ndim == 0 else v

    return RegimeEstimate(
        inertial_number=shaped(best), interval=interval.reshape(shape + (2,)), regime=shaped(regime),
        regime_probability=prob.reshape(shape + (4,)),
        outside_table=shaped(flags["outside_table"]), ambiguous=shaped(flags["ambiguous"]),
        undecidable=shaped(flags["undecidable"]), missing=shaped(missing),
        fluctuation=shaped(lam_out), scaled_mean_frequency=shaped(np.where(fm > 0, fm * tau, np.nan)),
        band=band, particle_timescale=shaped(tau), metrics=metrics, notes=notes, scene=tab.attrs["scene"],
        partial=shaped(lost_lam | lost_f))


def _notes(has_lam, has_f, flags, missing, band, max_interval):
    notes = []
    if missing.any():
        notes.append(f"{int(missing.sum())} observation(s) had no usable metric (NaN or <= 0): I is NaN, "
                     f"regime 'unknown'.")
    if flags["outside_table"].any():
        notes.append(f"{int(flags['outside_table'].sum())} observation(s) lie outside the table (beyond 3 sigma "
                     f"of its trends, or at the edge of its range of I): the estimate is the table's nearest.")
    if flags["ambiguous"].any():
        hint = (" Lambda alone is not monotonic in I in this table; add mean_frequency (f_mean tau_p rises "
                "monotonically with I) to pick the branch." if has_lam and not has_f else "")
        notes.append(f"{int(flags['ambiguous'].sum())} observation(s) have several solutions in I.{hint}")
    if flags["undecidable"].any():
        where = "the seed's full band" if band is None else f"the band {band[0]:g}-{band[1]:g} Hz"
        notes.append(f"{int(flags['undecidable'].sum())} observation(s) cannot be decided: over {where} the "
                     f"table's metrics change too little with I, or fit several regimes; the 68 % set spans "
                     f"more than {max_interval:g} decade(s) of I or more than one regime.")
    return tuple(notes)


# --------------------------------------------------------------------------
# From a seismogram
# --------------------------------------------------------------------------
_MOTION_UNITS = {"M": "DISP", "M/S": "VEL", "M/S**2": "ACC", "M/S/S": "ACC"}


def _vertical(stream):
    from obspy import Stream, Trace

    if isinstance(stream, Trace):
        return stream
    if not isinstance(stream, Stream):
        raise TypeError(f"stream must be an obspy Stream or Trace; got {type(stream).__name__}")
    vertical = [tr for tr in stream if tr.stats.channel.endswith("Z")]
    if len(vertical) != 1:
        raise ValueError(f"stream must hold exactly one vertical (…Z) trace; it holds {len(vertical)} of "
                         f"{len(stream)}: select one with stream.select(component='Z')")
    return vertical[0]


def _response(trace, inventory):
    """The trace's ObsPy Response, with its ground-motion input checked."""
    from obspy import Inventory
    from obspy.core.inventory.response import Response

    if isinstance(inventory, Inventory):
        try:
            resp = inventory.get_response(trace.id, trace.stats.starttime)
        except Exception as exc:  # ObsPy raises a bare Exception when nothing matches
            raise ValueError(f"inventory has no response for {trace.id} at {trace.stats.starttime}: {exc}") from None
    elif isinstance(inventory, Response):
        resp = inventory
    elif inventory is None and "response" in trace.stats:
        resp = trace.stats.response
    else:
        raise TypeError("inventory must be an obspy Inventory (or Response) describing the trace's channel")
    _check_rates(trace, inventory, resp)
    sens = resp.instrument_sensitivity
    given = str(sens.input_units).upper()
    if given not in _MOTION_UNITS:
        raise ValueError(f"the response of {trace.id} takes {sens.input_units!r}; it must take ground motion "
                         f"in M, M/S or M/S**2 to be deconvolved to a force")
    info = trace.stats.get("basalseis")
    if info is not None and str(info.get("units", "")).upper() != str(sens.output_units).upper():
        raise ValueError(f"trace {trace.id} holds {info['units']!r} but the response outputs "
                         f"{sens.output_units!r}: pass the inventory made for this stream")
    return resp


def _check_rates(trace, inventory, resp):
    """The trace's sampling rate must be the channel's (and the response's last decimation's)."""
    from obspy import Inventory

    fs = float(trace.stats.sampling_rate)
    declared = []
    if isinstance(inventory, Inventory):
        net, sta, loc, cha = trace.id.split(".")
        for channel in (c for n in inventory.select(network=net, station=sta, location=loc, channel=cha,
                                                    time=trace.stats.starttime) for s in n for c in s):
            if channel.sample_rate:
                declared.append(("the inventory's channel", float(channel.sample_rate)))
    stages = [s for s in (resp.response_stages or []) if getattr(s, "decimation_input_sample_rate", None)]
    if stages:
        last = stages[-1]
        declared.append(("the response's last decimation stage",
                         float(last.decimation_input_sample_rate) / float(last.decimation_factor or 1)))
    for what, rate in declared:
        if abs(rate - fs) > 1e-6 * rate:
            raise ValueError(f"trace {trace.id} is sampled at {fs:g} Hz but {what} says {rate:g} Hz: a resampled "
                             f"trace needs the response of its new rate (or pass the trace as recorded)")


def from_trace(stream, inventory, green, footprint_area, diameter, band=None, *, kn=None, density=1050.0,
               normal_stress=None, table=None, scene="shear_cell", fluid=None, water_level=1e-3, window="hann",
               level=0.68, max_interval=0.5, upscaling="uncorrelated"):
    """Inertial number and regime of a flow from a seismogram.

    1. Deconvolve: with Y the windowed spectrum of the vertical trace and
       T(f) = H(f) G_y(f) the instrument (``inventory``, counts or V per m of
       ground displacement) times the path (``green``, m of vertical motion
       per N of plate-normal force), F = Y T* / (|T|^2 + lambda^2), lambda =
       ``water_level`` max|T| over the band (a stabilised deconvolution [3]_).
       Only the plate-normal force is recovered: its share of the vertical
       motion is taken to dominate.
    2. Scale back: the PSD of F on the footprint, times A_plate / footprint_area,
       A_plate = ``attrs["plate_grains"] * diameter^2`` the table's plate for
       these grains (forces uncorrelated in space, seed Eq. P_sc; where the
       estimate is I <= 0.26, where the plates measure correlated forcing, an
       :class:`~basalseis.analysis.upscale.UncorrelatedForcingWarning` says that this
       is an approximation and by how much it errs).
    3. Average it in the table's log bins and form f_mean over ``band`` and,
       with ``normal_stress``, Lambda over ``band`` (the mean force is
       normal_stress * A_plate: a seismometer does not see it).
    4. :func:`infer_regime` against the table's metrics over the same band,
       with the metrics' own sampling errors (a short record over a narrow
       band holds few independent spectral estimates;
       :func:`basalseis.regimes.table.band_metrics`) as ``uncertainty``.

    Parameters
    ----------
    stream : obspy.Stream or obspy.Trace
        Holds one vertical trace (channel ending in Z), in the response's
        output units (a raw trace) or ground motion with a unit response.
    inventory : obspy.Inventory or obspy.core.inventory.response.Response
        Its response, e.g. :func:`basalseis.seismic.inventory` of a synthetic stream.
    green : basalseis.seismic.green.Green
        Path from the flow to the station (m/N), e.g. ``RayleighGreen(distance=100.0)``.
    footprint_area : float
        Area (m^2) of the flow's bed the seismometer hears.
    diameter : float
        Grain diameter (m).
    band : (float, float), optional
        ``(fmin, fmax)`` (Hz): default from 2 / record length (and 0.5 Hz) to
        0.8 of the Nyquist frequency, the synthetic traces' anti-alias
        pass band; it must lie inside those limits.
    kn, density : float, optional
        As in :func:`infer_regime` (N/m; kg/m^3).
    normal_stress : float, optional
        Mean basal normal stress of the flow (Pa), rho g h cos(slope); with it
        Lambda over the band is used too.  It is the whole load on the bed:
        for a shear cell, the confining pressure *plus* the bed's weight per
        area (the table's Lambda is over the plate's own mean force; the
        small 5 mm cells' 310 Pa of grains on 2000 Pa, left out, would read
        Lambda 33 % high and I up to 1.4x high).
    table : xarray.Dataset, str or path, optional
        The regime table; default the shipped one.
    scene : str
        The table's flow configuration to compare with, as in
        :func:`infer_regime`; default ``"shear_cell"``.
    fluid : basalseis.Fluid, mapping or (float, float), optional
        The flow's interstitial fluid, as in :func:`infer_regime`; default
        None (dry).
    water_level : float
        lambda / max|T| in the band (dimensionless), > 0; default 1e-3 (60 dB).
    window : str
        Data window of the spectrum (:func:`scipy.signal.get_window`); default Hann.
    level, max_interval : float
        As in :func:`infer_regime`.
    upscaling : {"uncorrelated", "coherence"}
        As in :func:`infer_regime`: ``"coherence"`` compares the band's Lambda
        through each row's coherence model instead of step 2's P_sc (the
        recovered PSD in ``psd`` is still the footprint's times A_plate /
        footprint_area); f_mean does not depend on it.

    Returns
    -------
    RegimeEstimate
        Scalar, with ``psd`` the recovered force PSD (N^2/Hz, on A_plate).
        ``undecidable`` says the band holds too little information to decide.

    Raises
    ------
    ValueError
        A stream without exactly one vertical trace, a trace with gaps (NaN),
        a response that does not take ground motion or does not match the
        trace's units, a non-positive area, or a band outside the trace's
        usable band.
    TypeError
        ``green`` without a ``transfer(frequency, motion)`` method.
    """
    from ..seismic import response as _resp
    from ..seismic.synthesis import _check_green

    trace = _vertical(stream)
    resp = _response(trace, inventory)
    _check_green(green)
    footprint = float(_parameter(footprint_area, "footprint_area", "m2", 1e-12, 1e12, "areas are in m^2"))
    d = float(_parameter(diameter, "diameter", "m", 1e-6, 1.0, "diameters are in metres (5 mm is 0.005)"))
    if not (isinstance(water_level, numbers.Real) and 0 < water_level < 1):
        raise ValueError(f"water_level must lie in (0, 1); got {water_level!r}")
    tab = regime_table.load_table(table)
    y = np.asarray(trace.data, dtype=np.float64)
    if y.size < 16 or not np.all(np.isfinite(y)):
        raise ValueError(f"trace {trace.id} must hold at least 16 finite samples; it has {y.size}, "
                         f"{int(np.sum(~np.isfinite(y)))} of them NaN or infinite (fill or cut the gaps)")
    y = y - y.mean()
    fs = float(trace.stats.sampling_rate)
    n = y.size
    usable = (max(2.0 * fs / n, 0.5), 0.8 * fs / 2)
    band = usable if band is None else _check_band(band)
    if band[0] < usable[0] * (1 - 1e-9) or band[1] > usable[1] * (1 + 1e-9):
        raise ValueError(f"band {band} Hz must lie inside the trace's usable band {usable[0]:.3g}-{usable[1]:.3g} "
                         f"Hz (2 / record length to 0.8 Nyquist)")
    w = scipy.signal.get_window(window, n)
    f = np.arange(n // 2 + 1) * fs / n
    spectrum = scipy.fft.rfft(w * y)
    transfer = np.zeros(f.size, dtype=np.complex128)
    positive = f > 0
    transfer[positive] = (_resp.evaluate(resp, f[positive], "DISP")
                          * np.asarray(green.transfer(f[positive], motion="Z"))[1])
    in_band = (f >= band[0]) & (f <= band[1])
    floor = (water_level * np.abs(transfer[in_band]).max()) ** 2
    force = spectrum * np.conj(transfer) / (np.abs(transfer) ** 2 + floor)
    power = 2.0 * np.abs(force) ** 2 / (fs * float(np.dot(w, w)))
    power[0] = 0.0
    plate = float(tab.attrs["plate_grains"]) * d**2
    power *= plate / footprint
    low, up = tab["frequency_lower"].values, tab["frequency_upper"].values
    k0 = int(round(np.log10(low[0]) * int(tab.attrs["bins_per_decade"])))
    binned, bandwidth, centre, root = regime_table._bin_psd(f, power, k0, low.size,
                                                            int(tab.attrs["bins_per_decade"]))
    mean_force = plate * float(_parameter(normal_stress, "normal_stress", "Pa", 1e-3, 1e12, "stresses are in Pa")) \
        if normal_stress is not None else 1.0
    row = xr.Dataset({"psd": (("run", "frequency"), binned[None] / mean_force**2),
                      "psd_bandwidth": (("run", "frequency"), bandwidth[None]),
                      "psd_frequency": (("run", "frequency"), centre[None]),
                      "amplitude": (("run", "frequency"), root[None] / mean_force),
                      "particle_timescale": ("run", [1.0]), "record_duration": ("run", [n / fs]),
                      "window_variance": ("run", [regime_table.window_variance(w)])},
                     coords={"frequency": tab["frequency"], "frequency_lower": tab["frequency_lower"],
                             "frequency_upper": tab["frequency_upper"], "run": ["trace"]})
    metrics = regime_table.band_metrics(row, band)
    errors = np.nan_to_num([float(metrics["fluctuation_error"][0]), float(metrics["mean_frequency_error"][0])],
                           nan=0.0, posinf=0.0)  # no power in the band: the metric is NaN, flagged missing
    # Lambda of the plate-scaled PSD is the footprint's Lambda times footprint / plate, which
    # upscaling="coherence" compares at the footprint itself
    lam = float(metrics["fluctuation"][0]) if normal_stress is not None else None
    coherent = upscaling == "coherence"
    estimate = infer_regime(
        fluctuation=lam * plate / footprint if coherent and lam is not None else lam,
        mean_frequency=float(metrics["mean_frequency"][0]), diameter=d, kn=kn, density=density, band=band,
        table=tab, scene=scene, fluid=fluid, level=level, max_interval=max_interval, uncertainty=errors,
        footprint_area=footprint if coherent else None, upscaling=upscaling)
    if coherent:  # P_sc not used: no warning, the status as scale_psd(method="coherence") records it
        assumption = upscale.assumption_status(estimate.inertial_number if np.isfinite(estimate.inertial_number)
                                               else None)
    else:
        assumption = upscale.forcing_assumption(estimate.inertial_number if np.isfinite(estimate.inertial_number)
                                                else None, stacklevel=2)
    keep = (up > band[0]) & (low < band[1]) & (bandwidth > 0)
    psd = xr.DataArray(binned[keep], dims="frequency", coords={"frequency": tab["frequency"].values[keep]},
                       name="force_psd", attrs={"units": spectra.PSD_UNITS, "long_name": (
                           f"recovered basal normal force PSD on the table's plate ({plate:.3g} m2)"),
                           "band": np.array(band), "footprint_area": footprint,
                           "uncorrelated_forcing_assumption": assumption})
    notes = list(estimate.notes)
    weak = np.abs(transfer[in_band]) ** 2 < floor
    if weak.mean() > 0.1:
        notes.append(f"the water level limits the deconvolution over {100 * weak.mean():.0f} % of the band: "
                     f"the instrument and path hardly pass it; the force there is underestimated.")
    if assumption == "violated" and not coherent:
        notes.append(f"At I <= {upscale.CORRELATED_UP_TO_INERTIAL_NUMBER} basal forces are correlated in space "
                     "(measured on every plate up to that I; the seed: below 0.1), so scaling the footprint's PSD "
                     "to the plate by area is an approximation (an UncorrelatedForcingWarning was issued, with "
                     "the measured error).")
    if normal_stress is None:
        notes.append("Lambda not used: a seismometer does not see the mean force; give normal_stress (Pa).")
    if estimate.undecidable:
        notes.append(f"The band {band[0]:g}-{band[1]:g} Hz holds too little information to decide the regime: "
                     f"the spectrum's shape there is nearly the same across the table's inertial numbers.")
    return dataclasses.replace(estimate, psd=psd, notes=tuple(notes))
