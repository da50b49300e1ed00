"""Coarse-grained rheology: kernels, contact listing, consistency with the plates, mu(I).

Default-suite tests use hand-built lattices and one small shear cell at a
coarse time step; the mu(I) sweep is ``@pytest.mark.slow`` (21-26 minutes on
one core, skipped unless ``pytest --runslow``; see its docstring).
"""
import math
import os
import warnings

import numpy as np
import pytest
import xarray as xr

import basalseis
from basalseis.analysis import rheology as rh
from basalseis.dem import coarse_grain
from basalseis import schemas
from basalseis.dem import Material, System
from basalseis.dem.packing import bumpy_plate
from basalseis.scenes import SmallDomainWarning, shear_cell
from basalseis.scenes.simulation import SteadyStateWarning, simulate
from naive import cg_contact_stress, cg_fluctuations, cg_profiles, normal_forces, pairs_within

warnings.filterwarnings("ignore", category=SmallDomainWarning)
pytestmark = pytest.mark.filterwarnings("ignore::basalseis.scenes.SmallDomainWarning")

D = 0.005
R = D / 2
RHO = 1050.0


def lattice(n_side=6, layers=30, spacing=D, radius=R, velocity=None, gravity=0.0):
    """Simple cubic lattice of ``layers`` layers, periodic in x and z."""
    mat = Material(D, RHO)
    lx = n_side * spacing
    sim = System(box=(lx, (layers + 10) * spacing, lx), periodic=(True, False, True),
                 gravity=(0.0, -gravity, 0.0), material=mat)
    g = (np.arange(n_side) + 0.5) * spacing
    ys = (np.arange(layers) + 5.0) * spacing
    X, Y, Z = np.meshgrid(g, ys, g, indexing="ij")
    x = np.c_[X.ravel(), Y.ravel(), Z.ravel()]
    v = None if velocity is None else velocity(x)
    sim.add_particles(x, radius, velocity=v)
    return sim


def interior(y, sim, margin):
    """Grid points at least ``margin`` from the first and last lattice layer."""
    ys = sim.positions[:, 1]
    return (y >= ys.min() + margin) & (y <= ys.max() - margin)


# --------------------------------------------------------------------------
# Settings and the kernel
# --------------------------------------------------------------------------
@pytest.mark.parametrize("kwargs, match", [
    ({"kernel": "box"}, "kernel"), ({"width": 0.0}, "width"), ({"width": float("nan")}, "width"),
    ({"spacing": -1.0}, "spacing"), ({"boundary_layer": -0.1}, "boundary_layer"),
    ({"force_bins": 0}, "force_bins"), ({"force_max": 0.0}, "force_max"),
])
def test_bad_settings(kwargs, match):
    with pytest.raises(ValueError, match=match):
        rh.CoarseGraining(**kwargs)


def test_settings_round_trip_attrs():
    cg = rh.CoarseGraining(kernel="lucy", width=0.4, boundary_layer=2.0)
    assert cg.spacing == pytest.approx(0.2)
    assert rh.CoarseGraining.from_attrs(cg.to_attrs()) == cg


@pytest.mark.parametrize("kernel", ["gaussian", "lucy"])
def test_kernel_is_normalised_with_the_stated_width(kernel):
    """Both kernels integrate to one, have standard deviation ``s`` and their
    CDF is the integral of the weight (quadrature on 2e5 points: 1e-9)."""
    kind, s = coarse_grain.KERNELS[kernel], 0.7
    u = np.linspace(-8 * s, 8 * s, 200001)
    w = np.array([coarse_grain.kernel_weight(kind, x, s) for x in u])
    du = u[1] - u[0]
    assert np.trapezoid(w, u) == pytest.approx(1.0, abs=1e-9)
    assert np.trapezoid(w * u**2, u) == pytest.approx(s**2, rel=1e-8)
    cdf = np.array([coarse_grain.kernel_cdf(kind, x, s) for x in u[::1000]])
    running = np.concatenate([[0.0], np.cumsum(0.5 * (w[1:] + w[:-1]) * du)])[::1000]
    np.testing.assert_allclose(cdf, running, atol=1e-9)


