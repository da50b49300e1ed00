"""DEM throughput of basalseis' engine on settled beds, against LAMMPS GRANULAR.

Usage::

    python benchmarks/dem_throughput.py                 # 1k, 10k, 37k beds; 1 and 2 threads
    python benchmarks/dem_throughput.py --quick         # 1k bed, few steps (< 1 min once cached)
    python benchmarks/dem_throughput.py --sizes 37k --threads 1 --steps 2000 --no-lammps
    python benchmarks/dem_throughput.py --threading-layer omp --busy 1 --no-lammps

What is measured
----------------
* Beds (``benchmarks/_beds.py``): 5 mm grains (rho = 1050 kg/m^3) poured and
  settled on a frozen bumpy plate, periodic in x and z; 7 d x 7 d (1 000
  spheres), 21 d x 21 d (10 000) and 40 d x 40 d (36 700, the bed of
  ``shared/REFERENCES.md``), about 18-20 d deep.  Built once and cached
  (default ``/tmp/basalseis-bench``, ``--cache``).
* Engine settings: the seed material (kn = 2e8 d = 1e6 N/m, e = 0.6,
  mu = 0.53, kt = 2/5 kn, eta_t = 2/7 eta_n), dt = t_col/50, skin = 0.1 d.
* Throughput: particle-steps per second counting **all** particles, frozen
  plate included (as LAMMPS' "Loop time ... with N atoms" counts atoms);
  the free-grain-only rate is in the JSON output (``--json``).  Each
  configuration runs in a fresh subprocess (``NUMBA_NUM_THREADS`` = 1 or 2,
  ``OMP_NUM_THREADS=1``), first a tiny system to load/compile the Numba
  kernels, then ``--warmup`` untimed steps on the bed, then ``--repeat``
  timed ``System.run(steps=...)`` calls; the best repeat is reported.
* Memory: in the worker subprocess, after imports, compilation and loading
  the bed's arrays, the kernel's peak-RSS counter is reset (``echo 5 >
  /proc/self/clear_refs``) and the current VmRSS recorded; after the runs,
  (VmHWM - that baseline) / N is reported in bytes per particle.  It thus
  counts everything ``System`` allocates (state, per-thread force buffers,
  neighbour list and history, temporaries of rebuilds) and the bed's input
  copies made for ``add_particles``, not the input arrays themselves nor the
  copies this script makes for its sanity table (positions and kinetic energy
  between the warm-up and the timed runs: the peak is read before them, and the
  counter reset after them and after ``malloc_trim`` gave their freed pages back).
  If the reset is not permitted the baseline is VmHWM after loading (then a
  compilation peak may hide part of the run's memory; ``mem_hwm_reset`` in
  the JSON says which).
  LAMMPS' number is its own estimate ("Per MPI rank memory allocation", avg x
  ranks), which counts its arrays, ghost atoms and neighbour/history pages.
* LAMMPS (if ``lmp`` is found: ``pip install 'lammps[mpi]==2025.7.22.4.0'``):
  same bed, same velocities, no tangential history on either side at the
  start; ``benchmarks/lammps/in.bed`` (``gran/hooke/history`` with the same
  kn, kt, gamma_n = eta_n(m/2)/(m/2), gamma_t = (2/7) gamma_n, xmu, dampflag 1;
  same dt; plate in a group that is not integrated, ``fix freeze``, and
  ``neigh_modify exclude group plate plate``; neighbour skin 0.1 d, bin,
  ``delay 0 every 1 check yes``), on 1 and 2 MPI ranks (mpirun from the
  venv).  Rate = atoms x steps / "Loop time", best of the timed runs.  The
  ratio column is basalseis / LAMMPS at equal thread / rank count.

Known model differences (they do not matter for throughput): LAMMPS' damping
is per unit mass, so a grain-on-plate contact (m* = m) gets eta_n = m gamma_n =
sqrt(2) x basalseis' c_e sqrt(m kn); basalseis' dashpots use velocities
predicted at t + dt and it corrects the impulse at contact onset/end
(``basalseis.dem.contact``), LAMMPS uses the half-step velocities.

Threading layer: where the ``tbb`` package is installed (``pip install`` brings
it on Linux x86_64) basalseis runs Numba's TBB layer, whose workers spin briefly
and then sleep, and systems under 1 000 particles run on one thread.
``--threading-layer omp`` runs the OpenMP layer instead, and ``--busy N``
keeps N busy-looping processes running beside basalseis (a shared machine).
The beds are dry, so the steps between list builds run in one parallel region
(``System.one_region``, ``basalseis.dem.engine.step_block``); ``--two-regions``
times the loop that opens two regions per step instead (its lines then say
"two regions per step", and ``one_region`` in the JSON).

Thread wake-up on OpenMP: basalseis' OpenMP workers sleep between parallel
regions (``OMP_WAIT_POLICY=PASSIVE``, set by ``basalseis._numba``; with
``--two-regions`` there are two per step, otherwise one per run of steps
between list builds), and systems under 5 000 particles run on one thread.
``--spin 10000`` runs the workers with the opt-in bounded spin instead
(``GOMP_SPINCOUNT=10000``, policy unset; systems from 500 particles then use
both threads; it implies ``--threading-layer omp``): faster on 2 free cores,
much slower when another process holds a core (``basalseis._numba``;
benchmarks/README.md, "OpenMP wait policy").  ``--omp-wait-policy
active`` spins without bound.

CPU contention: the machine may be shared.  Numba's OpenMP threads and
MPICH's busy-polling ranks slow down by large factors when another process
takes a core (basalseis on 2 threads sharing one core with another process
was measured 70x slower on a settled bed and ~500x during a pour, with several
parallel regions per step: a descheduled thread stalls each barrier).  So before each configuration the
driver waits (``--wait-idle`` s at most) until as many CPUs are idle as it
will use (``/proc/stat``); each timed run records CPU time / wall time and
the kernel's CPU pressure (``/proc/pressure/cpu``, "some" stall fraction); a
configuration whose best run saw more than ``--max-stall`` (10 %) is retried
(``--retries``) and flagged with ``*`` in the table if it stays contended.
The engine's own thread wake-ups show as ~7 % stall on the 1k bed with 2
threads on an idle machine; another process holding a core shows as 25-50 %.
Each run also records the host's steal time (``/proc/stat``: the share of the
machine's CPU time the hypervisor gave to other guests), printed beside each
figure.  Neither shows a physical core or memory bandwidth shared with another
guest, which on the project machine has made the same run 1.5-3x slower from
one minute to the next: compare only figures of one call, and repeat it.
"""
import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

