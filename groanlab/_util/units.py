"""Physical units: parse the unit strings found in recordings and convert to SI.

Recordings label their channels with whatever the logger wrote: ``m/s^2``, ``m/s²``,
``g``, ``mm/s``, ``ms``, ``kN``, ``bar``, ``rpm``, ``kip``, ``in/s``, ``°F`` ...
:func:`conversion` maps a unit to its SI counterpart (a factor and, for temperatures,
an offset), so every :class:`~groanlab.recording.Signal` is stored in SI (docs/design.md
"Units and signs").

Two sources, in this order:

1. groanlab's domain table (:data:`DOMAIN_UNITS`): the spellings of brake rigs and DAQ
   software, and the names where a general units library means something else on a
   test bench: ``g`` is standard gravity (9.80665 m/s², never gram), ``mg`` milli-g,
   ``Nm`` newton metre (not nanometre), ``lb`` pound-force;
2. the `pint <https://pint.readthedocs.io>`_ registry (imported on first use and
   cached) for everything else: imperial and US units (``kip``, ``lbf``, ``psi``,
   ``in/s^2``, ``mph``), prefixes, products and quotients. Only results of a known SI
   kind are accepted (:data:`SI_KINDS`); logarithmic units (dB) are not converted.

A unit that neither source converts is kept as written (:func:`is_si` is then false).
"""

from __future__ import annotations

import functools
import math
import re
from dataclasses import dataclass
from typing import Any

import numpy as np

from groanlab.errors import GroanlabError

STANDARD_GRAVITY = 9.80665  # m/s², exact by definition (CGPM 1901)
_LBF = 4.4482216152605  # N per pound-force (exact: 0.45359237 kg x g_n)
_INCH = 0.0254  # m, exact

# unit as written (normalised: lower case, no spaces, ² → ^2) -> (SI unit, factor[, offset])
DOMAIN_UNITS: dict[str, tuple[str, float] | tuple[str, float, float]] = {
    # acceleration
    "m/s^2": ("m/s^2", 1.0),
    "m/s2": ("m/s^2", 1.0),
    "m s^-2": ("m/s^2", 1.0),
    "mm/s^2": ("m/s^2", 1e-3),
    "g": ("m/s^2", STANDARD_GRAVITY),
    "g0": ("m/s^2", STANDARD_GRAVITY),
    "gn": ("m/s^2", STANDARD_GRAVITY),
    "mg": ("m/s^2", 1e-3 * STANDARD_GRAVITY),
    "in/s^2": ("m/s^2", _INCH),
    # velocity
    "m/s": ("m/s", 1.0),
    "mm/s": ("m/s", 1e-3),
    "um/s": ("m/s", 1e-6),
    "µm/s": ("m/s", 1e-6),
    "km/h": ("m/s", 1 / 3.6),
    "kph": ("m/s", 1 / 3.6),
    "in/s": ("m/s", _INCH),
    "ips": ("m/s", _INCH),
    "mph": ("m/s", 0.44704),
    # displacement
    "m": ("m", 1.0),
    "mm": ("m", 1e-3),
    "um": ("m", 1e-6),
    "µm": ("m", 1e-6),
    "in": ("m", _INCH),
    # time
    "s": ("s", 1.0),
    "sec": ("s", 1.0),
    "ms": ("s", 1e-3),
    "us": ("s", 1e-6),
    "µs": ("s", 1e-6),
    "ns": ("s", 1e-9),
    # force, pressure, torque
    "n": ("N", 1.0),
    "kn": ("N", 1e3),
    "lb": ("N", _LBF),
    "lbs": ("N", _LBF),
    "lbf": ("N", _LBF),
    "kip": ("N", 1e3 * _LBF),
    "pa": ("Pa", 1.0),
    "kpa": ("Pa", 1e3),
    "mpa": ("Pa", 1e6),
    "bar": ("Pa", 1e5),
    "mbar": ("Pa", 1e2),
    "psi": ("Pa", _LBF / _INCH**2),
    "nm": ("N m", 1.0),
    "n m": ("N m", 1.0),
    "n*m": ("N m", 1.0),
    "n.m": ("N m", 1.0),
    "lb-ft": ("N m", _LBF * 12 * _INCH),
    "ft-lb": ("N m", _LBF * 12 * _INCH),
    "lbf-ft": ("N m", _LBF * 12 * _INCH),
    "lb-in": ("N m", _LBF * _INCH),
    "in-lb": ("N m", _LBF * _INCH),
    "lbf-in": ("N m", _LBF * _INCH),
    # angles and angular motion
    "rad": ("rad", 1.0),
    "deg": ("rad", math.pi / 180),
    "°": ("rad", math.pi / 180),
    "rad/s": ("rad/s", 1.0),
    "deg/s": ("rad/s", math.pi / 180),
    "rpm": ("rad/s", 2 * math.pi / 60),
    "1/min": ("rad/s", 2 * math.pi / 60),
    "u/min": ("rad/s", 2 * math.pi / 60),
    "rad/s^2": ("rad/s^2", 1.0),
    # temperature (offset units: SI = value x factor + offset)
    "k": ("K", 1.0),
    "°c": ("K", 1.0, 273.15),
    "degc": ("K", 1.0, 273.15),
    "deg c": ("K", 1.0, 273.15),
    "℃": ("K", 1.0, 273.15),
    "°f": ("K", 5 / 9, 273.15 - 32 * 5 / 9),
    "degf": ("K", 5 / 9, 273.15 - 32 * 5 / 9),
    "deg f": ("K", 5 / 9, 273.15 - 32 * 5 / 9),
    "℉": ("K", 5 / 9, 273.15 - 32 * 5 / 9),
    # electrical, dimensionless
    "v": ("V", 1.0),
    "mv": ("V", 1e-3),
    "1": ("1", 1.0),
    "-": ("1", 1.0),
    "%": ("1", 1e-2),
    "hz": ("Hz", 1.0),
    "khz": ("Hz", 1e3),
}

