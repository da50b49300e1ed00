"""How much does the free top plate of a small shear cell ring?  Q of its mode.

Usage::

    python benchmarks/plate_ringing.py                       # 8 d x 8 d x 10 d, V = 0.138 m/s, seeds 1, 2
    python benchmarks/plate_ringing.py --velocity 0.0414 --seeds 1 --record 0.4
    python benchmarks/plate_ringing.py --relief 0.5                 # the smoother relief-0.5 plate

For each seed the cell is prepared (``basalseis.scenes.runup.prepare``, one
shear block, dt = t_col / ``--dt-factor``), then the top plate's height and
plate-normal velocity v_y are recorded for ``--record`` seconds at
``--dt-factor`` steps per sample (10: 100 kHz-ish at dt = t_col / 10).  Printed:

* the peak of v_y's Welch PSD between 200 Hz and 3 kHz (segments of 1/8 of
  the record, Hann) and its full width at half maximum, so Q = f / FWHM;
* the peak over the band's median PSD;
* the time for the envelope of v_y's autocorrelation, band-passed to
  0.5-2 times the peak, to fall to 1/e, in ms and in periods (a resonance of
  quality Q decays to 1/e in Q / pi periods);
* the fraction of v_y's variance in that band, and the plate height's
  standard deviation in diameters (dominated by slow dilation, not the mode).

The table it gives is in docs/validation/plate_mode.md, "How sharply the free
plate rings".  About 50-90 s per seed.
"""
import argparse
import time
import warnings

import numpy as np
from scipy import signal

from basalseis.scenes import shear_cell
from basalseis.scenes.runup import prepare


def ringing(vy, height, rate, diameter):
    """Q, decay and shares of the plate's mode from v_y [m s-1] sampled at ``rate`` [Hz]."""
    vy = vy - vy.mean()
    f, p = signal.welch(vy, rate, nperseg=len(vy) // 8)
    band = (f > 200.0) & (f < 3000.0)
    k = int(np.argmax(np.where(band, p, 0.0)))
    peak, power = f[k], p[k]
    lo = hi = k
    while lo > 0 and p[lo - 1] > power / 2:
        lo -= 1
    while hi < len(p) - 1 and p[hi + 1] > power / 2:
        hi += 1
    fwhm = f[hi] - f[lo] + (f[1] - f[0])
    sos = signal.butter(2, [peak / 2, peak * 2], "bandpass", fs=rate, output="sos")
    x = signal.sosfiltfilt(sos, vy)
    ac = np.correlate(x, x, "full")[len(x) - 1:][: int(20 * rate / peak)]
    envelope = np.abs(signal.hilbert(ac / ac[0]))
    decay = np.argmax(envelope < np.exp(-1.0)) / rate
    return dict(peak_hz=peak, fwhm_hz=fwhm, q=peak / fwhm,
                prominence=power / np.median(p[band]), decay_ms=decay * 1e3,
                decay_periods=decay * peak, band_fraction=np.var(x) / np.var(vy),
                height_std_d=np.std(height) / diameter)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--velocity", type=float, default=0.138, help="top-plate velocity [m/s]")
    ap.add_argument("--seeds", default="1,2")
    ap.add_argument("--record", type=float, default=0.4, help="record length [s]")
    ap.add_argument("--dt-factor", type=float, default=10.0)
    ap.add_argument("--size", type=int, default=8, help="cell size along x and z [d]")
    ap.add_argument("--height", type=float, default=10.0, help="bed height [d]")
    ap.add_argument("--relief", type=float, default=None,
                    help="plate_relief of both plates [d] (default: the scenes' default)")
    args = ap.parse_args(argv)
    options = {} if args.relief is None else {"plate_relief": args.relief}
    warnings.simplefilter("ignore")
    print("| seed | peak (Hz) | FWHM (Hz) | Q | peak / median | 1/e decay (ms) | periods "
          "| share of v_y variance | height std (d) | wall s |")
    print("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for seed in (int(s) for s in args.seeds.split(",")):
        t0 = time.perf_counter()
        cell = shear_cell(size=(args.size, args.size), height=args.height,
                          wall_velocity=args.velocity, seed=seed, dt_factor=args.dt_factor, **options)
        if seed == int(args.seeds.split(",")[0]):
            print(f"(plate_relief {cell.plate_relief} d, V {args.velocity} m/s, "
                  f"{args.size} d x {args.size} d x {args.height:g} d)")
        sim, _ = prepare(cell, max_blocks=1)
        steps = 10
        rec = sim.record(int(args.record / (steps * sim.dt)), steps)
        r = ringing(rec["top"][:, 1], rec["top"][:, 0], 1.0 / (steps * sim.dt), cell.diameter)
        print(f"| {seed} | {r['peak_hz']:.0f} | {r['fwhm_hz']:.0f} | {r['q']:.1f} "
              f"| {r['prominence']:.0f} | {r['decay_ms']:.2f} | {r['decay_periods']:.1f} "
              f"| {r['band_fraction']:.2f} | {r['height_std_d']:.3f} "
              f"| {time.perf_counter() - t0:.0f} |")


if __name__ == "__main__":
    main()
