"""Numba compilation flags, in one place.

**Stale caches.** Numba's ``cache=True`` checks a cached kernel against
its own source file only.  A kernel that calls a kernel of another module
(``engine.advance`` inlines the ``plates`` and ``contact`` kernels) keeps
the old callee's code after the callee's file changes: seen with the top
plate's absorber, whose first experiment silently ran the old plate.  With
the editable install of the README, a ``git pull`` can do this.  So at
import :func:`clear_stale_caches` hashes every basalseis source that
compiles kernels (this file and its flags included) and, when the
hash differs from the one stamped in ``basalseis/__pycache__``, deletes the
package's cached kernels (``*.nbi``/``*.nbc``), which then compile afresh
(about a minute).  With ``NUMBA_CACHE_DIR`` set the caches live elsewhere
and are not touched: clear them yourself after an upgrade.

``fastmath`` allows reassociation and contraction (fused multiply-add) but not
``nnan``/``ninf``: the blow-up checks rely on ``abs(total) < inf`` being false
for a NaN or an infinity (reassociation folds ``total - total`` to 0, so that
test would not do).
"""
import os

# Numba's OpenMP threading layer: how a worker waits between parallel regions.
# The engine opens two parallel regions per time step.  Measured on this
# project's 2-core machine (README, "The DEM engine"):
#
# * cores free: a worker that sleeps at once (OMP_WAIT_POLICY=PASSIVE) costs a
#   futex wake-up at every region; on 2 threads the 10k-sphere bed ran at
#   1.20e7 particle-steps/s that way and 1.50e7 with a short spin
#   (GOMP_SPINCOUNT=10000, policy unset), the 37k bed at 1.32e7 and 1.41e7,
#   and a 1 000-sphere bed gains from a second thread only with the spin;
# * one other busy process: spinning workers stall each barrier while the
#   thread they wait for is descheduled.  A 512-sphere gas on 2 threads took
#   75 us per step spinning, 23 passive and 15 on one thread; a 5 832-sphere
#   gas 420, 176 and 140 us; our test suite ran 5x slower.
#
# So by default workers sleep (PASSIVE) and small systems run on one thread
# (``basalseis.dem.system.PARALLEL_MIN_PARTICLES``).  On a machine you have to
# yourself, set GOMP_SPINCOUNT=10000 before importing basalseis: the policy is
# then left unset (bounded spin) and systems from 500 particles use all
# threads.  An OMP_WAIT_POLICY you set is kept.  (Read when libgomp starts,
# i.e. at the first parallel kernel call, so this must run before it.)
def _spins():
    """Whether the user chose the bounded spin: GOMP_SPINCOUNT > 0, no policy."""
    try:
        count = int(os.environ.get("GOMP_SPINCOUNT", "0"))
    except ValueError:
        count = 1  # libgomp also takes suffixed counts such as "10k"
    return count > 0 and "OMP_WAIT_POLICY" not in os.environ


#: True when workers spin (see above); it also lowers the one-thread threshold,
#: so a checkpoint resumes bit for bit only under the same setting.
SPIN = _spins()
if "GOMP_SPINCOUNT" not in os.environ:
    os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

import hashlib  # noqa: E402
from pathlib import Path  # noqa: E402

import numba  # noqa: E402

FASTMATH = {"nsz", "arcp", "contract", "afn", "reassoc"}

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

njit = numba.njit
prange = numba.prange
