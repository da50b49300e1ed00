"""The time loop: velocity Verlet over many steps inside compiled code.

One call of :func:`advance` runs ``nsteps`` steps of velocity Verlet
(Swope et al. 1982, J. Chem. Phys. 76, 637) for translation and rotation:

1. ``v += dt/2 a``, ``omega += dt/2 alpha``, ``x += dt v`` (free particles);
   periodic wrap; blow-up checks; largest displacement since the last list
   build;
2. rebuild the Verlet list if some particle moved more than ``skin/2``;
3. contact forces and torques at the new positions, with the half-step
   velocities (as LAMMPS' ``fix nve/sphere`` + ``gran/hooke/history`` do)
   stretching the springs and velocities predicted at t + dt from the last
   accelerations (:func:`accelerations`) driving the dashpots.  Each list
   row is taken in two passes: separations of all its pairs, with the
   pairs in contact gathered without a branch, then the contacts (a branch
   on contact is mispredicted for about half the listed pairs);
4. ``v += dt/2 a``, ``omega += dt/2 alpha``.

Fixed particles take part in contacts (their force is the force the flow
exerts on them: the force plate) but are never integrated.  Gravity acts on
free particles only and is not included in ``f``: ``f`` holds contact forces.

Parallelism: the particle and pair loops run over ``nchunk`` chunks.  The
pair loop writes each chunk's forces where no other chunk writes: into ``f``
for the particles no earlier chunk reaches, into the chunk's own halo rows
below those (:func:`pair_forces`), and the particle pass sums ``f`` and the
halos in chunk order, so a given thread count gives the
same bits every run; different thread counts differ only in the order of
the sums (round-off).  Each step needs two barriers (the kicks need every
pair's force, the next pair loop every particle's new position).  The
steps between two list builds of a dry scene run inside one parallel
region (:func:`step_block`), whose workers take the chunks of each phase
by compare-and-swap on one slot per chunk and wait for the phase to end;
the other steps open a ``prange`` region for each of :func:`pair_forces`
and :func:`reduce_kick` (and :func:`kick_drift` where the step is not
fused with the last).  Both give the same bits on this project's machine
(``tests/test_step_block.py``): the chunk kernels are inlined into both
loops, and with ``fastmath`` a compiler could in principle contract the
same sums differently in the two places.

Blow-up checks raise a status (see :data:`STATUS`), which the Python caller
turns into :class:`basalseis.SimulationError` naming step and particle.
"""
import numpy as np

from .._numba import KERNEL, PARALLEL, SERIAL, njit, prange
from .atomics import LINE, atomic_add, claim, wait_until
from .contact import contact, damping_coefficient, end_correction
from .fluid_kernels import D_TIME, P_NSUB, fluid_forces, fluid_step
from .neighbours import build, half_box, min_image
from .plates import (move_rigid, rigid_contact_force, rigid_half_kick, tile_forces,
                     wall_kinematics)

__all__ = ["STATUS", "OVERLAP_LIMIT", "kick_drift", "pair_forces", "accelerations", "reduce_kick",
           "step_block", "advance", "advance_kernel", "evaluate_forces", "elastic_energy"]

#: Status codes returned by :func:`advance` in ``status[0]``.
STATUS = {
    0: "ok",
    1: "non-finite position or velocity",
    2: "overlap larger than 5 % of a diameter",
    3: "particle left the (non-periodic) box",
    4: "particle moved more than half the skin in one step",
    5: ("fluid step unstable: drag relaxation, viscous diffusion or advection faster than "
        "the fluid time step"),
}
OVERLAP_LIMIT = 0.05  # fraction of the smaller diameter

#: Unsigned one, for index arithmetic on unsigned indices: Numba wraps a signed
#: index (``i < 0`` counts from the end) with a compare and a select on every
#: array access, an unsigned one it does not (the pair loop indexes a dozen
#: arrays per pair: measured 8 % of it).  ``i + 1`` with an unsigned ``i`` would
#: type as float64 (NumPy's rule for uint64 + int64).
ONE = np.uint64(1)


@njit(**SERIAL)
def _flag(bad, c, code, particle):
    if bad[c, 0] == 0:
        bad[c, 0] = code
        bad[c, 1] = particle


@njit(**KERNEL)
def _wrap(xa, length, periodic):
    """Position wrapped into ``[0, length)`` on a periodic axis [m]."""
    if periodic:
        if xa < 0.0:
            xa += length
            if xa >= length:
                xa = 0.0
        elif xa >= length:
            xa -= length
    return xa


@njit(**KERNEL)
def _clear_row(i, f, tq):
    """Zero particle ``i``'s force and torque."""
    f[i, 0] = 0.0
    f[i, 1] = 0.0
    f[i, 2] = 0.0
    tq[i, 0] = 0.0
    tq[i, 1] = 0.0
    tq[i, 2] = 0.0


@njit(**KERNEL)
def _kick_drift_one(i, c, x, v, w, f, tq, invm, invi, gravity, dt, box, periodic, hbox,
                    x_build, half_skin2, bad, fext):
    """Half kick and drift of free particle ``i``; returns its squared
    displacement since the list build [m^2] and flags blow-ups in ``bad[c]``.

    ``fext`` (N, 3) holds the fluid force [N] (empty in a dry scene);
    ``hbox`` comes from :func:`half_box`.  A non-finite value of x, v or
    omega is flagged (their sum is then not finite).  Its rows of ``f`` and
    ``tq`` are zero afterwards (they are the pair loop's first buffers, see
    :func:`pair_forces`)."""
    half = 0.5 * dt
    mi = invm[i]
    hi = half * invi[i]
    f0 = f[i, 0]
    f1 = f[i, 1]
    f2 = f[i, 2]
    if fext.shape[0] > 0:
        f0 += fext[i, 0]
        f1 += fext[i, 1]
        f2 += fext[i, 2]
    v0 = v[i, 0] + half * (f0 * mi + gravity[0])
    v1 = v[i, 1] + half * (f1 * mi + gravity[1])
    v2 = v[i, 2] + half * (f2 * mi + gravity[2])
    w0 = w[i, 0] + hi * tq[i, 0]
    w1 = w[i, 1] + hi * tq[i, 1]
    w2 = w[i, 2] + hi * tq[i, 2]
    # the pair loop that follows adds its forces to f and tq (see pair_forces)
    _clear_row(i, f, tq)
    return _drift_one(i, c, x, v, w, v0, v1, v2, w0, w1, w2, dt, box, periodic, hbox,
                      x_build, half_skin2, bad)


@njit(**KERNEL)
def _drift_one(i, c, x, v, w, v0, v1, v2, w0, w1, w2, dt, box, periodic, hbox, x_build,
               half_skin2, bad):
    """Store the kicked velocities of particle ``i`` and drift it (see
    :func:`_kick_drift_one`, which returns this)."""
    x0 = x[i, 0] + dt * v0
    x1 = x[i, 1] + dt * v1
    x2 = x[i, 2] + dt * v2
    v[i, 0] = v0
    v[i, 1] = v1
    v[i, 2] = v2
    w[i, 0] = w0
    w[i, 1] = w1
    w[i, 2] = w2
    total = x0 + x1 + x2 + v0 + v1 + v2 + w0 + w1 + w2
    if not abs(total) < np.inf:  # NaN or inf somewhere (fastmath folds total - total)
        _flag(bad, c, 1, i)
    if dt * dt * (v0 * v0 + v1 * v1 + v2 * v2) > half_skin2:
        _flag(bad, c, 4, i)
    x0 = _wrap(x0, box[0], periodic[0])
    x1 = _wrap(x1, box[1], periodic[1])
    x2 = _wrap(x2, box[2], periodic[2])
    if ((not periodic[0] and (x0 < 0.0 or x0 > box[0]))
            or (not periodic[1] and (x1 < 0.0 or x1 > box[1]))
            or (not periodic[2] and (x2 < 0.0 or x2 > box[2]))):
        _flag(bad, c, 3, i)
    x[i, 0] = x0
    x[i, 1] = x1
    x[i, 2] = x2
    d0 = min_image(x0 - x_build[i, 0], box[0], hbox[0])
    d1 = min_image(x1 - x_build[i, 1], box[1], hbox[1])
    d2 = min_image(x2 - x_build[i, 2], box[2], hbox[2])
    return d0 * d0 + d1 * d1 + d2 * d2


