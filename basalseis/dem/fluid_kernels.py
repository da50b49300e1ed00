"""Kernels of the fluid coupling: a y-resolved, horizontally averaged liquid.

The user-facing side (what is resolved, what is averaged, the seed's quirks)
is documented in :mod:`basalseis.dem.fluid`.  Here are the equations as
discretised.

Grid and kernel
---------------
``K`` slabs of height ``h`` cover ``0 <= y <= L_y``; slab ``k`` has centre
``y_k = (k + 1/2) h`` and volume ``nu_k = A h`` (A = Lx Lz).  A grain at
height y is shared between the two nearest slab centres with linear (tent)
weights ``K(y, y_k)`` summing to one; weights that would fall outside the
box are folded into the first or last slab.  The same weights deposit grain
quantities on slabs and interpolate slab fields to grains (seed Eq.
EXCHANGE), so what one phase gives, the other receives exactly.  The
fluid's no-slip floor is at y = 0 whatever walls the system has.

Per DEM step (:func:`fluid_forces`)
-----------------------------------
For every grain i (volume V_i, velocity v_i at the half step), with slab
fields interpolated at y_i::

    F_d,i = (beta / eps_s)_i V_i (u_f - v_i)           (Eq. FD, drag part)
    F_i   = F_d,i - V_i dP/dy e_y                       (Eq. FD)

``(beta / eps_s)`` comes from :func:`exchange_per_solid` (Gidaspow, Eq.
GID).  F_i acts on free grains; frozen plate grains feel nothing (their
motion is prescribed) but still drag on the fluid.  The impulse
``dt K(y_i, y_k) F_d,i`` of every grain is added to slab k's account J_k.
Frozen grains' impulse is also summed in ``diag[D_FIXED_*]``: it is
momentum the plates take from the fluid (an external force on the
grains-plus-fluid system, like the floor's viscous stress).

Per fluid step (:func:`fluid_step`, every ``n_sub`` DEM steps, time T)
----------------------------------------------------------------------
Momentum of slab k along x and z, ``M_k = rho_f eps_f,k nu_k u_k``::

    M_k += -J_k + T A (tau_{k+1/2} - tau_{k-1/2}) - T A (Phi_{k+1/2} - Phi_{k-1/2})
           + T rho_f eps_f,k nu_k g

with the viscous stress ``tau = eta_f eps_f (u_{k+1} - u_k) / h`` (no slip
at y = 0, distance h/2; free slip at the top of the box) and the advective
flux ``Phi = rho_f (eps_f u_y)_face u_upwind``: the seed's Eq. FLUID
averaged over x and z, explicit in time.  Interior fluxes cancel in pairs,
so the fluid's momentum changes by exactly minus what the grains received
(free and frozen), plus the floor's stress and gravity (kept in ``diag``
for checks).  Then the
new solid fraction and solid volume flux ``q_k = sum K V v_y / nu_k`` are
deposited, and::

    u_k = M_k / (rho_f eps_f,k nu_k),   u_y,k = -q_k / eps_f,k,
    dP/dy_k = rho_f g_y - J_y,k / (T nu_k eps_f,k)

(continuity of two incompressible phases over an impermeable floor, and
the fluid's vertical momentum balance without inertia).

Stability: the explicit fluid update needs the sum of the slab's drag
relaxation ``T sum(K beta V/eps_s) / (rho_f eps_f nu_k)``, its viscous
number ``T eta_f (eps_f,lo + eps_f,hi) / (rho_f eps_f h^2)`` (faces; the
floor at distance h/2 counts double) and its advective Courant number
``T |q| / (eps_f h)`` to stay below 1; the step checks it and stops with
status 5 otherwise.

Layouts
-------
``params`` (float64, ``P_SIZE``): see the ``P_*`` indices.
``cells`` (float64, (K, ``C_SIZE``)): see the ``C_*`` indices.
``diag`` (float64, ``D_SIZE``): see the ``D_*`` indices.
"""
import math

import numpy as np

from .._numba import KERNEL, SERIAL, njit

__all__ = ["P_SIZE", "C_SIZE", "D_SIZE", "ERGUN_LIMIT", "NEWTON_REYNOLDS", "MIN_FLUID_FRACTION",
           "drag_coefficient", "exchange_per_solid", "slab_weights", "deposit", "fluid_forces",
           "fluid_step", "new_state"]

