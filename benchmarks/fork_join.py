"""What a parallel region costs, per threading layer, and where a bed's step goes.

Usage::

    python benchmarks/fork_join.py                  # both parts, 1k bed (about 3 minutes)
    python benchmarks/fork_join.py --part regions   # fork-join cost only
    python benchmarks/fork_join.py --part bed --size 10k

Part ``regions``: a loop of "steps" of two parallel regions, as the engine's
step opens where it does not run many steps in one region (pair loop, then
particle pass; ``basalseis.dem.engine``, ``System.one_region = False``).  Each
region is a ``prange`` over two chunks of pure arithmetic (no memory
traffic), ``--work`` microseconds per chunk on one thread.  Each threading
layer runs in its own subprocess (``NUMBA_THREADING_LAYER``; OpenMP both
with basalseis' sleeping workers and with the opt-in ``GOMP_SPINCOUNT=10000``
spin), on 1 and on 2 threads, with the same iteration counts (calibrated
once, on one thread).  The cost of one region's fork and join is taken as
``(T_2 - T_1 / 2) / 2`` per step: what two threads lose against a perfect
halving of the one-thread time, per region (so it is the two-thread
overhead less half the one-thread overhead, which is small except for
workqueue, whose one-thread regions also go through its queue).  Chunks of zero work show the
bare call (Numba may then run both chunks on the calling thread).

Part ``bed``: the settled bed of ``benchmarks/dem_throughput.py`` (same
material, dt and skin; built and cached by ``benchmarks/_beds.py``).  The
full step (``System.run``; one parallel region per run of steps between
list builds, and with ``System.one_region = False`` two regions per step),
the pair loop alone (``engine.pair_forces``)
and the particle pass alone (``engine.reduce_kick`` summing the chunks'
force buffers, without the kicks, the drift and its checks),
each in microseconds per step on 1 and 2 threads (subprocesses,
``NUMBA_NUM_THREADS``), with the two-thread excess over half the one-thread
time.  The pair loop alone runs on a frozen configuration: its tangential
springs keep growing until every contact slides, so it is slower than
inside a step (a sliding contact rescales its spring).  The excess holds
the fork-join cost of part ``regions``, whatever the two cores lose to each
other (data one core wrote and the other reads, imbalance) and the work
that does not halve: on two threads the particle pass sums two chunks'
force and torque buffers per particle instead of one.

The machine should be idle: the driver does not wait for idle cores (see
``dem_throughput.py`` for that).  Results go to stdout as Markdown tables.
"""
import argparse
import json
import os
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))

LAYERS = (
    ("tbb", {"NUMBA_THREADING_LAYER": "tbb"}),
    ("omp, sleeping workers", {"NUMBA_THREADING_LAYER": "omp"}),
    ("omp, GOMP_SPINCOUNT=10000", {"NUMBA_THREADING_LAYER": "omp", "GOMP_SPINCOUNT": "10000"}),
    ("workqueue", {"NUMBA_THREADING_LAYER": "workqueue"}),
)


# ----------------------------------------------------------------------------
# workers (run in a subprocess with the environment chosen by the driver)
# ----------------------------------------------------------------------------
def worker_regions(work_us, steps, units=None):
    import numpy as np

    import basalseis._numba  # noqa: F401  (loads TBB, sets the OpenMP wait policy)
    import numba
    from numba import njit, prange

    @njit(parallel=True)
    def region(out, units):
        for c in prange(2):
            acc = 0.0
            for k in range(units):
                acc += np.sqrt(k + 1.0)
            out[c] += acc

    @njit
    def loop(out, units, n):
        for _ in range(n):
            region(out, units)
            region(out, units)

    @njit
    def serial(out, units):
        acc = 0.0
        for k in range(units):
            acc += np.sqrt(k + 1.0)
        out[0] += acc

    out = np.zeros(2)
    serial(out, 10)
    loop(out, 1, 10)
    if units is None:  # calibrate: iterations per microsecond of one thread
        best = float("inf")
        for _ in range(3):
            t0 = time.perf_counter()
            serial(out, 10_000_000)
            best = min(best, time.perf_counter() - t0)
        units = [int(round(w * 10_000_000 / (best * 1e6))) for w in work_us]
    results = {}
    for w, u in zip(work_us, units):
        loop(out, u, 20)
        best = float("inf")
        for _ in range(5):
            t0 = time.perf_counter()
            loop(out, u, steps)
            best = min(best, time.perf_counter() - t0)
        results[str(w)] = best / steps * 1e6
    return dict(layer=numba.threading_layer(), threads=numba.get_num_threads(),
                units=units, us_per_step=results)


