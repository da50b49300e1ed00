"""The analysis of a record: spectra, rheology, upscaling.

Rooms:

* :mod:`basalseis.analysis.spectra` -- PSD, Lambda (the normalised force
  fluctuation), the mean frequency f_mean, the corner frequency f_c, the
  spectral slope and the plate mode, record-length errors;
* :mod:`basalseis.analysis.rheology` -- the flow's state from a run's
  coarse-grained snapshots: mu, I, Phi, Theta, wall quantities
  (:func:`~basalseis.analysis.rheology.rheology`);
* :mod:`basalseis.analysis.upscale` -- from the numerical plate to a field
  footprint (Eq. P_sc, and the measured tile coherence).

Submodules load on first use.
"""
from importlib import import_module

_LAZY = {
    "spectra": "basalseis.analysis.spectra",
    "rheology": "basalseis.analysis.rheology",
    "upscale": "basalseis.analysis.upscale",
}

__all__ = list(_LAZY)


def __getattr__(name):
    try:
        module = import_module(_LAZY[name])
    except KeyError:
        raise AttributeError(f"module 'basalseis.analysis' has no attribute {name!r}") from None
    globals()[name] = module
    return module


def __dir__():
    return sorted(list(globals()) + __all__)