#: pint base units of a quantity -> groanlab's spelling of its SI unit.
SI_KINDS: dict[str, str] = {
    "meter / second ** 2": "m/s^2",
    "meter / second": "m/s",
    "meter": "m",
    "second": "s",
    "kilogram * meter / second ** 2": "N",
    "kilogram / meter / second ** 2": "Pa",
    "kilogram * meter ** 2 / second ** 2": "N m",
    "kelvin": "K",
    "radian": "rad",
    "radian / second": "rad/s",
    "radian / second ** 2": "rad/s^2",
    "1 / second": "Hz",
    "kilogram * meter ** 2 / ampere / second ** 3": "V",
    "ampere": "A",
    "kilogram": "kg",
    "dimensionless": "1",
}

#: The SI units channels are stored in (what :func:`is_si` accepts).
SI_UNITS = frozenset(SI_KINDS.values())


@dataclass(frozen=True)
class Conversion:
    """How values in one unit become SI: ``si = value * factor + offset``."""

    unit: str  # the SI unit, in groanlab's spelling (``m/s^2``, ``N``, ``Pa``, ``K`` ...)
    factor: float
    offset: float = 0.0

    def apply(self, values: np.ndarray) -> np.ndarray:
        """``values`` in SI (the same array when the conversion is the identity)."""
        if self.factor == 1.0 and self.offset == 0.0:
            return values
        out = values * self.factor
        return out + self.offset if self.offset else out


def normalise_unit(unit: str) -> str:
    """Return ``unit`` lower-cased with spaces trimmed and superscripts spelled out.

    Parameters
    ----------
    unit : str
        A unit as written in a file header, e.g. ``"m/s²"`` or ``" MM/S "``.
    """
    u = _spelled(unit).replace("μ", "µ")
    return u.lower()


def _spelled(unit: str) -> str:
    u = unit.strip().replace("²", "^2").replace("³", "^3")
    return re.sub(r"\s+", " ", u)


@functools.lru_cache(maxsize=1)
def _registry() -> Any:
    import pint

    return pint.UnitRegistry(autoconvert_offset_to_baseunit=True)


