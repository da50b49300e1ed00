"""Instrument responses: sensor presets built from published poles and zeros.

A seismometer turns ground velocity (m/s) into volts; a digitiser turns volts
into counts. Both are described here as ObsPy
:class:`~obspy.core.inventory.response.Response` objects, so that a synthetic
record and its StationXML carry the same response and ObsPy's
``remove_response`` undoes it.

The analogue stage is given by its poles p_k and zeros z_k (rad/s) in the
Laplace variable s = 2 pi i f:

    H(f) = S * A0 * prod(s - z_k) / prod(s - p_k),

with S the sensitivity (V/(m/s)) at the normalisation frequency f_n and A0
the normalisation factor that makes ``|A0 prod(s - z) / prod(s - p)| = 1`` at
f_n. ObsPy's ``Response.from_paz`` takes A0 as given (default 1) and then
*recalculates* the overall sensitivity from it, so a wrong A0 silently
rescales the instrument; :func:`normalization_factor` computes A0 instead,
and every preset is built with it.

Presets (:data:`SENSORS`, keys below) are generic sensors "like" the named
models, each citing where its numbers come from:

==========================  =======  =======  ====================  ===============================
key                         f0 (Hz)  damping  sensitivity V/(m/s)   source
==========================  =======  =======  ====================  ===============================
``geophone-5hz``            5        0.707    76.7 (asymptote)      SmartSolo IGU-16HR node [3]_ [4]_
``geophone-4.5hz``          4.5      0.707    28.0 (asymptote)      LGT-4.5 geophone, shunted [5]_
``l22-2hz``                 2        0.7      50 (asymptote)        Mark Products L-22D [6]_
``l4c-1hz``                 1        0.7      100 (asymptote)       Mark Products L-4C [6]_
``trillium-compact-120s``   1/120    0.706    754.3 at 1 Hz         Nanometrics Trillium Compact [7]_
==========================  =======  =======  ====================  ===============================

The geophones are second-order velocity transducers with two zeros at s = 0
and the poles -omega0 (h +- i sqrt(1 - h^2)), omega0 = 2 pi f0 [1]_ (as
:func:`obspy.signal.invsim.corn_freq_2_paz`); their datasheet sensitivity is
the high-frequency asymptote (the generator constant, loaded by the damping
shunt), and the stage gain stored in the response is the response at the
normalisation frequency, 10 f0, which lies within 2e-4 of it.

Units follow SEED/StationXML: ``M/S`` in, ``V`` out of the sensor, ``COUNTS``
out of the digitiser.

References
----------
.. [1] Wielandt, E. (2012). Seismic sensors and their calibration. In
   P. Bormann (Ed.), *New Manual of Seismological Observatory Practice 2*
   (NMSOP-2), chapter 5, section 5.2.8. GFZ Potsdam. doi:10.2312/GFZ.NMSOP-2_ch5
.. [2] SEED Reference Manual, version 2.4 (2012), chapter 10 and appendix C
   (poles and zeros, normalisation factor A0). IRIS/FDSN.
.. [3] SmartSolo IGU-16HR 3C datasheet: 5 Hz geophone, 76.7 V/(m/s).
   DTCC / SmartSolo, https://smartsolo.com/igu.html
.. [4] AusPass (2026). SmartSolo Node Seismometers, "Instrument Response":
   IGU-16HR 3C poles -22.211059 +- 22.217768i rad/s, two zeros at 0,
   sensitivity 2.5702e8 counts/(m/s), i.e. 76.6 V/(m/s) behind a 24-bit ADC of
   2.5 V full scale (2^23 / 2.5 counts/V). https://auspass.edu.au/
.. [5] Cochrane, L. (2013). LGT-4.5 geophone measurements: 4.5 Hz natural
   frequency, 380 Ohm coil, transducer gain 0.27-0.28 V/(cm/s) at damping
   0.707. http://seismicnet.com/geophone/lgt45_testing.html
.. [6] Open-File Report 90-503 (U.S. Geological Survey), Digital recordings of
   aftershocks of the 17 October 1989 Loma Prieta, California, earthquake,
   Table 3: L-22D natural frequency about 2 Hz, damping about 0.7, sensitivity
   about 0.5 V/(cm/s); L-4C about 1 Hz, 0.7, 1.0 V/(cm/s).
.. [7] Nanometrics (2020). Trillium Compact User Guide, 16889R10, Table 10-1:
   120 s model, zeros 0, 0, -392, -1960, -1490 +- 1740i rad/s; poles
   -0.03691 +- 0.03702i, -343, -370 +- 467i, -836 +- 1522i, -4900 +- 4700i,
   -6900, -15000 rad/s; normalisation factor 4.34493e17 at 1 Hz; sensitivity
   754.3 V s/m.
"""
from __future__ import annotations

