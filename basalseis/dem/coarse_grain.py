"""Coarse-graining of a running system: the CG kernel and one snapshot of profiles along y.

The engine side of :mod:`basalseis.analysis.rheology`: the compiled kernels that
deposit particles and contacts on a grid along y, the settings
(:class:`CoarseGraining`) and :func:`snapshot`, which a recording calls at
chosen instants (``simulate(..., rheology=True)``).  What the snapshots become
(bed averages, mu, I, Theta and their errors) is in
:mod:`basalseis.analysis.rheology`.

The geometry is the seed's: periodic in x and z, so every field is a *slab
average* over the box's x--z cross-section ``A = Lx Lz`` and a smooth
function of the plate-normal coordinate y (Weinhart et al. 2012, 2013).

Kernel
------
The CG kernel is ``phi(r) = w(y) / A`` with a one-dimensional, normalised
``w`` of standard deviation ``width`` (:class:`CoarseGraining`):

* ``"gaussian"`` (default): ``w(u) = exp(-u^2 / 2 s^2) / (sqrt(2 pi) s)``,
  cut at ``6 s`` (the neglected tails carry 2e-9 of the weight);
* ``"lucy"``: ``w(u) = 5/(4c) (1 + 3q)(1 - q)^3`` for ``q = |u|/c < 1``
  (Lucy 1977), with support ``c = sqrt(21/2) s`` so that its standard
  deviation is ``s`` too.

Fields (Weinhart et al. 2012, 2013; compressive stress positive)
-----------------------------------------------------------------
* mass density ``rho(y) = sum_i m_i phi(y - y_i)`` and solid fraction
  ``Phi = rho / rho_s`` (for any size distribution); momentum density ``p = sum_i m_i v_i phi`` and
  velocity ``V = p / rho``;
* kinetic stress from the fluctuations about the *local* CG velocity,
  ``sigma_k(y) = sum_i m_i (v_i - V(y)) (v_i - V(y)) phi(y - y_i)
  = sum_i m_i v_i v_i phi - rho V V``.  Because the kernel has a width, a
  mean shear ``gamma_dot`` adds ``gamma_dot^2 s^2`` to T_x (the variance of the
  mean velocity across the kernel; exact for a uniform bed, tested); with
  the default s = d/4 that is ``Theta = I^2 / 16``, 10-15 % of the measured
  Theta at I ~ 0.1-0.2 (which is why T is defined as below).
  Using the global mean velocity instead would add ``(gamma_dot H)^2 / 12``
  to T_x over a bed of height H;
* contact stress ``sigma_c(y) = -sum_c f_c (x) b_c int_0^1 phi(y - y_i - s b_y) ds``
  over the contacts ``c = (i, j)``, with ``f_c`` the force on ``i`` by ``j``
  and ``b_c = x_j - x_i`` the branch vector (minimum image in x and z).  The
  line integral of the kernel between the two centres is, along y,
  ``(W(y - y_i) - W(y - y_j)) / (y_j - y_i)`` with ``W`` the kernel's
  cumulative distribution (an erf difference for the Gaussian); its
  integral over y is one, so ``A int sigma_c dy = -sum_c f_c (x) b_c``, the
  contact virial (tested);
* granular temperature from the fluctuations about the CG velocity *at each
  grain*, ``rho T_a(y) = sum_i m_i (v_i,a - V_a(y_i))^2 phi(y - y_i)`` (a = x,
  y, z; V interpolated linearly between grid points) and
  ``T = (T_x + T_y + T_z) / 3`` [m^2 s^-2].  For a locally linear mean flow
  this has no kernel-width term, so ``rho T_a = sigma_k,aa - rho s^2 (dV_a/dy)^2``
  (tested): T is the grains' velocity variance, sigma_k the momentum flux;
* coordination: the CG density of contact ends ``sum_i z_i phi`` over the
  number density ``sum_i phi``.

Frozen particles (the force plate and the rigid top plate) take no part in
the density, momentum or kinetic stress.  Their contacts count like any
other: the branch runs from centre to centre, so the plate particle's share
of the branch (from the contact point to its centre) lies inside the
plate and the contact stress continues into the plate layer, where it is
the load the plate carries.  This keeps the virial identity exact; the bed
averages never see it because they exclude boundary layers
(``boundary_layer``, default 2.5 d, measured from the plates' surfaces:
the highest top of a force-plate grain and the lowest bottom of a top-plate
grain; a free surface is where Phi falls to half its median in the bed).


References
----------
.. [1] Weinhart, T., Thornton, A. R., Luding, S., & Bokhove, O. (2012). From
   discrete particles to continuum fields near a boundary. *Granular Matter*
   14, 289-294.
.. [2] Weinhart, T., Hartkamp, R., Thornton, A. R., & Luding, S. (2013).
   Coarse-grained local and objective continuum description of
   three-dimensional granular flows down an inclined surface. *Phys. Fluids*
   25, 070605.
.. [6] Lucy, L. B. (1977). A numerical approach to the testing of the fission
   hypothesis. *Astron. J.* 82, 1013-1024.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np
import xarray as xr

from .._numba import KERNEL, SERIAL, njit

__all__ = ["CoarseGraining", "KERNELS", "GAUSSIAN_CUTOFF", "LUCY_SUPPORT", "SNAPSHOT_VARIABLES",
           "snapshot", "snapshots_dataset", "snapshot_coords", "bulk_bounds", "grid",
           "particle_profile", "fluctuation_profile", "contact_profile", "kernel_weight",
           "kernel_cdf"]

#: Kernel names and the integer codes the compiled kernels take.
KERNELS = {"gaussian": 0, "lucy": 1}
#: Support of the Gaussian kernel and of Lucy's, in standard deviations.
GAUSSIAN_CUTOFF = 6.0
LUCY_SUPPORT = math.sqrt(10.5)
_SQRT2PI = math.sqrt(2.0 * math.pi)
_SQRT2 = math.sqrt(2.0)
#: Branches shorter than this fraction of the width along y use the
#: midpoint value of the kernel (the erf difference would cancel).
_FLAT_BRANCH = 1e-6




# --------------------------------------------------------------------------
# Settings
# --------------------------------------------------------------------------
@dataclass(frozen=True)
class CoarseGraining:
    """How to coarse-grain: kernel, resolution, bulk and force bins.

    Parameters
    ----------
    kernel : {"gaussian", "lucy"}
        Shape of the kernel along y (module docstring).
    width : float
        Standard deviation of the kernel [diameters], > 0; d/4 to d/2 is the
        usual range (Weinhart et al. 2013).  Bed averages over many
        diameters hardly depend on it; profiles show the layering below ~d/2.
    spacing : float, optional
        Grid spacing of the profiles [diameters]; default ``width / 2``, at
        which the trapezoidal sum of a Gaussian-smoothed profile is exact to
        ~1e-30.
    boundary_layer : float
        Thickness excluded next to each plate (or free surface) from the bed
        averages [diameters], >= 0.
    force_bins : int
        Bins of the contact-force histogram, >= 1.
    force_max : float
        Upper edge of the histogram [mean contact forces], > 0.
    """

    kernel: str = "gaussian"
    width: float = 0.25
    spacing: float = None
    boundary_layer: float = 2.5
    force_bins: int = 60
    force_max: float = 6.0

    def __post_init__(self):
        if self.kernel not in KERNELS:
            raise ValueError(f"kernel must be one of {sorted(KERNELS)}, got {self.kernel!r}")
        for name, lo in (("width", 0.0), ("force_max", 0.0)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) \
                    or not math.isfinite(value) or value <= lo:
                raise ValueError(f"{name} must be a finite number > {lo:g}, got {value!r}")
        if self.spacing is None:
            object.__setattr__(self, "spacing", 0.5 * float(self.width))
        if isinstance(self.spacing, bool) or not isinstance(self.spacing, (int, float)) \
                or not math.isfinite(self.spacing) or self.spacing <= 0:
            raise ValueError(f"spacing must be a finite number > 0 diameters, got "
                             f"{self.spacing!r}")
        if isinstance(self.boundary_layer, bool) or \
                not isinstance(self.boundary_layer, (int, float)) or \
                not math.isfinite(self.boundary_layer) or self.boundary_layer < 0:
            raise ValueError(f"boundary_layer must be a finite number >= 0 diameters, got "
                             f"{self.boundary_layer!r}")
        if isinstance(self.force_bins, bool) or not isinstance(self.force_bins, (int, np.integer)) \
                or self.force_bins < 1:
            raise ValueError(f"force_bins must be an integer >= 1, got {self.force_bins!r}")
        for name in ("width", "spacing", "boundary_layer", "force_max"):
            object.__setattr__(self, name, float(getattr(self, name)))
        object.__setattr__(self, "force_bins", int(self.force_bins))

    @property
    def cutoff(self):
        """Half-width of the kernel's support [standard deviations]."""
        return GAUSSIAN_CUTOFF if self.kernel == "gaussian" else LUCY_SUPPORT

    def to_attrs(self):
        """The settings as dataset attributes (prefix ``cg_``)."""
        return {f"cg_{key}": value for key, value in asdict(self).items()}

    @classmethod
    def from_attrs(cls, attrs):
        """Settings stored by :meth:`to_attrs`."""
        fields = ("kernel", "width", "spacing", "boundary_layer", "force_bins", "force_max")
        values = {}
        for key in fields:
            value = attrs[f"cg_{key}"]
            values[key] = value.item() if isinstance(value, np.generic) else value
        values["kernel"] = str(values["kernel"])
        return cls(**values)

    @classmethod
    def coerce(cls, value):
        """``None`` or ``True``: defaults; a dict: keyword arguments; an instance: itself."""
        if value is None or value is True:
            return cls()
        if isinstance(value, cls):
            return value
        if isinstance(value, dict):
            return cls(**value)
        raise TypeError(f"coarse-graining settings must be True, a dict or a CoarseGraining, "
                        f"got {type(value).__name__}")