def worker_bed(size, steps):
    import numpy as np

    sys.path.insert(0, HERE)
    import _beds
    import numba

    import basalseis
    from basalseis.dem import engine
    from numba import njit

    mat = basalseis.Material(_beds.DIAMETER, _beds.DENSITY)
    sim = _beds.bed_system(_beds.load_bed(size, verbose=False), mat)
    sim.run(steps=1000)
    s = sim
    n = s.n_particles
    acc = np.zeros((n, 6))
    bad = np.zeros((max(len(s._rows), len(s._bounds)) - 1, 2), np.int64)

    @njit
    def pair_loop(k, x, v, w, acc, radius, invm, start, nbr, hist, touch, rows, f, tq, fhalo,
                  thalo, box, periodic, kn, c_e, kt, er, mu, dt, fr, bad):
        for _ in range(k):
            engine.pair_forces(x, v, w, acc, radius, invm, start, nbr, hist, touch, rows,
                               f, tq, fhalo, thalo, box, periodic, kn, c_e, kt, er, mu, dt, fr, bad)

    @njit
    def particle_pass(k, x, v, w, f, tq, acc, fhalo, thalo, rows, invm, invi, radius, fixed, g, dt,
                      bounds, wa, wp, ws, wh, wf, kn, c_e, kt, er, mu, fr, bad, box, periodic,
                      xb, md, fext):
        for _ in range(k):
            engine.reduce_kick(x, v, w, f, tq, acc, fhalo, thalo, rows, invm, invi, radius, fixed, g,
                               dt, bounds, wa, wp, ws, wh, wf, kn, c_e, kt, er, mu, dt, fr,
                               False, bad, False, box, periodic, xb, 1.0, md, fext)

    def run_pairs(k):
        pair_loop(k, s._x, s._v, s._w, acc, s._radius, s._invm, s._start, s._nbr, s._hist,
                  s._touch, s._rows, s._f, s._tq, s._fhalo, s._thalo, s.box, s.periodic, mat.kn,
                  mat.damping_factor, mat.kt, mat.etat_ratio, mat.friction, s.dt,
                  mat.frictional, bad)

    def run_particles(k):
        particle_pass(k, s._x, s._v, s._w, s._f, s._tq, acc, s._fhalo, s._thalo, s._rows, s._invm,
                      s._invi, s._radius, s._fixed, s._gravity, s.dt, s._bounds,
                      s._wall_axis, s._wall_pos, s._wall_sign, s._wall_hist, s._wall_fbuf,
                      mat.kn, mat.damping_factor, mat.kt, mat.etat_ratio, mat.friction,
                      mat.frictional, bad, s.box, s.periodic, s._x_build, np.zeros(len(s._bounds) - 1),
                      np.zeros((0, 3)))

    def run_steps(k):
        sim.run(steps=k)

    def run_steps_two(k):
        sim.one_region = False
        try:
            sim.run(steps=k)
        finally:
            sim.one_region = True

    results = {}
    for name, fn in (("step", run_steps), ("step, two regions", run_steps_two),
                     ("pair loop", run_pairs),
                     ("particle pass", run_particles)):
        fn(10)
        best = float("inf")
        for _ in range(5):
            t0 = time.perf_counter()
            fn(steps)
            best = min(best, time.perf_counter() - t0)
        results[name] = best / steps * 1e6
    return dict(n=n, threads=numba.get_num_threads(), layer=numba.threading_layer(),
                chunks=len(s._bounds) - 1, pairs=int(s._start[-1]),
                contacts=int(s._touch.sum()), us_per_step=results)


