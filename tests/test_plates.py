"""Force-plate and top-plate kernels at single points."""
import numpy as np
import pytest
import scipy.signal

from basalseis.dem.neighbours import build, cells_for
from basalseis.dem.plates import RIGID_SIZE, move_rigid, rigid_half_kick, tile_forces, wall_kinematics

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
    start, nbr = build(x, radius, fixed, box, periodic, cells_for(box, 2 * R + 1e-4), 1e-4,
                       np.zeros(1, np.int64), np.zeros(0, np.int32), np.zeros((0, 3)),
                       np.zeros(0, np.bool_), False)[:2]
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
    """M dv/dt = F_c + F_applied - c (v - v_slow): one half kick adds dt/2 times that over M."""
    rigid = np.zeros(RIGID_SIZE)
    rigid[1] = 0.2            # v_y [m/s]
    rigid[3] = 0.5            # M [kg]
    rigid[4] = -3.0           # -P A [N]
    rigid[5] = 4.0            # damper [N s/m]
    rigid[11] = 5.0           # contact force [N]
    rigid[12] = 0.05          # v_slow [m/s]
    dt = 1e-4
    rigid_half_kick(rigid, dt)
    assert rigid[1] == pytest.approx(0.2 + 0.5 * dt * (5.0 - 3.0 - 4.0 * (0.2 - 0.05)) / 0.5, rel=1e-14)


def _plate_on_spring(zeta, rate, creep, kick, periods):
    """The top plate on a linear spring whose anchor moves at ``creep`` [m/s].

    Velocity Verlet with the plate kernels; returns times [s], spring force
    [N] and the plate mode's period [s].
    """
    k, m = 1e6, 4e-3
    period = 2 * np.pi * np.sqrt(m / k)
    dt = period / 200
    rigid = np.zeros(RIGID_SIZE)
    rigid[1], rigid[3], rigid[5] = kick, m, zeta * 2 * np.sqrt(k * m)
    rigid[13] = rate / period
    x, v, idx = np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0, np.int64)
    box, periodic = np.ones(3), np.zeros(3, np.bool_)
    n = int(periods * 200)
    force = np.empty(n)
    rigid[11] = -k * rigid[9]
    for step in range(n):
        rigid_half_kick(rigid, dt)
        move_rigid(x, v, idx, rigid, dt, box, periodic)
        rigid[11] = k * (creep * (step + 1) * dt - rigid[9])
        rigid_half_kick(rigid, dt)
        force[step] = rigid[11]
    return np.arange(1, n + 1) * dt, force, period


def test_slow_velocity_damper_carries_no_creep_load():
    """Anchor creeping at v_c: a plain damper (1/tau = 0) makes the spring carry
    c v_c in the steady state (the plate lags); the damper on v - v_slow
    carries none once several tau have passed (tau = 50 periods here; after
    400 periods the residual is exp(-8) ~ 3e-4 of c v_c, so 1e-2 is loose)."""
    zeta, creep = 0.3, 1e-3
    c = zeta * 2 * np.sqrt(1e6 * 4e-3)
    _, plain, _ = _plate_on_spring(zeta, 0.0, creep, 0.0, 400)
    _, slow, _ = _plate_on_spring(zeta, 1 / 50, creep, 0.0, 400)
    assert plain[-200:].mean() == pytest.approx(c * creep, rel=1e-3)
    assert abs(slow[-200:].mean()) < 1e-2 * c * creep


def test_slow_velocity_damper_damps_ringing():
    """A kicked plate rings at sqrt(k/M); with damping ratio 0.3 its amplitude
    falls by exp(-2 pi 0.3 / sqrt(1 - 0.09)) = 0.138 per period (the high-pass
    on v, corner 1/(2 pi 50) of the mode, changes that by < 1e-4): after three
    (damped) periods, six extrema of |F| later, the peak force is
    0.138^3 = 2.6e-3 of the first one (10 % slack: the dt = T/200 Verlet
    error is ~1 %); without damping it keeps ringing."""
    _, ringing, _ = _plate_on_spring(0.3, 1 / 50, 0.0, 0.01, 4)
    peaks = np.abs(ringing)[scipy.signal.argrelextrema(np.abs(ringing), np.greater)[0]]
    decay = np.exp(-2 * np.pi * 0.3 / np.sqrt(1 - 0.09))
    assert peaks[6] / peaks[0] == pytest.approx(decay**3, rel=0.1)
    _, free, _ = _plate_on_spring(0.0, 1 / 50, 0.0, 0.01, 4)
    assert np.abs(free[-200:]).max() > 0.99 * np.abs(free[:200]).max()


