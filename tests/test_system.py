"""System-level physics: conservation, settling, stiff cases, blow-ups, bad input."""
import math
import os
import subprocess
import sys

import numpy as np
import pytest

import basalseis
from basalseis.dem import Material, System
from basalseis.dem.packing import bumpy_plate, loose_lattice, slab_volume_fraction
from naive import normal_forces

D = 0.005
R = D / 2


def dense_gas(dt_factor=100, n_side=8, spacing=1.25, seed=0, restitution=1.0, friction=0.0,
              jitter=0.2):
    mat = Material(D, 1050.0, restitution=restitution, friction=friction)
    L = n_side * spacing * D
    sim = System(box=(L, L, L), periodic=(True, True, True), gravity=(0, 0, 0), material=mat,
                 dt_factor=dt_factor)
    x = loose_lattice([0, 0, 0], [L, L, L], D, spacing=spacing, jitter=jitter, seed=seed)
    rng = np.random.default_rng(seed)
    v = rng.normal(0, 1.0, x.shape)
    v -= v.mean(axis=0)
    sim.add_particles(x, R, velocity=v, omega=rng.normal(0, 100.0, x.shape))
    return sim


def test_energy_conserved_elastic_frictionless_gas():
    """e_n = 1, mu = 0: total energy drifts < 1e-6 over 1e5 steps (dt_factor 100).

    Drift = mean energy of the last tenth minus that of the first tenth, over
    samples every 100 steps (the instantaneous value also carries the
    bounded O((omega dt)^2) oscillation of velocity Verlet inside contacts,
    ~8e-7 here).  About 4000 collisions happen.  At dt_factor 50 the drift is
    ~1e-5 (benchmarks/error_vs_runtime.py).
    """
    sim = dense_gas(dt_factor=100)
    energy = []
    for _ in range(1000):
        sim.run(steps=100)
        energy.append(sim.kinetic_energy() + sim.elastic_energy())
    energy = np.array(energy)
    drift = (energy[-100:].mean() - energy[:100].mean()) / energy[0]
    assert abs(drift) < 1e-6
    assert sim.step == 100_000


def test_momentum_conserved_periodic_box():
    """Pairwise forces (Newton's third law, one buffer sum per particle):
    momentum is conserved to round-off even with friction and damping."""
    sim = dense_gas(restitution=0.6, friction=0.5, dt_factor=50)
    p_scale = np.sum(sim.masses[:, None] * np.abs(sim.velocities))
    p0 = sim.momentum()
    sim.run(steps=5000)
    assert np.all(np.abs(sim.momentum() - p0) < 1e-12 * p_scale)
    assert sim.kinetic_energy() > 0


def test_forces_match_naive_reference():
    """Kernel forces at a snapshot equal the brute-force Eq. FC sum."""
    sim = dense_gas(restitution=0.6, friction=0.0, spacing=1.006, jitter=0.005, n_side=5)
    sim.run(steps=200)
    assert np.count_nonzero(np.abs(sim.forces).sum(axis=1)) > 50  # many contacts
    ref = normal_forces(sim.positions, sim.velocities, sim.radius, sim.masses, sim.fixed,
                        sim.box, sim.periodic, sim.material.kn, sim.material.damping_factor)
    sim._dirty = True  # re-evaluate at the current state with the current velocities
    np.testing.assert_allclose(sim.forces, ref, rtol=1e-9, atol=1e-12 * np.abs(ref).max())


def _poured_bed(n_side=10, n=2000, seed=1):
    mat = Material(D, 1050.0, kn=1e4)  # softer springs: 10x larger dt, overlap < 3e-4 d
    height = 2.2 * n / (0.3 * n_side**2 / (math.pi / 6)) * D + 3 * D
    sim = System(box=(n_side * D, height + 2 * D, n_side * D), periodic=(True, False, True),
                 material=mat)
    sim.add_particles(bumpy_plate(n_side * D, n_side * D, D, seed=seed), R, fixed=True)
    bed = loose_lattice([0, 2 * D, 0], [n_side * D, height, n_side * D], D, n=n, seed=seed + 1)
    sim.add_particles(bed, R, velocity=np.random.default_rng(seed).normal(0, 0.05, bed.shape))
    return sim


