"""Atomic counters and a polite spin wait, for the engine's one-region step loop.

:func:`basalseis.dem.engine.advance` can run many time steps inside one
parallel region (:func:`basalseis.dem.engine.step_block`), with the workers
taking the chunks of each phase by compare-and-swap on one slot per chunk
(:func:`claim`) instead of opening a new parallel region per phase.  Numba has no atomics
of its own, so these are LLVM instructions emitted through
``numba.extending.intrinsic`` (LLVM Language Reference, "atomicrmw",
"cmpxchg", "load atomic"):

* :func:`atomic_add` -- ``atomicrmw add``, sequentially consistent; returns
  the old value;
* :func:`atomic_cas` -- ``cmpxchg``, sequentially consistent; returns the
  old value (the swap happened when it equals ``expected``);
* :func:`atomic_load` -- ``load atomic ... acquire``: what the writer did
  before its release (every read-modify-write above is one) is visible after
  it;
* :func:`cpu_relax` -- x86's ``pause`` in a spin loop (nothing elsewhere);
* :func:`os_yield` -- POSIX ``sched_yield()``, resolved by name when the
  kernel is linked, so cached kernels stay valid across processes (a ctypes
  pointer would be baked in as an address);
* :func:`os_time` -- C ``time(NULL)``, the wall clock in seconds, for the
  waits' time limit.

All counters are int64 array elements.  :data:`AVAILABLE` is False where
``sched_yield`` is not a C library symbol (Windows); the engine then keeps
its two parallel regions per step, and there :func:`os_yield` and
:func:`os_time` compile to constants, so that no kernel refers to a symbol
the loader cannot find (``advance`` still compiles the block it does not
run).
"""
import platform
import sys

from llvmlite import ir
from numba import types
from numba.core import cgutils

from .._numba import SERIAL, intrinsic, njit

__all__ = ["AVAILABLE", "SPINS_BEFORE_YIELD", "WAIT_LIMIT_S", "atomic_add", "atomic_cas",
           "atomic_load", "cpu_relax", "os_yield", "os_time", "wait_until", "LINE", "claim"]

#: Whether the one-region step loop can run here (``sched_yield`` exists).
AVAILABLE = sys.platform != "win32"
_X86 = platform.machine().lower() in ("x86_64", "amd64", "i386", "i686", "x86")
#: Spins (each a ``pause`` on x86, about 10-140 cycles) before a waiting
#: worker starts yielding its core at every check (a few microseconds: the
#: phases of a balanced step end within about that of each other).
SPINS_BEFORE_YIELD = 200
#: A wait gives up after this long [s]: a worker that never finishes its task
#: (one that raised, out of memory) must not hang the others for ever.  No
#: task of a sane system takes this long (a chunk of a million-particle pair
#: loop takes tens of milliseconds).
WAIT_LIMIT_S = 600
#: Yields between two looks at the clock in a wait.
_YIELDS_PER_CLOCK = 1024


def _pointer(context, builder, arrayty, array, index):
    ary = context.make_array(arrayty)(context, builder, array)
    return cgutils.get_item_pointer(context, builder, arrayty, ary, [index])


@intrinsic
def atomic_add(typingctx, array, index, value):
    """``old = array[index]; array[index] += value`` atomically; returns ``old``."""
    sig = types.int64(array, index, types.int64)

    def codegen(context, builder, signature, args):
        value = context.cast(builder, args[2], signature.args[2], types.int64)
        ptr = _pointer(context, builder, signature.args[0], args[0], args[1])
        return builder.atomic_rmw("add", ptr, value, "seq_cst")

    return sig, codegen


@intrinsic
def atomic_cas(typingctx, array, index, expected, new):
    """Set ``array[index] = new`` if it equals ``expected``, atomically; returns the old value."""
    sig = types.int64(array, index, types.int64, types.int64)

    def codegen(context, builder, signature, args):
        ptr = _pointer(context, builder, signature.args[0], args[0], args[1])
        old = builder.cmpxchg(ptr, args[2], args[3], "seq_cst", "seq_cst")
        return builder.extract_value(old, 0)

    return sig, codegen