# --------------------------------------------------------------------------
# Kernels
# --------------------------------------------------------------------------
@njit(**KERNEL)
def kernel_weight(kind, u, s):
    """Value of the normalised 1-D kernel at offset ``u`` [m^-1].

    Parameters
    ----------
    kind : int
        :data:`KERNELS` code (0 Gaussian, 1 Lucy).
    u : float
        Offset from the particle (or branch point) [m].
    s : float
        Standard deviation of the kernel [m].
    """
    if kind == 0:
        q = u / s
        return math.exp(-0.5 * q * q) / (_SQRT2PI * s)
    c = LUCY_SUPPORT * s
    q = abs(u) / c
    if q >= 1.0:
        return 0.0
    r = 1.0 - q
    return 1.25 / c * (1.0 + 3.0 * q) * r * r * r


@njit(**KERNEL)
def kernel_cdf(kind, u, s):
    """Cumulative weight of the 1-D kernel below ``u``, in [0, 1].

    Gaussian: ``erfc(-u / (sqrt(2) s)) / 2``.  Lucy:
    ``1/2 + sign(u) 5/4 (q - 2 q^3 + 2 q^4 - 3 q^5 / 5)`` for ``q = |u|/c < 1``.
    """
    if kind == 0:
        return 0.5 * math.erfc(-u / (_SQRT2 * s))
    c = LUCY_SUPPORT * s
    q = abs(u) / c
    if q >= 1.0:
        return 1.0 if u > 0.0 else 0.0
    q2 = q * q
    half = 1.25 * q * (1.0 - 2.0 * q2 + 2.0 * q2 * q - 0.6 * q2 * q2)
    return 0.5 + half if u > 0.0 else 0.5 - half


