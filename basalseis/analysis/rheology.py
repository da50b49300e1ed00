"""Coarse-grained rheology of a DEM run: bed averages, mu(I), Theta, scaling numbers.

The seed relates its basal forces to the flow state through coarse-grained
(CG) fields (seed: Methods, Scaling, Granular Rheology; Figs. RHEO, THETA,
WALL_mu, FORCE_CHAINS, SIGMA_SIGMA).  This module computes them the way
Weinhart et al. (2012, 2013) do, for the seed's geometries: periodic in x and
z, so every field is a *slab average* over the box's x--z cross-section
``A = Lx Lz`` and a smooth function of the plate-normal coordinate y.

The profiles themselves (kernel, fields, one snapshot of a running system)
are computed by :mod:`basalseis.dem.coarse_grain`; this module turns a run's
snapshots into the flow state.

Bed averages and time averages
------------------------------
Per snapshot, fields are averaged over the bulk ``[bottom + L, top - L]``:
the stresses and Phi by volume, the temperature by mass
(``<rho T_a> / <rho>``), the shear rate is the least-squares slope of
V_x(y) there.  Snapshots are averaged in time and the derived quantities are
formed from the averages: ``mu = |sigma_xy| / P_s`` (seed Eq. FRICT),
``I = gamma_dot d / sqrt(P_s / rho_s)`` (Eq. I; d the material's diameter,
or the mean one given to :func:`rheology`), ``Theta = rho_s T / P_s``,
``T_x / T_y``, ``|sigma_k^D| / |sigma^D|`` (Frobenius norms of the
deviators, Fig. SIGMA_SIGMA; sigma_k there is taken about each grain's own
CG velocity V(y_i), diagonal ``rho T_a``, so the kernel-width term
``rho gamma_dot^2 s^2`` of Weinhart's sigma_k,xx, which grows as I^2 and
with s, is not in it, so the ratio does not depend on the kernel width;
docs/rheology.md, "Seed quirks, decided", and docs/validation/rheology.md)
and the mean coordination number Z.  ``P_s`` is
``sigma_yy``, the normal stress on planes of constant y, as in da Cruz et
al. (2005) and GDR MiDi (2004): in a shear cell it is the stress the plates
carry.  The standard error of each is the scatter of the same quantity
formed from ``blocks`` contiguous blocks of snapshots, over sqrt(blocks)
(block averaging, Flyvbjerg & Petersen 1989): blocks must be longer than
the flow's correlation time (a fraction of a unit of shear strain).

Dimensionless numbers (seed Table 1, Scaling): I (Eq. I), the Savage number
``N_Sav = rho_s gamma_dot^2 d^2 / P_s = I^2`` (the seed prints a square
root; its text and Iverson 1997 make it a stress ratio, I^2), and with a
fluid of viscosity eta_f: ``I_v = eta_f gamma_dot / P_s`` (Eq.
viscous_inert), ``St = gamma_dot d^2 rho_s / eta_f`` (Eq. St),
``I_m = (alpha I_v + I^2)^(1/2)`` (Eq. modI, Amarsid et al. 2017) and the
Bagnold number ``N_Bag = Phi / (1 - Phi) St`` (Iverson 1997; the seed's
first expression has a stray gamma_dot in its denominator).

Wall quantities (seed Eqs. MU_W, WALLGT): ``mu_w = <F_x> / <F_y>`` of the
force plate, ``Theta_w = rho_s T_w / P_w`` with ``T_w`` the isotropic wall
granular temperature and ``P_w = <F_y> / A``, and ``mu_w / Theta_w``
(the scaling Kim & Kamrin 2020 propose, on wall quantities as in Fig.
WALL_mu b).

References
----------
.. [1] Weinhart, T., Thornton, A. R., Luding, S., & Bokhove, O. (2012). From
   discrete particles to continuum fields near a boundary. *Granular Matter*
   14, 289-294.
.. [2] Weinhart, T., Hartkamp, R., Thornton, A. R., & Luding, S. (2013).
   Coarse-grained local and objective continuum description of
   three-dimensional granular flows down an inclined surface. *Phys. Fluids*
   25, 070605.
.. [3] GDR MiDi (2004). On dense granular flows. *Eur. Phys. J. E* 14, 341-365.
.. [4] da Cruz, F., Emam, S., Prochnow, M., Roux, J.-N., & Chevoir, F. (2005).
   Rheophysics of dense granular materials: discrete simulation of plane
   shear flows. *Phys. Rev. E* 72, 021309.
.. [5] Kim, S., & Kamrin, K. (2020). Power-law scaling in granular rheology
   across flow geometries. *Phys. Rev. Lett.* 125, 088002.
.. [6] Lucy, L. B. (1977). A numerical approach to the testing of the fission
   hypothesis. *Astron. J.* 82, 1013-1024.
.. [7] Flyvbjerg, H., & Petersen, H. G. (1989). Error estimates on averages of
   correlated data. *J. Chem. Phys.* 91, 461-466.
.. [8] Amarsid, L., Delenne, J.-Y., Mutabaruka, P., Monerie, Y., Perales, F., &
   Radjai, F. (2017). Viscoinertial regime of immersed granular flows.
   *Phys. Rev. E* 96, 012901.
.. [9] Iverson, R. M. (1997). The physics of debris flows. *Rev. Geophys.* 35,
   245-296.
.. [10] Zrelak, Breard & Dufek, *Basal force fluctuations and granular rheology*,
   JGR Earth Surface (the seed): Scaling, Granular Rheology, Table 1.
"""
from __future__ import annotations

