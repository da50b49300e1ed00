"""The user-facing DEM system: particles, walls, gravity, and the run loop."""
import contextlib
import math
import signal
import threading

import numba
import numpy as np

from .. import _numba, checks
from ..errors import SimulationError
from . import atomics, engine
from . import fluid_kernels
from .material import Material
from .neighbours import build, cells_for, overlapping, worst_overlap
from .plates import RIGID_SIZE

__all__ = ["BLOCK_PARTICLE_STEPS", "OVERLAP_TOLERANCE", "DEFAULT_SKIN", "PARALLEL_MIN_PARTICLES",
           "PARALLEL_MIN_PARTICLES_SPIN", "PARALLEL_MIN_PARTICLES_TBB", "System"]

_AXES = {"x": 0, "y": 1, "z": 2}
#: Particle-steps per kernel call of :meth:`System.run` and :meth:`System.record`:
#: 0.3-0.5 s at this engine's 10-17 million particle-steps per second on this
#: project's 2-core machine, so Ctrl-C is acted on within about a second and a call's
#: Python overhead (about 0.1 ms) costs nothing measurable.
BLOCK_PARTICLE_STEPS = 5_000_000


@contextlib.contextmanager
def _interrupt_guard():
    """Defer Ctrl-C (SIGINT) to the end of the current kernel call.

    Yields a function that says whether SIGINT arrived.  Only in the main
    thread and only where Python's own handler is installed (a handler of
    the user's or of a framework is left alone); elsewhere it never says so,
    and the interrupt is Python's as usual.
    """
    if threading.current_thread() is not threading.main_thread() \
            or signal.getsignal(signal.SIGINT) is not signal.default_int_handler:
        yield lambda: False
        return
    seen = []
    previous = signal.signal(signal.SIGINT, lambda signum, frame: seen.append(signum))
    try:
        yield lambda: bool(seen)
    finally:
        signal.signal(signal.SIGINT, previous)
    if seen:
        raise KeyboardInterrupt
#: Initial overlaps up to this fraction of the smaller diameter are accepted.
OVERLAP_TOLERANCE = 0.01
#: Default Verlet skin, in particle diameters.
DEFAULT_SKIN = 0.1
#: Systems with fewer particles run on one thread: below this size the two
#: parallel regions per step cost more in thread wake-ups than they save.
#: (The thresholds hold for dry scenes' one region per run of steps,
#: ``engine.step_block``, too: benchmarks/README.md, "Threading layer".)
#: With sleeping OpenMP workers (the default without TBB, ``basalseis._numba``) a
#: 1 000-sphere bed ran at 6.3e6 particle-steps/s on one thread and 4.4e6 on
#: two.  With the opt-in bounded spin (``GOMP_SPINCOUNT``) the threshold is
#: :data:`PARALLEL_MIN_PARTICLES_SPIN`.
PARALLEL_MIN_PARTICLES = 5000
#: The threshold with spinning workers, measured on 2 free cores: a frictional
#: dense gas of 125 spheres took 5.6 us per step on one thread and 8.2 on two,
#: of 512 the same on both, of 1 000 25 against 20; the settled 1 000-sphere bed
#: of ``benchmarks/`` ran at 1.0e7 and 1.8e7 particle-steps/s.
PARALLEL_MIN_PARTICLES_SPIN = 500
#: The threshold with Intel TBB's workers (``basalseis._numba``), measured on
#: the settled 1 000-sphere bed of ``benchmarks/``: 1.32e7 particle-steps/s on
#: two threads against 1.06e7 on one with both cores free, and 0.90e7 against
#: 1.05e7 with one other busy process.
PARALLEL_MIN_PARTICLES_TBB = 1000


def _on_tbb():
    """Whether Numba runs the TBB threading layer.

    Asking for the thread count starts Numba's threading layer, after which
    ``numba.threading_layer()`` names the one it chose: TBB where
    ``basalseis._numba`` loaded it (or a TBB the loader finds itself), unless
    the user's configuration or a parallel kernel launched before basalseis
    was imported fixed OpenMP."""
    numba.get_num_threads()
    return numba.threading_layer() == "tbb"


def _vector3(name, value):
    arr = np.asarray(value, dtype=float)
    if arr.shape != (3,):
        raise ValueError(f"{name} must have 3 components (x, y, z), got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {arr.tolist()}")
    return arr


def _per_particle(name, value, n, width, default=0.0, copy=True):
    """``value`` checked as one finite float per particle (``width`` 0) or one row of
    ``width``; a copy unless ``copy`` is False (then possibly the caller's array,
    for a caller that copies it into its own)."""
    if value is None:
        return np.full((n, width) if width else n, default, dtype=float)
    arr = np.asarray(value, dtype=float)
    if width == 0:
        if arr.ndim == 0:
            arr = np.full(n, float(arr))
        if arr.shape != (n,):
            raise ValueError(f"{name} must be a scalar or have shape ({n},), got {arr.shape}")
    else:
        if arr.shape == (width,):
            arr = np.tile(arr, (n, 1))
        if arr.shape != (n, width):
            raise ValueError(f"{name} must have shape ({n}, {width}), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite")
    return arr.copy() if copy else arr


def _grown(old, n, rows=None):
    """``old`` with ``n`` rows appended (``rows``, or left to be written), allocated
    once."""
    out = np.empty((old.shape[0] + n,) + old.shape[1:], old.dtype)
    out[:old.shape[0]] = old
    if rows is not None:
        out[old.shape[0]:] = rows
    return out


