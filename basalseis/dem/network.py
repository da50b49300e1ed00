"""The contact network at one instant: which pairs touch, and with what force.

:func:`list_contacts` walks the half Verlet list of :mod:`basalseis.dem.neighbours`
and evaluates the contact law of :mod:`basalseis.dem.contact` for every pair
that overlaps, with the same arguments as :func:`basalseis.dem.engine.pair_forces`
uses for a force evaluation without a step (``dt = 0``: that is what
:func:`basalseis.dem.engine.evaluate_forces` does).  The contact law is not
re-implemented here; this module only lists its results.

Compared with the force the last time step applied, a contact listed here
differs only by

* the contact-edge corrections of :func:`~basalseis.dem.contact.onset_weights`
  (first step of a contact) and :func:`~basalseis.dem.contact.end_correction`
  (first step after a contact ended; such pairs no longer overlap and are not
  listed), and
* the dashpots' velocities: the current ones here, the ones predicted with the
  previous step's accelerations there (a difference of order dt^2 da/dt).

The tangential spring is read from the stored history and never written:
the kernel works on a one-row copy, so listing contacts leaves the run's bits
untouched.

Used by :meth:`basalseis.dem.System.contacts` and :mod:`basalseis.analysis.rheology`
(contact stress, coordination number, force distributions).
"""
import numpy as np

from .._numba import SERIAL, njit
from .contact import contact, damping_coefficient
from .neighbours import half_box, min_image

__all__ = ["list_contacts"]


@njit(**SERIAL)
def list_contacts(x, v, w, radius, invm, start, nbr, hist, box, periodic, kn, c_e, kt,
                  etat_ratio, mu, frictional, scratch, pair_i, pair_j, branch, force, normal,
                  overlap):
    """List the overlapping pairs of a half Verlet list with their contact forces.

    Parameters
    ----------
    x, v, w : float64 (N, 3)
        Positions [m], velocities [m s^-1] and angular velocities [rad s^-1].
    radius : float64 (N,)
        Radii [m].
    invm : float64 (N,)
        Inverse masses [kg^-1], 0 for fixed particles.
    start : int64 (N + 1,), nbr : int32 (M,)
        The CSR half list: the neighbours of ``i`` are ``nbr[start[i]:start[i+1]]``.
    hist : float64 (M, 3)
        Tangential spring displacements of the listed pairs [m] (read only;
        may be empty when not ``frictional``).
    box : float64 (3,), periodic : bool (3,)
        Box lengths [m] and periodic axes (minimum-image branch vectors).
    kn, c_e, kt, etat_ratio, mu : float
        Contact constants as in :func:`basalseis.dem.contact.contact`: normal
        stiffness [N m^-1], damping factor (eta_n = c_e sqrt(m_eff kn)),
        tangential stiffness [N m^-1], eta_t/eta_n and the Coulomb coefficient.
    frictional : bool
        False: normal forces only.
    scratch : float64 (1, 3)
        Work row for the tangential history (overwritten).
    pair_i, pair_j : int64 (M,)
        Out: the two particles of each contact (``i < j`` in list order).
    branch : float64 (M, 3)
        Out: branch vector from the centre of ``i`` to the centre of ``j``
        (minimum image) [m].
    force : float64 (M, 3)
        Out: contact force on ``i`` exerted by ``j`` [N]; ``j`` receives the
        opposite (seed Eq. FC plus the tangential spring--dashpot).
    normal : float64 (M,)
        Out: scalar normal force, positive when repulsive [N].
    overlap : float64 (M,)
        Out: overlap ``r_i + r_j - |branch|`` [m], > 0.

    Returns
    -------
    int
        Number of contacts written (the first rows of the outputs).
    """
    n = x.shape[0]
    m = 0
    hbox = half_box(box, periodic)
    for i in range(n):
        for k in range(start[i], start[i + 1]):
            j = nbr[k]
            d0 = min_image(x[j, 0] - x[i, 0], box[0], hbox[0])
            d1 = min_image(x[j, 1] - x[i, 1], box[1], hbox[1])
            d2 = min_image(x[j, 2] - x[i, 2], box[2], hbox[2])
            rsum = radius[i] + radius[j]
            dist2 = d0 * d0 + d1 * d1 + d2 * d2
            if dist2 >= rsum * rsum:
                continue
            dist = np.sqrt(dist2)
            inv = 1.0 / dist
            nx = d0 * inv
            ny = d1 * inv
            nz = d2 * inv
            vr0 = v[i, 0] - v[j, 0]
            vr1 = v[i, 1] - v[j, 1]
            vr2 = v[i, 2] - v[j, 2]
            vs0 = radius[i] * w[i, 0] + radius[j] * w[j, 0]
            vs1 = radius[i] * w[i, 1] + radius[j] * w[j, 1]
            vs2 = radius[i] * w[i, 2] + radius[j] * w[j, 2]
            if frictional:
                scratch[0, 0] = hist[k, 0]
                scratch[0, 1] = hist[k, 1]
                scratch[0, 2] = hist[k, 2]
            fx, fy, fz, cx, cy, cz, fn = contact(
                nx, ny, nz, rsum - dist, vr0, vr1, vr2, vs0, vs1, vs2,
                vr0, vr1, vr2, vs0, vs1, vs2,
                damping_coefficient(invm[i] + invm[j], kn, c_e), kn, kt, etat_ratio, mu, 0.0,
                scratch, 0,
                frictional, False)
            pair_i[m] = i
            pair_j[m] = j
            branch[m, 0] = d0
            branch[m, 1] = d1
            branch[m, 2] = d2
            force[m, 0] = fx
            force[m, 1] = fy
            force[m, 2] = fz
            normal[m] = fn
            overlap[m] = rsum - dist
            m += 1
    return m
