"""Old spellings of arguments, accepted for one release with a ``DeprecationWarning``.

``@renamed(sample_rate="sampling_rate")`` on a function lets callers still pass
``sample_rate=`` as a keyword: it is handed on as ``sampling_rate`` with one
warning per function and old name.  Passing both is a ``TypeError``.  The
names are listed in ``docs/glossary.md``.
"""
import functools
import warnings

__all__ = ["renamed", "warn_renamed"]

_warned = set()


def warn_renamed(where, old, new, stacklevel=3):
    """One ``DeprecationWarning`` per ``(where, old)``: ``old`` is now spelled ``new``."""
    if (where, old) in _warned:
        return
    _warned.add((where, old))
    warnings.warn(f"{where}: {old!r} is now called {new!r}; the old name goes in a later release",
                  DeprecationWarning, stacklevel=stacklevel + 1)


def renamed(**old_to_new):
    """Decorator: accept the keyword arguments ``old_to_new`` keys as their new names."""
    def wrap(function):
        where = f"{function.__module__}.{function.__qualname__}"

        @functools.wraps(function)
        def call(*args, **kwargs):
            for old, new in old_to_new.items():
                if old in kwargs:
                    if new in kwargs:
                        raise TypeError(f"{function.__qualname__}() got both {old!r} and {new!r}; "
                                        f"pass {new!r} only")
                    warn_renamed(where, old, new, stacklevel=2)
                    kwargs[new] = kwargs.pop(old)
            return function(*args, **kwargs)

        call.__renamed__ = dict(old_to_new)
        return call
    return wrap
