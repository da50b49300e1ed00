"""Scenes and the force plate: parameters, force balance, sampling, resume."""
import warnings

import numpy as np
import pytest

import basalseis
from basalseis.scenes import SmallDomainWarning, build, inclined_chute, shear_cell
from basalseis.scenes.runup import (HEIGHT_TOLERANCE, STEADY_SIGMAS, STEADY_SUB_BLOCKS,
                             SteadyStateWarning, _is_steady, _monitor)
from basalseis.scenes.simulation import simulate, steps_per_sample

warnings.filterwarnings("ignore", category=SmallDomainWarning)


@pytest.mark.parametrize("call, match", [
    (lambda: shear_cell(pressure=-1.0), "pressure"),
    (lambda: shear_cell(wall_velocity=-1.0), "wall_velocity"),
    (lambda: shear_cell(size=(4, 40)), "size"),
    (lambda: shear_cell(height=5), "height"),
    (lambda: inclined_chute(height=10), "height"),
    (lambda: inclined_chute(angle=0.0), "angle"),
    (lambda: inclined_chute(angle=90.0), "angle"),
    (lambda: inclined_chute(angle=95.0), "angle"),
    (lambda: shear_cell(diameter=0.005, material=basalseis.Material(0.001, 1050.0)),
     "diameter"),
])
def test_bad_scene_parameters(call, match):
    with pytest.raises(ValueError, match=match):
        call()


def test_small_domain_warns():
    with pytest.warns(SmallDomainWarning):
        shear_cell(size=(8, 8), height=10)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        shear_cell(size=(40, 40), height=20)


def test_seed_parameters():
    cell = shear_cell()
    assert cell.size == (40, 40) and cell.height == 20 and cell.pressure == 2000.0
    assert cell.material.kn == pytest.approx(2e8 * 0.005)
    assert cell.plate_area == pytest.approx((40 * 0.005) ** 2)
    # Table 1: dt = t_col/50; the sample interval holds a whole number of steps
    n = steps_per_sample(cell, 100e3)
    assert 1.0 / (100e3 * n) <= cell.material.timestep(50) < 1.0 / (100e3 * (n - 1))


@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    """A small dry shear cell (8 d x 8 d x 10 d, I ~ 0.1), steady, 0.2 s at 100 kHz."""
    cell = shear_cell(size=(8, 8), height=10, wall_velocity=2.0, seed=3)
    out = tmp_path_factory.mktemp("run") / "run.nc"
    ds = simulate(cell, duration=0.2, sampling_rate=100e3, out=out, chunk_duration=0.01)
    return cell, ds, out


def test_record_length_and_sampling(small_run):
    cell, ds, _ = small_run
    assert ds.sizes["time"] == 20000
    np.testing.assert_allclose(np.diff(ds["time"].values), 1e-5, rtol=1e-9)
    for name in ("force_x", "force_y", "force_z"):
        assert ds[name].attrs["units"] == "N" and ds[name].attrs["long_name"]
    # tiles sum to the total to round-off
    total = ds["force_tiles"].sum(["tile_x", "tile_z"])
    np.testing.assert_allclose(total.sel(component="y"), ds["force_y"],
                               rtol=1e-12, atol=1e-12 * float(abs(ds["force_y"]).max()))
    assert ds.attrs["plate_area"] == pytest.approx(cell.plate_area)


def test_steady_shear_cell_force_balance(small_run):
    """Time-mean normal force on the plate = P A + grain weight (2 %): the top
    plate carries no weight of its own and the cell has no side walls.  In an
    8 d x 8 d cell the load rides on a few force chains and 20 ms means scatter
    by ~10 %; over 0.2 s (8 strain units) the mean settles to ~1 %."""
    cell, ds, _ = small_run
    weight = ds.attrs["n_grains"] * cell.material.mass * 9.81
    expected = cell.pressure * cell.plate_area + weight
    assert float(ds["force_y"].mean()) == pytest.approx(expected, rel=2e-2)
    assert ds.attrs["steady"] == 1
    assert 0.0 < ds.attrs["mu_w"] < 1.0
    # no ringing: the plate's y velocity stays far below the shearing velocity
    assert float(ds["top_plate_velocity_y"].std()) < 0.05 * cell.wall_velocity


