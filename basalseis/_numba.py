"""Numba compilation flags, in one place.

**Stale caches.** Numba's ``cache=True`` checks a cached kernel against
its own source file only.  A kernel that calls a kernel of another module
(``engine.advance`` inlines the ``plates`` and ``contact`` kernels) keeps
the old callee's code after the callee's file changes, and silently runs
it.  With an editable install (``pip install -e``, the README's
Quickstart), a ``git pull`` can do this.  So at
import :func:`clear_stale_caches` hashes every basalseis source that
compiles kernels (this file and its flags included) and, when the
hash differs from the one stamped in ``basalseis/__pycache__``, deletes the
package's cached kernels (``*.nbi``/``*.nbc``), which then compile afresh
(one to two minutes).  With ``NUMBA_CACHE_DIR`` set the caches live elsewhere
and are not touched: clear them yourself after an upgrade.

``fastmath`` allows reassociation and contraction (fused multiply-add) but not
``nnan``/``ninf``: the blow-up checks rely on ``abs(total) < inf`` being false
for a NaN or an infinity (reassociation folds ``total - total`` to 0, so that
test would not do).
"""
import collections
import contextlib
import os

# Threading layer: how a worker waits between parallel regions.  The engine
# opens one parallel region per run of steps between list builds in dry scenes
# (``engine.step_block``, whose workers wait by their own spin and
# ``sched_yield``) and two per time step otherwise (submerged scenes,
# ``System.one_region = False``), so the wait between regions matters.
#
# * Intel TBB (the default where the ``tbb`` package is installed, as
#   ``pip install`` does on Linux x86_64; loaded by :func:`_load_tbb`): its workers
#   spin briefly, then yield and sleep, so it is about as fast as OpenMP's spin
#   on free cores and close to sleeping OpenMP workers beside a busy process.
# * OpenMP (when TBB is missing or NUMBA_THREADING_LAYER=omp): a worker that
#   sleeps at once (OMP_WAIT_POLICY=PASSIVE, the default set below) costs a
#   futex wake-up at every region; a short spin (GOMP_SPINCOUNT=10000, policy
#   unset) is faster on free cores, but spinning workers stall each barrier
#   while the thread they wait for is descheduled, which on shared cores is
#   many times slower than one thread.
#
# Measurements: benchmarks/README.md ("Threading layer", "OpenMP wait
# policy"); how to choose: docs/engine.md ("Threads").
#
# Small systems run on one thread (``basalseis.dem.system``: under 1 000
# particles with TBB, under 5 000 with sleeping OpenMP workers, under 500 with
# the spin).  To use the spin on a machine you have to yourself, set
# NUMBA_THREADING_LAYER=omp (where tbb is installed) and GOMP_SPINCOUNT=10000
# before importing basalseis: the policy is then left unset (bounded spin).
# An OMP_WAIT_POLICY you set is kept.  (Read when libgomp starts, i.e. at the
# first parallel kernel call, so this must run before it.)
def _spins():
    """Whether the user chose the bounded spin: GOMP_SPINCOUNT > 0, no policy."""
    try:
        count = int(os.environ.get("GOMP_SPINCOUNT", "0"))
    except ValueError:
        count = 1  # libgomp also takes suffixed counts such as "10k"
    return count > 0 and "OMP_WAIT_POLICY" not in os.environ


if "GOMP_SPINCOUNT" not in os.environ:
    os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

import ctypes  # noqa: E402
import hashlib  # noqa: E402
import sys  # noqa: E402
from pathlib import Path  # noqa: E402

#: File name of Intel TBB's library, per platform (the ``tbb`` package on PyPI).
_TBB_LIBRARY = {"linux": "libtbb.so.12", "win32": "tbb12.dll", "darwin": "libtbb.12.dylib"}