# --------------------------------------------------------------------------
# Analytic checks on lattices
# --------------------------------------------------------------------------
def test_uniform_lattice_gives_the_exact_solid_fraction():
    """A simple cubic lattice of spacing a: Phi = (pi/6)(2r/a)^3 exactly.

    With the Gaussian of width s, the sampled density is the lattice's
    Fourier series damped by the kernel: Phi(y)/Phi = 1 + 2 sum_k
    exp(-2 pi^2 k^2 s^2/a^2) cos(2 pi k (y - y_0)/a) (Poisson summation), so
    at s = a it is flat to 5e-9, and at s = a/4 it ripples by exactly that
    series.  The period mean is exact for any kernel (Lucy too).  Interior
    points lie 8 a from the lattice's ends (the Gaussian tail there: 1e-15).
    """
    sim = lattice()
    phi0 = math.pi / 6 * (2 * R / D) ** 3
    for width in (1.0, 0.25):
        snap = rh.snapshot(sim, rh.CoarseGraining(width=width, spacing=1 / 32))
        y = snap["y"]
        mask = interior(y, sim, 8 * D)
        phi = snap["density"][mask] / RHO
        s = width * D
        k = np.arange(1, 6)[:, None]
        phase = 2 * np.pi * k * (y[mask] - 5 * D) / D
        series = 1 + 2 * np.sum(np.exp(-2 * np.pi**2 * k**2 * s**2 / D**2) * np.cos(phase),
                                axis=0)
        # 2e-8 Phi: the Gaussian is cut at 6 s (2e-9 of its weight; the layers
        # just inside the cut weigh exp(-18) = 1.5e-8 of the peak)
        np.testing.assert_allclose(phi, phi0 * series, rtol=0, atol=2e-8 * phi0)
        if width == 1.0:
            np.testing.assert_allclose(phi, phi0, rtol=1e-8)
    lucy = rh.snapshot(sim, rh.CoarseGraining(kernel="lucy", width=0.25, spacing=1 / 32))
    y = lucy["y"]
    period = (y >= 15 * D) & (y < 16 * D)  # 32 points: one period, trapezoid-exact mean
    assert lucy["density"][period].mean() / RHO == pytest.approx(phi0, rel=1e-4)


def test_rigid_translation_has_no_granular_temperature():
    """All grains moving with one velocity: sigma_k = 0 (to round-off of
    rho V^2) and the CG velocity is that velocity, at every grid point."""
    u = np.array([1.3, -0.4, 2.0])
    sim = lattice(velocity=lambda x: np.tile(u, (len(x), 1)))
    snap = rh.snapshot(sim)
    y = snap["y"]
    full = snap["density"] > 1e-6 * snap["density"].max()
    vel = snap["momentum"][full] / snap["density"][full, None]
    np.testing.assert_allclose(vel, np.tile(u, (full.sum(), 1)), rtol=1e-12)
    scale = snap["density"].max() * np.dot(u, u)
    assert np.abs(snap["kinetic_stress"]).max() < 1e-12 * scale
    assert np.abs(snap["fluctuation"]).max() < 1e-12 * scale
    mask = interior(y, sim, 8 * D)
    assert mask.sum() > 100


def test_linear_velocity_field_gives_the_prescribed_shear_rate():
    """v_x = gamma (y - y_c): the CG velocity is linear with slope gamma (to
    the lattice ripple exp(-2 pi^2) ~ 3e-9 at s = a); the granular
    temperature is zero; the kinetic stress holds only the kernel's width
    term, sigma_k,xx = rho gamma^2 s^2 (the mean-velocity variance inside the
    kernel, see the module docstring)."""
    gamma, yc = 37.0, 0.1
    sim = lattice(velocity=lambda x: np.c_[gamma * (x[:, 1] - yc), np.zeros((len(x), 2))])
    cg = rh.CoarseGraining(width=1.0, spacing=0.25, boundary_layer=0.0)
    snap = rh.snapshot(sim, cg)
    y = snap["y"]
    mask = interior(y, sim, 8 * D)
    vx = snap["momentum"][mask, 0] / snap["density"][mask]
    np.testing.assert_allclose(vx, gamma * (y[mask] - yc), rtol=1e-7, atol=1e-9 * gamma * D)
    kinetic = np.einsum("gaa->ga", snap["kinetic_stress"][mask]) / snap["density"][mask, None]
    s = cg.width * D
    np.testing.assert_allclose(kinetic[:, 0], gamma**2 * s**2, rtol=1e-6)
    assert np.abs(kinetic[:, 1:]).max() < 1e-12 * gamma**2 * s**2
    # the granular temperature (fluctuations about V at each grain) has no width term
    temps = snap["fluctuation"][mask] / snap["density"][mask, None]
    assert np.abs(temps).max() < 1e-9 * gamma**2 * s**2
    # the bed shear rate of rheology(): the slope over the bulk
    snaps = rh.snapshots_dataset([snap], [0.0], cg)
    snaps["cg_bottom"][:] = 12 * D
    snaps["cg_top"][:] = 26 * D
    series = rh._bulk_series(snaps, RHO, 0.0)
    assert series["shear_rate"][0] == pytest.approx(gamma, rel=1e-7)


def test_kinetic_stress_ratio_has_no_kernel_width_term():
    """The kinetic share |sigma_k^D| / |sigma^D| (seed Fig. SIGMA_SIGMA) uses the
    kinetic stress about each grain's own CG velocity: Weinhart's sigma_k,xx
    carries rho gamma^2 s^2 (previous test), which grows with the kernel width s
    and as I^2; the ratio must not see it.  Bulk means built by hand: grain
    fluctuations rho T = (3, 2, 2) Pa, kinetic xy -0.5 Pa, contact stress
    P = 1000 Pa, tau = 400 Pa; widths d/4 and d/2, gamma = 200 s^-1."""
    rho, gamma = 600.0, 200.0
    fluct = np.array([3.0, 2.0, 2.0])
    contact = np.array([[1000.0, -400.0, 0.0], [-400.0, 1000.0, 0.0], [0.0, 0.0, 1000.0]])
    own = np.diag(fluct)
    own[0, 1] = own[1, 0] = -0.5
    expected = rh._deviator_norm(own) / rh._deviator_norm(own + contact)
    ratios = []
    for s in (D / 4, D / 2):
        kinetic = own.copy()
        kinetic[0, 0] += rho * gamma**2 * s**2
        m = {"stress": kinetic + contact, "kinetic": kinetic, "fluct": fluct, "density": rho,
             "shear_rate": gamma, "number": 1.0, "contacts": 3.0}
        ratios.append(rh._derive(m, D, RHO, None, 1.0)["kinetic_stress_ratio"])
    np.testing.assert_allclose(ratios, expected, rtol=1e-12)


