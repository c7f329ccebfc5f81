"""Checking TOML documents against a schema, with errors that name the line.

:mod:`tomllib` parses TOML but forgets where each key was written. :func:`key_line`
finds it again in the text (table headers ``[a.b]``, dotted keys ``a.b = ...`` and
inline tables), so that an unknown key or a value of the wrong type is reported as
``spec.toml line 7: [model] unknown key 'presett' (known: preset, file, ...)``.
"""

from __future__ import annotations

import math
import re
import tomllib
from collections.abc import Mapping
from pathlib import Path
from typing import Any, overload

from groanlab.errors import GroanlabError

_HEADER = re.compile(r"^\s*\[\s*([^\[\]]+?)\s*\]\s*(#.*)?$")
_KEY = re.compile(r"^\s*((?:[A-Za-z0-9_\-]+|\"[^\"]*\"|'[^']*')"
                  r"(?:\s*\.\s*(?:[A-Za-z0-9_\-]+|\"[^\"]*\"|'[^']*'))*)\s*=")
_INLINE_KEY = re.compile(r"[{,]\s*([A-Za-z0-9_\-]+|\"[^\"]*\")\s*=")


def _split_key(key: str) -> tuple[str, ...]:
    parts = re.findall(r"\"[^\"]*\"|'[^']*'|[^.\s]+", key)
    return tuple(p[1:-1] if p[:1] in "\"'" else p for p in parts)


def key_line(text: str, path: tuple[str, ...]) -> int | None:
    """Line number (1-based) where the key ``path`` is written in the TOML ``text``.

    Parameters
    ----------
    text : str
        The TOML document.
    path : tuple of str
        Key path, e.g. ``("model", "params", "k1")``.

    Returns
    -------
    int or None
        The line that defines ``path`` exactly, else the line of its longest defined
        prefix (a table header or an inline table), else ``None``.
    """
    best: tuple[int, int] | None = None  # (prefix length, line)
    table: tuple[str, ...] = ()
    for number, line in enumerate(text.splitlines(), start=1):
        header = _HEADER.match(line)
        found: list[tuple[str, ...]] = []
        if header:
            table = _split_key(header.group(1))
            found.append(table)
        else:
            key = _KEY.match(line)
            if key:
                here = (*table, *_split_key(key.group(1)))
                found.append(here)
                found += [(*here, m) for m in
                          (k.strip("\"") for k in _INLINE_KEY.findall(line[key.end():]))]
        for candidate in found:
            n = len(candidate)
            if candidate == path[:n] and (best is None or n > best[0]):
                best = (n, number)
                if n == len(path):
                    return number
    return None if best is None else best[1]


class TomlDoc:
    """A parsed TOML document that reports problems with the line they are on.

    Parameters
    ----------
    text : str
        The document.
    name : str
        How to name it in messages (usually the file path).
    """

    def __init__(self, text: str, name: str) -> None:
        self.text = text
        self.name = name
        try:
            self.data: dict[str, Any] = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise GroanlabError(f"{name}: not valid TOML: {exc}") from None
        except RecursionError:
            raise GroanlabError(f"{name}: not valid TOML: nested too deeply") from None

    @classmethod
    def from_file(cls, path: str | Path) -> TomlDoc:
        """Read and parse ``path`` (errors name the file)."""
        path = Path(path)
        if not path.is_file():
            raise GroanlabError(f"{path}: no such file")
        try:
            text = path.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise GroanlabError(f"{path}: cannot read: {exc}") from None
        return cls(text, str(path))

    def where(self, path: tuple[str, ...]) -> str:
        """``"NAME line N"`` for the key ``path`` (or just ``NAME`` if not found)."""
        line = key_line(self.text, path) if self.text else None
        return self.name if line is None else f"{self.name} line {line}"

    def error(self, path: tuple[str, ...], message: str) -> GroanlabError:
        """A :class:`GroanlabError` ``"NAME line N: [table] message"`` for ``path``."""
        table = f"[{'.'.join(path[:-1])}] " if len(path) > 1 else ""
        return GroanlabError(f"{self.where(path)}: {table}{message}")


def check_keys(doc: TomlDoc, table: Mapping[str, Any], path: tuple[str, ...],
               known: tuple[str, ...]) -> None:
    """Raise, naming the line, if ``table`` (at ``path``) has a key not in ``known``."""
    for key in table:
        if key not in known:
            raise doc.error((*path, key), f"unknown key {key!r} (known: {', '.join(known)})")


@overload
def get_number(doc: TomlDoc, table: Mapping[str, Any], path: tuple[str, ...], key: str,
               default: float, *, positive: bool = False) -> float: ...
@overload
def get_number(doc: TomlDoc, table: Mapping[str, Any], path: tuple[str, ...], key: str,
               default: None = None, *, positive: bool = False) -> float | None: ...
def get_number(doc: TomlDoc, table: Mapping[str, Any], path: tuple[str, ...], key: str,
               default: float | None = None, *, positive: bool = False) -> float | None:
    """``table[key]`` as a finite float (ints accepted, bools not), or ``default``."""
    if key not in table:
        return default
    value = table[key]
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise doc.error((*path, key), f"{key} must be a number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise doc.error((*path, key), f"{key} must be finite, got {value}")
    if positive and not value > 0:
        raise doc.error((*path, key), f"{key} must be > 0, got {value:g}")
    return value



def require_number(doc: TomlDoc, table: Mapping[str, Any], path: tuple[str, ...], key: str,
                   *, positive: bool = False) -> float:
    """``table[key]`` as a finite float (:func:`get_number`); the key must be there."""
    value = get_number(doc, table, path, key, positive=positive)
    if value is None:
        raise doc.error((*path, key), f"{key} is missing")
    return value

def get_int(doc: TomlDoc, table: Mapping[str, Any], path: tuple[str, ...], key: str,
            default: int, *, minimum: int = 1) -> int:
    """``table[key]`` as an integer >= ``minimum``, or ``default``."""
    if key not in table:
        return default
    value = table[key]
    if isinstance(value, bool) or not isinstance(value, int):
        raise doc.error((*path, key), f"{key} must be an integer, got {value!r}")
    if value < minimum:
        raise doc.error((*path, key), f"{key} must be >= {minimum}, got {value}")
    return int(value)


def get_str(doc: TomlDoc, table: Mapping[str, Any], path: tuple[str, ...], key: str,
            default: str | None = None) -> str | None:
    """``table[key]`` as a non-empty string, or ``default``."""
    if key not in table:
        return default
    value = table[key]
    if not isinstance(value, str) or not value.strip():
        raise doc.error((*path, key), f"{key} must be a non-empty string, got {value!r}")
    return value


def get_bool(doc: TomlDoc, table: Mapping[str, Any], path: tuple[str, ...], key: str,
             default: bool) -> bool:
    """``table[key]`` as a boolean, or ``default``."""
    if key not in table:
        return default
    value = table[key]
    if not isinstance(value, bool):
        raise doc.error((*path, key), f"{key} must be true or false, got {value!r}")
    return value


def get_table(doc: TomlDoc, table: Mapping[str, Any], path: tuple[str, ...],
              key: str) -> dict[str, Any]:
    """``table[key]`` as a table (``{}`` when absent)."""
    value = table.get(key, {})
    if not isinstance(value, dict):
        raise doc.error((*path, key), f"{key} must be a table, got {value!r}")
    return value