# params
P_RHO, P_ETA, P_H, P_AREA, P_NSUB, P_EPS_MIN = range(6)
P_SIZE = 6
# cells
(C_EPS_S, C_UX, C_UY, C_UZ, C_DPDY, C_MX, C_MZ, C_JX, C_JY, C_JZ, C_FLUX, C_COEF,
 C_EPS_F) = range(13)
C_SIZE = 13
# diag: floor's viscous impulse on the fluid (x, y, z) [N s], gravity
# impulse on the fluid (x, y, z) [N s], fluid steps, time since the last
# fluid step [s], largest stability number of the last fluid step, impulse
# of the fixed grains (plates) on the fluid (x, y, z) [N s]
(D_WALL_X, D_WALL_Y, D_WALL_Z, D_GRAV_X, D_GRAV_Y, D_GRAV_Z, D_STEPS, D_TIME,
 D_STABILITY, D_FIXED_X, D_FIXED_Y, D_FIXED_Z) = range(12)
D_SIZE = 12

#: Fluid fraction at or below which Gidaspow's law uses Ergun's equation.
ERGUN_LIMIT = 0.8
#: Reynolds number above which C_D = 0.44 (seed Eq. CD).
NEWTON_REYNOLDS = 1000.0
#: Smallest fluid fraction a slab may take: a floor against empty pores of
#: the particle-to-slab kernel in the frozen plates (a dense random packing
#: leaves eps_f >= 0.36; the floor only acts on over-filled plate slabs).
MIN_FLUID_FRACTION = 0.2


@njit(**KERNEL)
def drag_coefficient(re):
    """Schiller--Naumann C_D (seed Eq. CD); ``re`` > 0."""
    if re < NEWTON_REYNOLDS:
        return 24.0 / re * (1.0 + 0.15 * re**0.687)
    return 0.44


@njit(**KERNEL)
def exchange_per_solid(ef, slip, d, rho, eta):
    """beta / eps_s of Gidaspow's law (seed Eq. GID as published) [kg m^-3 s^-1].

    ``ef`` fluid fraction, ``slip`` |u_f - v| [m/s], ``d`` diameter [m],
    ``rho`` fluid density [kg/m^3], ``eta`` viscosity [Pa s].  Divided by
    eps_s so that a lone grain (eps_s -> 0) keeps its finite drag.
    """
    es = 1.0 - ef
    if ef <= ERGUN_LIMIT:
        return 150.0 * es * eta / (ef * d * d) + 1.75 * rho * slip / d
    re = rho * ef * slip * d / eta
    if re > 0.0:
        cd_w = drag_coefficient(re) * slip
    else:
        cd_w = 24.0 * eta / (rho * ef * d)  # Stokes limit of C_D |w|
    return 0.75 * cd_w * rho * ef / d * ef ** -2.65


@njit(**KERNEL)
def slab_weights(y, h, nslab):
    """Tent weights of height ``y`` [m] on slab centres: (k0, k1, w0, w1)."""
    s = y / h - 0.5
    k0 = int(math.floor(s))
    frac = s - k0
    k1 = k0 + 1
    if k0 < 0:
        k0 = 0
    if k1 < 0:
        k1 = 0
    if k0 > nslab - 1:
        k0 = nslab - 1
    if k1 > nslab - 1:
        k1 = nslab - 1
    return k0, k1, 1.0 - frac, frac


@njit(**SERIAL)
def deposit(x, v, radius, params, cells):
    """Solid fraction, fluid fraction and solid volume flux of every slab."""
    h = params[P_H]
    vol = params[P_AREA] * h
    nslab = cells.shape[0]
    for k in range(nslab):
        cells[k, C_EPS_S] = 0.0
        cells[k, C_FLUX] = 0.0
    for i in range(x.shape[0]):
        r = radius[i]
        vp = 4.0 / 3.0 * math.pi * r * r * r
        k0, k1, w0, w1 = slab_weights(x[i, 1], h, nslab)
        cells[k0, C_EPS_S] += w0 * vp
        cells[k1, C_EPS_S] += w1 * vp
        cells[k0, C_FLUX] += w0 * vp * v[i, 1]
        cells[k1, C_FLUX] += w1 * vp * v[i, 1]
    for k in range(nslab):
        cells[k, C_EPS_S] /= vol
        cells[k, C_FLUX] /= vol
        cells[k, C_EPS_F] = max(1.0 - cells[k, C_EPS_S], params[P_EPS_MIN])