# --------------------------------------------------------------------------
# Kernels against their naive twins; the virial
# --------------------------------------------------------------------------
def random_bed(friction=0.5, layers=8, seed=0):
    """A compressed, moving bed on a frozen bumpy force plate (periodic in x, z).

    Lattice spacing 0.995 d: every lattice neighbour overlaps by 0.5 % of d;
    random velocities and spins (0.02 m/s, 50 rad/s) disorder it and a strong
    gravity (2000 m s^-2) packs it on the plate within 15 ms (8000 steps at
    dt_factor 10): Z ~ 5, still moving.  The plate's contacts are listed like
    any other.
    """
    rng = np.random.default_rng(seed)
    mat = Material(D, RHO, friction=friction)
    lx = 6 * 0.995 * D
    sim = System(box=(lx, 20 * D, lx), periodic=(True, False, True), gravity=(0, -2000.0, 0),
                 material=mat, dt_factor=10)
    plate = bumpy_plate(lx, lx, D, relief=0.5, seed=rng)
    sim.add_particles(plate, R, fixed=True)
    g = (np.arange(6) + 0.5) * 0.995 * D
    ys = plate[:, 1].max() + (1 + np.arange(layers)) * 0.995 * D
    X, Y, Z = np.meshgrid(g, ys, g, indexing="ij")
    x = np.c_[X.ravel(), Y.ravel(), Z.ravel()] + rng.uniform(-1e-3, 1e-3, (X.size, 3)) * D
    sim.add_particles(x, R, velocity=rng.normal(0, 0.02, x.shape), omega=rng.normal(0, 50, x.shape))
    sim.set_force_plate(np.arange(len(plate)), tiles=(1, 1))
    sim.run(steps=8000)
    return sim


@pytest.fixture(scope="module")
def bed():
    return random_bed()


@pytest.mark.parametrize("kernel", ["gaussian", "lucy"])
def test_profile_kernels_match_naive_sums(bed, kernel):
    """particle_profile and contact_profile against direct sums and Simpson
    quadrature of the line integral (tests/naive.py) on a sheared random bed."""
    cg = rh.CoarseGraining(kernel=kernel, width=0.3, spacing=0.5)
    snap = rh.snapshot(bed, cg)
    y = snap["y"]
    area = bed.box[0] * bed.box[2]
    x, v, free = bed.positions, bed.velocities, ~bed.fixed
    rho, mom, sig_k = cg_profiles(y, x[free, 1], bed.masses[free], v[free], area, kernel,
                                  cg.width * D)
    # absolute 2e-8 of the peak: the Gaussian is cut at 6 s, where it has
    # fallen to exp(-18) = 1.5e-8 (Lucy has compact support: exact)
    cut = 2e-8 if kernel == "gaussian" else 1e-12
    np.testing.assert_allclose(snap["density"], rho, rtol=1e-10, atol=cut * rho.max())
    np.testing.assert_allclose(snap["momentum"], mom, rtol=1e-9, atol=cut * np.abs(mom).max())
    np.testing.assert_allclose(snap["kinetic_stress"], sig_k, rtol=1e-7,
                               atol=cut * np.abs(sig_k).max())
    fluct = cg_fluctuations(y, x[free, 1], bed.masses[free], v[free], area, kernel,
                            cg.width * D)
    np.testing.assert_allclose(snap["fluctuation"], fluct, rtol=1e-7,
                               atol=cut * np.abs(fluct).max())
    # the contact kernel alone, on 80 of the contacts (quadrature is slow)
    con = {k: v[::8] for k, v in bed.contacts().items()}
    mine = np.zeros((y.size, 3, 3))
    coarse_grain.contact_profile(x[con["i"], 1], con["branch"], con["force"], y[0], y[1] - y[0],
                       coarse_grain.KERNELS[kernel], cg.width * D, cg.cutoff * cg.width * D, mine)
    sig_c = cg_contact_stress(y, x[con["i"], 1], con["branch"], con["force"], area, kernel,
                              cg.width * D, points=2001)
    np.testing.assert_allclose(mine / area, sig_c, rtol=1e-7,
                               atol=max(cut, 1e-9) * np.abs(sig_c).max())


