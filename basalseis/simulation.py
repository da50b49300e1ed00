"""Run a scene: prepare it, reach a steady state, record the force plate.

:func:`simulate` is the one entry point::

    ds = basalseis.simulate(scene, duration=1.0, sample_rate=100e3, out="run.nc",
                            progress=True)

Steps (seed: Simulation Setup, Wall Analyses):

1. **Preparation.** Grains start on a loose lattice and settle under gravity
   on the force plate.  A shear cell then gets its rigid top plate, pressed
   with ``pressure`` and sheared at ``wall_velocity``; a chute is tilted to
   ``destabilise_angle`` for one block and then held at ``angle``.  A shear
   cell with ``plate_absorber > 0`` gets its tuned mass damper after the
   first block of step 2, once the plate has landed: :func:`plate_resonance`
   measures the plate's ringing frequency on the bed and
   :func:`basalseis.scenes.tune_absorber` tunes the absorber to it.
2. **Steady state first.** The scene runs in blocks (shear cell: one unit of
   shear strain, ``H / V``; chute: ``sqrt(H / g)``), each measured in
   ``STEADY_SUB_BLOCKS`` = 10 sub-blocks (:func:`_monitor`): the plate's
   shear force F_x and normal force F_y averaged over every time step
   (``System.record``), and the top plate's height and the grains'
   streamwise momentum (shear cell) or the grains' mean streamwise velocity
   (chute) averaged over 10 instants per sub-block.  Measuring only reads
   the state.  Two consecutive blocks are *stationary* (:func:`_is_steady`)
   when

   * for each quantity the difference of the two block means is at most
     ``max(floor, STEADY_SIGMAS * s)``, ``STEADY_SIGMAS`` = 2.5, where ``s``
     is the standard error of that difference estimated from the sub-block
     means: the smaller of the two blocks' sample variances (so that a
     transient in one block, such as the top plate landing, does not widen
     the test), widened by ``(1 + r) / (1 - r)`` for the pooled lag-1
     autocorrelation r of the sub-block means (corrected for the bias of
     removing the mean, clipped to [0, 0.5]).  F_y is held by the top
     plate's force balance and its sub-block means anticorrelate, so its
     standard error is overestimated: its test is loose (~10 % in an 8 d
     cell at I ~ 0.15).  The floors are what counts as negligible whatever
     the noise: ``steady_tolerance`` (default 5 %) of the mean F_y for both
     forces, ``HEIGHT_TOLERANCE`` = 0.01 d for the height, and
     ``steady_tolerance`` of (|mean velocity| + sqrt(g d)) for the chute's
     velocity;
   * and the newer block's own least-squares trend of the height (chute:
     velocity) over the block is at most ``max(floor, STEADY_SIGMAS * its
     standard error)``, so that a bed creeping faster than its noise is not
     taken for steady;
   * shear cell: the **momentum balance**.  The grains' streamwise momentum
     P_x = sum m v_x changes only by the net streamwise force on them (top
     plate, force plate, fluid drag), so ``(mean P_x of the newer block -
     mean P_x of the older) / (time between the blocks' centres)`` is that
     force [N] averaged over the two blocks with a triangular weight peaking
     where they meet (quantity ``streamwise_imbalance``); in a steady flow
     the top plate's pull equals the force plate's hold and it vanishes.  It
     passes like the other quantities, with the forces' floor
     (``steady_tolerance`` of F_y), its standard error taken about each
     block's own linear trend (a ramp of P_x is the signal, not noise).  A
     bed that must still gain momentum fails it while its forces and height
     already look steady.  It needs at least rho Phi V^2 / (2 mu P) blocks
     (the pull is never the whole shear force): ~10 for an 8 d cell at
     5 m/s, which fails for at least 14, and 18 for the 10 d, 10 kPa cell
     of the mu(I) sweep at 18.5 m/s, which took ~50.  That cell passed
     the other checks after 3 blocks at I = 0.14, while the net force on its
     grains averaged 0.7 F_x over blocks 3-12; with the momentum balance it
     passes after 34, when the imbalance has fallen to ~0.1 F_x.  The bed's
     momentum also wanders slowly in a steady flow (8 d cell at I ~ 0.1: the
     block-to-block imbalance scatters by 4.6 % of F_x, three times its
     sub-block standard error), which is why the floor is on F_y (2.3-2.8
     F_x there) and not tighter.

   Before the noise term, the test compared 20 instantaneous samples per
   block with the 5 % floors alone; an 8 d cell's plate force fluctuates by
   20-50 % from instant to instant and its block-mean height by 0.02-0.04 d,
   so small cells passed late and by chance.  The test is honest about its
   reach: the standard errors come from within the blocks, so changes slower
   than a block, or a transition that sets in later, are not seen.  An 8 d x
   8 d x 10 d cell (5 mm grains, 2000 Pa) passes after 3 blocks at I ~ 0.015
   and after 3-8 at I ~ 0.15 (the old test: 14-15, and 6, 8 or not within
   20).  On the relief-0.5 plate (the default until 2026-12-17) such a small
   monodisperse bed then crystallises: it compacts by 0.6-0.8 d over its
   first 25-30 strain units, most of it after the test has passed.  What the
   last comparison saw is stored as attributes: ``steady_quantities``,
   ``steady_difference``, ``steady_stderr``, ``steady_limit`` (per quantity,
   SI units), ``steady_trend``, ``steady_trend_stderr``, ``steady_trend_limit``
   (per block),
   ``steady_tolerance``, ``steady_sigmas``, ``steady_sub_blocks``, and the
   number of blocks, ``steady_blocks``. After ``max_blocks`` blocks without
   passing, a ``SteadyStateWarning`` naming what failed is issued and
   recording starts anyway (``ds.attrs["steady"] = 0``).
3. **Recording.** The time step is shortened to fit a whole number of steps
   into each sample interval: ``dt = 1 / (sample_rate * n)`` with
   ``n = ceil(dt_factor / (sample_rate * t_col))``, so ``dt <= t_col /
   dt_factor`` and samples fall exactly at ``k / sample_rate``.  Each
   sample holds the force on the plate at that instant (the seed's
   method, the default ``sampling="instantaneous"``) and the mean over
   the preceding interval (``"mean"``, a boxcar
   anti-alias filter); both are stored, ``force_x/y/z`` and
   ``force_tiles`` follow ``sampling``.
4. **Nothing lost.** With ``out``, samples are appended to a netCDF file in
   chunks as they are produced, and a checkpoint of the full state (grains,
   plates, neighbour list, tangential histories) is written next to it
   (``out + ".checkpoint.npz"``) after every chunk.  ``resume=True``
   continues a killed run from its last checkpoint and gives the same
   record, bit for bit on the same thread count, as an uninterrupted run.
   Steps 1-2 have their own checkpoint (``out + ".runup.npz"``, written
   after the set-up and then at a sub-block's end at most every
   ``RUNUP_CHECKPOINT_INTERVAL`` = 60 s of wall-clock time; see
   :func:`prepare`), so a run killed during its run-up resumes there, to
   the same bits, and loses at most a minute and a tenth of a block once
   the set-up is done.
5. **Rheology, on request.** With ``rheology=True`` (or coarse-graining
   settings), the recording stops every ``rheology_interval`` at a sample
   instant and :func:`basalseis.rheology.snapshot` coarse-grains the state
   there; the profiles (``cg_*`` variables, dims ``cg_time``, ``y``) go into
   the dataset and the netCDF file with the samples.  Listing contacts and
   coarse-graining change nothing in the system, so the force record is the
   same, bit for bit, with and without it.  :func:`basalseis.rheology`
   turns the snapshots into time-averaged profiles and bed averages.
"""
import json
import math
import numbers
import os
import time
import warnings
import zipfile

