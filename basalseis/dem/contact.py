"""Contact law for one pair: linear spring--dashpot with Coulomb friction.

Each kernel acts on one contact and scalars, so the physics can be tested at a
single point (``tests/test_contact.py``) and lifted to the whole system by the
loops in :mod:`basalseis.dem.engine`.

Conventions (one contact between particle ``i`` and ``j``, or ``i`` and a wall):

* ``n`` is the unit vector from the centre of ``i`` towards the centre of
  ``j`` (towards the wall), ``delta = r_i + r_j - |x_j - x_i| > 0`` the overlap.
* ``v_rel = v_i - v_j`` and ``v_n = v_rel . n`` (positive while approaching).
* The scalar normal force ``F_n = kn delta + eta_n v_n`` is positive when
  repulsive; the force on ``i`` is ``-F_n n + F_t`` and ``j`` receives the
  opposite (seed Eq. FC).
* ``F_n`` is *not* clamped at zero: as in MFiX, the dashpot's attractive tail
  near the end of a contact is kept, so a binary collision rebounds with
  restitution exactly ``e_n`` in the continuum limit (clamping ``F_n >= 0``
  would raise e = 0.6 to about 0.63).  The contact ends when the overlap
  ``delta`` returns to zero; its tangential history is then discarded.
* Each listed pair carries a flag ``touch``: whether it overlapped at the
  last time step.  A pair that overlaps now and did not then is *fresh*: only
  then is the onset correction of :func:`onset_weights` tried.  A pair that
  overlapped then and not now has just separated: only then is the end
  correction of :func:`end_correction` applied and its tangential history
  discarded.  (The flag replaces a geometric test on every pair out of
  contact; it is carried across list rebuilds like the history.)
* Tangential history (Cundall & Strack 1979): the spring displacement ``xi``
  is rotated into the current tangent plane keeping its length (as LAMMPS'
  ``granular`` pair style does; ``gran/hooke/history`` only projects it, which
  shortens it at second order in the normal's tilt per step), incremented by
  ``v_t dt``, and
  ``F_t = -kt xi - eta_t v_t``.  If ``|F_t| > mu |F_n|`` the force is scaled
  to the cap and the spring is reset to match it,
  ``xi = -(F_t + eta_t v_t) / kt`` (MFiX / LAMMPS convention, ``F_n``
  including its dashpot part).
"""
import math

from .._numba import KERNEL, njit

__all__ = ["normal_force", "onset_weights", "end_correction", "tangential_force",
           "damping_coefficient", "contact"]


@njit(**KERNEL)
def normal_force(delta, vn, kn, eta_n):
    """Scalar normal contact force, Eq. FC of the seed [N].

    Parameters
    ----------
    delta : float
        Overlap [m] (> 0 in contact).
    vn : float
        Normal relative velocity ``(v_i - v_j) . n`` [m s^-1], positive while
        the particles approach.
    kn : float
        Normal stiffness [N m^-1].
    eta_n : float
        Normal damping coefficient [N s m^-1].

    Returns
    -------
    float
        F_n = kn delta + eta_n v_n, positive when repulsive (not clamped).
    """
    return kn * delta + eta_n * vn


@njit(**KERNEL)
def onset_weights(delta, un, dt):
    """Weights of the spring and dashpot at the first step of a contact.

    A contact starts (and ends) part-way through a step, where the dashpot
    force ``eta v`` jumps and the spring force ``kn delta`` has a kink.
    Velocity Verlet integrates forces with the trapezoidal rule, which turns
    the jump into an impulse error of order ``eta v dt`` and the kink into one
    of order ``kn v dt^2`` per contact edge: uncorrected, the restitution of a
    strongly damped collision (e_n = 0.05) is off by several per cent at
    dt_factor 100, depending on where in the step the contact starts and
    ends, and elastic collisions exchange energy at order (omega dt)^2.

    If the contact began a time ``tau`` (0 < tau <= dt) before this sample,
    weighting this sample's dashpot by ``1/2 + tau/dt`` and its spring by
    ``(1 + tau/dt)/2`` makes the two trapezoid intervals that share it
    integrate the true (jumping / linearly rising) forces exactly for a
    contact at constant velocity.  The onset is recognised from the overlap
    one step ago, ``delta - u_n dt <= 0`` (exact for the positions of velocity
    Verlet), and ``tau = delta / u_n``.  The end of a contact is treated by
    :func:`end_correction`.  Both are our addition to the seed/MFiX model
    (MFiX integrates with first-order Euler and carries the O(dt) error);
    they vanish as dt -> 0.

    Parameters
    ----------
    delta : float
        Overlap [m], > 0.
    un : float
        Normal approach velocity over the step just taken [m s^-1].
    dt : float
        Time step [s]; 0 (a force evaluation without a step) gives (1, 1).

    Returns
    -------
    (float, float)
        Spring weight in (1/2, 1] and dashpot weight in (1/2, 3/2]; (1, 1)
        away from the onset.
    """
    if dt > 0.0 and un > 0.0 and delta <= un * dt:
        frac = delta / (un * dt)
        return 0.5 * (1.0 + frac), 0.5 + frac
    return 1.0, 1.0