import _beds  # noqa: E402

LAMMPS_INPUT = os.path.join(HERE, "lammps", "in.bed")
TARGET_PSTEPS = 4.0e7   # particle-steps per timed repeat (default --steps)


# ----------------------------------------------------------------------------
# small helpers (used in both the driver and the workers)
# ----------------------------------------------------------------------------
def _status_kb(key):
    with open("/proc/self/status") as fh:
        for line in fh:
            if line.startswith(key + ":"):
                return int(line.split()[1])
    return -1


def _psi_some_us():
    """Total 'some' CPU stall time [us] from /proc/pressure/cpu, or None."""
    try:
        with open("/proc/pressure/cpu") as fh:
            for line in fh:
                if line.startswith("some"):
                    return int(line.split("total=")[1])
    except OSError:
        return None
    return None


def _stat_jiffies():
    """(steal, total) CPU time of the whole machine [jiffies] from /proc/stat, or None.

    Steal is time the hypervisor gave this machine's virtual CPUs to someone else; the
    project machine's host has shown 30-100 %.  It does not show a shared physical core
    or memory bandwidth, which also slow a run down (see benchmarks/README.md)."""
    try:
        with open("/proc/stat") as fh:
            fields = fh.readline().split()
    except OSError:
        return None
    if not fields or fields[0] != "cpu" or len(fields) < 9:
        return None
    values = [int(v) for v in fields[1:]]
    return values[7], sum(values[:8])


def _steal(before, after):
    """Steal fraction of the machine's CPU time between two :func:`_stat_jiffies`."""
    if before is None or after is None or after[1] <= before[1]:
        return None
    return (after[0] - before[0]) / (after[1] - before[1])


def _cpu_s():
    t = os.times()
    return t.user + t.system


def idle_cores(interval=1.0):
    """CPUs' worth of idle time over ``interval`` seconds (from /proc/stat)."""
    def sample():
        with open("/proc/stat") as fh:
            vals = [int(v) for v in fh.readline().split()[1:]]
        return vals[3] + vals[4], sum(vals[:8])
    i0, t0 = sample()
    time.sleep(interval)
    i1, t1 = sample()
    return (os.cpu_count() or 1) * (i1 - i0) / max(1, t1 - t0)