def test_stress_integrates_to_the_virial(bed):
    """A int sigma_c dy = -sum_c f_c (x) b_c and A int (sigma_k + rho V V) dy
    = sum_i m_i v_i v_i: the kernel and its line integral have unit weight
    (trapezoid at spacing s/2: exact to ~1e-30; the grid reaches one kernel
    support beyond the box)."""
    snap = rh.snapshot(bed, rh.CoarseGraining(width=0.25))
    y = snap["y"]
    area = bed.box[0] * bed.box[2]
    con = bed.contacts()
    virial = -np.einsum("ca,cb->ab", con["force"], con["branch"])
    # 1e-8 of the largest component: the Gaussian's tails beyond 6 s (2e-9)
    np.testing.assert_allclose(area * np.trapezoid(snap["contact_stress"], y, axis=0), virial,
                               rtol=1e-8, atol=1e-8 * np.abs(virial).max())
    m, v = bed.masses, bed.velocities
    rho = np.where(snap["density"] > 0, snap["density"], np.inf)
    mean_flow = np.einsum("ga,gb->gab", snap["momentum"], snap["momentum"]) / rho[:, None, None]
    kinetic = area * np.trapezoid(snap["kinetic_stress"] + mean_flow, y, axis=0)
    free = ~bed.fixed
    np.testing.assert_allclose(kinetic, np.einsum("i,ia,ib->ab", m[free], v[free], v[free]),
                               rtol=1e-8)
    # compressive stress is positive: the bed rests on its wall
    assert np.trapezoid(snap["contact_stress"][:, 1, 1], y) > 0


# --------------------------------------------------------------------------
# The contact network
# --------------------------------------------------------------------------
def test_contacts_are_all_overlapping_pairs(bed):
    con = bed.contacts()
    pairs = pairs_within(bed.positions, bed.radius, bed.fixed, bed.box, bed.periodic, 0.0)
    assert sorted(zip(con["i"].tolist(), con["j"].tolist())) == pairs
    assert np.all(con["overlap"] > 0)
    d = bed.positions[con["j"]] - bed.positions[con["i"]]
    for a in (0, 2):
        d[:, a] -= bed.box[a] * np.rint(d[:, a] / bed.box[a])
    np.testing.assert_allclose(con["branch"], d, atol=1e-15)


def test_contact_forces_are_the_engine_forces():
    """Summed per particle, the listed forces equal the engine's force
    evaluation at the same state (dt = 0, as after any change of state),
    frictional; frictionless, they equal the naive Eq. FC sums."""
    sim = random_bed(friction=0.5, seed=1)
    sim.velocities = sim.velocities  # marks the state changed: forces re-evaluated at dt = 0
    f_engine = sim.forces
    con = sim.contacts()
    f = np.zeros_like(f_engine)
    np.add.at(f, con["i"], con["force"])
    np.add.at(f, con["j"], -con["force"])
    np.testing.assert_allclose(f, f_engine, rtol=1e-9, atol=1e-12 * np.abs(f_engine).max())
    assert len(con["i"]) > 1.5 * sim.n_particles  # Z > 3
    smooth = random_bed(friction=0.0, seed=2)
    smooth.velocities = smooth.velocities
    con = smooth.contacts()
    f = np.zeros((smooth.n_particles, 3))
    np.add.at(f, con["i"], con["force"])
    np.add.at(f, con["j"], -con["force"])
    mat = smooth.material
    naive = normal_forces(smooth.positions, smooth.velocities, smooth.radius, smooth.masses,
                          smooth.fixed, smooth.box, smooth.periodic, mat.kn,
                          mat.damping_factor)
    np.testing.assert_allclose(f, naive, rtol=1e-9, atol=1e-12 * np.abs(naive).max())
    np.testing.assert_allclose(con["normal_force"], np.einsum(
        "ca,ca->c", -con["force"], con["branch"]) / np.linalg.norm(con["branch"], axis=1),
        rtol=1e-12)


def test_listing_contacts_leaves_the_run_unchanged():
    """Recording in two halves with a snapshot between gives the bits of one
    uninterrupted record (what simulate(rheology=True) relies on)."""
    a, b = random_bed(seed=3, layers=4), random_bed(seed=3, layers=4)
    whole = a.record(20, 7)
    first = b.record(10, 7)
    rh.snapshot(b)
    b.contacts()
    second = b.record(10, 7)
    for key in ("inst", "mean", "wall"):
        np.testing.assert_array_equal(whole[key], np.concatenate([first[key], second[key]]))
    np.testing.assert_array_equal(a.positions, b.positions)
    np.testing.assert_array_equal(a.velocities, b.velocities)


# --------------------------------------------------------------------------
# Numbers and averages
# --------------------------------------------------------------------------
def test_dimensionless_numbers():
    """Eq. I, N_Sav = I^2, Eq. viscous_inert, Eq. St, I_v = I^2 / St (seed,
    Scaling), Eq. modI and N_Bag = Phi/(1-Phi) St."""
    d, rho_s, p, rate = 0.0005, 1050.0, 2000.0, 120.0
    dry = rh.dimensionless_numbers(rate, p, d, rho_s)
    inertial = rate * d / math.sqrt(p / rho_s)
    assert dry == {"inertial_number": pytest.approx(inertial),
                   "savage_number": pytest.approx(inertial**2)}
    wet = rh.dimensionless_numbers(-rate, p, d, rho_s, solid_fraction=0.55,
                                   fluid_viscosity=8.9e-4, alpha=2.0)
    assert wet["viscous_number"] == pytest.approx(8.9e-4 * rate / p)
    assert wet["stokes_number"] == pytest.approx(rate * d**2 * rho_s / 8.9e-4)
    assert wet["viscous_number"] == pytest.approx(inertial**2 / wet["stokes_number"])
    assert wet["modified_inertial_number"] == pytest.approx(
        inertial * math.sqrt(2.0 / wet["stokes_number"] + 1.0))
    assert wet["bagnold_number"] == pytest.approx(0.55 / 0.45 * wet["stokes_number"])


