"""Physical units: parse the unit strings found in recordings and convert to SI.

Recordings label their channels with whatever the logger wrote: ``m/s^2``, ``m/s²``,
``g``, ``mm/s``, ``ms``, ``kN``, ``bar``, ``rpm`` ... :func:`to_si` maps each known unit to
its SI counterpart with a scale factor, so every :class:`~groanlab.recording.Signal` is
stored in SI (DESIGN.md "Units and signs").
"""

from __future__ import annotations

import math
import re

import numpy as np

from groanlab.errors import GroanlabError

STANDARD_GRAVITY = 9.80665  # m/s², exact by definition (CGPM 1901)

# unit as written (normalised: lower case, no spaces, ² → ^2) -> (SI unit, factor)
_SI: dict[str, tuple[str, float]] = {
    # acceleration
    "m/s^2": ("m/s^2", 1.0),
    "m/s2": ("m/s^2", 1.0),
    "m s^-2": ("m/s^2", 1.0),
    "mm/s^2": ("m/s^2", 1e-3),
    "g": ("m/s^2", STANDARD_GRAVITY),
    "g0": ("m/s^2", STANDARD_GRAVITY),
    "mg": ("m/s^2", 1e-3 * STANDARD_GRAVITY),
    # velocity
    "m/s": ("m/s", 1.0),
    "mm/s": ("m/s", 1e-3),
    "um/s": ("m/s", 1e-6),
    "µm/s": ("m/s", 1e-6),
    "km/h": ("m/s", 1 / 3.6),
    # displacement
    "m": ("m", 1.0),
    "mm": ("m", 1e-3),
    "um": ("m", 1e-6),
    "µm": ("m", 1e-6),
    # time
    "s": ("s", 1.0),
    "ms": ("s", 1e-3),
    "us": ("s", 1e-6),
    "µs": ("s", 1e-6),
    "ns": ("s", 1e-9),
    # force, pressure, torque
    "n": ("N", 1.0),
    "kn": ("N", 1e3),
    "pa": ("Pa", 1.0),
    "kpa": ("Pa", 1e3),
    "mpa": ("Pa", 1e6),
    "bar": ("Pa", 1e5),
    "mbar": ("Pa", 1e2),
    "psi": ("Pa", 6894.757293168),
    "nm": ("N m", 1.0),
    "n m": ("N m", 1.0),
    "n*m": ("N m", 1.0),
    # angles and angular motion
    "rad": ("rad", 1.0),
    "deg": ("rad", math.pi / 180),
    "rad/s": ("rad/s", 1.0),
    "deg/s": ("rad/s", math.pi / 180),
    "rpm": ("rad/s", 2 * math.pi / 60),
    "1/min": ("rad/s", 2 * math.pi / 60),
    "rad/s^2": ("rad/s^2", 1.0),
    # electrical, dimensionless
    "v": ("V", 1.0),
    "mv": ("V", 1e-3),
    "1": ("1", 1.0),
    "-": ("1", 1.0),
    "%": ("1", 1e-2),
    "hz": ("Hz", 1.0),
    "khz": ("Hz", 1e3),
}


def normalise_unit(unit: str) -> str:
    """Return ``unit`` lower-cased with spaces trimmed and superscripts spelled out.

    Parameters
    ----------
    unit : str
        A unit as written in a file header, e.g. ``"m/s²"`` or ``" MM/S "``.
    """
    u = unit.strip().replace("²", "^2").replace("³", "^3").replace("μ", "µ")
    u = re.sub(r"\s+", " ", u)
    return u.lower()


def si_unit(unit: str) -> tuple[str, float] | None:
    """SI unit and scale factor for ``unit``, or ``None`` if the unit is unknown.

    ``"g"`` means standard gravity (9.80665 m/s²), never grams: on a brake rig a
    channel in ``g`` is an accelerometer.
    """
    if not unit:
        return None
    return _SI.get(normalise_unit(unit))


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
        Samples in SI (a new array unless the factor is 1).
    unit : str
        The SI unit (or ``unit`` unchanged when unknown).
    """
    known = si_unit(unit)
    if known is None:
        return values, unit
    si, factor = known
    return (values if factor == 1.0 else values * factor), si


def time_scale(unit: str) -> float:
    """Seconds per ``unit`` for a time column (``s``, ``ms``, ``us``, ``ns``).

    Raises
    ------
    GroanlabError
        If ``unit`` is not a unit of time.
    """
    known = si_unit(unit)
    if known is None or known[0] != "s":
        raise GroanlabError(f"{unit!r} is not a unit of time (use s, ms, us or ns)")
    return known[1]
