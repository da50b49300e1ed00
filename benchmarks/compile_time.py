"""Cold compilation of the Numba kernels: time per kernel on an empty cache.

Usage::

    python benchmarks/compile_time.py                  # the demo's scene, then the demo, 2 threads
    python benchmarks/compile_time.py --what scene --threads 1
    python benchmarks/compile_time.py --what demo --json compile.json
    python benchmarks/compile_time.py --nice -10          # beside busy processes (as root)

What is measured
----------------
Each measurement runs in a fresh child process with an empty
``NUMBA_CACHE_DIR`` (a temporary folder, deleted afterwards) and
``NUMBA_NUM_THREADS`` set to ``--threads``, so every kernel it calls is
compiled, as on a fresh install.  The child imports ``basalseis`` from the
source tree this script belongs to.

* ``scene``: the demo's quick run alone: ``shear_cell(**basalseis.cli.DEMO_SCENE)``
  and ``simulate(..., duration=0.1, sampling_rate=100e3, max_blocks=1,
  rheology=True)``, as ``basalseis demo --quick`` calls it.  "first run" is
  the wall time of that ``simulate`` call (compilation included).
* ``demo``: ``basalseis demo --quick`` (``basalseis.cli.main``) into a
  temporary folder; its wall time is that of the whole child process
  (interpreter start, imports, compilation, run, spectra, seismogram,
  figures).

In the child a :class:`numba.core.event.Listener` on ``"numba:compile"``
times every dispatcher compile (a cache miss).  Compiles nest: a caller's
type inference compiles each callee that is not inlined, so the table gives
both the inclusive time and the self time (inclusive minus the nested
compiles), per kernel ``module.qualname`` (closures built per variant, such
as ``_step_block_for.<locals>.step_block_``, are one row; ``dispatchers``
counts them).  Kernels inlined by Numba (``inline="always"``) and the
``prange`` bodies are compiled as part of their caller and count there.
"total compile" sums the outermost compiles.

The load average (``os.getloadavg``) before and after each child, the
machine's cores and the child's CPU time are printed beside the numbers: on a
shared machine the timings scale with the load (compilation runs on one
thread, so CPU time well below wall time means the child waited for a core).  ``--nice -10`` (root only) gives the child
priority over the other busy processes, which shortens and steadies its
timings; they still exceed a quiet machine's.
"""
import argparse
import json
import os
import platform
import resource
import shutil
import subprocess
import sys
import tempfile
import time

__all__ = ["main"]

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)


def _machine():
    """One line naming the CPU, its cores and the cores this process may use."""
    model = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    model = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    usable = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return f"{model}, {os.cpu_count()} cores ({usable} usable), {platform.system()} {platform.release()}"


def _load():
    try:
        return "load average {:.2f} {:.2f} {:.2f}".format(*os.getloadavg())
    except OSError:
        return "load average n/a"


# --- child --------------------------------------------------------------------
class _Recorder:
    """Times each ``numba:compile`` event; nested compiles are subtracted for the self time."""

    def __init__(self):
        self.stack = []  # [key, start, nested seconds]
        self.rows = {}  # key -> {"dispatchers": set, "signatures", "inclusive", "self"}
        self.total = 0.0

    @staticmethod
    def _key(dispatcher):
        func = dispatcher.py_func
        return f"{func.__module__}.{func.__qualname__}"

    def start(self, event):
        data = event.data
        self.stack.append([self._key(data["dispatcher"]), time.perf_counter(), 0.0,
                           id(data["dispatcher"]), str(tuple(data["args"]))])

    def end(self, event):
        key, t0, nested, ident, args = self.stack.pop()
        spent = time.perf_counter() - t0
        row = self.rows.setdefault(key, {"dispatchers": set(), "signatures": 0,
                                         "inclusive": 0.0, "self": 0.0, "args": []})
        row["dispatchers"].add(ident)
        row["signatures"] += 1
        row["args"].append(args)
        row["inclusive"] += spent
        row["self"] += spent - nested
        if self.stack:
            self.stack[-1][2] += spent
        else:
            self.total += spent

    def listener(self):
        from numba.core import event

        recorder = self

        class Listener(event.Listener):
            def on_start(self, ev):
                recorder.start(ev)

            def on_end(self, ev):
                recorder.end(ev)

        return Listener()

    def result(self):
        rows = [dict(kernel=key, dispatchers=len(r["dispatchers"]), signatures=r["signatures"],
                     inclusive_s=r["inclusive"], self_s=r["self"], args=r["args"])
                for key, r in self.rows.items()]
        rows.sort(key=lambda r: -r["self_s"])
        return dict(rows=rows, total_compile_s=self.total)


def _child(what, out, workdir):
    t_start = time.perf_counter()
    from numba.core import event

    recorder = _Recorder()
    event.register("numba:compile", recorder.listener())
    result = {"what": what}
    if what == "scene":
        from basalseis.cli import DEMO_RECORD, DEMO_SCENE
        from basalseis.scenes.geometry import shear_cell
        from basalseis.scenes.simulation import simulate

        duration, max_blocks = DEMO_RECORD["quick"]
        cell = shear_cell(**DEMO_SCENE)
        t0 = time.perf_counter()
        ds = simulate(cell, duration=duration, sampling_rate=100e3, max_blocks=max_blocks,
                      rheology=True, progress=False)
        result["first_run_s"] = time.perf_counter() - t0
        result["samples"] = int(ds.sizes["time"])
        result["grains"] = int(cell.n_grains)
    else:
        from basalseis.cli import main

        main(["demo", "--quick", "-o", os.path.join(workdir, "demo")])
    import numba

    try:
        result["threading_layer"] = numba.threading_layer()
    except ValueError:  # no parallel kernel ran
        result["threading_layer"] = "not started"
    result["numba"] = numba.__version__
    result["child_s"] = time.perf_counter() - t_start
    result.update(recorder.result())
    with open(out, "w") as fh:
        json.dump(result, fh)