import numpy as np
import xarray as xr

from . import __version__
from .scenes import (InclinedChute, ShearCell, add_top_plate, build, plate_damping_time,
                     plate_stiffness, tune_absorber)


class SteadyStateWarning(UserWarning):
    """The stationarity test did not pass before the block limit."""


def _progress(total, desc, enabled):
    if not enabled:
        return None
    from tqdm.auto import tqdm

    return tqdm(total=total, desc=desc, unit="sim-s", unit_scale=False,
                bar_format="{l_bar}{bar}| {n:.4g}/{total:.4g} s simulated [{elapsed}<{remaining}]")


def _block_duration(scene, sim):
    d = scene.diameter
    if isinstance(scene, ShearCell):
        if scene.wall_velocity > 0:
            return scene.height * d / scene.wall_velocity
        return 200 * scene.material.collision_time
    return math.sqrt(scene.height * d / 9.81)


#: Sub-blocks per stationarity block: their means give the block mean's standard error.
STEADY_SUB_BLOCKS = 10
#: Force-plate samples per sub-block (the forces are exact means over every time step).
STEADY_SUB_SAMPLES = 10
#: A change or trend counts as significant beyond this many standard errors.
STEADY_SIGMAS = 2.5
#: Largest change (and trend over a block) of the top plate's height taken as
#: negligible whatever the noise [d].
HEIGHT_TOLERANCE = 0.01
#: Cap on the lag-1 autocorrelation of sub-block means used to widen the errors.
_STEADY_MAX_RHO = 0.5


def _monitor(scene, sim, info, duration, partial=None, save=None):
    """Sub-block means over a block of the quantities the stationarity test watches.

    Returns an array (STEADY_SUB_BLOCKS, 3) for a chute and (STEADY_SUB_BLOCKS,
    5) for a shear cell: the plate's shear force F_x and normal force F_y
    (into the plate) [N], averaged over every time step with
    :meth:`System.record`; then, averaged over the sample instants, the top
    plate's height [m] (shear cell) or the grains' mean streamwise velocity
    [m/s] (chute); and for a shear cell the grains' streamwise momentum
    sum m v_x [kg m/s] and the time [s], averaged over the same instants
    (:func:`_is_steady` turns them into the momentum balance).  Recording
    only reads the state: the block runs the same steps as ``sim.run`` would
    (only the steps ending on a sample instant are not fused with the next
    kick, which changes the last bits, not the physics), and the same calls
    give the same bits for a given seed and thread count.

    ``partial`` (a dict of the block's samples so far, from an earlier call
    that was interrupted: ``k`` samples taken and the arrays ``force``,
    ``third``, ``momentum``, ``time``) continues that block; ``save(partial)``
    is called at the end of every sub-block with what has been taken so far
    (the run-up checkpoint, :func:`prepare`).
    """
    n_samples = STEADY_SUB_BLOCKS * STEADY_SUB_SAMPLES
    n_per = max(1, int(round(duration / sim.dt / n_samples)))
    grains = info["grains"]
    shear = isinstance(scene, ShearCell)
    mass = sim.masses[grains] if shear else None
    if partial is None:
        partial = {"k": 0, "force": np.zeros((n_samples, 3)), "third": np.zeros(n_samples),
                   "momentum": np.zeros(n_samples), "time": np.zeros(n_samples)}
    force, third = partial["force"], partial["third"]
    momentum, instants = partial["momentum"], partial["time"]
    for k in range(int(partial["k"]), n_samples):
        rec = sim.record(1, n_per)
        force[k] = rec["mean"].sum(axis=1)[0]
        vx = sim.velocities[grains, 0]
        if shear:
            third[k] = rec["top"][0, 0]
            momentum[k] = float(np.dot(mass, vx))
            instants[k] = sim.time
        else:
            third[k] = vx.mean()
        partial["k"] = k + 1
        if save is not None and (k + 1) % STEADY_SUB_SAMPLES == 0:
            save(partial)
    columns = [force[:, 0], -force[:, 1], third] + ([momentum, instants] if shear else [])
    rows = np.column_stack(columns)
    return rows.reshape(STEADY_SUB_BLOCKS, STEADY_SUB_SAMPLES, len(columns)).mean(axis=1)


def _momentum_balance(prev, cur):
    """Blocks with (momentum, time) columns -> blocks with the momentum over the
    time between the blocks' centres [N] as the fourth quantity.

    The difference of the two blocks' means of this column is then the net
    streamwise force on the grains, averaged over the two blocks with a
    triangular weight that peaks where they meet (module doc, step 2).  The
    spacing is measured, so a pause between the blocks (the absorber's
    resonance measurement) is accounted for.
    """
    spacing = float(cur[:, 4].mean() - prev[:, 4].mean())
    if not spacing > 0:
        raise ValueError("the newer stationarity block must come after the older one")
    return (np.column_stack([prev[:, :3], prev[:, 3] / spacing]),
            np.column_stack([cur[:, :3], cur[:, 3] / spacing]))


def _lag1(*residuals):
    """Pooled lag-1 autocorrelation of mean-removed series of equal length n.

    Corrected for the bias of removing the mean, E[r] ~ rho - (1 + 3 rho) / n
    (Kendall), and clipped to [0, _STEADY_MAX_RHO].
    """
    n = len(residuals[0])
    num = sum(float(np.sum(r[1:] * r[:-1])) for r in residuals)
    den = sum(float(np.sum(r * r)) for r in residuals)
    rho = num / den if den > 0 else 0.0
    rho = (n * rho + 1.0) / (n - 3.0)
    return min(max(rho, 0.0), _STEADY_MAX_RHO)


def _steady_quantities(scene):
    if isinstance(scene, ShearCell):
        return ("force_x", "force_y", "top_plate_height", "streamwise_imbalance")
    return ("force_x", "force_y", "grain_velocity_x")