def test_settling_packing_fraction_and_plate_force():
    """~2000 grains poured on a frozen bumpy layer come to rest with
    0.57 <= Phi <= 0.64 (random loose to random close packing) and the frozen
    layer carries the bed weight within 1 % (no side walls: in periodic x, z
    the plate is the only support)."""
    sim = _poured_bed()
    free = ~sim.fixed
    weight = sim.masses[free].sum() * 9.81
    # fall (~0.15 s) and settle: at 0.35 s one pour in three (seeds 1-3, chaotic in the
    # last bits) still had 1 mm/s rms in the bulk; at 0.45 s all were below 0.25 mm/s
    sim.run(duration=0.45)
    # at rest: the bulk below the top three layers moves at < 1 mm/s rms.  The
    # kinetic energy left (~1e-4 of the work to lift the bed by d) is a few
    # surface grains rocking in their pockets: rolling without slip dissipates
    # nothing in this model (as in MFiX without rolling friction).
    assert sim.kinetic_energy() < 1e-3 * weight * D
    y = sim.positions[:, 1]
    top = np.sort(y[free])[-50:].mean()
    bulk = free & (y < top - 3 * D)
    assert np.sqrt(np.mean(np.sum(sim.velocities[bulk] ** 2, axis=1))) < 1e-3
    load = np.mean([(sim.run(steps=100), sim.forces[sim.fixed].sum(axis=0))[1]
                    for _ in range(50)], axis=0)  # mean over 0.019 s
    assert -load[1] == pytest.approx(weight, rel=1e-2)
    assert abs(load[0]) < 1e-2 * weight and abs(load[2]) < 1e-2 * weight
    area = sim.box[0] * sim.box[2]
    phi = slab_volume_fraction(sim.positions[free], R, 3 * D, top - 3 * D, area)
    assert 0.57 <= phi <= 0.64


def max_overlap(mat, speed, m_eff):
    w0 = math.sqrt(mat.kn / m_eff)
    zeta = mat.damping_factor / 2
    return speed / w0 * math.exp(-zeta * math.acos(zeta) / math.sqrt(1 - zeta**2))


@pytest.mark.parametrize("kn", [1e2, 1e4, 1e6, 1e8, 1e10])
@pytest.mark.parametrize("speed", [0.1, 2.0, 20.0])
@pytest.mark.parametrize("e", [0.01, 0.6, 1.0])
def test_stiff_and_extreme_cases(kn, speed, e):
    """With the automatic time step every case is stable: it rebounds with e_n
    (0.5 %) when the analytic maximum overlap is below the 5 % blow-up limit,
    and stops with a SimulationError naming step and particle when above."""
    mat = Material(D, 1050.0, kn=kn, restitution=e, friction=0.3)
    sim = System(box=(0.5, 0.5, 0.5), gravity=(0, 0, 0), material=mat, dt_factor=50)
    sim.add_particles([[0.2, 0.25, 0.25], [0.2 + D + 2.5 * speed * sim.dt, 0.25, 0.25]], R,
                      velocity=[[0, 0, 0], [-speed, 0, 0]], fixed=[True, False])
    overlap = max_overlap(mat, speed, mat.mass) / D
    if speed * sim.dt > 0.5 * sim.skin or overlap > 0.06:
        with pytest.raises(basalseis.SimulationError) as info:
            sim.run(duration=3 * mat.wall_collision_time)
        assert info.value.particle == 1 and info.value.step >= 0
        assert "step" in str(info.value) and "particle 1" in str(info.value)
        return
    if overlap > 0.04:
        pytest.skip("analytic maximum overlap too close to the 5 % limit")
    sim.run(duration=3 * mat.wall_collision_time)
    assert np.all(np.isfinite(sim.velocities))
    # dt_factor 50 (not 100): 2 % of e_n, or 2e-3 absolute for e_n = 0.01
    assert sim.velocities[1, 0] / speed == pytest.approx(e, rel=2e-2, abs=2e-3)


def test_blow_up_reports_step_and_particle():
    mat = Material(D, 1050.0)
    sim = System(box=(0.05, 0.05, 0.05), gravity=(0, 0, 0), material=mat)
    sim.add_particles([[0.01, 0.025, 0.025], [0.03, 0.025, 0.025]], R,
                      velocity=[[0, 0, 0], [0, 0, 0]])
    sim.run(steps=10)
    sim.velocities = [[0, 0, 0], [0, 200.0, 0]]  # leaves the box
    with pytest.raises(basalseis.SimulationError, match="particle 1") as info:
        sim.run(steps=10_000)
    assert info.value.particle == 1
    assert 10 < info.value.step < 10_000