@njit(**SERIAL)
def fluid_forces(x, v, radius, fixed, params, cells, fext, dt, diag):
    """Fluid force on every free grain into ``fext`` (N, 3) [N]; slab accounts.

    ``dt`` > 0 adds each grain's drag impulse to ``cells[:, C_J*]`` [N s],
    its time-integrated drag coefficient ``dt beta V / eps_s`` to
    ``cells[:, C_COEF]`` [kg], and the fixed grains' impulse (the momentum
    the plates take from the fluid, with opposite sign) to
    ``diag[D_FIXED_*]``; ``dt = 0`` only evaluates forces.
    """
    rho = params[P_RHO]
    eta = params[P_ETA]
    h = params[P_H]
    nslab = cells.shape[0]
    for i in range(x.shape[0]):
        r = radius[i]
        vp = 4.0 / 3.0 * math.pi * r * r * r
        k0, k1, w0, w1 = slab_weights(x[i, 1], h, nslab)
        ef = w0 * cells[k0, C_EPS_F] + w1 * cells[k1, C_EPS_F]
        rx = w0 * cells[k0, C_UX] + w1 * cells[k1, C_UX] - v[i, 0]
        ry = w0 * cells[k0, C_UY] + w1 * cells[k1, C_UY] - v[i, 1]
        rz = w0 * cells[k0, C_UZ] + w1 * cells[k1, C_UZ] - v[i, 2]
        slip = math.sqrt(rx * rx + ry * ry + rz * rz)
        coef = exchange_per_solid(ef, slip, 2.0 * r, rho, eta) * vp
        fx = coef * rx
        fy = coef * ry
        fz = coef * rz
        if fixed[i]:
            fext[i, 0] = 0.0
            fext[i, 1] = 0.0
            fext[i, 2] = 0.0
            if dt > 0.0:
                diag[D_FIXED_X] -= dt * fx
                diag[D_FIXED_Y] -= dt * fy
                diag[D_FIXED_Z] -= dt * fz
        else:
            dpdy = w0 * cells[k0, C_DPDY] + w1 * cells[k1, C_DPDY]
            fext[i, 0] = fx
            fext[i, 1] = fy - vp * dpdy
            fext[i, 2] = fz
        if dt > 0.0:
            cells[k0, C_JX] += dt * w0 * fx
            cells[k0, C_JY] += dt * w0 * fy
            cells[k0, C_JZ] += dt * w0 * fz
            cells[k1, C_JX] += dt * w1 * fx
            cells[k1, C_JY] += dt * w1 * fy
            cells[k1, C_JZ] += dt * w1 * fz
            cells[k0, C_COEF] += dt * w0 * coef
            cells[k1, C_COEF] += dt * w1 * coef


@njit(**SERIAL)
def _advance_momentum(params, cells, gravity, span, col_m, col_u, col_j, axis, diag, d_wall):
    """Explicit update of one horizontal momentum component over ``span`` [s]."""
    rho = params[P_RHO]
    eta = params[P_ETA]
    h = params[P_H]
    area = params[P_AREA]
    vol = area * h
    nslab = cells.shape[0]
    # fluxes through the faces, computed from the old velocities first
    for k in range(nslab):
        cells[k, col_m] -= cells[k, col_j]
        cells[k, col_m] += span * rho * cells[k, C_EPS_F] * vol * gravity[axis]
    # bottom wall: no slip at y = 0, at distance h/2 from the first centre
    tau_b = eta * cells[0, C_EPS_F] * cells[0, col_u] / (0.5 * h)
    cells[0, col_m] -= span * area * tau_b
    diag[d_wall] -= span * area * tau_b
    for k in range(nslab - 1):
        ef_face = 0.5 * (cells[k, C_EPS_F] + cells[k + 1, C_EPS_F])
        tau = eta * ef_face * (cells[k + 1, col_u] - cells[k, col_u]) / h
        # volume flux of fluid upwards through the face, eps_f u_y = -q
        flux = -0.5 * (cells[k, C_FLUX] + cells[k + 1, C_FLUX])
        up = cells[k, col_u] if flux > 0.0 else cells[k + 1, col_u]
        transfer = span * area * (tau - rho * flux * up)
        cells[k, col_m] += transfer
        cells[k + 1, col_m] -= transfer