@intrinsic
def atomic_load(typingctx, array, index):
    """``array[index]``, read with acquire ordering."""
    sig = types.int64(array, index)

    def codegen(context, builder, signature, args):
        ptr = _pointer(context, builder, signature.args[0], args[0], args[1])
        return builder.load_atomic(ptr, "acquire", 8)

    return sig, codegen


@intrinsic
def cpu_relax(typingctx):
    """A spin-loop hint to the CPU (x86 ``pause``; nothing on other machines)."""
    sig = types.void()

    def codegen(context, builder, signature, args):
        if _X86:
            pause = cgutils.get_or_insert_function(
                builder.module, ir.FunctionType(ir.VoidType(), []), "llvm.x86.sse2.pause")
            builder.call(pause, [])
        return context.get_dummy_value()

    return sig, codegen


@intrinsic
def os_yield(typingctx):
    """``sched_yield()``: give the core to another runnable thread, if any."""
    sig = types.int32()

    def codegen(context, builder, signature, args):
        if not AVAILABLE:
            return ir.Constant(ir.IntType(32), 0)
        fn = cgutils.get_or_insert_function(
            builder.module, ir.FunctionType(ir.IntType(32), []), "sched_yield")
        return builder.call(fn, [])

    return sig, codegen


@intrinsic
def os_time(typingctx):
    """``time(NULL)``: seconds since the epoch (C library)."""
    sig = types.int64()

    def codegen(context, builder, signature, args):
        if not AVAILABLE:
            return ir.Constant(ir.IntType(64), 0)  # no time limit
        fn = cgutils.get_or_insert_function(
            builder.module, ir.FunctionType(ir.IntType(64), [ir.IntType(8).as_pointer()]),
            "time")
        return builder.call(fn, [ir.Constant(ir.IntType(8).as_pointer(), None)])

    return sig, codegen


@njit(**SERIAL)
def wait_until(counter, index, target, abort):
    """Wait until ``counter[index] >= target`` (acquire): spin, then yield the core.

    The spin covers the usual wait, a partner a few microseconds behind; a
    partner that lost its core (another process holds it) is waited for
    with ``sched_yield`` at each check, so a runnable thread on this core
    gets it.  Returns True when the target is reached, False when
    ``counter[abort]`` is set (another worker gave up) or after
    :data:`WAIT_LIMIT_S` of waiting, when this worker sets it.
    """
    spins = 0
    yields = 0
    since = 0
    while atomic_load(counter, index) < target:
        if spins < SPINS_BEFORE_YIELD:
            cpu_relax()
            spins += 1
            continue
        os_yield()
        yields += 1
        if yields % _YIELDS_PER_CLOCK == 0:
            if atomic_load(counter, abort) != 0:
                return False
            now = os_time()
            if since == 0:
                since = now
            elif now - since > WAIT_LIMIT_S:
                atomic_add(counter, abort, 1)
                return False
    return True


#: Spacing of the counters in a claim array, in int64 (one 64-byte cache line each).
LINE = 8


@njit(**SERIAL)
def claim(slots, offset, count, first, gen):
    """Take one of ``count`` tasks of the phase numbered ``gen`` (1, 2, ...): its index, or -1.

    ``slots[LINE * (offset + k + 1)]`` holds the number of the last phase
    whose task ``k`` was taken (``slots[0]`` is left to a completion
    counter).  Task
    ``k`` of phase ``gen`` is free while its slot holds ``gen - 1``, and is
    taken by a compare-and-swap to ``gen``, so a worker that comes late to a
    phase (its ``gen`` behind) takes nothing.  The worker tries slot
    ``first`` and then the next ones (modulo ``count``), so each worker
    normally runs the same chunk every phase, whose particles its core
    holds, and takes the others' only when they come late.
    """
    for k in range(count):
        c = first + k
        if c >= count:
            c -= count
        idx = LINE * (offset + c + 1)
        if atomic_load(slots, idx) == gen - 1:
            if atomic_cas(slots, idx, gen - 1, gen) == gen - 1:
                return c
    return -1