def test_particle_leaving_box():
    sim = System(box=(0.05, 0.05, 0.05), gravity=(0, -9.81, 0))
    sim.add_particles([[0.025, 0.004, 0.025]], R)
    with pytest.raises(basalseis.SimulationError, match="left the"):
        sim.run(duration=0.1)


@pytest.mark.parametrize("call, match", [
    (lambda s: s.add_particles(np.zeros((3, 2)), R), "positions"),
    (lambda s: s.add_particles(np.full((2, 3), 0.02), [R, R, R]), "radius"),
    (lambda s: s.add_particles([[0.01, 0.01, 0.01]], -R), "radius"),
    (lambda s: s.add_particles([[0.01, 0.01, 0.01]], R, velocity=np.zeros((2, 3))), "velocity"),
    (lambda s: s.add_particles([[0.01, 0.2, 0.01]], R), "outside the box"),
    (lambda s: s.add_particles([[0.01, 0.01, 0.01], [0.012, 0.01, 0.01]], R), "overlap"),
    (lambda s: s.add_particles([[np.nan, 0.01, 0.01]], R), "finite"),
    (lambda s: s.run(steps=10, duration=1.0), "exactly one"),
    (lambda s: s.run(), "exactly one"),
    (lambda s: s.run(steps=-1), "steps"),
    (lambda s: s.add_wall("x", 0.0), "periodic"),
])
def test_bad_input(call, match):
    sim = System(box=(0.05, 0.05, 0.05), periodic=(True, False, True))
    with pytest.raises(ValueError, match=match):
        call(sim)


def test_bad_constructor_arguments():
    with pytest.raises(ValueError, match="box"):
        System(box=(0.05, -1, 0.05))
    with pytest.raises(ValueError, match="gravity"):
        System(box=(0.05, 0.05, 0.05), gravity=(0, 1))
    with pytest.raises(TypeError, match="material"):
        System(box=(0.05, 0.05, 0.05), material="glass")
    with pytest.raises(ValueError, match="skin"):
        System(box=(0.05, 0.05, 0.05), skin=-1.0)
    with pytest.raises(ValueError, match="periodic"):
        System(box=(0.010, 0.05, 0.05), periodic=(True, False, False)).add_particles(
            [[0.005, 0.01, 0.01]], R)


def test_frictionless_keeps_no_history():
    sim = dense_gas(friction=0.0)
    sim.run(steps=10)
    assert sim._hist.shape == (0, 3)
    sim2 = dense_gas(friction=0.5)
    sim2.run(steps=10)
    assert sim2._hist.shape == (len(sim2._nbr), 3)


def test_contact_flags_hold_the_overlaps_of_the_last_step():
    """After each step a pair's contact flag says whether it overlaps at the
    current positions (the onset and end corrections key on it)."""
    sim = dense_gas(restitution=0.6, friction=0.5, spacing=1.02, jitter=0.01, n_side=6)
    for _ in range(5):
        sim.run(steps=337)
        assert sim._touch.any() and not sim._touch.all()
        np.testing.assert_array_equal(sim._touch, sim._overlapping_pairs())


def test_state_without_contact_flags_resumes_the_same_run():
    """A checkpoint written before the contact flags existed continues the run
    bit for bit: the flags are rebuilt from the overlaps."""
    sim = dense_gas(restitution=0.6, friction=0.5, spacing=1.02, jitter=0.01, n_side=6)
    sim.run(steps=500)
    assert sim._touch.any()
    state = sim.get_state()
    del state["_touch"]
    other = dense_gas(restitution=0.6, friction=0.5, spacing=1.02, jitter=0.01, n_side=6)
    other.set_state(state)
    sim.run(steps=200)
    other.run(steps=200)
    np.testing.assert_array_equal(other.positions, sim.positions)
    np.testing.assert_array_equal(other.omegas, sim.omegas)


def test_moving_a_contact_apart_drops_its_spring():
    """Separating two touching grains with the positions setter drops their
    tangential spring, so touching again starts from none (no tangential force
    at rest).  Before the fix the old spring came back: 0.14 N here."""
    mat = Material(D, 1050.0, friction=0.5)
    sim = System(box=(0.05, 0.05, 0.05), gravity=(0, 0, 0), material=mat)
    x0 = np.array([[0.02, 0.025, 0.025], [0.02 + 0.999 * D, 0.025, 0.025]])
    sim.add_particles(x0, R, velocity=[[0, 0.1, 0], [0, -0.1, 0]])
    sim.run(steps=5)
    assert np.abs(sim._hist).max() > 0
    apart = sim.positions
    apart[1, 0] += 0.04 * D  # out of contact, inside the skin
    sim.positions = apart
    sim.velocities = np.zeros((2, 3))
    sim.run(steps=5)
    assert not sim._touch.any() and not np.abs(sim._hist).any()
    sim.positions = x0
    sim.velocities = np.zeros((2, 3))
    sim.omegas = np.zeros((2, 3))  # no dashpot force either: only a spring could act
    tangential = sim.forces[0] - np.dot(sim.forces[0], [1, 0, 0]) * np.array([1, 0, 0])
    assert np.abs(tangential).max() == 0.0