def _load_tbb():
    """Load Intel TBB so that Numba's ``tbb`` threading layer can start; its path or None.

    Numba tries the threading layers tbb, omp, workqueue in that order, but
    finds TBB's library only on the dynamic loader's path, and pip installs
    it in the environment's ``lib/``, which is not on that path.  Loading it
    here first (``RTLD_GLOBAL``) lets Numba's ``tbbpool`` link against it.
    Nothing is loaded when ``NUMBA_THREADING_LAYER`` names another layer or
    the ``tbb`` package is missing (then OpenMP runs).  Why TBB:
    docs/engine.md ("Threads") and benchmarks/README.md ("Threading layer").
    """
    if os.environ.get("NUMBA_THREADING_LAYER", "default").lower() in ("omp", "workqueue"):
        return None
    name = _TBB_LIBRARY.get(sys.platform)
    if name is None:
        return None
    candidates = []
    try:
        from importlib import metadata

        candidates += [f.locate() for f in metadata.files("tbb") or () if f.name == name]
    except Exception:  # noqa: BLE001 (not installed, or metadata without a file list)
        pass
    candidates.append(Path(sys.prefix) / "lib" / name)
    for path in candidates:
        if os.path.exists(path):
            try:
                library = ctypes.CDLL(os.fspath(path), mode=getattr(ctypes, "RTLD_GLOBAL", 0))
                version = library.TBB_runtime_interface_version
            except (OSError, AttributeError):
                continue
            version.argtypes, version.restype = [], ctypes.c_int
            if version() < 12060:  # Numba's own bound: TBB 2021 update 6
                return None
            try:  # Numba's TBB layer links against the library just loaded
                from numba.np.ufunc import tbbpool  # noqa: F401
            except ImportError:
                return None
            return os.path.normpath(path)
    return None


#: Path of the TBB library loaded for Numba's tbb threading layer, or None.
#: Which layer Numba runs is only known once it has started
#: (``numba.threading_layer()``; ``basalseis.dem.system`` asks it): a
#: configuration other than ``NUMBA_THREADING_LAYER`` (Numba's config file,
#: ``numba.config``, the layer priority) can still choose OpenMP.
TBB = _load_tbb()
#: True when the user chose the OpenMP spin (see above); it counts only where
#: Numba runs OpenMP.  The threading layer and this setting move the one-thread
#: threshold (``basalseis.dem.system``), so a checkpoint resumes bit for bit
#: only under the same ones.
SPIN = _spins()

import numba  # noqa: E402
import numba.extending  # noqa: E402

#: LLVM fast-math flags of every kernel, as a dict (not a set): Numba pickles a
#: closure kernel's options into its cache key (:func:`stable_uuid`), and a set of
#: strings pickles in an order that changes from process to process.
FASTMATH = {"nsz": True, "arcp": True, "contract": True, "afn": True, "reassoc": True}

#: The package directory whose ``__pycache__`` folders hold the cached kernels.
PACKAGE = Path(__file__).resolve().parent
#: File in ``PACKAGE/__pycache__`` holding the hash the cached kernels were compiled from.
STAMP = "numba_sources.sha256"


def kernel_sources(package=PACKAGE):
    """The package's source files that compile Numba kernels (they import this module).

    Hidden files (editor locks such as ``.#engine.py``) and files that cannot
    be read are skipped.
    """
    found = []
    for path in sorted(package.rglob("*.py")):
        if path.name.startswith("."):
            continue
        try:
            text = path.read_bytes()
        except OSError:
            continue
        if path.name == "_numba.py" or b"_numba import" in text:
            found.append(path)
    return found


def clear_stale_caches(package=PACKAGE):
    """Delete the package's cached kernels if any kernel source changed since they were built.

    The hash covers the kernel sources (this file's flags included).  Numba's
    version is not part of it: Numba's own index already rejects a cache of
    another version, and two environments sharing one editable checkout
    would otherwise wipe each other's caches.  Returns the number of cache
    files deleted (0 when the stamp matched).  A read-only installation is
    left as it is.  Known limit: a process that imported the old sources
    before a ``git pull`` and compiles after it can still save stale code
    under the new stamp; restart long-running workers after updating.
    """
    digest = hashlib.sha256()
    for path in kernel_sources(package):
        try:
            source = path.read_bytes()
        except OSError:
            continue
        digest.update(str(path.relative_to(package)).encode())
        digest.update(source)
    digest = digest.hexdigest()
    stamp = package / "__pycache__" / STAMP
    try:
        if stamp.read_text().strip() == digest:
            return 0
    except (OSError, UnicodeDecodeError):
        pass
    removed = 0
    try:
        for cache in package.rglob("__pycache__"):
            for path in list(cache.glob("*.nbi")) + list(cache.glob("*.nbc")):
                path.unlink(missing_ok=True)
                removed += 1
        stamp.parent.mkdir(exist_ok=True)
        tmp = stamp.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(digest + "\n")
        os.replace(tmp, stamp)
    except OSError:
        pass  # read-only installation: nothing to clear, nothing to stamp
    return removed


if "NUMBA_CACHE_DIR" not in os.environ:
    clear_stale_caches()

#: Options for small scalar kernels (LLVM inlines them into their callers).
KERNEL = dict(cache=True, fastmath=FASTMATH, inline="always")
#: Options for serial array kernels.
SERIAL = dict(cache=True, fastmath=FASTMATH)
#: Options for kernels with ``prange`` loops.
PARALLEL = dict(cache=True, fastmath=FASTMATH, parallel=True)

