"""Particle-impact benchmarks after Chung & Ooi (2011), against closed forms.

Chung, Y. C. & Ooi, J. Y. (2011), Benchmark tests for verifying discrete element
modelling codes at particle impact level, Granular Matter 13, 643-656.
For the linear spring-dashpot model the continuum (dt -> 0) results are exact:
restitution e_n, contact duration pi/omega_d (Eq. TCOL), and for oblique
impacts the rigid-body Coulomb (Walton) solution with the model's own normal
impulse.  Tolerances are those of the issue (0.5 % on e_n, 1 % on duration at
dt_factor >= 100); the measured errors are about 10x smaller (see
benchmarks/error_vs_runtime.py).
"""
import math

import numpy as np
import pytest
from scipy.integrate import quad

from basalseis.dem import Material, System

D = 0.005
R = D / 2
RESTITUTIONS = [0.05, 0.3, 0.6, 0.9, 0.99]


def head_on(e, fixed_target, dt_factor=100, phase=0.37, speed=1.0, kn=None, steps_after=3.0):
    """Two spheres (or sphere on a fixed sphere) colliding head on; returns (e, sim)."""
    mat = Material(D, 1050.0, kn=kn, restitution=e, friction=0.0)
    sim = System(box=(0.05, 0.05, 0.05), gravity=(0, 0, 0), material=mat, dt_factor=dt_factor)
    closing = speed if fixed_target else 2 * speed
    gap = closing * sim.dt * (3 + phase)
    v = [[0, 0, 0], [-speed, 0, 0]] if fixed_target else [[speed, 0, 0], [-speed, 0, 0]]
    sim.add_particles([[0.02, 0.025, 0.025], [0.02 + D + gap, 0.025, 0.025]], R,
                      velocity=v, fixed=[fixed_target, False])
    t_c = mat.wall_collision_time if fixed_target else mat.collision_time
    sim.run(duration=t_c * steps_after)
    vel = sim.velocities
    return (vel[1, 0] - vel[0, 0]) / closing, sim


@pytest.mark.parametrize("fixed_target", [False, True], ids=["pair", "fixed-sphere"])
@pytest.mark.parametrize("e", RESTITUTIONS)
def test_restitution_head_on(e, fixed_target):
    rng = np.random.default_rng(int(e * 100) + fixed_target)
    for dt_factor in (100, 100 * (1 + rng.random()), 400):
        measured, _ = head_on(e, fixed_target, dt_factor=dt_factor, phase=rng.random())
        assert measured == pytest.approx(e, rel=5e-3), dt_factor


def contact_duration(sim, i=0, j=1, max_steps=2000):
    """Duration of the overlap of i and j, zero crossings interpolated linearly."""
    t, gap = [], []
    for _ in range(max_steps):
        x = sim.positions
        gap.append(np.linalg.norm(x[j] - x[i]) - sim.radius[i] - sim.radius[j])
        t.append(sim.time)
        if len(gap) > 2 and gap[-1] > 0 and min(gap) < 0:
            break
        sim.run(steps=1)
    gap, t = np.array(gap), np.array(t)
    inside = np.flatnonzero(gap < 0)
    a, b = inside[0], inside[-1]
    t_on = t[a - 1] + (t[a] - t[a - 1]) * gap[a - 1] / (gap[a - 1] - gap[a])
    t_off = t[b] + (t[b + 1] - t[b]) * gap[b] / (gap[b] - gap[b + 1])
    return t_off - t_on


@pytest.mark.parametrize("fixed_target", [False, True], ids=["pair", "fixed-sphere"])
@pytest.mark.parametrize("e", [0.05, 0.6, 0.99])
def test_contact_duration(e, fixed_target):
    mat = Material(D, 1050.0, restitution=e, friction=0.0)
    sim = System(box=(0.05, 0.05, 0.05), gravity=(0, 0, 0), material=mat, dt_factor=100)
    sim.add_particles([[0.02, 0.025, 0.025], [0.02 + D + 3.3 * sim.dt, 0.025, 0.025]], R,
                      velocity=[[0, 0, 0], [-1.0, 0, 0]], fixed=[fixed_target, False])
    expected = mat.wall_collision_time if fixed_target else mat.collision_time
    if not fixed_target:
        sim.velocities = [[0.5, 0, 0], [-0.5, 0, 0]]
    assert contact_duration(sim) == pytest.approx(expected, rel=1e-2)


def normal_impulse_magnitude(mat, vn, m_eff):
    """Integral of |F_n| over a collision of the damped linear oscillator [N s]."""
    eta = mat.eta_n(m_eff)
    w0 = math.sqrt(mat.kn / m_eff)
    zeta = eta / (2 * math.sqrt(mat.kn * m_eff))
    wd = w0 * math.sqrt(1 - zeta**2)

    def force(t):
        s, c = math.sin(wd * t), math.cos(wd * t)
        decay = math.exp(-zeta * w0 * t)
        delta = vn / wd * decay * s
        ddelta = vn / wd * decay * (wd * c - zeta * w0 * s)
        return abs(mat.kn * delta + eta * ddelta)

    return quad(force, 0.0, math.pi / wd, limit=200)[0]


