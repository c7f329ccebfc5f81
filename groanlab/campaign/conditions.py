"""Test conditions of each recording, from four places, with where each came from.

Precedence (the first that has a value wins, per column):

1. ``side`` — a side table (``--conditions SIDE.csv``): one row per recording, keyed by
   its ``path`` (relative to the campaign root, or its file name); every other column is
   a condition named as written;
2. ``pattern`` — fields of a file-name pattern (``--pattern "p{pressure}_T{temperature}_run{n}"``)
   matched against the file's stem, or against its path relative to the root without the
   suffix when the pattern holds a ``/`` (``"{direction}/p{pressure}_..."``);
3. ``metadata`` — the SI conditions the file itself states (``meta["conditions"]``: a
   CSV preamble, MCAP metadata);
4. ``channels`` — the median of a condition channel in SI (by role).

Side-table and pattern values are kept as written (a number stays the number written,
in the unit the user wrote it in); metadata and channel values are SI, with the unit in
the column name (:data:`SI_COLUMNS`). Each condition ``c`` has a column ``c_source``.
``direction`` is ``forward``/``reverse`` from a side-table or pattern field, else from
the sign of the wheel speed (or vehicle speed, or sliding speed).
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from groanlab.errors import GroanlabError

#: Metadata key / channel role -> SI column of the store.
SI_COLUMNS: dict[str, str] = {
    "brake_pressure": "brake_pressure_pa",
    "temperature": "disc_temperature_k",
    "sliding_speed": "sliding_speed_m_s",
    "wheel_speed": "wheel_speed_rad_s",
    "vehicle_speed": "vehicle_speed_m_s",
    "normal_force": "normal_force_n",
}
#: Metadata keys that also mean a column of :data:`SI_COLUMNS`.
_META_ALIASES = {"disc_temperature": "temperature", "speed": "sliding_speed"}
#: Channel role -> the SI unit it must have to be a condition.
_ROLE_SI_UNIT = {"brake_pressure": "Pa", "temperature": "K", "wheel_speed": "rad/s",
                 "vehicle_speed": "m/s"}
#: Columns whose sign tells the direction, in order of preference.
_DIRECTION_FROM = ("wheel_speed_rad_s", "vehicle_speed_m_s", "sliding_speed_m_s")
_FORWARD = {"forward", "fwd", "fw", "f", "vor", "vorwaerts", "vorwärts", "+"}
_REVERSE = {"reverse", "rev", "rw", "r", "backward", "back", "rück", "rueck", "-"}
_FIELD = re.compile(r"\{([A-Za-z_][A-Za-z0-9_]*)\}")


@dataclass(frozen=True)
class Pattern:
    """A compiled file-name pattern.

    Attributes
    ----------
    text : str
        As given, e.g. ``"p{pressure}_T{temperature}_run{n}"``.
    fields : tuple of str
        Field names in order.
    regex : re.Pattern
        The pattern with each field a lazy named group (``/`` excluded from values).
    """

    text: str
    fields: tuple[str, ...]
    regex: re.Pattern

    @property
    def on_path(self) -> bool:
        """Whether the pattern matches the relative path (it holds a ``/``)."""
        return "/" in self.text

    def match(self, name: str) -> dict[str, Any] | None:
        """Field -> value (as written) for the store name ``name``; None if no match."""
        stem = name.rsplit(".", 1)[0] if "." in name.rsplit("/", 1)[-1] else name
        subject = stem if self.on_path else stem.rsplit("/", 1)[-1]
        found = self.regex.fullmatch(subject)
        if found is None:
            return None
        return {k: written_value(v) for k, v in found.groupdict().items()}


def compile_pattern(text: str, *, reserved: tuple[str, ...] = ()) -> Pattern:
    """Compile ``--pattern``; fields are ``{name}`` (a Python identifier), each once.

    Raises
    ------
    GroanlabError
        No field, a field twice, or a field named like a result column.
    """
    fields = tuple(_FIELD.findall(text))
    if not fields:
        raise GroanlabError(f"--pattern {text!r}: no field; write fields as {{name}}, "
                            "e.g. p{pressure}_T{temperature}_run{n}")
    twice = sorted({f for f in fields if fields.count(f) > 1})
    if twice:
        raise GroanlabError(f"--pattern {text!r}: field {twice[0]!r} appears twice")
    clash = [f for f in fields if f in reserved]
    if clash:
        raise GroanlabError(f"--pattern {text!r}: field {clash[0]!r} is a result column; "
                            "name it otherwise")
    parts, last = [], 0
    for m in _FIELD.finditer(text):
        parts.append(re.escape(text[last:m.start()]))
        parts.append(f"(?P<{m.group(1)}>[^/]+?)")
        last = m.end()
    parts.append(re.escape(text[last:]))
    return Pattern(text, fields, re.compile("".join(parts)))


def written_value(text: Any) -> Any:
    """A condition as written: an int or float when it reads as one, else the text.

    A decimal comma counts (``"2,5"`` -> 2.5); NaN/inf and empty text are None.
    """
    if text is None:
        return None
    if isinstance(text, bool):
        return text
    if isinstance(text, int | float | np.integer | np.floating):
        value = float(text)
        if not math.isfinite(value):
            return None
        return int(text) if isinstance(text, int | np.integer) else value
    s = str(text).strip()
    if not s:
        return None
    if re.fullmatch(r"[+-]?\d+", s):
        return int(s)
    try:
        value = float(s.replace(",", ".")) if re.fullmatch(r"[+-]?\d*,\d+", s) else float(s)
    except ValueError:
        return s
    return value if math.isfinite(value) else s


def side_table(path: str, *, reserved: tuple[str, ...] = ()) -> dict[str, dict[str, Any]]:
    """Read ``--conditions SIDE.csv``: key (path, file name or stem) -> conditions.

    The key column is the first of ``path``, ``file``, ``recording``, ``name``; every
    other column is a condition, named as written.

    Raises
    ------
    GroanlabError
        Missing or unreadable file, no key column, a column named like a result column.
    """
    import pandas as pd

    try:
        table = pd.read_csv(path, dtype=str, keep_default_na=False, sep=None,
                            engine="python")
    except FileNotFoundError:
        raise GroanlabError(f"--conditions {path}: no such file") from None
    except (OSError, UnicodeDecodeError, pd.errors.ParserError,
            pd.errors.EmptyDataError, ValueError) as exc:
        raise GroanlabError(f"--conditions {path}: not a readable CSV table "
                            f"({' '.join(str(exc).split())})") from None
    columns = [str(c).strip() for c in table.columns]
    table.columns = columns
    key = next((c for c in ("path", "file", "recording", "name") if c in columns), None)
    if key is None:
        raise GroanlabError(f"--conditions {path}: no key column (path, file, recording "
                            f"or name); columns: {', '.join(columns)}")
    clash = [c for c in columns if c != key and c in reserved]
    if clash:
        raise GroanlabError(f"--conditions {path}: column {clash[0]!r} is a result column; "
                            "name it otherwise")
    out: dict[str, dict[str, Any]] = {}
    for row in table.to_dict("records"):
        name = str(row.pop(key)).strip().replace("\\", "/")
        if name:
            out[name] = {c: written_value(v) for c, v in row.items() if c}
    return out


def side_row(table: Mapping[str, Mapping[str, Any]], name: str) -> Mapping[str, Any]:
    """The side-table row of the store name ``name`` (path, else file name, else stem)."""
    base = name.rsplit("/", 1)[-1]
    for key in (name, base, base.rsplit(".", 1)[0]):
        if key in table:
            return table[key]
    return {}


def metadata_conditions(meta_conditions: Mapping[str, Any] | None) -> dict[str, float]:
    """SI columns from a file's stated conditions (``meta["conditions"]``, SI)."""
    out: dict[str, float] = {}
    for key, value in (meta_conditions or {}).items():
        column = SI_COLUMNS.get(_META_ALIASES.get(key, key))
        number = written_value(value)
        if column and isinstance(number, int | float) and not isinstance(number, bool):
            out[column] = float(number)
    return out


