"""Numba compilation flags, in one place.

``cache=True`` keys on a function's bytecode, not on these flags: after
changing them, clear the ``__pycache__`` ``*.nbi``/``*.nbc`` files.  Clear
them too after editing a kernel that another module's kernel calls: a
cache is checked against its own source file only, so
``engine.advance`` keeps an edited ``plates`` kernel's old code (seen
with the top plate's absorber).  A fresh install is not affected.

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

import numba  # noqa: E402

FASTMATH = {"nsz", "arcp", "contract", "afn", "reassoc"}

#: Options for small scalar kernels (LLVM inlines them into their callers).
KERNEL = dict(cache=True, fastmath=FASTMATH, inline="always")
#: Options for serial array kernels.
SERIAL = dict(cache=True, fastmath=FASTMATH)
#: Options for kernels with ``prange`` loops.
PARALLEL = dict(cache=True, fastmath=FASTMATH, parallel=True)

njit = numba.njit
prange = numba.prange