import math
import os

import numpy as np
import xarray as xr

from ..dem.coarse_grain import (CoarseGraining, _plate_groups, snapshot, snapshot_coords,
                                snapshots_dataset)
from ..dem.fluid import dimensionless_numbers

__all__ = ["rheology", "block_average", "dimensionless_numbers", "CoarseGraining"]


# --------------------------------------------------------------------------
# Averages
# --------------------------------------------------------------------------
def block_average(series, blocks=10):
    """Mean and block-averaged standard error of a series (first axis: time).

    Parameters
    ----------
    series : array_like (N, ...)
        Samples in time order.
    blocks : int
        Number of contiguous blocks, >= 2 (fewer if N is smaller).

    Returns
    -------
    mean, stderr : numpy.ndarray
        The mean over all samples and ``std(block means, ddof=1) /
        sqrt(n_blocks)``; NaN with fewer than two samples (Flyvbjerg &
        Petersen 1989).
    """
    x = np.asarray(series, dtype=float)
    mean = x.mean(axis=0)
    nb = min(int(blocks), x.shape[0])
    if nb < 2:
        return mean, np.full_like(mean, np.nan)
    means = np.array([b.mean(axis=0) for b in np.array_split(x, nb)])
    return mean, means.std(axis=0, ddof=1) / math.sqrt(nb)




def _bulk_series(snaps, density, layer):
    """Per-snapshot bulk averages: dict of arrays (n_snap, ...)."""
    y = snaps["y"].values
    rho = snaps["cg_density"].values
    mom = snaps["cg_momentum"].values
    sk = snaps["cg_kinetic_stress"].values
    sc = snaps["cg_contact_stress"].values
    num = snaps["cg_number_density"].values
    coord = snaps["cg_contact_density"].values
    bottom = snaps["cg_bottom"].values
    top = snaps["cg_top"].values
    n = rho.shape[0]
    fluct = snaps["cg_fluctuation"].values
    out = {key: [] for key in ("stress", "kinetic", "fluct", "density", "shear_rate", "number",
                               "contacts")}
    for k in range(n):
        mask = (y >= bottom[k] + layer) & (y <= top[k] - layer)
        if mask.sum() < 2:
            raise ValueError(f"boundary_layer ({layer:g} m) leaves no bulk between the plates "
                             f"({bottom[k]:g} m to {top[k]:g} m) at snapshot {k}")
        r = rho[k, mask]
        vx = mom[k, mask, 0] / np.where(r > 0, r, np.nan)
        yy = y[mask]
        good = np.isfinite(vx)
        slope = np.polyfit(yy[good], vx[good], 1)[0] if good.sum() >= 2 else np.nan
        out["stress"].append((sk[k, mask] + sc[k, mask]).mean(axis=0))
        out["kinetic"].append(sk[k, mask].mean(axis=0))
        out["fluct"].append(fluct[k, mask].mean(axis=0))
        out["density"].append(r.mean())
        out["shear_rate"].append(slope)
        out["number"].append(num[k, mask].mean())
        out["contacts"].append(coord[k, mask].mean())
    return {key: np.array(value) for key, value in out.items()}