import dataclasses
import warnings

import numpy as np
from .. import checks

__all__ = [
    "SENSORS",
    "Sensor",
    "geophone",
    "normalization_factor",
    "paz_response",
    "instrument_response",
    "evaluate",
    "passband",
]

_OUTPUTS = ("DISP", "VEL", "ACC")


def _roots(values, name):
    """Poles or zeros (rad/s) as a 1-D complex array."""
    arr = np.atleast_1d(np.asarray(values, dtype=np.complex128))
    if arr.ndim != 1 or not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be a flat sequence of finite complex numbers (rad/s)")
    return arr


def _paz_value(poles, zeros, frequency):
    """prod(s - z) / prod(s - p) at s = 2 pi i f, for an array of f (Hz)."""
    s = 2j * np.pi * np.asarray(frequency, dtype=np.float64)[..., None]
    return np.prod(s - zeros, axis=-1) / np.prod(s - poles, axis=-1)


def normalization_factor(poles, zeros, frequency):
    r"""Normalisation factor A0 of a poles-and-zeros stage.

    .. math:: A_0 = 1 \Big/ \left| \frac{\prod_k (s - z_k)}{\prod_k (s - p_k)} \right|_{s = 2\pi i f_n}

    so that ``A0 prod(s - z) / prod(s - p)`` has unit modulus at f_n
    (SEED manual, blockette 53 [1]_).

    Parameters
    ----------
    poles, zeros : sequence of complex
        Poles and zeros (rad/s) of a Laplace transfer function.
    frequency : float
        Normalisation frequency f_n (Hz), > 0; not on a pole or zero.

    Returns
    -------
    float
        A0 in (rad/s)^(n_poles - n_zeros).

    Examples
    --------
    The Trillium Compact 120 s, whose manual gives 4.34493e17 at 1 Hz:

    >>> sensor = SENSORS["trillium-compact-120s"]
    >>> f"{normalization_factor(sensor.poles, sensor.zeros, 1.0):.5e}"
    '4.34493e+17'

    References
    ----------
    .. [1] SEED Reference Manual v2.4, blockette 53 and appendix C.
    """
    fn = checks.positive(frequency, "frequency", "Hz")
    value = abs(complex(_paz_value(_roots(poles, "poles"), _roots(zeros, "zeros"), fn)))
    if value == 0.0 or not np.isfinite(value):
        raise ValueError(f"frequency {fn:g} Hz lies on a pole or zero; choose another normalisation frequency")
    return 1.0 / value


