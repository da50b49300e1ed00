"""Numba compilation flags, in one place.

``cache=True`` keys on a function's bytecode, not on these flags: after
changing them, clear the ``__pycache__`` ``*.nbi``/``*.nbc`` files.

``fastmath`` allows reassociation and contraction (fused multiply-add) but not
``nnan``/``ninf``: the blow-up checks rely on ``x != x`` for NaN.
"""
import os

# Numba's OpenMP threading layer spins at every barrier by default.  The engine
# opens two parallel regions per time step, so when the cores are shared (a
# second process, a CI runner, a laptop) a spinning thread waits a whole
# scheduler slice: we measured runs 40x slower on 2 busy cores.  Passive
# waiting costs little when the cores are free.  Set OMP_WAIT_POLICY=ACTIVE
# before importing basalseis to override.  (Read when libgomp starts, i.e. at
# the first parallel kernel call, so this must run before it.)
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
