"""Neighbour search: cell lists and a Verlet (half) list with a skin.

The list holds every pair ``i < j`` whose centres are closer than
``r_i + r_j + skin`` when it is built, except pairs of two fixed particles
(they never interact).  It is stored row-wise (CSR): the neighbours of ``i``
are ``nbr[start[i]:start[i+1]]``, sorted, so the tangential history of a pair
and its contact flag can be carried across rebuilds by a merge of the old and new rows (as LAMMPS'
``fix neigh/history`` does).  The engine rebuilds it only when some particle
has moved more than ``skin / 2`` since the last build, which keeps every
contact in the list.

Building is O(N) in time and memory: particles are binned into cells of side
at least the largest cutoff, and each particle scans its own and the adjacent
cells (all cells of an axis with fewer than three).  Any subset of the axes
may be periodic (minimum-image convention); the box must then be longer than
two cutoffs along each periodic axis.
"""
import numpy as np

from .._numba import KERNEL, PARALLEL, SERIAL, njit, prange

__all__ = ["min_image", "half_box", "cell_index", "overlapping", "worst_overlap", "build", "cells_for"]


@njit(**KERNEL)
def min_image(d, length, half):
    """Minimum-image separation along one axis [m].

    ``half`` is ``length / 2`` on a periodic axis and ``inf`` on another.
    Valid for ``|d| < 3 length / 2``, which holds for the difference of two
    positions wrapped into the box (``add_particles``, the ``positions``
    setter and the integrator all wrap).  A compare instead of
    ``d - L rint(d / L)``: no division in the pair loop, and the same result
    in that range.
    """
    if d > half:
        return d - length
    if d < -half:
        return d + length
    return d


@njit(**SERIAL)
def half_box(box, periodic):
    """Half box lengths [m] on periodic axes, ``inf`` on the others."""
    out = np.empty(3)
    for a in range(3):
        out[a] = 0.5 * box[a] if periodic[a] else np.inf
    return out


@njit(**SERIAL)
def cell_index(x, box, ncell):
    """Cell of each particle and a counting sort of particles by cell.

    Parameters
    ----------
    x : float64 (N, 3)
        Positions [m], inside the box (periodic axes wrapped).
    box : float64 (3,)
        Box lengths [m].
    ncell : int64 (3,)
        Cells per axis.

    Returns
    -------
    cell_of : int64 (N,)
        Flat cell index of each particle.
    cell_start : int64 (ncells + 1,)
        Particles of cell ``c`` are ``order[cell_start[c]:cell_start[c+1]]``.
    order : int64 (N,)
        Particle indices sorted by cell (stable, so ascending within a cell).
    """
    n = x.shape[0]
    total = ncell[0] * ncell[1] * ncell[2]
    cell_of = np.empty(n, np.int64)
    counts = np.zeros(total + 1, np.int64)
    for i in range(n):
        c = np.empty(3, np.int64)
        for a in range(3):
            ca = np.int64(x[i, a] / box[a] * ncell[a])
            if ca < 0:
                ca = 0
            elif ca >= ncell[a]:
                ca = ncell[a] - 1
            c[a] = ca
        flat = (c[0] * ncell[1] + c[1]) * ncell[2] + c[2]
        cell_of[i] = flat
        counts[flat + 1] += 1
    for c in range(total):
        counts[c + 1] += counts[c]
    cell_start = counts.copy()
    fill = counts[:total].copy()
    order = np.empty(n, np.int64)
    for i in range(n):
        c = cell_of[i]
        order[fill[c]] = i
        fill[c] += 1
    return cell_of, cell_start, order


@njit(**SERIAL)
def _axis_cells(c, n, periodic, out):
    """Neighbouring cell indices along one axis; returns how many."""
    if n < 3:
        if periodic:
            for k in range(n):
                out[k] = k
            return n
        m = 0
        for k in range(max(c - 1, 0), min(c + 2, n)):
            out[m] = k
            m += 1
        return m
    if periodic:
        out[0] = (c - 1) % n
        out[1] = c
        out[2] = (c + 1) % n
        return 3
    m = 0
    for k in range(max(c - 1, 0), min(c + 2, n)):
        out[m] = k
        m += 1
    return m


