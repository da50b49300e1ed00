"""Old spellings of arguments, accepted for one release with a ``DeprecationWarning``.

``@renamed(sample_rate="sampling_rate")`` on a function lets callers still pass
``sample_rate=`` as a keyword: it is handed on as ``sampling_rate`` with one
warning per function and old name.  Passing both is a ``TypeError``.  The
names are listed in ``docs/glossary.md``.

Old keys of files (scene and sweep files) are renamed with :func:`rename_key`,
which warns the same way; old attributes of records written by earlier
releases are read without a warning (the file cannot be changed by its reader),
:func:`sampling_rate_of` for the sampling rate.
"""
import functools
import warnings

__all__ = ["renamed", "warn_renamed", "rename_key", "sampling_rate_of", "OLD_SAMPLING_RATE"]

#: The old name of ``sampling_rate`` [Hz]: records, tables and files of earlier releases carry it.
OLD_SAMPLING_RATE = "sample_rate"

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


def rename_key(document, old, new, where, stacklevel=2):
    """``document`` (a dict) with its key ``old`` spelled ``new``, with one ``DeprecationWarning``.

    Returns ``document`` itself when it lacks ``old``, else a new dict in the
    same key order.  ``where`` names the file or table in the warning and errors;
    ``stacklevel`` counts from the caller of this function (1), as in ``warnings.warn``.

    Raises
    ------
    ValueError
        ``document`` holds both ``old`` and ``new``.
    """
    if old not in document:
        return document
    if new in document:
        raise ValueError(f"{where}: give {new!r} only, not also its old name {old!r}")
    warn_renamed(where, old, new, stacklevel=stacklevel + 1)
    return {(new if key == old else key): value for key, value in document.items()}


def sampling_rate_of(attrs, default=None):
    """The sampling rate [Hz] in a record's attributes: ``sampling_rate``, else the old
    ``sample_rate`` of records written by earlier releases, else ``default``."""
    if "sampling_rate" in attrs:
        return attrs["sampling_rate"]
    return attrs.get(OLD_SAMPLING_RATE, default)
