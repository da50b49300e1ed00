"""Discrete-element engine: soft-sphere contacts, neighbour lists, the time loop.

Rooms:

* :mod:`~basalseis.dem.material` -- material constants, contact stiffness
  and damping, the time step;
* :mod:`~basalseis.dem.contact` -- the contact law of one pair (spring--dashpot,
  Coulomb friction);
* :mod:`~basalseis.dem.neighbours` -- cell and Verlet lists, minimum image;
* :mod:`~basalseis.dem.engine` -- the compiled time loop (velocity Verlet);
* :mod:`~basalseis.dem.atomics` -- atomic counters for the parallel loop;
* :mod:`~basalseis.dem.plates` -- the force plate, its tiles and the rigid
  top plate;
* :mod:`~basalseis.dem.packing` -- rough plates and loose beds to pour;
* :mod:`~basalseis.dem.network` -- the contact network at one instant;
* :mod:`~basalseis.dem.fluid` -- the interstitial fluid (:class:`Fluid`), its
  drag law and closed forms; :mod:`~basalseis.dem.fluid_kernels` its
  compiled coupling;
* :mod:`~basalseis.dem.coarse_grain` -- the coarse-graining kernels and one
  snapshot of profiles along y;
* :mod:`~basalseis.dem.system` -- the user-facing :class:`System`.
"""
from .material import TANGENTIAL_PRESETS, Material
from .system import System

__all__ = ["Material", "System", "TANGENTIAL_PRESETS"]