# --- parent -------------------------------------------------------------------
def measure(what, threads, nice=0):
    """Run one child on an empty cache; its result dict with wall time and load added."""
    work = tempfile.mkdtemp(prefix="basalseis-compile-")
    try:
        env = dict(os.environ)
        env["NUMBA_CACHE_DIR"] = os.path.join(work, "numba-cache")
        env["NUMBA_NUM_THREADS"] = str(threads)
        env["PYTHONPATH"] = ROOT + os.pathsep + env.get("PYTHONPATH", "")
        out = os.path.join(work, "result.json")
        before = _load()
        cpu0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        proc = subprocess.run([sys.executable, os.path.abspath(__file__), "--child", what,
                               "--child-out", out, "--child-work", work], env=env,
                              cwd=work, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                              text=True, preexec_fn=(lambda: os.nice(nice)) if nice else None)
        wall = time.perf_counter() - t0
        cpu1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu = (cpu1.ru_utime - cpu0.ru_utime) + (cpu1.ru_stime - cpu0.ru_stime)
        if proc.returncode != 0:
            sys.stderr.write(proc.stdout)
            raise SystemExit(f"compile_time: the {what} child failed (exit {proc.returncode})")
        with open(out) as fh:
            result = json.load(fh)
        result.update(wall_s=wall, cpu_s=cpu, threads=threads, nice=nice, load_before=before,
                      load_after=_load())
        return result
    finally:
        shutil.rmtree(work, ignore_errors=True)


def report(result, top):
    what = result["what"]
    title = ("the demo's quick scene (simulate, rheology=True)" if what == "scene"
             else "basalseis demo --quick")
    print(f"\n== {title}: NUMBA_NUM_THREADS={result['threads']}, empty NUMBA_CACHE_DIR, "
          f"threading layer {result['threading_layer']}, Numba {result['numba']}")
    print(f"   {_machine()}")
    print(f"   {result['load_before']} (before), {result['load_after']} (after)"
          + (f"; child at nice {result['nice']}" if result.get("nice") else ""))
    total = result["total_compile_s"]
    rows = result["rows"]
    print("\n| kernel | dispatchers | signatures | self s | share | inclusive s |")
    print("|---|---:|---:|---:|---:|---:|")
    for r in rows[:top] if top else rows:
        share = r["self_s"] / total if total > 0 else 0.0
        print(f"| {r['kernel'].removeprefix('basalseis.')} | {r['dispatchers']} | {r['signatures']} | "
              f"{r['self_s']:.1f} | {100 * share:.1f} % | {r['inclusive_s']:.1f} |")
    if top and len(rows) > top:
        rest = sum(r["self_s"] for r in rows[top:])
        print(f"| ({len(rows) - top} more) | | {sum(r['signatures'] for r in rows[top:])} | "
              f"{rest:.1f} | {100 * rest / total if total else 0:.1f} % | |")
    nsig = sum(r["signatures"] for r in rows)
    print(f"\n   total compile {total:.1f} s ({len(rows)} kernels, {nsig} signatures)")
    if what == "scene":
        print(f"   first run (simulate) {result['first_run_s']:.1f} s wall, "
              f"{result['grains']} grains, {result['samples']} samples")
    print(f"   child process {result['wall_s']:.1f} s wall, {result['cpu_s']:.1f} s CPU"
          + (" (= basalseis demo --quick end to end)" if what == "demo" else ""))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--what", choices=("scene", "demo", "both"), default="both",
                        help="the demo's quick scene alone, the whole demo --quick, or both "
                             "(default)")
    parser.add_argument("--threads", type=int, choices=(1, 2), default=2,
                        help="NUMBA_NUM_THREADS of the child (default 2, the project machine's "
                             "cores, as a fresh install runs)")
    parser.add_argument("--nice", type=int, default=0,
                        help="niceness of the child (negative needs root): on a machine shared "
                             "with busy processes, -10 gives the compiling child priority "
                             "(default 0)")
    parser.add_argument("--top", type=int, default=0, help="rows to print (default: all)")
    parser.add_argument("--json", help="write the results to this file")
    parser.add_argument("--child", help=argparse.SUPPRESS)
    parser.add_argument("--child-out", help=argparse.SUPPRESS)
    parser.add_argument("--child-work", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.child:
        _child(args.child, args.child_out, args.child_work)
        return
    whats = ("scene", "demo") if args.what == "both" else (args.what,)
    results = []
    for what in whats:
        result = measure(what, args.threads, args.nice)
        report(result, args.top)
        results.append(result)
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(dict(machine=_machine(), date=time.strftime("%Y-%m-%d"), results=results),
                      fh, indent=1)


if __name__ == "__main__":
    main()