def test_block_average():
    """Blocks of uncorrelated samples: stderr = sigma / sqrt(N) within the
    scatter of a 10-block estimate (chi with 9 dof: +-50 % at 3 sigma is
    generous; with 10 repeats the mean ratio is within 15 %)."""
    rng = np.random.default_rng(4)
    ratios = []
    for _ in range(10):
        x = rng.normal(3.0, 2.0, 5000)
        mean, err = rh.block_average(x, blocks=10)
        assert mean == pytest.approx(x.mean())
        ratios.append(err / (2.0 / math.sqrt(5000)))
    assert 0.85 < np.mean(ratios) < 1.15
    constant = rh.block_average(np.ones((40, 3)), blocks=8)
    np.testing.assert_array_equal(constant[1], 0.0)
    assert np.isnan(rh.block_average([1.0])[1])


def test_rheology_rejects_a_run_without_snapshots():
    ds = xr.Dataset(attrs={"diameter": D, "density": RHO})
    with pytest.raises(ValueError, match="rheology=True"):
        basalseis.analysis.rheology.rheology(ds)
    with pytest.raises(TypeError, match="run"):
        basalseis.analysis.rheology.rheology(42)


def test_the_rheology_module_is_a_plain_module():
    """basalseis.analysis.rheology is a module; the function is rheology.rheology (the old
    callable module basalseis.rheology is tests/test_layout.py's)."""
    import basalseis.analysis.rheology  # noqa: F401

    assert not callable(basalseis.analysis.rheology)
    assert basalseis.analysis.rheology.rheology is rh.rheology


def test_rheology_of_a_running_system(bed):
    """On a System: one instant, no errors; Z and Phi in the range of a
    dense bed (loose random packings: Phi 0.55-0.64; Z > 1)."""
    out = basalseis.analysis.rheology.rheology(bed, settings={"boundary_layer": 2.0})
    assert out.attrs["n_snapshots"] == 1
    assert 0.5 < float(out["bed_solid_fraction"]) < 0.66
    assert float(out["bed_coordination_number"]) > 1.0
    assert np.isnan(float(out["effective_friction_stderr"]))
    for name, (units, long_name) in rh.RESULT_VARIABLES.items():
        if name in out:
            assert out[name].attrs["units"] == units and out[name].attrs["long_name"]


# --------------------------------------------------------------------------
# A steady shear cell: the CG stresses against the plates
# --------------------------------------------------------------------------
@pytest.fixture(scope="module")
def cell_run(tmp_path_factory):
    """8 d x 8 d x 10 d dry shear cell, 20 kPa, 2 m/s (I ~ 0.05), recorded for
    0.1 s (4 strain units) in two calls (the second resumes), snapshots every
    0.4 ms.

    20 kPa rather than the seed's 2 kPa: the stiffness number kn/(P d) = 1e4
    is still rigid (da Cruz et al. 2005), a unit of strain at a given I costs
    sqrt(10) fewer steps, and the flow starts up in ~(H/d)^2 I^2 / mu ~ 1
    strain unit.  dt_factor 10 (restitution 2.6 % low,
    docs/validation/dt_factor.md) and at most 4 stationarity blocks, so the
    test does not wait for a slow creep of the top plate (small cells on the
    smoother relief-0.5 plate compact for tens of strain units;
    docs/validation/plate_roughness.md, "Compaction of small cells").
    """
    cell = shear_cell(size=(8, 8), height=10, wall_velocity=2.0, pressure=20e3, seed=3,
                      dt_factor=10)
    out = tmp_path_factory.mktemp("rheo") / "run.nc"
    options = dict(sampling_rate=20e3, out=out, chunk_duration=0.01, rheology=True,
                   rheology_interval=4e-4, max_blocks=4)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SteadyStateWarning)
        simulate(cell, duration=0.05, **options)
        ds = simulate(cell, duration=0.1, resume=True, **options)
    return cell, ds, out


def test_cell_record_with_snapshots_is_well_formed(cell_run):
    cell, ds, out = cell_run
    assert ds.sizes["cg_time"] == 250
    np.testing.assert_allclose(ds["cg_time"].values, (1 + np.arange(250)) * 4e-4, rtol=1e-12)
    assert ds.attrs["cg_kernel"] == "gaussian" and ds.attrs["cg_interval"] == pytest.approx(4e-4)
    schemas.validate_dataset(ds)
    assert np.all(np.isfinite(ds["cg_contact_stress"].values))
    # the file and the dataset give the same rheology
    a, b = basalseis.analysis.rheology.rheology(ds), basalseis.analysis.rheology.rheology(out)
    for name in ("effective_friction", "inertial_number", "bed_solid_fraction"):
        assert float(a[name]) == float(b[name])