def test_absorber_two_body_motion_is_exact():
    """A free plate (no spring) pushed by a constant force F with an absorber
    tied to it: total momentum M v + m_a v_a = F t to round-off, and the
    stretch u = y_a - y obeys u'' + (c/m_r) u' + (k/m_r) u = -F/M (m_r the
    reduced mass), the damped step response of a 2-body oscillator.
    At dt = T/200 Verlet's phase error, (omega dt)^2 / 24 ~ 4e-5 per period,
    is small against the dashpot's: it sees the half-step velocity, a first-
    order error of about zeta omega dt = 3.1e-3 of the response; 6e-3 of the
    step size bounds it with room."""
    m, ma, k, zeta, force = 4e-3, 1e-3, 1e4, 0.1, -0.2
    mr = m * ma / (m + ma)
    omega = np.sqrt(k / mr)
    c = 2 * zeta * mr * omega
    dt = 2 * np.pi / omega / 200
    rigid = np.zeros(RIGID_SIZE)
    rigid[3], rigid[4], rigid[14], rigid[15], rigid[16] = m, force, ma, k, c
    x, v, idx = np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0, np.int64)
    box, periodic = np.ones(3), np.zeros(3, np.bool_)
    n = 400
    u = np.empty(n)
    for step in range(n):
        rigid_half_kick(rigid, dt)
        move_rigid(x, v, idx, rigid, dt, box, periodic)
        rigid_half_kick(rigid, dt)
        u[step] = rigid[17]
        assert m * rigid[1] + ma * rigid[18] == pytest.approx(force * (step + 1) * dt, rel=1e-12)
    t = np.arange(1, n + 1) * dt
    u_inf = -force / m * mr / k
    wd = omega * np.sqrt(1 - zeta**2)
    exact = u_inf * (1 - np.exp(-zeta * omega * t) * (np.cos(wd * t) + zeta / np.sqrt(1 - zeta**2)
                                                      * np.sin(wd * t)))
    np.testing.assert_allclose(u, exact, atol=6e-3 * abs(u_inf))


