"""The seed's two flow configurations: a plane-shear cell and an inclined chute.

A scene is a small, validated record of parameters (``ShearCell``,
``InclinedChute``); :func:`basalseis.simulate` builds its DEM system, brings it
to a steady state and records the force plate.  Sizes are given in particle
diameters, everything else in SI units.  Seed: Simulation Setup, Fig. SETUP,
Table 1.

Geometry (x streamwise, y up, z spanwise; periodic in x and z):

* the **force plate** is a rough static layer of frozen grains of the flow's
  size on a square lattice with random heights (relief ``plate_relief`` d,
  default 0.8: an RMS height S_q of 0.60 d by :func:`surface_roughness`; the
  seed gives S_a ~ 0.6 d without defining it);
* a shear cell has a rigid **top plate** of the same kind, mirrored, with
  ``detached_fraction`` of its sites carrying one more grain one diameter
  below (the seed's "particles detached downwards", which stop the flow from
  crystallising against a smooth lid).  It moves at ``wall_velocity`` in x and
  follows the confining ``pressure`` in y (see ``ShearCell.plate_mass``);
* a chute has a free surface; gravity is tilted by ``angle`` about z.
"""
import math
import warnings
from dataclasses import asdict, dataclass, field

import numpy as np

from .. import checks
from ..dem.material import Material

__all__ = ["Scene", "ShearCell", "InclinedChute", "shear_cell", "inclined_chute",
           "SmallDomainWarning", "SEED_SIZE", "MIN_SIZE", "MIN_CELL_HEIGHT", "MIN_CHUTE_HEIGHT",
           "build", "add_top_plate", "plate_stiffness", "plate_damping_time", "tune_absorber",
           "surface_roughness", "DAMPING_PERIODS"]

#: The seed's domain size (diameters): 40 d x 40 d in x and z.
SEED_SIZE = (40, 40)
#: Smallest size accepted (diameters), with a warning below the seed's.
MIN_SIZE = 8
MIN_CELL_HEIGHT = 10
MIN_CHUTE_HEIGHT = 20


class SmallDomainWarning(UserWarning):
    """The domain is smaller than the seed's 40 d x 40 d x 20 d."""


def _size(value, height, min_height, kind):
    if len(value) != 2:
        raise ValueError(f"size must be (x, z) in diameters, got {value!r}")
    size = tuple(int(round(checks.number(v, "size", "diameters", at_least=MIN_SIZE))) for v in value)
    if height < min_height:
        raise ValueError(f"height must be >= {min_height} diameters for a {kind}, got {height!r}")
    if min(size) < SEED_SIZE[0] or height < 20:
        warnings.warn(f"{kind} of {size[0]} d x {size[1]} d x {height:g} d is smaller than the "
                      f"seed's 40 d x 40 d x 20 d: force networks may span the domain; use it "
                      f"for tests and quick looks", SmallDomainWarning, stacklevel=3)
    return size


@dataclass(frozen=True)
class Scene:
    """Parameters shared by both configurations."""

    diameter: float = 0.005
    size: tuple = SEED_SIZE
    height: float = 20.0
    material: Material = None
    seed: int = 0
    #: relief of the plates' grain centres [diameters]; 0.8 gives an RMS height of
    #: 0.60 d (:func:`surface_roughness`), the seed's S_a ~ 0.6 d
    #: (docs/validation/plate_roughness.md)
    plate_relief: float = 0.8
    tiles: tuple = (4, 4)
    dt_factor: float = 50.0

    def _check_common(self, kind, min_height):
        object.__setattr__(self, "diameter", checks.number(self.diameter, "diameter", "m", above=0))
        checks.number(self.height, "height", "diameters")
        object.__setattr__(self, "height", float(self.height))
        object.__setattr__(self, "size", _size(tuple(self.size), self.height, min_height, kind))
        mat = self.material
        if mat is None:
            mat = Material(self.diameter, 1050.0)
        elif not isinstance(mat, Material):
            raise TypeError(f"material must be a basalseis.Material, got {type(mat).__name__}")
        elif not math.isclose(mat.diameter, self.diameter, rel_tol=1e-12):
            raise ValueError(f"material.diameter ({mat.diameter} m) must equal diameter "
                             f"({self.diameter} m)")
        object.__setattr__(self, "material", mat)
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)):
            raise TypeError(f"seed must be an integer, got {self.seed!r}")
        checks.number(self.plate_relief, "plate_relief", "diameters", at_least=0, at_most=1)
        if len(self.tiles) != 2 or any(int(t) != t or t < 1 for t in self.tiles):
            raise ValueError(f"tiles must be two integers >= 1, got {self.tiles!r}")
        object.__setattr__(self, "tiles", tuple(int(t) for t in self.tiles))
        mat.timestep(self.dt_factor)

    @property
    def plate_area(self):
        """Area of the force plate, Lx * Lz [m^2]."""
        return self.size[0] * self.size[1] * self.diameter**2

    @property
    def n_grains(self):
        """Number of flowing grains: a bed of ``height`` d at solid fraction 0.6."""
        d = self.diameter
        volume = self.plate_area * self.height * d
        return int(round(0.6 * volume / (math.pi * d**3 / 6)))

    def to_dict(self):
        """Parameters as plain data (material expanded)."""
        out = asdict(self)
        out["kind"] = self.kind
        out["material"] = asdict(self.material)
        out["material"].pop("_c_e", None)
        if "fluid" in out:
            fluid = getattr(self, "fluid", None)
            out["fluid"] = None if fluid is None else fluid.to_dict()
        out["size"] = list(self.size)
        out["tiles"] = list(self.tiles)
        return out