def test_cg_stresses_equal_the_plate_stresses(cell_run):
    """Steady shear: d sigma_xy/dy = 0 and d sigma_yy/dy = -rho g, so in the
    bulk sigma_xy = -<F_x>/A and sigma_yy + g int_0^y rho = <F_y>/A, the
    force plate's shear and normal stresses (F by the flow on the plate).
    Also sigma_yy - g int_y^top rho = P, the top plate's pressure.

    3 %: both sides are time means over 0.1 s; the CG side differs from the
    plate only by the momentum change of the grains below y over the record
    and by the sampling of 250 snapshots, each ~1 % of the stress."""
    cell, ds, _ = cell_run
    out = basalseis.analysis.rheology.rheology(ds)
    area = ds.attrs["plate_area"]
    y = out["y"].values
    bulk = (y >= out.attrs["bulk_bottom"]) & (y <= out.attrs["bulk_top"])
    assert bulk.sum() >= 20  # 4 d of bulk at spacing d/8
    rho = out["density"].values
    below = 9.81 * np.concatenate([[0.0], np.cumsum(0.5 * (rho[1:] + rho[:-1]) * np.diff(y))])
    syy = out["stress"].sel(component="y", component_j="y").values
    sxy = out["stress"].sel(component="x", component_j="y").values
    plate_normal = float(ds["force_y"].mean()) / area
    plate_shear = float(ds["force_x"].mean()) / area
    assert (syy + below)[bulk].mean() == pytest.approx(plate_normal, rel=0.03)
    assert (syy - (below[-1] - below))[bulk].mean() == pytest.approx(cell.pressure, rel=0.03)
    assert -sxy[bulk].mean() == pytest.approx(plate_shear, rel=0.03)
    # the bed averages are the same numbers, P_s = sigma_yy
    assert float(out["bed_pressure"]) == pytest.approx(syy[bulk].mean(), rel=0.02)
    assert abs(float(out["bed_shear_stress"])) == pytest.approx(plate_shear, rel=0.03)


def test_cell_rheology_is_physical(cell_run):
    """Loose bounds for a dense sheared bed at I ~ 0.05 (the published values
    are checked by the slow sweep): 0.25 < mu < 0.6, 0.5 < Phi < 0.64, Theta
    small, mu_w below mu_p, stderr finite and small."""
    cell, ds, _ = cell_run
    out = basalseis.analysis.rheology.rheology(ds)
    assert 0.02 < float(out["inertial_number"]) < 0.2
    assert 0.25 < float(out["effective_friction"]) < 0.6
    assert float(out["friction"]) == float(out["effective_friction"])  # the old name, for one release
    assert out["friction"].attrs["deprecated"] == "use effective_friction"
    assert 0.5 < float(out["bed_solid_fraction"]) < 0.64
    assert 1e-4 < float(out["dimensionless_temperature"]) < 0.1
    assert 0.0 < float(out["wall_friction"]) < cell.material.friction
    for name in ("effective_friction", "inertial_number", "dimensionless_temperature", "wall_friction"):
        err = float(out[f"{name}_stderr"])
        assert np.isfinite(err) and 0 < err < 0.2 * abs(float(out[name]))
    pdf = out["contact_force_pdf"].values
    width = float(out["force_bin"][1] - out["force_bin"][0])
    assert 0.95 < pdf.sum() * width <= 1.0  # a few contacts above 6 <f>
    assert np.sum(pdf * out["force_bin"].values) * width == pytest.approx(1.0, abs=0.05)


def test_plot_rheology(cell_run):
    _, ds, _ = cell_run
    out = basalseis.analysis.rheology.rheology(ds)
    fig = basalseis.plot.rheology([out, ds, {"inertial_number": 0.01, "friction": 0.35,
                                              "label": "GDR MiDi"}])
    assert len(fig.axes) == 6
    assert fig.axes[0].get_xscale() == "log"
    with pytest.raises(ValueError, match="labels"):
        basalseis.plot.rheology([out], labels=["a", "b"])


# --------------------------------------------------------------------------
# The published dense-flow trends (slow)
# --------------------------------------------------------------------------
#: (top-plate velocity [m/s], run-up [blocks of 20 d / V], recorded [blocks]).
#: The run-ups were measured on a monodisperse 20 d cell: at 18.5 m/s (I ~ 0.2)
#: its bulk momentum grows for ~80 strain units after the plate starts; at
#: I < 0.03 it is stationary within a few.  The polydisperse bed is ~15 d
#: high, so a block is ~1.35 of its strain units and it starts up ~2x sooner.
SWEEP = ((18.5, 60, 6), (9.3, 50, 6), (3.1, 12, 6), (0.93, 6, 4), (0.25, 3, 4))
#: Grain radii uniform in [(1 - POLYDISPERSITY) R, R] in the sweep.
POLYDISPERSITY = 0.2

#: GDR MiDi (2004) / Jop et al. (2006), glass beads: mu_s, mu_2, I_0.
MIDI = (math.tan(math.radians(20.9)), math.tan(math.radians(32.76)), 0.279)