@functools.lru_cache(maxsize=1024)
def _library_conversion(unit: str) -> Conversion | None:
    """The conversion pint gives for ``unit``, or ``None`` (unknown, or no SI kind)."""
    reg = _registry()
    text = unit.replace("µ", "u").replace("μ", "u")
    try:
        probe = [reg.Quantity(x, text).to_base_units() for x in (0.0, 1.0, 2.0)]
    except Exception:  # pint raises many kinds for text that is no unit expression
        return None
    kind = SI_KINDS.get(str(probe[0].units))
    if kind is None:
        return None
    zero, one, two = (float(q.magnitude) for q in probe)
    factor = one - zero
    if not (math.isfinite(factor) and factor > 0) or \
            not math.isclose(two, zero + 2 * factor, rel_tol=1e-12, abs_tol=1e-300):
        return None  # not linear: a logarithmic unit such as dB
    return Conversion(kind, factor, zero)


def conversion(unit: str, *, library: bool = True) -> Conversion | None:
    """How ``unit`` converts to SI, or ``None`` if it is unknown.

    Parameters
    ----------
    unit : str
        The unit as written (``"kip"``, ``"in/s²"``, ``"°F"``, ``"g"``).
    library : bool
        Also ask the units library (pint) when the domain table does not know the
        unit; ``False`` keeps to the table (for telling units from names).
    """
    if not unit or not unit.strip():
        return None
    known = DOMAIN_UNITS.get(normalise_unit(unit))
    if known is not None:
        return Conversion(*known)
    if not library:
        return None
    spelled = _spelled(unit)
    found = _library_conversion(spelled)
    if found is None and spelled.isalpha() and len(spelled) >= 4 and spelled.istitle():
        found = _library_conversion(spelled.lower())  # NI's "Newtons", "Volts", "Pascal"
    return found


def si_unit(unit: str, *, library: bool = False) -> tuple[str, float] | None:
    """SI unit and scale factor for ``unit``, or ``None`` if the unit is unknown.

    ``"g"`` means standard gravity (9.80665 m/s²), never grams: on a brake rig a
    channel in ``g`` is an accelerometer. Offset units (°C, °F) have no single factor:
    use :func:`conversion` for values.
    """
    known = conversion(unit, library=library)
    return None if known is None else (known.unit, known.factor)


def is_si(unit: str) -> bool:
    """True if ``unit`` is one of the SI units channels are stored in (:data:`SI_UNITS`)."""
    return unit in SI_UNITS


def to_si(values: np.ndarray, unit: str) -> tuple[np.ndarray, str]:
    """Convert ``values`` from ``unit`` to SI.

    Parameters
    ----------
    values : ndarray
        Samples in ``unit``.
    unit : str
        The unit they are in. Unknown or empty units are kept as they are.

    Returns
    -------
    values : ndarray
        Samples in SI (a new array unless the conversion is the identity).
    unit : str
        The SI unit (or ``unit`` unchanged when unknown).
    """
    known = conversion(unit)
    if known is None:
        return values, unit
    return known.apply(values), known.unit


def time_scale(unit: str) -> float:
    """Seconds per ``unit`` for a time column (``s``, ``ms``, ``us``, ``ns``, ``min`` ...).

    Raises
    ------
    GroanlabError
        If ``unit`` is not a unit of time.
    """
    known = conversion(unit)
    if known is None or known.unit != "s":
        raise GroanlabError(f"{unit!r} is not a unit of time (use s, ms, us or ns)")
    return known.factor


def rate_hz(value: float, unit: str, *, interval: bool = False) -> float:
    """A sample rate in Hz from ``value`` in ``unit``: a frequency, or a sample interval.

    Parameters
    ----------
    value : float
        The number as written.
    unit : str
        Its unit; empty means Hz, or s when ``interval``.
    interval : bool
        ``value`` without a unit is a sample interval (``dt``, ``Interval``).

    Raises
    ------
    GroanlabError
        If ``unit`` is neither a frequency nor a time.
    """
    known = conversion(unit) if unit else Conversion("s" if interval else "Hz", 1.0)
    if known is not None and known.unit == "s":
        return 1.0 / (value * known.factor)
    if known is None or known.unit != "Hz":
        raise GroanlabError(f"{unit!r} is not a unit of frequency or time")
    return value * known.factor