def test_positions_setter_wraps_periodic_axes():
    sim = dense_gas(n_side=4)
    x = sim.positions
    x[0, 0] += 1.7 * sim.box[0]
    sim.positions = x
    assert 0.0 <= sim.positions[0, 0] < sim.box[0]
    x[0, 0] = np.nextafter(0.0, -1.0)  # np.mod rounds it to the box length
    sim.positions = x
    assert sim.positions[0, 0] == 0.0


@pytest.mark.parametrize("bad", [np.inf, -np.inf, np.nan])
def test_non_finite_velocity_is_reported(bad):
    sim = dense_gas(n_side=4)
    sim.run(steps=5)
    sim._v[3, 1] = bad  # past the setter, which refuses it: the engine's own check
    with pytest.raises(basalseis.SimulationError, match="non-finite") as info:
        sim.run(steps=10)
    assert info.value.particle == 3


_DETERMINISM = """
import numpy as np, sys
sys.path.insert(0, {tests!r})
from test_system import dense_gas
sim = dense_gas(restitution=0.6, friction=0.5, dt_factor=50, spacing=1.06, jitter=0.05,
                n_side=18)  # 5832 particles: above PARALLEL_MIN_PARTICLES, so threads are used
sim.run(steps=1000)
np.save({out!r}, np.concatenate([sim.positions, sim.velocities, sim.omegas]))
import numba
open({out!r} + ".layer", "w").write(numba.threading_layer())
"""


def _run_with_threads(threads, out, tmp_path, layer=None):
    """The gas's final state from a fresh process on ``threads`` threads, and the
    threading layer it ran on (``layer`` forces one)."""
    env = dict(os.environ, NUMBA_NUM_THREADS=str(threads))
    if layer is not None:
        env["NUMBA_THREADING_LAYER"] = layer
    code = _DETERMINISM.format(tests=os.path.dirname(__file__), out=str(out))
    subprocess.run([sys.executable, "-c", code], check=True, env=env, cwd=tmp_path)
    with open(str(out) + ".layer") as f:
        return np.load(out), f.read()


def test_deterministic_for_fixed_threads_and_close_across(tmp_path):
    """Same thread count: the same bits, on TBB (the default where the tbb package
    is installed) and on OpenMP alike, since each chunk of particles writes its own
    buffers whichever thread runs it; another thread count agrees to round-off."""
    a, layer = _run_with_threads(2, tmp_path / "a.npy", tmp_path)
    b, _ = _run_with_threads(2, tmp_path / "b.npy", tmp_path)
    c, _ = _run_with_threads(1, tmp_path / "c.npy", tmp_path)
    d, omp = _run_with_threads(2, tmp_path / "d.npy", tmp_path, layer="omp")
    assert layer == ("tbb" if basalseis._numba.TBB else "omp") and omp == "omp"
    np.testing.assert_array_equal(a, b)  # same thread count: same bits
    np.testing.assert_array_equal(a, d)  # and the same on the other layer
    # another thread count sums the chunk buffers in another order; 1000 steps
    # of a dense frictional gas amplify that round-off, so positions agree to
    # ~1e-9 m (2e-7 d), not to the bit
    assert not np.array_equal(a, c)  # the threads really split the work
    n = len(a) // 3
    np.testing.assert_allclose(a[:n], c[:n], rtol=0, atol=1e-9)


def test_tbb_is_loaded_where_it_is_installed():
    """The install brings the tbb package on Linux x86_64; basalseis must then find
    its library, or Numba silently falls back to OpenMP (docs/engine.md, "Threads";
    benchmarks/README.md, "Threading layer")."""
    from importlib import metadata

    try:
        metadata.version("tbb")
    except metadata.PackageNotFoundError:
        pytest.skip("the tbb package is not installed")
    if os.environ.get("NUMBA_THREADING_LAYER", "default").lower() in ("omp", "workqueue"):
        pytest.skip("NUMBA_THREADING_LAYER chooses another layer")
    assert basalseis._numba.TBB is not None and os.path.exists(basalseis._numba.TBB)
    dense_gas(n_side=4).run(steps=2)  # starts Numba's threading layer
    import numba

    assert numba.threading_layer() == "tbb"