def _is_steady(scene, prev, cur, tolerance, sigmas=STEADY_SIGMAS):
    """The stationarity test (module doc, step 2) on two consecutive blocks.

    ``prev`` and ``cur`` are :func:`_monitor` sub-block means, (m, 3) for a
    chute and (m, 5) for a shear cell.  Returns ``(steady, diagnostics)``;
    the diagnostics (SI units, per block) are what ``simulate`` stores as
    ``steady_*`` attributes.
    """
    prev, cur = np.asarray(prev, float), np.asarray(cur, float)
    if cur.shape[1] == 5:
        prev, cur = _momentum_balance(prev, cur)
    m, k = cur.shape
    force_scale = max(abs(float(cur[:, 1].mean())), 1e-300)
    if isinstance(scene, ShearCell):
        third_floor = HEIGHT_TOLERANCE * scene.diameter
    else:
        third_floor = tolerance * (abs(float(cur[:, 2].mean())) + math.sqrt(9.81 * scene.diameter))
    floors = [tolerance * force_scale, tolerance * force_scale, third_floor]
    if k == 4:
        # momentum balance: the net streamwise force on the grains, floored as the forces
        floors.append(tolerance * force_scale)
    floors = np.array(floors)
    diff = cur.mean(axis=0) - prev.mean(axis=0)
    stderr = np.zeros(k)
    index = np.arange(m) - 0.5 * (m - 1)
    for j in range(k):
        ra, rc = prev[:, j] - prev[:, j].mean(), cur[:, j] - cur[:, j].mean()
        dof = m - 1
        if j == 3:
            # a bed speeding up ramps its momentum: the ramp is the signal, not noise
            ra = ra - index * np.dot(index, ra) / np.dot(index, index)
            rc = rc - index * np.dot(index, rc) / np.dot(index, index)
            dof = m - 2
        rho = _lag1(ra, rc)
        # the quieter block's scatter: a transient in either block does not widen the test
        var = min(float(np.sum(ra * ra)), float(np.sum(rc * rc))) / dof
        stderr[j] = math.sqrt(2.0 * (1.0 + rho) / (1.0 - rho) * var / m)
    limit = np.maximum(floors, sigmas * stderr)
    # the current block's own linear trend of the height (chute: velocity), per block
    t = (np.arange(m) + 0.5) / m
    tc = t - t.mean()
    y = cur[:, 2]
    trend = float(np.sum(tc * (y - y.mean())) / np.sum(tc * tc))
    resid = y - y.mean() - trend * tc
    rho = _lag1(resid)
    trend_se = math.sqrt((1.0 + rho) / (1.0 - rho) * float(np.sum(resid * resid)) / (m - 2)
                         / float(np.sum(tc * tc)))
    trend_limit = max(third_floor, sigmas * trend_se)
    steady = bool(np.all(np.abs(diff) <= limit) and abs(trend) <= trend_limit)
    return steady, {"difference": diff, "stderr": stderr, "limit": limit, "trend": trend,
                    "trend_stderr": trend_se, "trend_limit": trend_limit}


def _settle(scene, sim, info, max_time=0.5):
    """Let the grains settle under gravity until they are nearly at rest."""
    d = scene.diameter
    m = scene.material.mass
    block = 100 * scene.material.collision_time * scene.dt_factor / 50
    target = 1e-3 * len(info["grains"]) * m * 9.81 * d
    top = sim.positions[info["grains"], 1].max()
    fall = math.sqrt(2.0 * 0.3 * top / 9.81)  # time to compact the loose fill by 30 %
    while sim.time < max_time:
        sim.run(duration=block)
        if sim.kinetic_energy() < target and sim.time > fall:
            break


#: Length of the top plate's resonance measurement, in periods of the
#: estimate ``sqrt(plate_stiffness / M) / 2 pi`` (5-6x above the real
#: resonance in an 8 d cell: 5.6 kHz against 0.96-1.04 kHz), and the number
#: of Welch segment lengths in the record (segments overlap by half).
RESONANCE_PERIODS = 256
RESONANCE_SEGMENTS = 4


def modal_mass(scene, info):
    """Mass of the plate-and-bed mode as seen at the top plate [kg]: ``M + m_bed / 3``.

    The plate of mass M rides on the bed, a column of mass m_bed held by the
    rough force plate below.  Its lowest compression mode is that of a rod
    fixed at one end with a tip mass, whose Rayleigh estimate moves the tip
    mass M plus a third of the rod's mass (linear mode shape; Rayleigh's
    method, e.g. Thomson & Dahleh, *Theory of Vibration with Applications*,
    ch. 2).  In the 8 d x 8 d x 10 d cell the bed is 10 plate masses, so this
    is about 4 M: an absorber sized on M alone (mass ratio 0.2) halved the
    peak of the plate's velocity spectrum, one sized on this a fifth of it.
    """
    return info["plate_mass"] + len(info["grains"]) * scene.material.mass / 3.0


