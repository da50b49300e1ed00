"""The interstitial fluid of submerged scenes, and its drag law.

``basalseis.Fluid(density=1000.0, viscosity=8.9e-4)`` on a shear cell
(``basalseis.scenes.shear_cell(..., fluid=...)``) couples a volume-averaged
liquid to the grains, as the seed does with MFiX (Methods: Eqs. FLUID,
EXCHANGE, FD, EXHCHANGE_PT2, GID, CD).  This module holds the user-facing
:class:`Fluid`, the drag law in plain NumPy (a twin of the compiled kernels
in :mod:`basalseis.dem.fluid_kernels`) and the closed forms the coupling is tested
against: the terminal velocity of one sphere and the hindered settling
velocity of a homogeneous suspension.

What is resolved and what is averaged
-------------------------------------
The shear cell is periodic in x and z and bounded in y, and its mean fields
depend on y only.  The fluid is therefore resolved in y on slabs of
``cell_size`` diameters (default 2) spanning the whole box, and averaged
over x and z (a one-dimensional two-fluid model; see
:mod:`basalseis.dem.fluid_kernels` for the equations and the kernel):

* streamwise and spanwise fluid velocities u_x(y), u_z(y) follow the
  horizontally averaged momentum equation (Eq. FLUID): viscous stress
  ``eps_f eta_f du/dy``, gravity, the interphase exchange (Eq. EXCHANGE) and
  the advection by the vertical flow;
* the vertical fluid velocity follows from continuity: both phases are
  incompressible and the bottom is impermeable, so the mixture's volume
  flux vanishes, ``eps_f u_y = -eps_s v_y,s``;
* the vertical pressure gradient follows from the vertical momentum balance
  of the fluid without its inertia (``dP/dy = rho_f g_y + D_y / eps_f``,
  with D_y the drag the grains exert on the fluid per unit volume): the
  hydrostatic gradient plus the pore-pressure gradient of the return flow.
  There is no mean pressure gradient along x or z (periodic, undriven).

Neglected: velocity fluctuations of the fluid within a slab (no sub-slab
turbulence or wakes), the fluid's vertical inertia, added mass and the
Basset history force (the seed neglects the last two as well), and
lubrication forces between grains.  This is sufficient for these scenes
because the seed's coupling is itself volume-averaged on cells of a few
diameters (fluid velocity fluctuations below the cell size are not resolved
in MFiX either), and in a cell periodic in x and z every cell-averaged field
depends on y alone; what the grains feel from the fluid is the drag on
their slip relative to the local mean flow, the buoyancy and the
pore-pressure gradient, which this reduction keeps.

Seed quirks (Eq. GID)
---------------------
The seed prints the Wen--Yu branch as ``0.75 C_D eps_f |dV| / d eps_f^-2.65``
and the Ergun branch's inertial term with ``eps_f``; the first lacks the
fluid density and the solid fraction (it is not a momentum-exchange
coefficient dimensionally) and neither reduces to the drag on one sphere.
We implement Gidaspow's law as published (Gidaspow 1994, Eqs. 5.45-5.46;
MFiX ``drag_gs``, which the seed ran)::

    eps_f <= 0.8 (Ergun):   beta = 150 eps_s^2 eta_f / (eps_f d^2) + 1.75 rho_f eps_s |w| / d
    eps_f >  0.8 (Wen-Yu):  beta = 0.75 C_D rho_f eps_s eps_f |w| / d * eps_f^-2.65

with ``Re = rho_f eps_f |w| d / eta_f`` and the Schiller--Naumann C_D of
Eq. CD (0.44 above Re = 1000).  The force on a grain of volume V_p is
``-V_p grad P + beta V_p / eps_s (u_f - v)`` (Eq. FD); in the dilute limit
it is the drag of one sphere, ``1/2 C_D rho_f (pi d^2 / 4) |w| w``.

The seed's Table 1 gives the fluid time step as ``dt_f = (2e-2) d``; we
read it as ``0.02 d`` seconds with d in metres (1e-4 s for 5 mm grains,
1e-5 s for 0.5 mm), rounded to a whole number of DEM steps.

References
----------
Gidaspow, D. (1994). *Multiphase Flow and Fluidization*. Academic Press.
Schiller, L. & Naumann, A. (1933). Z. Ver. Dtsch. Ing. 77, 318.
Syamlal, M., Rogers, W. & O'Brien, T. J. (1993). MFIX documentation,
theory guide. DOE/METC-94/1004.
Richardson, J. F. & Zaki, W. N. (1954). Trans. Inst. Chem. Eng. 32, 35.
"""
import math
import warnings
from dataclasses import dataclass

