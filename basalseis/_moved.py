"""Module paths that moved when the package took its pipeline layout.

``import basalseis.spectra`` (or ``basalseis.spectra`` as an attribute) still
works and gives :mod:`basalseis.analysis.spectra`, with one
``DeprecationWarning`` per old path.  The old paths go in the release after
next.  ``basalseis.rheology`` and ``basalseis.sweep`` were modules callable as
functions; their aliases still are, and calling them warns too.
"""
import importlib
import importlib.abc
import importlib.util
import sys
import types
import warnings

#: Old module path -> new module path (and, for the analysis split, further
#: modules whose names the old module also held).
MOVED = {
    "basalseis.runup": ("basalseis.scenes.runup",),
    "basalseis.simulation": ("basalseis.scenes.simulation",),
    "basalseis.scenefile": ("basalseis.scenes.scenefile",),
    "basalseis.fluid": ("basalseis.dem.fluid",),
    "basalseis.spectra": ("basalseis.analysis.spectra",),
    "basalseis.upscale": ("basalseis.analysis.upscale",),
    "basalseis.rheology": ("basalseis.analysis.rheology", "basalseis.dem.coarse_grain"),
    "basalseis.regime_table": ("basalseis.regimes.table",),
    "basalseis.inverse": ("basalseis.regimes.inverse",),
    "basalseis.sweep": ("basalseis.regimes.sweep",),
}
#: Old callable modules: old path -> (new module, function it called).
CALLABLE = {
    "basalseis.rheology": ("basalseis.analysis.rheology", "rheology"),
    "basalseis.sweep": ("basalseis.regimes.sweep", "sweep"),
}
_warned = set()


def _warn(old, new, stacklevel):
    if old in _warned:
        return
    _warned.add(old)
    warnings.warn(f"{old} has moved to {new}; import it from there (the old path goes in a "
                  f"later release)", DeprecationWarning, stacklevel=stacklevel)


class _Alias(types.ModuleType):
    """An old module path: attributes come from the new module(s)."""

    def __init__(self, old, targets):
        super().__init__(old)
        self.__dict__["_targets"] = targets

    def __getattr__(self, name):
        if name.startswith("__"):
            raise AttributeError(name)
        for target in self._targets:
            module = importlib.import_module(target)
            if hasattr(module, name):
                return getattr(module, name)
        raise AttributeError(f"module {self.__name__!r} has no attribute {name!r}")

    def __dir__(self):
        names = set()
        for target in self._targets:
            names.update(dir(importlib.import_module(target)))
        return sorted(names)


class _CallableAlias(_Alias):
    def __call__(self, *args, **kwargs):
        module, function = CALLABLE[self.__name__]
        if self.__name__ + "()" not in _warned:
            _warned.add(self.__name__ + "()")
            warnings.warn(f"calling the module {self.__name__} is deprecated; call "
                          f"{module}.{function}() instead", DeprecationWarning, stacklevel=2)
        return getattr(importlib.import_module(module), function)(*args, **kwargs)


def alias(old, stacklevel=4):
    """The alias module of ``old`` (created once, registered in ``sys.modules``)."""
    module = sys.modules.get(old)
    if isinstance(module, _Alias):
        return module
    targets = MOVED[old]
    _warn(old, targets[0], stacklevel)
    cls = _CallableAlias if old in CALLABLE else _Alias
    module = cls(old, targets)
    module.__file__ = importlib.import_module(targets[0]).__file__
    module.__package__ = "basalseis"
    sys.modules[old] = module
    return module


class _Finder(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """Answers ``import basalseis.<old>`` with the alias module."""

    def find_spec(self, fullname, path, target=None):
        if fullname in MOVED:
            return importlib.util.spec_from_loader(fullname, self)
        return None

    def create_module(self, spec):
        return None

    def exec_module(self, module):
        # the import system reads the module back from sys.modules after this
        alias(module.__name__)


def install():
    """Put the finder on ``sys.meta_path`` (once)."""
    if not any(isinstance(f, _Finder) for f in sys.meta_path):
        sys.meta_path.insert(0, _Finder())