def wait_for_idle(ncores, max_wait, label):
    """Wait (up to ``max_wait`` s) until ``ncores`` CPUs are idle; returns idle cores seen."""
    t0 = time.perf_counter()
    idle = idle_cores()
    warned = False
    while idle < ncores - 0.15 and time.perf_counter() - t0 < max_wait:
        if not warned:
            print(f"    {label}: only {idle:.2f} of {ncores} CPUs idle (another process is "
                  f"running); waiting up to {max_wait:.0f} s", flush=True)
            warned = True
        time.sleep(2.0)
        idle = idle_cores()
    if warned:
        print(f"    {label}: {idle:.2f} CPUs idle after {time.perf_counter() - t0:.0f} s",
              flush=True)
    return idle


def default_steps(n):
    return int(max(500, min(50000, round(TARGET_PSTEPS / n, -2))))


# ----------------------------------------------------------------------------
# worker: time basalseis on one bed with the current NUMBA_NUM_THREADS
# ----------------------------------------------------------------------------
def _release_freed_heap():
    """Give the pages freed so far back to the system (glibc ``malloc_trim``), so that
    this script's own temporaries do not stay in the resident size it reports;
    nothing where glibc is absent."""
    try:
        import ctypes

        ctypes.CDLL("libc.so.6").malloc_trim(0)
    except (OSError, AttributeError):
        pass


def worker_basalseis(bed_path, steps, warmup, repeat, two_regions=False):
    import numpy as np

    import basalseis
    import numba
    from basalseis.dem import System
    from basalseis.dem.packing import bumpy_plate

    d = _beds.DIAMETER
    mat = basalseis.Material(d, _beds.DENSITY)

    # 1. load (or compile) every kernel on a tiny system of the same kind
    tiny = System(box=(4 * d, 6 * d, 4 * d), periodic=(True, False, True), material=mat)
    plate = bumpy_plate(4 * d, 4 * d, d, seed=0)
    tiny.add_particles(plate, d / 2, fixed=True)
    grains = plate + np.array([0.0, 1.6 * d, 0.0])
    tiny.add_particles(grains, d / 2, velocity=(0.0, -0.1, 0.0))
    t0 = time.perf_counter()
    tiny.run(steps=200)
    tiny.kinetic_energy()
    compile_s = time.perf_counter() - t0
    del tiny

    # 2. the bed's arrays, then reset the peak-RSS counter
    with np.load(bed_path) as z:
        bed = {k: z[k] for k in z.files}
    fixed = bed["fixed"]
    try:
        with open("/proc/self/clear_refs", "w") as fh:
            fh.write("5")
        hwm_reset = True
    except OSError:
        hwm_reset = False
    base_kb = _status_kb("VmRSS") if hwm_reset else _status_kb("VmHWM")

    sim = _beds.bed_system(bed, mat)
    sim.one_region = sim.one_region and not two_regions
    free = ~fixed
    n = sim.n_particles
    n_free = int(free.sum())
    mgd = mat.mass * 9.81 * d

    def state():
        x = sim.positions
        return dict(step=sim.step, ke_mgd=sim.kinetic_energy() / (n_free * mgd),
                    ycm_d=float(x[~sim.fixed, 1].mean() / d), rebuilds=sim.rebuilds)

    t0 = time.perf_counter()
    sim.run(steps=warmup)
    warm_s = time.perf_counter() - t0
    # the sanity state's copies (positions, kinetic energy) are this script's, not
    # the run's: the peak is read before them, and reset again after them
    hwm_setup_kb = _status_kb("VmHWM")
    start_state = state()
    _release_freed_heap()
    if hwm_reset:
        with open("/proc/self/clear_refs", "w") as fh:
            fh.write("5")
    runs = []
    for _ in range(repeat):
        r0 = sim.rebuilds
        psi0, cpu0, t0 = _psi_some_us(), _cpu_s(), time.perf_counter()
        jiffies0 = _stat_jiffies()
        sim.run(steps=steps)
        wall = time.perf_counter() - t0
        cpu = _cpu_s() - cpu0
        psi1 = _psi_some_us()
        runs.append(dict(
            wall_s=wall, psteps_per_s=n * steps / wall, cpu_per_wall=cpu / wall,
            steal=_steal(jiffies0, _stat_jiffies()),
            stall=None if psi0 is None else (psi1 - psi0) * 1e-6 / wall,
            rebuilds=sim.rebuilds - r0))
    hwm_kb = max(hwm_setup_kb, _status_kb("VmHWM"))
    rss_kb = _status_kb("VmRSS")
    end_state = state()
    best = max(runs, key=lambda r: r["psteps_per_s"])
    return dict(
        code="basalseis", n=n, n_free=n_free, threads=numba.get_num_threads(),
        threading_layer=numba.threading_layer(), one_region=bool(sim.one_region), dt=sim.dt,
        steps=steps, warmup=warmup, repeat=repeat, compile_s=compile_s, warmup_s=warm_s,
        runs=runs, best=best,
        psteps_per_s=best["psteps_per_s"], free_psteps_per_s=best["psteps_per_s"] * n_free / n,
        mem_bytes_per_particle=(hwm_kb - base_kb) * 1024.0 / n,
        mem_rss_after_bytes_per_particle=(rss_kb - base_kb) * 1024.0 / n,
        mem_hwm_reset=hwm_reset, start=start_state, end=end_state,
        basalseis_version=getattr(basalseis, "__version__", "?"))


