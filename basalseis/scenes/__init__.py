"""The scenes and their record: geometry, run-up, recording, checkpoints, scene files.

Rooms:

* :mod:`basalseis.scenes.geometry` -- the seed's two geometries,
  :func:`shear_cell` and :func:`inclined_chute` (what they are made of, how
  they are built);
* :mod:`basalseis.scenes.runup` -- settling and shearing to a steady state
  (:func:`prepare`), with checkpoints;
* :mod:`basalseis.scenes.simulation` -- :func:`simulate`: run-up, then the
  force plate's record F(t) at ``sampling_rate``, written incrementally to
  netCDF and resumable;
* :mod:`basalseis.scenes.scenefile` -- scenes as TOML files
  (:func:`read_scene`, :func:`write_scene`) for ``basalseis run``.

The geometry's names are here directly (``basalseis.scenes.shear_cell``);
the rest load on first use.
"""
from importlib import import_module

from .geometry import *  # noqa: F401,F403  (the geometry is light: no kernels, no xarray)
from .geometry import __all__ as _geometry_names

_LAZY = {
    "runup": ("basalseis.scenes.runup", None),
    "simulation": ("basalseis.scenes.simulation", None),
    "scenefile": ("basalseis.scenes.scenefile", None),
    "simulate": ("basalseis.scenes.simulation", "simulate"),
    "prepare": ("basalseis.scenes.runup", "prepare"),
    "SteadyStateWarning": ("basalseis.scenes.runup", "SteadyStateWarning"),
    "read_scene": ("basalseis.scenes.scenefile", "read_scene"),
    "write_scene": ("basalseis.scenes.scenefile", "write_scene"),
}

__all__ = [*_geometry_names, *_LAZY]


def __getattr__(name):
    if name in _LAZY:
        module_name, attr = _LAZY[name]
        module = import_module(module_name)
        value = module if attr is None else getattr(module, attr)
        globals()[name] = value
        return value
    # private helpers of the geometry (scenes.py before it was a package)
    from . import geometry
    try:
        return getattr(geometry, name)
    except AttributeError:
        raise AttributeError(f"module 'basalseis.scenes' has no attribute {name!r}") from None


def __dir__():
    return sorted(list(globals()) + __all__)