@njit(**PARALLEL)
def kick_drift(x, v, w, f, tq, invm, invi, fixed, gravity, dt, box, periodic, x_build,
               half_skin2, bounds, maxdisp, bad, fext):
    """Half kick and drift of free particles; displacement and sanity checks.

    ``maxdisp[c]`` receives the largest squared displacement [m^2] since the
    list build in chunk ``c``; ``bad[c]`` the first (code, particle) found.
    """
    hbox = half_box(box, periodic)
    for c in prange(bounds.shape[0] - 1):
        worst = 0.0
        for i in range(bounds[c], bounds[c + 1]):
            if fixed[i]:
                continue
            d2 = _kick_drift_one(i, c, x, v, w, f, tq, invm, invi, gravity, dt, box,
                                 periodic, hbox, x_build, half_skin2, bad, fext)
            if d2 > worst:
                worst = d2
        maxdisp[c] = worst


def _pair_chunk_for(frictional):
    """Chunk ``c`` of :func:`pair_forces` (list rows ``rows[c]:rows[c+1]``) as a
    serial kernel, with its row kernel, compiled for one value of ``frictional``, which
    is a constant of the compiled loop: a frictionless scene carries no
    tangential branches (measured: 5 % faster pair loop)."""

    @njit(**KERNEL)
    def _pair_row(i, c, x, v, w, acc, radius, invm, start, nbr, hist, touch, f, tq, fhalo, thalo,
                  slots, box, hbox, kn, c_e, kt, etat_ratio, mu, dt, bad, hit, sep):
        """The pairs of list row ``i`` (``i`` unsigned, see :data:`ONE`) into the
        buffers of chunk ``c``: ``f``, ``tq`` from particle ``slots[0]`` on, its
        halo rows ``fhalo``, ``thalo`` below (``slots = (lo, base, offset)``, see
        :func:`_row_chunks`); ``hit`` and ``sep`` are scratch of at least the row's
        length."""
        hdt = 0.5 * dt
        # quantities of particle i, loaded once per row
        xi0 = x[i, 0]
        xi1 = x[i, 1]
        xi2 = x[i, 2]
        ri = radius[i]
        mi = invm[i]
        vi0 = v[i, 0]
        vi1 = v[i, 1]
        vi2 = v[i, 2]
        # prediction of v_i at t + dt (dashpots), see the docstring
        pi0 = hdt * acc[i, 0]
        pi1 = hdt * acc[i, 1]
        pi2 = hdt * acc[i, 2]
        wi0 = ri * w[i, 0]
        wi1 = ri * w[i, 1]
        wi2 = ri * w[i, 2]
        # damping coefficients against an equal grain and a fixed one (a
        # monodisperse bed needs no square root per contact)
        eta_equal = damping_coefficient(mi + mi, kn, c_e)
        eta_fixed = damping_coefficient(mi, kn, c_e)
        qi0 = 0.0
        qi1 = 0.0
        qi2 = 0.0
        if frictional:
            qi0 = hdt * acc[i, 3]
            qi1 = hdt * acc[i, 4]
            qi2 = hdt * acc[i, 5]
        # forces and torques on i, summed over the row
        fxi = 0.0
        fyi = 0.0
        fzi = 0.0
        txi = 0.0
        tyi = 0.0
        tzi = 0.0
        # pass 1: separations; the pairs in contact are gathered without a
        # branch (a branch on contact is mispredicted for about half of
        # the listed pairs: measured 6 ns per pair)
        nhit = 0
        for k in range(np.uint64(start[i]), np.uint64(start[i + ONE])):
            j = np.uint64(nbr[k])
            d0 = x[j, 0] - xi0
            d1 = x[j, 1] - xi1
            d2 = x[j, 2] - xi2
            d0 = min_image(d0, box[0], hbox[0])
            d1 = min_image(d1, box[1], hbox[1])
            d2 = min_image(d2, box[2], hbox[2])
            rj = radius[j]
            rsum = ri + rj
            dist2 = d0 * d0 + d1 * d1 + d2 * d2
            hit[nhit, 0] = k
            hit[nhit, 1] = j
            sep[nhit, 0] = d0
            sep[nhit, 1] = d1
            sep[nhit, 2] = d2
            sep[nhit, 3] = dist2
            sep[nhit, 4] = rj
            apart = dist2 >= rsum * rsum
            nhit += 1 - np.int64(apart)
            if apart & touch[k]:  # no short circuit: one branch, rarely taken
                if dt > 0.0:
                    # the contact ended during the last step
                    touch[k] = False
                    if frictional:
                        hist[k, 0] = 0.0
                        hist[k, 1] = 0.0
                        hist[k, 2] = 0.0
                    dist = np.sqrt(dist2)
                    inv = 1.0 / dist
                    nx = d0 * inv
                    ny = d1 * inv
                    nz = d2 * inv
                    un = ((vi0 - v[j, 0]) * nx + (vi1 - v[j, 1]) * ny
                          + (vi2 - v[j, 2]) * nz)
                    eta_n = c_e * np.sqrt(kn / (mi + invm[j]))
                    fn = end_correction(dist - rsum, un, kn, eta_n, dt)
                    if fn != 0.0:
                        fxi -= fn * nx
                        fyi -= fn * ny
                        fzi -= fn * nz
                        _add_scaled(f, fhalo, j, slots, fn, nx, ny, nz)
        # pass 2: the contacts
        for q in range(nhit):
            k = hit[q, 0]
            j = hit[q, 1]
            d0 = sep[q, 0]
            d1 = sep[q, 1]
            d2 = sep[q, 2]
            dist2 = sep[q, 3]
            rj = sep[q, 4]
            rsum = ri + rj
            ur0 = vi0 - v[j, 0]
            ur1 = vi1 - v[j, 1]
            ur2 = vi2 - v[j, 2]
            dist = np.sqrt(dist2)
            delta = rsum - dist
            mj = invm[j]
            if delta > OVERLAP_LIMIT * 2.0 * min(ri, rj):
                _flag(bad, c, 2, np.int64(i) if mi > 0.0 else np.int64(j))  # name a free one
            inv = 1.0 / dist
            nx = d0 * inv
            ny = d1 * inv
            nz = d2 * inv
            if mj == mi:
                eta_n = eta_equal
            elif mj == 0.0:
                eta_n = eta_fixed
            else:
                eta_n = damping_coefficient(mi + mj, kn, c_e)
            # half-step relative velocities (u: they stretch the spring) and
            # velocities predicted at t + dt with the last accelerations (v:
            # they drive the dashpots, second-order restitution, no dt/2 lag)
            vr0 = ur0 + pi0 - hdt * acc[j, 0]
            vr1 = ur1 + pi1 - hdt * acc[j, 1]
            vr2 = ur2 + pi2 - hdt * acc[j, 2]
            us0 = 0.0
            us1 = 0.0
            us2 = 0.0
            vs0 = 0.0
            vs1 = 0.0
            vs2 = 0.0
            if frictional:
                us0 = wi0 + rj * w[j, 0]
                us1 = wi1 + rj * w[j, 1]
                us2 = wi2 + rj * w[j, 2]
                vs0 = us0 + qi0 + hdt * acc[j, 3]
                vs1 = us1 + qi1 + hdt * acc[j, 4]
                vs2 = us2 + qi2 + hdt * acc[j, 5]
            fresh = not touch[k]
            if fresh and dt > 0.0:
                touch[k] = True
            fx, fy, fz, cx, cy, cz, fn = contact(
                nx, ny, nz, delta, vr0, vr1, vr2, vs0, vs1, vs2,
                ur0, ur1, ur2, us0, us1, us2,
                eta_n, kn, kt, etat_ratio, mu, dt, hist, k, frictional, fresh)
            fxi += fx
            fyi += fy
            fzi += fz
            if frictional:
                txi += ri * cx
                tyi += ri * cy
                tzi += ri * cz
                # one branch for both arrays: fewer branch sites to compile
                _subtract_add_scaled(f, fhalo, tq, thalo, j, slots, fx, fy, fz, rj, cx, cy, cz)
            else:
                _subtract(f, fhalo, j, slots, fx, fy, fz)
        if frictional:
            _add_both(f, fhalo, tq, thalo, i, slots, fxi, fyi, fzi, txi, tyi, tzi)
        else:
            _add(f, fhalo, i, slots, fxi, fyi, fzi)

    @njit(**KERNEL)
    def _pair_chunk(c, x, v, w, acc, radius, invm, start, nbr, hist, touch, rows, f, tq, fhalo,
                    thalo, box, periodic, kn, c_e, kt, etat_ratio, mu, dt, bad):
        """The pairs of list rows ``rows[c, 0]:rows[c+1, 0]`` into ``f``, ``tq`` and
        the chunk's halo rows of ``fhalo``, ``thalo`` (chunk ``c`` of
        :func:`pair_forces`, whose arguments these are)."""
        hbox = half_box(box, periodic)
        lo = np.uint64(rows[c, 1])
        slots = (lo, np.uint64(rows[c, 0]), np.uint64(rows[c, 2]))
        # f and tq hold the forces and torques the last particle pass stored for
        # fixed particles (see pair_forces): clear them first in the particles this
        # chunk alone writes directly, rows[c, 1]:rows[c+1, 1] (see _row_chunks)
        for i in range(lo, np.uint64(rows[c + 1, 1])):
            if invm[i] == 0.0:
                _clear_row(i, f, tq)
        hit, sep = _row_scratch(start, rows[c, 0], rows[c + 1, 0])
        for i in range(np.uint64(rows[c, 0]), np.uint64(rows[c + 1, 0])):
            if start[i] != start[i + ONE]:
                _pair_row(i, c, x, v, w, acc, radius, invm, start, nbr, hist, touch, f, tq, fhalo,
                          thalo, slots, box, hbox, kn, c_e, kt, etat_ratio, mu, dt, bad, hit, sep)

    return _pair_chunk