@dataclass(frozen=True)
class ShearCell(Scene):
    """Plane-shear cell (seed Fig. SETUP c).  Build with :func:`shear_cell`."""

    wall_velocity: float = 1.0
    pressure: float = 2000.0
    detached_fraction: float = 0.1
    plate_damping: float = 0.0
    plate_absorber: float = 0.0
    fluid: object = None
    kind: str = field(default="shear_cell", init=False)

    def __post_init__(self):
        self._check_common("shear cell", MIN_CELL_HEIGHT)
        if self.fluid is not None:
            from ..dem.fluid import Fluid

            if isinstance(self.fluid, dict):
                object.__setattr__(self, "fluid", Fluid(**self.fluid))
            if not isinstance(self.fluid, Fluid):
                raise TypeError(f"fluid must be a basalseis.Fluid or None, got "
                                f"{type(self.fluid).__name__}")
            self.fluid.check_grains(self.material.density, stacklevel=4)
        checks.number(self.wall_velocity, "wall_velocity", "m/s", at_least=0, at_most=100)
        checks.number(self.pressure, "pressure", "Pa", above=0)
        checks.number(self.detached_fraction, "detached_fraction", at_least=0, at_most=1)
        checks.number(self.plate_damping, "plate_damping", "(critical damping ratio)", at_least=0)
        checks.number(self.plate_absorber, "plate_absorber", "(absorber mass / mass of the plate-and-bed mode)",
                      at_least=0, at_most=1)

    @property
    def shear_rate(self):
        """Global shear rate V / H [s^-1] (H = ``height`` diameters)."""
        return self.wall_velocity / (self.height * self.diameter)


@dataclass(frozen=True)
class InclinedChute(Scene):
    """Inclined chute with a free surface (seed Fig. SETUP b).  Build with
    :func:`inclined_chute`."""

    angle: float = 25.0
    destabilise_angle: float = None
    kind: str = field(default="inclined_chute", init=False)

    def __post_init__(self):
        self._check_common("chute", MIN_CHUTE_HEIGHT)
        if getattr(self, "fluid", None) is not None:
            raise ValueError(CHUTE_FLUID_MESSAGE)
        checks.number(self.angle, "angle", "degrees", above=0, below=90)
        if self.destabilise_angle is None:
            object.__setattr__(self, "destabilise_angle", max(self.angle, 30.0))
        checks.number(self.destabilise_angle, "destabilise_angle", "degrees", at_least=self.angle, below=90)


#: Why chutes take no fluid (see :func:`inclined_chute`).
CHUTE_FLUID_MESSAGE = (
    "fluid: submerged chutes are not supported. The seed runs its chutes dry; a submerged "
    "chute needs the fluid's own free surface and its downslope flow, which the "
    "y-resolved fluid of the shear cell (periodic, no mean pressure gradient along x) does "
    "not model. Use a shear cell with fluid=basalseis.Fluid(...) instead.")


