"""Kernels for the two plates of the seed's scenes and the force-plate recorder.

* The **force plate** is a set of fixed particles (the rough static bottom
  plate).  The force the flow exerts on it is the sum of the contact forces
  on those particles, also kept per tile of a grid (``plate_tile``), so any
  sub-area can be re-aggregated later.
* The **top plate** is a rigid set of particles moving together with the
  velocity ``rigid[0:3]``: x prescribed (the shearing velocity), y following
  Newton's law under the contact force, the applied load ``rigid[4]`` (minus
  the confining pressure times the plate area) and a linear damper, z zero.
  The damper acts on ``v_y - v_slow``, where ``v_slow`` is the plate's
  velocity low-passed over a time ``tau`` (an exponential moving average):
  it damps the plate's ringing on the bed (periods << tau) but carries no
  load while the bed slowly dilates or compacts (time scales >> tau).
  ``tau = 0`` (rate 0) keeps ``v_slow = 0``: a plain damper on ``v_y``.
  The plate may also carry a **tuned mass damper** (a dynamic vibration
  absorber; Den Hartog 1956, *Mechanical Vibrations*, ch. 3): a point
  mass ``m_a`` moving in y only, tied to the plate by a spring ``k_a`` and
  a dashpot ``c_a``.  With ``u = y_a - y_plate`` the pair obeys

      M dv/dt   = ... + k_a u + c_a (v_a - v),
      m_a dv_a/dt = -(k_a u + c_a (v_a - v)),   du/dt = v_a - v,

  integrated with the same velocity-Verlet half kicks and drift as the
  plate.  The absorber carries no static load (no gravity acts on it), so
  below its tuning frequency it only adds ``m_a`` to the plate's inertia.
  ``m_a = 0`` switches it off.

Layout of ``rigid`` (float64, 19): ``[vx, vy, vz, mass, applied_fy, damping,
shift_x, shift_y, shift_z, height, contact_fx, contact_fy, v_slow,
1/tau, m_a, k_a, c_a, u, v_a]`` in SI units; ``shift`` is the displacement
since the last neighbour-list build, ``height`` the total y displacement
since the plate was set, ``contact_f*`` the contact force on the plate at
the last step.
"""

#: Length of the ``rigid`` state array of the top plate.
RIGID_SIZE = 19

from .._numba import SERIAL, njit
from .neighbours import half_box, min_image

__all__ = ["RIGID_SIZE", "tile_forces", "rigid_contact_force", "rigid_half_kick", "move_rigid",
           "wall_kinematics"]


@njit(**SERIAL)
def tile_forces(f, plate_idx, plate_tile, out):
    """Add the force on each force-plate particle to its tile, ``out (ntiles, 3)`` [N]."""
    for k in range(plate_idx.shape[0]):
        i = plate_idx[k]
        t = plate_tile[k]
        out[t, 0] += f[i, 0]
        out[t, 1] += f[i, 1]
        out[t, 2] += f[i, 2]


@njit(**SERIAL)
def rigid_contact_force(f, rigid_idx, rigid):
    """Store the summed contact force on the top plate in ``rigid[10:12]`` [N]."""
    fx = 0.0
    fy = 0.0
    for k in range(rigid_idx.shape[0]):
        i = rigid_idx[k]
        fx += f[i, 0]
        fy += f[i, 1]
    rigid[10] = fx
    rigid[11] = fy


@njit(**SERIAL)
def rigid_half_kick(rigid, dt):
    """Half kick of the plate's y velocity, M dv/dt = F_c + F_applied - c (v - v_slow)
    + F_a, and of its absorber's, m_a dv_a/dt = -F_a, with F_a = k_a u + c_a (v_a - v)."""
    force = rigid[11] + rigid[4] - rigid[5] * (rigid[1] - rigid[12])
    if rigid[14] > 0.0:
        absorber = rigid[15] * rigid[17] + rigid[16] * (rigid[18] - rigid[1])
        force += absorber
        rigid[18] -= 0.5 * dt * absorber / rigid[14]
    rigid[1] += 0.5 * dt * force / rigid[3]


@njit(**SERIAL)
def move_rigid(x, v, rigid_idx, rigid, dt, box, periodic):
    """Drift the top plate by ``dt v``; its particles carry the plate velocity.

    Also advances the slow velocity, ``v_slow += min(1, dt / tau) (v_y - v_slow)``,
    and the absorber's stretch, ``u += dt (v_a - v_y)``.
    """
    rigid[12] += min(1.0, dt * rigid[13]) * (rigid[1] - rigid[12])
    if rigid[14] > 0.0:
        rigid[17] += dt * (rigid[18] - rigid[1])
    for a in range(3):
        d = dt * rigid[a]
        rigid[6 + a] += d
        if a == 1:
            rigid[9] += d
    for k in range(rigid_idx.shape[0]):
        i = rigid_idx[k]
        for a in range(3):
            xa = x[i, a] + dt * rigid[a]
            if periodic[a]:
                if xa < 0.0:
                    xa += box[a]
                elif xa >= box[a]:
                    xa -= box[a]
            x[i, a] = xa
            v[i, a] = rigid[a]


@njit(**SERIAL)
def wall_kinematics(x, v, radius, invm, on_plate, start, nbr, box, periodic, mark, stamp, out):
    """Velocity moments of the free particles touching the force plate.

    ``out`` (7,) receives ``[count, sum v_x, sum v_y, sum v_z, sum v_x^2,
    sum v_y^2, sum v_z^2]`` [-, m s^-1, m^2 s^-2]; each touching particle is
    counted once (``mark`` holds the last ``stamp`` that counted it).
    """
    for q in range(7):
        out[q] = 0.0
    hbox = half_box(box, periodic)
    for i in range(start.shape[0] - 1):
        for k in range(start[i], start[i + 1]):
            j = nbr[k]
            if on_plate[i] == on_plate[j]:
                continue
            p = j if on_plate[i] else i
            if invm[p] == 0.0 or mark[p] == stamp:
                continue
            d2 = 0.0
            for a in range(3):
                d = min_image(x[j, a] - x[i, a], box[a], hbox[a])
                d2 += d * d
            rsum = radius[i] + radius[j]
            if d2 < rsum * rsum:
                mark[p] = stamp
                out[0] += 1.0
                for a in range(3):
                    out[1 + a] += v[p, a]
                    out[4 + a] += v[p, a] * v[p, a]
