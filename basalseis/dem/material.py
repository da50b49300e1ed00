"""Particle material: contact constants and the time step derived from them.

The contact law is the linear spring--dashpot model with Coulomb friction of
the seed paper (Zrelak, Breard & Dufek, JGR Earth Surface; Methods, Eqs. FC,
DAMP, TCOL and Table 1), which is MFiX-DEM's default model.
"""
import math
from dataclasses import dataclass, field, replace
from .. import checks

__all__ = ["MAX_DT_FACTOR", "TANGENTIAL_PRESETS", "STABILITY_COORDINATION", "damping_factor",
           "Material"]

#: Largest accepted ``dt_factor`` (steps per collision).  The error of e_n and t_col falls
#: as dt^2 and is below 1e-5 at 400 (docs/validation/dt_factor.md); 1000 steps per
#: collision cost 20 times the seed's 50 and gain nothing measurable, while a mistyped
#: 1e9 would make a run that never ends.
MAX_DT_FACTOR = 1000.0

#: Tangential-to-normal ratios ``kt/kn`` and ``eta_t/eta_n``.  ``"seed"`` is
#: the seed paper's text (kt = 2/5 kn, eta_t = 2/7 eta_n, the defaults);
#: ``"mfix"`` and ``"lammps"`` are those codes' own defaults (KT_FAC = 2/7,
#: DES_ETAT_FAC = 1/2; LAMMPS ``gran/hooke/history`` with NULL kt and
#: gamma_t = gamma_n / 2).
TANGENTIAL_PRESETS = {
    "seed": {"kt_ratio": 2.0 / 5.0, "etat_ratio": 2.0 / 7.0},
    "mfix": {"kt_ratio": 2.0 / 7.0, "etat_ratio": 1.0 / 2.0},
    "lammps": {"kt_ratio": 2.0 / 7.0, "etat_ratio": 1.0 / 2.0},
}

#: Coordination assumed by :meth:`Material.min_dt_factor` (see there).
STABILITY_COORDINATION = 6


def damping_factor(restitution):
    """Dimensionless factor c_e in eta_n = c_e * sqrt(m_eff * kn).

    c_e = 2 |ln e| / sqrt(pi^2 + ln^2 e), so that a binary collision of the
    linear spring--dashpot model rebounds with restitution exactly ``e``.

    The seed's Eq. DAMP prints ``sqrt(pi + ln^2 e)``; that is a typo (with it
    e = 0.6 would come out as about 0.45).  We implement ``pi^2``, as MFiX does
    (des/cfrelvel / calc_collision_coefficients) and as follows from the damped
    oscillator (e.g. Schwager & Poeschel 2007, Phys. Rev. E 75, 051304).

    Parameters
    ----------
    restitution : float
        Normal coefficient of restitution e_n, in (0, 1].

    Returns
    -------
    float
        c_e (dimensionless); 0 for e = 1.
    """
    log_e = math.log(restitution)
    return 2.0 * abs(log_e) / math.sqrt(math.pi**2 + log_e**2)