def plate_resonance(scene, sim, mass):
    """Measure the frequency of the top plate's compression mode on the bed [Hz].

    The plate (mass M) rides on the bed like a mass on a spring.  This runs
    the system for ``RESONANCE_PERIODS`` periods of the estimate
    ``f_est = sqrt(plate_stiffness(scene) / M) / 2 pi``, samples the plate's
    y velocity at about 20 f_est, and takes the peak of its Welch spectrum
    (Hann segments of 1 / ``RESONANCE_SEGMENTS`` of the record, 50 % overlap;
    peak refined by a parabola through
    the log power of the three highest bins) between f_est / 30 and
    1.5 f_est.  The run only reads the state (it advances it like
    ``sim.run``).

    Returns
    -------
    frequency : float
        Peak frequency [Hz].
    prominence : float
        Peak power over the median power of the searched band (an 8 d cell
        at I = 3e-3 to 1e-2: 120-550).
    duration : float
        Simulated time the measurement took [s].
    """
    from scipy import signal

    f_est = math.sqrt(plate_stiffness(scene) / mass) / (2.0 * math.pi)
    n_per = max(1, int(round(1.0 / (20.0 * f_est * sim.dt))))
    rate = 1.0 / (n_per * sim.dt)
    n = int(math.ceil(RESONANCE_PERIODS * rate / f_est))
    start = sim.time
    vy = sim.record(n, n_per)["top"][:, 1]
    freq, power = signal.welch(vy, rate, window="hann", nperseg=n // RESONANCE_SEGMENTS)
    band = np.flatnonzero((freq >= f_est / 30.0) & (freq <= 1.5 * f_est))
    k = band[np.argmax(power[band])]
    peak = freq[k]
    if 0 < k < len(freq) - 1 and np.all(power[k - 1:k + 2] > 0):
        a, b, c = np.log(power[k - 1:k + 2])
        if a - 2 * b + c < 0:
            peak += 0.5 * (a - c) / (a - 2 * b + c) * (freq[1] - freq[0])
    return float(peak), float(power[k] / np.median(power[band])), sim.time - start


#: Wall-clock time between run-up checkpoints [s] (:func:`prepare`); one is
#: written at the first sub-block end after this much time has passed.
RUNUP_CHECKPOINT_INTERVAL = 60.0

_RUNUP_INFO = ("plate_mass", "plate_damping", "plate_resonance_prominence")


def _set_up(scene):
    """Step 1 of the module doc: build, settle, then the top plate (shear cell) or
    the destabilising tilt and the chute's angle."""
    sim, info = build(scene)
    _settle(scene, sim, info)
    if isinstance(scene, ShearCell):
        top = add_top_plate(scene, sim, info)
        mass = len(top) * scene.material.mass
        damping = scene.plate_damping * 2.0 * math.sqrt(plate_stiffness(scene) * mass)
        sim.set_top_plate(top, velocity_x=scene.wall_velocity, pressure=scene.pressure,
                          mass=mass, damping=damping, damping_time=plate_damping_time(scene, mass))
        info["plate_mass"], info["plate_damping"] = mass, damping
        if scene.fluid is not None:
            # packed dry, flooded now: the fluid covers every grain and both plates
            sim.set_fluid(scene.fluid)
    else:
        tilt = math.radians(scene.destabilise_angle)
        sim.gravity = (9.81 * math.sin(tilt), -9.81 * math.cos(tilt), 0.0)
        sim.run(duration=_block_duration(scene, sim))
        theta = math.radians(scene.angle)
        sim.gravity = (9.81 * math.sin(theta), -9.81 * math.cos(theta), 0.0)
    return sim, info


def _rebuild(scene):
    """A system built as :func:`prepare` builds it, for a saved state to be loaded into."""
    sim, info = build(scene)
    if isinstance(scene, ShearCell):
        add_top_plate(scene, sim, info)
        if scene.fluid is not None:
            sim.set_fluid(scene.fluid)  # its arrays come from the state
    return sim, info


def _runup_key(scene, steady_tolerance, max_blocks, min_blocks):
    """What a run-up checkpoint must match to be resumed: the scene's parameters
    (material included) and the settings of the stationarity test, as text."""
    settings = {"steady_tolerance": float(steady_tolerance), "max_blocks": int(max_blocks),
                "min_blocks": int(min_blocks)}
    return json.dumps({"scene": scene.to_dict(), "run_up": settings}, sort_keys=True, default=str)


class _RunUpCheckpoint:
    """The run-up's checkpoint file: the state and how far steps 1-2 have got.

    Written atomically (a temporary file renamed over the old one) once when
    the set-up (step 1) is done and then at the end of a sub-block of a
    stationarity block, at most every ``interval`` seconds of wall-clock
    time.  It holds :meth:`System.get_state` plus ``_runup_*`` arrays: the
    blocks finished, the last finished block's sub-block means, whether the
    absorber is tuned, the current block's samples so far, the plate's mass,
    damper and resonance prominence, and ``key`` (:func:`_runup_key`: the
    scene and the stationarity settings), which must match on loading.
    """

    def __init__(self, path, interval, key):
        self.path = os.fspath(path)
        self.interval = float(interval)
        self.key = key
        self.last = None

    def save(self, sim, info, run, partial, force=False):
        now = time.monotonic()
        if not force and self.last is not None and now - self.last < self.interval:
            return
        state = sim.get_state()
        prev = run["prev"]
        state.update({
            "_runup_key": np.array(self.key),
            "_runup_blocks": np.array(run["blocks"]),
            "_runup_block": np.array(run["block"]),
            "_runup_tuned": np.array(run["tuned"]),
            "_runup_prev": np.zeros((0, 0)) if prev is None else np.asarray(prev),
            "_runup_info": np.array([info.get(k, np.nan) for k in _RUNUP_INFO]),
        })
        if partial is not None:
            state["_runup_k"] = np.array(partial["k"])
            for key in ("force", "third", "momentum", "time"):
                state["_runup_" + key] = partial[key]
        tmp = self.path + ".tmp.npz"
        np.savez(tmp, **state)
        os.replace(tmp, self.path)
        self.last = now

    def load(self, scene):
        """``(sim, info, run, partial)`` from the file, or None when there is none."""
        if not os.path.exists(self.path):
            return None
        try:
            with np.load(self.path, allow_pickle=False) as stored:
                saved = dict(stored)
            key = str(saved["_runup_key"])
        except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile) as exc:
            warnings.warn(f"run-up checkpoint {self.path} is unreadable ({exc}); starting the "
                          f"run-up again", RuntimeWarning, stacklevel=4)
            return None
        if key != self.key:
            mine, theirs = json.loads(self.key), json.loads(key)
            differ = sorted(k for k in set(mine["scene"]) | set(theirs["scene"])
                            if mine["scene"].get(k) != theirs["scene"].get(k))
            differ += sorted(k for k in mine["run_up"]
                             if mine["run_up"][k] != theirs["run_up"].get(k))
            raise ValueError(f"run-up checkpoint {self.path} belongs to another scene or other "
                             f"stationarity settings (they differ in: {', '.join(differ)}); "
                             f"delete it to start the run-up again")
        sim, info = _rebuild(scene)
        sim.set_state({k: v for k, v in saved.items() if not k.startswith("_runup_")})
        for name, value in zip(_RUNUP_INFO, saved["_runup_info"]):
            if math.isfinite(value):
                info[name] = float(value)
        prev = saved["_runup_prev"]
        run = {"blocks": int(saved["_runup_blocks"]), "block": float(saved["_runup_block"]),
               "tuned": bool(saved["_runup_tuned"]), "prev": prev if prev.size else None}
        partial = None
        if "_runup_k" in saved:
            partial = {"k": int(saved["_runup_k"])}
            for name in ("force", "third", "momentum", "time"):
                partial[name] = np.array(saved["_runup_" + name])
        return sim, info, run, partial


