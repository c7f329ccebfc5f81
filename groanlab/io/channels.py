"""Channel mapping with calibration: from recorded channels to physical roles in SI.

A :class:`Channel` says which recorded channel (or three, for a triaxial sensor) plays a
role such as ``pad_accel``, and how to turn its raw values into SI: a sensitivity
(``mV/g``, ``V/g``, ``mV/(m/s^2)`` or a plain factor), the unit the sensor reports in
(``g`` or ``m/s^2``), a sign, and the axis onto which a triaxial sensor is projected
(the tangential direction of the pad's motion).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from groanlab._util.units import STANDARD_GRAVITY, conversion
from groanlab.errors import ChannelError, GroanlabError
from groanlab.recording import ROLES, Recording, Signal

#: Sensitivity units: name -> (raw unit the sensitivity refers to, SI per physical unit).
#: A raw value r with sensitivity s gives r / s physical units; the factor converts the
#: physical unit (g or m/s²) to SI.
SENSITIVITY_UNITS: dict[str, tuple[str, float]] = {
    "mV/g": ("mV", STANDARD_GRAVITY),
    "V/g": ("V", STANDARD_GRAVITY),
    "mV/(m/s^2)": ("mV", 1.0),
    "V/(m/s^2)": ("V", 1.0),
    "pC/g": ("pC", STANDARD_GRAVITY),
    "mV/N": ("mV", 1.0),
    "mV/bar": ("mV", 1e5),
}


@dataclass(frozen=True)
class Channel:
    """How one role is read from a recording and calibrated.

    Parameters
    ----------
    role : str
        One of :data:`groanlab.recording.ROLES`.
    source : str or tuple of 3 str
        Recorded channel name(s). Three names for a triaxial sensor, projected on ``axis``.
    sensitivity : float, optional
        Sensor sensitivity in ``sensitivity_unit``; raw values are divided by it.
    sensitivity_unit : str
        One of :data:`SENSITIVITY_UNITS`. Raw values are taken in the numerator unit
        (mV or V); a raw channel in V with a sensitivity in mV/g is converted.
    factor : float, optional
        Plain SI factor instead of a sensitivity: SI = raw * factor.
    unit : str, optional
        Unit the numbers in the file are in, e.g. ``"g"`` (it overrides the file's own
        unit text; a reader's SI conversion is undone first); default the recorded unit.
    sign : float
        +1 or -1: flips a sensor mounted against the direction of travel.
    axis : tuple of 3 float, optional
        Direction (any length; normalised) onto which a triaxial ``source`` is projected.
    """

    role: str
    source: str | tuple[str, str, str]
    sensitivity: float | None = None
    sensitivity_unit: str = "mV/g"
    factor: float | None = None
    unit: str | None = None
    sign: float = 1.0
    axis: tuple[float, float, float] | None = None

    def __post_init__(self) -> None:
        if self.role not in ROLES:
            raise GroanlabError(f"unknown role {self.role!r} (known: {', '.join(ROLES)})")
        if isinstance(self.source, list | tuple):
            object.__setattr__(self, "source", tuple(self.source))
            if len(self.source) != 3 or self.axis is None:
                raise GroanlabError(
                    f"role {self.role}: a triaxial source needs 3 channels and an axis"
                )
            axis = np.asarray(self.axis, dtype=float)
            if axis.shape != (3,) or not np.linalg.norm(axis) > 0:
                raise GroanlabError(f"role {self.role}: axis must be 3 numbers, not all zero")
        if self.sign not in (1, -1, 1.0, -1.0):
            raise GroanlabError(f"role {self.role}: sign must be +1 or -1, got {self.sign}")
        if self.sensitivity is not None:
            if self.factor is not None:
                raise GroanlabError(f"role {self.role}: give sensitivity or factor, not both")
            if not self.sensitivity > 0:
                raise GroanlabError(f"role {self.role}: sensitivity must be > 0")
            if self.sensitivity_unit not in SENSITIVITY_UNITS:
                raise GroanlabError(
                    f"role {self.role}: unknown sensitivity unit {self.sensitivity_unit!r} "
                    f"(known: {', '.join(SENSITIVITY_UNITS)})"
                )

    @property
    def sources(self) -> tuple[str, ...]:
        """The recorded channel names this role needs."""
        return self.source if isinstance(self.source, tuple) else (self.source,)

    @classmethod
    def from_dict(cls, role: str, spec: str | Mapping[str, Any]) -> Channel:
        """Build from a spec entry: ``"column"`` or a table with the fields above."""
        if isinstance(spec, str):
            return cls(role, spec)
        unknown = set(spec) - {"source", "sensitivity", "sensitivity_unit", "factor", "unit",
                               "sign", "axis"}
        if unknown:
            raise GroanlabError(f"channel {role}: unknown key(s) {sorted(unknown)}")
        if "source" not in spec:
            raise GroanlabError(f"channel {role}: 'source' is required")
        src = spec["source"]
        axis = spec.get("axis")
        return cls(role, tuple(src) if isinstance(src, list) else src,
                   sensitivity=spec.get("sensitivity"),
                   sensitivity_unit=spec.get("sensitivity_unit", "mV/g"),
                   factor=spec.get("factor"), unit=spec.get("unit"),
                   sign=spec.get("sign", 1.0), axis=None if axis is None else tuple(axis))

    def describe(self) -> str:
        """One line for reports: how raw values become SI."""
        parts = [" + ".join(self.sources)]
        if self.axis is not None:
            parts.append(f"projected on {tuple(self.axis)}")
        if self.sensitivity is not None:
            parts.append(f"/ {self.sensitivity:g} {self.sensitivity_unit}")
        if self.factor is not None:
            parts.append(f"x {self.factor:g}")
        if self.unit:
            parts.append(f"from {self.unit}")
        if self.sign < 0:
            parts.append("sign flipped")
        return ", ".join(parts)

    def apply(self, rec: Recording) -> Signal:
        """The calibrated Signal for this role from the recorded channels of ``rec``."""
        raw = [rec[name] for name in self.sources]
        first = raw[0]
        if len(raw) == 3:
            for other in raw[1:]:
                if other.n != first.n or not np.array_equal(other.t, first.t):
                    raise ChannelError(
                        f"role {self.role}: triaxial channels {self.sources} are not sampled "
                        "together"
                    )
            axis = np.asarray(self.axis, dtype=float)
            axis = axis / np.linalg.norm(axis)
            values = sum(a * s.values for a, s in zip(axis, raw, strict=True))
        else:
            values = first.values
        values, unit = self._to_si(np.asarray(values, dtype=float), first)
        values = values * self.sign
        return first.derive(values, f"calibrate as {self.role}: {self.describe()}",
                            name=self.role if len(raw) == 3 else first.name, unit=unit,
                            meta={**first.meta, "role": self.role, "calibration": self.describe(),
                                  "raw_unit": first.meta.get("raw_unit", first.unit)})

    def _to_si(self, values: np.ndarray, first: Signal) -> tuple[np.ndarray, str]:
        if self.factor is not None:
            return values * self.factor, _role_unit(self.role, self.unit or first.unit)
        if self.sensitivity is not None:
            raw_unit, si_per_unit = SENSITIVITY_UNITS[self.sensitivity_unit]
            # the unit the values are in now (readers convert mV to V and keep the
            # header's unit as meta "raw_unit")
            recorded = first.unit or first.meta.get("raw_unit") or raw_unit
            scale = 1.0
            if recorded != raw_unit and {recorded, raw_unit} <= {"V", "mV"}:
                scale = 1e3 if recorded == "V" else 1e-3  # V->mV or mV->V
            return values * scale / self.sensitivity * si_per_unit, _role_unit(self.role, "")
        unit = self.unit
        if unit:
            known = conversion(unit)
            if known is None:
                raise GroanlabError(f"role {self.role}: unknown unit {unit!r}")
            return known.apply(as_written(values, first)), known.unit
        return values, first.unit


def as_written(values: np.ndarray, sig: Signal) -> np.ndarray:
    """``values`` of ``sig`` back in the unit its file wrote (readers convert to SI and
    keep the written unit as meta ``unit_original``), so that a mapping's ``unit``, which
    says what the written numbers are, is applied to them once."""
    written = sig.meta.get("unit_original")
    if not written or written == sig.unit:
        return values
    known = conversion(written)
    if known is None or known.unit != sig.unit:
        return values
    return (values - known.offset) / known.factor if known.factor != 1.0 or known.offset \
        else values


_ROLE_UNITS = {"accel": "m/s^2", "vel": "m/s", "disp": "m", "friction_force": "N",
               "brake_pressure": "Pa", "wheel_speed": "rad/s", "vehicle_speed": "m/s",
               "microphone": "Pa", "temperature": "K", "stick": "1"}


def _role_unit(role: str, fallback: str) -> str:
    for key, unit in _ROLE_UNITS.items():
        if role.endswith(key) or role == key:
            return unit
    return fallback


def parse_mapping(mapping: Mapping[str, Any]) -> dict[str, Channel]:
    """Role -> :class:`Channel` from a mapping of role -> name or spec table."""
    return {role: spec if isinstance(spec, Channel) else Channel.from_dict(role, spec)
            for role, spec in mapping.items()}


def apply_mapping(rec: Recording, mapping: Mapping[str, Any], *,
                  keep_unmapped: bool = False) -> Recording:
    """A Recording of the calibrated role channels of ``rec``.

    Parameters
    ----------
    rec : Recording
        The recording as read (raw channels).
    mapping : mapping
        Role -> channel name, spec table, or :class:`Channel`.
    keep_unmapped : bool
        Also keep the recorded channels that no role uses.
    """
    channels = parse_mapping(mapping)
    sigs = [ch.apply(rec) for ch in channels.values()]
    used = {n for ch in channels.values() for n in ch.sources}
    if keep_unmapped:
        names = {s.name for s in sigs}
        sigs += [s for s in rec if s.name not in used and s.name not in names]
    return rec.replace(sigs)
