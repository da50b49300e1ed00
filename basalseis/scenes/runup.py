"""The run-up of a scene: set it up, then run it until its flow is stationary.

:func:`prepare` is the entry point; :func:`basalseis.simulate` calls it before it
records (:mod:`basalseis.scenes.simulation`), and it can be called alone::

    sim, info = basalseis.scenes.runup.prepare(scene, progress=True)

Steps 1 and 2 of a run (seed: Simulation Setup, Wall Analyses):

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
     (the pull is never the whole shear force).  The bed's momentum also
     wanders slowly in a steady flow, by more than its sub-block standard
     error says, which is why the floor is on F_y and not tighter
     (docs/validation/stationarity.md, "The momentum balance catches fast
     start-ups").

   The noise term is there because a small cell's plate force fluctuates by
   tens of per cent from instant to instant: fixed floors alone let small
   cells pass late and by chance.  The test is honest about its reach: the
   standard errors come from within the blocks, so changes slower than a
   block, or a transition that sets in later, are not seen; a small
   monodisperse bed on a smooth plate (relief 0.5) keeps compacting after it
   has passed (docs/validation/stationarity.md, "How long small cells take";
   docs/validation/plate_roughness.md).  What the
   last comparison saw is stored as attributes: ``steady_quantities``,
   ``steady_difference``, ``steady_stderr``, ``steady_limit`` (per quantity,
   SI units), ``steady_trend``, ``steady_trend_stderr``, ``steady_trend_limit``
   (per block),
   ``steady_tolerance``, ``steady_sigmas``, ``steady_sub_blocks``, and the
   number of blocks, ``steady_blocks``. After ``max_blocks`` blocks without
   passing, a ``SteadyStateWarning`` naming what failed is issued and
   recording starts anyway (``ds.attrs["steady"] = 0``).

Steps 3-5 (the recording, its checkpoints, the rheology snapshots) are
:func:`basalseis.simulate`'s (:mod:`basalseis.scenes.simulation`).
"""
import json
import math
import numbers
import os
import time
import warnings
import zipfile

import numpy as np

from .geometry import (ShearCell, add_top_plate, build, plate_damping_time, plate_stiffness,
                     tune_absorber)

__all__ = ["SteadyStateWarning", "STEADY_SUB_BLOCKS", "STEADY_SUB_SAMPLES", "STEADY_SIGMAS",
           "HEIGHT_TOLERANCE", "RESONANCE_PERIODS", "RESONANCE_SEGMENTS", "modal_mass",
           "plate_resonance", "RUNUP_CHECKPOINT_INTERVAL", "prepare"]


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


def _fall_time(sim, info):
    """Time [s] for the loose fill of a freshly built scene to compact by 30 % in free fall."""
    top = sim.positions[info["grains"], 1].max()
    return math.sqrt(2.0 * 0.3 * top / 9.81)


def _settle(scene, sim, info, max_time=0.5, fall=None, save=None):
    """Let the grains settle under gravity until they are nearly at rest.

    ``fall`` is :func:`_fall_time` of the freshly built scene (computed here
    when None); ``save(sim)``, when given, is called after every block that
    did not end the settling, so a killed settling resumes from the last
    block it saved, to the same bits.
    """
    d = scene.diameter
    m = scene.material.mass
    block = 100 * scene.material.collision_time * scene.dt_factor / 50
    target = 1e-3 * len(info["grains"]) * m * 9.81 * d
    if fall is None:
        fall = _fall_time(sim, info)
    while sim.time < max_time:
        sim.run(duration=block)
        if sim.kinetic_energy() < target and sim.time > fall:
            break
        if save is not None:
            save(sim)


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


def _set_up(scene, saver=None, settling=None):
    """Step 1 of the module doc: build, settle, then the top plate (shear cell) or
    the destabilising tilt and the chute's angle.  ``saver`` checkpoints the
    settling (:meth:`_RunUpCheckpoint.save_settling`); ``settling`` is a loaded
    settling checkpoint ``(sim, info, fall)`` to continue."""
    if settling is None:
        sim, info = build(scene)
        fall = None
    else:
        sim, info, fall = settling
    _settle(scene, sim, info, fall=fall, save=None if saver is None else saver.save_settling)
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

    def save_settling(self, sim):
        """Save the state during the settling, at most every ``interval`` seconds."""
        now = time.monotonic()
        if self.last is not None and now - self.last < self.interval:
            return
        state = sim.get_state()
        state["_runup_key"] = np.array(self.key)
        state["_runup_phase"] = np.array("settling")
        tmp = self.path + ".tmp.npz"
        np.savez(tmp, **state)
        os.replace(tmp, self.path)
        self.last = now

    def load(self, scene):
        """``(sim, info, run, partial)`` from the file, ``("settling", (sim, info, fall))``
        for a checkpoint written during the settling, or None when there is none."""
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
        if str(saved.get("_runup_phase", "")) == "settling":
            sim, info = build(scene)  # the scene as built, before the top plate or the tilt
            fall = _fall_time(sim, info)
            sim.set_state({k: v for k, v in saved.items() if not k.startswith("_runup_")})
            return "settling", (sim, info, fall)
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
    the preparation (see :func:`basalseis.simulate`).

    With ``checkpoint`` (a file name), the run-up's state is saved there as it
    goes: during the settling, after a settling block whenever
    ``checkpoint_interval`` seconds have passed since the last save (the
    first block's end included); once the set-up (settling, the top plate or
    the chute's tilt) is done; then at the end of a sub-block whenever ``checkpoint_interval``
    seconds of wall-clock time [s, >= 0; default
    ``RUNUP_CHECKPOINT_INTERVAL`` = 60 s] have passed since the last save.
    ``resume=True`` continues from that file if it exists, giving the same
    state, bit for bit on the same thread count, as a run-up that was never
    interrupted (the file only holds what the run-up has computed; what it
    decides next is computed again from it).  After the set-up, a killed
    run-up loses at most ``checkpoint_interval`` plus one sub-block (a tenth
    of a block), and the absorber's resonance measurement when it was killed
    there; a run-up killed while settling loses at most ``checkpoint_interval``
    plus a settling block (100 contact times at the seed's dt_factor) and
    continues the settling (a seed-size cell settles for 10-20 minutes); the
    top plate's pressing or the chute's tilt after it is short and done again
    when killed there.  The file must have been
    written for the same scene and the same ``steady_tolerance``,
    ``max_blocks`` and ``min_blocks`` (else ``ValueError``, naming what
    differs); an unreadable one is reported (``RuntimeWarning``) and the
    run-up starts again.  The file is left in place; :func:`basalseis.simulate`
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
    settling = None
    if loaded is not None and isinstance(loaded[0], str):  # killed while settling
        settling, loaded = loaded[1], None
    shear = isinstance(scene, ShearCell)
    if loaded is not None:
        sim, info, run, partial = loaded
    else:
        sim, info = _set_up(scene, saver, settling)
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
