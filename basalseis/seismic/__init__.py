"""The seismic layer: from basal forces to seismograms, station PSDs and detectability.

Rooms:

* :mod:`basalseis.seismic.green` -- Green's functions from the plate to a
  station (``RayleighGreen`` with Rayleigh and Love waves, ``LambGreen``,
  ``EmpiricalGreen``, ``footprint``, ``rayleigh_constants``), the public
  module that gathers those below.
* :mod:`basalseis.seismic.base` -- the base class ``Green``,
  ``response_end`` and ``antialias_gain``, shared by the Green's functions
  and the synthesis.
* :mod:`basalseis.seismic.rayleigh` -- Tsai et al.'s far-field model
  (``RayleighGreen``, ``rayleigh_constants``).
* :mod:`basalseis.seismic.lamb` -- Lamb's problem (``LambGreen``), on the
  half-space solution of :mod:`basalseis.seismic.halfspace`.
* :mod:`basalseis.seismic.channel` -- sources along a channel:
  ``line_source_psd`` (the incoherent line integral, Tsai et al. 2012
  Eq. 5), ``flow_force_psd``, ``passing_psd``, ``passing_flow`` and
  ``plot_passing`` (a flow front passing a station).
* :mod:`basalseis.seismic.response` -- instrument responses: sensor presets
  from published poles and zeros (A0 computed), user ObsPy responses.
* :mod:`basalseis.seismic.synthesis` -- ``synthesize`` (ObsPy Stream),
  ``inventory`` (StationXML), ``ground_psd`` (PSD forward model),
  ``detectability`` (against Peterson's noise models) and
  ``evolving_spectrogram`` (the seed's Fig. SPGRM c).

Names are imported lazily, so ``import basalseis.seismic`` stays cheap and
ObsPy loads on first use.
"""
from importlib import import_module

_LAZY = {
    "base": ("basalseis.seismic.base", None),
    "rayleigh": ("basalseis.seismic.rayleigh", None),
    "green": ("basalseis.seismic.green", None),
    "response": ("basalseis.seismic.response", None),
    "synthesis": ("basalseis.seismic.synthesis", None),
    "lamb": ("basalseis.seismic.lamb", None),
    "channel": ("basalseis.seismic.channel", None),
    "Green": ("basalseis.seismic.base", "Green"),
    "response_end": ("basalseis.seismic.base", "response_end"),
    "antialias_gain": ("basalseis.seismic.base", "antialias_gain"),
    "RayleighGreen": ("basalseis.seismic.rayleigh", "RayleighGreen"),
    "LambGreen": ("basalseis.seismic.lamb", "LambGreen"),
    "EmpiricalGreen": ("basalseis.seismic.green", "EmpiricalGreen"),
    "footprint": ("basalseis.seismic.green", "footprint"),
    "rayleigh_constants": ("basalseis.seismic.rayleigh", "rayleigh_constants"),
    "PhaseVelocityLawWarning": ("basalseis.seismic.rayleigh", "PhaseVelocityLawWarning"),
    "line_source_psd": ("basalseis.seismic.channel", "line_source_psd"),
    "flow_force_psd": ("basalseis.seismic.channel", "flow_force_psd"),
    "passing_psd": ("basalseis.seismic.channel", "passing_psd"),
    "passing_flow": ("basalseis.seismic.channel", "passing_flow"),
    "plot_passing": ("basalseis.seismic.channel", "plot_passing"),
    "SENSORS": ("basalseis.seismic.response", "SENSORS"),
    "Sensor": ("basalseis.seismic.response", "Sensor"),
    "instrument_response": ("basalseis.seismic.response", "instrument_response"),
    "synthesize": ("basalseis.seismic.synthesis", "synthesize"),
    "inventory": ("basalseis.seismic.synthesis", "inventory"),
    "ground_psd": ("basalseis.seismic.synthesis", "ground_psd"),
    "detectability": ("basalseis.seismic.synthesis", "detectability"),
    "noise_models": ("basalseis.seismic.synthesis", "noise_models"),
    "evolving_spectrogram": ("basalseis.seismic.synthesis", "evolving_spectrogram"),
    "channel_code": ("basalseis.seismic.synthesis", "channel_code"),
}

__all__ = list(_LAZY)


def __getattr__(name):
    try:
        module_name, attr = _LAZY[name]
    except KeyError:
        raise AttributeError(f"module 'basalseis.seismic' has no attribute {name!r}") from None
    module = import_module(module_name)
    value = module if attr is None else getattr(module, attr)
    globals()[name] = value
    return value


def __dir__():
    return sorted(list(globals()) + __all__)