def _deviator_norm(t):
    dev = t - np.trace(t) / 3.0 * np.eye(3)
    return float(np.sqrt(np.sum(dev * dev)))


def _derive(m, diameter, density, fluid_viscosity, alpha):
    """Bed quantities from (time-)averaged bulk means ``m``."""
    stress, kinetic = m["stress"], m["kinetic"]
    pressure = stress[1, 1]
    shear = stress[0, 1]
    rho = m["density"]
    temps = m["fluct"] / rho
    temp = temps.mean()
    # the kinetic stress about each grain's own CG velocity, V(y_i): its diagonal
    # is rho T_a (m["fluct"]); Weinhart's about V(y) adds rho gamma_dot^2 s^2 to
    # xx, a kernel-width term, so the kinetic share is taken without it
    own = kinetic.copy()
    own[np.diag_indices(3)] = m["fluct"]
    out = {
        "bed_shear_stress": shear,
        "bed_pressure": pressure,
        "bed_mean_stress": np.trace(stress) / 3.0,
        "bed_shear_rate": m["shear_rate"],
        "bed_solid_fraction": rho / density,
        "bed_granular_temperature": temp,
        "bed_granular_temperature_x": temps[0],
        "bed_granular_temperature_y": temps[1],
        "bed_granular_temperature_z": temps[2],
        "bed_coordination_number": m["contacts"] / m["number"],
        "effective_friction": abs(shear) / pressure,
        "dimensionless_temperature": density * temp / pressure,
        "temperature_anisotropy": temps[0] / temps[1],
        "kinetic_stress_ratio": _deviator_norm(own) / _deviator_norm(stress - kinetic + own),
    }
    out.update(dimensionless_numbers(m["shear_rate"], pressure, diameter, density,
                                     solid_fraction=rho / density,
                                     fluid_viscosity=fluid_viscosity, alpha=alpha))
    return out


def _wall_blocks(ds, density, blocks):
    """Wall quantities from a run's force and wall-kinematics records, blockwise."""
    area = float(ds.attrs["plate_area"])
    fx = ds["force_x"].values
    fy = ds["force_y"].values
    count = ds["wall_contacts"].values
    slip = np.nan_to_num(ds["wall_slip_velocity"].values) * count[:, None]
    square = np.nan_to_num(ds["wall_velocity_square"].values) * count[:, None]

    def derive(sl):
        mean_fy = fy[sl].mean()
        weight = count[sl].sum()
        if weight > 0:
            temp = (square[sl].sum(axis=0) / weight - (slip[sl].sum(axis=0) / weight) ** 2).mean()
        else:
            temp = np.nan
        mu_w = fx[sl].mean() / mean_fy
        theta_w = density * temp / (mean_fy / area)
        return {"wall_friction": mu_w, "wall_granular_temperature": temp,
                "wall_dimensionless_temperature": theta_w,
                "wall_friction_over_temperature": mu_w / theta_w}

    return _with_errors(derive, len(fx), blocks)


def _with_errors(derive, n, blocks):
    """``derive(slice)`` over all samples and over contiguous blocks -> (values, errors)."""
    total = derive(slice(0, n))
    nb = min(int(blocks), n)
    if nb < 2:
        return total, {key: np.nan for key in total}
    edges = np.linspace(0, n, nb + 1).round().astype(int)
    parts = [derive(slice(a, b)) for a, b in zip(edges[:-1], edges[1:])]
    errors = {key: float(np.std([p[key] for p in parts], ddof=1) / math.sqrt(nb))
              for key in total}
    return total, errors


def _wall_now(sim):
    """Wall quantities of the current instant of a system (no time average)."""
    plate, _ = _plate_groups(sim)
    nan = {"wall_friction": np.nan, "wall_granular_temperature": np.nan,
           "wall_dimensionless_temperature": np.nan, "wall_friction_over_temperature": np.nan}
    if plate.size == 0:
        return nan
    f = sim.plate_force
    con = sim.contacts()
    on = np.zeros(sim.n_particles, bool)
    on[plate] = True
    touching = np.unique(np.concatenate([con["j"][on[con["i"]]], con["i"][on[con["j"]]]]))
    touching = touching[~sim._fixed[touching]]
    area = float(sim.box[0] * sim.box[2])
    fy = -float(f[1])
    temp = float(sim._v[touching].var(axis=0).mean()) if touching.size > 1 else np.nan
    mu_w = float(f[0]) / fy if fy != 0 else np.nan
    theta_w = sim.material.density * temp / (fy / area) if fy != 0 else np.nan
    return {"wall_friction": mu_w, "wall_granular_temperature": temp,
            "wall_dimensionless_temperature": theta_w,
            "wall_friction_over_temperature": mu_w / theta_w}