def _plate_trend(ds):
    """Linear trend of the top plate's height over the record [m]."""
    height = ds["top_plate_height"].values
    return np.polyfit(ds["time"].values, height, 1)[0] * float(ds["time"][-1])


def test_top_plate_creep_stays_within_the_compaction_of_small_cells(small_run):
    """Once steady, the top plate of this 8 d cell moves by less than 0.2 d
    over the 0.2 s record (8 strain units): a bound for cells on a smoother
    plate (``plate_relief=0.5``), whose small monodisperse beds keep
    compacting under shear long after the stationarity test has passed; their
    plate sinks by up to about 0.15 d over such a record
    (docs/validation/plate_roughness.md, "Compaction of small cells").  A
    plate that drifts or rings for another reason (a servo or integration
    fault) goes well past 0.2 d."""
    cell, ds, _ = small_run
    assert abs(_plate_trend(ds)) < 0.2 * cell.diameter


def test_top_plate_does_not_drift(small_run):
    """The target of issue #3: once steady, the plate's trend over the record
    stays below 0.05 d.  On the default plate (relief 0.8 d, the seed's
    roughness) small cells do not crystallise, so their plate stays within a
    few hundredths of d; on relief 0.5 they sink by over half a diameter and
    this bound does not hold (docs/validation/plate_roughness.md,
    "Compaction of small cells", ``benchmarks/small_cell_compaction.py
    --relief``)."""
    cell, ds, _ = small_run
    assert abs(_plate_trend(ds)) < 0.05 * cell.diameter


def test_steady_attrs_record_what_the_test_saw(small_run):
    """The last comparison of the stationarity test is in the attributes: every
    quantity's change within its limit (the larger of the floor and 2.5
    standard errors), the height's trend over the last block within its own."""
    cell, ds, _ = small_run
    a = ds.attrs
    assert a["steady_quantities"] == "force_x force_y top_plate_height streamwise_imbalance"
    assert a["steady_sigmas"] == STEADY_SIGMAS and a["steady_tolerance"] == 0.05
    assert 2 <= a["steady_blocks"] <= 20
    diff, se, limit = (np.asarray(a[k], float) for k in
                       ("steady_difference", "steady_stderr", "steady_limit"))
    assert diff.shape == se.shape == limit.shape == (4,)
    assert np.all(se > 0) and np.all(np.abs(diff) <= limit)
    assert np.all(limit >= STEADY_SIGMAS * se * (1 - 1e-12))
    fy = float(ds["force_y"].mean())
    assert limit[0] >= 0.05 * 0.9 * fy and limit[2] >= HEIGHT_TOLERANCE * cell.diameter
    assert limit[3] >= 0.05 * 0.9 * fy
    assert abs(a["steady_trend"]) <= a["steady_trend_limit"]
    assert a["steady_trend_limit"] >= STEADY_SIGMAS * a["steady_trend_stderr"] * (1 - 1e-12)


def _blocks(rng, n, sd, mean=(1.5, 3.7, -0.01, 40.0), m=STEADY_SUB_BLOCKS):
    """n pairs of synthetic blocks of sub-block means as :func:`_monitor` gives
    them for a shear cell: F_x, F_y [N], height [m], the grains' streamwise
    momentum [kg m/s] and the time [s], blocks of 1 s (so the momentum's
    change is the net force in N)."""
    blocks = np.asarray(mean) + rng.normal(size=(n, 2, m, 4)) * np.asarray(sd)
    time = (np.arange(2 * m).reshape(2, m) + 0.5) / m
    return np.concatenate([blocks, np.broadcast_to(time[None, :, :, None], (n, 2, m, 1))], axis=-1)


#: sub-block scatter of an 8 d cell at I ~ 0.15 (measured): 6 % and 13 % of F_y,
#: 0.05 d, and 1 % of F_y for the momentum (2.5 % of F_x at I ~ 0.1)
_CELL_NOISE = (0.06 * 3.7, 0.13 * 3.7, 0.05 * 0.005, 0.01 * 3.7)