def _walled_frictional_gas():
    """176 frictional grains thrown at a flat floor (y = 0) plus one frozen grain."""
    mat = Material(D, 1050.0, kn=3e4, restitution=0.6, friction=0.53)
    L = 6 * D
    sim = System(box=(L, 2 * L, L), periodic=(True, False, True), gravity=(0, -9.81, 0), material=mat)
    sim.add_wall("y", 0.0, +1)
    x = loose_lattice([0, 0.52 * D, 0], [L, 1.6 * L, L], D, spacing=1.15, jitter=0.1, seed=1)
    rng = np.random.default_rng(1)
    sim.add_particles(x, R, velocity=rng.normal(0, 0.5, x.shape) - [0, 0.3, 0],
                      omega=rng.normal(0, 50.0, x.shape))
    sim.add_particles([[0.5 * L, 1.9 * L, 0.5 * L]], R, fixed=[True])
    return sim


def test_one_call_equals_single_steps():
    """2 000 steps in one call (fused kick-drift steps, whose forces stay in registers,
    engine.reduce_kick) against 2 000 calls of one step (none fused, every force stored):
    the same state to round-off. Measured: 1e-13 of the largest velocity, 3e-14 N of 1 N
    in the forces; reading the unstored forces in the floor contacts instead (the bug this
    guards against) gave 2e-3 and 4e-3. Grains touch the floor in about a fifth of the
    steps, so its contacts' velocity prediction is exercised."""
    once, steps = _walled_frictional_gas(), _walled_frictional_gas()
    once.run(steps=2000)
    for _ in range(2000):
        steps.run(steps=1)
    for name in ("positions", "velocities", "omegas", "forces", "torques"):
        a, b = getattr(once, name), getattr(steps, name)
        assert np.abs(a - b).max() <= 1e-10 * np.abs(a).max(), name
    assert np.abs(once.forces).max() > 0.1  # contacts were live at the end


@pytest.mark.parametrize("gap, ok", [(-0.011, False), (-0.009, True)])
def test_overlapping_positions_are_refused_with_the_pair(gap, ok):
    """Two grains overlapping by more than OVERLAP_TOLERANCE (1 % of a diameter) are
    refused, naming the pair and the overlap; 0.9 % passes. Across a periodic boundary, so
    the minimum image is used (0.5 d from each face)."""
    box = (10 * D, 10 * D, 10 * D)
    x = np.array([[0.5 * D, 5 * D, 5 * D], [box[0] - (0.5 + gap) * D, 5 * D, 5 * D],
                  [5 * D, 5 * D, 5 * D]])
    sim = System(box=box, periodic=(True, False, True), material=Material(D, 1050.0))
    if ok:
        sim.add_particles(x, R)
        return
    with pytest.raises(ValueError, match=r"particles 0 and 1 overlap by 1\.1 % of a diameter"):
        sim.add_particles(x, R)


