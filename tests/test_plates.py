"""Force-plate and top-plate kernels at single points."""
import numpy as np
import pytest

from basalseis.dem.neighbours import build, cells_for
from basalseis.dem.plates import rigid_half_kick, tile_forces, wall_kinematics

D = 0.005
R = D / 2


def test_wall_kinematics_counts_each_touching_grain_once():
    """Grain A touches two plate spheres, B one, C none: count 2, moments of A and B."""
    box = np.array([0.05, 0.05, 0.05])
    periodic = np.array([True, False, True])
    plate = [[0.010, R, 0.025], [0.010 + D, R, 0.025]]
    a = [0.010 + D / 2, R + 0.999 * np.sqrt(D**2 - (D / 2) ** 2), 0.025]  # on both
    b = [0.030, R, 0.025 + 0.999 * D]   # beside nothing but the third plate sphere
    c = [0.040, 0.03, 0.040]            # in the air
    x = np.array(plate + [[0.030, R, 0.025]] + [a, b, c])
    fixed = np.array([True, True, True, False, False, False])
    radius = np.full(6, R)
    invm = np.where(fixed, 0.0, 1.0)
    on_plate = fixed.copy()
    v = np.zeros((6, 3))
    v[3] = (1.0, -2.0, 0.5)
    v[4] = (3.0, 0.0, -1.5)
    v[5] = (9.0, 9.0, 9.0)
    start, nbr, _ = build(x, radius, fixed, box, periodic, cells_for(box, 2 * R + 1e-4), 1e-4,
                          np.zeros(1, np.int64), np.zeros(0, np.int32), np.zeros((0, 3)), False)
    out = np.zeros(7)
    wall_kinematics(x, v, radius, invm, on_plate, start, nbr, box, periodic,
                    np.zeros(6, np.int64), 1, out)
    assert out[0] == 2
    np.testing.assert_allclose(out[1:4], v[3] + v[4])
    np.testing.assert_allclose(out[4:7], v[3] ** 2 + v[4] ** 2)


def test_tile_forces_sum_by_tile():
    f = np.arange(12, dtype=float).reshape(4, 3)
    out = np.zeros((2, 3))
    tile_forces(f, np.array([0, 1, 3]), np.array([1, 0, 1]), out)
    np.testing.assert_array_equal(out[0], f[1])
    np.testing.assert_array_equal(out[1], f[0] + f[3])


def test_rigid_half_kick_is_newtons_law():
    """M dv/dt = F_c + F_applied - c v: one half kick adds dt/2 times that over M."""
    rigid = np.zeros(12)
    rigid[1] = 0.2            # v_y [m/s]
    rigid[3] = 0.5            # M [kg]
    rigid[4] = -3.0           # -P A [N]
    rigid[5] = 4.0            # damper [N s/m]
    rigid[11] = 5.0           # contact force [N]
    dt = 1e-4
    rigid_half_kick(rigid, dt)
    assert rigid[1] == pytest.approx(0.2 + 0.5 * dt * (5.0 - 3.0 - 4.0 * 0.2) / 0.5, rel=1e-14)