def test_stationarity_test_passes_noisy_stationary_blocks():
    """Stationary blocks as noisy as an 8 d cell's pass the noise-aware test
    (2.5 standard errors per check: ~88 % of the pairs pass all four), where
    the fixed floors alone (sigmas=0: 5 % on the forces, 0.01 d on the
    height and its trend) pass ~3 % of them."""
    cell = shear_cell(size=(8, 8), height=10)
    pairs = _blocks(np.random.default_rng(0), 400, _CELL_NOISE)
    new = np.mean([_is_steady(cell, a, b, 0.05)[0] for a, b in pairs])
    floors = np.mean([_is_steady(cell, a, b, 0.05, sigmas=0.0)[0] for a, b in pairs])
    assert new > 0.8
    assert floors < 0.1


def test_stationarity_test_rejects_resolved_changes():
    """A change well beyond the noise fails, and so does a bed creeping within
    the newer block although the two block means agree."""
    cell = shear_cell(size=(8, 8), height=10)
    rng = np.random.default_rng(1)
    d, m = cell.diameter, STEADY_SUB_BLOCKS
    quiet = (0.01, 0.01, 0.002 * d, 0.01)
    prev, cur = _blocks(rng, 1, quiet)[0]
    assert _is_steady(cell, prev, cur, 0.05)[0]
    shifted = cur + np.array([0.5, 0.0, 0.0, 0.0, 0.0])  # F_x up by 13 % of F_y, ~100 standard errors
    steady, seen = _is_steady(cell, prev, shifted, 0.05)
    assert not steady and abs(seen["difference"][0]) > seen["limit"][0]
    creep = cur.copy()
    creep[:, 2] += 0.1 * d * (np.arange(m) - (m - 1) / 2) / m  # 0.1 d per block, mean kept
    steady, seen = _is_steady(cell, prev, creep, 0.05)
    assert not steady
    assert np.all(np.abs(seen["difference"]) <= seen["limit"])
    assert seen["trend"] == pytest.approx(0.1 * d, rel=0.1)
    assert abs(seen["trend"]) > seen["trend_limit"]


def test_momentum_balance_rejects_a_bed_still_speeding_up():
    """Forces, height and trend steady, but the grains' momentum grows: by a
    step of 15 % of F_y per block between the blocks, or as a steady ramp of
    that rate within both (whose scatter the standard error must not take for
    noise).  A net streamwise force, so not steady; the floor is 5 % of F_y,
    and the force is the momentum's change over the time between the blocks'
    centres (here 1 s; a pause between the blocks is divided out)."""
    cell = shear_cell(size=(8, 8), height=10)
    prev, cur = _blocks(np.random.default_rng(3), 1, (0.01, 0.01, 1e-5, 0.01))[0]
    assert _is_steady(cell, prev, cur, 0.05)[0]
    pull = 0.15 * 3.7
    step = cur.copy()
    step[:, 3] += pull
    ramp_prev, ramp_cur = prev.copy(), cur.copy()
    ramp_prev[:, 3] += pull * prev[:, 4]
    ramp_cur[:, 3] += pull * cur[:, 4]
    for older, newer in ((prev, step), (ramp_prev, ramp_cur)):
        steady, seen = _is_steady(cell, older, newer, 0.05)
        assert not steady
        assert seen["difference"][3] == pytest.approx(pull, rel=0.05)
        over = np.abs(seen["difference"]) > seen["limit"]
        assert over.tolist() == [False, False, False, True]
        assert seen["limit"][3] == pytest.approx(0.05 * cur[:, 1].mean())
    # the same momentum gained over twice the time is half the force
    later = step.copy()
    later[:, 4] += 1.0
    assert _is_steady(cell, prev, later, 0.05)[1]["difference"][3] == pytest.approx(pull / 2, rel=0.05)