# ----------------------------------------------------------------------------
# driver
# ----------------------------------------------------------------------------
def _run(args, env_extra, threads):
    env = dict(os.environ)
    env["NUMBA_NUM_THREADS"] = str(threads)
    env["OMP_NUM_THREADS"] = "1"
    # the layer's own wait settings only: basalseis._numba sets the sleeping policy
    # unless GOMP_SPINCOUNT is given, and the spin row runs without a policy
    env.pop("OMP_WAIT_POLICY", None)
    env.pop("GOMP_SPINCOUNT", None)
    env.update(env_extra)
    proc = subprocess.run([sys.executable, os.path.abspath(__file__), "--worker", *args],
                          env=env, capture_output=True, text=True, timeout=900)
    if proc.returncode != 0:
        raise RuntimeError(f"worker failed:\n{proc.stderr[-3000:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def part_regions(work_us, steps):
    print("Fork-join cost of one parallel region, two chunks of pure arithmetic "
          f"(microseconds; {steps} steps of two regions, best of 5)\n")
    print("| layer | work per chunk (us) | 1 thread, us/step | 2 threads, us/step "
          "| cost per region (us) |")
    print("|---|---:|---:|---:|---:|")
    out = []
    for name, env in LAYERS:
        try:
            one = _run(["regions", ",".join(map(str, work_us)), str(steps)], env, 1)
            # the same iteration counts on two threads (calibrated once, on one)
            two = _run(["regions", ",".join(map(str, work_us)), str(steps),
                        ",".join(map(str, one["units"]))], env, 2)
        except RuntimeError as err:
            print(f"| {name} | (not available: {str(err).splitlines()[-1][:60]}) | | | |")
            continue
        for w in work_us:
            t1 = one["us_per_step"][str(w)]
            t2 = two["us_per_step"][str(w)]
            cost = (t2 - t1 / 2) / 2
            print(f"| {name} | {w:g} | {t1:.2f} | {t2:.2f} | {cost:.2f} |")
            out.append(dict(layer=name, work_us=w, t1=t1, t2=t2, cost=cost))
    print()
    return out


def part_bed(size, steps):
    one = _run(["bed", size, str(steps)], {}, 1)
    two = _run(["bed", size, str(steps)], {}, 2)
    print(f"The {size} bed ({one['n']} particles, {one['pairs']} listed pairs, "
          f"{one['contacts']} in contact; threading layer {two['layer']}), microseconds "
          f"per step, best of 5 runs of {steps} steps\n")
    print("| part | 1 thread | 2 threads | 2 threads - 1 thread / 2 |")
    print("|---|---:|---:|---:|")
    for key in ("step", "step, two regions", "pair loop", "particle pass"):
        t1 = one["us_per_step"][key]
        t2 = two["us_per_step"][key]
        print(f"| {key} | {t1:.1f} | {t2:.1f} | {t2 - t1 / 2:+.1f} |")
    print()
    return dict(one=one, two=two)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--part", choices=["regions", "bed", "both"], default="both")
    ap.add_argument("--work", default="0,5,35",
                    help="microseconds of work per chunk and region (comma-separated)")
    ap.add_argument("--size", default="1k", help="bed of benchmarks/_beds.py: 1k, 10k or 37k")
    ap.add_argument("--steps", type=int, default=None,
                    help="steps per timed run (default 5000 for regions, 2e7/N for the bed)")
    ap.add_argument("--json", default=None, help="write the results to this file")
    ap.add_argument("--worker", nargs="+", default=None, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.worker:
        kind = args.worker[0]
        if kind == "regions":
            work = [float(w) for w in args.worker[1].split(",")]
            units = ([int(u) for u in args.worker[3].split(",")] if len(args.worker) > 3
                     else None)
            print(json.dumps(worker_regions(work, int(args.worker[2]), units)))
        else:
            print(json.dumps(worker_bed(args.worker[1], int(args.worker[2]))))
        return
    results = {}
    if args.part in ("regions", "both"):
        work = [float(w) for w in args.work.split(",")]
        results["regions"] = part_regions(work, args.steps or 5000)
    if args.part in ("bed", "both"):
        sys.path.insert(0, HERE)
        import _beds
        _beds.load_bed(args.size)  # build outside the timed workers
        n = {"1k": 1000, "10k": 10000, "37k": 36700}.get(args.size, 10000)
        results["bed"] = part_bed(args.size, args.steps or max(200, int(2e7 / n)))
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(results, fh, indent=1)


if __name__ == "__main__":
    main()