@njit(**SERIAL)
def particle_profile(y, mass, v, z, y0, h, kind, s, cut, rho, mom, mvv, num, coord):
    """Kernel sums of the particles on a uniform grid (to be divided by the area).

    Grid point ``g`` is at ``y0 + g h``; each particle adds to the points within
    ``cut`` of it.  Outputs are incremented (zero them first).

    Parameters
    ----------
    y : float64 (N,)
        Heights of the (free) particles [m].
    mass : float64 (N,)
        Masses [kg].
    v : float64 (N, 3)
        Velocities [m s^-1].
    z : float64 (N,)
        Contacts of each particle (for the coordination profile).
    y0, h : float
        First grid point and spacing [m].
    kind : int
        :data:`KERNELS` code.
    s, cut : float
        Kernel standard deviation and support half-width [m].
    rho : float64 (G,)
        ``sum m w`` [kg m^-1].
    mom : float64 (G, 3)
        ``sum m v w`` [kg s^-1].
    mvv : float64 (G, 3, 3)
        ``sum m v v w`` [kg m s^-2].
    num, coord : float64 (G,)
        ``sum w`` and ``sum z w`` [m^-1].
    """
    ng = rho.shape[0]
    for i in range(y.shape[0]):
        yi = y[i]
        g0 = max(0, int(math.ceil((yi - cut - y0) / h)))
        g1 = min(ng - 1, int(math.floor((yi + cut - y0) / h)))
        mi = mass[i]
        for g in range(g0, g1 + 1):
            wt = kernel_weight(kind, y0 + g * h - yi, s)
            mw = mi * wt
            rho[g] += mw
            num[g] += wt
            coord[g] += z[i] * wt
            for a in range(3):
                mom[g, a] += mw * v[i, a]
                for b in range(3):
                    mvv[g, a, b] += mw * v[i, a] * v[i, b]