#: Result variables: name -> (units, long_name).  Each scalar X has X_stderr.
RESULT_VARIABLES = {
    # profiles (dims y[, component[, component_j]])
    "density": ("kg m-3", "mass density of the grains"),
    "solid_fraction": ("1", "solid fraction Phi"),
    "velocity": ("m s-1", "mass-weighted mean velocity of the grains"),
    "kinetic_stress": ("Pa", "kinetic stress (compressive positive)"),
    "contact_stress": ("Pa", "contact stress (compressive positive)"),
    "stress": ("Pa", "total stress, kinetic plus contact (compressive positive)"),
    "granular_temperature": ("m2 s-2", "granular temperature component T_i"),
    "shear_rate": ("s-1", "shear rate dV_x/dy"),
    "coordination_number": ("1", "mean number of contacts per grain"),
    # bed averages
    "bed_shear_stress": ("Pa", "bed-averaged shear stress sigma_xy"),
    "bed_pressure": ("Pa", "bed-averaged solid pressure P_s = sigma_yy"),
    "bed_mean_stress": ("Pa", "bed-averaged mean stress trace(sigma)/3"),
    "bed_shear_rate": ("s-1", "bed shear rate (slope of the velocity profile)"),
    "bed_solid_fraction": ("1", "bed-averaged solid fraction Phi"),
    "bed_granular_temperature": ("m2 s-2", "bed-averaged granular temperature T"),
    "bed_granular_temperature_x": ("m2 s-2", "bed-averaged granular temperature T_x"),
    "bed_granular_temperature_y": ("m2 s-2", "bed-averaged granular temperature T_y"),
    "bed_granular_temperature_z": ("m2 s-2", "bed-averaged granular temperature T_z"),
    "bed_coordination_number": ("1", "bed-averaged coordination number Z"),
    "effective_friction": ("1", "effective friction mu = |sigma_xy| / P_s"),
    "dimensionless_temperature": ("1", "dimensionless granular temperature Theta = "
                                       "rho_s T / P_s"),
    "temperature_anisotropy": ("1", "granular temperature anisotropy T_x / T_y"),
    "kinetic_stress_ratio": ("1", "deviatoric kinetic over total stress |sigma_k^D| / "
                                  "|sigma^D|"),
    "inertial_number": ("1", "inertial number I"),
    "savage_number": ("1", "Savage number N_Sav"),
    "viscous_number": ("1", "viscous number I_v"),
    "stokes_number": ("1", "Stokes number St"),
    "modified_inertial_number": ("1", "modified inertial number I_m"),
    "bagnold_number": ("1", "Bagnold number N_Bag"),
    "wall_friction": ("1", "wall friction mu_w = <F_x> / <F_y>"),
    "wall_granular_temperature": ("m2 s-2", "wall granular temperature T_w"),
    "wall_dimensionless_temperature": ("1", "wall dimensionless temperature Theta_w = "
                                            "rho_s T_w / P_w"),
    "wall_friction_over_temperature": ("1", "mu_w / Theta_w"),
    "contact_force_pdf": ("1", "probability density of contact force / mean contact force"),
    "mean_contact_force": ("N", "mean contact force magnitude in the bulk"),
}


def _var(name, dims, data, suffix=""):
    units, long_name = RESULT_VARIABLES[name]
    if suffix:
        long_name = f"standard error of the {long_name}"
    return (dims, np.asarray(data, dtype=float), {"units": units, "long_name": long_name})