@njit(**KERNEL)
def _add(direct, halo, j, slots, a0, a1, a2):
    """Add (a0, a1, a2) where chunk ``c`` of :func:`pair_forces` keeps particle ``j``
    (unsigned): ``direct[j]`` from its first directly written particle on, else its
    halo row; ``slots = (lo, base, offset)`` (see :func:`_pair_chunk_for`).  A
    branch, not a returned array: Numba 0.68 dropped the stores through an array
    returned in a tuple once inlined into the pair loop's ``prange`` (zero forces)."""
    lo, base, offset = slots
    if j >= lo:
        direct[j, 0] += a0
        direct[j, 1] += a1
        direct[j, 2] += a2
    else:
        r = offset + (j - base)
        halo[r, 0] += a0
        halo[r, 1] += a1
        halo[r, 2] += a2


@njit(**KERNEL)
def _add_scaled(direct, halo, j, slots, s, a0, a1, a2):
    """:func:`_add` of s (a0, a1, a2), the product inside each branch: with
    ``fastmath`` the compiler fuses a multiply and an add into one rounding only
    within one basic block, so this keeps the bits of ``x += s * a``."""
    lo, base, offset = slots
    if j >= lo:
        direct[j, 0] += s * a0
        direct[j, 1] += s * a1
        direct[j, 2] += s * a2
    else:
        r = offset + (j - base)
        halo[r, 0] += s * a0
        halo[r, 1] += s * a1
        halo[r, 2] += s * a2


@njit(**KERNEL)
def _subtract(direct, halo, j, slots, a0, a1, a2):
    """:func:`_add` of (-a0, -a1, -a2), as a subtraction (``x - a`` and
    ``x + (-a)`` may contract differently under ``fastmath``: other bits)."""
    lo, base, offset = slots
    if j >= lo:
        direct[j, 0] -= a0
        direct[j, 1] -= a1
        direct[j, 2] -= a2
    else:
        r = offset + (j - base)
        halo[r, 0] -= a0
        halo[r, 1] -= a1
        halo[r, 2] -= a2


@njit(**KERNEL)
def _subtract_add_scaled(f, fhalo, tq, thalo, j, slots, a0, a1, a2, s, b0, b1, b2):
    """:func:`_subtract` of (a0, a1, a2) from ``f`` and :func:`_add_scaled` of s (b0, b1, b2)
    to ``tq`` for particle ``j``, under one branch (the same operations, so the same bits)."""
    lo, base, offset = slots
    if j >= lo:
        f[j, 0] -= a0
        f[j, 1] -= a1
        f[j, 2] -= a2
        tq[j, 0] += s * b0
        tq[j, 1] += s * b1
        tq[j, 2] += s * b2
    else:
        r = offset + (j - base)
        fhalo[r, 0] -= a0
        fhalo[r, 1] -= a1
        fhalo[r, 2] -= a2
        thalo[r, 0] += s * b0
        thalo[r, 1] += s * b1
        thalo[r, 2] += s * b2


@njit(**KERNEL)
def _add_both(f, fhalo, tq, thalo, i, slots, a0, a1, a2, b0, b1, b2):
    """:func:`_add` of (a0, a1, a2) to ``f`` and of (b0, b1, b2) to ``tq`` for particle ``i``,
    under one branch."""
    lo, base, offset = slots
    if i >= lo:
        f[i, 0] += a0
        f[i, 1] += a1
        f[i, 2] += a2
        tq[i, 0] += b0
        tq[i, 1] += b1
        tq[i, 2] += b2
    else:
        r = offset + (i - base)
        fhalo[r, 0] += a0
        fhalo[r, 1] += a1
        fhalo[r, 2] += a2
        thalo[r, 0] += b0
        thalo[r, 1] += b1
        thalo[r, 2] += b2


@njit(**KERNEL)
def _row_scratch(start, first, end):
    """Scratch of :func:`_pair_chunk_for`'s row kernel for list rows
    ``first:end``: list index and neighbour of each pair in contact, and its
    separation (3), squared distance and neighbour radius."""
    longest = 0
    for i in range(first, end):
        longest = max(longest, start[i + 1] - start[i])
    return np.empty((longest + 1, 2), np.uint64), np.empty((longest + 1, 5))


_PAIR_CHUNK = {True: _pair_chunk_for(True), False: _pair_chunk_for(False)}


def _pair_forces_for(frictional):
    """:func:`pair_forces` compiled for one value of ``frictional`` (see
    :func:`_pair_chunk_for`)."""
    chunk = _PAIR_CHUNK[frictional]

    @njit(**PARALLEL)
    def pair_forces_(x, v, w, acc, radius, invm, start, nbr, hist, touch, rows,
                     f, tq, fhalo, thalo, box, periodic, kn, c_e, kt, etat_ratio, mu, dt, bad):
        """See :func:`pair_forces`."""
        for c in prange(rows.shape[0] - 1):
            chunk(c, x, v, w, acc, radius, invm, start, nbr, hist, touch, rows, f, tq, fhalo, thalo,
                  box, periodic, kn, c_e, kt, etat_ratio, mu, dt, bad)

    return pair_forces_


#: The variants of :func:`pair_forces` by ``frictional``.
_PAIR_FORCES = {True: _pair_forces_for(True), False: _pair_forces_for(False)}