def shear_cell(diameter=0.005, wall_velocity=1.0, pressure=2000.0, size=SEED_SIZE, height=20,
               material=None, seed=0, fluid=None, **options):
    """A plane-shear cell (seed: Simulation Setup; Table 1).

    Parameters
    ----------
    diameter : float
        Grain diameter d [m] (seed: 0.005 or 0.0005).
    wall_velocity : float
        Top-plate velocity along x [m s^-1], 0 to 100 (seed: 1e-4 to 16).
    pressure : float
        Confining pressure on the top plate [Pa], > 0 (seed: 2000).
    size : (int, int)
        Domain size along x and z [diameters], >= 8 (seed: 40 x 40; smaller
        sizes warn).
    height : float
        Bed height [diameters], >= 10 (seed: >= 20).  The bed holds
        ``0.6 * size_x * size_z * height / (pi/6)`` grains.
    material : Material, optional
        Default: the seed's, ``Material(diameter, 1050.0)``.
    seed : int
        Random seed of the plates and the initial packing.
    fluid : basalseis.Fluid, optional
        Submerge the cell (seed: water, 8.9e-4 Pa s, and a 1e-2 Pa s liquid,
        both 1000 kg m^-3).  The bed is packed dry, then the box is flooded
        (fluid at rest, hydrostatic) before the top plate is pressed; see
        :mod:`basalseis.dem.fluid` for the coupling.  The confining ``pressure``
        is an effective (grain) stress: fluid forces on the plate grains are
        not applied to the plate.  A fluid at least as dense as the grains
        warns (:class:`basalseis.dem.fluid.FloatingBedWarning`).
    **options
        ``plate_relief`` [diameters], 0 to 1, default 0.8: height spread of
        the plates' grains (RMS roughness 0.60 d, the seed's S_a ~ 0.6 d).
        ``tiles`` (n_x, n_z), default (4, 4): the force plate's tiles, each
        recorded.  ``dt_factor``, default 50 (the seed's Table 1):
        dt = t_col / ``dt_factor``.  ``detached_fraction``, 0 to 1, default
        0.1: top-plate sites with a grain one diameter below, so the flow does
        not crystallise against the lid.
        ``plate_damping`` (damping ratio, relative to critical on
        :func:`plate_stiffness`), default 0, the seed's free plate: a damper
        on the top plate's velocity minus its low-passed value
        (:func:`plate_damping_time`), so it carries no load while the bed
        dilates or compacts.  It removes the plate's ringing but passes
        ``c v`` to the bed below the resonance, where the free plate holds
        the load constant; hence the default.
        ``plate_absorber`` (mass ratio mu, 0 to 1), default 0, none: a tuned
        mass damper on the top plate (:mod:`basalseis.dem.plates`), tuned
        after the first shear block to the measured ringing
        (:func:`basalseis.scenes.runup.plate_resonance`, :func:`tune_absorber`,
        mu times :func:`basalseis.scenes.runup.modal_mass`).  It carries no static
        load and lowers the resonance without removing it: the mode is the
        bed's own.  The shipped regime table is built on the free plate, so
        do not read runs with either plate option against it.  The mode:
        docs/scenes.md ("The top plate and its mode"); measurements:
        docs/validation/plate_mode.md.

    Returns
    -------
    ShearCell
    """
    return ShearCell(diameter=diameter, size=tuple(size), height=height, material=material,
                     seed=seed, wall_velocity=wall_velocity, pressure=pressure, fluid=fluid,
                     **options)


def inclined_chute(diameter=0.005, angle=25.0, size=SEED_SIZE, height=20, material=None, seed=0,
                   **options):
    """An inclined chute (seed: Simulation Setup).

    The bed is poured and settled on the force plate under vertical gravity,
    destabilised by tilting gravity to ``destabilise_angle`` (default the
    larger of ``angle`` and 30 degrees, past the seed's ~20 degree angle of
    repose), and then held at ``angle`` (the seed's hysteresis protocol).

    Parameters
    ----------
    diameter : float
        Grain diameter d [m].
    angle : float
        Inclination [degrees], in (0, 90) (seed: 20.5 to 28).
    size : (int, int)
        Domain size along x and z [diameters], >= 8.
    height : float
        Bed depth [diameters], >= 20 (seed).
    material, seed, **options
        As for :func:`shear_cell` (``destabilise_angle`` instead of the plate
        options).  There is no ``fluid``: chutes run dry (a ``fluid`` option
        is a ``ValueError`` that says why).

    Returns
    -------
    InclinedChute
    """
    if options.get("fluid") is not None:
        raise ValueError(CHUTE_FLUID_MESSAGE)
    options.pop("fluid", None)
    return InclinedChute(diameter=diameter, size=tuple(size), height=height, material=material,
                         seed=seed, angle=angle, **options)