def _reduce(snaps, wall, wall_err, diameter, density, layer, blocks, fluid_viscosity, alpha,
            settings):
    """Profiles' time means, bed averages with errors, as one Dataset."""
    series = _bulk_series(snaps, density, layer)
    n = len(series["density"])

    def derive(sl):
        means = {key: value[sl].mean(axis=0) for key, value in series.items()}
        return _derive(means, diameter, density, fluid_viscosity, alpha)

    values, errors = _with_errors(derive, n, blocks)
    values.update(wall)
    errors.update(wall_err)
    # time-mean profiles
    rho = snaps["cg_density"].mean("cg_time").values
    safe = np.where(rho > 0, rho, np.nan)
    mom = snaps["cg_momentum"].mean("cg_time").values
    sk = snaps["cg_kinetic_stress"].mean("cg_time").values
    sc = snaps["cg_contact_stress"].mean("cg_time").values
    y = snaps["y"].values
    vel = mom / safe[:, None]
    temps = snaps["cg_fluctuation"].mean("cg_time").values / safe[:, None]
    num = snaps["cg_number_density"].mean("cg_time").values
    coord = snaps["cg_contact_density"].mean("cg_time").values
    shear_rate = np.gradient(vel[:, 0], y) if y.size > 1 else np.full(y.size, np.nan)
    counts = snaps["cg_force_histogram"].sum("cg_time").values
    total = float(snaps["cg_bulk_contacts"].sum())
    width = settings.force_max / settings.force_bins
    pdf = counts / (total * width) if total > 0 else np.full(counts.shape, np.nan)
    variables = {
        "density": _var("density", ("y",), rho),
        "solid_fraction": _var("solid_fraction", ("y",), rho / density),
        "velocity": _var("velocity", ("y", "component"), vel),
        "kinetic_stress": _var("kinetic_stress", ("y", "component", "component_j"), sk),
        "contact_stress": _var("contact_stress", ("y", "component", "component_j"), sc),
        "stress": _var("stress", ("y", "component", "component_j"), sk + sc),
        "granular_temperature": _var("granular_temperature", ("y", "component"), temps),
        "shear_rate": _var("shear_rate", ("y",), shear_rate),
        "coordination_number": _var("coordination_number", ("y",),
                                    coord / np.where(num > 0, num, np.nan)),
        "contact_force_pdf": _var("contact_force_pdf", ("force_bin",), pdf),
        "mean_contact_force": _var("mean_contact_force", (),
                                   np.nanmean(snaps["cg_mean_contact_force"].values)
                                   if n else np.nan),
    }
    for key, value in values.items():
        variables[key] = _var(key, (), value)
        variables[f"{key}_stderr"] = _var(key, (), errors[key], suffix="_stderr")
    for suffix in ("", "_stderr"):  # the old name of effective_friction, for one release
        dims, data, attrs = variables[f"effective_friction{suffix}"]
        variables[f"friction{suffix}"] = (dims, data, {**attrs, "deprecated": f"use effective_friction{suffix}"})
    coords = {key: value for key, value in snapshot_coords(y, settings).items()}
    coords["component"] = ("component", np.array(["x", "y", "z"]))
    attrs = {"grain_diameter": diameter, "density": density, "bulk_bottom": float(
        snaps["cg_bottom"].mean()) + layer, "bulk_top": float(snaps["cg_top"].mean()) - layer,
        "n_snapshots": int(n), "blocks": int(min(blocks, n)), "alpha": float(alpha)}
    if fluid_viscosity is not None:
        attrs["fluid_viscosity"] = float(fluid_viscosity)
    return xr.Dataset(variables, coords=coords, attrs=attrs)