def pair_forces(x, v, w, acc, radius, invm, start, nbr, hist, touch, rows, f,
                tq, fhalo, thalo, box, periodic, kn, c_e, kt, etat_ratio, mu, dt, frictional, bad):
    """Contact forces of all listed pairs into ``f``, ``tq`` and the chunks' halos.

    ``acc`` (N, 6) holds each particle's acceleration of the last force
    evaluation, ``f/m + g`` [m s^-2] and ``r tau / I`` [m s^-2] (zero for
    fixed particles; see :func:`accelerations`): the dashpots use the
    velocities predicted from it at t + dt.
    ``rows`` is the layout of :func:`_row_chunks`: chunk ``c`` takes the list
    rows ``rows[c, 0]:rows[c+1, 0]`` and, since the list is half (j > i),
    writes particles from ``rows[c, 0]`` on; it adds its forces [N] and
    torques [N m] to ``f`` and ``tq`` (N, 3) directly for the particles no
    earlier chunk writes (from ``rows[c, 1]`` on), and into its halo rows of
    ``fhalo`` and ``thalo`` (H, 3; from row ``rows[c, 2]``) below that.  The
    particle pass sums ``f`` and then the halos in chunk order, so the sums
    are those of one full buffer per chunk, in the same order (same bits),
    at the cost of the halos alone: a few B per particle where particles are
    stored layer by layer.  ``f``, ``tq`` and the halos must be zero on entry,
    but for the rows of fixed particles (``invm`` 0) in ``f`` and ``tq``,
    which each chunk clears first in the particles it alone writes directly
    (``rows[c, 1]:rows[c+1, 1]``): :func:`reduce_kick` zeroes the buffers
    of each particle it sums and then stores the forces of fixed particles
    (always) and of free ones (when the step is not fused) in ``f`` and ``tq``,
    and :func:`kick_drift`, which reads a free particle's stored force, clears
    it.  ``dt`` is the history increment time [s] (0 for a
    force evaluation that must not advance the tangential springs nor the
    contact flags ``touch``, see :mod:`basalseis.dem.contact`).

    The compiled loop is chosen here by ``frictional`` (``_PAIR_FORCES``), so that
    only the variant a scene uses compiles; :func:`advance` calls it directly.
    """
    kernel = _PAIR_FORCES[bool(frictional)]
    kernel(x, v, w, acc, radius, invm, start, nbr, hist, touch, rows, f, tq, fhalo, thalo, box,
           periodic, kn, c_e, kt, etat_ratio, mu, dt, bad)


@njit(**KERNEL)
def _acceleration_one(i, fx, fy, fz, tx, ty, tz, invm, invi, radius, gravity, acc):
    """Row ``i`` of :func:`accelerations` from its force [N] and torque [N m]."""
    mi = invm[i]
    if mi > 0.0:
        acc[i, 0] = fx * mi + gravity[0]
        acc[i, 1] = fy * mi + gravity[1]
        acc[i, 2] = fz * mi + gravity[2]
    else:
        acc[i, 0] = 0.0
        acc[i, 1] = 0.0
        acc[i, 2] = 0.0
    ri = radius[i] * invi[i]
    acc[i, 3] = ri * tx
    acc[i, 4] = ri * ty
    acc[i, 5] = ri * tz


@njit(**SERIAL)
def accelerations(f, tq, invm, invi, radius, gravity, acc):
    """Accelerations the pair loop predicts velocities with (``acc``, (N, 6)).

    ``acc[i, :3] = f_i / m_i + g`` [m s^-2] for a free particle (0 for a
    fixed one: its velocity is not predicted) and ``acc[i, 3:] = r_i tau_i
    / I_i`` [m s^-2], the acceleration of its surface from its torque.  The
    fluid force is not included: the prediction only removes the dashpots'
    half-step lag.
    """
    for i in range(f.shape[0]):
        _acceleration_one(i, f[i, 0], f[i, 1], f[i, 2], tq[i, 0], tq[i, 1], tq[i, 2], invm,
                          invi, radius, gravity, acc)


@njit(**KERNEL)
def _take(i, direct, halo, rows):
    """Particle ``i``'s (unsigned) sum over ``direct[i]`` and then the halo rows of the
    chunks of ``rows`` that hold it, in chunk order, zeroing them (see
    :func:`pair_forces`): the order of the per-chunk buffers' sum, so the same bits."""
    s0 = 0.0
    s1 = 0.0
    s2 = 0.0
    s0 += direct[i, 0]
    s1 += direct[i, 1]
    s2 += direct[i, 2]
    direct[i, 0] = 0.0
    direct[i, 1] = 0.0
    direct[i, 2] = 0.0
    for t in range(1, rows.shape[0] - 1):
        base = np.uint64(rows[t, 0])
        if base <= i < np.uint64(rows[t, 1]):
            r = np.uint64(rows[t, 2]) + (i - base)
            s0 += halo[r, 0]
            s1 += halo[r, 1]
            s2 += halo[r, 2]
            halo[r, 0] = 0.0
            halo[r, 1] = 0.0
            halo[r, 2] = 0.0
    return s0, s1, s2


@njit(**KERNEL)
def _pass_one(i, c, x, v, w, f, tq, acc, fhalo, thalo, rows, invm, invi, radius, fixed, gravity, dt, walls, law,
              hdt, frictional, kick, bad, drift, box, periodic, hbox, x_build, half_skin2, fext):
    """Particle ``i`` (unsigned, see :data:`ONE`) of :func:`reduce_kick`, whose
    arguments these are, with ``walls`` and ``law`` packed as in
    :func:`_reduce_chunk` (the arrays of the state are not packed: Numba 0.68
    inlined a tuple of them into :func:`reduce_kick`'s parallel loop without
    its stores to ``v``, a wrong kick, seen in a scratch run): its force and torque summed
    over ``f``, ``tq`` and then the halo rows of the chunks of ``rows`` that hold it
    (zeroing them; see :func:`pair_forces`), its wall contacts (into
    ``wall_fbuf[c]``), and its kicks and drift.  Returns
    its squared displacement since the list build [m^2] when it drifted, else 0.
    """
    wall_axis, wall_pos, wall_sign, wall_hist, wall_fbuf = walls
    kn, c_e, kt, etat_ratio, mu = law
    wet = fext.shape[0] > 0
    nwall = wall_axis.shape[0]
    half = 0.5 * dt
    d2 = 0.0
    tx = 0.0
    ty = 0.0
    tz = 0.0
    fx, fy, fz = _take(i, f, fhalo, rows)
    if frictional:
        tx, ty, tz = _take(i, tq, thalo, rows)
    if not fixed[i]:
        ri = radius[i]
        for q in range(nwall):
            a = wall_axis[q]
            gap = wall_sign[q] * (x[i, a] - wall_pos[q])
            delta = ri - gap
            k = np.int64(i) * nwall + q
            if delta <= 0.0:
                if frictional:
                    wall_hist[k, 0] = 0.0
                    wall_hist[k, 1] = 0.0
                    wall_hist[k, 2] = 0.0
                if hdt > 0.0:
                    # approach velocity towards the wall over the last step
                    un = -wall_sign[q] * v[i, a]
                    fn = end_correction(-delta, un, kn, c_e * np.sqrt(kn / invm[i]),
                                        hdt)
                    if fn != 0.0:
                        fa = wall_sign[q] * fn
                        if a == 0:
                            fx += fa
                        elif a == 1:
                            fy += fa
                        else:
                            fz += fa
                        wall_fbuf[c, q, a] -= fa
                continue
            if delta > OVERLAP_LIMIT * 2.0 * ri:
                _flag(bad, c, 2, i)
            nx = 0.0
            ny = 0.0
            nz = 0.0
            if a == 0:
                nx = -wall_sign[q]
            elif a == 1:
                ny = -wall_sign[q]
            else:
                nz = -wall_sign[q]
            # dashpots see velocities predicted at t + dt (see pair_forces)
            p = 0.5 * hdt
            wfx, wfy, wfz, cx, cy, cz, fn = contact(
                nx, ny, nz, delta,
                v[i, 0] + p * acc[i, 0],
                v[i, 1] + p * acc[i, 1],
                v[i, 2] + p * acc[i, 2],
                ri * w[i, 0] + p * acc[i, 3],
                ri * w[i, 1] + p * acc[i, 4],
                ri * w[i, 2] + p * acc[i, 5],
                v[i, 0], v[i, 1], v[i, 2], ri * w[i, 0], ri * w[i, 1], ri * w[i, 2],
                damping_coefficient(invm[i], kn, c_e), kn, kt, etat_ratio, mu, hdt,
                wall_hist, k,
                frictional, True)
            fx += wfx
            fy += wfy
            fz += wfz
            tx += ri * cx
            ty += ri * cy
            tz += ri * cz
            wall_fbuf[c, q, 0] -= wfx
            wall_fbuf[c, q, 1] -= wfy
            wall_fbuf[c, q, 2] -= wfz
    if fixed[i] or not drift:
        f[i, 0] = fx
        f[i, 1] = fy
        f[i, 2] = fz
        tq[i, 0] = tx
        tq[i, 1] = ty
        tq[i, 2] = tz
    if not fixed[i]:
        _acceleration_one(i, fx, fy, fz, tx, ty, tz, invm, invi, radius, gravity, acc)
    if kick and not fixed[i]:
        if wet:
            fx += fext[i, 0]
            fy += fext[i, 1]
            fz += fext[i, 2]
        mi = invm[i]
        a0 = half * (fx * mi + gravity[0])
        a1 = half * (fy * mi + gravity[1])
        a2 = half * (fz * mi + gravity[2])
        hi = half * invi[i]
        b0 = hi * tx
        b1 = hi * ty
        b2 = hi * tz
        v0 = v[i, 0] + a0
        v1 = v[i, 1] + a1
        v2 = v[i, 2] + a2
        w0 = w[i, 0] + b0
        w1 = w[i, 1] + b1
        w2 = w[i, 2] + b2
        if drift:
            # the next step's half kick (same force) and drift, in registers
            d2 = _drift_one(i, c, x, v, w, v0 + a0, v1 + a1, v2 + a2, w0 + b0,
                            w1 + b1, w2 + b2, dt, box, periodic, hbox, x_build,
                            half_skin2, bad)
        else:
            v[i, 0] = v0
            v[i, 1] = v1
            v[i, 2] = v2
            w[i, 0] = w0
            w[i, 1] = w1
            w[i, 2] = w2
    return d2