def test_the_pair_loop_writes_forces_directly_but_for_a_small_halo():
    """The pair loop adds each chunk's forces to f and tq directly where no earlier chunk
    writes, and into a halo below that (engine.pair_forces, engine._row_chunks): on one
    chunk there is no halo; on two and three the halos cover exactly the particles an
    earlier chunk's pairs reach, which for grains stored layer by layer is a small part of
    the cell; the layout partitions the particles; and the forces after a run obey Newton's
    third law to round-off.  (A force left in a buffer from an earlier step is caught by
    test_one_call_equals_single_steps and test_settling_packing_fraction_and_plate_force:
    without kick_drift's clearing both fail.)"""
    import numba
    before = numba.get_num_threads()
    try:
        for threads in sorted({1, min(2, numba.config.NUMBA_NUM_THREADS), min(3, numba.config.NUMBA_NUM_THREADS)}):
            numba.set_num_threads(threads)
            sim = dense_gas(restitution=0.6, friction=0.5, spacing=1.006, jitter=0.005,
                            n_side=11)  # 1 331 grains: a chunk per thread
            sim.run(steps=100)
            rows, n = sim._rows, sim.n_particles
            assert rows.shape == (threads + 1, 3) and tuple(rows[-1, :2]) == (n, n)
            assert sim._fhalo.shape == sim._thalo.shape == (rows[-1, 2], 3)
            # the halo of chunk c: from its first row to one past the last particle the
            # earlier chunks' pairs write (their rows i and neighbours j)
            start, nbr = sim._start, sim._nbr
            top = -1
            for c in range(threads):
                assert rows[c, 1] == max(rows[c, 0], top + 1)
                assert rows[c, 2] == (rows[:c, 1] - rows[:c, 0]).sum()
                for i in range(rows[c, 0], rows[c + 1, 0]):
                    if start[i + 1] > start[i]:
                        top = max(top, i, int(nbr[start[i]:start[i + 1]].max()))
            assert np.all(np.diff(rows[:, 1]) >= 0)  # rows[c, 1]:rows[c+1, 1] partition them
            assert not sim._fhalo.any() and not sim._thalo.any()  # the particle pass zeroed them
            after_run = sim.forces
            assert np.count_nonzero(np.abs(after_run).sum(axis=1)) > 500
            assert np.abs(after_run.sum(axis=0)).max() < 1e-12 * np.abs(after_run).sum()
            sim.positions = sim.positions
            sim.run(steps=10)
            assert not sim._fhalo.any()
            # this gas is periodic in every direction, so chunk 0's pairs reach the last
            # layers: the halo is about half the cell. A cell stored layer by layer and
            # bounded in y (a shear cell's bed) has a halo of about a layer per chunk.
            if threads == 2:
                assert 0.3 * n < rows[-1, 2] < 0.7 * n
                from basalseis.scenes.geometry import build, shear_cell
                # 12 d x 12 d x 10 d, 1 794 grains in about 10 layers (two chunks): the
                # halo is the grains within a contact of the chunk boundary, about one
                # layer (measured 121, 6.7 %); a halo of all the upper chunk would be 47 %
                cell, _ = build(shear_cell(diameter=0.005, size=(12, 12), height=10, seed=0))
                cell.run(steps=2)
                assert cell._rows.shape == (3, 3)
                assert 0 < cell._rows[-1, 2] < 0.15 * cell.n_particles
    finally:
        numba.set_num_threads(before)


def test_adding_particles_keeps_the_inputs_and_allocates_each_array_once():
    """``add_particles`` leaves the caller's arrays alone (a fixed grain's velocity is
    zeroed in the system's copy, not in the input) and builds a bed without copies
    of its inputs.  The peak that tracemalloc sees during the call (NumPy's and
    Numba's arrays) is the system's own particle arrays (145 B per particle) plus
    the overlap check's contact list (measured 44 B, 0.3x): within 1.5x.  Copying
    each input and concatenating temporaries, as before, measured 1.97x."""
    import tracemalloc

    mat = Material(D, 1050.0, friction=0.5)
    L = 20 * D
    sim = System(box=(L, L, L), periodic=(True, False, True), gravity=(0, -9.81, 0), material=mat)
    x = loose_lattice([0, 0, 0], [L, L, L], D, spacing=1.25, jitter=0.2, seed=3)
    n = len(x)
    assert n > 3000
    rng = np.random.default_rng(3)
    v, w = rng.normal(0, 0.1, x.shape), rng.normal(0, 10.0, x.shape)
    fixed = x[:, 1] < 2 * D
    inputs = [a.copy() for a in (x, v, w, fixed)]
    sim.add_particles(x[:10], R)  # rows already there: the arrays grow
    tracemalloc.start()
    try:
        sim.add_particles(x[10:], R, velocity=v[10:], omega=w[10:], fixed=fixed[10:])
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    for a, b in zip((x, v, w, fixed), inputs):
        np.testing.assert_array_equal(a, b)
    own = sum(getattr(sim, name).nbytes for name in
              ("_x", "_v", "_w", "_f", "_tq", "_radius", "_fixed", "_invm", "_invi"))
    assert peak <= 1.5 * own, (peak, own)
    np.testing.assert_array_equal(sim.velocities[10:][fixed[10:]], 0.0)
    np.testing.assert_array_equal(sim.velocities[10:][~fixed[10:]], v[10:][~fixed[10:]])
    m = mat.density * 4.0 / 3.0 * np.pi * np.full(n - 10, R) ** 3  # as NumPy rounds it
    np.testing.assert_array_equal(sim._invm[10:], np.where(fixed[10:], 0.0, 1.0 / m))