@njit(**KERNEL)
def end_correction(gap, un, kn, eta_n, dt):
    """Impulse correction at the first sample after a contact ended [N].

    At the first sample after the overlap vanished (``gap >= 0`` now, an
    overlap ``delta_m = -u_n dt - gap > 0`` one step ago, ``u_n < 0`` while
    separating) the contact ended ``tau_e = delta_m / (-u_n)`` (in (0, dt])
    after the previous sample.  The trapezoidal rule integrated the last
    in-contact sample's forces over a whole step; a scalar normal force

        G = kn delta_m (tau_e/dt - 1)/2 + eta_n u_n (tau_e/dt - 1/2)

    at this sample (along the same normal, although the grains no longer
    touch) makes the impulse exact for a contact at constant velocity, as
    :func:`onset_weights` does at the onset.

    Parameters
    ----------
    gap : float
        Current surface separation [m], >= 0.
    un : float
        Normal approach velocity over the step just taken [m s^-1].
    kn : float
        Normal stiffness [N m^-1].
    eta_n : float
        Normal damping coefficient [N s m^-1].
    dt : float
        Time step [s].

    Returns
    -------
    float
        Scalar normal force (positive repulsive) [N]; 0 unless the contact
        ended during the last step.
    """
    if dt > 0.0 and un < 0.0:
        delta_m = -un * dt - gap
        if delta_m > 0.0:
            frac = delta_m / (-un * dt)
            return 0.5 * kn * delta_m * (frac - 1.0) + eta_n * un * (frac - 0.5)
    return 0.0


@njit(**KERNEL)
def tangential_force(hist, k, nx, ny, nz, vtx, vty, vtz, utx, uty, utz, fn, kt, eta_t, mu,
                     dt):
    """Tangential spring--dashpot force with a Coulomb cap; updates history.

    Parameters
    ----------
    hist : float64 array (M, 3)
        Tangential spring displacements of all contacts [m]; row ``k`` is
        read, and updated in place when ``dt > 0`` (a force evaluation
        with ``dt = 0`` leaves it untouched).
    k : int
        Row of this contact.
    nx, ny, nz : float
        Contact normal (unit, from i to j).
    vtx, vty, vtz : float
        Tangential relative velocity of the contact points at the force
        instant [m s^-1] (drives the dashpot).
    utx, uty, utz : float
        Tangential relative velocity over the step that just ended (the
        half-step velocity of velocity Verlet) [m s^-1]; the spring is
        stretched by ``u_t dt``, consistently with the positions.
    fn : float
        Scalar normal force [N] (its magnitude sets the cap).
    kt : float
        Tangential stiffness [N m^-1].
    eta_t : float
        Tangential damping coefficient [N s m^-1].
    mu : float
        Coulomb friction coefficient.
    dt : float
        Time step [s].

    Returns
    -------
    (float, float, float)
        Tangential force on particle ``i`` [N].
    """
    # rotate the stored displacement into the current tangent plane, keep |xi|
    sx = hist[k, 0]
    sy = hist[k, 1]
    sz = hist[k, 2]
    proj = sx * nx + sy * ny + sz * nz
    if proj != 0.0:
        old = sx * sx + sy * sy + sz * sz
        sx -= proj * nx
        sy -= proj * ny
        sz -= proj * nz
        new = old - proj * proj
        if new > 0.0:
            # sqrt(old/new) = 1 + p^2/(2 new) + O(p^4/new^2); p/|xi| is the tilt of
            # the contact normal in one step (~1e-5), so the series is exact here
            scale = 1.0 + 0.5 * proj * proj / new
            sx *= scale
            sy *= scale
            sz *= scale
    sx += utx * dt
    sy += uty * dt
    sz += utz * dt
    ftx = -kt * sx - eta_t * vtx
    fty = -kt * sy - eta_t * vty
    ftz = -kt * sz - eta_t * vtz
    ft2 = ftx * ftx + fty * fty + ftz * ftz
    cap = mu * abs(fn)
    if ft2 > cap * cap:
        ratio = cap / math.sqrt(ft2)
        ftx *= ratio
        fty *= ratio
        ftz *= ratio
        inv_kt = 1.0 / kt
        sx = -(ftx + eta_t * vtx) * inv_kt
        sy = -(fty + eta_t * vty) * inv_kt
        sz = -(ftz + eta_t * vtz) * inv_kt
    if dt > 0.0:
        hist[k, 0] = sx
        hist[k, 1] = sy
        hist[k, 2] = sz
    return ftx, fty, ftz