def midi_friction(inertial):
    mu_s, mu_2, i_0 = MIDI
    return mu_s + (mu_2 - mu_s) / (i_0 / inertial + 1.0)


def polydisperse_build(scene):
    """:func:`basalseis.scenes.build` with the grains' radii shrunk at random.

    Radii uniform in [0.8 R, R] (mean diameter 0.9 d, +-11 %), at the
    monodisperse build's positions (they fit: its lattice spacing is 1.06 d);
    the plates stay monodisperse.  A monodisperse bed sheared for tens of
    strain units in a 10 d periodic cell orders into layers (issue #3 note):
    mu fell from 0.36 to 0.33 and Phi rose from 0.589 to 0.600 between 26 and
    36 strain units at I = 0.03, and Phi(I) stopped falling monotonically.
    da Cruz et al. (2005) add polydispersity for the same reason.
    """
    from basalseis import scenes

    mono, info = scenes.build(scene)
    rng = np.random.default_rng(scene.seed + 104729)
    plate, grains = info["plate"], info["grains"]
    radius = mono.radius
    radius[grains] *= rng.uniform(1.0 - POLYDISPERSITY, 1.0, grains.size)
    sim = System(box=mono.box, periodic=tuple(bool(p) for p in mono.periodic),
                 gravity=mono.gravity, material=scene.material, dt_factor=scene.dt_factor)
    x, v = mono.positions, mono.velocities
    sim.add_particles(x[plate], radius[plate], fixed=True)
    sim.add_particles(x[grains], radius[grains], velocity=v[grains])
    sim.set_force_plate(plate, tiles=scene.tiles)
    info["mean_diameter"] = 2.0 * float(radius[grains].mean())
    polydisperse_build.mean_diameter = info["mean_diameter"]
    return sim, info


def sweep_run(velocity, runup, strains, monkeypatch):
    """One polydisperse dry shear cell of the sweep: (rheology Dataset, run Dataset)."""
    import basalseis.scenes.runup

    monkeypatch.setattr(basalseis.scenes.runup, "build", polydisperse_build)
    material = Material(D, RHO, friction=0.5)
    cell = shear_cell(diameter=D, size=(10, 10), height=20, wall_velocity=velocity,
                      pressure=10e3, material=material, seed=1, dt_factor=10)
    block = cell.height * D / velocity
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SteadyStateWarning)
        ds = simulate(cell, duration=strains * block, sampling_rate=10e3,
                      max_blocks=runup, rheology=True,
                      # the whole run-up: without the momentum balance the stationarity test
                      # passed after 3 blocks at 18.5 m/s and recorded a flow still at I = 0.14
                      # (bulk shear stress 13 % above the plate's); with it, after 34 blocks,
                      # ~0.1 F_x short of balance; these run-ups were measured with 60
                      min_blocks=runup,
                      rheology_interval=strains * block / 100)
    out = basalseis.analysis.rheology.rheology(ds, diameter=polydisperse_build.mean_diameter)
    folder = os.environ.get("BASALSEIS_SWEEP_DIR")
    if folder:
        out.to_netcdf(os.path.join(folder, f"rheology_{velocity}.nc"))
        ds.drop_vars("force_tiles").to_netcdf(os.path.join(folder, f"run_{velocity}.nc"))
    return out, ds


