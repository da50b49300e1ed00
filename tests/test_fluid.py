"""Submerged scenes: the drag law, settling, buoyancy, momentum exchange, input checks."""
import math
import warnings

import numpy as np
import pytest

import basalseis
from basalseis.dem import fluid_kernels as kernels
from basalseis.dem.system import System
from basalseis.dem.fluid import (FloatingBedWarning, Fluid, buoyant_weight, drag_coefficient,
                             hindered_velocity, momentum_exchange, terminal_velocity)
from basalseis.scenes import inclined_chute, shear_cell

pytestmark = pytest.mark.filterwarnings("ignore::basalseis.scenes.SmallDomainWarning")

WATER = Fluid.preset("water")
VISCOUS = Fluid.preset("viscous")
RHO_P = 1050.0  # the seed's grains [kg m^-3]


# --------------------------------------------------------------------------
# The drag law and its closed forms
# --------------------------------------------------------------------------
def test_drag_coefficient_limits():
    """Eq. CD: Stokes' 24/Re as Re -> 0 (the correction 0.15 Re^0.687 is 1.3e-4
    at Re = 1e-5), and the Schiller-Naumann branch meets Newton's 0.44 at
    Re = 1000 within 0.5 % (24/1000 (1 + 0.15 * 1000^0.687) = 0.4385)."""
    assert drag_coefficient(1e-5) * 1e-5 / 24.0 == pytest.approx(1.0, abs=2e-4)
    assert drag_coefficient(999.999) == pytest.approx(0.44, rel=5e-3)
    assert drag_coefficient(2000.0) == 0.44


def test_kernel_matches_numpy_twin():
    """The compiled beta / eps_s times eps_s is the NumPy beta, both branches."""
    d = 0.005
    for ef in (0.3, 0.5, 0.8, 0.81, 0.95, 0.9999):
        for slip in (0.0, 1e-4, 0.01, 0.3, 5.0):
            ours = kernels.exchange_per_solid(ef, slip, d, WATER.density, WATER.viscosity)
            assert ours * (1 - ef) == pytest.approx(
                momentum_exchange(ef, slip, d, WATER), rel=1e-12)


@pytest.mark.parametrize("slip", [1e-4, 0.05, 2.0])
def test_dilute_limit_is_the_drag_on_one_sphere(slip):
    """beta V_p / eps_s w -> 1/2 C_D rho_f (pi d^2 / 4) w^2 as eps_f -> 1 (the
    remaining eps_f^-1.65 factor is 1 + 1.7e-9 at eps_s = 1e-9)."""
    d = 0.005
    es = 1e-9
    force = momentum_exchange(1 - es, slip, d, WATER) * (math.pi * d**3 / 6) / es * slip
    re = WATER.density * slip * d / WATER.viscosity
    expected = 0.5 * drag_coefficient(re) * WATER.density * math.pi * d**2 / 4 * slip**2
    assert force == pytest.approx(expected, rel=1e-7)


def test_terminal_velocity_is_stokes_at_low_reynolds():
    """Stokes' law (rho_p - rho_f) g d^2 / (18 eta) for a 50 um grain in the
    viscous liquid: Re = 3.4e-5, so C_D exceeds Stokes' by 0.15 Re^0.687 =
    1.3e-4 (the tolerance, 3e-4, holds that and nothing more)."""
    d = 5e-5
    stokes = (RHO_P - VISCOUS.density) * 9.81 * d**2 / (18 * VISCOUS.viscosity)
    assert terminal_velocity(d, RHO_P, VISCOUS) == pytest.approx(stokes, rel=3e-4)