@njit(**SERIAL)
def fluid_step(x, v, radius, params, cells, gravity, diag, status):
    """One fluid step over the time ``diag[D_TIME]`` accumulated since the last.

    Returns nothing; on an unstable step ``status[0] = 5`` and ``status[2]``
    is the slab.
    """
    span = diag[D_TIME]
    if span <= 0.0:
        return
    rho = params[P_RHO]
    h = params[P_H]
    vol = params[P_AREA] * h
    nslab = cells.shape[0]
    eta = params[P_ETA]
    worst = 0.0
    for k in range(nslab):
        ef = cells[k, C_EPS_F]
        # drag relaxation of the slab, plus explicit viscous diffusion through
        # its two faces (the floor counts double: distance h/2) and advection
        drag = cells[k, C_COEF] / (rho * ef * vol)
        ef_lo = 2.0 * ef if k == 0 else 0.5 * (ef + cells[k - 1, C_EPS_F])
        ef_hi = 0.0 if k == nslab - 1 else 0.5 * (ef + cells[k + 1, C_EPS_F])
        viscous = span * eta * (ef_lo + ef_hi) / (rho * ef * h * h)
        advective = span * abs(cells[k, C_FLUX]) / (ef * h)
        number = drag + viscous + advective
        if number > worst:
            worst = number
            if worst >= 1.0 and status[0] == 0:
                status[0] = 5
                status[2] = k
    diag[D_STABILITY] = worst
    mass = 0.0
    for k in range(nslab):
        mass += rho * cells[k, C_EPS_F] * vol
    diag[D_GRAV_X] += span * mass * gravity[0]
    diag[D_GRAV_Z] += span * mass * gravity[2]
    _advance_momentum(params, cells, gravity, span, C_MX, C_UX, C_JX, 0, diag, D_WALL_X)
    _advance_momentum(params, cells, gravity, span, C_MZ, C_UZ, C_JZ, 2, diag, D_WALL_Z)
    # vertical: pressure gradient from the mean drag on the fluid over the span
    for k in range(nslab):
        cells[k, C_DPDY] = rho * gravity[1] - cells[k, C_JY] / (span * vol * cells[k, C_EPS_F])
    deposit(x, v, radius, params, cells)
    for k in range(nslab):
        m_f = rho * cells[k, C_EPS_F] * vol
        cells[k, C_UX] = cells[k, C_MX] / m_f
        cells[k, C_UZ] = cells[k, C_MZ] / m_f
        cells[k, C_UY] = -cells[k, C_FLUX] / cells[k, C_EPS_F]
        cells[k, C_JX] = 0.0
        cells[k, C_JY] = 0.0
        cells[k, C_JZ] = 0.0
        cells[k, C_COEF] = 0.0
    diag[D_STEPS] += 1.0
    diag[D_TIME] = 0.0


def new_state(x, v, radius, box, density, viscosity, slab_height, n_sub, gravity):
    """Arrays of a fluid at rest with a hydrostatic pressure gradient.

    Returns
    -------
    params (P_SIZE,), cells (K, C_SIZE), diag (D_SIZE,)
    """
    nslab = max(1, int(round(box[1] / slab_height)))
    h = box[1] / nslab
    params = np.zeros(P_SIZE)
    params[P_RHO] = density
    params[P_ETA] = viscosity
    params[P_H] = h
    params[P_AREA] = box[0] * box[2]
    params[P_NSUB] = n_sub
    params[P_EPS_MIN] = MIN_FLUID_FRACTION
    cells = np.zeros((nslab, C_SIZE))
    deposit(x, v, radius, params, cells)
    cells[:, C_DPDY] = density * gravity[1]
    cells[:, C_UY] = -cells[:, C_FLUX] / cells[:, C_EPS_F]
    diag = np.zeros(D_SIZE)
    return params, cells, diag