@njit(**KERNEL)
def _reduce_chunk(c, x, v, w, f, tq, acc, fhalo, thalo, rows, invm, invi, radius, fixed, gravity, dt,
                  bounds, walls, law, hdt, frictional, kick, bad,
                  drift, box, periodic, x_build, half_skin2, maxdisp, fext):
    """Chunk ``c`` of :func:`reduce_kick` (particles ``bounds[c]:bounds[c+1]``),
    whose arguments these are, with ``walls = (wall_axis, wall_pos, wall_sign,
    wall_hist, wall_fbuf)`` and ``law = (kn, c_e, kt, etat_ratio, mu)`` packed
    (Numba inlines a call of at most 30 arguments)."""
    wall_axis, wall_pos, wall_sign, wall_hist, wall_fbuf = walls
    nwall = wall_axis.shape[0]
    hbox = half_box(box, periodic)
    for q in range(nwall):
        wall_fbuf[c, q, 0] = 0.0
        wall_fbuf[c, q, 1] = 0.0
        wall_fbuf[c, q, 2] = 0.0
    worst = 0.0
    for i in range(np.uint64(bounds[c]), np.uint64(bounds[c + 1])):  # unsigned: see ONE
        d2 = _pass_one(i, c, x, v, w, f, tq, acc, fhalo, thalo, rows, invm, invi, radius, fixed, gravity, dt,
                       walls, law, hdt, frictional, kick, bad, drift, box, periodic, hbox,
                       x_build, half_skin2, fext)
        if d2 > worst:
            worst = d2
    if drift:
        maxdisp[c] = worst


@njit(**PARALLEL)
def reduce_kick(x, v, w, f, tq, acc, fhalo, thalo, rows, invm, invi, radius, fixed, gravity, dt, bounds,
                wall_axis, wall_pos, wall_sign, wall_hist, wall_fbuf,
                kn, c_e, kt, etat_ratio, mu, hdt, frictional, kick, bad,
                drift, box, periodic, x_build, half_skin2, maxdisp, fext):
    """Sum the pair loop's forces (zeroing them; ``f``, ``tq`` and the halos of
    :func:`pair_forces`), add wall contacts, half kick.

    ``hdt`` is the tangential-history increment time [s]; ``kick`` False
    skips the velocity update (initial force evaluation).  With ``drift``
    the next step's half kick and drift follow in the same pass (one sweep
    over the particles per step instead of two; same arithmetic as calling
    :func:`kick_drift` afterwards), and ``maxdisp`` is filled as there.
    ``fext`` (N, 3) is the fluid force [N] added in the kicks (empty: dry).
    ``acc`` receives the accelerations of :func:`accelerations` (free
    particles; the rows of fixed ones stay the zeros :func:`accelerations`
    gave them).  With ``drift`` the forces and torques of free particles are
    not stored in ``f`` and ``tq``: only the fused kicks and ``acc`` use
    them, and a step that is not fused (a sample instant, the last step of
    :func:`advance`) stores them, so ``f`` and ``tq`` are current whenever
    anything outside this loop reads them.  Fixed particles' forces are
    always stored (the force plate and the rigid top plate sum them).
    Wall contacts predict velocities from ``acc`` (the last step's).  This
    saved 3 % of a step on the 1k bed and 4-6 % on the 10k bed (one thread).
    """
    walls = (wall_axis, wall_pos, wall_sign, wall_hist, wall_fbuf)
    law = (kn, c_e, kt, etat_ratio, mu)
    for c in prange(bounds.shape[0] - 1):
        _reduce_chunk(c, x, v, w, f, tq, acc, fhalo, thalo, rows, invm, invi, radius, fixed, gravity, dt,
                      bounds, walls, law, hdt, frictional, kick, bad,
                      drift, box, periodic, x_build, half_skin2, maxdisp, fext)


@njit(**SERIAL)
def _copy(src, dst):
    """``dst[:] = src`` for 2-d arrays of one shape, as a loop: a slice assignment
    would compile Numba's shape-mismatch error message (string formatting, seconds
    of compilation) into :func:`advance`."""
    for i in range(src.shape[0]):
        for a in range(src.shape[1]):
            dst[i, a] = src[i, a]


@njit(**SERIAL)
def _row_chunks(start, nbr, nchunk):
    """Split list rows into chunks of about equal pair count, with their halos.

    Returns ``rows`` (nchunk + 1, 3) int64 and zeroed halos ``fhalo``, ``thalo``
    (H, 3) for :func:`pair_forces`.  Chunk ``c`` takes the list rows
    ``rows[c, 0]:rows[c+1, 0]``; as the list is half (j > i) it writes only
    particles from ``rows[c, 0]`` on, and from ``rows[c, 1]`` on no earlier
    chunk writes (one past the largest particle the earlier chunks write, or
    ``rows[c, 0]``): it adds to ``f`` directly there, and into
    ``rows[c, 1] - rows[c, 0]`` halo rows from ``rows[c, 2]`` below.  Row
    ``nchunk`` is (N, N, H).  ``rows[c, 1]:rows[c+1, 1]`` partition the
    particles: only chunk ``c`` writes that range of ``f`` directly.
    """
    n = start.shape[0] - 1
    total = start[n]
    rows = np.empty((nchunk + 1, 3), np.int64)
    rows[0, 0] = 0
    i = 0
    for c in range(1, nchunk):
        target = (total * c) // nchunk
        while i < n and start[i] < target:
            i += 1
        rows[c, 0] = i
    rows[nchunk, 0] = n
    top = -1  # the largest particle written by the chunks so far
    size = 0
    for c in range(nchunk):
        lo = max(rows[c, 0], top + 1)
        rows[c, 1] = lo
        rows[c, 2] = size
        size += lo - rows[c, 0]
        for i in range(rows[c, 0], rows[c + 1, 0]):
            if start[i + 1] > start[i]:  # a row's neighbours are sorted, all > i
                top = max(top, np.int64(nbr[start[i + 1] - 1]))
    rows[nchunk, 1] = n
    rows[nchunk, 2] = size
    return rows, np.zeros((size, 3)), np.zeros((size, 3))


@njit(**SERIAL)
def _first_bad(bad):
    for c in range(bad.shape[0]):
        if bad[c, 0] != 0:
            return bad[c, 0], bad[c, 1]
    return 0, -1


@njit(**SERIAL)
def _report(status, code, step, particle):
    status[0] = code
    status[1] = step
    status[2] = particle


@njit(**SERIAL)
def _after_kick(fused, x, v, f, dt, box, periodic, plates):
    """What :func:`advance` does after a step's particle pass, but the sampling:
    the rigid top plate's force, kicks and drift, and the force plate's tiles.

    ``plates = (plate_idx, plate_tile, tile_now, tile_acc, rigid_idx, rigid)``
    (empty index arrays: no plate of that kind); ``fused`` as in
    :func:`reduce_kick` (the top plate then also takes the next step's half
    kick and drift).
    """
    plate_idx, plate_tile, tile_now, tile_acc, rigid_idx, rigid = plates
    has_rigid = rigid_idx.shape[0] > 0
    if has_rigid:
        rigid_contact_force(f, rigid_idx, rigid)
        rigid_half_kick(rigid, dt)
    if plate_idx.shape[0] > 0:
        tile_now[:] = 0.0
        tile_forces(f, plate_idx, plate_tile, tile_now)
        tile_acc += tile_now
    if fused and has_rigid:
        rigid_half_kick(rigid, dt)
        move_rigid(x, v, rigid_idx, rigid, dt, box, periodic)