@dataclasses.dataclass(frozen=True)
class Sensor:
    """A velocity sensor described by poles and zeros.

    Attributes
    ----------
    name : str
        Preset key, e.g. ``"geophone-5hz"``.
    description : str
        What the preset stands for.
    poles, zeros : tuple of complex
        Poles and zeros (rad/s) of the velocity response (M/S -> V).
    sensitivity : float
        Velocity sensitivity (V/(m/s)) at ``normalization_frequency``: the
        stage gain of the response.
    normalization_frequency : float
        Frequency (Hz) at which ``sensitivity`` holds and A0 normalises.
    natural_frequency : float
        Corner (natural) frequency f0 (Hz): the low edge of the flat band.
    damping : float
        Damping ratio h of the corner (dimensionless).
    instrument_code : str
        SEED instrument code: ``"P"`` geophone, ``"H"`` high-gain seismometer.
    sampling_rate : float
        A usual sampling rate for the sensor (Hz); the CLI's default.
    reference : str
        Where the numbers come from.
    """

    name: str
    description: str
    poles: tuple
    zeros: tuple
    sensitivity: float
    normalization_frequency: float
    natural_frequency: float
    damping: float
    instrument_code: str
    sampling_rate: float
    reference: str

    @property
    def normalization_factor(self):
        """A0 at the normalisation frequency, computed (see :func:`normalization_factor`)."""
        return normalization_factor(self.poles, self.zeros, self.normalization_frequency)

    @property
    def corner_period(self):
        """Corner period 1 / f0 (s), which picks the SEED band code."""
        return 1.0 / self.natural_frequency

    def response(self, digitizer_gain=None, sampling_rate=None):
        """ObsPy Response of the sensor, with A0 computed.

        Parameters
        ----------
        digitizer_gain : float, optional
            Digitiser gain (counts/V), > 0. With it a second stage turns volts
            into counts; without, the response ends in volts.
        sampling_rate : float, optional
            Sampling rate (Hz) recorded in the digitiser stage; default the
            preset's ``sampling_rate``.

        Returns
        -------
        obspy.core.inventory.response.Response
            M/S -> V (-> COUNTS), overall sensitivity
            ``sensitivity * digitizer_gain`` at the normalisation frequency.

        References
        ----------
        .. [1] SEED Reference Manual v2.4, blockettes 53 and 58.
        """
        return paz_response(self.poles, self.zeros, self.sensitivity, self.normalization_frequency,
                            digitizer_gain=digitizer_gain,
                            sampling_rate=self.sampling_rate if sampling_rate is None else sampling_rate,
                            description=f"{self.name}: {self.description}")


def geophone(natural_frequency, damping, generator_constant, *, normalization_frequency=None, name="geophone",
             description="generic geophone", instrument_code="P", sampling_rate=250.0, reference=""):
    r"""A moving-coil velocity sensor (geophone) of natural frequency f0 and damping h.

    .. math:: H(s) = G \frac{s^2}{s^2 + 2 h \omega_0 s + \omega_0^2},
       \quad \omega_0 = 2 \pi f_0,

    whose poles are :math:`-\omega_0 (h \pm i \sqrt{1 - h^2})` and zeros two
    at the origin (Wielandt 2012, Eq. 5.28 [1]_; as
    :func:`obspy.signal.invsim.corn_freq_2_paz`).

    Parameters
    ----------
    natural_frequency : float
        f0 (Hz), > 0.
    damping : float
        h (fraction of critical), in (0, 1).
    generator_constant : float
        G (V/(m/s)), the high-frequency asymptote of the velocity sensitivity.
    normalization_frequency : float, optional
        f_n (Hz); default 10 f0, where |H| is within 5e-5 of G for h = 0.707.
    name, description, instrument_code, reference : str
        Metadata of the :class:`Sensor`.
    sampling_rate : float
        Usual sampling rate (Hz).

    Returns
    -------
    Sensor
        With ``sensitivity = G |s^2 / (s^2 + 2 h omega0 s + omega0^2)|`` at f_n.

    References
    ----------
    .. [1] Wielandt, E. (2012). Seismic sensors and their calibration. NMSOP-2, chapter 5.
    """
    f0 = checks.positive(natural_frequency, "natural_frequency", "Hz")
    h = checks.positive(damping, "damping", "(fraction of critical)")
    if h >= 1.0:
        raise ValueError(f"damping must lie in (0, 1) for complex poles; got {h:g}")
    gain = checks.positive(generator_constant, "generator_constant", "V/(m/s)")
    fn = 10.0 * f0 if normalization_frequency is None else \
        checks.positive(normalization_frequency, "normalization_frequency", "Hz")
    omega0 = 2.0 * np.pi * f0
    root = omega0 * np.sqrt(1.0 - h * h)
    poles = (complex(-h * omega0, root), complex(-h * omega0, -root))
    zeros = (0j, 0j)
    shape = abs(complex(_paz_value(np.array(poles), np.array(zeros), fn)))  # |s^2 / (...)|, -> 1 as f -> inf
    return Sensor(name=name, description=description, poles=poles, zeros=zeros, sensitivity=gain * shape,
                  normalization_frequency=fn, natural_frequency=f0, damping=h, instrument_code=instrument_code,
                  sampling_rate=float(sampling_rate), reference=reference)


