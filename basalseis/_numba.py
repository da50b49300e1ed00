"""Numba compilation flags, in one place.

``cache=True`` keys on a function's bytecode, not on these flags: after
changing them, clear the ``__pycache__`` ``*.nbi``/``*.nbc`` files.

``fastmath`` allows reassociation and contraction (fused multiply-add) but not
``nnan``/``ninf``: the blow-up checks rely on ``x != x`` for NaN.
"""
import numba

FASTMATH = {"nsz", "arcp", "contract", "afn", "reassoc"}

#: Options for small scalar kernels (LLVM inlines them into their callers).
KERNEL = dict(cache=True, fastmath=FASTMATH)
#: Options for serial array kernels.
SERIAL = dict(cache=True, fastmath=FASTMATH)
#: Options for kernels with ``prange`` loops.
PARALLEL = dict(cache=True, fastmath=FASTMATH, parallel=True)

njit = numba.njit
prange = numba.prange