@dataclass(frozen=True)
class Material:
    """Monodisperse particle material for the linear spring--dashpot model.

    Parameters
    ----------
    diameter : float
        Particle diameter d [m].
    density : float
        Particle (solid) density rho_s [kg m^-3].
    kn : float or None
        Normal spring stiffness k_n [N m^-1].  ``None`` gives the seed's
        ``2e8 * diameter`` N/m (Table 1: k_n = (2 x 10^8 Pa) d).
    restitution : float
        Normal coefficient of restitution e_n, in (0, 1].  Default 0.6 (Table 1).
    friction : float
        Coulomb (sliding) friction coefficient mu_p >= 0.  Default 0.53 (Table 1).
        ``0`` makes the material frictionless: no tangential force at all, and
        the engine then keeps no tangential contact history.
    kt_ratio : float
        k_t / k_n, > 0.  Default 2/5 (the seed's text).
    etat_ratio : float
        eta_t / eta_n, >= 0.  Default 2/7 (the seed's text).

    Notes
    -----
    Derived constants, for a pair of identical particles (``m_eff = m/2``) or
    for a particle against a fixed one or a wall (``m_eff = m``, the moving
    particle's mass, as MFiX and LAMMPS do):

    * ``eta_n = c_e sqrt(m_eff kn)`` (Eq. DAMP with pi^2, see
      :func:`damping_factor`), ``eta_t = etat_ratio * eta_n``,
      ``kt = kt_ratio * kn``;
    * ``t_col = pi (kn/m_eff - eta_n^2/(4 m_eff^2))^(-1/2)`` (Eq. TCOL), the
      duration of a binary collision whose contact ends at zero overlap;
    * ``dt = t_col / dt_factor`` with ``dt_factor = 50`` (Table 1:
      dt = t_col/50).  The seed's text says dt = 0.2 t_col, i.e.
      ``dt_factor = 5``, which MFiX itself refuses (DTSOLID_FACTOR >= 10); we
      follow the table.

    Examples
    --------
    >>> mat = Material(diameter=0.005, density=1050.0)
    >>> round(mat.kn)
    1000000
    >>> mfix = Material(0.005, 1050.0, **TANGENTIAL_PRESETS["mfix"])
    """

    diameter: float
    density: float
    kn: float = None
    restitution: float = 0.6
    friction: float = 0.53
    kt_ratio: float = 2.0 / 5.0
    etat_ratio: float = 2.0 / 7.0
    _c_e: float = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        diameter = checks.positive(self.diameter, "diameter")
        density = checks.positive(self.density, "density")
        kn = 2.0e8 * diameter if self.kn is None else checks.positive(self.kn, "kn")
        e = self.restitution
        if isinstance(e, bool) or not isinstance(e, (int, float)):
            raise TypeError(f"restitution must be a real number, got {type(e).__name__}")
        if not (0.0 < e <= 1.0):
            raise ValueError(f"restitution must be in (0, 1], got {e!r}")
        mu = self.friction
        if isinstance(mu, bool) or not isinstance(mu, (int, float)):
            raise TypeError(f"friction must be a real number, got {type(mu).__name__}")
        if not math.isfinite(mu) or mu < 0.0:
            raise ValueError(f"friction must be a finite number >= 0, got {mu!r}")
        kt_ratio = checks.positive(self.kt_ratio, "kt_ratio")
        etat = self.etat_ratio
        if isinstance(etat, bool) or not isinstance(etat, (int, float)):
            raise TypeError(f"etat_ratio must be a real number, got {type(etat).__name__}")
        if not math.isfinite(etat) or etat < 0.0:
            raise ValueError(f"etat_ratio must be a finite number >= 0, got {etat!r}")
        for name, value in (("diameter", diameter), ("density", density), ("kn", kn),
                            ("restitution", float(e)), ("friction", float(mu)),
                            ("kt_ratio", kt_ratio), ("etat_ratio", float(etat))):
            object.__setattr__(self, name, value)
        object.__setattr__(self, "_c_e", damping_factor(self.restitution))

    @classmethod
    def preset(cls, name, diameter, density, **kwargs):
        """Material with the tangential ratios of a named preset.

        Parameters
        ----------
        name : {"seed", "mfix", "lammps"}
            Key of :data:`TANGENTIAL_PRESETS`.
        diameter, density, **kwargs
            As for :class:`Material`.
        """
        if name not in TANGENTIAL_PRESETS:
            raise ValueError(f"name must be one of {sorted(TANGENTIAL_PRESETS)}, got {name!r}")
        return cls(diameter, density, **{**TANGENTIAL_PRESETS[name], **kwargs})

    def replace(self, **changes):
        """A copy with some fields changed (validated again)."""
        return replace(self, **changes)

    # --- particle properties -------------------------------------------------
    @property
    def radius(self):
        """Particle radius [m]."""
        return 0.5 * self.diameter

    @property
    def mass(self):
        """Particle mass m = rho_s pi d^3 / 6 [kg]."""
        return self.density * math.pi * self.diameter**3 / 6.0

    @property
    def frictional(self):
        """True when the material has Coulomb friction (friction > 0)."""
        return self.friction > 0.0

    @property
    def kt(self):
        """Tangential spring stiffness k_t = kt_ratio * kn [N m^-1]."""
        return self.kt_ratio * self.kn

    @property
    def damping_factor(self):
        """c_e = 2|ln e|/sqrt(pi^2 + ln^2 e) (dimensionless); see :func:`damping_factor`."""
        return self._c_e

    @property
    def effective_mass(self):
        """Effective mass of a pair of identical particles, m/2 [kg]."""
        return 0.5 * self.mass

    @property
    def wall_effective_mass(self):
        """Effective mass against a fixed particle or wall: the particle's mass [kg]."""
        return self.mass

    def eta_n(self, effective_mass=None):
        """Normal damping coefficient eta_n [N s m^-1] (Eq. DAMP, with pi^2).

        Parameters
        ----------
        effective_mass : float, optional
            m_eff [kg]; default the identical-pair value m/2.
        """
        m_eff = self.effective_mass if effective_mass is None else effective_mass
        return self._c_e * math.sqrt(m_eff * self.kn)

    def eta_t(self, effective_mass=None):
        """Tangential damping coefficient eta_t = etat_ratio * eta_n [N s m^-1]."""
        return self.etat_ratio * self.eta_n(effective_mass)

    def collision_time_for(self, effective_mass):
        """Binary collision duration for a given effective mass [s] (Eq. TCOL)."""
        eta = self.eta_n(effective_mass)
        omega_d_sq = self.kn / effective_mass - eta**2 / (4.0 * effective_mass**2)
        return math.pi / math.sqrt(omega_d_sq)

    @property
    def collision_time(self):
        """Collision time t_col of two identical particles [s] (Eq. TCOL, m_eff = m/2).

        t_col = pi (kn/m_eff - eta_n^2/(4 m_eff^2))^(-1/2) = pi / omega_d; this is
        the exact duration of the contact (which ends at zero overlap, the
        dashpot's attractive tail included).
        """
        return self.collision_time_for(self.effective_mass)

    @property
    def wall_collision_time(self):
        """Collision time against a fixed particle or wall (m_eff = m) [s]."""
        return self.collision_time_for(self.wall_effective_mass)

    def min_dt_factor(self, coordination=STABILITY_COORDINATION):
        """Smallest stable ``dt_factor`` for this material (dimensionless).

        Velocity Verlet integrates an oscillator of angular frequency omega
        stably only while omega dt < 2.  The stiffest mode of a packing with
        coordination Z is bounded (Gershgorin) by sqrt(Z) omega_0, with
        omega_0 = sqrt(kn/m_eff) of an identical pair; the tangential stick
        oscillation is faster by sqrt(7 kt/(2 kn)) when kt > 2/7 kn.  With
        dt = t_col/dt_factor = pi/(omega_d dt_factor):

            dt_factor_min = pi sqrt(Z) max(1, sqrt(7 kt/(2 kn))) / (2 sqrt(1 - zeta^2))

        where zeta = c_e/2 is the damping ratio.  Z = 6 (a dense random
        packing) gives about 4.6 for the seed's material, so the seed text's
        dt = 0.2 t_col (``dt_factor = 5``) is just allowed and the table's
        ``dt_factor = 50`` has a margin of ten.
        """
        zeta = 0.5 * self._c_e
        tangential = max(1.0, math.sqrt(3.5 * self.kt_ratio)) if self.frictional else 1.0
        return math.pi * math.sqrt(coordination) * tangential / (2.0 * math.sqrt(1.0 - zeta**2))

    def timestep(self, dt_factor=50):
        """Time step dt = collision_time / dt_factor [s] (seed Table 1: dt_factor = 50).

        Parameters
        ----------
        dt_factor : float
            Time steps per identical-pair collision; from :meth:`min_dt_factor`
            (about 4.6 for the seed's material) to :data:`MAX_DT_FACTOR` (1000).

        Raises
        ------
        ValueError
            If ``dt_factor`` is below the stability bound or above
            ``MAX_DT_FACTOR``.
        """
        if isinstance(dt_factor, bool) or not isinstance(dt_factor, (int, float)):
            raise TypeError(f"dt_factor must be a real number, got {type(dt_factor).__name__}")
        bound = self.min_dt_factor()
        if not math.isfinite(dt_factor) or dt_factor < bound:
            raise ValueError(
                f"dt_factor must be >= {bound:.3g} (velocity-Verlet stability bound for this "
                f"material, see Material.min_dt_factor), got {dt_factor!r}")
        if dt_factor > MAX_DT_FACTOR:
            raise ValueError(
                f"dt_factor must be <= {MAX_DT_FACTOR:g} (a run costs dt_factor / 50 times the seed's; at "
                f"400 the restitution and contact duration are already within 1e-5 of exact, "
                f"docs/validation/dt_factor.md), got {dt_factor!r}")
        return self.collision_time / dt_factor