def test_hindered_velocity_tends_to_terminal_and_falls_with_concentration():
    """Dilute limit: the single-sphere speed (the Wen-Yu factor eps_f^-1.65 and
    the return flow are 1e-6 at eps_s = 1e-6); then monotonic decrease, as
    Richardson & Zaki's (1 - eps_s)^n with n ~ 2.4-4.65."""
    d = 0.005
    assert hindered_velocity(1e-6, d, RHO_P, WATER) == pytest.approx(
        terminal_velocity(d, RHO_P, WATER), rel=1e-5)
    speeds = [hindered_velocity(es, d, RHO_P, WATER) for es in (0.05, 0.1, 0.19, 0.3, 0.5)]
    assert all(a > b for a, b in zip(speeds, speeds[1:]))
    # Richardson-Zaki exponent n = ln(v/v_t) / ln(eps_f) in its published range
    n = math.log(speeds[1] / terminal_velocity(d, RHO_P, WATER)) / math.log(0.9)
    assert 2.3 < n < 4.7


# --------------------------------------------------------------------------
# Settling in the coupled DEM
# --------------------------------------------------------------------------
def _column(d, height, kn=1e4, width=16):
    """A box periodic in x and z, bounded in y; soft contacts (no contact here
    matters) for a long time step: dt = t_col/20."""
    mat = basalseis.Material(d, RHO_P, kn=kn, friction=0.0)
    side = width * d
    return System(box=(side, height * d, side), periodic=(True, False, True), material=mat,
                  dt_factor=20)


@pytest.mark.parametrize("fluid, d, duration", [
    (WATER, 0.005, 1.0),      # Re ~ 400: the Schiller-Naumann branch
    (VISCOUS, 0.0005, 0.03),  # Re ~ 0.03: nearly Stokes
])
def test_single_sphere_reaches_terminal_velocity(fluid, d, duration):
    """One grain settling from rest reaches the drag law's terminal speed within
    2 %.  In a 16 d x 16 d x 2 d slab a single grain has eps_s = 1e-3, which
    changes the drag by eps_f^-1.65 and the slip by the return flow, 0.2 %
    together; the rest of the 2 % is the approach to terminal speed (e-folding
    time ~0.1 s in water for 5 mm, 1.5 ms in the viscous liquid for 0.5 mm)."""
    sim = _column(d, 200)
    sim.add_particles([[8 * d, 190 * d, 8 * d]], d / 2)
    sim.set_fluid(fluid)
    sim.run(duration=duration)
    expected = terminal_velocity(d, RHO_P, fluid)
    assert -sim.velocities[0, 1] == pytest.approx(expected, rel=0.02)
    # and the drag (the fluid's force less the buoyancy rho_f V g) carries the
    # buoyant weight (buoyancy alone is 95 % of the weight: test the rest)
    volume = math.pi * d**3 / 6
    drag = sim.fluid_forces[0, 1] - fluid.density * volume * 9.81
    assert drag == pytest.approx(buoyant_weight(volume, RHO_P, fluid), rel=0.02)