@njit(**SERIAL)
def fluctuation_profile(y, mass, dv, y0, h, kind, s, cut, out):
    """Kernel sums of squared velocity fluctuations, ``out[g, a] += m dv_a^2 w``.

    Parameters
    ----------
    y, mass :
        As for :func:`particle_profile`.
    dv : float64 (N, 3)
        Velocity of each particle minus the CG velocity at its height [m s^-1].
    y0, h, kind, s, cut :
        As for :func:`particle_profile`.
    out : float64 (G, 3)
        Incremented [kg m s^-2]; divided by the area: ``rho T_a`` [Pa].
    """
    ng = out.shape[0]
    for i in range(y.shape[0]):
        yi = y[i]
        g0 = max(0, int(math.ceil((yi - cut - y0) / h)))
        g1 = min(ng - 1, int(math.floor((yi + cut - y0) / h)))
        for g in range(g0, g1 + 1):
            mw = mass[i] * kernel_weight(kind, y0 + g * h - yi, s)
            for a in range(3):
                out[g, a] += mw * dv[i, a] * dv[i, a]


@njit(**SERIAL)
def contact_profile(y, branch, force, y0, h, kind, s, cut, out):
    """Contact-stress sums on a uniform grid (to be divided by the area).

    ``out[g] -= f (x) b * int_0^1 w(y_g - y_i - t b_y) dt`` for every contact,
    the line integral being ``(W(y_g - y_i) - W(y_g - y_j)) / b_y`` (the
    kernel's value at the midpoint when ``|b_y| < 1e-6 s``).

    Parameters
    ----------
    y : float64 (M,)
        Height of particle ``i`` of each contact [m].
    branch : float64 (M, 3)
        Branch vectors from ``i`` to ``j`` [m].
    force : float64 (M, 3)
        Force on ``i`` by ``j`` [N].
    y0, h, kind, s, cut :
        As for :func:`particle_profile`.
    out : float64 (G, 3, 3)
        Incremented by ``-sum f_a b_b x (line integral)`` [N]; divided by the
        area this is the contact stress [Pa], compressive positive.
    """
    ng = out.shape[0]
    for c in range(y.shape[0]):
        ya = y[c]
        by = branch[c, 1]
        yb = ya + by
        lo = min(ya, yb) - cut
        hi = max(ya, yb) + cut
        g0 = max(0, int(math.ceil((lo - y0) / h)))
        g1 = min(ng - 1, int(math.floor((hi - y0) / h)))
        flat = abs(by) < _FLAT_BRANCH * s
        mid = ya + 0.5 * by
        for g in range(g0, g1 + 1):
            yg = y0 + g * h
            if flat:
                line = kernel_weight(kind, yg - mid, s)
            else:
                line = (kernel_cdf(kind, yg - ya, s) - kernel_cdf(kind, yg - yb, s)) / by
            for a in range(3):
                fa = force[c, a] * line
                for b in range(3):
                    out[g, a, b] -= fa * branch[c, b]


# --------------------------------------------------------------------------
# One snapshot of a running system
# --------------------------------------------------------------------------
def grid(box_height, diameter, settings):
    """The profiles' grid [m]: multiples of the spacing from one kernel support
    below the box to one above it, so that every kernel lies wholly on it."""
    h = settings.spacing * diameter
    reach = int(math.ceil(settings.cutoff * settings.width / settings.spacing))
    return np.arange(-reach, int(math.floor(box_height / h + 1e-9)) + reach + 1) * h


def _plate_groups(sim):
    return (np.asarray(getattr(sim, "_plate_idx", np.zeros(0, np.int64))),
            np.asarray(getattr(sim, "_rigid_idx", np.zeros(0, np.int64))))


def _free_surface(y, phi, lower, highest):
    """Highest grid height where Phi is at least half its median in the bed [m]."""
    inside = (y >= lower) & (y <= highest)
    if not np.any(inside):
        return highest
    half = 0.5 * float(np.median(phi[inside]))
    above = np.flatnonzero((phi >= half) & (y >= lower))
    return float(y[above[-1]]) if above.size else highest