class System:
    """A soft-sphere DEM system in a box.

    Parameters
    ----------
    box : sequence of 3 float
        Box lengths (Lx, Ly, Lz) [m]; the box is [0, Lx] x [0, Ly] x [0, Lz].
        Axes as in the seed: x streamwise, y normal to the force plate (up),
        z spanwise.
    periodic : sequence of 3 bool
        Periodic axes.  A particle leaving the box along a non-periodic axis
        stops the run with :class:`basalseis.SimulationError`.
    gravity : sequence of 3 float
        Gravitational acceleration [m s^-2]; can be changed between runs
        (chutes rotate it).
    material : Material
        Contact material; default ``Material(0.005, 1050.0)`` (the seed's 5 mm
        grains).
    dt_factor : float
        Steps per binary collision: ``dt = t_col / dt_factor`` (seed Table 1:
        50).  Below :meth:`Material.min_dt_factor` a ``ValueError`` is raised.
    skin : float, optional
        Verlet-list skin [m]; default 0.1 diameter.

    Notes
    -----
    The time step is computed from the smallest free particle present: for
    particles of the material's diameter it is ``material.timestep(dt_factor)``;
    a smaller particle (radius r) shortens it by ``(r / R)^(3/2)`` (kn is the
    same for all contacts, so t_col scales with the square root of the mass).

    Examples
    --------
    >>> import numpy as np, basalseis
    >>> mat = basalseis.Material(0.005, 1050.0)
    >>> sim = basalseis.dem.System(box=(0.05, 0.05, 0.05), material=mat,
    ...                            gravity=(0.0, 0.0, 0.0))
    >>> sim.add_particles([[0.02, 0.025, 0.025], [0.03, 0.025, 0.025]], 0.0025,
    ...                   velocity=[[1.0, 0, 0], [-1.0, 0, 0]])
    >>> sim.run(duration=1e-3)
    """

    def __init__(self, box, periodic=(False, False, False), gravity=(0.0, -9.81, 0.0),
                 material=None, dt_factor=50, skin=None):
        self.box = _vector3("box", box)
        if np.any(self.box <= 0):
            raise ValueError(f"box lengths must be > 0 m, got {self.box.tolist()}")
        periodic = tuple(periodic)
        if len(periodic) != 3 or not all(isinstance(p, (bool, np.bool_)) for p in periodic):
            raise TypeError(f"periodic must be 3 booleans, got {periodic!r}")
        self.periodic = np.array(periodic, dtype=np.bool_)
        self.gravity = gravity
        if material is None:
            material = Material(0.005, 1050.0)
        if not isinstance(material, Material):
            raise TypeError(f"material must be a basalseis.Material, got {type(material).__name__}")
        self.material = material
        material.timestep(dt_factor)  # validates dt_factor
        self.dt_factor = float(dt_factor)
        if skin is None:
            skin = DEFAULT_SKIN * material.diameter
        self.skin = checks.number(skin, "skin", "m", above=0.0)
        #: Run the steps between list builds in one parallel region
        #: (:func:`basalseis.dem.engine.step_block`; same bits as False, which
        #: opens two regions per step).  False where ``sched_yield`` is missing.
        self.one_region = atomics.AVAILABLE
        self._block_steps = 0  # steps run by step_block (tests check that it ran)
        self.time = 0.0
        self.step = 0
        self.rebuilds = 0
        n = 0
        self._x = np.zeros((n, 3))
        self._v = np.zeros((n, 3))
        self._w = np.zeros((n, 3))
        self._f = np.zeros((n, 3))
        self._tq = np.zeros((n, 3))
        self._radius = np.zeros(n)
        self._fixed = np.zeros(n, dtype=np.bool_)
        self._invm = np.zeros(n)
        self._invi = np.zeros(n)
        self._wall_axis = np.zeros(0, dtype=np.int64)
        self._wall_pos = np.zeros(0)
        self._wall_sign = np.zeros(0)
        self._wall_force = np.zeros((0, 3))
        self._start = np.zeros(1, dtype=np.int64)
        self._nbr = np.zeros(0, dtype=np.int32)
        self._hist = np.zeros((0, 3))
        self._touch = np.zeros(0, np.bool_)
        self._wall_hist = np.zeros((0, 3))
        # scratch of a run: the accelerations the dashpots predict with (engine.advance)
        self._acc = np.zeros((0, 6))
        self._x_build = np.zeros((0, 3))  # positions at the last list build
        self._dirty = True
        self._dt = None
        self._dt_override = None
        self._plate_idx = np.zeros(0, np.int64)
        self._plate_tile = np.zeros(0, np.int64)
        self.plate_tiles = (1, 1)
        self._tile_now = np.zeros((1, 3))
        self._tile_acc = np.zeros((1, 3))
        self._rigid_idx = np.zeros(0, np.int64)
        self._rigid = np.zeros(RIGID_SIZE)
        self._rigid[3] = 1.0
        # fluid (dry: empty arrays, and no fluid code runs)
        self.fluid = None
        self._fluid_params = np.zeros(fluid_kernels.P_SIZE)
        self._fluid_cells = np.zeros((0, fluid_kernels.C_SIZE))
        self._fluid_diag = np.zeros(fluid_kernels.D_SIZE)
        self._fext = np.zeros((0, 3))

    # --- set-up ---------------------------------------------------------------
    @property
    def gravity(self):
        """Gravitational acceleration (3,) [m s^-2]."""
        return self._gravity.copy()

    @gravity.setter
    def gravity(self, value):
        self._gravity = _vector3("gravity", value)

    def add_particles(self, positions, radius, velocity=None, omega=None, fixed=None):
        """Add spheres.

        Parameters
        ----------
        positions : array (N, 3)
            Centres [m], inside the box (periodic axes are wrapped).
        radius : float or array (N,)
            Radii [m], > 0.
        velocity : array (N, 3) or (3,), optional
            Velocities [m s^-1]; default zero.
        omega : array (N, 3) or (3,), optional
            Angular velocities [rad s^-1]; default zero.
        fixed : bool or array (N,) of bool, optional
            Fixed (frozen) particles take part in contacts but never move
            (the seed's bumpy plates); default False.

        Raises
        ------
        ValueError
            Mismatched shapes, non-finite values, radius <= 0, centres outside
            the box, or initial overlaps above 1 % of a diameter.
        """
        x = np.asarray(positions, dtype=float)
        if x.ndim == 1 and x.shape == (3,):
            x = x[None, :]
        if x.ndim != 2 or x.shape[1] != 3:
            raise ValueError(f"positions must have shape (N, 3), got {x.shape}")
        n = x.shape[0]
        if n == 0:
            raise ValueError("positions holds no particle (shape (0, 3)); give at least one row (m)")
        if not np.all(np.isfinite(x)):
            raise ValueError("positions must be finite")
        r = _per_particle("radius", radius, n, 0, copy=False)
        if np.any(r <= 0):
            raise ValueError("radius must be > 0 m for every particle")
        v = _per_particle("velocity", velocity, n, 3, copy=False)
        w = _per_particle("omega", omega, n, 3, copy=False)
        if fixed is None:
            fx = np.zeros(n, dtype=np.bool_)
        else:
            fx = np.asarray(fixed)
            if fx.ndim == 0:
                fx = np.full(n, bool(fx))
            if fx.shape != (n,) or fx.dtype.kind not in "bi":
                raise ValueError(f"fixed must be a bool or a bool array of shape ({n},)")
            fx = fx.astype(np.bool_)
        # each array grows once, the new rows written into it: copies of the inputs
        # and temporaries of the size of the particles would raise the peak memory
        # of building a large bed above that of running it
        old_n = self.n_particles
        xs = _grown(self._x, n)
        self._inside_box(x, out=xs[old_n:])  # the ValueError before any state changes
        vs = _grown(self._v, n, v)
        ws = _grown(self._w, n, w)
        vs[old_n:][fx] = 0.0
        ws[old_n:][fx] = 0.0
        mass = self.material.density * 4.0 / 3.0 * np.pi * r**3
        invm = _grown(self._invm, n)
        np.divide(1.0, mass, out=invm[old_n:])
        invi = _grown(self._invi, n)
        np.divide(1.0, 0.4 * mass * r**2, out=invi[old_n:])
        invm[old_n:][fx] = 0.0
        invi[old_n:][fx] = 0.0
        self._x, self._v, self._w, self._invm, self._invi = xs, vs, ws, invm, invi
        self._f = _grown(self._f, n, 0.0)
        self._tq = _grown(self._tq, n, 0.0)
        self._radius = _grown(self._radius, n, r)
        self._fixed = _grown(self._fixed, n, fx)
        nw = len(self._wall_axis)
        if self.material.frictional and nw:
            self._wall_hist = np.concatenate([self._wall_hist, np.zeros((n * nw, 3))])
        self._dt = None
        self._dirty = True
        try:
            self._check_geometry()
            self._check_overlaps()
        except ValueError:
            self._truncate(old_n)
            raise

    def add_wall(self, axis, position, normal=1):
        """Add a flat, fixed, frictional wall perpendicular to an axis.

        Parameters
        ----------
        axis : {"x", "y", "z"} or int
            Axis normal to the wall (must not be periodic).
        position : float
            Wall coordinate along ``axis`` [m].
        normal : {+1, -1}
            Side on which particles live: +1 above (coordinate > position).

        Notes
        -----
        Wall contacts follow the same law as particle contacts with the
        particle's own mass as effective mass.  Adding a wall clears the
        tangential history of existing wall contacts.
        """
        a = _AXES.get(axis, axis) if isinstance(axis, str) else axis
        if a not in (0, 1, 2):
            raise ValueError(f"axis must be 'x', 'y', 'z' or 0-2, got {axis!r}")
        if self.periodic[a]:
            raise ValueError(f"axis {'xyz'[a]} is periodic; a wall needs a non-periodic axis")
        if normal not in (1, -1):
            raise ValueError(f"normal must be +1 or -1, got {normal!r}")
        if not (0.0 <= float(position) <= self.box[a]):
            raise ValueError(f"position must lie in the box (0 to {self.box[a]:g} m)")
        self._wall_axis = np.append(self._wall_axis, np.int64(a))
        self._wall_pos = np.append(self._wall_pos, float(position))
        self._wall_sign = np.append(self._wall_sign, float(normal))
        self._wall_force = np.zeros((len(self._wall_axis), 3))
        nw = len(self._wall_axis)
        self._wall_hist = np.zeros((self.n_particles * nw if self.material.frictional else 0, 3))
        self._dirty = True

    def _truncate(self, n):
        for name in ("_x", "_v", "_w", "_f", "_tq", "_radius", "_fixed", "_invm", "_invi"):
            setattr(self, name, getattr(self, name)[:n])
        nw = len(self._wall_axis)
        if self.material.frictional and nw:
            self._wall_hist = self._wall_hist[: n * nw]

    def _cutoff(self):
        return 2.0 * float(self._radius.max()) + self.skin

    def _check_geometry(self):
        cut = self._cutoff()
        for a in range(3):
            if self.periodic[a] and self.box[a] <= 2.0 * cut:
                raise ValueError(
                    f"box along periodic axis {'xyz'[a]} ({self.box[a]:g} m) must exceed two "
                    f"contact cutoffs (2 x {cut:g} m) for the minimum-image convention")

    def _check_overlaps(self):
        start, nbr, _ = build(self._x, self._radius, self._fixed, self.box, self.periodic,
                              cells_for(self.box, self._cutoff()), 0.0,
                              np.zeros(1, np.int64), np.zeros(0, np.int32), np.zeros((0, 3)),
                              np.zeros(0, np.bool_), False)[:3]
        rel, i, j = worst_overlap(self._x, self._radius, start, nbr, self.box, self.periodic)
        if rel > OVERLAP_TOLERANCE:
            raise ValueError(
                f"positions: particles {i} and {j} overlap by {100 * rel:.3g} % of a "
                f"diameter (at most {100 * OVERLAP_TOLERANCE:g} % accepted)")

    # --- state ----------------------------------------------------------------
    @property
    def n_particles(self):
        """Number of particles (free and fixed)."""
        return self._x.shape[0]

    @property
    def positions(self):
        """Centres (N, 3) [m] (a copy)."""
        return self._x.copy()

    @positions.setter
    def positions(self, value):
        x = _per_particle("positions", value, self.n_particles, 3)
        self._x[:] = self._inside_box(x)
        self._dirty = True

    def _inside_box(self, x, out=None):
        """Positions wrapped on periodic axes, a copy (or into ``out``); ValueError
        outside a closed axis."""
        if out is None:
            x = np.array(x, dtype=float)
        else:
            out[...] = x
            x = out
        for a in range(3):
            if self.periodic[a]:
                x[:, a] = np.mod(x[:, a], self.box[a])
                x[x[:, a] >= self.box[a], a] = 0.0  # np.mod(-tiny, L) rounds to L
            elif np.any((x[:, a] < 0) | (x[:, a] > self.box[a])):
                bad = int(np.flatnonzero((x[:, a] < 0) | (x[:, a] > self.box[a]))[0])
                raise ValueError(f"positions: particle {bad} lies outside the box along "
                                 f"{'xyz'[a]} (allowed 0 to {self.box[a]:g} m)")
        return x

    @property
    def velocities(self):
        """Velocities (N, 3) [m s^-1] (a copy)."""
        return self._v.copy()

    @velocities.setter
    def velocities(self, value):
        v = _per_particle("velocities", value, self.n_particles, 3)
        v[self._fixed] = 0.0
        self._v[:] = v
        self._dirty = True

    @property
    def omegas(self):
        """Angular velocities (N, 3) [rad s^-1] (a copy)."""
        return self._w.copy()

    @omegas.setter
    def omegas(self, value):
        w = _per_particle("omegas", value, self.n_particles, 3)
        w[self._fixed] = 0.0
        self._w[:] = w
        self._dirty = True

    @property
    def radius(self):
        """Radii (N,) [m] (a copy)."""
        return self._radius.copy()

    @property
    def fixed(self):
        """Fixed-particle mask (N,) (a copy)."""
        return self._fixed.copy()

    @property
    def masses(self):
        """Particle masses (N,) [kg]."""
        return self.material.density * 4.0 / 3.0 * np.pi * self._radius**3

    @property
    def forces(self):
        """Contact force on each particle at the current step (N, 3) [N].

        Gravity is not included.  For fixed particles this is the force the
        flow exerts on them (summed over a frozen plate: the basal force).
        """
        self._ensure_forces()
        return self._f.copy()

    @property
    def torques(self):
        """Contact torque on each particle (N, 3) [N m]."""
        self._ensure_forces()
        return self._tq.copy()

    @property
    def wall_forces(self):
        """Force exerted by the particles on each planar wall (n_walls, 3) [N]."""
        self._ensure_forces()
        return self._wall_force.copy()

    @property
    def dt(self):
        """Time step [s]: ``t_col / dt_factor`` for the smallest free particle."""
        if self._dt_override is not None:
            return self._dt_override
        if self._dt is None:
            dt = self.material.timestep(self.dt_factor)
            free = ~self._fixed
            if np.any(free):
                rmin = float(self._radius[free].min())
                if rmin < self.material.radius:
                    dt *= (rmin / self.material.radius) ** 1.5
            self._dt = dt
        return self._dt

    def set_timestep(self, dt):
        """Fix the time step [s] instead of ``t_col / dt_factor`` (``None`` resets).

        Used by :func:`basalseis.simulate` to fit a whole number of steps into
        each sample interval.  ``dt`` may not exceed the stable step
        ``t_col / Material.min_dt_factor()`` of the smallest free particle.
        """
        if dt is None:
            self._dt_override = None
            return
        saved, self._dt_override = self._dt_override, None
        stable = self.dt * self.dt_factor / self.material.min_dt_factor()
        self._dt_override = saved
        if not (isinstance(dt, (int, float)) and math.isfinite(dt) and 0 < dt <= stable):
            raise ValueError(f"dt must be in (0, {stable:.4g}] s (the stability bound), got {dt!r}")
        self._dt_override = float(dt)

    def set_force_plate(self, indices, tiles=(4, 4)):
        """Declare fixed particles as the force plate, recorded per tile.

        Parameters
        ----------
        indices : array of int
            Fixed particles forming the plate.
        tiles : (int, int)
            Tiles along x and z: the plate is split into equal rectangles of the
            box's x-z cross-section, and each particle counts in the tile of its
            centre.
        """
        idx = np.asarray(indices, dtype=np.int64)
        if idx.ndim != 1 or idx.size == 0 or idx.min() < 0 or idx.max() >= self.n_particles:
            raise ValueError("indices must be a non-empty list of particle indices")
        if not np.all(self._fixed[idx]):
            raise ValueError("indices: force-plate particles must be fixed")
        ntx, ntz = (int(t) for t in tiles)
        if ntx < 1 or ntz < 1:
            raise ValueError(f"tiles must be two integers >= 1, got {tiles!r}")
        tx = np.clip((self._x[idx, 0] / self.box[0] * ntx).astype(np.int64), 0, ntx - 1)
        tz = np.clip((self._x[idx, 2] / self.box[2] * ntz).astype(np.int64), 0, ntz - 1)
        self._plate_idx = idx
        self._plate_tile = tx * ntz + tz
        self.plate_tiles = (ntx, ntz)
        self._tile_now = np.zeros((ntx * ntz, 3))
        self._tile_acc = np.zeros((ntx * ntz, 3))
        self._dirty = True

    def set_top_plate(self, indices, velocity_x, pressure, mass, damping=0.0, damping_time=0.0):
        """Make fixed particles a rigid top plate: sheared in x, pressed in y.

        The plate moves as one body: ``v_x = velocity_x`` (prescribed), ``v_z = 0``,
        and ``M dv_y/dt = F_c,y - pressure * Lx * Lz - damping * (v_y - v_slow)``
        with ``F_c`` the contact force of the grains on it and ``v_slow`` the
        plate's y velocity low-passed over ``damping_time`` (see
        :mod:`basalseis.dem.plates`); gravity does not act on it, so
        ``pressure`` is the whole confining stress.

        Parameters
        ----------
        indices : array of int
            Fixed particles forming the plate.
        velocity_x : float
            Plate velocity along x [m s^-1].
        pressure : float
            Confining pressure [Pa], >= 0.
        mass : float
            Plate mass M [kg], > 0.
        damping : float
            Damper on the plate's y motion [N s m^-1], >= 0.
        damping_time : float
            Low-pass time tau of ``v_slow`` [s], >= 0; 0 (default) damps
            ``v_y`` itself.
        """
        idx = np.asarray(indices, dtype=np.int64)
        if idx.ndim != 1 or idx.size == 0 or idx.min() < 0 or idx.max() >= self.n_particles:
            raise ValueError("indices must be a non-empty list of particle indices")
        if not np.all(self._fixed[idx]):
            raise ValueError("indices: top-plate particles must be fixed")
        velocity_x = checks.number(velocity_x, "velocity_x", "m/s")
        pressure = checks.number(pressure, "pressure", "Pa", at_least=0.0)
        mass = checks.number(mass, "mass", "kg", above=0.0)
        damping = checks.number(damping, "damping", "N s/m", at_least=0.0)
        damping_time = checks.number(damping_time, "damping_time", "s", at_least=0.0)
        self._rigid_idx = idx
        rigid = np.zeros(RIGID_SIZE)
        rigid[0] = velocity_x
        rigid[3] = mass
        rigid[4] = -pressure * self.box[0] * self.box[2]
        rigid[5] = damping
        rigid[13] = 1.0 / damping_time if damping_time > 0 else 0.0
        self._rigid = rigid
        self._v[idx] = (velocity_x, 0.0, 0.0)
        self._dirty = True

    def set_top_plate_absorber(self, mass, stiffness, damping):
        """Tie a tuned mass damper to the top plate (y only; see :mod:`basalseis.dem.plates`).

        A point mass ``mass`` on a spring ``stiffness`` and a dashpot
        ``damping`` to the plate, starting at rest relative to it (unstretched,
        moving with the plate).  ``mass = 0`` removes it.  Call after
        :meth:`set_top_plate`; :func:`basalseis.scenes.tune_absorber` gives
        Den Hartog's values for a measured plate resonance.

        Parameters
        ----------
        mass : float
            Absorber mass m_a [kg], >= 0.
        stiffness : float
            Spring k_a [N m^-1], >= 0.
        damping : float
            Dashpot c_a [N s m^-1], >= 0.
        """
        if self._rigid_idx.size == 0:
            raise ValueError("set_top_plate_absorber: the system has no top plate; call "
                             "set_top_plate first")
        mass = checks.number(mass, "mass", "kg", at_least=0.0)
        stiffness = checks.number(stiffness, "stiffness", "N/m", at_least=0.0)
        damping = checks.number(damping, "damping", "N s/m", at_least=0.0)
        r = self._rigid
        r[14], r[15], r[16] = float(mass), float(stiffness), float(damping)
        r[17], r[18] = 0.0, r[1]
        if mass == 0:
            r[15:19] = 0.0

    def set_top_plate_damper(self, damping, damping_time):
        """Change the top plate's damper, ``- damping * (v_y - v_slow)`` (see :meth:`set_top_plate`).

        Unlike :meth:`set_top_plate`, this keeps the plate's motion and
        everything else: use it to compare dampers from one prepared state.
        ``v_slow`` restarts at the plate's current velocity, so the damper
        carries no force at the first step.

        Parameters
        ----------
        damping : float
            Damper c [N s m^-1], >= 0 (0 removes it).
        damping_time : float
            Low-pass time tau of ``v_slow`` [s], >= 0; 0 damps ``v_y`` itself.
        """
        if self._rigid_idx.size == 0:
            raise ValueError("set_top_plate_damper: the system has no top plate; call "
                             "set_top_plate first")
        damping = checks.number(damping, "damping", "N s/m", at_least=0.0)
        damping_time = checks.number(damping_time, "damping_time", "s", at_least=0.0)
        r = self._rigid
        r[5] = float(damping)
        r[12] = r[1] if damping_time > 0 else 0.0
        r[13] = 1.0 / damping_time if damping_time > 0 else 0.0

    @property
    def top_plate_absorber(self):
        """The top plate's absorber: dict of ``mass`` [kg], ``stiffness`` [N/m],
        ``damping`` [N s/m], ``stretch`` u = y_a - y_plate [m] and ``velocity``
        v_a [m/s] (all 0 when there is none)."""
        r = self._rigid
        return {"mass": float(r[14]), "stiffness": float(r[15]), "damping": float(r[16]),
                "stretch": float(r[17]), "velocity": float(r[18])}

    def set_fluid(self, fluid):
        """Fill the box with a liquid, two-way coupled to the grains.

        The fluid is resolved in y on slabs of ``fluid.cell_size`` diameters
        and averaged over x and z (see :mod:`basalseis.dem.fluid` and
        :mod:`basalseis.dem.fluid_kernels`); it starts at rest with a hydrostatic
        pressure gradient along gravity's y component.  x and z must be
        periodic.  Free grains then feel drag, buoyancy and the
        pore-pressure gradient; fixed grains feel nothing but drag on the
        fluid.  Particles added later are not covered: add the fluid last.

        Parameters
        ----------
        fluid : basalseis.Fluid or None
            ``None`` removes the fluid (dry again).
        """
        from .fluid import Fluid

        if fluid is None:
            self.fluid = None
            self._fext = np.zeros((0, 3))
            self._fluid_cells = np.zeros((0, fluid_kernels.C_SIZE))
            self._dirty = True
            return
        if not isinstance(fluid, Fluid):
            raise TypeError(f"fluid must be a basalseis.Fluid, got {type(fluid).__name__}")
        if not (self.periodic[0] and self.periodic[2]) or self.periodic[1]:
            raise ValueError("a fluid needs a box periodic in x and z and bounded in y "
                             f"(periodic = {self.periodic.tolist()})")
        if self.n_particles == 0:
            raise ValueError("add the particles before the fluid")
        if len(self._wall_axis) and np.any(self._wall_axis != 1):
            raise ValueError("a fluid allows planar walls normal to y only")
        fluid.check_grains(self.material.density, stacklevel=2)
        d = self.material.diameter
        params, cells, diag = fluid_kernels.new_state(
            self._x, self._v, self._radius, self.box, fluid.density, fluid.viscosity,
            fluid.cell_size * d, 1, self._gravity)
        self.fluid = fluid
        self._fluid_params, self._fluid_cells, self._fluid_diag = params, cells, diag
        self._fext = np.zeros((self.n_particles, 3))
        self._dirty = True

    @property
    def fluid_substeps(self):
        """DEM steps per fluid step: ``round(dt_f / dt)``, at least 1 (0 when dry)."""
        if self.fluid is None:
            return 0
        return max(1, int(round(self.fluid.fluid_time_step(self.material.diameter) / self.dt)))

    @property
    def fluid_profile(self):
        """The fluid's slab fields, a dict of arrays (K,) or (K, 3) (``None`` when dry).

        ``y`` slab centres [m]; ``solid_fraction`` eps_s [-]; ``fluid_fraction``
        eps_f [-]; ``velocity`` (K, 3) fluid velocity [m s^-1];
        ``pressure_gradient`` dP/dy [Pa m^-1]; ``momentum`` (K, 3) fluid
        momentum per slab [kg m s^-1] (y: from the kinematic u_y).
        """
        if self.fluid is None:
            return None
        fk = fluid_kernels
        c = self._fluid_cells
        h = self._fluid_params[fk.P_H]
        vol = self._fluid_params[fk.P_AREA] * h
        vel = c[:, [fk.C_UX, fk.C_UY, fk.C_UZ]].copy()
        mass = self.fluid.density * c[:, fk.C_EPS_F] * vol
        mom = np.stack([c[:, fk.C_MX], mass * vel[:, 1], c[:, fk.C_MZ]], axis=1)
        return {"y": (np.arange(len(c)) + 0.5) * h, "solid_fraction": c[:, fk.C_EPS_S].copy(),
                "fluid_fraction": c[:, fk.C_EPS_F].copy(), "velocity": vel,
                "pressure_gradient": c[:, fk.C_DPDY].copy(), "momentum": mom}

    @property
    def fluid_forces(self):
        """Fluid force on each particle at the current step (N, 3) [N] (zeros when dry)."""
        self._ensure_forces()
        if self.fluid is None:
            return np.zeros((self.n_particles, 3))
        return self._fext.copy()

    def fluid_momentum(self):
        """Momentum of the fluid along x and z (3,) [kg m s^-1] (y: 0, quasi-static).

        Includes what the grains took from the fluid since the last fluid
        step (the slabs' pending accounts).  Then, step by step, the change
        of this plus the grains' momentum at the next half step (``m v +
        dt/2 F_fluid``: velocity Verlet applies each step's fluid force in
        two half kicks, the fluid books it once) equals the external
        impulses: :attr:`fluid_wall_impulse`, :attr:`fluid_plate_impulse`,
        gravity and the contact forces of fixed grains and walls.  A state
        change that re-evaluates forces (setting positions or velocities)
        adds an unbooked dt/2 F_fluid.
        """
        if self.fluid is None:
            return np.zeros(3)
        fk = fluid_kernels
        c = self._fluid_cells
        return np.array([np.sum(c[:, fk.C_MX] - c[:, fk.C_JX]), 0.0,
                         np.sum(c[:, fk.C_MZ] - c[:, fk.C_JZ])])

    @property
    def fluid_wall_impulse(self):
        """Impulse of the floor's viscous stress on the fluid since it was set (3,) [N s]."""
        fk = fluid_kernels
        d = self._fluid_diag
        return np.array([d[fk.D_WALL_X], d[fk.D_WALL_Y], d[fk.D_WALL_Z]])

    @property
    def fluid_plate_impulse(self):
        """Impulse of the fixed grains (plates) on the fluid since it was set (3,) [N s].

        Minus the drag the fluid exerted on them: momentum the plates take out
        of the fluid, which with :attr:`fluid_wall_impulse` and gravity closes
        the fluid's momentum budget.
        """
        fk = fluid_kernels
        d = self._fluid_diag
        return np.array([d[fk.D_FIXED_X], d[fk.D_FIXED_Y], d[fk.D_FIXED_Z]])

    @property
    def top_plate(self):
        """Top-plate state: dict of velocity (3,) [m/s], height change [m], contact
        force (2,) [N]."""
        r = self._rigid
        return {"velocity": r[0:3].copy(), "height": float(r[9]),
                "contact_force": r[10:12].copy()}

    @property
    def plate_force(self):
        """Contact force on the force-plate particles, summed (3,) [N] (on the plate)."""
        self._ensure_forces()
        return self._f[self._plate_idx].sum(axis=0)

    def record(self, n_samples, steps_per_sample):
        """Run ``n_samples * steps_per_sample`` steps, sampling the force plate.

        Returns
        -------
        dict
            ``inst`` and ``mean`` (n_samples, ntiles, 3): tile forces on the
            plate at each sample instant and averaged over each interval [N];
            ``wall`` (n_samples, 7): count and velocity moments of grains
            touching the plate (see :func:`basalseis.dem.plates.wall_kinematics`);
            ``top`` (n_samples, 4): top-plate height change [m], v_y [m/s],
            contact force x, y [N].
        """
        if len(self._plate_idx) == 0:
            raise ValueError("no force plate: call set_force_plate first")
        n_samples, steps_per_sample = int(n_samples), int(steps_per_sample)
        if n_samples < 0 or steps_per_sample < 1:
            raise ValueError("n_samples must be >= 0 and steps_per_sample >= 1")
        ntiles = self._tile_now.shape[0]
        rec = (np.int64(steps_per_sample), np.zeros((n_samples, ntiles, 3)),
               np.zeros((n_samples, ntiles, 3)), np.zeros((n_samples, 7)),
               np.zeros((n_samples, 4)), np.zeros(self.n_particles, np.int64),
               np.zeros(1, np.int64))
        self._tile_acc[:] = 0.0
        self._advance(n_samples * steps_per_sample, rec)
        return {"inst": rec[1], "mean": rec[2], "wall": rec[3], "top": rec[4]}

    # --- checkpoints ------------------------------------------------------------
    _STATE_ARRAYS = ("_x", "_v", "_w", "_f", "_tq", "_radius", "_fixed", "_invm", "_invi",
                     "_wall_axis", "_wall_pos", "_wall_sign", "_wall_force", "_start", "_nbr",
                     "_hist", "_touch", "_wall_hist", "_plate_idx", "_plate_tile", "_tile_now",
                     "_tile_acc", "_rigid_idx", "_rigid", "_x_build", "_gravity",
                     "_fluid_params", "_fluid_cells", "_fluid_diag", "_fext")

    def get_state(self):
        """Everything needed to continue this run bit for bit, as a dict of arrays.

        Bit for bit on the same number of threads (and the same threading
        layer and OpenMP spin setting, which move the one-thread threshold,
        ``basalseis._numba``).

        The neighbour list, tangential histories and the forces of the last
        step are included, so :meth:`set_state` resumes without re-evaluating
        anything (a fresh force evaluation would differ in the last bits).
        """
        self._ensure_forces()
        state = {name: getattr(self, name).copy() for name in self._STATE_ARRAYS}
        state["_scalars"] = np.array([self.time, self.step, self.rebuilds,
                                      -1.0 if self._dt_override is None else self._dt_override])
        state["_tiles"] = np.array(self.plate_tiles, np.int64)
        return state

    def set_state(self, state):
        """Restore a state from :meth:`get_state` into a system built the same way."""
        self._check_fluid_state(state)
        for name in self._STATE_ARRAYS:
            if name in state:  # fluid arrays are absent from older checkpoints
                setattr(self, name, np.array(state[name]))
        if "_touch" not in state:  # checkpoints before the contact flags
            self._touch = self._overlapping_pairs()
            if self._hist.shape[0]:
                self._hist[~self._touch] = 0.0
        if self._rigid.size < RIGID_SIZE:  # checkpoints before the damper or the absorber
            self._rigid = np.concatenate([self._rigid, np.zeros(RIGID_SIZE - self._rigid.size)])
        time, step, rebuilds, dt = state["_scalars"]
        self.time, self.step, self.rebuilds = float(time), int(step), int(rebuilds)
        self._dt_override = None if dt < 0 else float(dt)
        self._dt = None
        self.plate_tiles = tuple(int(t) for t in state["_tiles"])
        nchunk, bounds = self._layout()
        n = self.n_particles
        self._ncell = cells_for(self.box, self._cutoff())
        self._bounds = bounds
        self._rows, self._fhalo, self._thalo = engine._row_chunks(self._start, self._nbr, nchunk)
        self._wall_fbuf = np.zeros((nchunk, len(self._wall_axis), 3))
        self._on_plate = np.zeros(n, np.bool_)
        self._on_plate[self._plate_idx] = True
        self._dirty = False

    def _overlapping_pairs(self):
        """Which listed pairs overlap at the current positions (bool, one per pair).

        After a step this is what the contact flags hold, so it rebuilds them
        for a checkpoint written before they existed."""
        touch = np.zeros(len(self._nbr), np.bool_)
        overlapping(self._x, self._radius, self._start, self._nbr, self.box, self.periodic,
                    touch)
        return touch

    def _check_fluid_state(self, state):
        """A wet state needs this system's fluid, a dry one no fluid."""
        fk = fluid_kernels
        wet = "_fext" in state and np.asarray(state["_fext"]).shape[0] > 0
        if wet and self.fluid is None:
            raise ValueError("the state holds a fluid but this system is dry: call set_fluid "
                             "with the run's Fluid before set_state")
        if not wet and self.fluid is not None:
            raise ValueError("the state is dry but this system has a fluid: a dry run cannot "
                             "be resumed submerged (call set_fluid(None) or start afresh)")
        if wet:
            params = np.asarray(state["_fluid_params"])
            mine = self._fluid_params
            same = all(math.isclose(params[k], mine[k], rel_tol=1e-12)
                       for k in (fk.P_RHO, fk.P_ETA, fk.P_H))
            cells = np.asarray(state["_fluid_cells"])
            if not same or cells.shape != self._fluid_cells.shape \
                    or np.asarray(state["_fext"]).shape[0] != len(state["_x"]):
                raise ValueError(
                    f"the state's fluid (density {params[fk.P_RHO]:g} kg/m^3, viscosity "
                    f"{params[fk.P_ETA]:g} Pa s, {cells.shape[0]} slabs) differs from this "
                    f"system's ({mine[fk.P_RHO]:g} kg/m^3, {mine[fk.P_ETA]:g} Pa s, "
                    f"{self._fluid_cells.shape[0]} slabs)")

    def kinetic_energy(self):
        """Translational plus rotational kinetic energy of free particles [J]."""
        free = ~self._fixed
        m = self.masses[free]
        r = self._radius[free]
        trans = 0.5 * np.sum(m * np.sum(self._v[free] ** 2, axis=1))
        rot = 0.5 * np.sum(0.4 * m * r**2 * np.sum(self._w[free] ** 2, axis=1))
        return float(trans + rot)

    def elastic_energy(self):
        """Elastic energy stored in the contact springs [J] (normal and tangential)."""
        self._ensure_forces()
        return float(engine.elastic_energy(
            self._x, self._radius, self._start, self._nbr, self._hist, self.box, self.periodic,
            self.material.kn, self.material.kt, self.material.frictional, self._wall_axis,
            self._wall_pos, self._wall_sign, self._wall_hist, self._fixed))

    def contacts(self):
        """The particle--particle contacts at the current step, with their forces.

        Every overlapping pair once (fixed--fixed pairs never interact; flat
        walls from :meth:`add_wall` are not listed).  The force is the contact
        law of :mod:`basalseis.dem.contact` evaluated at the current state
        without advancing the tangential springs; it differs from the force
        of the last step only by the contact-edge corrections and the
        dashpots' velocity prediction (see :mod:`basalseis.dem.network`).
        Listing contacts does not change the run.

        Returns
        -------
        dict of numpy.ndarray
            ``i``, ``j`` (M,) int64: the two particles (``i < j``);
            ``branch`` (M, 3): vector from the centre of ``i`` to the centre
            of ``j``, minimum image [m]; ``force`` (M, 3): force on ``i``
            exerted by ``j`` [N] (``j`` receives the opposite);
            ``normal_force`` (M,): scalar normal force, positive repulsive
            [N]; ``overlap`` (M,) [m].
        """
        from .network import list_contacts

        self._ensure_forces()
        cap = len(self._nbr)
        out = {"i": np.zeros(cap, np.int64), "j": np.zeros(cap, np.int64),
               "branch": np.zeros((cap, 3)), "force": np.zeros((cap, 3)),
               "normal_force": np.zeros(cap), "overlap": np.zeros(cap)}
        mat = self.material
        m = list_contacts(self._x, self._v, self._w, self._radius, self._invm, self._start,
                          self._nbr, self._hist, self.box, self.periodic, mat.kn,
                          mat.damping_factor, mat.kt, mat.etat_ratio, mat.friction,
                          mat.frictional, np.zeros((1, 3)), out["i"], out["j"],
                          out["branch"], out["force"], out["normal_force"], out["overlap"])
        return {key: value[:m].copy() for key, value in out.items()}

    def potential_energy(self):
        """Gravitational potential energy of free particles, -sum m g.x [J]."""
        free = ~self._fixed
        return float(-np.sum(self.masses[free] * (self._x[free] @ self._gravity)))

    def momentum(self):
        """Total linear momentum of free particles (3,) [kg m s^-1]."""
        free = ~self._fixed
        return (self.masses[free][:, None] * self._v[free]).sum(axis=0)

    # --- running --------------------------------------------------------------
    def _threads(self):
        """Threads this system runs on: all of Numba's, or one for small systems."""
        if _on_tbb():
            smallest = PARALLEL_MIN_PARTICLES_TBB  # OpenMP's spin setting does not apply
        elif _numba.SPIN:
            smallest = PARALLEL_MIN_PARTICLES_SPIN
        else:
            smallest = PARALLEL_MIN_PARTICLES
        if self.n_particles < smallest:
            return 1
        return numba.get_num_threads()

    def _layout(self):
        nchunk = max(1, min(self._threads(), self.n_particles))
        bounds = np.linspace(0, self.n_particles, nchunk + 1).astype(np.int64)
        return nchunk, bounds

    def _rebuild(self):
        mat = self.material
        self._ncell = cells_for(self.box, self._cutoff())
        self._start, self._nbr, self._hist, self._touch = build(
            self._x, self._radius, self._fixed, self.box, self.periodic, self._ncell,
            self.skin, self._start, self._nbr, self._hist, self._touch, mat.frictional)
        if self._x_build.shape == self._x.shape:
            self._x_build[...] = self._x  # in place: no second copy at the peak
        else:
            self._x_build = self._x.copy()
        self.rebuilds += 1

    def _prepare(self):
        """Rebuild lists and buffers and evaluate forces after any change of state."""
        if self.n_particles == 0:
            raise ValueError("the system has no particles: call add_particles first")
        nchunk, bounds = self._layout()
        if not self._dirty and self._bounds.shape == bounds.shape:
            return
        self._check_geometry()
        self._rebuild()
        # contact flags: "overlapped at the last force evaluation", which is now;
        # a spring of a pair that no longer touches (moved by the positions
        # setter) is dropped with it
        overlapping(self._x, self._radius, self._start, self._nbr, self.box, self.periodic,
                    self._touch)  # in place: the list was just built
        if self._hist.shape[0]:
            self._hist[~self._touch] = 0.0
        self._bounds = bounds
        # the pair loop's chunks and their halos (engine.pair_forces): f and tq take
        # each chunk's forces where no earlier chunk writes, the halos the rest
        self._rows, self._fhalo, self._thalo = engine._row_chunks(self._start, self._nbr, nchunk)
        n = self.n_particles
        nw = len(self._wall_axis)
        self._wall_fbuf = np.zeros((nchunk, nw, 3))
        status = np.zeros(4, np.int64)
        threads = numba.get_num_threads()
        numba.set_num_threads(self._threads())
        try:
            self._evaluate(status)
        finally:
            numba.set_num_threads(threads)
        if self.fluid is not None:
            if self._fext.shape[0] != n:
                raise ValueError("particles were added after the fluid: call set_fluid again")
            fluid_kernels.fluid_forces(self._x, self._v, self._radius, self._fixed,
                                       self._fluid_params, self._fluid_cells, self._fext, 0.0,
                                       self._fluid_diag)
        self._wall_force = self._wall_fbuf.sum(axis=0)
        if len(self._rigid_idx):
            self._rigid[10:12] = self._f[self._rigid_idx, :2].sum(axis=0)
        self._on_plate = np.zeros(n, np.bool_)
        self._on_plate[self._plate_idx] = True
        self._dirty = False
        self._raise_for(status, self.step)

    def _acc_scratch(self):
        """The (N, 6) scratch of the accelerations a run predicts with, kept between
        runs rather than allocated by every run and every force evaluation."""
        if self._acc.shape[0] != self.n_particles:
            self._acc = np.empty((self.n_particles, 6))
        return self._acc

    def _evaluate(self, status):
        mat = self.material
        engine.evaluate_forces(
            self._x, self._v, self._w, self._f, self._tq, self._acc_scratch(), self._invm, self._invi, self._radius,
            self._fixed, self._gravity, self.box, self.periodic, self._start, self._nbr,
            self._hist, self._touch, self._rows, self._fhalo, self._thalo, self._bounds, mat.kn,
            mat.damping_factor, mat.kt, mat.etat_ratio, mat.friction, mat.frictional,
            self._wall_axis, self._wall_pos, self._wall_sign, self._wall_hist, self._wall_fbuf,
            status)

    def _ensure_forces(self):
        if self.n_particles and self._dirty:
            self._prepare()

    def _raise_for(self, status, step):
        code = int(status[0])
        if code == 0:
            return
        p = int(status[2])
        if code == 5:
            h = self._fluid_params[fluid_kernels.P_H]
            raise SimulationError(
                f"simulation stopped at step {step} (t = {self.time:.6g} s): "
                f"{engine.STATUS[5]} in fluid slab {p} (y = {(p + 0.5) * h:.4g} m, stability "
                f"number {self._fluid_diag[fluid_kernels.D_STABILITY]:.3g} >= 1); pass a "
                f"shorter Fluid(time_step=...) than {self.fluid_substeps * self.dt:.3g} s",
                step=step, particle=None)
        reason = engine.STATUS.get(code, f"status {code}")
        raise SimulationError(
            f"simulation stopped at step {step} (t = {self.time:.6g} s): particle {p} "
            f"{reason} (position {self._x[p].tolist()} m, velocity {self._v[p].tolist()} m/s). "
            f"Check the time step (dt_factor), stiffness and initial overlaps.",
            step=step, particle=p)

    def run(self, steps=None, duration=None):
        """Advance the simulation.

        Parameters
        ----------
        steps : int, optional
            Number of time steps.
        duration : float, optional
            Simulated time [s]; rounded to the nearest whole number of steps.
            Give exactly one of ``steps`` and ``duration``.

        Raises
        ------
        basalseis.SimulationError
            On a blow-up (non-finite state, overlap above 5 % of a diameter,
            a particle leaving a non-periodic box, or moving more than half
            the skin in one step), naming the step and the particle.
        """
        if (steps is None) == (duration is None):
            raise ValueError("give exactly one of steps and duration")
        if steps is None:
            if not (isinstance(duration, (int, float)) and math.isfinite(duration)
                    and duration >= 0):
                raise ValueError(f"duration must be a finite time >= 0 s, got {duration!r}")
            steps = int(round(duration / self.dt))
        if isinstance(steps, bool) or not isinstance(steps, (int, np.integer)) or steps < 0:
            raise ValueError(f"steps must be an integer >= 0, got {steps!r}")
        self._advance(int(steps), None)

    def _advance(self, steps, record):
        """Run ``steps`` steps in kernel calls of about ``BLOCK_PARTICLE_STEPS`` particle-steps.

        Between calls the system is at a consistent step (``time``, ``step``
        and the arrays agree), so Ctrl-C, which a running kernel cannot see,
        is acted on there: ``KeyboardInterrupt`` within about a second.  A
        record is cut at sample instants, where the engine never fuses a
        step with the next, and its sample counter runs on across calls, so
        the record is the same bits as from one call.
        """
        if steps == 0:
            self._prepare()
            return
        if record is None:
            record = (np.int64(0), np.zeros((0, 1, 3)), np.zeros((0, 1, 3)), np.zeros((0, 7)),
                      np.zeros((0, 4)), np.zeros(1, np.int64), np.zeros(1, np.int64))
        n_per = int(record[0])
        block = max(1, BLOCK_PARTICLE_STEPS // max(1, self.n_particles))
        if n_per > 0:
            block = max(1, block // n_per) * n_per
        with _interrupt_guard() as interrupted:
            done = 0
            while done < steps:
                k = min(block, steps - done)
                kernel = engine.advance_kernel(self.material.frictional, self._fext.shape[0] > 0,
                                               self.one_region)
                with _numba.compile_notice(kernel, "the DEM kernels"):  # silent once compiled
                    self._prepare()
                    self._advance_once(k, record)
                done += k
                if interrupted() and done < steps:
                    raise KeyboardInterrupt(f"interrupted at step {self.step} (t = {self.time:.6g} s); the "
                                            f"system is consistent there")

    def _advance_once(self, steps, record):
        plates = (self._plate_idx, self._plate_tile, self._on_plate, self._tile_now,
                  self._tile_acc, self._rigid_idx, self._rigid)
        mat = self.material
        status = np.zeros(5, np.int64)
        dt = self.dt
        threads = numba.get_num_threads()
        numba.set_num_threads(self._threads())
        try:
            done = self._call_advance(steps, record, plates, mat, status, dt)
        finally:
            numba.set_num_threads(threads)
        self.step += int(done)
        self.time += int(done) * dt
        self.rebuilds += int(status[3])
        self._block_steps += int(status[4])
        self._wall_force = self._wall_fbuf.sum(axis=0)
        self._raise_for(status, int(status[1]))

    def _fluid_tuple(self):
        if self.fluid is not None:
            self._fluid_params[fluid_kernels.P_NSUB] = self.fluid_substeps
        return (self._fluid_params, self._fluid_cells, self._fext, self._fluid_diag)

    def _call_advance(self, steps, record, plates, mat, status, dt):
        (self._start, self._nbr, self._hist, self._touch, self._rows, self._fhalo, self._thalo,
         done) = engine.advance(
            int(steps), self.step, self._x, self._v, self._w, self._f, self._tq,
            self._acc_scratch(), self._invm,
            self._invi, self._radius, self._fixed, self._gravity, dt, self.box, self.periodic,
            self._ncell, self.skin, self._x_build, self._start, self._nbr, self._hist,
            self._touch, self._rows, self._fhalo, self._thalo, self._bounds, mat.kn,
            mat.damping_factor, mat.kt, mat.etat_ratio, mat.friction, mat.frictional,
            self._wall_axis,
            self._wall_pos, self._wall_sign, self._wall_hist, self._wall_fbuf, plates, record,
            status, self._fluid_tuple(), bool(self.one_region))
        return done
