"""Discrete-element engine: soft-sphere contacts, neighbour lists, integrator.

Rooms: :mod:`~basalseis.dem.material` (constants and time step),
:mod:`~basalseis.dem.contact` (the contact law of one pair),
:mod:`~basalseis.dem.neighbours` (cell and Verlet lists),
:mod:`~basalseis.dem.engine` (the compiled time loop) and
:mod:`~basalseis.dem.system` (the user-facing :class:`System`).
"""
from .material import TANGENTIAL_PRESETS, Material
from .system import System

__all__ = ["Material", "System", "TANGENTIAL_PRESETS"]