def channel_conditions(rec) -> dict[str, float]:
    """SI columns from condition channels: the median of each, NaN left out.

    A channel counts only in its role's SI unit (``Pa``, ``K``, ``rad/s``, ``m/s``): a
    raw voltage is no pressure.
    """
    out: dict[str, float] = {}
    for sig in rec:
        role = sig.role
        if role in _ROLE_SI_UNIT and sig.unit == _ROLE_SI_UNIT[role] \
                and SI_COLUMNS[role] not in out:
            values = np.asarray(sig.values, dtype=float)
            values = values[np.isfinite(values)]
            if values.size:
                out[SI_COLUMNS[role]] = float(np.median(values))
    return out


def direction_of(value: Any) -> str | None:
    """``forward``/``reverse`` from a written direction (``fwd``, ``r``, ``+`` ...)."""
    if value is None:
        return None
    if isinstance(value, int | float) and not isinstance(value, bool):
        return None if value == 0 else ("forward" if value > 0 else "reverse")
    low = str(value).strip().lower()
    if low in _FORWARD:
        return "forward"
    if low in _REVERSE:
        return "reverse"
    return str(value)


def merge_conditions(sources: list[tuple[str, Mapping[str, Any]]]) -> dict[str, Any]:
    """Conditions by precedence (``sources`` first to last), each with ``<name>_source``.

    ``direction`` comes from a field of that name, else from the sign of the first of
    :data:`_DIRECTION_FROM` present (source ``"<column> sign"``).
    """
    out: dict[str, Any] = {}
    for source, values in sources:
        for name, value in values.items():
            if name not in out and value is not None:
                out[name] = value
                out[f"{name}_source"] = source
    if "direction" in out:
        out["direction"] = direction_of(out["direction"])
    else:
        column = next((c for c in _DIRECTION_FROM if out.get(c)), None)
        if column is not None:
            out["direction"] = direction_of(out[column])
            out["direction_source"] = f"{column} sign"
    return out