def test_fast_start_up_fails_the_momentum_balance(monkeypatch):
    """An 8 d x 8 d x 10 d cell started at 5 m/s needs at least
    rho Phi V^2 / (2 mu P) ~ 10 strain units to bring its bed up to speed.
    Over its first 8 blocks every comparison fails the momentum balance (the
    top plate pulls 0.4-1.8 F_x harder than the force plate holds, measured on
    relief 0.5; docs/validation/stationarity.md), while in some of them the
    forces, the height and its trend pass: there
    only the momentum balance holds the run-up.  The momentum the monitor
    reads changes by the net force on the grains: over 400 steps by minus the
    time integral of the contact forces on both plates (velocity Verlet's
    trapezoid, to round-off; gravity has no x part here)."""
    import basalseis.scenes.runup
    from basalseis.scenes.runup import prepare

    seen = []
    steady_test = basalseis.scenes.runup._is_steady

    def watched(*args, **kwargs):
        result = steady_test(*args, **kwargs)
        seen.append(result[1])
        return result

    monkeypatch.setattr(basalseis.scenes.runup, "_is_steady", watched)
    cell = shear_cell(size=(8, 8), height=10, wall_velocity=5.0, seed=1, dt_factor=10)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SmallDomainWarning)
        with pytest.warns(SteadyStateWarning, match="streamwise_imbalance changed by"):
            sim, info = prepare(cell, max_blocks=8)
    assert info["steady"] == 0 and len(seen) == 7
    for s in seen:
        assert s["difference"][3] > s["limit"][3] > 0
    only_momentum = [bool(np.all(np.abs(s["difference"][:3]) <= s["limit"][:3])
                          and abs(s["trend"]) <= s["trend_limit"]) for s in seen]
    assert any(only_momentum)
    # the momentum bookkeeping: Delta P_x = -int (F_top + F_plate) dt
    grains, mass = info["grains"], sim.masses[info["grains"]]
    rec = sim.record(1, 1)
    first = rec["inst"].sum(axis=1)[0, 0] + rec["top"][0, 2]
    p0 = float(np.dot(mass, sim.velocities[grains, 0]))
    rec = sim.record(400, 1)
    on_plates = rec["inst"].sum(axis=1)[:, 0] + rec["top"][:, 2]
    p1 = float(np.dot(mass, sim.velocities[grains, 0]))
    forces = np.concatenate([[first], on_plates])
    impulse = -sim.dt * float(np.sum(0.5 * (forces[1:] + forces[:-1])))
    assert p1 - p0 == pytest.approx(impulse, rel=1e-9, abs=1e-12 * abs(p0))
    assert abs(p1 - p0) > 1e-3 * abs(p0)  # the bed is still being pulled along


def test_transient_in_one_block_does_not_widen_the_test():
    """The top plate landing in the first sub-block of a block (1.5 d in 0.1
    strain) gives that block a huge scatter; the test takes the quieter block's
    scatter, so the next block's 0.15 d lower mean still fails."""
    cell = shear_cell(size=(8, 8), height=10)
    d = cell.diameter
    prev, cur = _blocks(np.random.default_rng(2), 1, (0.1, 0.1, 0.01 * d, 0.1),
                        mean=(1.5, 3.7, -1.8 * d, 40.0))[0]
    prev[0, 2] = -0.3 * d  # the other nine sub-blocks sit at -1.8 d, like the next block
    steady, seen = _is_steady(cell, prev, cur, 0.05)
    assert abs(seen["difference"][2]) == pytest.approx(0.15 * d, rel=0.2)
    assert not steady and abs(seen["difference"][2]) > seen["limit"][2]


def test_monitor_measures_sub_blocks_of_a_chute():
    """The chute's monitor: sub-block means of F_x, F_y and the grains' mean
    streamwise velocity (a fresh, falling bed: only the bookkeeping is checked)."""
    chute = inclined_chute(size=(8, 8), height=20)
    sim, info = build(chute)
    rows = _monitor(chute, sim, info, 100 * sim.dt)
    assert rows.shape == (STEADY_SUB_BLOCKS, 3) and np.all(np.isfinite(rows))
    assert sim.step == 100
    assert rows[-1, 2] == pytest.approx(sim.velocities[info["grains"], 0].mean(), abs=1e-3)


def test_modes_agree_at_low_frequency(small_run):
    """Instantaneous samples and interval means agree once averaged over 10 ms
    (1000 samples, below 100 Hz): they differ only near the sampling rate.
    3 % covers the sampling noise of the instantaneous record (its relative
    scatter is ~0.5 per sample, i.e. ~1.5 % on 1000 correlated samples); the
    means over the whole record agree to 1 %."""
    _, ds, _ = small_run
    inst = ds["force_instant"].sel(component="y").values
    mean = ds["force_mean"].sel(component="y").values
    np.testing.assert_allclose(inst.reshape(-1, 1000).mean(axis=1),
                               mean.reshape(-1, 1000).mean(axis=1), rtol=3e-2)
    assert inst.mean() == pytest.approx(mean.mean(), rel=1e-2)


