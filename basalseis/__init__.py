"""basalseis: from granular-flow physics to seismology.

The packages follow the pipeline:

1. :mod:`basalseis.dem` -- the engine: contacts, neighbour lists, the time
   loop, the force plate, the fluid coupling and the coarse-graining kernels;
2. :mod:`basalseis.scenes` -- the scenes (shear cell, inclined chute), their
   run-up, the recording of the basal force, checkpoints and scene files;
3. :mod:`basalseis.analysis` -- what a record says: ``spectra`` (PSD, Lambda,
   f_mean, f_c), ``rheology`` (mu, I, Phi, Theta) and ``upscale`` (plate to
   field footprint);
4. :mod:`basalseis.seismic` -- Green's functions, instrument responses,
   ObsPy streams, station PSDs;
5. :mod:`basalseis.regimes` -- the phase space: the regime ``table``, the
   ``inverse`` (a flow's regime from its record) and the ``sweep`` that fills
   the table;
6. the interface: :mod:`basalseis.plot` and the ``basalseis`` command.

Names are imported lazily, so ``import basalseis`` (and the command line)
stays fast; the Numba kernels compile on first use and are cached.
"""
from importlib import import_module

from . import _moved
from .errors import SimulationError

__version__ = "0.1.0"

_LAZY = {
    "dem": ("basalseis.dem", None),
    "scenes": ("basalseis.scenes", None),
    "analysis": ("basalseis.analysis", None),
    "seismic": ("basalseis.seismic", None),
    "regimes": ("basalseis.regimes", None),
    "plot": ("basalseis.plot", None),
    "Material": ("basalseis.dem.material", "Material"),
    "TANGENTIAL_PRESETS": ("basalseis.dem.material", "TANGENTIAL_PRESETS"),
    "Fluid": ("basalseis.dem.fluid", "Fluid"),
    "simulate": ("basalseis.scenes.simulation", "simulate"),
    "infer_regime": ("basalseis.regimes.inverse", "infer_regime"),
    "from_trace": ("basalseis.regimes.inverse", "from_trace"),
}

__all__ = ["SimulationError", "__version__", *_LAZY]

_moved.install()


def __getattr__(name):
    if f"basalseis.{name}" in _moved.MOVED:
        return _moved.alias(f"basalseis.{name}")
    try:
        module_name, attr = _LAZY[name]
    except KeyError:
        raise AttributeError(f"module 'basalseis' has no attribute {name!r}") from None
    module = import_module(module_name)
    value = module if attr is None else getattr(module, attr)
    globals()[name] = value
    return value


def __dir__():
    return sorted(list(globals()) + __all__)