@njit(**SERIAL)
def _worst(maxdisp, rigid, has_rigid):
    """The largest squared displacement since the list build [m^2] (top plate included)."""
    worst = maxdisp.max()
    if has_rigid:
        worst = max(worst, rigid[6] ** 2 + rigid[7] ** 2 + rigid[8] ** 2)
    return worst


def _step_block_for(frictional):
    """:func:`step_block` compiled for one value of ``frictional``: its parallel
    region, with that variant of the pair chunk inlined, and the serial kernel
    that calls it (``frictional`` stays a run-time argument of both: the
    particle pass takes it as :func:`reduce_kick` does)."""
    chunk = _PAIR_CHUNK[frictional]

    @njit(**PARALLEL)
    def region_(s0, last, x, v, w, f, tq, acc, invm, invi, radius, fixed, gravity, dt,
                box, periodic, x_build, half_skin2, start, nbr, hist, touch, rows, fhalo,
                thalo, bounds, walls, law, plates, maxdisp, bad, fext, flags, counter):
        """The parallel region of :func:`step_block`."""
        kn, c_e, kt, etat_ratio, mu = law
        # the particle pass's flags as run-time values, as reduce_kick has them
        smooth_or_not, kick = flags
        rigid = plates[5]
        has_rigid = plates[4].shape[0] > 0
        after = has_rigid or plates[0].shape[0] > 0
        nchunk = bounds.shape[0] - 1
        abort = LINE * (nchunk + 2)  # set when a wait gave up
        for worker in prange(nchunk):
            end = 0  # tasks done by the end of the phase
            gen = 0  # phases A and B so far (the chunks' claim slots)
            gen_after = 0  # phases C so far (its slot)
            for j in range(s0, last + 1):
                # phase A: the pairs of step j
                gen += 1
                end += nchunk
                while True:
                    c = claim(counter, 0, nchunk, worker, gen)
                    if c < 0:
                        break
                    chunk(c, x, v, w, acc, radius, invm, start, nbr, hist, touch, rows, f, tq,
                          fhalo, thalo, box, periodic, kn, c_e, kt, etat_ratio, mu, dt, bad)
                    atomic_add(counter, 0, 1)
                if not wait_until(counter, 0, end, abort):
                    break
                if _first_bad(bad)[0] != 0:
                    break
                # phase B: sums, kicks, and (but after the block's last step) the next drift
                fused = j < last
                gen += 1
                end += nchunk
                while True:
                    c = claim(counter, 0, nchunk, worker, gen)
                    if c < 0:
                        break
                    _reduce_chunk(c, x, v, w, f, tq, acc, fhalo, thalo, rows, invm, invi, radius, fixed,
                                  gravity, dt, bounds, walls, law, dt, smooth_or_not, kick, bad,
                                  fused, box, periodic, x_build, half_skin2, maxdisp, fext)
                    atomic_add(counter, 0, 1)
                if not wait_until(counter, 0, end, abort):
                    break
                # phase C, one task: the plates
                if after:
                    gen_after += 1
                    end += 1
                    if claim(counter, nchunk, 1, 0, gen_after) >= 0:
                        _after_kick(fused, x, v, f, dt, box, periodic, plates)
                        atomic_add(counter, 0, 1)
                    if not wait_until(counter, 0, end, abort):
                        break
                if _first_bad(bad)[0] != 0:
                    break
                if fused and _worst(maxdisp, rigid, has_rigid) > half_skin2:
                    break  # the list must be rebuilt

    @njit(**SERIAL)
    def step_block_(s0, last, x, v, w, f, tq, acc, invm, invi, radius, fixed, gravity, dt, box,
                    periodic, x_build, half_skin2, start, nbr, hist, touch, rows, fhalo, thalo,
                    bounds, walls, law, plates, maxdisp, bad, fext, frictional):
        """See :func:`step_block`."""
        nchunk = bounds.shape[0] - 1
        # counter[0]: tasks done; counter[LINE (k + 1)]: the last phase whose task k was
        # taken (k = nchunk: the plates' task); counter[LINE (nchunk + 2)]: a wait gave up
        counter = np.zeros(LINE * (nchunk + 3), np.int64)
        flags = (frictional, True)
        region_(s0, last, x, v, w, f, tq, acc, invm, invi, radius, fixed, gravity, dt, box,
                periodic, x_build, half_skin2, start, nbr, hist, touch, rows, fhalo, thalo, bounds,
                walls, law, plates, maxdisp, bad, fext, flags, counter)
        if counter[LINE * (nchunk + 2)] != 0:
            raise RuntimeError("step_block: a worker of the parallel region did not finish its "
                               "task within basalseis.dem.atomics.WAIT_LIMIT_S (it raised, or "
                               "the machine is out of memory); the run stopped")
        # which phase the block stopped after, from the number of tasks done
        after = plates[0].shape[0] > 0 or plates[4].shape[0] > 0
        done = counter[0]
        end = 0
        for j in range(s0, last + 1):
            end += nchunk
            if done == end:
                return j, False
            end += nchunk
            if after:
                end += 1
            if done == end:
                return j, True
        raise RuntimeError("step_block: the count of tasks done matches no phase (a bug)")

    return step_block_


#: The variants of :func:`step_block` by ``frictional``.
_STEP_BLOCK = {True: _step_block_for(True), False: _step_block_for(False)}


def step_block(s0, last, x, v, w, f, tq, acc, invm, invi, radius, fixed, gravity, dt, box,
               periodic, x_build, half_skin2, start, nbr, hist, touch, rows, fhalo, thalo,
               bounds, walls, law, plates, maxdisp, bad, fext, frictional):
    """Steps ``s0`` to at most ``last`` of :func:`advance` in one parallel region.

    Each step is two phases, the pair loop (:func:`pair_forces`, one task
    per chunk) and the particle pass (:func:`reduce_kick`, fused with the
    next step's kick and drift except at ``last``), and with a force plate
    or a rigid top plate a third of one task, :func:`_after_kick`.  The
    ``nchunk`` workers of the region take the tasks of a phase by atomic
    compare-and-swap on one slot per task (:func:`basalseis.dem.atomics.claim`;
    worker ``k`` tries chunk ``k`` first, so a chunk's particles stay in one
    core's cache) and wait until every task of the phase is done before the
    next.  A worker takes only tasks of the phase it is in, so one worker
    alone finishes the block if the other never starts (the threading layer
    does not promise that they run at once): the block cannot deadlock.  A task always writes the
    buffers of its chunk, never of its worker, so the results are the bits
    of :func:`advance`'s two-region loop (same chunks, same arithmetic,
    same order of sums).

    The block ends after step ``last``, or earlier after a phase that
    flagged a blow-up, or after a fused step after which some particle (or
    the top plate) has moved more than half the skin since the list build.
    Every step that ends in the block has had its :func:`_after_kick`; the
    caller samples.  ``walls = (wall_axis, wall_pos, wall_sign, wall_hist,
    wall_fbuf)``, ``law = (kn, c_e, kt, etat_ratio, mu)``, ``plates =
    (plate_idx, plate_tile, tile_now, tile_acc, rigid_idx, rigid)``; only dry
    scenes run here (``fext`` is empty).

    Returns
    -------
    j : int
        The last step that ran (at least partly).
    complete : bool
        Whether it ran to its end (False: the pair loop flagged a blow-up
        and the block stopped there).

    Why: a parallel region costs microseconds on Numba's TBB layer, and the
    two-region loop opens two per step, which on small beds is a large part
    of a two-thread step (benchmarks/README.md, "Fork and join: one parallel
    region for many steps").
    """
    kernel = _STEP_BLOCK[bool(frictional)]
    return kernel(s0, last, x, v, w, f, tq, acc, invm, invi, radius, fixed, gravity, dt, box,
                  periodic, x_build, half_skin2, start, nbr, hist, touch, rows, fhalo, thalo,
                  bounds, walls, law, plates, maxdisp, bad, fext, frictional)