def test_resume_reproduces_uninterrupted_record(tmp_path):
    """Stop after two chunks, resume: the record equals the uninterrupted one
    (same chunking, same thread count: bit for bit).  A cheap cell (dt =
    t_col/10, two stationarity blocks) keeps the three runs short; the
    checkpoint path is the same for every scene."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")  # small domain, perhaps not steady
        cell = shear_cell(size=(8, 8), height=10, wall_velocity=4.0, seed=3, dt_factor=10,
                          plate_absorber=0.2)  # the absorber's state travels too
        full = simulate(cell, duration=0.02, sampling_rate=100e3, out=tmp_path / "full.nc",
                        chunk_duration=0.005, max_blocks=2)
        out = tmp_path / "part.nc"
        simulate(cell, duration=0.01, sampling_rate=100e3, out=out, chunk_duration=0.005, max_blocks=2)
        resumed = simulate(cell, duration=0.02, sampling_rate=100e3, out=out, chunk_duration=0.005,
                           resume=True, max_blocks=2)
    np.testing.assert_array_equal(resumed["force_y"].values, full["force_y"].values)
    np.testing.assert_array_equal(resumed["force_tiles"].values, full["force_tiles"].values)
    np.testing.assert_array_equal(resumed["time"].values, full["time"].values)
    # the stationarity test's diagnostics travel with the file, and a run that
    # did not pass warned
    for key in ("steady", "steady_blocks", "steady_difference", "steady_limit", "steady_trend",
                "top_plate_absorber_mass", "top_plate_absorber_stiffness", "top_plate_resonance"):
        np.testing.assert_array_equal(resumed.attrs[key], full.attrs[key])
    # the stored resonance is the one the absorber was tuned to (mu = 0.2 of the mode's mass);
    # a resumed file keeps the attributes of its first run, so this checks _attrs' inversion
    mass = full.attrs["top_plate_absorber_mass"]
    _, stiffness, damping = basalseis.scenes.tune_absorber(mass / 0.2,
                                                           full.attrs["top_plate_resonance"], 0.2)
    assert stiffness == pytest.approx(full.attrs["top_plate_absorber_stiffness"], rel=1e-12)
    assert damping == pytest.approx(full.attrs["top_plate_absorber_damping"], rel=1e-12)
    unsteady = sum(issubclass(w.category, SteadyStateWarning) for w in caught)
    assert unsteady == 2 * (1 - full.attrs["steady"])  # full and part; the resume prepares nothing


class _Killed(Exception):
    pass


@pytest.mark.parametrize("kill_at", [11, 16])
def test_run_up_resumes_from_its_checkpoint(tmp_path, monkeypatch, kill_at):
    """A run killed in its run-up resumes from the run-up's checkpoint and gives
    the record of a run never killed, bit for bit (same thread count).

    With a checkpoint at every sub-block, the set-up writes save 1 and block k's
    sub-blocks saves 10 k - 8 ... 10 k + 1: save 11 ends the first block before
    the absorber is tuned (so the resumed run measures the resonance itself),
    save 16 falls in the second block, after the tuning.  The resumed run
    repeats no finished sub-block, and the run-up's file is gone once the
    record has its own checkpoint.  A new run (``resume=False``) refuses an
    older run's checkpoint, and with ``overwrite=True`` deletes it, since a later
    resume would otherwise take it up."""
    import basalseis.scenes.runup as run_up

    cell = shear_cell(size=(8, 8), height=10, wall_velocity=5.0, seed=1, dt_factor=10,
                      plate_absorber=0.2)
    options = dict(duration=0.002, sampling_rate=100e3, chunk_duration=0.001, max_blocks=2)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SteadyStateWarning)
        full = simulate(cell, out=tmp_path / "full.nc", **options)
        out = tmp_path / "part.nc"
        runup = tmp_path / "part.nc.runup.npz"
        save = run_up._RunUpCheckpoint.save
        count = {"saves": 0, "samples": 0}

        def killing_save(self, sim, info, run, partial, force=False):
            save(self, sim, info, run, partial, force)
            count["saves"] += 1
            if count["saves"] == kill_at:
                raise _Killed

        monkeypatch.setattr(run_up, "RUNUP_CHECKPOINT_INTERVAL", 0.0)
        monkeypatch.setattr(run_up._RunUpCheckpoint, "save", killing_save)
        stale = tmp_path / "part.nc.checkpoint.npz"  # an older run's: a new run deletes it
        stale.write_bytes(b"older")
        with pytest.raises(FileExistsError, match="overwrite"):
            simulate(cell, out=out, **options)
        assert stale.read_bytes() == b"older"
        with pytest.raises(_Killed):
            simulate(cell, out=out, overwrite=True, **options)
        assert runup.exists() and not out.exists() and not stale.exists()
        monkeypatch.setattr(run_up._RunUpCheckpoint, "save", save)
        monitor = run_up._monitor

        def counting_monitor(scene, sim, info, duration, partial=None, save=None):
            count["samples"] += 100 - (0 if partial is None else partial["k"])
            return monitor(scene, sim, info, duration, partial, save)

        monkeypatch.setattr(run_up, "_monitor", counting_monitor)
        resumed = simulate(cell, out=out, resume=True, **options)
    assert not runup.exists()
    assert count["samples"] == 200 - 10 * (kill_at - 1)  # what was done is not done again
    for name in ("force_instant", "force_tiles", "top_plate_height"):
        np.testing.assert_array_equal(resumed[name].values, full[name].values)
    for key in ("steady", "steady_blocks", "steady_difference", "steady_limit",
                "top_plate_resonance", "top_plate_absorber_stiffness", "record_start"):
        np.testing.assert_array_equal(resumed.attrs[key], full.attrs[key])


def test_run_up_checkpoint_of_another_scene_or_unreadable(tmp_path):
    """A run-up checkpoint written for another scene or other stationarity settings
    is refused, naming what differs; an unreadable one (a truncated file, or one
    without the key) is reported and the run-up starts again."""
    from basalseis.scenes.runup import _runup_key, _RunUpCheckpoint, prepare

    cell = shear_cell(size=(8, 8), height=10, wall_velocity=5.0, seed=1, dt_factor=10)
    other = shear_cell(size=(8, 8), height=10, wall_velocity=5.0, seed=1, dt_factor=10,
                       pressure=3000.0)
    key = _runup_key(cell, 0.05, 20, 1)
    path = tmp_path / "runup.npz"
    np.savez(path, _runup_key=np.array(_runup_key(other, 0.05, 20, 1)))
    with pytest.raises(ValueError, match=r"another scene .*differ in: pressure\)"):
        _RunUpCheckpoint(path, 0.0, key).load(cell)
    np.savez(path, _runup_key=np.array(_runup_key(cell, 0.05, 8, 2)))
    with pytest.raises(ValueError, match=r"differ in: max_blocks, min_blocks\)"):
        _RunUpCheckpoint(path, 0.0, key).load(cell)
    np.savez(path, _runup_n_particles=np.array(3), _runup_block=np.array(0.01))
    with pytest.warns(RuntimeWarning, match="unreadable.*_runup_key.*starting the run-up again"):
        assert _RunUpCheckpoint(path, 0.0, key).load(cell) is None
    path.write_bytes(b"PK\x03\x04 not a whole file")
    with pytest.warns(RuntimeWarning, match="unreadable.*starting the run-up again"):
        assert _RunUpCheckpoint(path, 0.0, key).load(cell) is None
    with pytest.raises(ValueError, match="checkpoint_interval must be a finite time >= 0 s"):
        prepare(cell, checkpoint=path, checkpoint_interval=-1.0)
    with pytest.raises(ValueError, match="resume=True needs checkpoint"):
        prepare(cell, resume=True)


def test_plate_absorber_damps_the_plate_ringing():
    """An 8 d cell at I ~ 1e-2 (V = 0.138 m/s): the free plate rings on the
    bed near 1-2 kHz, its velocity spectrum peaking tens of times above the
    band's median (220-380 at dt = t_col/10 after one block, measured on
    relief 0.5).  The
    absorber is tuned to the measured peak; from the same state, its plate's
    velocity power in 0.67-1.5 times the tuned frequency is lower than the
    free plate's.  Measured over 0.1 s records (relief 0.5): 2.8x and 1.8x in two
    realisations (the same engine up to round-off, whose trajectories part
    within a block; the largest bin's ratio scattered more, 2.0-4.6x, so the
    band's power is compared).  An absorber that did nothing would give
    exactly 1 (both records start from the same state and would be the same
    run), so the bound of 1.3x can fail; it sits below the smaller measured
    ratio by its record's scatter (21 bins of 4-5 degrees of freedom each,
    about 15 %, times two)."""
    from scipy import signal

    from basalseis.scenes.runup import modal_mass, prepare

    cell = shear_cell(size=(8, 8), height=10, wall_velocity=0.138, seed=1, dt_factor=10,
                      plate_absorber=0.2)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SteadyStateWarning)
        sim, info = prepare(cell, max_blocks=1)
    absorber = sim.top_plate_absorber
    ratio = absorber["mass"] / modal_mass(cell, info)
    assert ratio == pytest.approx(0.2, rel=1e-12)
    tuned = (1 + ratio) * np.sqrt(absorber["stiffness"] / absorber["mass"]) / (2 * np.pi)
    assert 300 < tuned < 3000
    assert info["plate_resonance_prominence"] > 20
    state = sim.get_state()

    def peak_power(mass):
        sim.set_state(state)
        sim.set_top_plate_absorber(mass, absorber["stiffness"], absorber["damping"])
        vy = sim.record(int(0.1 / (10 * sim.dt)), 10)["top"][:, 1]
        rate = 1 / (10 * sim.dt)
        f, p = signal.welch(vy, rate, nperseg=len(vy) // 4)
        return p[(f > tuned / 1.5) & (f < tuned * 1.5)].sum()

    assert peak_power(0.0) > 1.3 * peak_power(absorber["mass"])


def test_min_blocks_holds_the_run_up(monkeypatch):
    """With a stationarity test that always passes, prepare stops at the first
    comparison (2 blocks) unless min_blocks asks for more; bad values name the
    parameter."""
    import basalseis.scenes.runup
    from basalseis.scenes.runup import prepare

    cell = shear_cell(size=(8, 8), height=10, wall_velocity=5.0, seed=1, dt_factor=10)
    steady_test = basalseis.scenes.runup._is_steady
    monkeypatch.setattr(basalseis.scenes.runup, "_is_steady",
                        lambda *args, **kwargs: (True, steady_test(*args, **kwargs)[1]))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SmallDomainWarning)
        _, quick = prepare(cell, max_blocks=5)
        _, held = prepare(cell, max_blocks=5, min_blocks=4)
    assert quick["blocks"] == 2 and held["blocks"] == 4 and held["steady"] == 1
    with pytest.raises(ValueError, match="min_blocks .* must not exceed max_blocks"):
        simulate(cell, duration=0.01, max_blocks=2, min_blocks=3)
    with pytest.raises(ValueError, match="min_blocks must be a whole number >= 1"):
        simulate(cell, duration=0.01, min_blocks=0)


def test_simulate_is_the_function_after_importing_its_module():
    """basalseis.simulate stays the function (the module is basalseis.scenes.simulation)."""
    import basalseis.scenes.simulation  # noqa: F401

    assert callable(basalseis.simulate)
    assert basalseis.simulate is basalseis.scenes.simulation.simulate


@pytest.mark.parametrize("relief", [0.0, 0.5, 1.0])
def test_build_clears_the_plate_at_any_relief(relief):
    """The loose fill starts above the highest plate sphere whatever the
    plate's relief (0 to 1 d), so building never overlaps grains and plate."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SmallDomainWarning)
        cell = shear_cell(size=(8, 8), height=10, plate_relief=relief)
    sim, info = build(cell)
    y = sim.positions[:, 1]
    gap = y[info["grains"]].min() - y[info["plate"]].max()
    assert gap > 0.9 * cell.diameter