def prepare(scene, progress=False, steady_tolerance=0.05, max_blocks=20, min_blocks=1,
            checkpoint=None, resume=False, checkpoint_interval=None):
    """Build a scene and bring it to a steady state (steps 1-2 of the module doc).

    ``min_blocks`` blocks are sheared before a passed stationarity test may end
    the preparation (see :func:`simulate`).

    With ``checkpoint`` (a file name), the run-up's state is saved there as it
    goes: once the set-up (settling, the top plate or the chute's tilt) is
    done, then at the end of a sub-block whenever ``checkpoint_interval``
    seconds of wall-clock time [s, >= 0; default
    ``RUNUP_CHECKPOINT_INTERVAL`` = 60 s] have passed since the last save.
    ``resume=True`` continues from that file if it exists, giving the same
    state, bit for bit on the same thread count, as a run-up that was never
    interrupted (the file only holds what the run-up has computed; what it
    decides next is computed again from it).  After the set-up, a killed
    run-up loses at most ``checkpoint_interval`` plus one sub-block (a tenth
    of a block), and the absorber's resonance measurement when it was killed
    there; before it, the set-up is done again.  The file must have been
    written for the same scene and the same ``steady_tolerance``,
    ``max_blocks`` and ``min_blocks`` (else ``ValueError``, naming what
    differs); an unreadable one is reported (``RuntimeWarning``) and the
    run-up starts again.  The file is left in place; :func:`simulate`
    deletes it once the record has its own checkpoint.

    Returns
    -------
    sim, info
        The system and a dict with the particle groups and the steady-state
        diagnostics (``steady``, ``blocks``, ``block_duration``,
        ``prepare_time``, and ``steady_test``: the ``steady_*`` attributes).
    """
    if checkpoint_interval is None:
        checkpoint_interval = RUNUP_CHECKPOINT_INTERVAL
    if isinstance(checkpoint_interval, bool) or not isinstance(checkpoint_interval, numbers.Real) \
            or not (math.isfinite(checkpoint_interval) and checkpoint_interval >= 0):
        raise ValueError(f"checkpoint_interval must be a finite time >= 0 s, got "
                         f"{checkpoint_interval!r}")
    if resume and checkpoint is None:
        raise ValueError("resume=True needs checkpoint (the run-up's file to continue)")
    saver = None if checkpoint is None else _RunUpCheckpoint(
        checkpoint, checkpoint_interval, _runup_key(scene, steady_tolerance, max_blocks, min_blocks))
    loaded = saver.load(scene) if resume else None
    shear = isinstance(scene, ShearCell)
    if loaded is not None:
        sim, info, run, partial = loaded
    else:
        sim, info = _set_up(scene)
        run = {"blocks": 0, "block": _block_duration(scene, sim), "tuned": False, "prev": None}
        partial = None
        if saver is not None:
            saver.save(sim, info, run, None, force=True)
    block = run["block"]
    bar = _progress(max_blocks * block, "steady state", progress)
    if bar is not None:
        done = run["blocks"] + (0 if partial is None else partial["k"] / (
            STEADY_SUB_BLOCKS * STEADY_SUB_SAMPLES))
        bar.update(min(done, max_blocks) * block)
    save = None
    if saver is not None:
        def save(now):
            saver.save(sim, info, run, now)
    steady, seen, prev = False, None, run["prev"]
    while True:
        start = 0 if partial is None else partial["k"]
        cur = _monitor(scene, sim, info, block, partial, save)
        partial = None
        run["blocks"] += 1
        if bar is not None:
            bar.update(block * (1 - start / (STEADY_SUB_BLOCKS * STEADY_SUB_SAMPLES)))
        if run["blocks"] == 1:
            if shear and scene.plate_absorber > 0 and not run["tuned"]:
                # the plate has landed: measure its ringing on the bed and damp it.  The
                # first stationarity comparison then spans this change; it compares means,
                # which the absorber (no static load) leaves alone.
                frequency, prominence, _ = plate_resonance(scene, sim, info["plate_mass"])
                sim.set_top_plate_absorber(*tune_absorber(modal_mass(scene, info), frequency,
                                                          scene.plate_absorber))
                info["plate_resonance_prominence"] = prominence
            run["tuned"] = True
        else:
            steady, seen = _is_steady(scene, prev, cur, steady_tolerance)
            if steady and run["blocks"] >= min_blocks:
                break
        if run["blocks"] >= max_blocks:
            break
        prev = run["prev"] = cur
    if bar is not None:
        bar.close()
    blocks = run["blocks"]
    if not steady:
        if seen is None:
            why = "a single block, nothing to compare"
        else:
            names = _steady_quantities(scene)
            over = [f"{n} changed by {d:.3g} (limit {lim:.3g})" for n, d, lim in
                    zip(names, seen["difference"], seen["limit"]) if abs(d) > lim]
            if abs(seen["trend"]) > seen["trend_limit"]:
                over.append(f"{names[2]} trend {seen['trend']:.3g} per block "
                            f"(limit {seen['trend_limit']:.3g})")
            why = "last block: " + "; ".join(over)
        warnings.warn(f"no steady state after {blocks} blocks of {block:.3g} s (tolerance "
                      f"{steady_tolerance}, {STEADY_SIGMAS} standard errors; {why}); recording "
                      f"anyway", SteadyStateWarning, stacklevel=3)
    info.update(steady=int(steady), blocks=blocks, block_duration=block, prepare_time=sim.time)
    info["steady_test"] = _steady_attrs(scene, seen, steady_tolerance)
    return sim, info


def _steady_attrs(scene, seen, tolerance):
    """What the stationarity test saw in its last comparison, as dataset attributes."""
    nan3 = np.full(len(_steady_quantities(scene)), np.nan)
    seen = seen or {"difference": nan3, "stderr": nan3, "limit": nan3, "trend": np.nan,
                    "trend_stderr": np.nan, "trend_limit": np.nan}
    return {
        "steady_tolerance": float(tolerance),
        "steady_sigmas": float(STEADY_SIGMAS),
        "steady_sub_blocks": int(STEADY_SUB_BLOCKS),
        "steady_quantities": " ".join(_steady_quantities(scene)),
        "steady_difference": np.asarray(seen["difference"], float),
        "steady_stderr": np.asarray(seen["stderr"], float),
        "steady_limit": np.asarray(seen["limit"], float),
        "steady_trend": float(seen["trend"]),
        "steady_trend_stderr": float(seen["trend_stderr"]),
        "steady_trend_limit": float(seen["trend_limit"]),
    }


def steps_per_sample(scene, sample_rate):
    """Steps per sample interval: the smallest n with 1/(sample_rate n) <= t_col/dt_factor."""
    dt = scene.material.timestep(scene.dt_factor)
    return max(1, math.ceil(1.0 / (sample_rate * dt) * (1 - 1e-12)))


# --------------------------------------------------------------------------
# Output
# --------------------------------------------------------------------------
_VARIABLES = {
    # name: (dims, units, long_name)
    "force_x": (("time",), "N", "streamwise force on the plate by the flow"),
    "force_y": (("time",), "N", "plate-normal force on the plate by the flow (into the plate)"),
    "force_z": (("time",), "N", "spanwise force on the plate by the flow"),
    "force_instant": (("time", "component"), "N", "force on the plate at each sample instant"),
    "force_mean": (("time", "component"), "N", "force on the plate averaged over each sample "
                                              "interval"),
    "force_tiles": (("time", "component", "tile_x", "tile_z"), "N",
                    "force on each tile of the plate by the flow"),
    "wall_contacts": (("time",), "1", "number of grains touching the plate"),
    "wall_slip_velocity": (("time", "component"), "m s-1",
                           "mean velocity of the grains touching the plate"),
    "wall_velocity_square": (("time", "component"), "m2 s-2",
                             "mean squared velocity of the grains touching the plate"),
    "top_plate_height": (("time",), "m", "height change of the top plate since it was set"),
    "top_plate_velocity_y": (("time",), "m s-1", "plate-normal velocity of the top plate"),
}


def _to_arrays(rec, sampling, tiles):
    """Convert raw samples (force on plate particles, y up) to dataset arrays."""
    flip = np.array([1.0, -1.0, 1.0])  # y positive into the plate
    inst = rec["inst"] * flip
    mean = rec["mean"] * flip
    chosen = inst if sampling == "instantaneous" else mean
    ntx, ntz = tiles
    ns = inst.shape[0]
    count = rec["wall"][:, 0]
    safe = np.maximum(count, 1)[:, None]
    out = {
        "force_instant": inst.sum(axis=1),
        "force_mean": mean.sum(axis=1),
        "force_tiles": chosen.reshape(ns, ntx, ntz, 3).transpose(0, 3, 1, 2),
        "wall_contacts": count,
        "wall_slip_velocity": np.where(count[:, None] > 0, rec["wall"][:, 1:4] / safe, np.nan),
        "wall_velocity_square": np.where(count[:, None] > 0, rec["wall"][:, 4:7] / safe,
                                         np.nan),
        "top_plate_height": rec["top"][:, 0],
        "top_plate_velocity_y": rec["top"][:, 1],
    }
    total = chosen.sum(axis=1)
    out["force_x"], out["force_y"], out["force_z"] = total[:, 0], total[:, 1], total[:, 2]
    return out


