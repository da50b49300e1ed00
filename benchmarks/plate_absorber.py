"""The top plate's ringing with and without a tuned mass damper, from one prepared state.

Prepares a dry 8 d x 8 d x 10 d shear cell of 5 mm grains (P = 2000 Pa,
``--velocity`` 0.138 m/s: global I = 1e-2) with a free top plate
(``basalseis.scenes.runup.prepare``, at most 4 stationarity blocks), measures
the plate's resonance (``basalseis.scenes.runup.plate_resonance``), then records
``--record`` seconds at 100 kHz (instantaneous force) from that same state
for each top plate:

* free (the default, ``plate_absorber=0``);
* an absorber of mu = 0.2 of the plate's mass alone;
* absorbers of mu = 0.2 and 0.6 of the mode's mass (``basalseis.scenes.runup.modal_mass``,
  the plate plus a third of the bed), as ``plate_absorber=mu`` builds;
* or, with ``--damper``, dampers ``c (v_y - v_slow)`` (``System.set_top_plate_damper``)
  of damping ratio zeta = c / (2 omega_res M_mode) = 0.3 and 0.6, whose slow
  velocity is low-passed over tau = 0.3, 1 or 5 periods of the resonance.

For each it prints the resonance peak of the force PSD over its median
(100 Hz - 20 kHz), the force power in 0.5-1.5 f_res and in 10 Hz - 0.2 f_res
[N^2], Lambda (the PSD integral over <F>^2, the whole band) and the mean
frequency f_mean [Hz] (Welch, 8 Hann segments).  ``--chute`` instead records
an 8 d x 8 d x 20 d chute at 20 degrees (free surface, no top plate) and prints
the highest force-PSD bin between 200 Hz and 2 kHz over the median there (to
compare with the same ratio for the cell's free plate).  Run:

    NUMBA_NUM_THREADS=1 python benchmarks/plate_absorber.py [--velocity 0.138] [--record 0.2]
    NUMBA_NUM_THREADS=1 python benchmarks/plate_absorber.py --damper [--velocity 0.138]
    NUMBA_NUM_THREADS=1 python benchmarks/plate_absorber.py --chute

About 8 minutes on one core each (the cell's preparation 4.5 min).  No assertions: this is a
measurement; its tables are in docs/validation/plate_mode.md ("First sight", "A tuned mass
damper on the plate", "A damper tuned to the mode").
"""
import argparse
import math
import time
import warnings

import numpy as np
from scipy import signal

from basalseis import scenes
from basalseis.scenes.runup import modal_mass, plate_resonance, prepare
from basalseis.scenes.simulation import simulate

RATE = 100e3


def _metrics(force, f_res):
    f, p = signal.welch(force - force.mean(), RATE, window="hann", nperseg=len(force) // 8)
    ring = (f > 0.5 * f_res) & (f < 1.5 * f_res)
    low = (f > 10) & (f < 0.2 * f_res)
    mid = (f > 100) & (f < 2e4)
    return {"peak/median": p[ring].max() / np.median(p[mid]),
            "ring power": np.trapezoid(p[ring], f[ring]),
            "low power": np.trapezoid(p[low], f[low]),
            "Lambda": np.trapezoid(p, f) / force.mean() ** 2,
            "f_mean": np.trapezoid(f * p, f) / np.trapezoid(p, f)}


def _peak_over_median(force):
    """Highest Welch bin in 200 Hz - 2 kHz over the median there, and its frequency [Hz]."""
    f, p = signal.welch(force - force.mean(), RATE, window="hann", nperseg=len(force) // 8)
    band = (f > 200) & (f < 2000)
    k = np.argmax(np.where(band, p, 0))
    return p[k] / np.median(p[band]), f[k]


def chute(duration):
    """The chute: no top plate, so no coherent compression mode."""
    scene = scenes.inclined_chute(size=(8, 8), height=20, angle=20.0, seed=0)
    start = time.time()
    ds = simulate(scene, duration=duration, sampling_rate=RATE, max_blocks=4)
    ratio, peak = _peak_over_median(ds["force_y"].values)
    print(f"chute 8x8x20 d at 20 degrees: steady {ds.attrs['steady']}, {time.time() - start:.0f} s "
          f"wall; force PSD peak {peak:.0f} Hz at {ratio:.1f}x the 200 Hz - 2 kHz median")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--velocity", type=float, default=0.138, help="top-plate velocity [m/s]")
    parser.add_argument("--record", type=float, default=0.2, help="record per plate [s]")
    parser.add_argument("--chute", action="store_true", help="record the chute instead")
    parser.add_argument("--damper", action="store_true",
                        help="compare dampers c (v - v_slow) instead of absorbers")
    args = parser.parse_args()
    warnings.simplefilter("ignore", scenes.SmallDomainWarning)
    if args.chute:
        chute(args.record)
        return
    cell = scenes.shear_cell(wall_velocity=args.velocity, size=(8, 8), height=10, seed=0)
    start = time.time()
    sim, info = prepare(cell, max_blocks=4)
    print(f"prepared: {sim.time:.3f} s simulated, {time.time() - start:.0f} s wall, "
          f"steady {info['steady']}")
    n_per = max(1, round(1 / (RATE * sim.dt)))
    sim.set_timestep(1 / (RATE * n_per))
    state = sim.get_state()
    f_res, prominence, _ = plate_resonance(cell, sim, info["plate_mass"])
    print(f"plate resonance {f_res:.0f} Hz, velocity-PSD peak / median {prominence:.0f}")
    plate, mode = info["plate_mass"], modal_mass(cell, info)
    if args.damper:
        # (name, damping ratio zeta on the mode's mass, low-pass time in mode periods)
        cases = [("free", None)] + [(f"damper zeta {z}, tau {n} periods", (z, n))
                                    for z, n in ((0.3, 1.0), (0.6, 1.0), (0.3, 0.3), (0.3, 5.0))]
    else:
        cases = [("free", None), ("mu 0.2 of the plate", (plate, 0.2)),
                 ("mu 0.2 of the mode", (mode, 0.2)), ("mu 0.6 of the mode", (mode, 0.6))]
    omega = 2 * math.pi * f_res
    for name, extra in cases:
        sim.set_state(state)
        if extra is not None and args.damper:
            sim.set_top_plate_damper(2 * extra[0] * omega * mode, extra[1] / f_res)
        elif extra is not None:
            sim.set_top_plate_absorber(*scenes.tune_absorber(extra[0], f_res, extra[1]))
        t0 = time.time()
        rec = sim.record(int(round(args.record * RATE)), n_per)
        force = -rec["inst"].sum(axis=1)[:, 1]
        m = _metrics(force, f_res)
        m["peak/median 0.2-2 kHz"] = _peak_over_median(force)[0]
        print(f"{name:22s} " + " ".join(f"{k} {v:.4g}" for k, v in m.items())
              + f"  ({time.time() - t0:.0f} s wall)")


if __name__ == "__main__":
    main()