@pytest.mark.slow
def test_steady_chute_force_balance():
    """A chute in steady state carries its bed's weight: mean basal normal
    force = W cos(theta) and mean shear / normal = tan(theta), each within 3 %.

    8 d x 8 d x 20 d of 5 mm grains at 21 degrees on the default plate (relief
    0.8 d, the seed's roughness), seed 1, dt = t_col / 20, 0.5 s recorded at
    2 kHz after the stationarity test (at most 4 blocks).  21 degrees is inside
    the rough plate's steady window of 19.5-23.5 degrees, and the table's chute
    of seed 0 passed there too (docs/validation/regime_table.md, "Chute
    rows").  The window's inside is patchy at this size: this seed passes at
    20 degrees and not at 20.5, the table's seed-0 chute the other way round,
    so 21 is the safer angle.  The measured balances:
    docs/validation/chute.md.  3 % is the issue's tolerance; the 0.5 s mean
    scatters by about 1.5 % (window spread / sqrt 2).  A few minutes on one
    core: marked slow."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SmallDomainWarning)
        chute = inclined_chute(size=(8, 8), height=20, angle=21.0, seed=1, dt_factor=20)
    ds = simulate(chute, duration=0.5, sampling_rate=2e3, max_blocks=4)
    theta = np.radians(21.0)
    weight = ds.attrs["n_grains"] * chute.material.mass * 9.81
    fx, fy = float(ds["force_x"].mean()), float(ds["force_y"].mean())
    assert fy == pytest.approx(weight * np.cos(theta), rel=0.03)
    assert fx / fy == pytest.approx(np.tan(theta), rel=0.03)


def test_initial_agitation_is_dimensionless():
    """The loose fill's random velocities scale as sqrt(g d): 0.9 sqrt(g d) for
    every grain size (0.2 m/s at 5 mm), so 0.5 mm grains are not shot out of
    the box.  ~3 x 2 000 velocity components: 4 % is ~4 standard errors."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SmallDomainWarning)
        for d in (0.005, 0.0005):
            sim, info = build(shear_cell(diameter=d, size=(8, 8), height=10))
            spread = np.std(sim.velocities[info["grains"]]) / np.sqrt(9.81 * d)
            assert spread == pytest.approx(0.2 / np.sqrt(9.81 * 0.005), rel=0.04)