def _advance_for(frictional, wet, blocks):
    """:func:`advance` compiled for one kind of scene, so that a scene compiles only
    the kernels it calls: the ``frictional`` variants of :func:`step_block` and
    :func:`pair_forces`, the fluid kernels only when ``wet``, and
    :func:`step_block` only when ``blocks`` (one region per run of steps: a dry
    scene with ``System.one_region``).  ``frictional`` is also passed at run
    time, as the particle pass takes it."""
    step_block_ = _STEP_BLOCK[frictional]
    pair_forces_ = _PAIR_FORCES[frictional]

    @njit(**SERIAL)
    def advance_(nsteps, step0, x, v, w, f, tq, acc, invm, invi, radius, fixed, gravity, dt,
                 box, periodic, ncell, skin, x_build, start, nbr, hist, touch, rows, fhalo, thalo,
                 bounds, kn, c_e, kt, etat_ratio, mu, frictional,
                 wall_axis, wall_pos, wall_sign, wall_hist, wall_fbuf, plates, record, status,
                 fluid, one_region):
        """See :func:`advance`."""
        plate_idx, plate_tile, on_plate, tile_now, tile_acc, rigid_idx, rigid = plates
        n_per_sample, rec_inst, rec_mean, rec_wall, rec_top, mark, count = record
        fparams, fcells, fext, fdiag = fluid
        nsub = int(fparams[P_NSUB]) if wet else 0
        has_plate = plate_idx.shape[0] > 0
        has_rigid = rigid_idx.shape[0] > 0
        nchunk = bounds.shape[0] - 1
        maxdisp = np.zeros(nchunk)
        bad = np.zeros((nchunk, 2), np.int64)
        half_skin2 = 0.25 * skin * skin
        accelerations(f, tq, invm, invi, radius, gravity, acc)
        status[0] = 0
        walls = (wall_axis, wall_pos, wall_sign, wall_hist, wall_fbuf)
        law = (kn, c_e, kt, etat_ratio, mu)
        after = (plate_idx, plate_tile, tile_now, tile_acc, rigid_idx, rigid)
        fused = False
        # int64 from the start: with the literal 0, type inference would first see
        # s: Literal[int](0) and compile step_block_ once more for that type
        s = np.int64(0)
        # reduce_kick's flag as a run-time bool, as evaluate_forces_ passes its False:
        # literals would compile it once for the steps and once for the force evaluation
        kick = np.bool_(True)
        while s < nsteps:
            if not fused:
                kick_drift(x, v, w, f, tq, invm, invi, fixed, gravity, dt, box, periodic, x_build,
                           half_skin2, bounds, maxdisp, bad, fext)
                if has_rigid:
                    rigid_half_kick(rigid, dt)
                    move_rigid(x, v, rigid_idx, rigid, dt, box, periodic)
            # here: positions at t + dt, half-step velocities, forces of time t
            code, particle = _first_bad(bad)
            if code != 0:
                _report(status, code, step0 + s, particle)
                return start, nbr, hist, touch, rows, fhalo, thalo, s
            worst = maxdisp.max()
            if has_rigid:
                worst = max(worst, rigid[6] ** 2 + rigid[7] ** 2 + rigid[8] ** 2)
            if worst > half_skin2:
                start, nbr, hist, touch = build(x, radius, fixed, box, periodic, ncell, skin,
                                                start, nbr, hist, touch, frictional)
                rows, fhalo, thalo = _row_chunks(start, nbr, nchunk)
                _copy(x, x_build)
                maxdisp[:] = 0.0
                rigid[6:9] = 0.0
                status[3] += 1
            last = nsteps - 1  # the last step before the next sample instant, or the last
            if n_per_sample > 0:
                last = min(last, (s // n_per_sample + 1) * n_per_sample - 1)
            if blocks and last > s:
                s0 = s
                s, complete = step_block_(s, last, x, v, w, f, tq, acc, invm, invi, radius, fixed,
                                          gravity, dt, box, periodic, x_build, half_skin2, start,
                                          nbr, hist, touch, rows, fhalo, thalo, bounds, walls, law,
                                          after, maxdisp, bad, fext, frictional)
                status[4] += s - s0 + 1
                if not complete:
                    code, particle = _first_bad(bad)
                    _report(status, code, step0 + s, particle)
                    return start, nbr, hist, touch, rows, fhalo, thalo, s
                sample = n_per_sample > 0 and (s + 1) % n_per_sample == 0
                fused = s + 1 < nsteps and not sample
                posted = True  # the plates are done (_after_kick)
            else:
                pair_forces_(x, v, w, acc, radius, invm, start, nbr, hist, touch, rows,
                             f, tq, fhalo, thalo, box, periodic, kn, c_e, kt, etat_ratio, mu, dt, bad)
                code, particle = _first_bad(bad)
                if code != 0:
                    _report(status, code, step0 + s, particle)
                    return start, nbr, hist, touch, rows, fhalo, thalo, s
                if wet:
                    fluid_forces(x, v, radius, fixed, fparams, fcells, fext, dt, fdiag)
                    fdiag[D_TIME] += dt
                    if (step0 + s + 1) % nsub == 0:
                        fluid_step(x, v, radius, fparams, fcells, gravity, fdiag, status)
                        if status[0] != 0:
                            status[1] = step0 + s
                            return start, nbr, hist, touch, rows, fhalo, thalo, s
                sample = n_per_sample > 0 and (s + 1) % n_per_sample == 0
                fused = s + 1 < nsteps and not sample
                reduce_kick(x, v, w, f, tq, acc, fhalo, thalo, rows, invm, invi, radius, fixed, gravity, dt,
                            bounds, wall_axis, wall_pos, wall_sign, wall_hist, wall_fbuf,
                            kn, c_e, kt, etat_ratio, mu, dt, frictional, kick, bad,
                            fused, box, periodic, x_build, half_skin2, maxdisp, fext)
                posted = False
            if has_rigid and not posted:
                rigid_contact_force(f, rigid_idx, rigid)
                rigid_half_kick(rigid, dt)
            if has_plate and not posted:
                tile_now[:] = 0.0
                tile_forces(f, plate_idx, plate_tile, tile_now)
                tile_acc += tile_now
            if sample:
                k = count[0]
                _copy(tile_now, rec_inst[k])
                _copy(tile_acc / n_per_sample, rec_mean[k])
                tile_acc[:] = 0.0
                wall_kinematics(x, v, radius, invm, on_plate, start, nbr, box, periodic, mark,
                                k + 1, rec_wall[k])
                rec_top[k, 0] = rigid[9]
                rec_top[k, 1] = rigid[1]
                rec_top[k, 2] = rigid[10]
                rec_top[k, 3] = rigid[11]
                count[0] = k + 1
            if fused and has_rigid and not posted:
                rigid_half_kick(rigid, dt)
                move_rigid(x, v, rigid_idx, rigid, dt, box, periodic)
            if not fused:
                code, particle = _first_bad(bad)
                if code != 0:
                    _report(status, code, step0 + s, particle)
                    return start, nbr, hist, touch, rows, fhalo, thalo, s + 1
            s += 1
        return start, nbr, hist, touch, rows, fhalo, thalo, nsteps

    return advance_


#: The variants of :func:`advance` by ``(frictional, wet, blocks)``; a submerged scene
#: never runs in blocks.
_ADVANCE = {(frictional, wet, blocks): _advance_for(frictional, wet, blocks)
            for frictional in (True, False) for wet in (True, False) for blocks in (True, False)
            if not (wet and blocks)}


def advance_kernel(frictional, wet, one_region):
    """The compiled :func:`advance` for a scene: with or without friction, submerged
    (``wet``, the fluid arrays not empty) or dry, and one region per run of steps
    (``one_region``, dry scenes only) or two per step.

    Selecting it here, in Python, means a run compiles only what its scene
    calls (benchmarks/README.md, "First compilation")."""
    wet = bool(wet)
    return _ADVANCE[(bool(frictional), wet, bool(one_region) and not wet)]


def advance(nsteps, step0, x, v, w, f, tq, acc, invm, invi, radius, fixed, gravity, dt,
            box, periodic, ncell, skin, x_build, start, nbr, hist, touch, rows, fhalo, thalo,
            bounds, kn, c_e, kt, etat_ratio, mu, frictional,
            wall_axis, wall_pos, wall_sign, wall_hist, wall_fbuf, plates, record, status,
            fluid, one_region):
    """Advance the system by ``nsteps`` velocity-Verlet steps.

    Arrays are updated in place; the (possibly rebuilt) neighbour list, with
    its chunk layout and halos (:func:`_row_chunks`), is returned.  ``acc``
    (N, 6) is the caller's scratch for the accelerations the dashpots predict
    with (:func:`accelerations`, filled from ``f`` and ``tq`` first): owned by
    the caller, so a run allocates no array of the particles' size.  ``status`` (int64, 5) receives ``[code, step, particle,
    rebuilds, steps run by step_block]`` (the last two added to): code 0
    when all steps ran, else a :data:`STATUS` code with the absolute step
    index and the particle.  After such a stop ``f`` and
    ``tq`` of free particles may hold an earlier step's values (fused steps
    keep them in registers, see :func:`reduce_kick`); the state of a stopped
    run is for the error report, not for continuing.

    ``plates = (plate_idx, plate_tile, on_plate, tile_now, tile_acc,
    rigid_idx, rigid)`` describes the force plate and the rigid top plate
    (see :mod:`basalseis.dem.plates`; empty index arrays switch them off).
    ``record = (n_per_sample, inst, mean, wall, top, mark, count)``: every
    ``n_per_sample`` steps (0: never) sample ``count[0]`` is written: the
    instantaneous tile forces ``inst[k]`` (ntiles, 3) [N], their mean over
    the sample interval ``mean[k]``, the velocity moments of the grains
    touching the force plate ``wall[k]`` (7,) and the top-plate state
    ``top[k] = [height, v_y, contact f_x, contact f_y]``.  Steps that end
    on a sample instant are not fused with the next kick, so sampled
    velocities are those of the sample time.
    ``fluid = (params, cells, fext, diag)`` is the fluid of a submerged
    scene (see :mod:`basalseis.dem.fluid_kernels`; an empty ``fext`` means dry, and
    then no fluid code runs): after the contact forces of each step the
    fluid forces at the new positions are evaluated into ``fext``, and
    every ``params[P_NSUB]`` steps (counted from step 0) the fluid advances
    by one fluid step (sub-cycling).

    With ``one_region`` the runs of steps between two list builds (and
    sample instants) of a dry scene go through
    :func:`step_block`, one parallel region per run instead of two per step;
    the results are the same bits.

    Returns
    -------
    start, nbr, hist, touch, rows, fhalo, thalo, steps_done
    """
    kernel = advance_kernel(frictional, fluid[2].shape[0] > 0, one_region)
    return kernel(nsteps, step0, x, v, w, f, tq, acc, invm, invi, radius, fixed, gravity, dt,
                  box, periodic, ncell, skin, x_build, start, nbr, hist, touch, rows, fhalo, thalo,
                  bounds, kn, c_e, kt, etat_ratio, mu, frictional,
                  wall_axis, wall_pos, wall_sign, wall_hist, wall_fbuf, plates, record, status,
                  fluid, one_region)


def _evaluate_forces_for(frictional):
    """:func:`evaluate_forces` compiled for one value of ``frictional`` (it calls that
    variant of :func:`pair_forces` only)."""
    pair_forces_ = _PAIR_FORCES[frictional]

    @njit(**SERIAL)
    def evaluate_forces_(x, v, w, f, tq, acc, invm, invi, radius, fixed, gravity, box, periodic,
                         start, nbr, hist, touch, rows, fhalo, thalo, bounds, kn, c_e, kt,
                         etat_ratio, mu, frictional, wall_axis, wall_pos, wall_sign, wall_hist,
                         wall_fbuf, status):
        """See :func:`evaluate_forces`."""
        nchunk = bounds.shape[0] - 1
        bad = np.zeros((nchunk, 2), np.int64)
        # f and tq hold the last forces (see pair_forces); the halos are zero.  At
        # dt = 0 the pair loop's prediction hdt * acc is not used, but it must be
        # finite (0 * inf is NaN): acc may hold a stopped run's accelerations
        for i in range(x.shape[0]):
            for a in range(3):
                f[i, a] = 0.0
                tq[i, a] = 0.0
            for a in range(6):
                acc[i, a] = 0.0
        pair_forces_(x, v, w, acc, radius, invm, start, nbr, hist, touch, rows, f, tq,
                     fhalo, thalo, box, periodic, kn, c_e, kt, etat_ratio, mu, 0.0, bad)
        # kick and drift as run-time bools: the compiled reduce_kick of the steps
        reduce_kick(x, v, w, f, tq, acc, fhalo, thalo, rows, invm, invi, radius, fixed, gravity, 0.0,
                    bounds, wall_axis, wall_pos, wall_sign, wall_hist, wall_fbuf,
                    kn, c_e, kt, etat_ratio, mu, 0.0, frictional, np.bool_(False), bad,
                    np.bool_(False), box, periodic, x, 0.0, np.zeros(nchunk), np.zeros((0, 3)))
        code, particle = _first_bad(bad)
        status[0] = code
        status[2] = particle

    return evaluate_forces_


#: The variants of :func:`evaluate_forces` by ``frictional``.
_EVALUATE_FORCES = {True: _evaluate_forces_for(True), False: _evaluate_forces_for(False)}


def evaluate_forces(x, v, w, f, tq, acc, invm, invi, radius, fixed, gravity, box, periodic,
                    start, nbr, hist, touch, rows, fhalo, thalo, bounds, kn, c_e, kt, etat_ratio,
                    mu, frictional, wall_axis, wall_pos, wall_sign, wall_hist, wall_fbuf,
                    status):
    """Forces and torques at the current state, without moving or advancing history.

    The springs of wall contacts that no longer overlap are cleared (pairs'
    springs are cleared by :meth:`basalseis.dem.System._prepare`).  ``acc``
    (N, 6) is scratch (zeroed here, then the accelerations of these forces), as
    in :func:`advance`.  The compiled
    kernel is chosen by ``frictional`` (``_EVALUATE_FORCES``)."""
    _EVALUATE_FORCES[bool(frictional)](
        x, v, w, f, tq, acc, invm, invi, radius, fixed, gravity, box, periodic, start, nbr, hist,
        touch, rows, fhalo, thalo, bounds, kn, c_e, kt, etat_ratio, mu, frictional, wall_axis,
        wall_pos, wall_sign, wall_hist, wall_fbuf, status)


@njit(**SERIAL)
def elastic_energy(x, radius, start, nbr, hist, box, periodic, kn, kt, frictional,
                   wall_axis, wall_pos, wall_sign, wall_hist, fixed):
    """Elastic energy stored in contacts [J]: sum 1/2 kn delta^2 + 1/2 kt |xi|^2."""
    energy = 0.0
    n = x.shape[0]
    hbox = half_box(box, periodic)
    for i in range(n):
        for k in range(start[i], start[i + 1]):
            j = nbr[k]
            d2 = 0.0
            for a in range(3):
                d = min_image(x[j, a] - x[i, a], box[a], hbox[a])
                d2 += d * d
            delta = radius[i] + radius[j] - np.sqrt(d2)
            if delta > 0.0:
                energy += 0.5 * kn * delta * delta
                if frictional:
                    energy += 0.5 * kt * (hist[k, 0] ** 2 + hist[k, 1] ** 2 + hist[k, 2] ** 2)
        if not fixed[i]:
            nwall = wall_axis.shape[0]
            for q in range(nwall):
                delta = radius[i] - wall_sign[q] * (x[i, wall_axis[q]] - wall_pos[q])
                if delta > 0.0:
                    energy += 0.5 * kn * delta * delta
                    if frictional:
                        k = i * nwall + q
                        energy += 0.5 * kt * (wall_hist[k, 0] ** 2 + wall_hist[k, 1] ** 2
                                              + wall_hist[k, 2] ** 2)
    return energy