def _forced_plate_amplitude(omega, absorber, periods=60):
    """Steady amplitude of a plate (k, M) with a Den Hartog absorber (mu 0.2),
    forced by F0 sin(omega t) through ``rigid[4]``, over its static F0/k."""
    from basalseis.scenes import tune_absorber

    k, m, f0 = 1e6, 4e-3, 1.0
    wp = np.sqrt(k / m)
    dt = 2 * np.pi / max(omega, wp) / 200
    rigid = np.zeros(RIGID_SIZE)
    rigid[3] = m
    if absorber:
        rigid[14:17] = tune_absorber(m, wp / (2 * np.pi), 0.2)
    x, v, idx = np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0, np.int64)
    box, periodic = np.ones(3), np.zeros(3, np.bool_)
    n = int(periods * 2 * np.pi / omega / dt)
    y = np.empty(n)
    for step in range(n):
        rigid[4] = f0 * np.sin(omega * step * dt)
        rigid[11] = -k * rigid[9]
        rigid_half_kick(rigid, dt)
        move_rigid(x, v, idx, rigid, dt, box, periodic)
        rigid[4] = f0 * np.sin(omega * (step + 1) * dt)
        rigid[11] = -k * rigid[9]
        rigid_half_kick(rigid, dt)
        y[step] = rigid[9]
    return np.abs(y[n // 2:]).max() / (f0 / k)


@pytest.mark.parametrize("ratio", [0.85, 1.0, 1.08])
def test_tuned_absorber_matches_two_degree_of_freedom_response(ratio):
    """Plate amplitude under harmonic forcing against the exact 2-DOF
    receptance (Den Hartog ch. 3): |X k / F0| = |k / (k - w^2 M + K_a - K_a^2 /
    (K_a - w^2 m_a))| with K_a = k_a + i w c_a.  At the plate's own frequency
    (ratio 1) the free plate's amplitude grows without bound, the tuned one
    stays below Den Hartog's ~3.3.  The transient decays as exp(-zeta w t),
    zeta ~ 0.1 of the coupled modes: after 30 periods it is < 1e-7.  What is
    left is the dashpot's first-order error (it sees half-step velocities),
    about zeta_a omega dt ~ 0.7 % at dt = T/200 (measured 0.69-0.73 %), under
    the 1 % bound."""
    from basalseis.scenes import tune_absorber

    k, m = 1e6, 4e-3
    wp = np.sqrt(k / m)
    w = ratio * wp
    ma, ka, ca = tune_absorber(m, wp / (2 * np.pi), 0.2)
    kc = ka + 1j * w * ca
    exact = abs(k / (k - w**2 * m + kc - kc**2 / (kc - w**2 * ma)))
    assert exact < 3.34
    assert _forced_plate_amplitude(w, True) == pytest.approx(exact, rel=0.01)
    if ratio == 1.0:
        assert _forced_plate_amplitude(w, False) > 10 * exact


def test_absorber_needs_a_top_plate_and_sane_numbers():
    from basalseis import Material
    from basalseis.dem import System

    sim = System(box=(0.05, 0.05, 0.05), periodic=(True, False, True),
                 material=Material(D, 1050.0))
    sim.add_particles(np.array([[0.01, 0.04, 0.01], [0.03, 0.04, 0.03]]), R, fixed=[True, True])
    with pytest.raises(ValueError, match="no top plate"):
        sim.set_top_plate_absorber(1e-3, 1.0, 0.1)
    sim.set_top_plate([0, 1], velocity_x=0.1, pressure=100.0, mass=1e-3)
    with pytest.raises(ValueError, match="stiffness must be a finite number >= 0"):
        sim.set_top_plate_absorber(1e-3, -1.0, 0.1)
    with pytest.raises(TypeError, match="damping must be a real number"):
        sim.set_top_plate_absorber(1e-3, 1.0, "0.1")
    sim.set_top_plate_absorber(2e-4, 5.0, 0.1)
    assert sim.top_plate_absorber["mass"] == 2e-4 and sim.top_plate_absorber["stretch"] == 0.0
    sim.set_top_plate_absorber(0.0, 5.0, 0.1)  # mass 0 removes it entirely
    assert sim.top_plate_absorber == {"mass": 0.0, "stiffness": 0.0, "damping": 0.0,
                                      "stretch": 0.0, "velocity": 0.0}


def test_damper_setter_keeps_the_motion_and_matches_set_top_plate():
    """A plate ringing on a grain: the damper given later by set_top_plate_damper
    acts exactly like the same damper given to set_top_plate from the start
    (both start v_slow at the plate's velocity, here 0), and bad values name
    the parameter."""
    from basalseis import Material
    from basalseis.dem import System

    def cell():
        sim = System(box=(0.02, 0.05, 0.02), periodic=(True, False, True), gravity=(0.0, 0.0, 0.0),
                     material=Material(D, 1050.0))
        sim.add_particles(np.array([[0.01, R, 0.01]]), R, fixed=[True])            # floor grain
        sim.add_particles(np.array([[0.01, 3 * R - 1e-6, 0.01]]), R)                # grain on it
        sim.add_particles(np.array([[0.01, 5 * R - 2e-6, 0.01]]), R, fixed=[True])  # plate grain
        return sim

    mass, c, tau = 1e-3, 2.0, 1e-4
    with pytest.raises(ValueError, match="no top plate"):
        cell().set_top_plate_damper(c, tau)
    a = cell()
    a.set_top_plate([2], velocity_x=0.0, pressure=1e3, mass=mass)
    with pytest.raises(ValueError, match="damping_time must be a finite number >= 0"):
        a.set_top_plate_damper(c, -1.0)
    with pytest.raises(TypeError, match="damping must be a real number"):
        a.set_top_plate_damper("2", tau)
    a.set_top_plate_damper(c, tau)
    b = cell()
    b.set_top_plate([2], velocity_x=0.0, pressure=1e3, mass=mass, damping=c, damping_time=tau)
    for sim in (a, b):
        sim.run(steps=3000)
    np.testing.assert_array_equal(a.positions, b.positions)
    assert a.top_plate["height"] == b.top_plate["height"] != 0.0
    # set on the moving plate, the slow velocity restarts at the plate's velocity
    v = a.top_plate["velocity"][1]
    assert v != 0.0
    a.set_top_plate_damper(c, tau)
    assert a._rigid[12] == v and a._rigid[5] == c
    a.set_top_plate_damper(np.float32(0.0), 0)  # numpy numbers are numbers
    assert a._rigid[5] == 0.0 and a._rigid[12] == 0.0 and a._rigid[13] == 0.0


@pytest.mark.parametrize("name, value, error, match", [
    ("pressure", -1.0, ValueError, "pressure must be a finite number >= 0 Pa; got -1.0"),
    ("mass", 0.0, ValueError, "mass must be a finite number > 0 kg; got 0.0"),
    ("velocity_x", float("nan"), ValueError, "velocity_x must be a finite number m/s; got nan"),
    ("damping", True, TypeError, "damping must be a real number"),
])
def test_set_top_plate_names_the_bad_parameter_its_unit_and_range(name, value, error, match):
    from basalseis import Material
    from basalseis.dem import System

    sim = System(box=(0.05, 0.05, 0.05), periodic=(True, False, True),
                 material=Material(D, 1050.0))
    sim.add_particles(np.array([[0.01, 0.04, 0.01], [0.03, 0.04, 0.03]]), R, fixed=[True, True])
    kwargs = dict(velocity_x=0.1, pressure=100.0, mass=1e-3)
    kwargs[name] = value
    with pytest.raises(error, match=match):
        sim.set_top_plate([0, 1], **kwargs)