def test_run_up_killed_while_settling_resumes_to_the_same_bits(tmp_path, monkeypatch):
    """The settling writes its own checkpoint (every settling block here, the interval set
    to 0); a run killed at its third save resumes the settling from that block, and the
    record equals the one of a run never killed, bit for bit (same thread count)."""
    import basalseis.scenes.runup as run_up

    cell = shear_cell(size=(8, 8), height=10, wall_velocity=5.0, seed=1, dt_factor=10)
    options = dict(duration=0.002, sampling_rate=100e3, chunk_duration=0.001, max_blocks=1)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SteadyStateWarning)
        full = simulate(cell, out=tmp_path / "full.nc", **options)
        monkeypatch.setattr(run_up, "RUNUP_CHECKPOINT_INTERVAL", 0.0)
        save = run_up._RunUpCheckpoint.save_settling
        count = {"saves": 0}

        def killing_save(self, sim):
            save(self, sim)
            count["saves"] += 1
            if count["saves"] == 3:
                raise _Killed

        monkeypatch.setattr(run_up._RunUpCheckpoint, "save_settling", killing_save)
        out = tmp_path / "part.nc"
        with pytest.raises(_Killed):
            simulate(cell, out=out, **options)
        runup = np.load(str(out) + ".runup.npz")
        assert str(runup["_runup_phase"]) == "settling"
        settled_until = float(runup["_scalars"][0])
        monkeypatch.setattr(run_up._RunUpCheckpoint, "save_settling", save)
        settle, entered = run_up._settle, []

        def watching_settle(scene, sim, info, *args, **kwargs):
            entered.append(sim.time)
            return settle(scene, sim, info, *args, **kwargs)

        monkeypatch.setattr(run_up, "_settle", watching_settle)
        resumed = simulate(cell, out=out, resume=True, **options)
    assert 0 < settled_until < full.attrs["record_start"]
    assert entered == [settled_until]  # the settling went on from its checkpoint, not from t = 0
    for name in ("force_instant", "force_tiles", "top_plate_height"):
        np.testing.assert_array_equal(resumed[name].values, full[name].values)
    np.testing.assert_array_equal(resumed.attrs["record_start"], full.attrs["record_start"])