def _trillium_compact_120s():
    poles = (-0.03691 + 0.03702j, -0.03691 - 0.03702j, -343.0 + 0j, -370.0 + 467.0j, -370.0 - 467.0j,
             -836.0 + 1522.0j, -836.0 - 1522.0j, -4900.0 + 4700.0j, -4900.0 - 4700.0j, -6900.0 + 0j,
             -15000.0 + 0j)
    zeros = (0j, 0j, -392.0 + 0j, -1960.0 + 0j, -1490.0 + 1740.0j, -1490.0 - 1740.0j)
    return Sensor(
        name="trillium-compact-120s",
        description="broadband seismometer like the Nanometrics Trillium Compact 120 s",
        poles=poles, zeros=zeros, sensitivity=754.3, normalization_frequency=1.0,
        natural_frequency=float(np.abs(poles[0])) / (2 * np.pi),
        damping=float(-poles[0].real / np.abs(poles[0])), instrument_code="H", sampling_rate=100.0,
        reference="Nanometrics Trillium Compact User Guide 16889R10 (2020), Table 10-1")


#: Sensor presets by name; see the module docstring for their sources.
SENSORS = {
    s.name: s for s in (
        geophone(5.0, 0.707, 76.7, name="geophone-5hz",
                 description="generic 5 Hz geophone, damping 0.707 (nodal deployments, SmartSolo IGU-16HR-like)",
                 reference="SmartSolo IGU-16HR datasheet (76.7 V/(m/s)); AusPass IGU-16HR response "
                           "(poles -22.211 +- 22.218i rad/s)"),
        geophone(4.5, 0.707, 28.0, name="geophone-4.5hz",
                 description="4.5 Hz geophone with a damping shunt to 0.707 (LGT-4.5 / GS-11D class)",
                 reference="Cochrane (2013), LGT-4.5 geophone measurements, seismicnet.com"),
        geophone(2.0, 0.7, 50.0, name="l22-2hz", instrument_code="H", sampling_rate=200.0,
                 description="2 Hz short-period seismometer like the Mark Products L-22D",
                 reference="USGS Open-File Report 90-503, Table 3 (L22D: 2 Hz, 0.7, 0.5 V/(cm/s))"),
        geophone(1.0, 0.7, 100.0, name="l4c-1hz", instrument_code="H", sampling_rate=200.0,
                 description="1 Hz short-period seismometer like the Mark Products L-4C",
                 reference="USGS Open-File Report 90-503, Table 3 (L4C: 1 Hz, 0.7, 1.0 V/(cm/s))"),
        _trillium_compact_120s(),
    )
}