prange = numba.prange

#: How many kernels of each ``module.qualname`` :func:`njit` has made in this process.
_MADE = collections.Counter()


def stable_uuid(obj):
    """Give a Numba dispatcher or intrinsic a uuid fixed by its module, name and rank.

    Numba keys the on-disk cache of a closure (a kernel made by a factory, such
    as the variants of :mod:`basalseis.dem.engine`) by a pickle of its closure
    cells, and a pickled dispatcher or intrinsic carries its uuid, random per
    process by default: each process would miss the cache and compile the
    variant anew.  The uuid set here is ``basalseis:<module>.<qualname>:<k>``,
    ``k`` counting the objects of that name made so far, which is the same in
    every process because the modules make their kernels at import, in a
    fixed order.  Two variants of one name still differ in their pickles (the
    closure's own cells), so they never share a cache entry.  Returns ``obj``.
    """
    func = getattr(obj, "py_func", None) or getattr(obj, "_defn", None)
    if func is None or not hasattr(obj, "_set_uuid"):
        return obj
    name = f"{func.__module__}.{func.__qualname__}"
    _MADE[name] += 1
    try:
        obj._set_uuid(f"basalseis:{name}:{_MADE[name]}")
    except AssertionError:  # already has one (it was pickled): keep it
        pass
    return obj


def njit(*args, **options):
    """``numba.njit`` whose dispatchers have a stable uuid (:func:`stable_uuid`).

    Used as ``@njit(**SERIAL)`` or ``@njit``, like ``numba.njit``."""
    if args and callable(args[0]):  # @njit, or njit(func, **options)
        return stable_uuid(numba.njit(*args, **options))
    decorate = numba.njit(*args, **options)
    return lambda func: stable_uuid(decorate(func))


def intrinsic(func):
    """``numba.extending.intrinsic`` with a stable uuid (:func:`stable_uuid`)."""
    return stable_uuid(numba.extending.intrinsic(func))


def _cache_index_exists(dispatcher):
    """Whether Numba's on-disk cache holds an index for ``dispatcher`` (a load, not a compile)."""
    try:
        return os.path.exists(dispatcher._cache._cache_file._index_path)
    except AttributeError:  # no cache (cache=False) or another Numba layout
        return False


#: Seconds a first kernel call may take before :func:`compile_notice` says it is compiling
#: although a cache index exists (loading cached kernels takes a few seconds).
COMPILE_NOTICE_DELAY = 5.0
#: Seconds between the "still compiling" lines.
COMPILE_NOTICE_INTERVAL = 15.0


@contextlib.contextmanager
def compile_notice(dispatcher, label, stream=None, delay=None, interval=None):
    """Say on stderr that kernels are compiling while the first call of ``dispatcher`` runs.

    A first run after an install or an upgrade compiles the kernels its scene
    calls for one to two minutes on 2 cores (benchmarks/README.md, "First compilation") and
    would look hung.  When ``dispatcher`` has no compiled signature in this
    process: if its cache index is missing, a one-line notice is printed at
    once; if it exists, only
    once the call has taken ``delay`` seconds (loading a cache is quicker).
    A line with the elapsed time follows every ``interval`` seconds and one
    with the total at the end.  Nothing is printed when the dispatcher is
    already compiled.  The ticker is a daemon thread: Numba's compiler is
    Python code and lets it run.
    """
    import sys
    import threading
    import time

    if dispatcher.signatures:
        yield
        return
    stream = sys.stderr if stream is None else stream
    delay = COMPILE_NOTICE_DELAY if delay is None else delay
    interval = COMPILE_NOTICE_INTERVAL if interval is None else interval
    wait = delay if _cache_index_exists(dispatcher) else 0.0
    start = time.monotonic()
    stop = threading.Event()
    shown = []

    def tick():
        if stop.wait(wait):
            return
        shown.append(True)
        print(f"basalseis: compiling {label} (once after an install or upgrade: 1-2 minutes on 2 cores; "
              f"cached for later runs) ...", file=stream, flush=True)
        while not stop.wait(interval):
            print(f"basalseis: ... still compiling ({time.monotonic() - start:.0f} s)", file=stream, flush=True)

    thread = threading.Thread(target=tick, name="basalseis-compile-notice", daemon=True)
    thread.start()
    try:
        yield
    finally:
        stop.set()
        thread.join()
        if shown:
            print(f"basalseis: {label} ready after {time.monotonic() - start:.0f} s", file=stream, flush=True)