def wall_impact(mat, angle_deg, speed=3.9, omega=0.0, dt_factor=100):
    """A sphere hitting the floor y = 0 at angle_deg from the normal."""
    sim = System(box=(0.05, 0.05, 0.05), gravity=(0, 0, 0), material=mat, dt_factor=dt_factor)
    sim.add_wall("y", 0.0, +1)
    th = math.radians(angle_deg)
    vn, vt = speed * math.cos(th), speed * math.sin(th)
    y0 = R + vn * sim.dt * 2.41
    sim.add_particles([[0.01, y0, 0.025]], R, velocity=[[vt, -vn, 0.0]], omega=[0, 0, omega])
    sim.run(duration=2 * mat.wall_collision_time + 3 * sim.dt)
    return sim.velocities[0], sim.omegas[0], vn, vt


# Chung & Ooi test 4: aluminium-oxide sphere, 3.9 m/s, mu = 0.092, e = 0.98
OXIDE = dict(diameter=D, density=4000.0, kn=1.0e6, restitution=0.98, friction=0.092)


@pytest.mark.parametrize("preset", ["seed", "mfix"])
@pytest.mark.parametrize("angle", [45.0, 60.0, 75.0, 85.0])
def test_oblique_impact_gross_sliding(preset, angle):
    mat = Material.preset(preset, **OXIDE)
    v, w, vn, vt = wall_impact(mat, angle)
    m = mat.mass
    impulse = normal_impulse_magnitude(mat, vn, m)
    # sliding throughout: V_t/V_n above 3.5 mu |J_n|/(m V_n)  (Walton's criterion)
    assert vt > 3.5 * mat.friction * impulse / m
    assert v[1] == pytest.approx(mat.restitution * vn, rel=5e-3)
    assert v[0] == pytest.approx(vt - mat.friction * impulse / m, rel=5e-3)
    assert R * w[2] == pytest.approx(-2.5 * mat.friction * impulse / m, rel=5e-3)
    rebound = math.degrees(math.atan2(v[0], v[1]))
    expected = math.degrees(math.atan2(vt - mat.friction * impulse / m,
                                       mat.restitution * vn))
    assert rebound == pytest.approx(expected, abs=0.2)


@pytest.mark.parametrize("angle", [0.0, 5.0, 10.0, 15.0])
def test_oblique_impact_sticking(angle):
    """MFiX/LAMMPS tangential preset (kt = 2/7 kn) and e = 1: the tangential
    stick oscillation has the normal one's frequency, F_t/F_n is constant, and
    below V_t/V_n = 3.5 mu the contact sticks throughout and reverses the
    contact-point velocity exactly: v_t' = 3/7 v_t, R omega' = -10/7 v_t."""
    mat = Material.preset("mfix", **{**OXIDE, "restitution": 1.0})
    v, w, vn, vt = wall_impact(mat, angle)
    assert vt <= 3.5 * mat.friction * vn
    assert v[1] == pytest.approx(vn, rel=1e-3)
    assert v[0] == pytest.approx(3 / 7 * vt, abs=2e-3 * vn)
    assert R * w[2] == pytest.approx(-10 / 7 * vt, abs=2e-3 * vn)


@pytest.mark.parametrize("preset", ["seed", "mfix"])
def test_spinning_sphere_rolls_at_two_sevenths(preset):
    """A sphere spinning at omega0 set down on a floor ends rolling at 2/7 R omega0
    (angular momentum about the contact point is conserved), after sliding
    for t = 2 R omega0 / (7 mu g)."""
    g = 9.81
    mat = Material.preset(preset, D, 1050.0, friction=0.5)
    sim = System(box=(0.2, 0.05, 0.05), gravity=(0, -g, 0), material=mat)
    sim.add_wall("y", 0.0, +1)
    omega0 = 40.0
    y0 = R - mat.mass * g / mat.kn  # static overlap: no bounce
    sim.add_particles([[0.1, y0, 0.025]], R, omega=[0, 0, omega0])
    t_roll = 2 * R * omega0 / (7 * mat.friction * g)
    sim.run(duration=1.5 * t_roll)
    v, w = sim.velocities[0], sim.omegas[0]
    # rolling: contact point at rest; 2/7 R omega0 within 0.5 % (sliding phase
    # ends exactly, rolling has no resistance in this model)
    assert v[0] == pytest.approx(-2 / 7 * R * omega0, rel=5e-3)
    assert v[0] + R * w[2] == pytest.approx(0.0, abs=1e-3 * R * omega0)
