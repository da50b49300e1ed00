"""The phase space: the regime table, the inverse, and the sweeps that fill the table.

Rooms:

* :mod:`basalseis.regimes.table` -- the regime table: per run, I, mu, Phi and
  the spectral metrics (Lambda A/d^2, f_mean tau_p, f_c tau_p), the seed's
  four regimes and their boundaries, building and loading tables;
* :mod:`basalseis.regimes.inverse` -- a flow's inertial number and regime from
  its Lambda and f_mean (:func:`infer_regime`) or from a recorded trace
  (:func:`from_trace`);
* :mod:`basalseis.regimes.sweep` -- many scenes run as ``dask.distributed``
  tasks into one resumable store (:func:`~basalseis.regimes.sweep.sweep`).

Submodules load on first use.
"""
from importlib import import_module

_LAZY = {
    "table": ("basalseis.regimes.table", None),
    "inverse": ("basalseis.regimes.inverse", None),
    "sweep": ("basalseis.regimes.sweep", None),
    "infer_regime": ("basalseis.regimes.inverse", "infer_regime"),
    "from_trace": ("basalseis.regimes.inverse", "from_trace"),
    "load_table": ("basalseis.regimes.table", "load_table"),
    "REGIMES": ("basalseis.regimes.table", "REGIMES"),
}

__all__ = list(_LAZY)


def __getattr__(name):
    try:
        module_name, attr = _LAZY[name]
    except KeyError:
        raise AttributeError(f"module 'basalseis.regimes' has no attribute {name!r}") from None
    module = import_module(module_name)
    value = module if attr is None else getattr(module, attr)
    globals()[name] = value
    return value


def __dir__():
    return sorted(list(globals()) + __all__)
