"""basalseis: from granular-flow physics to seismology.

Submodules are imported lazily so that ``import basalseis`` (and the command
line) stays fast; the Numba kernels compile on first use and are cached.
"""
from importlib import import_module

from .errors import SimulationError

__version__ = "0.1.0"

_LAZY = {
    "Material": ("basalseis.dem.material", "Material"),
    "TANGENTIAL_PRESETS": ("basalseis.dem.material", "TANGENTIAL_PRESETS"),
    "Fluid": ("basalseis.fluid", "Fluid"),
    "fluid": ("basalseis.fluid", None),
    "dem": ("basalseis.dem", None),
    "spectra": ("basalseis.spectra", None),
    "upscale": ("basalseis.upscale", None),
    "plot": ("basalseis.plot", None),
    "scenes": ("basalseis.scenes", None),
    "simulation": ("basalseis.simulation", None),
    "simulate": ("basalseis.simulation", "simulate"),
    "runup": ("basalseis.runup", None),
    "seismic": ("basalseis.seismic", None),
    # the module is callable: basalseis.rheology(ds) == basalseis.rheology.rheology(ds)
    "rheology": ("basalseis.rheology", None),
    "sweep": ("basalseis.sweep", None),  # callable: basalseis.sweep(scenes, store) runs a sweep
    "regime_table": ("basalseis.regime_table", None),
    "inverse": ("basalseis.inverse", None),
    "infer_regime": ("basalseis.inverse", "infer_regime"),
}

__all__ = ["SimulationError", "__version__", *_LAZY]


def __getattr__(name):
    try:
        module_name, attr = _LAZY[name]
    except KeyError:
        raise AttributeError(f"module 'basalseis' has no attribute {name!r}") from None
    module = import_module(module_name)
    value = module if attr is None else getattr(module, attr)
    globals()[name] = value
    return value