def _attrs(scene, sim, info, sample_rate, n_per, sampling):
    attrs = {}
    for key, value in scene.to_dict().items():
        if key == "fluid":
            if value is not None:
                attrs.update(_fluid_attrs(scene, sim))
        elif key == "material":
            for mk, mv in value.items():
                attrs[f"material_{mk}"] = mv
            attrs["kn"] = value["kn"]
            attrs["density"] = value["density"]
        elif isinstance(value, (list, tuple)):
            attrs[key] = np.asarray(value)
        elif value is not None:
            attrs[key] = value
    attrs.update({
        "scene": scene.kind,
        "sample_rate": float(sample_rate),
        "sampling": sampling,
        "steps_per_sample": int(n_per),
        "dt": float(1.0 / (sample_rate * n_per)),
        "collision_time": scene.material.collision_time,
        "skin": sim.skin,
        "plate_area": scene.plate_area,
        "n_grains": int(len(info["grains"])),
        "n_plate_particles": int(len(info["plate"])),
        "n_top_plate_particles": int(0 if info.get("top") is None else len(info["top"])),
        "steady": int(info["steady"]),
        "steady_blocks": int(info["blocks"]),
        **info.get("steady_test", {}),  # absent on resume: the file keeps the first run's
        "block_duration": float(info["block_duration"]),
        "record_start": float(info["prepare_time"]),
        "Conventions": "CF-1.8",
        "history": f"basalseis {__version__} simulate()",
        "source": "basalseis DEM (linear spring-dashpot, Coulomb friction)",
    })
    if "plate_mass" in info:
        attrs["top_plate_mass"] = float(info["plate_mass"])
        attrs["top_plate_damping"] = float(info["plate_damping"])
        absorber = sim.top_plate_absorber
        attrs["top_plate_absorber_mass"] = absorber["mass"]
        attrs["top_plate_absorber_stiffness"] = absorber["stiffness"]
        attrs["top_plate_absorber_damping"] = absorber["damping"]
        if absorber["mass"] > 0:
            # the measured resonance the absorber was tuned to (tune_absorber inverted:
            # f_p = (1 + mu) f_a, mu the scene's ratio to the mode's mass)
            attrs["top_plate_resonance"] = ((1 + scene.plate_absorber)
                                            * math.sqrt(absorber["stiffness"] / absorber["mass"])
                                            / (2 * math.pi))
        if "plate_resonance_prominence" in info:
            attrs["top_plate_resonance_prominence"] = float(info["plate_resonance_prominence"])
    return attrs


def _fluid_attrs(scene, sim):
    """Attributes of a submerged run: the fluid, its numerics, the seed's numbers."""
    fluid = scene.fluid
    nsub = sim.fluid_substeps
    out = {"fluid_density": fluid.density, "fluid_viscosity": fluid.viscosity,
           "fluid_cell_size": fluid.cell_size * scene.diameter,
           "fluid_time_step": nsub * sim.dt, "fluid_substeps": int(nsub),
           "fluid_model": "y-resolved, x-z averaged two-fluid model; Gidaspow drag "
                          "(Ergun / Wen-Yu, Schiller-Naumann C_D); basalseis.fluid"}
    numbers = fluid.dimensionless_numbers(scene.shear_rate, scene.pressure, scene.diameter,
                                          scene.material.density)
    for key in ("stokes_number", "viscous_number", "modified_inertial_number"):
        out[f"global_{key}"] = float(numbers[key])
    # N_Bag with the seed's Phi ~ 0.6 of the packed bed (Phi / (1 - Phi) St);
    # basalseis.rheology gives it with the bed's measured Phi
    out["global_bagnold_number"] = float(0.6 / 0.4 * numbers["stokes_number"])
    out["global_bagnold_solid_fraction"] = 0.6
    return out


def _open_netcdf(path, tiles, attrs, resume, cg=None):
    import netCDF4

    if resume and os.path.exists(path):
        nc = netCDF4.Dataset(path, "a")
        if ("cg_density" in nc.variables) != (cg is not None):
            nc.close()
            raise ValueError(f"resume: {path} was recorded with rheology="
                             f"{cg is None}; resume it with the same setting")
        return nc
    nc = netCDF4.Dataset(path, "w", format="NETCDF4")
    nc.createDimension("time", None)
    nc.createDimension("component", 3)
    nc.createDimension("tile_x", tiles[0])
    nc.createDimension("tile_z", tiles[1])
    t = nc.createVariable("time", "f8", ("time",))
    t.units = "s"
    t.long_name = "time since the start of the recording"
    t.axis = "T"
    comp = nc.createVariable("component", str, ("component",))
    comp[:] = np.array(["x", "y", "z"], dtype=object)
    comp.long_name = "force or velocity component (x streamwise, y plate-normal, z spanwise)"
    for name, (dims, units, long_name) in _VARIABLES.items():
        var = nc.createVariable(name, "f8", dims, zlib=True, complevel=1)
        var.units = units
        var.long_name = long_name
    if cg is not None:
        _define_snapshots(nc, *cg)
    for key, value in attrs.items():
        nc.setncattr(key, value)
    return nc


def _define_snapshots(nc, y, settings):
    """netCDF dimensions and variables of the coarse-graining snapshots."""
    from .rheology import SNAPSHOT_VARIABLES, snapshot_coords

    nc.createDimension("cg_time", None)
    for name, (dim, values, var_attrs) in snapshot_coords(y, settings).items():
        nc.createDimension(dim, len(values))
        if values.dtype.kind == "U":
            var = nc.createVariable(name, str, (dim,))
            var[:] = values.astype(object)
        else:
            var = nc.createVariable(name, "f8", (dim,))
            var[:] = values
        for key, value in var_attrs.items():
            var.setncattr(key, value)
    t = nc.createVariable("cg_time", "f8", ("cg_time",))
    t.units = "s"
    t.long_name = "time of the coarse-graining snapshot"
    for name, (dims, units, long_name) in SNAPSHOT_VARIABLES.items():
        var = nc.createVariable(name, "f8", ("cg_time",) + dims, zlib=True, complevel=1)
        var.units = units
        var.long_name = long_name


def _append_snapshots(nc, snaps):
    """Write snapshots ``(index, time, snapshot dict)`` at their indices."""
    from .rheology import SNAPSHOT_VARIABLES

    for index, time, snap in snaps:
        nc["cg_time"][index] = time
        for name in SNAPSHOT_VARIABLES:
            nc[name][index] = snap[name[3:]]
    nc.sync()