import numpy as np

from .. import checks
from .fluid_kernels import ERGUN_LIMIT, MIN_FLUID_FRACTION, NEWTON_REYNOLDS  # noqa: F401

__all__ = ["Fluid", "FLUIDS", "FLUID_STEP_PER_DIAMETER", "FloatingBedWarning", "drag_coefficient",
           "momentum_exchange", "terminal_velocity", "hindered_velocity", "buoyant_weight",
           "dimensionless_numbers", "ERGUN_LIMIT", "MIN_FLUID_FRACTION", "NEWTON_REYNOLDS"]

#: The seed's liquids (Methods): density [kg m^-3], viscosity [Pa s].
FLUIDS = {
    "water": {"density": 1000.0, "viscosity": 8.9e-4},
    "viscous": {"density": 1000.0, "viscosity": 1.0e-2},
}
#: Seed Table 1: dt_f = FLUID_STEP_PER_DIAMETER * d [s, d in m].
FLUID_STEP_PER_DIAMETER = 2e-2


class FloatingBedWarning(UserWarning):
    """The fluid is at least as dense as the grains: the bed will float or not settle."""


@dataclass(frozen=True)
class Fluid:
    """A Newtonian liquid filling the pores of a scene.

    Parameters
    ----------
    density : float
        rho_f [kg m^-3], > 0 (seed: 1000).
    viscosity : float
        Dynamic viscosity eta_f [Pa s], > 0 (seed: 8.9e-4, water, and 1e-2).
    cell_size : float
        Height of the fluid slabs [grain diameters], >= 1 (default 2: "a few
        diameters", fine enough to resolve the shear profile of a 10 d bed).
        Rounded so that a whole number of slabs fills the box.
    time_step : float, optional
        Fluid time step dt_f [s]; default the seed's ``0.02 d`` (Table 1).
        Rounded to a whole number of DEM steps (sub-cycling).

    Examples
    --------
    >>> water = Fluid(density=1000.0, viscosity=8.9e-4)
    >>> Fluid.preset("viscous").viscosity
    0.01
    """

    density: float = 1000.0
    viscosity: float = 8.9e-4
    cell_size: float = 2.0
    time_step: float = None

    def __post_init__(self):
        object.__setattr__(self, "density", checks.positive(self.density, "density", "kg/m^3"))
        object.__setattr__(self, "viscosity", checks.positive(self.viscosity, "viscosity", "Pa s"))
        size = checks.positive(self.cell_size, "cell_size", "diameters")
        if size < 1.0:
            raise ValueError(f"cell_size must be >= 1 diameter (a slab must hold grains), "
                             f"got {size!r}")
        object.__setattr__(self, "cell_size", size)
        if self.time_step is not None:
            object.__setattr__(self, "time_step", checks.positive(self.time_step, "time_step", "s"))

    @classmethod
    def preset(cls, name, **kwargs):
        """One of the seed's liquids: ``"water"`` (8.9e-4 Pa s) or ``"viscous"`` (1e-2 Pa s)."""
        if name not in FLUIDS:
            raise ValueError(f"name must be one of {sorted(FLUIDS)}, got {name!r}")
        return cls(**{**FLUIDS[name], **kwargs})

    def fluid_time_step(self, diameter):
        """dt_f [s]: ``time_step`` or the seed's ``0.02 d`` (d in m)."""
        if self.time_step is not None:
            return self.time_step
        return FLUID_STEP_PER_DIAMETER * diameter

    def check_grains(self, particle_density, stacklevel=2):
        """Warn (:class:`FloatingBedWarning`) when the fluid is not lighter than the grains."""
        if self.density >= particle_density:
            warnings.warn(
                f"fluid density {self.density:g} kg/m^3 is not below the grain density "
                f"{particle_density:g} kg/m^3: the grains have no buoyant weight, the bed "
                f"floats or never settles, and the plate carries only the confining load",
                FloatingBedWarning, stacklevel=stacklevel + 1)

    def to_dict(self):
        """Parameters as plain data."""
        return {"density": self.density, "viscosity": self.viscosity,
                "cell_size": self.cell_size, "time_step": self.time_step}

    def dimensionless_numbers(self, shear_rate, pressure, diameter, density,
                              solid_fraction=None, alpha=1.0):
        """St, I_v, I_m and N_Bag of the seed (Eqs. St, viscous_inert, modI; N_Bag).

        See :func:`dimensionless_numbers` (below); ``shear_rate``
        [s^-1], ``pressure`` [Pa], ``diameter`` [m], ``density`` the grains'
        [kg m^-3], ``alpha`` the constant of Eq. modI.
        """
        return dimensionless_numbers(shear_rate, pressure, diameter, density,
                                     solid_fraction=solid_fraction,
                                     fluid_viscosity=self.viscosity, alpha=alpha)