# --------------------------------------------------------------------------
# Building the DEM system of a scene
# --------------------------------------------------------------------------
def _plate_layer(scene, rng, y_mean, mirror=False):
    from ..dem.packing import bumpy_plate

    d = scene.diameter
    lx, lz = scene.size[0] * d, scene.size[1] * d
    plate = bumpy_plate(lx, lz, d, y=y_mean, relief=scene.plate_relief, seed=rng)
    if mirror:
        # detached grains: one more grain a diameter below some sites
        pick = rng.random(len(plate)) < getattr(scene, "detached_fraction", 0.0)
        extra = plate[pick].copy()
        extra[:, 1] -= d
        plate = np.concatenate([plate, extra])
    return plate


def surface_roughness(plate, diameter, resolution=8):
    """RMS height deviation of a plate's upper surface [m].

    The surface is the envelope of the spheres' upper caps sampled on a grid
    of ``resolution`` points per diameter, with the floor y = 0 where no
    sphere covers; the seed reports S_a ~ 0.6 d for its plates (S3), which we
    do not try to match exactly (definition not given).
    """
    x, y, z = plate[:, 0], plate[:, 1], plate[:, 2]
    r = diameter / 2
    gx = np.arange(x.min(), x.max(), diameter / resolution)
    gz = np.arange(z.min(), z.max(), diameter / resolution)
    best = np.zeros((gx.size, gz.size))
    for xi, yi, zi in zip(x, y, z):
        dx = gx[:, None] - xi
        dz = gz[None, :] - zi
        h2 = r * r - dx * dx - dz * dz
        cap = np.where(h2 > 0, yi + np.sqrt(np.maximum(h2, 0)), 0.0)
        np.maximum(best, cap, out=best)
    return float(np.std(best))


def build(scene):
    """Create the DEM system of a scene, grains in a loose lattice (not yet settled).

    Returns
    -------
    sim : basalseis.dem.System
    info : dict
        ``plate`` (indices of the force plate), ``top`` (indices of the top
        plate, shear cell only), ``grains`` (indices of the flowing grains).
    """
    from ..dem.packing import loose_lattice
    from ..dem.system import System

    rng = np.random.default_rng(scene.seed)
    d = scene.diameter
    lx, lz = scene.size[0] * d, scene.size[1] * d
    n = scene.n_grains
    spacing = 1.06  # loose (Phi ~ 0.44); random velocities make the lattice collapse
    per_layer = int(np.floor(lx / (spacing * d))) * int(np.floor(lz / (spacing * d)))
    fill = (math.ceil(n / per_layer) + 0.01) * spacing * d
    base = (1.0 + scene.plate_relief) * d  # half a diameter above the highest plate centre
    if isinstance(scene, ShearCell):
        # room for the top plate and for dilation up to twice the bed height
        ly = base + max(fill, 2.0 * scene.height * d) + 4.0 * d
    else:
        ly = base + fill + 3.0 * scene.height * d  # free surface: room to saltate
    sim = System(box=(lx, ly, lz), periodic=(True, False, True), material=scene.material,
                 dt_factor=scene.dt_factor)
    bottom = _plate_layer(scene, rng, y_mean=0.5 * d + 0.5 * scene.plate_relief * d)
    sim.add_particles(bottom, d / 2, fixed=True)
    plate_idx = np.arange(len(bottom))
    grains = loose_lattice([0, base, 0], [lx, base + fill, lz], d, n=n, spacing=spacing,
                           jitter=0.05, seed=rng)
    start = sim.n_particles
    # random velocities of 0.2 m/s for 5 mm grains, scaled as sqrt(g d) so that
    # every size gets the same dimensionless agitation (0.9 sqrt(g d))
    sim.add_particles(grains, d / 2, velocity=rng.normal(0.0, 0.2 * math.sqrt(d / 0.005), grains.shape))
    info = {"plate": plate_idx, "grains": np.arange(start, sim.n_particles), "top": None}
    sim.set_force_plate(plate_idx, tiles=scene.tiles)
    return sim, info


