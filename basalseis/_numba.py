"""Numba compilation flags, in one place.

``cache=True`` keys on a function's bytecode, not on these flags: after
changing them, clear the ``__pycache__`` ``*.nbi``/``*.nbc`` files.

``fastmath`` allows reassociation and contraction (fused multiply-add) but not
``nnan``/``ninf``: the blow-up checks rely on ``x != x`` for NaN.
"""
import os

# Numba's OpenMP threading layer: how a worker waits between parallel regions.
# The engine opens two parallel regions per time step.  A worker that sleeps
# at once (OMP_WAIT_POLICY=PASSIVE) costs a futex wake-up at every region:
# on this project's 2-core machine the 37k-sphere bed ran at 9.8e6
# particle-steps/s on 2 threads that way, against 12.1e6 with a short spin.
# A worker that spins without bound (ACTIVE, or libgomp's default of 300 000
# spins) stalls badly when another process holds a core.  So unless the user
# chose a policy, workers spin for GOMP_SPINCOUNT = 10 000 iterations (tens
# of microseconds, enough to bridge the serial gap between two regions) and
# then sleep: measured with one busy process on the other core, 5 % slower than
# PASSIVE; with two, 11 % (PASSIVE is 24 % slower when the cores are free).
# Set OMP_WAIT_POLICY or GOMP_SPINCOUNT before importing basalseis to
# override.  (Read when libgomp starts, i.e. at the first parallel kernel call,
# so this must run before it.)
if "OMP_WAIT_POLICY" not in os.environ:
    os.environ.setdefault("GOMP_SPINCOUNT", "10000")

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