# --------------------------------------------------------------------------
# The drag law (NumPy twin of basalseis.dem.fluid_kernels.exchange_per_solid)
# --------------------------------------------------------------------------
def drag_coefficient(reynolds):
    """Schiller--Naumann drag coefficient of a sphere (seed Eq. CD).

    ``C_D = 24/Re (1 + 0.15 Re^0.687)`` for Re < 1000, else 0.44.

    Parameters
    ----------
    reynolds : float or array
        Particle Reynolds number (> 0).

    Returns
    -------
    float or numpy.ndarray
    """
    re = np.asarray(reynolds, dtype=float)
    with np.errstate(divide="ignore"):
        cd = np.where(re < NEWTON_REYNOLDS, 24.0 / re * (1.0 + 0.15 * re**0.687), 0.44)
    return cd if cd.ndim else float(cd)


def momentum_exchange(fluid_fraction, slip, diameter, fluid):
    """Gidaspow's momentum-exchange coefficient beta (seed Eq. GID, as published).

    Parameters
    ----------
    fluid_fraction : float or array
        eps_f, in (0, 1].
    slip : float or array
        |u_f - v|, the fluid velocity relative to the grain [m s^-1], >= 0.
    diameter : float
        Grain diameter d [m].
    fluid : Fluid

    Returns
    -------
    float or numpy.ndarray
        beta [kg m^-3 s^-1]; the drag on one grain of volume V_p is
        ``beta V_p / eps_s (u_f - v)`` (Eq. FD).
    """
    ef = np.asarray(fluid_fraction, dtype=float)
    w = np.abs(np.asarray(slip, dtype=float))
    es = 1.0 - ef
    rho, eta, d = fluid.density, fluid.viscosity, diameter
    ergun = 150.0 * es**2 * eta / (ef * d**2) + 1.75 * rho * es * w / d
    re = np.maximum(rho * ef * w * d / eta, 1e-300)
    wen_yu = 0.75 * drag_coefficient(re) * rho * es * ef * w / d * ef**-2.65
    # Stokes limit of Wen-Yu at w = 0 (C_D w -> 24 eta / (rho eps_f d))
    stokes = 18.0 * eta * es / d**2 * ef**-2.65
    wen_yu = np.where(w > 0, wen_yu, stokes)
    beta = np.where(ef <= ERGUN_LIMIT, ergun, wen_yu)
    return beta if beta.ndim else float(beta)


def _settling_slip(rhs, fluid_fraction, diameter, fluid):
    """Slip w > 0 with ``beta(w) w / (eps_s eps_f) = rhs`` [m s^-1]."""
    from scipy.optimize import brentq

    ef = fluid_fraction
    es = 1.0 - ef

    def balance(w):
        return momentum_exchange(ef, w, diameter, fluid) * w / (es * ef) - rhs

    hi = 1e-3
    while balance(hi) < 0:
        hi *= 2.0
        if hi > 1e4:
            raise ValueError("no settling velocity below 1e4 m/s")
    return brentq(balance, 0.0, hi, xtol=1e-14, rtol=1e-13)


def terminal_velocity(diameter, particle_density, fluid, gravity=9.81):
    """Terminal settling speed of one sphere in unbounded fluid [m s^-1].

    Solves ``1/2 C_D(Re) rho_f (pi d^2/4) w^2 = (rho_p - rho_f) g pi d^3/6``
    with the Schiller--Naumann C_D (seed Eq. CD), the dilute limit of
    Gidaspow's law.  For Re << 1 it is Stokes' ``(rho_p - rho_f) g d^2 /
    (18 eta_f)``.

    Parameters
    ----------
    diameter : float
        d [m].
    particle_density : float
        rho_p [kg m^-3], > fluid density.
    fluid : Fluid
    gravity : float
        g [m s^-2].
    """
    from scipy.optimize import brentq

    drho = particle_density - fluid.density
    if drho <= 0:
        raise ValueError(f"particle_density ({particle_density} kg/m^3) must exceed the fluid "
                         f"density ({fluid.density} kg/m^3) for the sphere to settle")
    rho, eta, d = fluid.density, fluid.viscosity, diameter

    def balance(w):
        re = rho * w * d / eta
        return 0.75 * drag_coefficient(re) * rho * w * w / d - drho * gravity

    hi = drho * gravity * d * d / (18.0 * eta) * 2.0
    return brentq(balance, 1e-300, hi, xtol=1e-15, rtol=1e-13)