@njit(**KERNEL)
def damping_coefficient(inv_mass_sum, kn, c_e):
    """Normal damping coefficient ``eta_n = c_e sqrt(m_eff kn)`` [N s m^-1].

    ``inv_mass_sum`` is ``1/m_i + 1/m_j`` [kg^-1] (``1/m_i`` against a fixed
    particle or a wall); ``c_e`` the factor of
    :func:`basalseis.dem.material.damping_factor` (seed Eq. DAMP, pi^2
    version).
    """
    return c_e * math.sqrt((1.0 / inv_mass_sum) * kn)


@njit(**KERNEL)
def contact(nx, ny, nz, delta, vrx, vry, vrz, wsx, wsy, wsz, urx, ury, urz, usx, usy, usz,
            eta_n, kn, kt, etat_ratio, mu, dt, hist, k, frictional, fresh):
    """Full contact force of one pair (normal + tangential) [N].

    Parameters
    ----------
    nx, ny, nz : float
        Unit normal from i to j.
    delta : float
        Overlap [m], > 0.
    vrx, vry, vrz : float
        ``v_i - v_j`` at the force instant [m s^-1] (for the dashpots).
    wsx, wsy, wsz : float
        ``r_i omega_i + r_j omega_j`` at the force instant [m s^-1] (for a
        wall: ``r_i omega_i``).
    urx, ury, urz, usx, usy, usz : float
        The same two quantities over the step just taken (half-step
        velocities) [m s^-1], which stretch the tangential spring.
    eta_n : float
        Normal damping coefficient [N s m^-1], ``c_e sqrt(m_eff kn)`` (seed
        Eq. DAMP, pi^2 version; :func:`damping_coefficient`), with the
        effective mass ``m_eff = 1/(1/m_i + 1/m_j)`` [kg] (the free
        particle's mass against a fixed particle or a wall).
    kn : float
        Normal stiffness [N m^-1].
    kt : float
        Tangential stiffness [N m^-1].
    etat_ratio : float
        eta_t / eta_n.
    mu : float
        Friction coefficient.
    dt : float
        Time step [s].
    hist : float64 array (M, 3)
        Tangential history (unused and may be empty when not ``frictional``).
    k : int
        History row of this contact.
    frictional : bool
        False skips all tangential work.
    fresh : bool
        The pair did not overlap at the last step: try the onset correction
        (:func:`onset_weights`).  Wall contacts pass True (the geometric test
        inside decides alone).

    Returns
    -------
    fx, fy, fz : float
        Force on ``i`` [N].
    cx, cy, cz : float
        ``n x F_t`` [N]; the torque on ``i`` is ``r_i (n x F_t)`` and on ``j``
        ``r_j (n x F_t)`` [N m].
    fn : float
        Scalar normal force [N].
    """
    vn = vrx * nx + vry * ny + vrz * nz
    un = urx * nx + ury * ny + urz * nz
    if fresh:
        w_spring, w_dashpot = onset_weights(delta, un, dt)
        eta_n *= w_dashpot
        delta_eff = w_spring * delta
    else:
        delta_eff = delta
    fn = normal_force(delta_eff, vn, kn, eta_n)
    fx = -fn * nx
    fy = -fn * ny
    fz = -fn * nz
    cx = 0.0
    cy = 0.0
    cz = 0.0
    if frictional:
        # contact-point velocity: v_rel + (r_i w_i + r_j w_j) x n, tangential part
        vtx = vrx - vn * nx + (wsy * nz - wsz * ny)
        vty = vry - vn * ny + (wsz * nx - wsx * nz)
        vtz = vrz - vn * nz + (wsx * ny - wsy * nx)
        utx = urx - un * nx + (usy * nz - usz * ny)
        uty = ury - un * ny + (usz * nx - usx * nz)
        utz = urz - un * nz + (usx * ny - usy * nx)
        ftx, fty, ftz = tangential_force(hist, k, nx, ny, nz, vtx, vty, vtz, utx, uty, utz,
                                         fn, kt, etat_ratio * eta_n, mu, dt)
        fx += ftx
        fy += fty
        fz += ftz
        cx = ny * ftz - nz * fty
        cy = nz * ftx - nx * ftz
        cz = nx * fty - ny * ftx
    return fx, fy, fz, cx, cy, cz, fn