def bulk_bounds(sim, y=None, phi=None):
    """Surfaces that bound the bed: ``(bottom, top)`` [m].

    ``bottom`` is the highest top (``y + r``) of a force-plate particle, or the
    lowest bottom of a free particle without a plate; ``top`` the lowest bottom
    (``y - r``) of a top-plate particle, or the free surface of the profile
    ``phi(y)`` (where Phi falls to half its median in the bed) without one.
    """
    x, r, fixed = sim._x, sim._radius, sim._fixed
    plate, top_plate = _plate_groups(sim)
    free = ~fixed
    bottom = float(np.max(x[plate, 1] + r[plate])) if plate.size else \
        float(np.min(x[free, 1] - r[free]))
    if top_plate.size:
        top = float(np.min(x[top_plate, 1] - r[top_plate]))
    else:
        highest = float(np.max(x[free, 1] + r[free]))
        top = highest if y is None else _free_surface(y, phi, bottom, highest)
    return bottom, top


def snapshot(sim, settings=None):
    """Coarse-grain one instant of a running :class:`basalseis.dem.System`.

    Parameters
    ----------
    sim : basalseis.dem.System
        The system, at a completed step.  Nothing in it is changed.
    settings : CoarseGraining, optional
        Kernel and grid; default ``CoarseGraining()``.

    Returns
    -------
    dict
        Profiles on :func:`grid`: ``density`` (G,) [kg m^-3], ``momentum``
        (G, 3) [kg m^-2 s^-1], ``kinetic_stress`` and ``contact_stress``
        (G, 3, 3) [Pa], ``fluctuation`` (G, 3) [Pa] (``rho T_a``, module
        docstring), ``number_density`` and ``contact_density`` (G,)
        [m^-3]; scalars ``bottom``, ``top`` [m] (:func:`bulk_bounds`),
        ``mean_contact_force`` [N] and ``bulk_contacts`` of the contacts whose
        midpoint lies in the bulk, their histogram ``force_histogram``
        (force_bins,) of ``|f| / mean``, and ``y`` (G,) [m].
    """
    settings = CoarseGraining.coerce(settings)
    if sim.periodic[1]:
        raise ValueError("coarse-graining along y needs a non-periodic y axis")
    d = float(sim.material.diameter)
    y = grid(sim.box[1], d, settings)
    h = settings.spacing * d
    s = settings.width * d
    cut = settings.cutoff * s
    kind = KERNELS[settings.kernel]
    area = float(sim.box[0] * sim.box[2])
    con = sim.contacts()
    x, v = sim._x, sim._v
    free = ~sim._fixed
    n = sim.n_particles
    z = (np.bincount(con["i"], minlength=n) + np.bincount(con["j"], minlength=n)).astype(float)
    g = y.size
    rho, num, coord = np.zeros(g), np.zeros(g), np.zeros(g)
    mom, mvv, sig_c = np.zeros((g, 3)), np.zeros((g, 3, 3)), np.zeros((g, 3, 3))
    particle_profile(np.ascontiguousarray(x[free, 1]), sim.masses[free],
                     np.ascontiguousarray(v[free]), z[free], y[0], h, kind, s, cut,
                     rho, mom, mvv, num, coord)
    contact_profile(np.ascontiguousarray(x[con["i"], 1]), con["branch"], con["force"],
                    y[0], h, kind, s, cut, sig_c)
    rho, mom, mvv, num, coord, sig_c = (a / area for a in (rho, mom, mvv, num, coord, sig_c))
    sig_k = mvv - np.einsum("ga,gb->gab", mom, mom) / np.where(rho > 0, rho, np.inf)[:, None, None]
    # velocity fluctuations about the CG velocity at each grain's height
    yf, vf, mf = x[free, 1], v[free], sim.masses[free]
    filled = rho > 1e-12 * rho.max() if rho.size and rho.max() > 0 else np.zeros(g, bool)
    fluct = np.zeros((g, 3))
    if filled.any():
        vel = mom[filled] / rho[filled, None]
        at = np.column_stack([np.interp(yf, y[filled], vel[:, a]) for a in range(3)])
        fluctuation_profile(np.ascontiguousarray(yf), mf, np.ascontiguousarray(vf - at), y[0],
                            h, kind, s, cut, fluct)
        fluct /= area
    bottom, top = bulk_bounds(sim, y, rho / sim.material.density)
    # contact forces in the bulk, normalised by their mean
    layer = settings.boundary_layer * d
    mid = x[con["i"], 1] + 0.5 * con["branch"][:, 1]
    inside = (mid >= bottom + layer) & (mid <= top - layer)
    magnitude = np.linalg.norm(con["force"][inside], axis=1)
    mean = float(magnitude.mean()) if magnitude.size else float("nan")
    hist = np.zeros(settings.force_bins)
    if magnitude.size and mean > 0:
        hist = np.histogram(magnitude / mean, bins=settings.force_bins,
                            range=(0.0, settings.force_max))[0].astype(float)
    return {"y": y, "density": rho, "momentum": mom, "kinetic_stress": sig_k,
            "contact_stress": sig_c, "fluctuation": fluct, "number_density": num,
            "contact_density": coord,
            "bottom": bottom, "top": top, "mean_contact_force": mean,
            "bulk_contacts": float(magnitude.size), "force_histogram": hist}