def paz_response(poles, zeros, sensitivity, normalization_frequency, *, digitizer_gain=None, sampling_rate=None,
                 input_units="M/S", description=None):
    """ObsPy Response from poles and zeros, with the normalisation factor A0 computed.

    Parameters
    ----------
    poles, zeros : sequence of complex
        Poles and zeros (rad/s) of the sensor's Laplace transfer function.
    sensitivity : float
        Sensor gain (V per ``input_units``, e.g. V/(m/s)) at
        ``normalization_frequency``, > 0.
    normalization_frequency : float
        f_n (Hz), > 0: where A0 normalises and the sensitivity holds.
    digitizer_gain : float, optional
        Digitiser gain (counts/V), > 0; adds a V -> COUNTS stage.
    sampling_rate : float, optional
        Sampling rate (Hz) of the digitiser stage; required with a digitiser.
    input_units : {"M/S", "M", "M/S**2"}
        Ground-motion units at the input of the sensor.
    description : str, optional
        Stage description.

    Returns
    -------
    obspy.core.inventory.response.Response
        Stage 1 poles and zeros (``input_units`` -> V), stage 2 a pure gain
        (V -> COUNTS) when a digitiser is given; the overall
        ``instrument_sensitivity`` is ``sensitivity * digitizer_gain`` at f_n,
        and ``|H(f_n)|`` equals it to rounding.

    References
    ----------
    .. [1] SEED Reference Manual v2.4, blockettes 53, 54, 58 and appendix C.
    """
    from obspy.core.inventory.response import (CoefficientsTypeResponseStage, InstrumentSensitivity,
                                               PolesZerosResponseStage, Response)

    poles = _roots(poles, "poles")
    zeros = _roots(zeros, "zeros")
    gain = checks.positive(sensitivity, "sensitivity", "V per input unit")
    fn = checks.positive(normalization_frequency, "normalization_frequency", "Hz")
    if input_units not in ("M/S", "M", "M/S**2"):
        raise ValueError(f"input_units must be 'M/S', 'M' or 'M/S**2'; got {input_units!r}")
    a0 = normalization_factor(poles, zeros, fn)
    stages = [PolesZerosResponseStage(
        stage_sequence_number=1, stage_gain=gain, stage_gain_frequency=fn, input_units=input_units,
        output_units="V", pz_transfer_function_type="LAPLACE (RADIANS/SECOND)", normalization_frequency=fn,
        zeros=list(zeros), poles=list(poles), normalization_factor=a0, description=description,
        input_units_description="ground motion", output_units_description="volts")]
    total, output_units = gain, "V"
    if digitizer_gain is not None:
        counts = checks.positive(digitizer_gain, "digitizer_gain", "counts/V")
        if sampling_rate is None:
            raise ValueError("sampling_rate (Hz) is required with a digitizer_gain")
        rate = checks.positive(sampling_rate, "sampling_rate", "Hz")
        stages.append(CoefficientsTypeResponseStage(
            stage_sequence_number=2, stage_gain=counts, stage_gain_frequency=fn, input_units="V",
            output_units="COUNTS", cf_transfer_function_type="DIGITAL", numerator=[1.0], denominator=[],
            decimation_input_sample_rate=rate, decimation_factor=1, decimation_offset=0, decimation_delay=0.0,
            decimation_correction=0.0, description="digitiser gain (ideal, flat)",
            input_units_description="volts", output_units_description="digital counts"))
        total, output_units = gain * counts, "COUNTS"
    sensitivity_stage = InstrumentSensitivity(value=total, frequency=fn, input_units=input_units,
                                              output_units=output_units)
    return Response(instrument_sensitivity=sensitivity_stage, response_stages=stages)


def instrument_response(sensor, digitizer_gain=None, *, sampling_rate=None):
    """Resolve a preset name, Sensor, Response or Inventory to an ObsPy Response.

    Parameters
    ----------
    sensor : str, Sensor, obspy Response or obspy Inventory
        A key of :data:`SENSORS`, a :class:`Sensor`, a
        :class:`~obspy.core.inventory.response.Response` (used as is) or an
        :class:`~obspy.core.inventory.inventory.Inventory` holding exactly one
        channel with a response.
    digitizer_gain : float, optional
        Digitiser gain (counts/V) for a preset or Sensor; not allowed with a
        Response or Inventory, which carry their own stages.
    sampling_rate : float, optional
        Sampling rate (Hz) recorded in the digitiser stage of a preset.

    Returns
    -------
    obspy.core.inventory.response.Response

    Raises
    ------
    ValueError
        An unknown preset name (the message lists the known ones), an
        Inventory without exactly one responding channel, or a digitiser gain
        given with a ready-made response.

    References
    ----------
    .. [1] FDSN StationXML schema 1.2, ``Response`` (stages and instrument sensitivity).
    """
    from obspy import Inventory
    from obspy.core.inventory.response import Response

    if isinstance(sensor, str):
        if sensor not in SENSORS:
            raise ValueError(f"sensor: unknown preset {sensor!r}; known sensors are {sorted(SENSORS)}")
        sensor = SENSORS[sensor]
    if isinstance(sensor, Sensor):
        return sensor.response(digitizer_gain=digitizer_gain, sampling_rate=sampling_rate)
    if digitizer_gain is not None:
        raise ValueError("digitizer_gain applies to a preset or Sensor; a Response or Inventory carries its own stages")
    if isinstance(sensor, Response):
        return sensor
    if isinstance(sensor, Inventory):
        channels = [c for n in sensor for s in n for c in s if c.response is not None]
        if len(channels) != 1:
            raise ValueError(f"sensor: the Inventory must hold exactly one channel with a response; it holds "
                             f"{len(channels)} (select one with inventory.select(...))")
        return channels[0].response
    raise TypeError(f"sensor must be a preset name {sorted(SENSORS)}, a Sensor, an obspy Response or an "
                    f"Inventory; got {type(sensor).__name__}")