@njit(**SERIAL)
def _scan(i, x, radius, fixed, box, periodic, hbox, ncell, cell_of, cell_start, order,
          skin, row, write):
    """Count (and, if ``write``, store in ``row``) the neighbours j > i of i."""
    flat = cell_of[i]
    c2 = flat % ncell[2]
    c1 = (flat // ncell[2]) % ncell[1]
    c0 = flat // (ncell[1] * ncell[2])
    ax = np.empty(3, np.int64)
    ay = np.empty(3, np.int64)
    az = np.empty(3, np.int64)
    nx = _axis_cells(c0, ncell[0], periodic[0], ax)
    ny = _axis_cells(c1, ncell[1], periodic[1], ay)
    nz = _axis_cells(c2, ncell[2], periodic[2], az)
    xi0 = x[i, 0]
    xi1 = x[i, 1]
    xi2 = x[i, 2]
    ri = radius[i]
    fi = fixed[i]
    m = 0
    for a in range(nx):
        for b in range(ny):
            for cc in range(nz):
                cell = (ax[a] * ncell[1] + ay[b]) * ncell[2] + az[cc]
                for p in range(cell_start[cell], cell_start[cell + 1]):
                    j = order[p]
                    if j <= i or (fi and fixed[j]):
                        continue
                    d0 = x[j, 0] - xi0
                    d1 = x[j, 1] - xi1
                    d2 = x[j, 2] - xi2
                    d0 = min_image(d0, box[0], hbox[0])
                    d1 = min_image(d1, box[1], hbox[1])
                    d2 = min_image(d2, box[2], hbox[2])
                    cut = ri + radius[j] + skin
                    if d0 * d0 + d1 * d1 + d2 * d2 < cut * cut:
                        if write:
                            row[m] = j
                        m += 1
    return m


@njit(**PARALLEL)
def _count_rows(x, radius, fixed, box, periodic, ncell, cell_of, cell_start, order,
                skin, counts):
    dummy = np.empty(0, np.int32)
    hbox = half_box(box, periodic)
    for i in prange(x.shape[0]):
        counts[i] = _scan(i, x, radius, fixed, box, periodic, hbox, ncell, cell_of,
                          cell_start, order, skin, dummy, False)


@njit(**PARALLEL)
def _fill_rows(x, radius, fixed, box, periodic, ncell, cell_of, cell_start, order,
               skin, start, nbr):
    hbox = half_box(box, periodic)
    for i in prange(x.shape[0]):
        row = nbr[start[i]:start[i + 1]]
        _scan(i, x, radius, fixed, box, periodic, hbox, ncell, cell_of, cell_start, order,
              skin, row, True)
        # insertion sort: rows are short and the merge of histories needs order
        for a in range(1, row.shape[0]):
            key = row[a]
            b = a - 1
            while b >= 0 and row[b] > key:
                row[b + 1] = row[b]
                b -= 1
            row[b + 1] = key


@njit(**PARALLEL)
def _carry_history(start, nbr, old_start, old_nbr, old_hist, old_touch, hist, touch, frictional):
    """Copy each surviving pair's contact flag and tangential history from the old list."""
    for i in prange(start.shape[0] - 1):
        p = old_start[i] if i < old_start.shape[0] - 1 else 0
        p_end = old_start[i + 1] if i < old_start.shape[0] - 1 else 0
        for k in range(start[i], start[i + 1]):
            j = nbr[k]
            while p < p_end and old_nbr[p] < j:
                p += 1
            if p < p_end and old_nbr[p] == j:
                touch[k] = old_touch[p]
                if frictional:
                    hist[k, 0] = old_hist[p, 0]
                    hist[k, 1] = old_hist[p, 1]
                    hist[k, 2] = old_hist[p, 2]
            else:
                touch[k] = False
                if frictional:
                    hist[k, 0] = 0.0
                    hist[k, 1] = 0.0
                    hist[k, 2] = 0.0


@njit(**PARALLEL)
def overlapping(x, radius, start, nbr, box, periodic, touch):
    """``touch[k]`` = listed pair ``k`` overlaps at the positions ``x``."""
    hbox = half_box(box, periodic)
    for i in prange(start.shape[0] - 1):
        for k in range(start[i], start[i + 1]):
            j = nbr[k]
            d0 = min_image(x[j, 0] - x[i, 0], box[0], hbox[0])
            d1 = min_image(x[j, 1] - x[i, 1], box[1], hbox[1])
            d2 = min_image(x[j, 2] - x[i, 2], box[2], hbox[2])
            rsum = radius[i] + radius[j]
            touch[k] = d0 * d0 + d1 * d1 + d2 * d2 < rsum * rsum


@njit(**SERIAL)
def worst_overlap(x, radius, start, nbr, box, periodic):
    """The listed pair that overlaps most, relative to the smaller diameter.

    Returns ``(overlap / (2 min(r_i, r_j)), i, j)``, or ``(-inf, -1, -1)`` for
    an empty list.  A loop, not array expressions: a check of the positions
    a user gives must not need more memory than the run (with NumPy
    temporaries it took about 130 B per particle, more than the run's peak).
    """
    hbox = half_box(box, periodic)
    worst = -np.inf
    wi = -1
    wj = -1
    for i in range(start.shape[0] - 1):
        for k in range(start[i], start[i + 1]):
            j = nbr[k]
            d0 = min_image(x[j, 0] - x[i, 0], box[0], hbox[0])
            d1 = min_image(x[j, 1] - x[i, 1], box[1], hbox[1])
            d2 = min_image(x[j, 2] - x[i, 2], box[2], hbox[2])
            delta = radius[i] + radius[j] - np.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
            rel = delta / (2.0 * min(radius[i], radius[j]))
            if rel > worst:
                worst = rel
                wi = i
                wj = j
    return worst, wi, wj


@njit(**SERIAL)
def build(x, radius, fixed, box, periodic, ncell, skin, old_start, old_nbr, old_hist,
          old_touch, frictional):
    """Build the half Verlet list and carry contact flags and tangential history over.

    Parameters
    ----------
    x : float64 (N, 3)
        Positions [m].
    radius : float64 (N,)
        Radii [m].
    fixed : bool (N,)
        Fixed particles (no fixed--fixed pairs are listed).
    box : float64 (3,)
        Box lengths [m].
    periodic : bool (3,)
        Periodic axes.
    ncell : int64 (3,)
        Cells per axis (cell side >= largest cutoff).
    skin : float
        Verlet skin [m].
    old_start, old_nbr, old_hist, old_touch
        The previous list, its tangential history and its contact flags
        (``old_start`` of length 1 for none).
    frictional : bool
        Whether tangential history is kept (else ``hist`` has zero rows).

    Returns
    -------
    start : int64 (N+1,), nbr : int32 (P,), hist : float64 (P or 0, 3), touch : bool (P,)
        ``touch[k]``: pair ``k`` overlapped at the last step (see
        :mod:`basalseis.dem.contact`).
    """
    n = x.shape[0]
    cell_of, cell_start, order = cell_index(x, box, ncell)
    counts = np.empty(n, np.int64)
    _count_rows(x, radius, fixed, box, periodic, ncell, cell_of, cell_start, order,
                skin, counts)
    start = np.empty(n + 1, np.int64)
    start[0] = 0
    for i in range(n):
        start[i + 1] = start[i] + counts[i]
    nbr = np.empty(start[n], np.int32)
    _fill_rows(x, radius, fixed, box, periodic, ncell, cell_of, cell_start, order,
               skin, start, nbr)
    hist = np.empty((start[n] if frictional else 0, 3), np.float64)
    touch = np.empty(start[n], np.bool_)
    _carry_history(start, nbr, old_start, old_nbr, old_hist, old_touch, hist, touch,
                   frictional)
    return start, nbr, hist, touch


def cells_for(box, cutoff):
    """Cells per axis for a cutoff [m]: as many as fit with side >= cutoff."""
    return np.maximum(1, np.floor(np.asarray(box, float) / cutoff)).astype(np.int64)
