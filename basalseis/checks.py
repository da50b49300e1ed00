"""Checks of user input: numbers in a range, with errors that name the parameter, unit and range.

Every public function of basalseis checks its numeric arguments with
:func:`number` (or :func:`positive`, :func:`integer`), so a bad value gives
the same kind of message everywhere::

    >>> number(-1.0, "distance", "m", above=0.0)
    Traceback (most recent call last):
    ...
    ValueError: distance must be a finite number > 0 m; got -1.0

A value of the wrong type (a string, a bool, None) raises ``TypeError``; a
value of the right type outside the range (or NaN, or infinite unless
``allow_inf``) raises ``ValueError``.
"""
import math
import numbers

import numpy as np

__all__ = ["number", "positive", "integer"]


def _range(above, at_least, below, at_most):
    parts = []
    if above is not None:
        parts.append(f"> {above:g}")
    if at_least is not None:
        parts.append(f">= {at_least:g}")
    if below is not None:
        parts.append(f"< {below:g}")
    if at_most is not None:
        parts.append(f"<= {at_most:g}")
    return " and ".join(parts)


def number(value, name, unit="", *, above=None, at_least=None, below=None, at_most=None,
           allow_inf=False):
    """``value`` as a float, checked to be a real number in the given range.

    Parameters
    ----------
    value : object
        What the user passed.
    name : str
        The parameter's name, for the message.
    unit : str
        Its unit, for the message ("m", "Hz", "diameters"; "" for none).
    above, at_least, below, at_most : float, optional
        Bounds: ``value > above``, ``value >= at_least``, ``value < below``,
        ``value <= at_most``.
    allow_inf : bool
        Accept +-inf (within the bounds), e.g. a quality factor without
        attenuation.

    Returns
    -------
    float

    Raises
    ------
    TypeError
        ``value`` is not a real number (bools are refused).
    ValueError
        ``value`` is NaN, infinite (unless ``allow_inf``) or out of range.
    """
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        unit_s = f" ({unit})" if unit else ""
        raise TypeError(f"{name} must be a real number{unit_s}; got {type(value).__name__} {value!r}")
    value = float(value)
    bad = math.isnan(value) or (math.isinf(value) and not allow_inf)
    bad = bad or (above is not None and not value > above)
    bad = bad or (at_least is not None and not value >= at_least)
    bad = bad or (below is not None and not value < below)
    bad = bad or (at_most is not None and not value <= at_most)
    if bad:
        rng = _range(above, at_least, below, at_most)
        what = "a number" if allow_inf else "a finite number"
        text = " ".join(s for s in (what, rng, unit) if s)
        raise ValueError(f"{name} must be {text}{' (inf allowed)' if allow_inf else ''}; got {value!r}")
    return value


def positive(value, name, unit=""):
    """``value`` as a float, checked to be a finite number > 0 (see :func:`number`)."""
    return number(value, name, unit, above=0.0)


def integer(value, name, *, at_least=None, at_most=None):
    """``value`` as an int, checked to be a whole number (Python or NumPy integer) in range.

    Raises ``TypeError`` for anything but an integer (a float such as 2.0 or a
    bool is refused: a count must be given as a count) and ``ValueError`` out
    of range.
    """
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
        raise TypeError(f"{name} must be an integer; got {type(value).__name__} {value!r}")
    value = int(value)
    if (at_least is not None and value < at_least) or (at_most is not None and value > at_most):
        raise ValueError(f"{name} must be an integer {_range(None, at_least, None, at_most)}; got {value!r}")
    return value