def _record_with_snapshots(sim, k, n_per, done, every, settings, sample_rate):
    """Record ``k`` samples, coarse-graining after every ``every``-th sample.

    The record is split at the snapshot instants; each piece ends on a
    sample, where the step is never fused with the next one, so the pieces
    give the same bits as one call.
    """
    from .rheology import snapshot

    pieces, snaps = [], []
    pos, end = done, done + k
    while pos < end:
        stop = min(end, (pos // every + 1) * every)
        pieces.append(sim.record(stop - pos, n_per))
        pos = stop
        if pos % every == 0:
            snaps.append((pos // every - 1, pos / sample_rate, snapshot(sim, settings)))
    rec = {key: np.concatenate([p[key] for p in pieces]) for key in pieces[0]}
    return rec, snaps


def _append(nc, start, arrays, times):
    stop = start + len(times)
    nc["time"][start:stop] = times
    for name, arr in arrays.items():
        nc[name][start:stop] = arr
    nc.sync()


def _dataset(chunks, times, attrs, tiles):
    data = {name: np.concatenate([c[name] for c in chunks]) if chunks else
            np.zeros((0,) + (3,) * (len(dims) > 1)) for name, (dims, _, _) in _VARIABLES.items()}
    coords = {"time": ("time", times, {"units": "s",
                                       "long_name": "time since the start of the recording"}),
              "component": ("component", np.array(["x", "y", "z"])),
              "tile_x": ("tile_x", np.arange(tiles[0])), "tile_z": ("tile_z", np.arange(tiles[1]))}
    variables = {}
    for name, (dims, units, long_name) in _VARIABLES.items():
        variables[name] = (dims, data[name], {"units": units, "long_name": long_name})
    return xr.Dataset(variables, coords=coords, attrs=attrs)


def simulate(scene, duration=1.0, sample_rate=100e3, out=None, progress=False, resume=False,
             sampling="instantaneous", chunk_duration=None, steady_tolerance=0.05,
             max_blocks=20, rheology=False, rheology_interval=None, min_blocks=1):
    """Run a scene to a steady state and record its force plate.

    Parameters
    ----------
    scene : ShearCell or InclinedChute
        From :func:`basalseis.scenes.shear_cell` or :func:`~basalseis.scenes.inclined_chute`.
    duration : float
        Length of the record [s], > 0.
    sample_rate : float
        Sampling rate of the force plate [Hz], > 0 (seed: 100 kHz).
    out : str or path, optional
        netCDF file the record is appended to as it is produced; a checkpoint
        is kept beside it (``out + ".checkpoint.npz"``), and during the
        run-up another (``out + ".runup.npz"``, see :func:`prepare`), deleted
        once the record's first checkpoint is written.
    progress : bool
        Show tqdm progress bars (simulated time, ETA).
    resume : bool
        Continue a killed run from the checkpoint beside ``out``: the
        record's, or, if it was killed before its first chunk, the run-up's.
    sampling : {"instantaneous", "mean"}
        What ``force_x/y/z`` and ``force_tiles`` hold: the force at each
        sample instant (the seed's method, default) or its mean over each
        sample interval.  Both totals are always stored (``force_instant``,
        ``force_mean``).
    chunk_duration : float, optional
        Simulated time per appended chunk and checkpoint [s]; default
        ``min(duration, max(duration / 20, 1000 / sample_rate))``.
    steady_tolerance : float
        Relative floor of the stationarity test (module doc, step 2): two
        consecutive blocks agree when each monitored quantity changes by at
        most the larger of this fraction of its scale and 2.5 standard
        errors of the change, and the height (chute: velocity) shows no
        significant trend over the newer block.  What the test saw is
        stored as ``steady_*`` attributes.
    max_blocks : int
        Block limit of the stationarity test (blocks counted from the first
        one measured, so at least 2 for a comparison); when it is reached a
        ``SteadyStateWarning`` is issued and ``attrs["steady"]`` is 0.
    min_blocks : int
        Blocks sheared before a passed stationarity test may end the run-up,
        1 (default) to ``max_blocks``.  The test compares block means within
        their noise, and its momentum balance holds a start-up only while the
        net force on the grains exceeds max(5 % of F_y, 2.5 standard
        errors): a 10 d polydisperse cell
        at 18.5 m/s passes after 34 blocks (after 3 without the momentum
        balance, at I = 0.14) and reaches I = 0.31 after 60
        (``tests/test_rheology.py``, the mu(I) sweep).  Set it for fast flows
        (I >~ 0.1), whose bulk momentum grows for tens of strain units.
    rheology : bool, dict or basalseis.rheology.CoarseGraining
        Coarse-grain the flow during the recording (module doc, step 5):
        ``True`` with the default settings, or the settings (a dict of
        :class:`~basalseis.rheology.CoarseGraining` arguments).  Default
        False: nothing is computed.
    rheology_interval : float, optional
        Time between coarse-graining snapshots [s], rounded to a whole number
        of samples (at least one); default a hundredth of ``duration``.

    Returns
    -------
    xarray.Dataset
        ``force_x``, ``force_y``, ``force_z`` (dim ``time``) [N], the force on
        the plate by the flow with ``force_y`` positive into the plate;
        ``force_tiles`` (time, component, tile_x, tile_z) [N]; ``force_instant``
        and ``force_mean`` (time, component) [N]; wall kinematics; top-plate
        height and velocity; attributes with every scene, material and
        numerical parameter, ``plate_area`` [m^2] and the wall friction
        ``mu_w`` (Eq. MU_W) and wall granular temperatures (Eq. WALLGT).
        Submerged runs (``scene.fluid``) also carry ``fluid_*`` attributes
        (density, viscosity, slab size, fluid step, sub-steps), the seed's
        numbers at the global shear rate V/H (``global_stokes_number``,
        ``global_viscous_number``, ``global_modified_inertial_number`` with
        alpha = 1, ``global_bagnold_number`` with Phi = 0.6) and the fluid's
        profiles at the end of the record, ``fluid_velocity``,
        ``fluid_solid_fraction`` and ``fluid_pressure_gradient`` (dim
        ``fluid_y``).
        With ``rheology``, also the snapshots ``cg_*`` (dims ``cg_time``,
        ``y``, ``component``, ``component_j``, ``force_bin``) and the
        settings as ``cg_*`` attributes, for :func:`basalseis.rheology`.
    """
    if not isinstance(scene, (ShearCell, InclinedChute)):
        raise TypeError(f"scene must be a ShearCell or InclinedChute, got {type(scene).__name__}")
    for name, value in (("duration", duration), ("sample_rate", sample_rate)):
        if isinstance(value, bool) or not isinstance(value, (int, float)) \
                or not math.isfinite(value) or value <= 0:
            raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    if sampling not in ("instantaneous", "mean"):
        raise ValueError(f"sampling must be 'instantaneous' or 'mean', got {sampling!r}")
    if resume and out is None:
        raise ValueError("resume=True needs out (the file to continue)")
    for name, value in (("max_blocks", max_blocks), ("min_blocks", min_blocks)):
        if isinstance(value, bool) or not isinstance(value, numbers.Real) or not (
                math.isfinite(value) and value >= 1 and float(value).is_integer()):
            raise ValueError(f"{name} must be a whole number >= 1, got {value!r}")
    if min_blocks > max_blocks:
        raise ValueError(f"min_blocks ({min_blocks}) must not exceed max_blocks ({max_blocks})")
    n_per = steps_per_sample(scene, sample_rate)
    n_samples = int(round(duration * sample_rate))
    if n_samples < 1:
        raise ValueError(f"duration ({duration} s) holds no sample at {sample_rate} Hz")
    if chunk_duration is None:
        chunk_duration = min(duration, max(duration / 20, 1000 / sample_rate))
    chunk = max(1, int(round(chunk_duration * sample_rate)))
    checkpoint = None if out is None else os.fspath(out) + ".checkpoint.npz"
    runup = None if out is None else os.fspath(out) + ".runup.npz"
    cg = None
    if rheology is not False and rheology is not None:
        from .rheology import CoarseGraining

        cg = CoarseGraining.coerce(rheology)
        if rheology_interval is None:
            rheology_interval = duration / 100
        if isinstance(rheology_interval, bool) or \
                not isinstance(rheology_interval, (int, float)) or \
                not math.isfinite(rheology_interval) or rheology_interval <= 0:
            raise ValueError(f"rheology_interval must be a finite time > 0 s, got "
                             f"{rheology_interval!r}")
        every = max(1, int(round(rheology_interval * sample_rate)))

    done = 0
    if out is not None and not resume:
        for stale in (checkpoint, runup):  # a new run: an older run's checkpoints must not
            if os.path.exists(stale):     # be resumed later in its place
                os.remove(stale)
    if resume and checkpoint and os.path.exists(checkpoint):
        if os.path.exists(runup):  # killed between writing the record's checkpoint and this
            os.remove(runup)
        sim, info = _rebuild(scene)
        saved = np.load(checkpoint, allow_pickle=False)
        sim.set_state(saved)
        done = int(saved["_samples"])
        info.update({k: float(saved["_info"][i]) for i, k in
                     enumerate(("steady", "blocks", "block_duration", "prepare_time",
                                "plate_mass", "plate_damping"))})
        if not isinstance(scene, ShearCell):
            info.pop("plate_mass")
            info.pop("plate_damping")
    else:
        sim, info = prepare(scene, progress=progress, steady_tolerance=steady_tolerance,
                            max_blocks=max_blocks, min_blocks=min_blocks, checkpoint=runup,
                            resume=resume)
        sim.set_timestep(1.0 / (sample_rate * n_per))
    attrs = _attrs(scene, sim, info, sample_rate, n_per, sampling)
    layout = None
    if cg is not None:
        from .rheology import grid

        attrs.update(cg.to_attrs())
        attrs["cg_interval"] = every / sample_rate
        layout = (grid(sim.box[1], scene.diameter, cg), cg)
    nc = None if out is None else _open_netcdf(os.fspath(out), scene.tiles, attrs,
                                               resume and done > 0, layout)
    chunks, snaps, bar = [], [], _progress(duration, "recording", progress)
    if bar is not None:
        bar.update(done / sample_rate)
    try:
        while done < n_samples:
            k = min(chunk, n_samples - done)
            if cg is None:
                rec = sim.record(k, n_per)
            else:
                rec, new = _record_with_snapshots(sim, k, n_per, done, every, cg, sample_rate)
                if nc is not None:
                    _append_snapshots(nc, new)
                else:
                    snaps.extend(new)
            arrays = _to_arrays(rec, sampling, scene.tiles)
            times = (done + 1 + np.arange(k)) / sample_rate
            if nc is not None:
                _append(nc, done, arrays, times)
            else:
                chunks.append(arrays)
            done += k
            if checkpoint is not None:
                state = sim.get_state()
                state["_samples"] = np.array(done)
                state["_info"] = np.array([info["steady"], info["blocks"],
                                           info["block_duration"], info["prepare_time"],
                                           info.get("plate_mass", 0.0),
                                           info.get("plate_damping", 0.0)])
                tmp = checkpoint + ".tmp.npz"
                np.savez(tmp, **state)
                os.replace(tmp, checkpoint)
                if os.path.exists(runup):
                    os.remove(runup)  # the record's checkpoint supersedes the run-up's
            if bar is not None:
                bar.update(k / sample_rate)
    finally:
        if bar is not None:
            bar.close()
        if nc is not None:
            nc.close()
    if out is not None:
        with xr.open_dataset(out) as stored:
            ds = stored.load()
    else:
        times = (1 + np.arange(n_samples)) / sample_rate
        ds = _dataset(chunks, times, attrs, scene.tiles)
        if cg is not None:
            from .rheology import snapshots_dataset

            cg_ds = snapshots_dataset([s for _, _, s in snaps], [t for _, t, _ in snaps], cg)
            ds = xr.merge([ds, cg_ds], combine_attrs="override")
    if sim.fluid is not None:
        profile = _fluid_profile(sim)
        if out is not None:
            _write_fluid_profile(os.fspath(out), profile)
        ds = ds.assign_coords(fluid_y=profile["fluid_y"]).assign(
            {k: v for k, v in profile.items() if k != "fluid_y"})
    _wall_summary(ds)
    return ds


def _fluid_profile(sim):
    """The fluid's slab fields at the end of the record, as DataArrays."""
    prof = sim.fluid_profile
    y = xr.DataArray(prof["y"], dims="fluid_y",
                     attrs={"units": "m", "long_name": "height of the fluid slab centres"})
    out = {"fluid_y": y}
    for name, key, dims in (("fluid_velocity", "velocity", ("fluid_y", "component")),
                            ("fluid_solid_fraction", "solid_fraction", ("fluid_y",)),
                            ("fluid_pressure_gradient", "pressure_gradient", ("fluid_y",))):
        units, long_name = _FLUID_VARIABLES[name]
        out[name] = xr.DataArray(prof[key], dims=dims,
                                 attrs={"units": units, "long_name": long_name})
    return out


#: Fluid profiles of a submerged run (at the end of the record): units, long_name.
_FLUID_VARIABLES = {
    "fluid_velocity": ("m s-1", "x-z averaged fluid velocity at the end of the record"),
    "fluid_solid_fraction": ("1", "solid volume fraction of the fluid slabs at the end of "
                                  "the record"),
    "fluid_pressure_gradient": ("Pa m-1", "vertical fluid pressure gradient dP/dy at the end "
                                          "of the record"),
}


def _write_fluid_profile(path, profile):
    import netCDF4

    with netCDF4.Dataset(path, "a") as nc:
        if "fluid_y" not in nc.dimensions:
            nc.createDimension("fluid_y", profile["fluid_y"].size)
        for name, da in profile.items():
            if name not in nc.variables:
                var = nc.createVariable(name, "f8", da.dims)
                var.setncatts(da.attrs)
            nc.variables[name][:] = da.values


def _wall_summary(ds):
    """Wall friction mu_w (Eq. MU_W) and wall granular temperature (Eq. WALLGT) as attrs.

    T_w,i = <v_i^2>_w - <v_i>_w^2, with <.>_w the average over the grains
    touching the plate and over time: the mean squared fluctuation of the
    wall grains' velocities about their time- and wall-averaged slip
    velocity V_i^w (our reading of Eq. WALLGT).
    """
    fy = float(ds["force_y"].mean())
    ds.attrs["mu_w"] = float(ds["force_x"].mean()) / fy if fy != 0 else float("nan")
    weights = ds["wall_contacts"]
    if float(weights.sum()) > 0:
        slip = (ds["wall_slip_velocity"] * weights).sum("time") / weights.sum()
        square = (ds["wall_velocity_square"] * weights).sum("time") / weights.sum()
        temp = square - slip**2
        for i, c in enumerate("xyz"):
            ds.attrs[f"wall_slip_velocity_{c}"] = float(slip[i])
            ds.attrs[f"wall_granular_temperature_{c}"] = float(temp[i])
        ds.attrs["wall_granular_temperature"] = float(temp.mean())