# ----------------------------------------------------------------------------
# LAMMPS
# ----------------------------------------------------------------------------
def find_lammps(lmp=None, mpirun=None):
    """(lmp binary, mpirun or None, env) or (None, None, None)."""
    env = dict(os.environ)
    if lmp is None:
        try:
            import lammps  # noqa: F401
            cand = os.path.join(os.path.dirname(lammps.__file__), "lmp")
            lmp = cand if os.path.exists(cand) else None
        except ImportError:
            lmp = shutil.which("lmp")
    if lmp is None:
        return None, None, None
    venv_lib = os.path.join(sys.prefix, "lib")
    env["LD_LIBRARY_PATH"] = venv_lib + (":" + env["LD_LIBRARY_PATH"]
                                         if env.get("LD_LIBRARY_PATH") else "")
    env["OMP_NUM_THREADS"] = "1"
    if mpirun is None:
        cand = os.path.join(sys.prefix, "bin", "mpirun")
        mpirun = cand if os.path.exists(cand) else None
    return lmp, mpirun, env


def lammps_params(mat):
    """Contact constants for gran/hooke/history from a basalseis Material."""
    m_eff = mat.effective_mass                 # identical pair, m/2
    gamma_n = mat.eta_n(m_eff) / m_eff         # LAMMPS: damping per unit m*
    return dict(kn=mat.kn, kt=mat.kt, gn=gamma_n, gt=mat.etat_ratio * gamma_n,
                mu=mat.friction, dt=mat.timestep(50), skin=0.1 * mat.diameter)


def write_lammps_data(bed, path):
    import numpy as np
    x, v, w = bed["positions"], bed["velocities"], bed["omegas"]
    r, fixed, box = bed["radius"], bed["fixed"], bed["box"]
    n = len(x)
    types = np.where(fixed, 1, 2)
    with open(path, "w") as fh:
        fh.write(f"basalseis settled bed ({n} spheres)\n\n{n} atoms\n2 atom types\n\n")
        for a, name in enumerate("xyz"):
            fh.write(f"0.0 {box[a]:.17g} {name}lo {name}hi\n")
        fh.write("\nAtoms # sphere\n\n")
        for i in range(n):
            fh.write(f"{i + 1} {types[i]} {2 * r[i]:.17g} {_beds.DENSITY:.17g} "
                     f"{x[i, 0]:.17g} {x[i, 1]:.17g} {x[i, 2]:.17g}\n")
        fh.write("\nVelocities\n\n")
        for i in range(n):
            fh.write(f"{i + 1} {v[i, 0]:.17g} {v[i, 1]:.17g} {v[i, 2]:.17g} "
                     f"{w[i, 0]:.17g} {w[i, 1]:.17g} {w[i, 2]:.17g}\n")