@pytest.mark.slow  # skipped unless --runslow (tests/conftest.py); 21-26 min on one core
def test_mu_of_I_sweep(monkeypatch):
    """mu(I), Phi(I), Theta(I) of five dry shear cells: the published dense-flow trends.

    Cells of 10 d x 10 d (periodic) with 2 300 grains of mean diameter 4.5 mm
    (radii 0.8-1 R of d = 5 mm, see :func:`polydisperse_build`; bed ~15 d
    high), mu_p = 0.5, e = 0.6, top-plate speeds 0.25 to 18.5 m/s, I = 4.7e-3
    to 0.30 (I with the mean diameter).  Chosen for cost:

    * P = 10 kPa instead of the seed's 2 kPa: the grains' weight is then 5 %
      of P over the bed (30 % at 2 kPa, where mu(I) makes the shear localise
      under the top plate); kn/(P d) = 2e4 is still in the rigid limit (da
      Cruz et al. 2005: kappa >= 1e4); a unit of strain at a given I costs
      sqrt(5) fewer steps; the fastest plate, 18.5 m/s, keeps impact
      overlaps at ~3 % of d (26 m/s, needed at 20 kPa, exceeds the 5 % limit);
    * dt_factor 10 (7 for the smallest grains): restitution a few % low
      (docs/validation/dt_factor.md), which dense-flow rheology barely feels
      (da Cruz et al. 2005: mu(I) nearly independent of e);
    * run-ups of ``SWEEP`` blocks; I = 1e-3 (one strain unit ~8 min here,
      ~10 needed) is left out.

    The measured mu, Phi and Theta of each cell, on both plates:
    docs/validation/rheology.md, "mu(I) sweep".

    Published values compared (tolerances below): GDR MiDi (2004) / Jop et
    al. (2006) mu(I) = mu_s + (mu_2 - mu_s)/(I_0/I + 1) with tan 20.9 deg,
    tan 32.76 deg, 0.279 (glass beads); 3D DEM of frictional spheres
    (mu_p >= 0.5) gives mu_s ~ 0.35-0.38 and Phi_c ~ 0.58-0.59; da Cruz et
    al. (2005) find mu and Phi linear in I in the dense regime (mu = mu_min +
    b I, Phi = Phi_max - a I, a of a few tenths).  The seed (Fig. THETA c)
    finds dry flows isotropic, T_x/T_y within 20 % of one, up to I ~ 1.
    """
    rows = []
    for velocity, runup, strains in SWEEP:
        out, ds = sweep_run(velocity, runup, strains, monkeypatch)
        area = ds.attrs["plate_area"]
        row = {k: float(out[k]) for k in out.data_vars if out[k].ndim == 0}
        row.update(velocity=velocity, plate_shear=float(ds["force_x"].mean()) / area,
                   plate_normal=float(ds["force_y"].mean()) / area)
        rows.append(row)
        print(f"V={velocity:5.2f} I={row['inertial_number']:.4f}+-"
              f"{row['inertial_number_stderr']:.4f} mu={row['effective_friction']:.4f}+-"
              f"{row['effective_friction_stderr']:.4f} Phi={row['bed_solid_fraction']:.4f}+-"
              f"{row['bed_solid_fraction_stderr']:.4f} Theta={row['dimensionless_temperature']:.4g}"
              f" Tx/Ty={row['temperature_anisotropy']:.3f} Z={row['bed_coordination_number']:.2f}"
              f" ratio={row['kinetic_stress_ratio']:.3g} mu_w={row['wall_friction']:.3f}"
              f" Theta_w={row['wall_dimensionless_temperature']:.3g}"
              f" P_s={row['bed_pressure']:.0f} plate_normal={row['plate_normal']:.0f}"
              f" sigma_xy={-row['bed_shear_stress']:.0f} plate_shear={row['plate_shear']:.0f}",
              flush=True)
    check_sweep(rows)


def check_sweep(rows):
    """The assertions of :func:`test_mu_of_I_sweep` on its rows (one dict per run)."""
    rows.sort(key=lambda r: r["inertial_number"])
    inertial = np.array([r["inertial_number"] for r in rows])
    mu = np.array([r["effective_friction"] for r in rows])
    mu_err = np.array([r["effective_friction_stderr"] for r in rows])
    phi = np.array([r["bed_solid_fraction"] for r in rows])
    theta = np.array([r["dimensionless_temperature"] for r in rows])
    # every run is steady: the bulk shear stress is the plate's (3 % in the
    # default-suite cell; 6 % leaves room for 100 snapshots of a faster flow)
    for r in rows:
        assert -r["bed_shear_stress"] == pytest.approx(r["plate_shear"], rel=0.06)
    # the sweep spans the dense regime, I rises with the plate speed
    assert inertial[0] < 1e-2 and inertial[-1] > 0.2
    assert [r["velocity"] for r in rows] == sorted(r["velocity"] for r in rows)
    # mu(I): 0.3-0.4 at I ~ 1e-2, rising above it by more than the errors
    near = np.argmin(abs(np.log(inertial / 1e-2)))
    assert 0.3 <= mu[near] <= 0.4
    above = inertial >= 1e-2
    assert np.all(np.diff(mu[above]) > 2 * np.hypot(mu_err[above][1:], mu_err[above][:-1]))
    # against GDR MiDi: within 0.07, the spread of mu_s between glass beads
    # (0.38) and DEM spheres (0.35-0.38) plus the small cell's boundaries
    np.testing.assert_allclose(mu, midi_friction(inertial), atol=0.07)
    # Phi(I): ~0.6 at the slowest, falling with I, linear (da Cruz) with
    # Phi_c in the 3D range (0.58-0.59 monodisperse, up to ~0.61 for this
    # polydispersity) and a dilatancy slope of a few tenths
    assert 0.58 <= phi[0] <= 0.62
    assert np.all(np.diff(phi) < 0)
    slope, phi_c = np.polyfit(inertial, phi, 1)
    assert 0.58 <= phi_c <= 0.62 and 0.1 <= -slope <= 0.5
    # Theta(I): a power law (rms log residual < 0.25) with exponent 1 to 2.2
    fit = np.polyfit(np.log(inertial), np.log(theta), 1)
    residual = np.log(theta) - np.polyval(fit, np.log(inertial))
    assert 1.0 <= fit[0] <= 2.2 and np.sqrt(np.mean(residual**2)) < 0.25
    # seed Figs. THETA c, SIGMA_SIGMA, FORCE_CHAINS: isotropic temperature in
    # dry dense flow, a kinetic share of the deviatoric stress rising with I,
    # a coordination number falling with it
    for r in rows:
        assert 0.8 < r["temperature_anisotropy"] < 1.25
    ratio = [r["kinetic_stress_ratio"] for r in rows]
    coordination = [r["bed_coordination_number"] for r in rows]
    assert np.all(np.diff(ratio) > 0) and np.all(np.diff(coordination) < 0)