def hindered_velocity(solid_fraction, diameter, particle_density, fluid, gravity=9.81):
    """Settling speed of a homogeneous suspension over an impermeable floor [m s^-1].

    With the fluid's vertical inertia neglected and zero net volume flux
    (``eps_f u_f + eps_s v = 0``), a grain's weight minus buoyancy is
    carried by the drag and by the pore-pressure gradient of the return
    flow, ``beta(w) w = eps_s eps_f (rho_p - rho_f) g`` for the slip
    ``w = u_f - v``; the grains then sink at ``eps_f w`` (Gidaspow's law,
    seed Eq. GID; in the Wen--Yu branch at low Re this is a Richardson--Zaki
    law ``v_t eps_f^n`` with n = 4.65, the slip's 3.65 plus one for the
    return flow).

    Parameters
    ----------
    solid_fraction : float
        eps_s, in (0, 0.8).
    diameter, particle_density, fluid, gravity
        As for :func:`terminal_velocity`.

    Returns
    -------
    float
        The grains' mean sinking speed (positive) [m s^-1].
    """
    es = float(solid_fraction)
    if not 0.0 < es < 1.0 - MIN_FLUID_FRACTION:
        raise ValueError(f"solid_fraction must be in (0, {1 - MIN_FLUID_FRACTION}), got {es!r}")
    drho = particle_density - fluid.density
    if drho <= 0:
        raise ValueError("particle_density must exceed the fluid density")
    ef = 1.0 - es
    slip = _settling_slip(drho * gravity, ef, diameter, fluid)
    return ef * slip


def buoyant_weight(volume, particle_density, fluid, gravity=9.81):
    """Weight minus buoyancy of grains of total ``volume`` [m^3]: ``(rho_p - rho_f) g V`` [N]."""
    return (particle_density - fluid.density) * gravity * volume


# --------------------------------------------------------------------------
# The seed's dimensionless numbers
# --------------------------------------------------------------------------
def dimensionless_numbers(shear_rate, pressure, diameter, density, solid_fraction=None,
                          fluid_viscosity=None, alpha=1.0):
    """Table 1 numbers of the seed.

    Parameters
    ----------
    shear_rate : float
        Shear rate gamma_dot [s^-1] (its magnitude is used).
    pressure : float
        Solid pressure P_s [Pa], > 0.
    diameter : float
        Grain diameter d [m].
    density : float
        Solid density rho_s [kg m^-3].
    solid_fraction : float, optional
        Phi, for the Bagnold number.
    fluid_viscosity : float, optional
        Interstitial fluid viscosity eta_f [Pa s]; without it only I and
        N_Sav are returned.
    alpha : float
        Fitting constant of Eq. modI (order one, Amarsid et al. 2017).

    Returns
    -------
    dict
        ``inertial_number`` (Eq. I), ``savage_number`` (I^2); with a fluid
        also ``viscous_number`` (Eq. viscous_inert), ``stokes_number``
        (Eq. St), ``modified_inertial_number`` (Eq. modI) and
        ``bagnold_number`` (Iverson 1997).
    """
    rate = abs(shear_rate)
    inertial = rate * diameter / math.sqrt(pressure / density) if pressure > 0 else math.nan
    out = {"inertial_number": inertial, "savage_number": inertial**2}
    if fluid_viscosity is not None:
        viscous = fluid_viscosity * rate / pressure
        stokes = rate * diameter**2 * density / fluid_viscosity
        out["viscous_number"] = viscous
        out["stokes_number"] = stokes
        out["modified_inertial_number"] = math.sqrt(alpha * viscous + inertial**2)
        if solid_fraction is not None:
            out["bagnold_number"] = solid_fraction / (1.0 - solid_fraction) * stokes
    return out


def __getattr__(name):
    # basalseis.dem.fluid held the compiled kernels before they moved to fluid_kernels
    from . import fluid_kernels

    if name.startswith("__") or not hasattr(fluid_kernels, name):
        raise AttributeError(f"module 'basalseis.dem.fluid' has no attribute {name!r}")
    import warnings as _warnings

    _warnings.warn(f"basalseis.dem.fluid.{name} has moved to basalseis.dem.fluid_kernels.{name}",
                   DeprecationWarning, stacklevel=2)
    return getattr(fluid_kernels, name)