#: Stored snapshot variables: name -> (dims after cg_time, units, long_name).
SNAPSHOT_VARIABLES = {
    "cg_density": (("y",), "kg m-3", "coarse-grained mass density of the grains"),
    "cg_momentum": (("y", "component"), "kg m-2 s-1", "coarse-grained momentum density"),
    "cg_kinetic_stress": (("y", "component", "component_j"), "Pa",
                          "coarse-grained kinetic stress (fluctuations about the local "
                          "velocity, compressive positive)"),
    "cg_contact_stress": (("y", "component", "component_j"), "Pa",
                          "coarse-grained contact stress (compressive positive)"),
    "cg_fluctuation": (("y", "component"), "Pa",
                       "coarse-grained rho T_i: squared velocity fluctuations about the "
                       "velocity at each grain"),
    "cg_number_density": (("y",), "m-3", "coarse-grained number density of the grains"),
    "cg_contact_density": (("y",), "m-3", "coarse-grained density of contact ends"),
    "cg_bottom": ((), "m", "top surface of the force plate"),
    "cg_top": ((), "m", "bottom surface of the top plate, or the free surface"),
    "cg_mean_contact_force": ((), "N", "mean contact force magnitude in the bulk"),
    "cg_bulk_contacts": ((), "1", "number of contacts in the bulk"),
    "cg_force_histogram": (("force_bin",), "1",
                           "contacts in the bulk per bin of force / mean force"),
}


def _force_bin_centres(settings):
    edges = np.linspace(0.0, settings.force_max, settings.force_bins + 1)
    return 0.5 * (edges[1:] + edges[:-1])


def snapshot_coords(y, settings):
    """Coordinates of the stored snapshot variables (besides ``cg_time``)."""
    return {"y": ("y", y, {"units": "m", "long_name": "height above the bottom of the box",
                           "axis": "Y"}),
            "component_j": ("component_j", np.array(["x", "y", "z"]),
                            {"long_name": "second tensor index (plane normal)"}),
            "force_bin": ("force_bin", _force_bin_centres(settings),
                          {"units": "1", "long_name": "contact force / mean contact force "
                                                      "(bin centre)"})}


def snapshots_dataset(snaps, times, settings, attrs=None):
    """Stack :func:`snapshot` results into a Dataset (dim ``cg_time``).

    Parameters
    ----------
    snaps : list of dict
        From :func:`snapshot`, on the same grid.
    times : array_like
        Time of each snapshot [s].
    settings : CoarseGraining
    attrs : dict, optional
        Dataset attributes (``diameter`` [m] and ``density`` [kg m^-3] are
        needed by :func:`rheology`).
    """
    settings = CoarseGraining.coerce(settings)
    y = snaps[0]["y"] if snaps else np.zeros(0)
    variables = {}
    for name, (dims, units, long_name) in SNAPSHOT_VARIABLES.items():
        key = name[3:]
        data = np.array([np.asarray(s[key], dtype=float) for s in snaps])
        if not snaps:
            data = np.zeros((0,) + tuple({"y": len(y), "component": 3, "component_j": 3,
                                          "force_bin": settings.force_bins}[d] for d in dims))
        variables[name] = (("cg_time",) + dims, data, {"units": units, "long_name": long_name})
    coords = snapshot_coords(y, settings)
    coords["cg_time"] = ("cg_time", np.asarray(times, dtype=float),
                         {"units": "s", "long_name": "time of the coarse-graining snapshot"})
    coords["component"] = ("component", np.array(["x", "y", "z"]))
    ds = xr.Dataset(variables, coords=coords, attrs=dict(attrs or {}))
    ds.attrs.update(settings.to_attrs())
    return ds