def _suspension(fluid, solid_fraction, seed=1):
    """Grains on a jittered cubic lattice at about ``solid_fraction`` in a
    column 8 d x 60 d x 8 d over a flat floor, 20 d of clear fluid above."""
    d = 0.005
    sim = _column(d, 80, kn=1e3, width=8)
    sim.add_wall("y", 0.0)
    side, height = 8 * d, 60 * d
    across = math.ceil(side / (d * (math.pi / 6 / solid_fraction) ** (1 / 3)))
    step = side / across  # a whole number of sites across the periodic box
    layers = int(round(solid_fraction * side * side * height / (math.pi * d**3 / 6)
                       / across**2))
    dy = height / layers
    grid = np.stack(np.meshgrid((np.arange(across) + 0.5) * step,
                                (np.arange(layers) + 0.5) * dy,
                                (np.arange(across) + 0.5) * step, indexing="ij"), -1)
    jitter = min(step, dy) - 1.02 * d
    rng = np.random.default_rng(seed)
    pts = grid.reshape(-1, 3) + rng.uniform(-jitter / 2, jitter / 2, (grid.size // 3, 3))
    sim.add_particles(pts, d / 2)
    sim.set_fluid(fluid)
    return sim


@pytest.mark.parametrize("fluid, solid_fraction", [
    (WATER, 0.1),     # eps_f = 0.9: Wen-Yu branch, Re ~ 270
    (VISCOUS, 0.3),   # eps_f = 0.7: Ergun branch
])
def test_homogeneous_suspension_settles_at_hindered_velocity(fluid, solid_fraction):
    """The grains between 20 d and 40 d (far from the floor and from the
    falling top of the suspension) sink at the hindered velocity of
    Gidaspow's law for the solid fraction of their slabs, within 5 %
    (measured: 0.2 %).  The local solid fraction is taken from the fluid
    slabs (the lattice is a whole number of sites across the box, and the
    speed depends on it steeply); grains keep colliding, but collisions conserve
    momentum, so the mean speed is set by the drag balance."""
    d = 0.005
    sim = _suspension(fluid, solid_fraction)
    sim.run(duration=0.6)
    y = sim.positions[:, 1]
    middle = (y > 20 * d) & (y < 40 * d)
    speed = -sim.velocities[middle, 1].mean()
    profile = sim.fluid_profile
    slabs = (profile["y"] > 20 * d) & (profile["y"] < 40 * d)
    eps_s = float(profile["solid_fraction"][slabs].mean())
    assert eps_s == pytest.approx(solid_fraction, rel=0.1)
    assert speed == pytest.approx(hindered_velocity(eps_s, d, RHO_P, fluid), rel=0.05)
    # the displaced fluid flows up through the suspension
    assert np.all(profile["velocity"][slabs, 1] > 0)


def test_momentum_exchange_is_conservative():
    """Grains moving through a resting fluid: the change of grain plus fluid
    momentum along x and z equals the floor's viscous impulse on the fluid,
    to round-off (1e-12 of the momentum exchanged).  Frictionless grains and
    a flat floor exert no tangential contact force, and gravity has no x or z
    part, so nothing else acts.  The grains' momentum is taken at the next
    half step, p + dt/2 F_fluid (velocity Verlet applies each step's fluid
    force in two half kicks; the fluid books it once)."""
    sim = _suspension(WATER, 0.2, seed=4)
    rng = np.random.default_rng(5)
    v = sim.velocities
    v[:, 0] = rng.normal(0.3, 0.1, len(v))
    v[:, 2] = rng.normal(-0.1, 0.1, len(v))
    sim.velocities = v
    mass = sim.masses[:, None]

    def total():
        grains = (mass * sim.velocities).sum(axis=0) + 0.5 * sim.dt * sim.fluid_forces.sum(axis=0)
        return grains + sim.fluid_momentum() - sim.fluid_wall_impulse

    before = total()
    exchanged = np.abs(mass * v).sum(axis=0)
    steps = 3 * sim.fluid_substeps + 1
    assert steps % sim.fluid_substeps  # ends with a pending account
    sim.run(steps=steps)
    moved = sim.fluid_momentum()
    assert abs(moved[0]) > 1e-3 * exchanged[0]  # the fluid has been set moving
    after = total()
    for axis in (0, 2):
        assert after[axis] == pytest.approx(before[axis], abs=1e-12 * exchanged[axis])


def test_momentum_budget_closes_with_frozen_grains():
    """With frozen grains in the suspension (as the plates are), the fluid
    loses momentum to them too: grains plus fluid change by the floor's and
    the frozen grains' impulses, to round-off.  No jitter, so no grain
    reaches another in the 31 steps (gaps 0.33 d, travel < 0.13 d)."""
    d = 0.005
    sim = _column(d, 80, kn=1e3, width=8)
    sim.add_wall("y", 0.0)
    step = 8 * d / 6
    grid = np.stack(np.meshgrid((np.arange(6) + 0.5) * step, (np.arange(30) + 0.5) * step,
                                (np.arange(6) + 0.5) * step, indexing="ij"), -1).reshape(-1, 3)
    rng = np.random.default_rng(6)
    frozen = rng.random(len(grid)) < 0.2
    sim.add_particles(grid[~frozen], d / 2,
                      velocity=np.c_[rng.normal(0.3, 0.1, (~frozen).sum()),
                                     np.zeros((~frozen).sum()),
                                     rng.normal(-0.1, 0.1, (~frozen).sum())])
    sim.add_particles(grid[frozen], d / 2, fixed=True)
    sim.set_fluid(WATER)
    free = ~sim.fixed
    mass = sim.masses[free, None]

    def total():
        grains = (mass * sim.velocities[free]).sum(axis=0) \
            + 0.5 * sim.dt * sim.fluid_forces.sum(axis=0)
        return (grains + sim.fluid_momentum() - sim.fluid_wall_impulse
                - sim.fluid_plate_impulse)

    before = total()
    scale = np.abs(mass * sim.velocities[free]).sum(axis=0)
    sim.run(steps=10 * sim.fluid_substeps + 1)
    # the frozen grains do take a share of what the fluid gained (small: the
    # fluid is barely moving yet), far above the round-off tolerance below
    assert abs(sim.fluid_plate_impulse[0]) > 1e-6 * abs(sim.fluid_momentum()[0])
    after = total()
    for axis in (0, 2):
        assert after[axis] == pytest.approx(before[axis], abs=1e-12 * scale[axis])


def test_viscous_decay_of_the_slowest_fluid_mode():
    """Clear fluid, no slip at y = 0 and free slip at the top (L): the mode
    u = sin(pi y / 2L) decays at nu (pi / 2L)^2.  40 slabs, 2 000 explicit
    steps at a tenth of the diffusion limit; the second-order space error of
    this mode is (pi / 80)^2 / 12 ~ 1e-4 of the rate, so 1e-3 covers it."""
    from basalseis.dem.fluid_kernels import new_state

    height, nslab = 0.2, 40
    box = np.array([0.04, height, 0.04])
    none = np.zeros((0, 3))
    params, cells, diag = new_state(none, none, np.zeros(0), box, WATER.density,
                                    WATER.viscosity, height / nslab, 1, np.zeros(3))
    y = (np.arange(nslab) + 0.5) * height / nslab
    u0 = np.sin(np.pi * y / (2 * height))
    vol = box[0] * box[2] * height / nslab
    cells[:, kernels.C_UX] = u0
    cells[:, kernels.C_MX] = WATER.density * vol * u0
    nu = WATER.viscosity / WATER.density
    dt = 0.1 * (height / nslab) ** 2 / nu
    status = np.zeros(4, np.int64)
    for _ in range(2000):
        diag[kernels.D_TIME] = dt
        kernels.fluid_step(none, none, np.zeros(0), params, cells, np.zeros(3), diag, status)
    assert status[0] == 0
    rate = -np.log(np.sum(cells[:, kernels.C_UX] * u0) / np.sum(u0 * u0)) / (2000 * dt)
    assert rate == pytest.approx(nu * (np.pi / (2 * height)) ** 2, rel=1e-3)
    # the floor took the momentum the fluid lost
    lost = WATER.density * vol * (u0.sum() - cells[:, kernels.C_UX].sum())
    assert -diag[kernels.D_WALL_X] == pytest.approx(lost, rel=1e-10)


@pytest.mark.parametrize("fluid_fraction", [0.4, 0.6, 0.8])
def test_ergun_branch_gives_the_packed_bed_pressure_drop(fluid_fraction):
    """A fixed bed with superficial velocity U: the fluid's pressure gradient
    beta w / eps_f (w = U / eps_f the interstitial slip) is Ergun's (1952)
    dP/L = 150 eta (1-eps)^2 U / (eps^3 d^2) + 1.75 rho (1-eps) U^2 / (eps^3 d),
    written out here independently of the library."""
    d, eps = 0.005, fluid_fraction
    for superficial in (1e-4, 1e-2, 0.3):
        slip = superficial / eps
        ours = momentum_exchange(eps, slip, d, WATER) * slip / eps
        ergun = (150 * WATER.viscosity * (1 - eps) ** 2 * superficial / (eps**3 * d**2)
                 + 1.75 * WATER.density * (1 - eps) * superficial**2 / (eps**3 * d))
        assert ours == pytest.approx(ergun, rel=1e-12)


# --------------------------------------------------------------------------
# Buoyant weight on the force plate
# --------------------------------------------------------------------------
def _resting_bed(fluid):
    """The 8 d x 8 d x 10 d shear-cell bed settled on its force plate, no top
    plate; softer contacts and dt = t_col/10 keep it cheap."""
    from basalseis.scenes import build
    from basalseis.scenes.runup import _settle

    mat = basalseis.Material(0.005, RHO_P, kn=1e5)
    cell = shear_cell(size=(8, 8), height=10, material=mat, dt_factor=10, seed=2)
    sim, info = build(cell)
    _settle(cell, sim, info)
    if fluid is not None:
        sim.set_fluid(fluid)
    # flooding makes the grains 20x lighter: the bed rebounds and breathes for
    # ~0.2 s (+-1.5 % on the plate force) before it rests; then average 0.1 s
    sim.run(duration=0.2)
    steps = max(1, int(round(5e-4 / sim.dt)))
    force = np.mean([(sim.run(steps=steps), -sim.plate_force[1])[1] for _ in range(200)])
    return cell, sim, info, force


def test_bed_at_rest_carries_its_buoyant_weight():
    """Plate normal force of a bed at rest = sum (m - rho_f V) g within 1 %:
    Eq. FD's -V dP/dy with the hydrostatic gradient lifts each grain by
    rho_f V g (here 95 % of its weight: rho_f / rho_p = 0.952).  (The dry bed's
    m g on the plate is tests/test_system.py's.)  Measured: 3e-6."""
    cell, sim, info, wet = _resting_bed(WATER)
    volume = len(info["grains"]) * math.pi * cell.diameter**3 / 6
    assert wet == pytest.approx(buoyant_weight(volume, RHO_P, WATER), rel=0.01)
    # the fluid's push on the grains is their buoyancy (plus a vanishing drag)
    lift = sim.fluid_forces[info["grains"], 1].sum()
    assert lift == pytest.approx(WATER.density * 9.81 * volume, rel=1e-3)


def test_submerged_cell_at_rest_records_pressure_and_buoyant_weight():
    """Through the scene and simulate: a submerged cell with the plate at rest
    records P A + buoyant weight within 1 %, and its attributes carry the
    fluid and the seed's dimensionless numbers.

    The bed is still consolidating when the stationarity test passes (its
    blocks are 200 t_col = 12 ms at rest): the top plate sinks by about
    0.01 d per 20 ms at first, and while it does, the fluid flowing up
    through the bed carries part of the grains' weight (excess pore
    pressure). So the plate reads 2-4 % low in the first 20 ms (measured on
    relief 0.5: 0.982 and 0.961 of P A + W_b on two builds whose round-off
    differs) and
    within 0.3 % of it after 0.1 s. The deficit goes with the sinking rate
    (1.8 % at 0.46 d/s), so the record is 0.2 s, the test first checks that
    the plate sank less than 0.02 d over the second half (a deficit below
    about 0.8 %; measured 0.0050 and 0.0080 d), and compares that half's
    mean force over every time step (``force_mean``) within 1 % (measured
    0.9987 and 0.9971)."""
    mat = basalseis.Material(0.005, RHO_P, kn=1e5)
    cell = shear_cell(size=(8, 8), height=10, wall_velocity=0.0, pressure=20.0,
                      material=mat, dt_factor=10, seed=2, fluid=WATER)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ds = basalseis.simulate(cell, duration=0.2, sampling_rate=10e3)
    late = ds.isel(time=slice(ds.sizes["time"] // 2, None))
    height = late["top_plate_height"].values
    assert abs(height[-1] - height[0]) < 0.02 * cell.diameter, "the bed is still consolidating"
    volume = ds.attrs["n_grains"] * math.pi * cell.diameter**3 / 6
    expected = cell.pressure * cell.plate_area + buoyant_weight(volume, RHO_P, WATER)
    assert float(late["force_mean"].sel(component="y").mean()) == pytest.approx(expected, rel=0.01)
    assert ds.attrs["fluid_viscosity"] == WATER.viscosity
    assert ds.attrs["fluid_density"] == WATER.density
    assert ds.attrs["fluid_substeps"] >= 1
    for key in ("global_stokes_number", "global_viscous_number",
                "global_modified_inertial_number", "global_bagnold_number"):
        assert key in ds.attrs


# --------------------------------------------------------------------------
# Input checks and the dry path
# --------------------------------------------------------------------------
@pytest.mark.parametrize("kwargs, match", [
    ({"viscosity": 0.0}, "viscosity"),
    ({"viscosity": -1e-3}, "viscosity"),
    ({"density": 0.0}, "density"),
    ({"density": float("nan")}, "density"),
    ({"cell_size": 0.5}, "cell_size"),
    ({"time_step": 0.0}, "time_step"),
])
def test_bad_fluid_parameters(kwargs, match):
    with pytest.raises(ValueError, match=match):
        Fluid(**kwargs)


def test_fluid_denser_than_grains_warns():
    with pytest.warns(FloatingBedWarning, match="floats"):
        shear_cell(size=(8, 8), height=10, fluid=Fluid(density=1100.0, viscosity=1e-3))


def test_chute_takes_no_fluid():
    with pytest.raises(ValueError, match="submerged chutes"):
        inclined_chute(size=(8, 8), fluid=WATER)


def test_fluid_needs_periodic_x_and_z():
    sim = System(box=(0.1, 0.1, 0.1), periodic=(False, False, True))
    sim.add_particles([[0.05, 0.05, 0.05]], 0.0025)
    with pytest.raises(ValueError, match="periodic"):
        sim.set_fluid(WATER)


def test_unstable_fluid_step_stops_with_a_clear_error():
    """A fluid step far longer than the drag relaxation of a dense slab stops
    the run naming the slab, instead of letting the fluid velocity explode."""
    sim = _suspension(VISCOUS, 0.3)
    sim.set_fluid(Fluid(density=1000.0, viscosity=1.0, time_step=0.05))
    with pytest.raises(basalseis.SimulationError, match="fluid slab"):
        sim.run(duration=0.2)


def test_dry_scene_has_no_fluid_state():
    """A dry system allocates no fluid arrays, so the engine skips all fluid code."""
    sim = _column(0.005, 20)
    sim.add_particles([[0.04, 0.05, 0.04]], 0.0025)
    sim.run(steps=10)
    assert sim.fluid is None and sim._fext.shape == (0, 3) and sim.fluid_profile is None


# --------------------------------------------------------------------------
# A sheared submerged cell: record, schema, resume
# --------------------------------------------------------------------------
def test_submerged_resume_reproduces_the_record_and_passes_the_schema(tmp_path):
    """A submerged cell killed after one chunk and resumed gives the record of
    the uninterrupted run bit for bit: the checkpoint holds the fluid's slabs,
    their pending drag accounts and the fluid forces (525-sample chunks, ten
    samples per fluid step: the kill falls mid-way between two fluid steps).  The dataset (with its
    fluid profiles) passes the run-dataset schema."""
    from basalseis import schemas

    mat = basalseis.Material(0.005, RHO_P, kn=1e5)  # kn / (P d) = 1e4: still rigid, cheaper
    cell = shear_cell(size=(8, 8), height=10, wall_velocity=4.0, seed=3, dt_factor=10,
                      material=mat, fluid=VISCOUS)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        full = basalseis.simulate(cell, duration=0.0105, out=tmp_path / "full.nc",
                                  chunk_duration=0.00525, max_blocks=2)
        out = tmp_path / "part.nc"
        basalseis.simulate(cell, duration=0.00525, out=out, chunk_duration=0.00525,
                           max_blocks=2)
        pending = np.load(str(out) + ".checkpoint.npz")["_fluid_diag"][kernels.D_TIME]
        resumed = basalseis.simulate(cell, duration=0.0105, out=out, chunk_duration=0.00525,
                                     resume=True, max_blocks=2)
    np.testing.assert_array_equal(resumed["force_tiles"].values, full["force_tiles"].values)
    assert pending > 0  # the kill fell between two fluid steps
    np.testing.assert_array_equal(resumed["fluid_velocity"].values,
                                  full["fluid_velocity"].values)
    schemas.validate_dataset(full)
    # the top plate drags the fluid along: it moves in +x above the bed
    ux = full["fluid_velocity"].sel(component="x").values
    assert ux.max() > 0.1 * cell.wall_velocity
    assert np.all(np.isfinite(ux))


def test_particles_added_after_the_fluid_are_refused():
    sim = _column(0.005, 20)
    sim.add_particles([[0.04, 0.05, 0.04]], 0.0025)
    sim.set_fluid(WATER)
    sim.add_particles([[0.02, 0.05, 0.02]], 0.0025)
    with pytest.raises(ValueError, match="set_fluid again"):
        sim.run(steps=1)


def test_state_of_another_fluid_is_refused():
    """Resuming a wet state into a dry system, or a dry one into a wet system,
    or another liquid's, is a ValueError (not a silent change of physics)."""
    def system(fluid):
        sim = _column(0.005, 20)
        sim.add_particles([[0.04, 0.05, 0.04]], 0.0025)
        if fluid is not None:
            sim.set_fluid(fluid)
        return sim

    wet, dry = system(WATER).get_state(), system(None).get_state()
    with pytest.raises(ValueError, match="holds a fluid"):
        system(None).set_state(wet)
    with pytest.raises(ValueError, match="is dry"):
        system(WATER).set_state(dry)
    with pytest.raises(ValueError, match="differs"):
        system(VISCOUS).set_state(wet)
    system(WATER).set_state(wet)


@pytest.mark.slow
def test_viscous_liquid_damps_the_force_of_small_grains():
    """The seed's trend (Fig. F_TIME c): at St < 1 the interstitial liquid damps
    the basal-force fluctuations.  Two 0.5 mm cells at global I = 0.01 (8 d x 8 d
    x 10 d, dt = t_col/10, at most two strain units), dry and in the 1e-2 Pa s
    liquid (St = 0.73), 20 ms at 1 MHz.  The power of F_y/<F_y> between 1 and
    30 kHz, where the dry force has its corner, must drop by at least 1.5x
    (measured 2.5-3.5x with 0.1 s records on relief 0.5,
    benchmarks/submerged_cells.py; a
    20 ms record and another stationarity history scatter the band power by
    tens of per cent, hence the margin).  About 5 minutes."""
    from basalseis.analysis import spectra

    power = {}
    for name, fluid in (("dry", None), ("viscous", VISCOUS)):
        cell = shear_cell(diameter=0.0005, size=(8, 8), height=10, wall_velocity=0.138,
                          dt_factor=10, seed=0, fluid=fluid)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            ds = basalseis.simulate(cell, duration=0.02, sampling_rate=1e6, max_blocks=2)
        f, p = spectra.psd(ds["force_y"], method="welch", segment_duration=0.005)
        band = (f >= 1e3) & (f < 3e4)
        power[name] = p[band].sum() / float(ds["force_y"].mean()) ** 2
    assert power["viscous"] < power["dry"] / 1.5