_LOOP = re.compile(r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms")
_CPU = re.compile(r"([0-9.]+)% CPU use with (\d+) MPI tasks")
_MEM = re.compile(r"Per MPI rank memory allocation \(min/avg/max\) = ([0-9.eE+-]+) \| "
                  r"([0-9.eE+-]+) \| ([0-9.eE+-]+) Mbytes")
_NBUILD = re.compile(r"Neighbor list builds = (\d+)")
_DANGER = re.compile(r"Dangerous builds = (\d+)")


def parse_lammps_log(text):
    """Per-run loop times, CPU use, neighbour builds and first/last thermo rows."""
    runs = []
    blocks = text.split("Per MPI rank memory allocation")
    mem = [float(m.group(2)) for m in _MEM.finditer(text)]
    for block in blocks[1:]:
        loop = _LOOP.search(block)
        if not loop:
            continue
        thermo = []
        lines = block.splitlines()
        for k, line in enumerate(lines):
            if line.split()[:2] == ["Step", "Atoms"]:
                for row in lines[k + 1:]:
                    if row.startswith("Loop time"):
                        break
                    thermo.append([float(t) for t in row.split()])
                break
        cpu = _CPU.search(block)
        nb = _NBUILD.search(block)
        dg = _DANGER.search(block)
        runs.append(dict(
            loop_s=float(loop.group(1)), procs=int(loop.group(2)), steps=int(loop.group(3)),
            atoms=int(loop.group(4)), cpu_pct=float(cpu.group(1)) if cpu else None,
            neigh_builds=int(nb.group(1)) if nb else None,
            dangerous=int(dg.group(1)) if dg else None,
            thermo_first=thermo[0] if thermo else None,
            thermo_last=thermo[-1] if thermo else None))
    return runs, mem


def run_lammps(bed, data_path, ranks, steps, warmup, repeat, lmp, mpirun, env, timeout,
               workdir):
    import basalseis
    mat = basalseis.Material(_beds.DIAMETER, _beds.DENSITY)
    p = lammps_params(mat)
    log = os.path.join(workdir, f"log.{os.path.basename(data_path)}.np{ranks}")
    args = [lmp, "-in", LAMMPS_INPUT, "-log", log, "-screen", "none",
            "-var", "data", data_path]
    for k in ("kn", "kt", "gn", "gt", "mu", "dt", "skin"):
        args += ["-var", k, f"{p[k]:.17g}"]
    args += ["-var", "warmup", str(warmup), "-var", "steps", str(steps),
             "-var", "repeat", str(repeat)]
    if ranks > 1:
        args = [mpirun, "-np", str(ranks)] + args
    psi0, t0, jiffies0 = _psi_some_us(), time.perf_counter(), _stat_jiffies()
    proc = subprocess.run(args, env=env, cwd=workdir, capture_output=True, text=True,
                          timeout=timeout)
    wall = time.perf_counter() - t0
    psi1 = _psi_some_us()
    steal = _steal(jiffies0, _stat_jiffies())
    text = open(log).read() if os.path.exists(log) else ""
    if proc.returncode != 0:
        tail = (text[-2000:] or proc.stdout[-2000:]) + proc.stderr[-2000:]
        raise RuntimeError(f"LAMMPS failed (rc {proc.returncode}):\n{tail}")
    runs, mem = parse_lammps_log(text)
    if len(runs) != repeat + 1:
        raise RuntimeError(f"expected {repeat + 1} runs in {log}, found {len(runs)}")
    n = runs[0]["atoms"]
    n_free = int((~bed["fixed"]).sum())
    mgd = mat.mass * 9.81 * _beds.DIAMETER
    timed = runs[1:]
    for r in timed:
        r["psteps_per_s"] = r["atoms"] * r["steps"] / r["loop_s"]
    best = max(timed, key=lambda r: r["psteps_per_s"])

    def state(row):
        # Step Atoms KE_trans(grains) KE_rot(grains) ycm
        return dict(step=int(row[0]), ke_mgd=(row[2] + row[3]) / (n_free * mgd),
                    ycm_d=row[4] / _beds.DIAMETER)

    return dict(
        code="lammps", n=n, ranks=ranks, steps=steps, warmup=warmup, repeat=repeat,
        params=p, runs=timed, best=best, psteps_per_s=best["psteps_per_s"],
        free_psteps_per_s=best["psteps_per_s"] * n_free / n,
        mem_bytes_per_particle=(mem[-1] * ranks * 2**20 / n) if mem else None,
        wall_s=wall, stall=None if psi0 is None else (psi1 - psi0) * 1e-6 / wall,
        steal=steal, start=state(timed[0]["thermo_first"]), end=state(timed[-1]["thermo_last"]),
        log=log, cmd=" ".join(args))


# ----------------------------------------------------------------------------
# driver
# ----------------------------------------------------------------------------
def run_basalseis(bed_path, threads, steps, warmup, repeat, timeout, wait_policy=None, spin=None,
                  layer=None, two_regions=False):
    env = dict(os.environ)
    env["NUMBA_NUM_THREADS"] = str(threads)
    env["OMP_NUM_THREADS"] = "1"
    if layer:
        env["NUMBA_THREADING_LAYER"] = layer
    if wait_policy:
        env["OMP_WAIT_POLICY"] = wait_policy
    if spin:
        env["GOMP_SPINCOUNT"] = str(spin)
        env.pop("OMP_WAIT_POLICY", None)
    cmd = [sys.executable, os.path.abspath(__file__), "--worker", bed_path,
           "--steps", str(steps), "--warmup", str(warmup), "--repeat", str(repeat)]
    if two_regions:
        cmd.append("--two-regions")
    proc = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=timeout)
    if proc.returncode != 0:
        raise RuntimeError(f"basalseis worker failed (rc {proc.returncode}):\n"
                           f"{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def _stall(res):
    s = res["best"].get("stall") if res["code"] == "basalseis" else res.get("stall")
    return 0.0 if s is None else s


def _with_retries(fn, retries, max_stall, label, ncores, max_wait):
    idle = wait_for_idle(ncores, max_wait, label)
    res = fn()
    res["idle_cores_before"] = idle
    for k in range(retries):
        if _stall(res) <= max_stall:
            break
        print(f"    {label}: CPU stall {_stall(res):.0%} > {max_stall:.0%}, retrying",
              flush=True)
        wait_for_idle(ncores, max_wait, label)
        again = fn()
        if again["psteps_per_s"] > res["psteps_per_s"]:
            res = again
    res["contended"] = _stall(res) > max_stall
    return res


def _fmt(x, spec):
    return "n/a" if x is None else format(x, spec)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sizes", default="1k,10k,37k",
                    help=f"comma-separated beds among {', '.join(_beds.BEDS)}")
    ap.add_argument("--threads", default="1,2", help="Numba threads / MPI ranks")
    ap.add_argument("--steps", type=int, default=None,
                    help=f"steps per timed repeat (default ~{TARGET_PSTEPS:.0e}/N)")
    ap.add_argument("--warmup", type=int, default=None,
                    help="untimed steps before timing (default max(300, steps/10))")
    ap.add_argument("--repeat", type=int, default=3, help="timed repeats (best is kept)")
    ap.add_argument("--quick", action="store_true",
                    help="1k bed only, 2000 steps, 1 repeat, no retries (about 10 s once the "
                         "bed is cached; building it takes ~40 s more)")
    ap.add_argument("--cache", default=_beds.DEFAULT_CACHE, help="bed cache directory")
    ap.add_argument("--no-lammps", action="store_true")
    ap.add_argument("--lmp", default=None, help="LAMMPS binary (default: the pip package's)")
    ap.add_argument("--mpirun", default=None)
    ap.add_argument("--max-stall", type=float, default=0.10,
                    help="CPU-pressure stall fraction above which a run counts as contended")
    ap.add_argument("--retries", type=int, default=1)
    ap.add_argument("--wait-idle", type=float, default=90.0,
                    help="before each configuration, wait up to this long [s] for as many "
                         "idle CPUs as it uses")
    ap.add_argument("--timeout", type=float, default=600.0, help="per subprocess [s]")
    ap.add_argument("--omp-wait-policy", choices=["active", "passive"], default=None,
                    help="set OMP_WAIT_POLICY for the basalseis workers (default: unset). "
                         "'active' helps small beds on an idle machine and hurts badly when "
                         "another process holds a core")
    ap.add_argument("--spin", type=int, default=None, metavar="N",
                    help="set GOMP_SPINCOUNT=N (policy unset) for the basalseis workers: the opt-in "
                         "bounded spin of basalseis._numba (10000 there)")
    ap.add_argument("--threading-layer", choices=["omp", "tbb"], default=None,
                    help="Numba threading layer of the basalseis runs (default: Numba's choice, "
                         "tbb when the tbb package is installed)")
    ap.add_argument("--busy", type=int, default=0, metavar="N",
                    help="keep N busy-looping processes running while basalseis runs (a shared "
                         "machine); the idle-CPU wait is then skipped")
    ap.add_argument("--json", default=None, help="write all results to this file")
    ap.add_argument("--two-regions", action="store_true",
                    help="open two parallel regions per step (System.one_region = False), "
                         "as submerged scenes do")
    ap.add_argument("--worker", default=None, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if (args.spin or args.omp_wait_policy) and args.threading_layer is None:
        args.threading_layer = "omp"  # OpenMP settings measure nothing on TBB

    if args.worker:
        res = worker_basalseis(args.worker, args.steps, args.warmup, args.repeat,
                               args.two_regions)
        print(json.dumps(res))
        return 0

    if args.quick:
        sizes = ["1k"]
        args.repeat = 1
        args.retries = 0
        args.wait_idle = min(args.wait_idle, 5.0)
        if args.steps is None:
            args.steps = 2000
        if args.warmup is None:
            args.warmup = 200
    else:
        sizes = [s.strip() for s in args.sizes.split(",") if s.strip()]
    for s in sizes:
        if s not in _beds.BEDS:
            ap.error(f"unknown bed {s!r}; choose from {', '.join(_beds.BEDS)}")
    threads = [int(t) for t in args.threads.split(",")]

    lmp, mpirun, lenv = (None, None, None) if args.no_lammps else find_lammps(args.lmp,
                                                                                args.mpirun)
    if not args.no_lammps and lmp is None:
        print("LAMMPS not found: basalseis only", flush=True)
    t_start = time.perf_counter()
    print(f"# DEM throughput  (host {os.uname().nodename}, {os.cpu_count()} CPUs, "
          f"load {os.getloadavg()[0]:.2f}, OMP_WAIT_POLICY="
          f"{args.omp_wait_policy or os.environ.get('OMP_WAIT_POLICY', 'unset')}"
          f"{f', GOMP_SPINCOUNT={args.spin}' if args.spin else ''})", flush=True)
    results = []
    os.makedirs(args.cache, exist_ok=True)
    workdir = tempfile.mkdtemp(prefix="lammps-", dir=args.cache)
    for name in sizes:
        bed = _beds.load_bed(name, args.cache)
        n = len(bed["positions"])
        steps = args.steps or default_steps(n)
        warmup = args.warmup if args.warmup is not None else max(300, steps // 10)
        meta = bed["meta"]
        print(f"bed {name}: N={n} ({meta['n_plate']} frozen), {meta['side']} d x "
              f"{meta['side']} d, depth {meta['surface_d']:.1f} d, phi={meta['phi']:.3f}, "
              f"KE={meta['stiff_ke_mgd']:.1e} m g d/grain; {steps} steps x {args.repeat}",
              flush=True)
        data_path = None
        if lmp:
            data_path = os.path.join(workdir, f"bed_{name}.data")
            write_lammps_data(bed, data_path)
        for t in threads:
            row = dict(bed=name, n=n, threads=t, steps=steps)
            try:
                hogs = [subprocess.Popen([sys.executable, "-c", "while True: pass"])
                        for _ in range(args.busy)]
                try:
                    row["basalseis"] = _with_retries(
                        lambda: run_basalseis(bed["path"], t, steps, warmup, args.repeat,
                                              args.timeout, args.omp_wait_policy, args.spin,
                                              args.threading_layer, args.two_regions),
                        0 if args.busy else args.retries, args.max_stall,
                        f"basalseis {name} x{t}", t, 0.0 if args.busy else args.wait_idle)
                finally:
                    for hog in hogs:
                        hog.kill()
                        hog.wait()
                b = row["basalseis"]
                print(f"  basalseis {t} thr ({b['threading_layer']}"
                      f"{'' if b['one_region'] else ', two regions per step'}"
                      f"{f', {args.busy} busy' if args.busy else ''}): "
                      f"{b['psteps_per_s'] / 1e6:7.2f} Mpart-steps/s  "
                      f"{b['mem_bytes_per_particle']:6.0f} B/particle  "
                      f"(cpu/wall {b['best']['cpu_per_wall']:.2f}, stall "
                      f"{_fmt(b['best']['stall'], '.0%')}, steal "
                      f"{_fmt(b['best']['steal'], '.0%')}, rebuilds {b['best']['rebuilds']})",
                      flush=True)
            except (RuntimeError, subprocess.TimeoutExpired) as exc:
                row["basalseis_error"] = str(exc)
                print(f"  basalseis {t} thr failed: {str(exc)[-600:]}", flush=True)
            if lmp and (t == 1 or mpirun):
                try:
                    row["lammps"] = _with_retries(
                        lambda: run_lammps(bed, data_path, t, steps, warmup, args.repeat,
                                           lmp, mpirun, lenv, args.timeout, workdir),
                        args.retries, args.max_stall, f"lammps {name} np{t}", t,
                        args.wait_idle)
                    lm = row["lammps"]
                    print(f"  LAMMPS   {t} rank: {lm['psteps_per_s'] / 1e6:7.2f} "
                          f"Mpart-steps/s  {_fmt(lm['mem_bytes_per_particle'], '6.0f')} "
                          f"B/particle  (cpu {lm['best']['cpu_pct']}%, stall "
                          f"{_fmt(lm['stall'], '.0%')}, steal {_fmt(lm['steal'], '.0%')}, "
                          f"neigh builds "
                          f"{lm['best']['neigh_builds']})", flush=True)
                except (RuntimeError, subprocess.TimeoutExpired) as exc:
                    print(f"  LAMMPS {t} rank failed: {exc}", flush=True)
            results.append(row)

    # --- tables ---------------------------------------------------------------
    print()
    print("| bed | N | threads | basalseis Mpart-steps/s | memory B/particle | "
          "LAMMPS Mpart-steps/s | LAMMPS B/particle | ratio basalseis/LAMMPS |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|")
    for r in results:
        b, lm = r.get("basalseis"), r.get("lammps")
        star_b = "*" if b and b.get("contended") else ""
        star_l = "*" if lm and lm.get("contended") else ""
        ratio = b["psteps_per_s"] / lm["psteps_per_s"] if (lm and b) else None
        bs = f"{b['psteps_per_s'] / 1e6:.2f}{star_b}" if b else "error"
        bm = f"{b['mem_bytes_per_particle']:.0f}" if b else "n/a"
        print(f"| {r['bed']} | {r['n']} | {r['threads']} | {bs} | {bm} | "
              f"{(_fmt(lm['psteps_per_s'] / 1e6, '.2f') + star_l) if lm else 'n/a'} | "
              f"{_fmt(lm['mem_bytes_per_particle'], '.0f') if lm else 'n/a'} | "
              f"{_fmt(ratio, '.2f')} |")
    print()
    print("Particle-steps count all particles (frozen plate included). basalseis memory: "
          "(VmHWM - VmRSS before System) / N in the worker; LAMMPS memory: its own "
          "per-rank estimate x ranks / N. '*' = CPU contended (stall > "
          f"{args.max_stall:.0%}).")
    print()
    print("Sanity (per free grain, over the timed runs): KE in m g d, centre-of-mass height "
          "change in d, neighbour rebuilds")
    print("| bed | threads | code | KE start | KE end | d(ycm)/d | rebuilds | "
          "cpu/wall (or %CPU) | stall | steal |")
    print("|---|---:|---|---:|---:|---:|---:|---:|---:|---:|")
    for r in results:
        b = r.get("basalseis")
        reb = b["end"]["rebuilds"] - b["start"]["rebuilds"] if b else 0
        if b:
            print(f"| {r['bed']} | {r['threads']} | basalseis | {b['start']['ke_mgd']:.2e} | "
                  f"{b['end']['ke_mgd']:.2e} | {b['end']['ycm_d'] - b['start']['ycm_d']:+.2e} | "
                  f"{reb} | {b['best']['cpu_per_wall']:.2f} | "
                  f"{_fmt(b['best']['stall'], '.0%')} | {_fmt(b['best']['steal'], '.0%')} |")
        lm = r.get("lammps")
        if lm:
            nb = sum(x["neigh_builds"] or 0 for x in lm["runs"])
            print(f"| {r['bed']} | {r['threads']} | LAMMPS | {lm['start']['ke_mgd']:.2e} | "
                  f"{lm['end']['ke_mgd']:.2e} | "
                  f"{lm['end']['ycm_d'] - lm['start']['ycm_d']:+.2e} | {nb} | "
                  f"{lm['best']['cpu_pct']}% | {_fmt(lm['stall'], '.0%')} | "
                  f"{_fmt(lm['steal'], '.0%')} |")
    print()
    print(f"total wall time {time.perf_counter() - t_start:.0f} s; LAMMPS logs in {workdir}")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(dict(args=vars(args), results=results), fh, indent=1, default=str)
    return 0


if __name__ == "__main__":
    sys.exit(main())