def rheology(run, *, blocks=10, boundary_layer=None, settings=None, fluid_viscosity=None,
             alpha=1.0, diameter=None):
    """Coarse-grained rheology of a run: profiles, bed averages, Table 1 numbers.

    Parameters
    ----------
    run : xarray.Dataset, str, path or basalseis.dem.System
        A record of :func:`basalseis.simulate` made with ``rheology=True``
        (or its netCDF file): its snapshots are averaged in time, with
        block-averaged standard errors.  Or a running System: its current
        instant (no time average, errors NaN; wall quantities are
        instantaneous, ``T_w`` the velocity variance over the grains touching
        the plate).
    blocks : int
        Blocks for the standard errors (see :func:`block_average`).
    boundary_layer : float, optional
        Excluded thickness at each boundary [diameters]; default the one the
        snapshots were taken with (the force histogram always uses that one).
    settings : CoarseGraining, optional
        For a System: kernel and grid (default ``CoarseGraining()``).
    fluid_viscosity : float, optional
        Interstitial fluid viscosity eta_f [Pa s]; default the run's
        ``attrs["fluid_viscosity"]`` if any (dry runs: none, and I_v, St,
        I_m, N_Bag are not computed).
    alpha : float
        Constant of Eq. modI.
    diameter : float, optional
        Grain diameter d in I, St and N_Bag [m]; default the run's
        ``attrs["diameter"]`` (the material's).  Give the mean diameter of a
        polydisperse bed.  Widths and boundary layers stay in units of the
        material's diameter.

    Returns
    -------
    xarray.Dataset
        Time-mean profiles along ``y``: ``density``, ``solid_fraction``,
        ``velocity``, ``kinetic_stress``, ``contact_stress``, ``stress``,
        ``granular_temperature``, ``shear_rate``, ``coordination_number``;
        bed averages ``bed_*``, ``effective_friction`` (mu; ``friction`` too, its
        old name, for one release), ``inertial_number`` (I),
        ``dimensionless_temperature`` (Theta), ``temperature_anisotropy``,
        ``kinetic_stress_ratio``, ``savage_number`` (and the fluid numbers),
        wall quantities ``wall_friction``, ``wall_dimensionless_temperature``,
        ``wall_friction_over_temperature``, each with ``*_stderr``;
        ``contact_force_pdf`` over ``force_bin``.  Attributes name the bulk
        and the settings; a run's attributes are carried over.

    Examples
    --------
    >>> cell = basalseis.scenes.shear_cell(size=(8, 8), height=10, wall_velocity=2.0)
    >>> ds = basalseis.simulate(cell, duration=0.05, sampling_rate=20e3, rheology=True)
    >>> rh = basalseis.analysis.rheology.rheology(ds)                      # doctest: +SKIP
    >>> float(rh["effective_friction"]), float(rh["inertial_number"])  # doctest: +SKIP
    """
    from ..dem.system import System

    if isinstance(run, (str, os.PathLike)):
        with xr.open_dataset(run) as stored:
            run = stored.load()
    if isinstance(run, System):
        settings = CoarseGraining.coerce(settings)
        d, rho_s = float(run.material.diameter), float(run.material.density)
        snaps = snapshots_dataset([snapshot(run, settings)], [run.time], settings)
        wall = _wall_now(run)
        wall_err = {key: np.nan for key in wall}
        attrs = {}
    elif isinstance(run, xr.Dataset):
        if "cg_density" not in run:
            raise ValueError("run has no coarse-graining snapshots: simulate it with "
                             "rheology=True")
        settings = CoarseGraining.from_attrs(run.attrs)
        d, rho_s = float(run.attrs["diameter"]), float(run.attrs["density"])
        snaps = run
        if run.sizes.get("time", 0) > 0 and "force_x" in run:
            wall, wall_err = _wall_blocks(run, rho_s, blocks)
        else:
            wall = {key: np.nan for key in ("wall_friction", "wall_granular_temperature",
                                            "wall_dimensionless_temperature",
                                            "wall_friction_over_temperature")}
            wall_err = dict(wall)
        attrs = dict(run.attrs)
    else:
        raise TypeError(f"run must be a run Dataset, a netCDF path or a System, got "
                        f"{type(run).__name__}")
    if snaps.sizes["cg_time"] == 0:
        raise ValueError("run has no coarse-graining snapshots (cg_time is empty)")
    if isinstance(blocks, bool) or not isinstance(blocks, (int, np.integer)) or blocks < 1:
        raise ValueError(f"blocks must be an integer >= 1, got {blocks!r}")
    if boundary_layer is None:
        boundary_layer = settings.boundary_layer
    elif not (isinstance(boundary_layer, (int, float)) and boundary_layer >= 0):
        raise ValueError(f"boundary_layer must be a number >= 0 diameters, got "
                         f"{boundary_layer!r}")
    if fluid_viscosity is None and "fluid_viscosity" in attrs:
        fluid_viscosity = float(attrs["fluid_viscosity"])
    grain = d
    if diameter is not None:
        if not (isinstance(diameter, (int, float)) and math.isfinite(diameter) and diameter > 0):
            raise ValueError(f"diameter must be a finite length > 0 m, got {diameter!r}")
        grain = float(diameter)
    out = _reduce(snaps, wall, wall_err, grain, rho_s, float(boundary_layer) * d, blocks,
                  fluid_viscosity, alpha, settings)
    keep = {key: value for key, value in attrs.items() if key not in out.attrs}
    out.attrs = {"diameter": d, **keep, **out.attrs, **settings.to_attrs(),
                 "boundary_layer": float(boundary_layer),
                 "history": (str(attrs.get("history", "")) + "; basalseis.analysis.rheology.rheology()").lstrip("; ")}
    return out

