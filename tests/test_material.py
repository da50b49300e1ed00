"""Material constants against the closed forms of the linear spring-dashpot model."""
import math

import pytest

import basalseis
from basalseis.dem.material import TANGENTIAL_PRESETS, Material, damping_factor


def test_seed_defaults():
    mat = Material(0.005, 1050.0)
    assert mat.kn == pytest.approx(2e8 * 0.005)  # Table 1: kn = (2e8 Pa) d
    assert mat.mass == pytest.approx(1050.0 * math.pi * 0.005**3 / 6)
    assert mat.mass == pytest.approx(6.87e-5, rel=1e-3)  # REFERENCES cost arithmetic
    assert (mat.restitution, mat.friction) == (0.6, 0.53)
    assert (mat.kt_ratio, mat.etat_ratio) == pytest.approx((2 / 5, 2 / 7))
    # REFERENCES: t_col = 1.87e-5 s and dt = 3.7e-7 s for the 5 mm grains
    assert mat.collision_time == pytest.approx(1.87e-5, rel=3e-3)
    assert mat.timestep() == pytest.approx(mat.collision_time / 50)


@pytest.mark.parametrize("e", [0.05, 0.3, 0.6, 0.9, 0.99, 1.0])
def test_damping_gives_restitution(e):
    """eta_n of Eq. DAMP (pi^2 version) makes the damped oscillator rebound with e."""
    mat = Material(0.005, 1050.0, restitution=e)
    m_eff = mat.effective_mass
    zeta = mat.eta_n() / (2 * math.sqrt(mat.kn * m_eff))
    e_model = math.exp(-math.pi * zeta / math.sqrt(1 - zeta**2))
    assert e_model == pytest.approx(e, rel=1e-12)
    # TCOL: pi / omega_d
    omega_d = math.sqrt(mat.kn / m_eff) * math.sqrt(1 - zeta**2)
    assert mat.collision_time == pytest.approx(math.pi / omega_d, rel=1e-12)


def test_seed_typo_would_be_wrong():
    """The printed sqrt(pi + ln^2 e) gives a visibly different damping (documented quirk)."""
    e = 0.6
    typo = 2 * abs(math.log(e)) / math.sqrt(math.pi + math.log(e) ** 2)
    assert damping_factor(e) < 0.7 * typo


def test_wall_contacts_use_particle_mass():
    mat = Material(0.005, 1050.0)
    assert mat.wall_effective_mass == pytest.approx(2 * mat.effective_mass)
    assert mat.wall_collision_time == pytest.approx(math.sqrt(2) * mat.collision_time)


@pytest.mark.parametrize("name", ["seed", "mfix", "lammps"])
def test_presets(name):
    mat = Material.preset(name, 0.005, 1050.0)
    assert mat.kt_ratio == TANGENTIAL_PRESETS[name]["kt_ratio"]
    assert mat.kt == pytest.approx(mat.kt_ratio * mat.kn)
    assert mat.eta_t() == pytest.approx(mat.etat_ratio * mat.eta_n())
    if name == "mfix":
        assert (mat.kt_ratio, mat.etat_ratio) == pytest.approx((2 / 7, 1 / 2))


def test_timestep_bounds():
    mat = Material(0.005, 1050.0)
    bound = mat.min_dt_factor()
    assert 4.0 < bound < 5.0  # the seed text's 0.2 t_col (dt_factor 5) is just stable
    mat.timestep(5)
    with pytest.raises(ValueError, match="dt_factor"):
        mat.timestep(3)
    with pytest.raises(ValueError, match="dt_factor"):
        basalseis.dem.System(box=(0.1, 0.1, 0.1), material=mat, dt_factor=2)


@pytest.mark.parametrize("kwargs, match", [
    (dict(diameter=-1.0), "diameter"),
    (dict(density=0.0), "density"),
    (dict(kn=-5.0), "kn"),
    (dict(kn=0.0), "kn"),
    (dict(restitution=0.0), "restitution"),
    (dict(restitution=1.2), "restitution"),
    (dict(friction=-0.1), "friction"),
    (dict(kt_ratio=0.0), "kt_ratio"),
    (dict(etat_ratio=-1.0), "etat_ratio"),
])
def test_bad_material(kwargs, match):
    args = dict(diameter=0.005, density=1050.0)
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        Material(**args)


def test_bad_material_type():
    with pytest.raises(TypeError, match="restitution"):
        Material(0.005, 1050.0, restitution="high")