def add_top_plate(scene, sim, info):
    """Put the rigid top plate of a shear cell just above the bed's surface."""
    d = scene.diameter
    rng = np.random.default_rng(scene.seed + 7919)
    highest = sim.positions[info["grains"], 1].max()
    # the lowest detached grain hangs at least one diameter above the highest grain
    layer_y = highest + 2.0 * d + 0.5 * scene.plate_relief * d
    plate = _plate_layer(scene, rng, y_mean=layer_y, mirror=True)
    # mirror the relief: the plate's bumps point down
    plate[:, 1] = 2 * layer_y - plate[:, 1]
    plate[plate[:, 1] > layer_y + d, 1] -= 2 * d  # detached grains hang below
    first = sim.n_particles
    sim.add_particles(plate, d / 2, fixed=True)
    top = np.arange(first, sim.n_particles)
    info["top"] = top
    return top


def plate_stiffness(scene):
    """Rough normal stiffness of the bed under the top plate [N m^-1].

    ``kn (Lx Lz / d^2) / (H / d)``: Lx Lz/d^2 columns of H/d contacts in
    series.  Used to scale the top plate's damper (``plate_damping``) and as
    the first estimate of its resonance (:func:`basalseis.scenes.runup.plate_resonance`).
    It overestimates the real stiffness (a bed under 2 kPa has fewer load
    paths than that): the 8 d x 8 d x 10 d cell rings at about 1 kHz, not
    the 2.7 kHz this gives with a third of the bed's mass on the plate.
    """
    columns = scene.size[0] * scene.size[1]
    return scene.material.kn * columns / scene.height


#: Low-pass time of the top plate's damper, in periods 2 pi sqrt(M / k) of
#: the plate on :func:`plate_stiffness`.
DAMPING_PERIODS = 50.0


def plate_damping_time(scene, mass):
    """Low-pass time tau of the top plate's damper [s] (see :mod:`basalseis.dem.plates`).

    ``DAMPING_PERIODS * 2 pi sqrt(mass / plate_stiffness(scene))``: long
    against the plate's ringing period, so the damper acts on the ringing,
    and short against a unit of shear strain for every velocity a cell is
    meant for, so slow dilation or compaction carries no damper load.
    """
    return DAMPING_PERIODS * 2.0 * math.pi * math.sqrt(mass / plate_stiffness(scene))


def tune_absorber(plate_mass, frequency, mass_ratio=0.2):
    """Den Hartog's optimal tuned mass damper for a plate ringing at ``frequency``.

    Den Hartog (1956, *Mechanical Vibrations*, 4th ed., ch. 3, the damped
    vibration absorber), for a force-excited undamped primary of mass M and
    natural frequency f_p = omega_p / 2 pi and an absorber of mass
    ``m_a = mass_ratio * M``:

    * tuning ``f_a / f_p = 1 / (1 + mu)``, ``k_a = m_a (2 pi f_a)^2``;
    * damping ``c_a = 2 zeta m_a omega_p`` with
      ``zeta^2 = 3 mu / (8 (1 + mu)^3)`` (his critical damping is
      ``2 m_a omega_p``, on the primary's frequency),

    so that the plate's amplification has a flat maximum of about
    ``sqrt(1 + 2 / mu)`` times its static response (3.3 for mu = 0.2; the
    exact maximum of these values is 3.33) instead of the unbounded peak of
    the undamped plate.

    Parameters
    ----------
    plate_mass : float
        Modal mass M of the primary [kg], > 0: :func:`basalseis.scenes.runup.modal_mass`,
        the top plate plus a third of the bed.
    frequency : float
        Natural frequency f_p of the plate's mode [Hz], > 0 (measured by
        :func:`basalseis.scenes.runup.plate_resonance`).
    mass_ratio : float
        mu = m_a / M, > 0 (default 0.2).

    Returns
    -------
    mass, stiffness, damping : float
        m_a [kg], k_a [N m^-1], c_a [N s m^-1], as taken by
        :meth:`basalseis.dem.System.set_top_plate_absorber`.
    """
    checks.number(plate_mass, "plate_mass", "kg", above=0)
    checks.number(frequency, "frequency", "Hz", above=0)
    checks.number(mass_ratio, "mass_ratio", "(absorber / plate mass)", above=0, at_most=1)
    mass = mass_ratio * plate_mass
    omega_p = 2.0 * math.pi * frequency
    omega_a = omega_p / (1.0 + mass_ratio)
    zeta = math.sqrt(3.0 * mass_ratio / (8.0 * (1.0 + mass_ratio) ** 3))
    return mass, mass * omega_a * omega_a, 2.0 * zeta * mass * omega_p