def evaluate(response, frequency, output="VEL"):
    """Complex response of an instrument to ground motion.

    Parameters
    ----------
    response : str, Sensor, obspy Response or Inventory
        Anything :func:`instrument_response` accepts.
    frequency : array_like
        Frequencies (Hz), >= 0.
    output : {"VEL", "DISP", "ACC"}
        Ground-motion quantity the response is relative to.

    Returns
    -------
    numpy.ndarray of complex128, shape of ``frequency``
        Output units (V or counts) per m/s (``"VEL"``), per m (``"DISP"``) or
        per m/s^2 (``"ACC"``); 0 at 0 Hz. Computed by ObsPy's evalresp
        (``Response.get_evalresp_response_for_frequencies``).

    References
    ----------
    .. [1] SEED Reference Manual v2.4, appendix C (evaluating responses).
    """
    if output not in _OUTPUTS:
        raise ValueError(f"output must be one of {_OUTPUTS}; got {output!r}")
    resp = instrument_response(response)
    f = np.asarray(frequency, dtype=np.float64)
    if not np.all(np.isfinite(f)) or np.any(f < 0):
        raise ValueError("frequency must be finite and >= 0 (Hz)")
    out = np.zeros(f.shape, dtype=np.complex128)
    positive = f > 0
    if np.any(positive):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # evalresp's chatter about stage-gain frequencies
            out[positive] = resp.get_evalresp_response_for_frequencies(f[positive], output=output)
    return out


def passband(response, fmax=None, *, fraction=2.0**-0.5, fmin=1e-4):
    """Frequency band over which a velocity response is within ``fraction`` of its sensitivity.

    Parameters
    ----------
    response : str, Sensor, obspy Response or Inventory
        Anything :func:`instrument_response` accepts.
    fmax : float, optional
        Upper limit of the search (Hz), e.g. the digitiser's pass band;
        default 1000 Hz.
    fraction : float
        Level relative to the overall sensitivity, in (0, 1); default
        1/sqrt(2) (-3 dB), which puts a geophone's lower edge at its natural
        frequency when h = 0.707.
    fmin : float
        Lower limit of the search (Hz); default 1e-4 Hz.

    Returns
    -------
    tuple of float
        ``(low, high)`` (Hz): the outermost frequencies where
        ``|H| = fraction * sensitivity``, solved for (Brent's method, to 1e-12
        relative) between the points of a search grid of 200 per decade that
        bracket the crossing. An edge that lies at ``fmin`` or ``fmax`` (the
        response is above the level there) is returned as that limit.

    References
    ----------
    .. [1] Wielandt (2012), NMSOP-2 chapter 5, section 5.2.8 (corner of a damped sensor).
    """
    import scipy.optimize

    resp = instrument_response(response)
    high = 1000.0 if fmax is None else checks.positive(fmax, "fmax", "Hz")
    low = checks.positive(fmin, "fmin", "Hz")
    if not 0.0 < float(fraction) < 1.0:
        raise ValueError(f"fraction must lie in (0, 1); got {fraction!r}")
    if low >= high:
        raise ValueError(f"fmin ({low:g} Hz) must be below fmax ({high:g} Hz)")
    f = np.logspace(np.log10(low), np.log10(high), int(np.ceil(200 * np.log10(high / low))) + 1)
    target = float(fraction) * resp.instrument_sensitivity.value
    level = np.abs(evaluate(resp, f, "VEL"))
    inside = np.flatnonzero(level >= target)
    if inside.size == 0:
        raise ValueError("the response never reaches fraction * sensitivity between fmin and fmax")

    def excess(log_f):
        return float(np.abs(evaluate(resp, [10.0 ** log_f], "VEL"))[0]) - target

    def edge(i, j):
        """The crossing between grid points i (below the level) and j (above it), Hz."""
        root = scipy.optimize.brentq(excess, np.log10(f[i]), np.log10(f[j]), xtol=1e-13, rtol=1e-13)
        return float(10.0 ** root)

    first, last = int(inside[0]), int(inside[-1])
    lower = float(f[0]) if first == 0 else edge(first - 1, first)
    upper = float(f[-1]) if last == f.size - 1 else edge(last + 1, last)
    return lower, upper
